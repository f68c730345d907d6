"""The protocol parser's reading helpers: located errors, keys, names, flags and references.

`fsmspec.lang.parse` builds on `Reader` (through `fsmspec.lang.transitions`); kept apart so that
each parser module stays small. Every helper reports to the shared `Collector` and returns None
(or an empty value) on an error, so parsing goes on and a user sees all of a file's problems.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Iterable

from fsmspec.lang.expr import Type
from fsmspec.lang.model import (
    ALL,
    ANY,
    INVARIANT_DOMAINS,
    INVARIANT_FUNCS,
    PEER,
    SENDER,
    Channel,
    InputDelay,
    ParamDecl,
    TimeDecl,
)
from textio.errors import Collector, Location, article, did_you_mean, quote
from textio.yamlload import Node, unknown_keys

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")  # \Z: "$" also matches before a final "\n"
BUILTINS = ("self", "peer", "degree", "N")
# What expressions would read otherwise: Python's keywords, and the invariant language's
# functions and domains (docs/language.md, "Names").
EXPR_NAMES = INVARIANT_FUNCS + INVARIANT_DOMAINS
RESERVED = set(BUILTINS) | {PEER, ANY, ALL, SENDER, "true", "false", "timeout", "internal"} \
    | set(keyword.kwlist) | set(EXPR_NAMES)


_RESERVED_WHY = ("Python keywords, true/false, and the names expressions use "
                 f"({', '.join((*BUILTINS, *EXPR_NAMES))}) are reserved")


def reserved(name: str) -> str:
    """The hint for a reserved name ("" when `name` is not reserved)."""
    return _RESERVED_WHY if name in RESERVED else ""


class Reader:
    """What every part of the parser reads with, and the declarations read so far."""

    def __init__(self, out: Collector, default_name: str) -> None:
        self.out = out
        self.default_name = default_name
        self.signals: tuple[str, ...] = ()
        self.channels: dict[str, Channel] = {}
        self.inputs: tuple[str, ...] = ()
        self.delays: tuple[InputDelay, ...] = ()
        self.time: TimeDecl | None = None
        self.resources: tuple[str, ...] = ()
        self.params: dict[str, ParamDecl] = {}
        self.overrides: dict[str, object] = {}  # parameter values asked for (--set)
        self.attribute_scope: dict[str, Type] = {}  # the vehicle attributes' types
        self.peer_receives: list[tuple] = []  # per-link receives with `from` left out

    @property
    def constants(self) -> dict[str, int]:
        """The integer parameters' values, by name (what expressions may read)."""
        return {p.name: int(p.value) for p in self.params.values() if p.kind == "int"}

    # ---- helpers -------------------------------------------------------------------------
    def err(self, node: Node | Location | None, path: str, msg: str, hint: str = "") -> None:
        loc = node.loc if isinstance(node, Node) else node
        self.out.error(loc, path, msg, hint)

    def keys(self, node: Node, allowed: Iterable[str], path: str) -> None:
        unknown_keys(node, tuple(allowed), path, self.out)

    def mapping(self, node: Node | None, path: str, what: str) -> Node | None:
        if node is None:
            return None
        if node.value is None:
            return Node({}, node.loc, {})
        if not node.is_map:
            self.err(node, path, f"expected a mapping ({what}), got {node.kind()}")
            return None
        return node

    def name(self, node: Node, path: str, what: str) -> str | None:
        v = node.value
        if not isinstance(v, str) or not IDENT.match(v):
            self.err(node, path, f"expected a {what} name (letters, digits, _), got {node.show()}")
            return None
        if v in RESERVED:
            self.err(node, path, f"'{v}' is reserved and cannot be used as a {what} name",
                     _RESERVED_WHY)
            return None
        return v

    def name_list(self, node: Node | None, path: str, what: str) -> tuple[str, ...]:
        if node is None or node.value is None:
            return ()
        if not node.is_seq:
            self.err(node, path, f"expected a list of {what} names, got {node.kind()}")
            return ()
        names: dict[str, None] = {}
        for i, item in enumerate(node.value):
            n = self.name(item, f"{path}[{i}]", what)
            if n is None:
                continue
            if n in names:
                self.err(item, f"{path}[{i}]", f"duplicate {what} '{quote(n)}'")
                continue
            names[n] = None
        return tuple(names)

    def text(self, node: Node | None, path: str) -> str:
        """Free text (a description, a transition's name): "" when absent; a mapping or a
        list is an error ("expected text"), a number or a boolean its YAML text."""
        if node is None or node.value is None:
            return ""
        if node.is_map or node.is_seq:
            self.err(node, path, f"expected text, got {node.kind()}",
                     "quote text that holds ': ', '{', '[' or ', '")
            return ""
        v = node.value
        return ("true" if v else "false") if isinstance(v, bool) else str(v)

    def flag(self, node: Node | None, path: str) -> bool:
        if node is None:
            return False
        if not isinstance(node.value, bool):
            self.err(node, path, f"expected true or false, got {node.show()}")
            return False
        return node.value

    def ref(self, node: Node | None, known: Iterable[str], path: str, what: str) -> str | None:
        if node is None:
            return None
        if not isinstance(known, dict | set | frozenset | tuple):
            known = tuple(known)
        if not isinstance(node.value, str | int | float) or isinstance(node.value, bool):
            self.err(node, path, f"expected {article(what)} name, got {node.show()}")
            return None
        if not isinstance(node.value, str) or node.value not in known:
            hint = did_you_mean(str(node.value), known)
            if not hint:
                hint = (f"declared {what}s: {quote(', '.join(known), 200)}" if known
                        else f"no {what}s declared")
            self.err(node, path, f"unknown {what} '{quote(node.value)}'", hint)
            return None
        return node.value


def is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


_ESCAPE_LEN = {"x": 2, "u": 4, "U": 8}


def _value_to_raw(value: str, raw: str, style: str) -> list[int] | None:
    """For each character of a string scalar's value, its offset in the scalar's source text
    `raw`, or None when the two cannot be matched (then a caller points at the scalar)."""
    r = 0
    if style in ("'", '"'):
        r = 1
    elif style in ("|", ">"):
        r = raw.find("\n") + 1  # past the block header (`>-`, `|2`, ...)
        if r == 0:
            return None
    where: list[int] = []
    i = 0
    while i < len(value):
        if r >= len(raw):
            return None
        c, v = raw[r], value[i]
        if style == '"' and c == "\\":
            nxt = raw[r + 1:r + 2]
            if nxt in ("\n", "\r"):  # an escaped line break: nothing in the value
                r += 2
                while r < len(raw) and raw[r] in " \t\r\n":
                    r += 1
                continue
            where.append(r)
            i += 1
            r += 2 + _ESCAPE_LEN.get(nxt, 0)
            continue
        if style == "'" and raw.startswith("''", r) and v == "'":
            where.append(r)
            i += 1
            r += 2
            continue
        if c == v:
            where.append(r)
            i += 1
            r += 1
            continue
        if c in " \t\r\n":  # folding, indentation, or trailing spaces the value dropped
            j = r
            while j < len(raw) and raw[j] in " \t\r\n":
                j += 1
            breaks = raw.count("\n", r, j)
            folded = 0
            while i < len(value) and value[i] in " \n" and folded < max(1, breaks - 1) \
                    and breaks:
                where.append(r)
                i += 1
                folded += 1
            r = j
            continue
        return None
    return where


def expr_location(node: Node, text: str, offset: int | None) -> Location:
    """Where `offset` (UTF-8 bytes into `text.strip()`, an expression's text as parsed; None:
    where the expression starts) lies in the file: exact through quotes, escapes, folded
    lines and non-ASCII text where the scalar's source can be matched, else the scalar's
    start (never a wrong column)."""
    src = text.strip()
    chars = 0 if offset is None else len(
        src.encode("utf-8")[:max(offset, 0)].decode("utf-8", errors="ignore"))
    index = len(text) - len(text.lstrip()) + chars
    if not isinstance(node.value, str) or not node.raw:
        return node.loc
    where = _value_to_raw(node.value, node.raw, node.style)
    if where is None or not where:
        return node.loc
    r = where[min(index, len(where) - 1)] + (1 if index >= len(where) else 0)
    before = node.raw[:r]
    newline = before.rfind("\n")
    if newline < 0:
        return Location(node.loc.file, node.loc.line, node.loc.column + r)
    return Location(node.loc.file, node.loc.line + before.count("\n"), r - newline)
