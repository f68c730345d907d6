"""Runs of the network as data: the states of a counterexample and the steps between them.

A trace from the checker is a sequence of global states; each consecutive pair is matched to the
step of the network that connects them (the first in the network's deterministic order), so what
is shown of a trace is exactly what the successor relation did.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only: a trace is made without importing the network's kernel
    from fsmspec.semantics.network import Message, Network, State, Step


@dataclass(frozen=True)
class Trace:
    """A counterexample: states s0..sk and the steps between them."""

    states: tuple[State, ...]
    steps: tuple[Step, ...]

    def __len__(self) -> int:
        return len(self.steps)


def label_trace(net: Network, states: Sequence[State]) -> Trace:
    """Recover the step between each pair of consecutive states."""
    steps = []
    for a, b in zip(states, states[1:], strict=False):
        step = next((st for st, target in net.successors(a) if target == b), None)
        if step is None:
            raise ValueError("the trace does not follow the network's successor relation")
        steps.append(step)
    return Trace(tuple(states), tuple(steps))


def vehicle_cells(net: Network, step: Step) -> dict[int, str]:
    """What each vehicle did in one step: moves, sends (!), receives (?) and losses."""
    cells: dict[int, list[str]] = {}
    for mv in step.moves:
        m = net.machines[mv.machine]
        why = step.input if step.cause == "input" and mv is step.moves[0] else ""
        if step.cause == "timeout" and mv is step.moves[0]:
            why = "timeout"
        text = f"{m.name}: {mv.src}->{mv.dst}" + (f" [{why}]" if why else "")
        cells.setdefault(m.vehicle, []).append(text)
    for msg in step.received:
        cells.setdefault(msg.dst, []).append(f"?{msg.signal}<-{msg.src} ({msg.channel})")
    for msg in step.sent:
        cells.setdefault(msg.src, []).append(f"!{msg.signal}->{msg.dst} ({msg.channel})")
    if step.lost is not None:
        msg = step.lost
        cells.setdefault(msg.dst, []).append(f"lost {msg.signal} from {msg.src} ({msg.channel})")
    return {v: "; ".join(parts) for v, parts in cells.items()}


@dataclass(frozen=True)
class MachineMove:
    """One machine taking one transition, by name: `link->1: Idle->Wait`."""

    vehicle: int
    machine: str  # the machine's name on its vehicle, e.g. "link->1"
    source: str
    target: str
    transition: int  # index in its template's transition list

    def __str__(self) -> str:
        return f"v{self.vehicle}.{self.machine}: {self.source}->{self.target}"


@dataclass(frozen=True)
class ReadableStep:
    """One step of a counterexample: why it happened, who moved, what was sent, received or
    lost, each vehicle's part in words (`per_vehicle`, as the table shows it), and the global
    state after it (`state`: machines, variables, queues, resources, clocks by name)."""

    number: int
    kind: str  # "local" | "rendezvous" | "loss" | "tick"
    cause: str  # "internal" | "input" | "timeout" | "receive" | "loss" | "tick"
    input: str | None
    moves: tuple[MachineMove, ...]
    sent: tuple[Message, ...]
    received: tuple[Message, ...]
    lost: Message | None
    per_vehicle: dict[int, str] = field(default_factory=dict)
    state: dict = field(default_factory=dict)

    def __str__(self) -> str:
        if self.kind == "tick":
            return f"{self.number}: tick"
        return f"{self.number}: " + " | ".join(f"v{v} {text}"
                                               for v, text in sorted(self.per_vehicle.items()))

    def as_json(self) -> dict:
        return {"step": self.number, "kind": self.kind, "cause": self.cause, "input": self.input,
                "moves": [{"vehicle": mv.vehicle, "machine": mv.machine, "from": mv.source,
                           "to": mv.target, "transition": mv.transition} for mv in self.moves],
                "sent": [vars(msg) for msg in self.sent],
                "received": [vars(msg) for msg in self.received],
                "lost": vars(self.lost) if self.lost else None,
                "per_vehicle": {str(v): c for v, c in sorted(self.per_vehicle.items())},
                "state": self.state}


@dataclass(frozen=True)
class Counterexample:
    """A counterexample for readers: the initial state and the steps, by vehicle, machine and
    state name; for a livelock, `cycle_start` is the step after which the cycle begins (the
    steps from there repeat forever)."""

    initial: dict
    steps: tuple[ReadableStep, ...]
    cycle_start: int | None = None

    def __len__(self) -> int:
        return len(self.steps)

    def __str__(self) -> str:
        lines = [str(s) for s in self.steps]
        if self.cycle_start is not None:
            lines.insert(self.cycle_start, "cycle:")
            lines.append(f"back to the cycle (steps {self.cycle_start + 1}..{len(self.steps)} "
                         "repeat)")
        return "\n".join(lines)

    def as_json(self) -> list[dict]:
        return [{"step": 0, "state": self.initial}] + [s.as_json() for s in self.steps]


def readable(net: Network, trace: Trace, cycle_start: int | None = None) -> Counterexample:
    """`trace` of `net` with every machine, state and message named."""
    steps = []
    for k, (step, state) in enumerate(zip(trace.steps, trace.states[1:], strict=True), 1):
        moves = tuple(MachineMove(net.machines[mv.machine].vehicle, net.machines[mv.machine].name,
                                  mv.src, mv.dst, mv.transition) for mv in step.moves)
        steps.append(ReadableStep(k, step.kind, step.cause, step.input or None, moves,
                                  step.sent, step.received, step.lost,
                                  dict(sorted(vehicle_cells(net, step).items())),
                                  net.describe(state)))
    return Counterexample(net.describe(trace.states[0]), tuple(steps), cycle_start)
