"""Counterexamples for readers: a per-vehicle table and JSON of a labelled trace.

A trace from the checker is a sequence of global states; each consecutive pair is matched to the
step of the network that connects them (the first in the network's deterministic order), so the
rendering shows exactly what the successor relation did. Under discrete time a run of
consecutive ticks is one row ("ticks 3-5"), and a machine whose state compares its clock shows
it as `@ticks` (e.g. `link->1=Wait@4`).
"""

from __future__ import annotations

import textwrap

from fsmspec.semantics.network import Network, State
from fsmspec.semantics.trace import Trace, readable, vehicle_cells


def format_table(net: Network, trace: Trace, final_note: str = "",
                 cycle_start: int | None = None) -> str:
    """The trace as a text table: one row per step, one column per vehicle. With
    `cycle_start` (a lasso), a row `cycle:` shows the state after that step, where the
    cycle begins, and the last row says that the final state is that one again."""
    headers = ["step"] + [f"vehicle {v}" for v in range(net.n)]
    rows = [["init"] + [_rest(net, trace.states[0], v) for v in range(net.n)]]
    k = 0
    while k < len(trace.steps):
        if cycle_start is not None and k == cycle_start:
            rows.append(["cycle:"] + [_rest(net, trace.states[k], v) for v in range(net.n)])
        step = trace.steps[k]
        if step.kind == "tick":
            last = k
            while (last + 1 < len(trace.steps) and trace.steps[last + 1].kind == "tick"
                   and last + 1 != cycle_start):
                last += 1
            label = f"tick {k + 1}" if last == k else f"ticks {k + 1}-{last + 1}"
            rows.append([label] + [_clocks(net, trace.states[last + 1], v)
                                   for v in range(net.n)])
            k = last + 1
            continue
        cells = vehicle_cells(net, step)
        rows.append([str(k + 1)] + [cells.get(v, "") for v in range(net.n)])
        k += 1
    if cycle_start is not None:
        rows.append(["↺"] + [f"back to cycle: (steps {cycle_start + 1}..{len(trace)} repeat)"]
                    + [""] * (net.n - 1))
    else:
        rows.append(["final"] + [_rest(net, trace.states[-1], v) for v in range(net.n)])
    widths = [max(len(r[c]) for r in [headers, *rows]) for c in range(len(headers))]
    widths = [min(w, 48) for w in widths]
    lines = []
    for i, row in enumerate([headers, *rows]):
        wrapped = [wrap_words(cell, w) for cell, w in zip(row, widths, strict=True)]
        height = max(len(w) for w in wrapped)
        for h in range(height):
            lines.append(" | ".join((w[h] if h < len(w) else "").ljust(widths[c])
                                    for c, w in enumerate(wrapped)).rstrip())
        if i == 0:
            lines.append("-+-".join("-" * w for w in widths))
    text = "\n".join(lines)
    queues = net.describe(trace.states[-1])["queues"]
    if queues:
        text += "\nqueued at the end: " + ", ".join(f"{k} {v}" for k, v in queues.items())
    if final_note:
        text += "\n" + final_note
    return text


def _rest(net: Network, state: State, vehicle: int) -> str:
    parts = []
    for m in net.machines_of(vehicle):
        control, values = net.local(state, m)
        vals = ",".join(f"{k}={v}" for k, v in values.items())
        parts.append(f"{net.machines[m].name}={control}" + (f"({vals})" if vals else "")
                     + _at(net, state, m))
    return " ".join(parts)


def _at(net: Network, state: State, m: int) -> str:
    """`@ticks` for a machine whose control state compares its clock, else nothing."""
    return f"@{net.clock(state, m)}" if net.clock_matters(state, m) else ""


def _clocks(net: Network, state: State, vehicle: int) -> str:
    """The clocks that matter on one vehicle after a run of ticks."""
    return " ".join(f"{net.machines[m].name}{_at(net, state, m)}"
                    for m in net.machines_of(vehicle) if net.clock_matters(state, m))


def wrap_words(text: str, width: int) -> list[str]:
    """Lines of at most `width` characters, breaking at spaces (never at the '-' of '->');
    a longer word is cut."""
    return textwrap.wrap(text, width, break_on_hyphens=False) or [""]


def trace_json(net: Network, trace: Trace) -> list[dict]:
    """The trace as JSON-ready data: for each step, what moved, sent, received, and the state."""
    return readable(net, trace).as_json()
