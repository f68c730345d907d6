"""Parsing of what the discrete-time semantics reads: the `time:` section and input delays.

`time: {tick: SECONDS}` declares the unit of the discrete clocks; `inputs:` entries may be plain
names or `{name: NAME, delay: [MIN, MAX]}` (seconds). When a tick is declared, every timeout and
delay must be a whole number of ticks, reported at its own position otherwise (docs/language.md,
section "Time"). Reads with `fsmspec.lang.reader.Reader`, as the rest of the parser does.
"""

from __future__ import annotations

import math

from fsmspec.lang.model import MAX_TICKS, InputDelay, TimeDecl
from fsmspec.lang.params import resolve, shown
from fsmspec.lang.reader import Reader
from textio.errors import quote
from textio.yamlload import Node

TIME_KEYS = ("tick",)
INPUT_KEYS = ("name", "delay")


def _number(v: object) -> bool:
    """A finite number (YAML's .nan and .inf are not durations)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def parse_time(p: Reader, node: Node | None) -> TimeDecl | None:
    """The `time:` section, or None when it is absent or invalid (errors go to `p`)."""
    if node is None:
        return None
    node = p.mapping(node, "time", "{tick: SECONDS}")  # type: ignore[assignment]
    if node is None:
        return None
    p.keys(node, TIME_KEYS, "time")
    tick = node.get("tick")
    if tick is None:
        p.err(node, "time.tick", "missing key 'tick'", "expected the clock tick in seconds, "
              "e.g. time: {tick: 1}")
        return None
    if not _number(tick.value) or tick.value <= 0:
        p.err(tick, "time.tick", f"expected a positive number of seconds, got {tick.show()}")
        return None
    return TimeDecl(float(tick.value), node.loc)


def check_multiple(p: Reader, time: TimeDecl | None, seconds: float, node: Node,
                   path: str, what: str) -> None:
    """Report `seconds` (a timeout or a delay bound) when it is not a whole number of ticks."""
    if time is None or time.ticks(seconds) is not None:
        return
    if not abs(seconds / time.tick) <= MAX_TICKS:
        p.err(node, path, f"{what} {seconds:g} s is more than {MAX_TICKS:,} ticks "
              f"(time.tick is {time.tick:g} s)", "use a shorter duration, or a longer tick")
        return
    p.err(node, path, f"{what} {seconds:g} s is not a whole number of ticks "
          f"(time.tick is {time.tick:g} s)",
          f"use a multiple of {time.tick:g}, or a smaller tick")


def parse_inputs(p: Reader, node: Node | None, time: TimeDecl | None
                 ) -> tuple[tuple[str, ...], tuple[InputDelay, ...]]:
    """Input names and declared delays from `inputs: [NAME | {name: NAME, delay: [MIN, MAX]}]`."""
    if node is None or node.value is None:
        return (), ()
    if not node.is_seq:
        p.err(node, "inputs", f"expected a list of input names, got {node.kind()}")
        return (), ()
    names: list[str] = []
    delays: list[InputDelay] = []
    for i, item in enumerate(node.value):
        path = f"inputs[{i}]"
        delay = None
        name_node: Node | None = item
        if item.is_map:
            p.keys(item, INPUT_KEYS, path)
            name_node = item.get("name")
            if name_node is None:
                p.err(item, path + ".name", "missing key 'name'",
                      "expected {name: NAME, delay: [MIN, MAX]}")
                continue
            if item.get("delay") is not None:
                delay = _delay(p, item.get("delay"), path + ".delay", time)  # type: ignore
        name = p.name(name_node, path, "input")
        if name is None:
            continue
        if name in names:
            p.err(name_node, path, f"duplicate input '{name}'")
            continue
        names.append(name)
        if delay is not None:
            delays.append(InputDelay(name, delay[0], delay[1], item.loc))
    return tuple(names), tuple(delays)


def _delay(p: Reader, node: Node, path: str, time: TimeDecl | None
           ) -> tuple[float, float] | None:
    """[MIN, MAX] seconds with 0 <= MIN <= MAX, each a whole number of ticks."""
    v = node.value
    if not node.is_seq or len(v) != 2 or not all(_number(resolve(p, x)) for x in v):
        got = node.kind() if not node.is_seq else "[" + ", ".join(shown(p, x) for x in v) + "]"
        p.err(node, path, f"expected [MIN, MAX] in seconds, got {quote(got, 80)}",
              "e.g. delay: [2, 6], or a parameter's name: delay: [0, T]")
        return None
    lo, hi = (float(resolve(p, x)) for x in v)  # type: ignore[arg-type]
    if lo < 0 or lo > hi:
        p.err(node, path, f"expected 0 <= MIN <= MAX, got [{lo:g}, {hi:g}]")
        return None
    before = len(p.out.items)
    check_multiple(p, time, lo, v[0], path + "[0]", "delay")
    check_multiple(p, time, hi, v[1], path + "[1]", "delay")
    return None if len(p.out.items) > before else (lo, hi)
