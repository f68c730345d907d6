"""Typed, located field readers over fsmspec's positioned YAML nodes (scenario files).

Every problem goes to a :class:`textio.errors.Collector` with file:line:column, the YAML path
and a hint, so a user sees all errors of a file at once; readers return a default on error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

from textio.errors import Collector, Location, did_you_mean
from textio.yamlload import Node, unknown_keys

SIMPLE_NAME = re.compile(r"[A-Za-z0-9_.-]+")
# Every number of a scenario or sweep file and of the command line is read here and bounded
# before any arithmetic: at 1e308 a duration over a step or a backoff window overflowed to inf
# (OverflowError). Past 1e300 a quotient by a small step or a product of two values is inf; each
# field's own range, most far tighter, is checked by its reader after this. Integers (seeds,
# sizes) are exact at any size and are bounded by their fields.
MAX_NUMBER = 1e300


def out_of_bounds(v: float) -> str:
    """Why the number ``v`` is no value of any field ("" when it may be one): not finite, or
    of a magnitude past :data:`MAX_NUMBER` (an int compared exactly: 2**1100 is no float)."""
    if not isinstance(v, int) and not math.isfinite(v):
        return f"expected a finite number, got {v}"
    if abs(v) <= MAX_NUMBER:
        return ""
    what = f"an integer of {v.bit_length()} bits" if isinstance(v, int) else f"{v:g}"
    return f"{what} is out of range [-1e+300, 1e+300]"


class Fields:
    """Readers that check type and range and record located errors."""

    def __init__(self, out: Collector) -> None:
        self.out = out
        self.numeric: list[str] = []  # the paths read as numbers, in order (the file's schema)

    def err(self, where: Node | Location | None, path: str, msg: str, hint: str = "") -> None:
        loc = where.loc if isinstance(where, Node) else where
        self.out.error(loc, path, msg, hint)

    def mapping(self, node: Node | None, path: str, allowed: Iterable[str],
                required: Sequence[str] = ()) -> Node | None:
        """A mapping with only ``allowed`` keys (unknown keys are errors with a suggestion)."""
        if node is None:
            return None
        if node.value is None:
            return Node({}, node.loc, {})
        if not node.is_map:
            self.err(node, path, f"expected a mapping, got {node.kind()}")
            return None
        unknown_keys(node, tuple(allowed), path, self.out)
        for key in required:
            if key not in node.value:
                self.err(node, path, f"missing required key '{key}'")
        return node

    def number(self, node: Node | None, path: str, default: float, lo: float | None = None,
               hi: float | None = None, positive: bool = False) -> float:
        self.numeric.append(path)
        if node is None:
            return default
        v = node.value
        if isinstance(v, bool) or not isinstance(v, int | float) or (
                isinstance(v, float) and not math.isfinite(v)):
            self.err(node, path, f"expected a number, got {node.kind()}")
            return default
        if (why := out_of_bounds(v)):
            self.err(node, path, why)
            return default
        v = float(v)
        if positive and v <= 0.0:
            self.err(node, path, f"expected a positive number, got {v:g}")
            return default
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            low = "(0" if positive and lo is None else "(-inf" if lo is None else f"[{lo:g}"
            self.err(node, path, f"{v:g} is out of range {low}, "
                     f"{'inf)' if hi is None else f'{hi:g}]'}")
            return default
        return v

    def integer(self, node: Node | None, path: str, default: int, lo: int | None = None) -> int:
        self.numeric.append(path)
        if node is None:
            return default
        v = node.value
        if isinstance(v, bool) or not isinstance(v, int):
            self.err(node, path, f"expected an integer, got {node.kind()}")
            return default
        if lo is not None and v < lo:
            self.err(node, path, f"expected an integer >= {lo}, got {v}")
            return default
        return int(v)

    def boolean(self, node: Node | None, path: str, default: bool) -> bool:
        if node is None:
            return default
        if not isinstance(node.value, bool):
            self.err(node, path, f"expected true or false, got {node.kind()}")
            return default
        return bool(node.value)

    def string(self, node: Node | None, path: str, default: str) -> str:
        if node is None:
            return default
        if not isinstance(node.value, str):
            self.err(node, path, f"expected a string, got {node.kind()}")
            return default
        return str(node.value)

    def name(self, node: Node | None, path: str, default: str) -> str:
        """A name used as a folder name (runs/NAME): letters, digits, '_', '.' and '-', no
        path separators, not '.' or '..' (the default is not checked: a file's stem)."""
        v = self.string(node, path, default)
        if node is not None and isinstance(node.value, str) and (
                not SIMPLE_NAME.fullmatch(v) or v in (".", "..")):
            self.err(node, path, f"{v!r} is not a simple name",
                     "use letters, digits, '_', '.' and '-' only (it names the output folder)")
            return default
        return v

    def choice(self, node: Node | None, path: str, options: Sequence[str], default: str) -> str:
        if node is None:
            return default
        v = node.value
        if not isinstance(v, str) or v not in options:
            hint = (did_you_mean(str(v), options) if isinstance(v, str) else "") or \
                f"expected one of: {', '.join(options)}"
            self.err(node, path, f"unknown value {v!r}", hint)
            return default
        return v

    def pair(self, node: Node | None, path: str, default: tuple[float, float]) -> \
            tuple[float, float]:
        if node is None:
            return default
        if not node.is_seq or len(node.value) != 2:
            self.err(node, path, f"expected a pair [a, b] of numbers, got {node.kind()}")
            return default
        a = self.number(node.value[0], f"{path}[0]", default[0])
        b = self.number(node.value[1], f"{path}[1]", default[1])
        return (a, b)

    def seq(self, node: Node | None, path: str) -> list[Node]:
        if node is None:
            return []
        if not node.is_seq:
            self.err(node, path, f"expected a list, got {node.kind()}")
            return []
        return list(node.value)


def get(node: Node | None, key: str) -> Any:
    """Child ``key`` of a mapping node, or None."""
    return None if node is None else node.get(key)
