"""The `params:` section: named integer and duration constants, and their overrides.

A parameter is declared as `NAME: VALUE` (an integer) or `NAME: {type: int | duration, default,
min, max}`; its value in effect is the default or an override (`fsmspec check --set NAME=VALUE`,
`load_protocol(..., params={NAME: VALUE})`), substituted where the name is used: integer
parameters in expressions (guards, assignments, invariants) and capacities, either kind in
timeouts and input delays (seconds). docs/language.md, section "Parameters".
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from fsmspec.lang.model import ParamDecl
from fsmspec.lang.reader import Reader
from textio.errors import Location, did_you_mean
from textio.yamlload import Node

PARAM_KEYS = ("type", "default", "min", "max", "description")
PARAM_TYPES = ("int", "duration")
SET = Location("--set", 1, 1)  # where an override's errors point


def _integer(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _fits(kind: str, v: object) -> bool:
    return _integer(v) if kind == "int" else _number(v) and v >= 0  # type: ignore[operator]


def _what(kind: str) -> str:
    return "an integer" if kind == "int" else "a number of seconds >= 0"


def parse_params(p: Reader, node: Node | None, overrides: Mapping[str, object]
                 ) -> dict[str, ParamDecl]:
    """The declared parameters with their values in effect; errors (a bad declaration, an
    override of an unknown parameter or out of its range) go to `p`."""
    found: dict[str, ParamDecl] = {}
    node = p.mapping(node, "params", "parameter name → value or {type, default, min, max}")
    for name, pnode in (node.value.items() if node is not None else ()):
        path = f"params.{name}"
        kloc = node.key_locs[name]  # type: ignore[union-attr, index]
        if p.name(Node(name, kloc, None), path, "parameter") is None:
            continue
        decl = _declaration(p, name, pnode, path, kloc)
        if decl is None:  # reported; a stand-in keeps its uses from reporting it again
            kind = pnode.get("type").value if pnode.get("type") is not None else "int"
            decl = ParamDecl(name, kind if kind in PARAM_TYPES else "int", 1, 1, 1, 1, kloc)
        found[name] = decl
    for name, value in overrides.items():
        decl = found.get(name)
        if decl is None:
            if node is None or name not in node.value:
                p.err(SET, "", f"unknown parameter '{name}'", did_you_mean(name, found) or (
                    f"declared parameters: {', '.join(found)}" if found
                    else "the protocol declares no parameters (a 'params:' section)"))
            continue
        if not _fits(decl.kind, value):
            p.err(SET, "", f"parameter '{name}' is {_what(decl.kind)}, got {value!r}")
            continue
        if not decl.lo <= value <= decl.hi:  # type: ignore[operator]
            p.err(SET, "", f"parameter '{name}' = {value:g} is outside its declared range "
                  f"[{decl.lo:g}, {decl.hi:g}]", f"declared at {decl.loc}")
            continue
        found[name] = ParamDecl(decl.name, decl.kind, decl.default, decl.lo, decl.hi,
                                value, decl.loc)  # type: ignore[arg-type]
    return found


def _declaration(p: Reader, name: str, node: Node, path: str, kloc: Location
                 ) -> ParamDecl | None:
    if not node.is_map:
        if not _integer(node.value):
            p.err(node, path, f"expected an integer or {{type, default, min, max}}, got "
                  f"{node.show()}", "e.g. K: 2, or T: {type: duration, default: 10}")
            return None
        v = node.value
        return ParamDecl(name, "int", v, -math.inf, math.inf, v, kloc)  # type: ignore[arg-type]
    p.keys(node, PARAM_KEYS, path)
    kind = "int"
    if (tnode := node.get("type")) is not None:
        if tnode.value not in PARAM_TYPES:
            p.err(tnode, path + ".type", f"unknown parameter type {tnode.show()}",
                  did_you_mean(str(tnode.value), PARAM_TYPES) or "expected int or duration")
            return None
        kind = tnode.value
    dnode = node.get("default")
    if dnode is None:
        p.err(node, path + ".default", "missing key 'default'", "the value used without --set")
        return None
    bounds = []
    for key, unbounded in (("min", -math.inf), ("max", math.inf)):
        bnode = node.get(key)
        if bnode is not None and not _fits(kind, bnode.value):
            p.err(bnode, f"{path}.{key}", f"expected {_what(kind)}, got {bnode.show()}")
            return None
        bounds.append(unbounded if bnode is None else bnode.value)
    lo, hi = bounds
    if lo > hi:
        p.err(node.get("min"), path + ".min", f"min ({lo:g}) is greater than max ({hi:g})")
        return None
    v = dnode.value
    if not _fits(kind, v):
        p.err(dnode, path + ".default", f"expected {_what(kind)}, got {dnode.show()}")
        return None
    if not lo <= v <= hi:
        p.err(dnode, path + ".default", f"the default {v:g} is outside [{lo:g}, {hi:g}]")
        return None
    return ParamDecl(name, kind, v, lo, hi, v, kloc)


def resolve(p: Reader, node: Node, kinds: tuple[str, ...] = PARAM_TYPES) -> object:
    """The value a number-valued key holds: a parameter's value when it names one of `kinds`,
    else its YAML value (which the caller validates)."""
    v = node.value
    decl = p.params.get(v) if isinstance(v, str) else None
    return decl.value if decl is not None and decl.kind in kinds else v


def shown(p: Reader, node: Node, kinds: tuple[str, ...] = PARAM_TYPES) -> str:
    """A number-valued key as an error shows it: `T (= 12.5)` for a parameter, `T (a duration
    parameter)` for one of another kind than `kinds`."""
    v = node.value
    if isinstance(v, str) and v in p.params:
        decl = p.params[v]
        if decl.kind not in kinds:
            return f"{v} (a {decl.kind} parameter)"
        return f"{v} (= {decl.value:g})"
    hint = did_you_mean(v, p.params) if isinstance(v, str) else ""
    return node.show() + (f" ({hint})" if hint else "")
