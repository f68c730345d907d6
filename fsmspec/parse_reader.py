"""The protocol parser's reading helpers: located errors, keys, names, flags and references.

`fsmspec.parse` builds on `Reader` (through `fsmspec.parse_transitions`); kept apart so that
each parser module stays small. Every helper reports to the shared `Collector` and returns None
(or an empty value) on an error, so parsing goes on and a user sees all of a file's problems.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from .errors import Collector, Location, article, did_you_mean
from .model import ALL, ANY, PEER, SENDER, Channel, InputDelay, TimeDecl
from .yamlload import Node, unknown_keys

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")  # \Z: "$" also matches before a final "\n"
BUILTINS = ("self", "peer", "degree", "N")
RESERVED = set(BUILTINS) | {PEER, ANY, ALL, SENDER, "true", "false", "True", "False",
                            "and", "or", "not", "if", "else", "timeout", "internal"}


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
            self.err(node, path, f"'{v}' is reserved and cannot be used as a {what} name")
            return None
        return v

    def name_list(self, node: Node | None, path: str, what: str) -> tuple[str, ...]:
        if node is None or node.value is None:
            return ()
        if not node.is_seq:
            self.err(node, path, f"expected a list of {what} names, got {node.kind()}")
            return ()
        names: list[str] = []
        for i, item in enumerate(node.value):
            n = self.name(item, f"{path}[{i}]", what)
            if n is None:
                continue
            if n in names:
                self.err(item, f"{path}[{i}]", f"duplicate {what} '{n}'")
                continue
            names.append(n)
        return tuple(names)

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
        known = tuple(known)
        if not isinstance(node.value, str | int | float) or isinstance(node.value, bool):
            self.err(node, path, f"expected {article(what)} name, got {node.show()}")
            return None
        if not isinstance(node.value, str) or node.value not in known:
            hint = did_you_mean(str(node.value), known)
            if not hint:
                hint = f"declared {what}s: {', '.join(known)}" if known else f"no {what}s declared"
            self.err(node, path, f"unknown {what} '{node.value}'", hint)
            return None
        return node.value


def node_text(node: Node | None) -> str:
    """A node's value as free text ("" when absent)."""
    return "" if node is None or node.value is None else str(node.value)


def is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)
