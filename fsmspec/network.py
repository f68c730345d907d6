"""The compiled network: a protocol instantiated for N vehicles over a communication graph.

This module is the single definition of the protocol semantics. The checker explores it, the
simulator's protocol runtime steps it, and exports and diagrams read it.

Global state: a tuple of small integers,
    (local state of each machine ..., content of each FIFO queue ..., owner of each resource ...)
A machine's local state numbers one (control state, variable valuation) pair. A queue (one per
FIFO channel and directed graph edge) is numbered through a per-channel table of its possible
contents. A resource (one per vehicle and declared resource) holds 0 when free, else the index
of the owning machine plus one.

Steps (interleaving semantics, as in SPIN):
- a local step: one machine takes one transition whose trigger is available — internal, an input
  event, a timeout (untimed: whenever the machine is in a state with a timeout), or the head of a
  FIFO queue from an allowed source. Its guard holds, every resource it acquires is free, every
  resource it releases is its own, and every FIFO it sends into has room (else it is blocked);
- a rendezvous step: a local step whose transition sends over a rendezvous channel, joined with one
  matching receive transition of a machine of the destination vehicle; the sender's effects are
  applied first, then the receiver's;
- a loss step: the head message of a non-empty lossy FIFO queue is dropped.
Assignments are applied in order; an assignment out of an int variable's range is not a step but
a violation (reported by `violation`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import networkx as nx

from .errors import Collector
from .model import ALL, ANY, PEER, SENDER, Acquire, Assign, Protocol, Release, Send, Template

State = tuple[int, ...]

# Trigger kinds, as small ints in the compiled tables.
INTERNAL, INPUT, TIMEOUT, RECEIVE = 0, 1, 2, 3
_KIND = {"internal": INTERNAL, "input": INPUT, "timeout": TIMEOUT, "receive": RECEIVE}
_CAUSE = ("internal", "input", "timeout", "receive")


@dataclass(frozen=True)
class Machine:
    """One instance of a template: on `vehicle`, for link `peer` (per-link templates)."""

    index: int
    vehicle: int
    template: Template
    peer: int | None

    @property
    def name(self) -> str:
        suffix = f"->{self.peer}" if self.peer is not None else ""
        return f"{self.template.name}{suffix}"

    @property
    def full_name(self) -> str:
        return f"v{self.vehicle}.{self.name}"


@dataclass(frozen=True)
class Message:
    channel: str
    src: int
    dst: int
    signal: str


@dataclass(frozen=True)
class Move:
    """One machine taking one transition."""

    machine: int
    transition: int
    src: str
    dst: str


@dataclass(frozen=True)
class Step:
    """A global step, as data: who moved, why, what was sent, received or lost."""

    kind: str  # "local" | "rendezvous" | "loss"
    cause: str  # "internal" | "input" | "timeout" | "receive" | "loss"
    input: str
    moves: tuple[Move, ...]
    sent: tuple[Message, ...]
    received: tuple[Message, ...]
    lost: Message | None = None


@dataclass(frozen=True)
class _Entry:
    """A compiled transition from one local state of one machine."""

    transition: int
    kind: int
    input: str
    signal: int          # trigger signal id (receive)
    channel: int         # trigger channel id (receive)
    sources: tuple[int, ...]  # allowed source vehicles (receive)
    dst_local: int
    effects: tuple[tuple, ...]  # ("send", chan, dsts|None, sig) | ("acq", slot) | ("rel", slot)
    rendezvous: tuple | None    # (chan, dst vehicle | None for sender, sig) of the joint send
    overflow: str


class Network:
    """Protocol × N vehicles × topology, with the successor relation."""

    def __init__(self, protocol: Protocol, graph: nx.Graph) -> None:
        self.protocol = protocol
        self.graph = graph
        self.n = graph.number_of_nodes()
        if sorted(graph.nodes) != list(range(self.n)):
            raise ValueError("graph nodes must be the vehicles 0..N-1")
        self.neighbours = {v: tuple(sorted(graph.neighbors(v))) for v in range(self.n)}
        self.signals = protocol.signals
        self.channels = protocol.channels
        self._sig_id = {s: i + 1 for i, s in enumerate(self.signals)}
        self._chan_id = {c.name: i for i, c in enumerate(self.channels)}
        self._machines_at: dict[int, list[int]] = {v: [] for v in range(self.n)}
        machines = []
        for v in range(self.n):
            for t in protocol.templates:
                peers = self.neighbours[v] if t.per == "link" else (None,)
                for p in peers:
                    machines.append(Machine(len(machines), v, t, p))
                    self._machines_at[v].append(len(machines) - 1)
        self.machines: tuple[Machine, ...] = tuple(machines)
        self._layout()
        errors = Collector(protocol.file)
        self._tables = [self._compile_machine(m, errors) for m in self.machines]
        errors.raise_if_errors()
        self._end = [tuple(mi.controls[lo // mi.valuations] in mi.end_names
                           for lo in range(mi.size)) for mi in self._minfo]
        self.initial_state: State = tuple(
            [self._local_index(m, m.template.initial.name,
                               {d.name: d.init for d in m.template.variables})
             for m in self.machines] + [0] * (len(self.queues) + len(self.resource_slots)))

    # ---- layout of the global state ---------------------------------------------------------
    def _layout(self) -> None:
        self.queues: tuple[tuple[str, int, int], ...] = tuple(
            (c.name, i, j) for c in self.channels if c.kind == "fifo"
            for i in range(self.n) for j in self.neighbours[i])
        base = len(self.machines)
        self._queue_slot = {q: base + k for k, q in enumerate(self.queues)}
        self.resource_slots: tuple[tuple[int, str], ...] = tuple(
            (v, r) for v in range(self.n) for r in self.protocol.resources)
        base += len(self.queues)
        self._res_slot = {q: base + k for k, q in enumerate(self.resource_slots)}
        self._lossy_slots = tuple(self._queue_slot[q] for q in self.queues
                                  if self.protocol.channel(q[0]).lossy)
        self._slot_chan = {self._queue_slot[q]: self._chan_id[q[0]] for q in self.queues}
        # Queue content tables per FIFO channel: contents[c][qid] = tuple of signal ids.
        nsig = len(self.signals)
        self._contents: dict[int, list[tuple[int, ...]]] = {}
        self._push: dict[int, list[list[int]]] = {}
        self._pop: dict[int, list[int]] = {}
        for c in self.channels:
            if c.kind != "fifo":
                continue
            cid = self._chan_id[c.name]
            contents = [tuple(seq) for k in range(c.capacity + 1)
                        for seq in itertools.product(range(1, nsig + 1), repeat=k)]
            where = {q: i for i, q in enumerate(contents)}
            self._contents[cid] = contents
            self._push[cid] = [[where.get(q + (s,), -1) for s in range(nsig + 1)]
                               for q in contents]
            self._pop[cid] = [where[q[1:]] if q else 0 for q in contents]
        self._minfo = [_MachineInfo(m) for m in self.machines]

    def _local_index(self, m: Machine, control: str, values: dict) -> int:
        return self._minfo[m.index].index(control, values)

    # ---- compilation ------------------------------------------------------------------------
    def _compile_machine(self, m: Machine, errors: Collector) -> list[tuple[_Entry, ...]]:
        mi = self._minfo[m.index]
        t = m.template
        builtins = {"self": m.vehicle, "degree": len(self.neighbours[m.vehicle]), "N": self.n}
        if m.peer is not None:
            builtins["peer"] = m.peer
        table: list[list[_Entry]] = [[] for _ in range(mi.size)]
        for tr in t.transitions:
            sources = self._endpoint(m, tr.trigger.source, tr.loc, errors, "receive from") \
                if tr.trigger.kind == "receive" else ()
            static = []
            for a in tr.actions:
                if isinstance(a, Send):
                    dsts = None if a.to == SENDER else self._endpoint(m, a.to, a.loc, errors,
                                                                      "send to")
                    static.append(("send", self._chan_id[a.channel], dsts, self._sig_id[a.signal]))
                elif isinstance(a, Acquire):
                    static.append(("acq", self._res_slot[(m.vehicle, a.resource)]))
                elif isinstance(a, Release):
                    static.append(("rel", self._res_slot[(m.vehicle, a.resource)]))
            rendezvous = None
            fifo_effects = []
            for e in static:
                if e[0] == "send" and self.channels[e[1]].kind == "rendezvous":
                    if e[2] == ():
                        continue  # a target that is not a neighbour, reported above
                    dst = None if e[2] is None else e[2][0]
                    rendezvous = (e[1], dst, e[3])
                else:
                    fifo_effects.append(e)
            ci = mi.controls.index(tr.src)
            for vi, values in enumerate(mi.valuation_list):
                env = {**builtins, **values}
                try:
                    if tr.guard is not None and not tr.guard.evaluate(env):
                        continue
                    overflow = ""
                    for a in tr.actions:
                        if isinstance(a, Assign):
                            v = a.expr.evaluate(env)
                            decl = mi.decl[a.var]
                            if decl.type.kind == "int" and not decl.lo <= v <= decl.hi:
                                overflow = (f"{m.full_name}: assignment {a.var} := {a.expr.text} "
                                            f"gives {v}, outside [{decl.lo}, {decl.hi}]")
                                break
                            env[a.var] = v
                except ZeroDivisionError as exc:
                    overflow = f"{m.full_name}: {exc} in transition {tr.src}->{tr.dst}"
                dst = 0 if overflow else mi.index(tr.dst, {k: env[k] for k in mi.decl})
                table[ci * mi.valuations + vi].append(_Entry(
                    tr.index, _KIND[tr.trigger.kind], tr.trigger.name,
                    self._sig_id.get(tr.trigger.name, 0),
                    self._chan_id.get(tr.trigger.channel, -1), sources, dst,
                    tuple(fifo_effects), rendezvous, overflow))
        return [tuple(row) for row in table]

    def _endpoint(self, m: Machine, who: str | int, loc, errors: Collector,
                  what: str) -> tuple[int, ...]:
        if who == PEER:
            return (m.peer,)  # type: ignore[return-value]
        if who in (ANY, ALL):
            return self.neighbours[m.vehicle]
        assert isinstance(who, int)
        if who not in self.neighbours[m.vehicle]:
            errors.error(loc, f"templates.{m.template.name}",
                         f"on vehicle {m.vehicle}, '{what} {who}' names a vehicle that is not "
                         f"a neighbour (neighbours: {list(self.neighbours[m.vehicle])})",
                         "use peer/any/all, or a topology where they are linked")
            return ()
        return (who,)

    # ---- the successor relation -------------------------------------------------------------
    def successor_states(self, state: State) -> list[State]:
        """All successor states (with repetitions when two steps lead to the same state)."""
        return [s for _, s in self._expand(state)]

    def successors(self, state: State) -> list[tuple[Step, State]]:
        """All enabled steps with their target states, in a deterministic order."""
        return [(self._step(state, info), s) for info, s in self._expand(state)]

    def enabled(self, state: State) -> list[Step]:
        return [step for step, _ in self.successors(state)]

    def apply(self, state: State, step: Step) -> State:
        """The state reached by taking `step` (which must be enabled in `state`)."""
        for candidate, target in self.successors(state):
            if candidate == step:
                return target
        raise ValueError(f"step is not enabled in this state: {step}")

    def _expand(self, state: State) -> Iterator[tuple[tuple, State]]:
        tables = self._tables
        for m in range(len(self.machines)):
            for entry in tables[m][state[m]]:
                if entry.overflow:
                    continue
                if entry.kind != RECEIVE:
                    yield from self._fire(state, m, entry, None, None)
                    continue
                if self.channels[entry.channel].kind == "rendezvous":
                    continue  # passive: joins a sender's step
                v = self.machines[m].vehicle
                name = self.channels[entry.channel].name
                for src in entry.sources:
                    slot = self._queue_slot[(name, src, v)]
                    content = self._contents[entry.channel][state[slot]]
                    if content and content[0] == entry.signal:
                        yield from self._fire(state, m, entry, slot, src)
        for slot in self._lossy_slots:
            if state[slot]:
                new = list(state)
                new[slot] = self._pop[self._slot_chan[slot]][state[slot]]
                yield ("loss", slot, state[slot]), tuple(new)

    def _fire(self, state: State, m: int, entry: _Entry, slot: int | None,
              src: int | None) -> Iterator[tuple[tuple, State]]:
        new = list(state)
        if slot is not None:
            new[slot] = self._pop[entry.channel][new[slot]]
        if not self._effects(new, m, entry, src):
            return
        if entry.rendezvous is None:
            yield ("local", m, entry, src), tuple(new)
            return
        chan, dst, sig = entry.rendezvous
        if dst is None:
            dst = src
        v = self.machines[m].vehicle
        for m2 in self._machines_at[dst]:  # type: ignore[index]
            for e2 in self._tables[m2][new[m2]]:
                if (e2.kind == RECEIVE and e2.channel == chan and e2.signal == sig
                        and v in e2.sources and not e2.overflow):
                    joint = list(new)
                    if self._effects(joint, m2, e2, v):
                        yield ("rv", m, entry, src, m2, e2), tuple(joint)

    def _effects(self, new: list[int], m: int, entry: _Entry, sender: int | None) -> bool:
        """Apply a transition's local effects in place; False when it is blocked."""
        new[m] = entry.dst_local
        v = self.machines[m].vehicle
        for eff in entry.effects:
            op = eff[0]
            if op == "send":
                _, chan, dsts, sig = eff
                name = self.channels[chan].name
                for w in ((sender,) if dsts is None else dsts):
                    qslot = self._queue_slot[(name, v, w)]
                    q = self._push[chan][new[qslot]][sig]
                    if q < 0:
                        return False
                    new[qslot] = q
            elif op == "acq":
                if new[eff[1]] != 0:
                    return False
                new[eff[1]] = m + 1
            elif new[eff[1]] != m + 1:  # release of a resource this machine does not hold
                return False
            else:
                new[eff[1]] = 0
        return True

    def _step(self, state: State, info: tuple) -> Step:
        if info[0] == "loss":
            _, slot, content = info
            chan, i, j = self.queues[slot - len(self.machines)]
            sig = self._contents[self._chan_id[chan]][content][0]
            return Step("loss", "loss", "", (), (), (), Message(chan, i, j, self.signals[sig - 1]))
        moves = [(info[1], info[2], info[3])]
        if info[0] == "rv":
            moves.append((info[4], info[5], self.machines[info[1]].vehicle))
        out_moves, sent, received = [], [], []
        for m, entry, src in moves:
            machine = self.machines[m]
            tr = machine.template.transitions[entry.transition]
            out_moves.append(Move(m, entry.transition, tr.src, tr.dst))
            if entry.kind == RECEIVE:
                received.append(Message(self.channels[entry.channel].name, src, machine.vehicle,
                                        self.signals[entry.signal - 1]))
            for eff in entry.effects:
                if eff[0] == "send":
                    for w in ((src,) if eff[2] is None else eff[2]):
                        sent.append(Message(self.channels[eff[1]].name, machine.vehicle, w,
                                            self.signals[eff[3] - 1]))
            if entry.rendezvous is not None:
                chan, dst, sig = entry.rendezvous
                sent.append(Message(self.channels[chan].name, machine.vehicle,
                                    src if dst is None else dst, self.signals[sig - 1]))
        first = moves[0][1]
        return Step("rendezvous" if info[0] == "rv" else "local", _CAUSE[first.kind], first.input,
                    tuple(out_moves), tuple(sent), tuple(received))

    # ---- predicates -------------------------------------------------------------------------
    def is_valid_end(self, state: State) -> bool:
        """Every machine rests in a state declared `end`."""
        end = self._end
        return all(end[m][state[m]] for m in range(len(self.machines)))

    def not_at_end(self, state: State) -> list[int]:
        """The machines that are not resting in an `end` state."""
        return [m for m in range(len(self.machines)) if not self._end[m][state[m]]]

    def violation(self, state: State) -> str | None:
        """A semantic error enabled in this state (an out-of-range assignment), or None."""
        for m in range(len(self.machines)):
            for entry in self._tables[m][state[m]]:
                if entry.overflow and self._trigger_available(state, m, entry):
                    return entry.overflow
        return None

    def _trigger_available(self, state: State, m: int, entry: _Entry) -> bool:
        if entry.kind != RECEIVE:
            return True
        chan = self.channels[entry.channel]
        if chan.kind == "rendezvous":
            return False
        v = self.machines[m].vehicle
        for src in entry.sources:
            content = self._contents[entry.channel][state[self._queue_slot[(chan.name, src, v)]]]
            if content and content[0] == entry.signal:
                return True
        return False

    # ---- reading a state --------------------------------------------------------------------
    def local(self, state: State, machine: int) -> tuple[str, dict]:
        """(control state, variable values) of one machine."""
        mi = self._minfo[machine]
        local = state[machine]
        return mi.controls[local // mi.valuations], dict(mi.valuation_list[local % mi.valuations])

    def queue(self, state: State, channel: str, src: int, dst: int) -> tuple[str, ...]:
        slot = self._queue_slot[(channel, src, dst)]
        content = self._contents[self._chan_id[channel]][state[slot]]
        return tuple(self.signals[s - 1] for s in content)

    def owner(self, state: State, vehicle: int, resource: str) -> int | None:
        """Index of the machine holding a vehicle's resource, or None when free."""
        o = state[self._res_slot[(vehicle, resource)]]
        return None if o == 0 else o - 1

    def machines_of(self, vehicle: int) -> Sequence[int]:
        return tuple(self._machines_at[vehicle])

    def describe(self, state: State) -> dict:
        """A JSON-ready view of a global state."""
        return {
            "machines": {m.full_name: self.local(state, m.index)[0] for m in self.machines},
            "variables": {m.full_name: self.local(state, m.index)[1] for m in self.machines
                          if m.template.variables},
            "queues": {f"{c}:{i}->{j}": list(self.queue(state, c, i, j))
                       for c, i, j in self.queues if self.queue(state, c, i, j)},
            "resources": {f"v{v}.{r}": self.machines[o].name
                          for v, r in self.resource_slots
                          if (o := self.owner(state, v, r)) is not None},
        }


class _MachineInfo:
    """Numbering of a machine's local states: control index × valuation index (mixed radix)."""

    def __init__(self, m: Machine) -> None:
        t = m.template
        self.controls = tuple(s.name for s in t.states)
        self.decl = {d.name: d for d in t.variables}
        domains = [d.domain for d in t.variables]
        self.valuation_list = [dict(zip(self.decl, combo, strict=True))
                               for combo in itertools.product(*domains)]
        self.valuations = len(self.valuation_list)
        self._val_index = {tuple(v.values()): i for i, v in enumerate(self.valuation_list)}
        self.size = len(self.controls) * self.valuations
        self.end_names = frozenset(s.name for s in t.states if s.end)

    def index(self, control: str, values: dict) -> int:
        key = tuple(values[k] for k in self.decl)
        return self.controls.index(control) * self.valuations + self._val_index[key]


def compile_network(protocol: Protocol, graph: nx.Graph) -> Network:
    """Instantiate `protocol` on `graph`; raises SpecError for topology-dependent errors."""
    return Network(protocol, graph)
