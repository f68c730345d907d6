"""Protocol runtime: steps the compiled network in simulated time, driven by the world.

The runtime holds the network's global state plus what the untimed semantics leaves out:
per-machine entry times (timeouts expire ``timeout`` seconds after a machine entered its
control state; self-loops keep the timer) and one in-flight packet per FIFO message (arrival
time and whether the medium delivers it). At a step boundary :meth:`ProtocolRuntime.resolve`
repeatedly takes ``net.successors(state)``, keeps the steps whose cause is present now

* internal: always;  input: asked from the world (estimator threshold, optical ``aligned``);
* timeout: the machine's deadline has passed;
* receive: the queue head's packet has arrived and was delivered;
* loss: the queue head's packet has arrived and was not delivered (lossy channels only), or
  it was delivered but has waited ``expiry`` seconds unconsumed (the receiving modem discards
  it; the network's lossy channel allows this loss at any time),

chooses one (the only one, else uniformly with the seeded RNG), applies it with
``net.apply`` and has the monitor check it, until none is present. It then reports which
inputs are awaited and the next time a cause appears, so the continuous layer can run
uninterrupted until then. While a :class:`Director` is active (``hybrid replay``: a
counterexample's steps, walked through the same network beforehand) it chooses the steps
instead, and says which inputs it waits for and when it wants the physics stopped.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import Protocol as TypingProtocol

import numpy as np

from fsmspec.semantics.network import Message, Network, State, Step
from hybrid.comms.envelope import Envelope
from hybrid.comms.monitor import Monitor, MonitorViolation, Violation, describe_step

EPS = 1e-9


@dataclass(frozen=True, eq=False)
class Packet:
    """A FIFO message in flight: when it is complete at the receiver, and the world's handle.

    Whether it decodes is asked from the world at arrival (``World.delivered``), when every
    transmission that could overlap it is known; ``reliable`` packets always decode.
    """

    arrive: float
    token: object = None
    reliable: bool = False
    sent: float = math.nan  # set by the runtime: when the protocol step sent it


@dataclass(frozen=True)
class Applied:
    """One applied global step (for events.jsonl and the tests)."""

    index: int
    time: float
    step: Step
    after: State


class World(TypingProtocol):
    """What the runtime asks of the continuous layer."""

    def input_present(self, machine: int, name: str, t: float) -> bool: ...

    def transmit(self, msg: Message, t: float) -> Packet: ...

    def delivered(self, packet: Packet) -> bool: ...

    def on_step(self, step: Step, t: float) -> None: ...


@dataclass(frozen=True)
class Outlook:
    """After a resolution: awaited inputs per machine and the next time a cause appears."""

    awaiting: dict[str, frozenset[int]]
    next_time: float


class Director(TypingProtocol):
    """Chooses the steps instead of the runtime while it is ``active`` (a replayed trace,
    hybrid/run/replay.py): the step to take now or None, the next time it wants a stop, and
    which awaited inputs it listens to."""

    active: bool

    def next_step(self, runtime: ProtocolRuntime, t: float) -> Step | None: ...

    def next_time(self, t: float) -> float: ...

    def awaiting(self, awaiting: dict[str, frozenset[int]]) -> dict[str, frozenset[int]]: ...


class ProtocolRuntime:
    """The protocol half of the hybrid simulation (see the module docstring)."""

    def __init__(self, net: Network, world: World, rng: np.random.Generator,
                 monitor: Monitor | None = None, max_steps_per_instant: int | None = None,
                 expiry: float | None = None, envelope: Envelope | None = None):
        self.net = net
        self.envelope = envelope  # checks the declared timing (hybrid/comms/envelope.py)
        self.expiry = math.inf if expiry is None else expiry
        self.world = world
        self.rng = rng
        self.monitor = Monitor(net) if monitor is None else monitor
        self.state: State = net.initial_state
        self.entered = [0.0] * len(net.machines)
        self.timeouts = [{s.name: s.timeout for s in m.template.states} for m in net.machines]
        self.fifo = {c.name for c in net.channels if c.kind == "fifo"}
        self.lossy = {c.name for c in net.channels if c.kind == "fifo" and c.lossy}
        self.in_flight: dict[tuple[str, int, int], deque[Packet]] = {
            q: deque() for q in net.queues}
        self.applied: list[Applied] = []
        self.max_steps = max_steps_per_instant or 20 * len(net.machines) + 100
        self.version = 0
        self._t = 0.0
        self.director: Director | None = None  # set by a replay before the run
        self._refresh()

    # ---- presence of causes ---------------------------------------------------------------
    def _head(self, msg: Message) -> Packet | None:
        q = self.in_flight[(msg.channel, msg.src, msg.dst)]
        return q[0] if q else None

    def _refresh(self) -> None:
        """Successors of the current state, each with the earliest time its cause can appear."""
        self._succ = self.net.successors(self.state)
        self.version += 1
        cands: list[tuple[Step, float]] = []
        awaiting: dict[str, set[int]] = {}
        for st, _ in self._succ:
            due = -math.inf
            if st.kind == "loss":
                assert st.lost is not None
                head = self._head(st.lost)
                due = math.inf if head is None else head.arrive
            elif st.cause == "input":
                awaiting.setdefault(st.input, set()).add(st.moves[0].machine)
            elif st.cause == "timeout":
                due = self.deadline(st.moves[0].machine)
            elif st.cause == "receive":
                head = self._head(st.received[0]) if st.received[0].channel in self.fifo \
                    else None
                due = math.inf if head is None else head.arrive
            if due < math.inf:
                cands.append((st, due))
        dues = [d for _, d in cands if d > -math.inf]
        for q in self.in_flight.values():
            if q:
                dues += [q[0].arrive, q[0].arrive + self.expiry]
        self._cands = cands
        self._dues = sorted(d for d in dues if d < math.inf)
        self._awaiting = {k: frozenset(v) for k, v in awaiting.items()}
        if self.envelope is not None:
            self.envelope.enabled(self._t, self._succ)

    def _present(self, step: Step, due: float, t: float) -> bool:
        if due > t + EPS:
            return False
        if step.kind == "loss":
            head = self._head(step.lost)  # type: ignore[arg-type]
            assert head is not None
            return not self._ok(head) or head.arrive + self.expiry <= t + EPS
        cause = step.cause
        if cause == "input":
            return self.world.input_present(step.moves[0].machine, step.input, t)
        if cause == "receive":
            head = self._head(step.received[0])
            assert head is not None
            return self._ok(head)
        return True  # internal, or a timeout that is due

    def candidates(self) -> list[tuple[Step, float]]:
        """The enabled steps that can happen, each with the earliest time its cause appears
        (-inf: inputs and internal steps, present whenever the world says so)."""
        return list(self._cands)

    def present(self, step: Step, due: float, t: float) -> bool:
        """Whether the cause of candidate ``step`` (due at ``due``) is present at time t."""
        return self._present(step, due, t)

    def _ok(self, packet: Packet) -> bool:
        return packet.reliable or self.world.delivered(packet)

    def deadline(self, m: int) -> float:
        """Time at which machine m's current state times out (inf without a timeout)."""
        control, _ = self.net.local(self.state, m)
        tmo = self.timeouts[m][control]
        return math.inf if tmo is None else self.entered[m] + tmo

    # ---- resolution -------------------------------------------------------------------------
    def resolve(self, t: float) -> list[Applied]:
        """Fire every present step at time t (deterministic given the RNG); see module doc."""
        done: list[Applied] = []
        for _ in range(self.max_steps):
            if self.director is not None and self.director.active:
                chosen = self.director.next_step(self, t)
                if chosen is None:
                    return done
                done.append(self._take(chosen, t))
                continue
            present = [st for st, due in self._cands if self._present(st, due, t)]
            if not present:
                return done
            k = 0 if len(present) == 1 else int(self.rng.integers(len(present)))
            done.append(self._take(present[k], t))
        self._zeno(t)
        return done  # pragma: no cover - _zeno raises

    def _take(self, step: Step, t: float) -> Applied:
        before = self.state
        after = self.net.apply(before, step)
        self.monitor.check_step(t, before, step, after)
        if self.envelope is not None:
            heads = [(msg, pkt.sent, pkt.arrive) for msg in step.received
                     if msg.channel in self.fifo
                     for pkt in (self.in_flight[(msg.channel, msg.src, msg.dst)][0],)]
            self.envelope.observe(t, len(self.applied), step, self.entered, self._succ, heads)
        self.state = after
        self._t = t
        for mv in step.moves:
            if mv.src != mv.dst:
                self.entered[mv.machine] = t
        for msg in step.received:
            if msg.channel in self.fifo:
                self.in_flight[(msg.channel, msg.src, msg.dst)].popleft()
        if step.lost is not None:
            self.in_flight[(step.lost.channel, step.lost.src, step.lost.dst)].popleft()
        for msg in step.sent:
            if msg.channel in self.fifo:
                pkt = self.world.transmit(msg, t)
                reliable = pkt.reliable or msg.channel not in self.lossy  # the medium retries
                pkt = dataclasses.replace(pkt, reliable=reliable, sent=t)
                self.in_flight[(msg.channel, msg.src, msg.dst)].append(pkt)
        self.monitor.check_queues(t, after, self.in_flight)
        self.world.on_step(step, t)
        applied = Applied(len(self.applied), t, step, after)
        self.applied.append(applied)
        self._refresh()
        return applied

    def _zeno(self, t: float) -> None:
        last = self.applied[-1].step if self.applied else None
        raise MonitorViolation(Violation(
            t, "zeno", f"more than {self.max_steps} discrete steps at one instant "
            "(a cycle of steps that takes no time)",
            describe_step(self.net, last) if last else "", self.net.describe(self.state)))

    def outlook(self, t: float) -> Outlook:
        """Awaited inputs (machine sets by input name) and the next future cause time.

        Arrivals count for every queue head (a conservative bound: a stop too many is harmless).
        """
        nxt = next((d for d in self._dues if d > t + EPS), math.inf)
        if self.director is not None and self.director.active:
            return Outlook(self.director.awaiting(self._awaiting),
                           min(nxt, self.director.next_time(t)))
        return Outlook(self._awaiting, nxt)

    def blocked(self) -> list[int]:
        """Machines outside an end state with no enabled step (loss steps aside)."""
        moving = {mv.machine for st, _ in self._succ for mv in st.moves}
        return [m for m in self.net.not_at_end(self.state) if m not in moving]

    # ---- reading ------------------------------------------------------------------------------
    def control(self, m: int) -> str:
        return self.net.local(self.state, m)[0]

    def owner(self, vehicle: int, resource: str) -> int | None:
        return self.net.owner(self.state, vehicle, resource)
