"""The compiled network: a protocol instantiated for N vehicles over a communication graph.

This module is the single definition of the protocol semantics. The checker explores it, the
simulator's protocol runtime steps it, and exports and diagrams read it. It compiles the protocol
into integer tables; `fsmspec.semantics.kernel` flattens them into one array and executes the
successor relation below in one numba kernel, which `Network.expand_state` and the compiled checker
(`fsmspec.checks.safety`) both call.

Global state: a tuple of small integers,
    (local state of each machine ..., content of each FIFO queue ..., owner of each resource ...)
A machine's local state numbers one (control state, variable valuation, clock) triple; the clock
(`fsmspec.semantics.clocks`) has the single value 0 untimed, so that untimed it numbers (control
state, variable valuation) pairs. A queue (one per FIFO channel and directed graph edge) is numbered
through a per-channel table of its possible contents. A resource (one per vehicle and declared
resource) holds 0 when free, else the index of the owning machine plus one.

Steps (interleaving semantics, as in SPIN):
- a local step: one machine takes one transition whose trigger is available — internal, an input
  event, a timeout (untimed: whenever the machine is in a state with a timeout), or the head of a
  FIFO queue from an allowed source. Its guard holds, every resource it acquires is free, every
  resource it releases is its own, and every FIFO it sends into has room (else it is blocked);
- a rendezvous step: a local step whose transition sends over a rendezvous channel, joined with one
  matching receive transition of a machine of the destination vehicle; the sender's effects are
  applied first, then the receiver's;
- a loss step: the head message of a non-empty lossy FIFO queue is dropped;
- discrete time only, a tick step: every machine's clock advances by one (up to its cap), when no
  urgent step is enabled and some clock changes. A timeout or delayed input is available only once
  the clock allows it (`fsmspec.semantics.clocks`); a step that changes control state resets the
  machine's clock, one that stays in its control state keeps it; other steps take no time.
Assignments are applied in order; an assignment out of an int variable's range is not a step but
a violation (reported by `violation`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from fsmspec.lang.invariants import Direct, compile_invariants, holds
from fsmspec.lang.model import (
    ALL,
    ANY,
    PEER,
    SENDER,
    Acquire,
    Assign,
    Protocol,
    Release,
    Send,
    Template,
    VehicleExpr,
)
from fsmspec.semantics import kernel
from fsmspec.semantics.clocks import clock_plan, require_time
from fsmspec.semantics.kernel import ACQ, PUSH, REL
from textio.errors import Collector, Diagnostic, Location, SpecError, did_you_mean

State = bytes | tuple[int, ...]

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

    kind: str  # "local" | "rendezvous" | "loss" | "tick"
    cause: str  # "internal" | "input" | "timeout" | "receive" | "loss" | "tick"
    input: str
    moves: tuple[Move, ...]
    sent: tuple[Message, ...]
    received: tuple[Message, ...]
    lost: Message | None = None




@dataclass(frozen=True, slots=True)
class _Entry:
    """A compiled transition from one local state of one machine (receives: one per source)."""

    transition: int
    kind: int
    input: str
    signal: int          # trigger signal id (receive)
    channel: int         # trigger channel id (receive)
    source: int          # source vehicle (receive), else -1
    qslot: int           # the FIFO queue a receive reads, else -1
    head: list[int]      # head signal per queue content (FIFO receive)
    pop: list[int]       # content after popping the head (FIFO receive)
    dst_local: int
    ops: tuple[tuple, ...]  # (PUSH, slot, sig, push table) | (ACQ, slot) | (REL, slot)
    rendezvous: tuple[int, int, int] | None  # (channel, destination vehicle, signal)
    overflow: str
    urgent: bool = True  # enabled, it keeps time from passing (discrete time)


class Network:
    """Protocol × N vehicles × topology, with the successor relation."""

    def __init__(self, protocol: Protocol, graph: nx.Graph, time: str = "untimed",
                 keep: Callable[[Machine], bool] | None = None) -> None:
        """`keep`: instantiate only the machines it accepts (the link networks of
        `fsmspec.checks.compose.safety`); the state keeps every queue and resource of the graph."""
        require_time(protocol, time)
        self.protocol = protocol
        self.time = time
        self.timed = time == "discrete"
        self.graph = graph
        self.n = graph.number_of_nodes()
        if sorted(graph.nodes) != list(range(self.n)):
            raise ValueError("graph nodes must be the vehicles 0..N-1")
        self.neighbours = {v: tuple(sorted(graph.neighbors(v))) for v in range(self.n)}
        self.signals = protocol.signals
        self.channels = protocol.channels
        self._sig_id = {s: i + 1 for i, s in enumerate(self.signals)}
        self.channel_id = {c.name: i for i, c in enumerate(self.channels)}
        self.machines_at: dict[int, list[int]] = {v: [] for v in range(self.n)}
        machines = []
        for v in range(self.n):
            for t in protocol.templates:
                peers = self.neighbours[v] if t.per == "link" else (None,)
                for p in peers:
                    m = Machine(len(machines), v, t, p)
                    if keep is None or keep(m):
                        machines.append(m)
                        self.machines_at[v].append(m.index)
        self.machines: tuple[Machine, ...] = tuple(machines)
        self.machine_of = {(m.template.name, m.vehicle, m.peer): m.index for m in machines}
        self._layout()
        errors = Collector(protocol.file)
        self.attributes = self._attributes(errors)
        errors.raise_if_errors()
        tables = [self._compile_machine(m, errors) for m in self.machines]
        # An invariant that cannot be tabled here (one instance reading too many machines)
        # stops only the checks that need the invariants (`require_invariants`); its other
        # errors (a machine that does not exist here) are the file's, reported with the rest.
        # The simulator's monitor still checks such an instance, state by state (`direct`).
        inv_errors = Collector(protocol.file)
        self.direct_conjuncts: list[Direct] = []
        self.conjuncts, self.invariant_program = compile_invariants(
            self, errors, inv_errors, self.direct_conjuncts)
        errors.raise_if_errors()
        self.invariant_errors = tuple(d for d in inv_errors.items if d.severity == "error")
        # Split each machine's table: entries that can start a step, passive rendezvous
        # receives (they only join a sender's step), and out-of-range assignments.
        def part(pred) -> list[tuple[tuple[_Entry, ...], ...]]:
            return [tuple(tuple(e for e in row if pred(e)) for row in t) for t in tables]
        def passive(e: _Entry) -> bool:
            return e.kind == RECEIVE and e.qslot < 0

        self.active_rows = part(lambda e: not e.overflow and not passive(e))
        self.passive_rows = part(lambda e: not e.overflow and passive(e))
        self.overflow_rows = part(lambda e: bool(e.overflow) and not passive(e))
        self.passive_overflow_rows = part(lambda e: bool(e.overflow) and passive(e))
        self.end_states = [tuple(mi.controls[mi.split(lo)[0]] in mi.end_names
                           for lo in range(mi.size)) for mi in self.machine_info]
        info = self.machine_info
        self.after_tick = [[mi.after_tick(lo) for lo in range(mi.size)] for mi in info]
        radix = max([mi.size for mi in info] + [len(c) for c in self.queue_contents.values()]
                    + [len(self.machines) + 1])
        # States are bytes when every slot fits in one (compact and fast to hash), else tuples.
        self.pack = bytes if radix <= 256 else tuple
        self.initial_state: State = self.pack(
            [self._local_index(m, m.template.initial.name,
                               {d.name: d.init for d in m.template.variables})
             for m in self.machines] + [0] * (len(self.queues) + len(self.resource_slots)))
        self.program = kernel.Flat(self)
        try:
            self._out, self._desc = self.program.buffers()
        except MemoryError:
            raise self.too_large() from None
        self._sbuf = np.zeros(self.program.width, dtype=self.program.dtype)

    def too_large(self) -> SpecError:
        """The error for step buffers the system refuses to reserve (one row per step a state
        may have, a bound from the templates that grows as N^5 on a complete graph): a
        located error, not a MemoryError traceback."""
        flat = self.program
        need = flat.bound * flat.width * np.dtype(flat.dtype).itemsize
        return SpecError([Diagnostic(
            "error", Location("--vehicles", 1, 1), "",
            f"the network of {self.n:,} vehicles ({len(self.machines):,} machines) is too large "
            f"to compile: a state may have up to {flat.bound:,} steps, and this machine refuses "
            f"the {need / 2**30:,.1f} GiB of their buffers", "use fewer vehicles, or a sparser "
            "topology")])

    # ---- layout of the global state ---------------------------------------------------------
    def _layout(self) -> None:
        self.queues: tuple[tuple[str, int, int], ...] = tuple(
            (c.name, i, j) for c in self.channels if c.kind == "fifo"
            for i in range(self.n) for j in self.neighbours[i])
        base = len(self.machines)
        self.queue_slot = {q: base + k for k, q in enumerate(self.queues)}
        self.resource_slots: tuple[tuple[int, str], ...] = tuple(
            (v, r) for v in range(self.n) for r in self.protocol.resources)
        base += len(self.queues)
        self.resource_slot = {q: base + k for k, q in enumerate(self.resource_slots)}
        self.lossy_slots = tuple(self.queue_slot[q] for q in self.queues
                                  if self.protocol.channel(q[0]).lossy)
        self.slot_channel = {self.queue_slot[q]: self.channel_id[q[0]] for q in self.queues}
        # Queue content tables per FIFO channel: contents[c][qid] = tuple of signal ids.
        nsig = len(self.signals)
        self.queue_contents: dict[int, list[tuple[int, ...]]] = {}
        self.push_tables: dict[int, list[list[int]]] = {}
        self.pop_tables: dict[int, list[int]] = {}
        self.head_tables: dict[int, list[int]] = {}
        for c in self.channels:
            if c.kind != "fifo":
                continue
            cid = self.channel_id[c.name]
            contents = [tuple(seq) for k in range(c.capacity + 1)
                        for seq in itertools.product(range(1, nsig + 1), repeat=k)]
            where = {q: i for i, q in enumerate(contents)}
            self.queue_contents[cid] = contents
            self.push_tables[cid] = [[where.get(q + (s,), -1) for s in range(nsig + 1)]
                               for q in contents]
            self.pop_tables[cid] = [where[q[1:]] if q else 0 for q in contents]
            self.head_tables[cid] = [q[0] if q else 0 for q in contents]
        self.machine_info = [MachineInfo(m, clock_plan(self.protocol, m.template, self.time))
                       for m in self.machines]

    def _local_index(self, m: Machine, control: str, values: dict) -> int:
        return self.machine_info[m.index].index(control, values)

    # ---- compilation ------------------------------------------------------------------------
    def builtins(self, m: Machine) -> dict:
        """The names a machine's expressions read besides its variables: self, degree, N,
        peer (per link) and its vehicle's attributes."""
        b = {"self": m.vehicle, "degree": len(self.neighbours[m.vehicle]), "N": self.n,
             **self.attributes[m.vehicle]}
        if m.peer is not None:
            b["peer"] = m.peer
        return b

    def _attributes(self, errors: Collector) -> list[dict]:
        """Each vehicle's attributes (the protocol's defaults, set by the graph's nodes);
        an unknown attribute or a value outside its domain is an error where it was set."""
        decl = {a.name: a for a in self.protocol.attributes}
        locs = self.graph.graph.get("attribute_locs", {})
        for v in range(self.n):
            for name, value in self.graph.nodes[v].get("attributes", {}).items():
                loc = locs.get((v, name), Location("--attr", 1, 1))
                if name not in decl:
                    errors.error(loc, "", f"vehicle {v}: unknown attribute '{name}'",
                                 did_you_mean(name, decl) or (
                                     f"declared attributes: {', '.join(decl)}" if decl else
                                     "the protocol declares no attributes"))
                elif value not in decl[name].domain or isinstance(value, bool) != (
                        decl[name].type.kind == "bool"):
                    d = decl[name]
                    allowed = f"[{d.lo}, {d.hi}]" if d.type.kind == "int" else \
                        ", ".join(map(str, d.domain)).lower()
                    errors.error(loc, "", f"vehicle {v}: attribute '{name}' is {d.type}, "
                                 f"got {value!r}", did_you_mean(str(value), map(str, d.domain))
                                 or f"expected {allowed}")
        return [self.protocol.attribute_values(self.graph.nodes[v]) for v in range(self.n)]

    def _compile_machine(self, m: Machine, errors: Collector) -> list[list[_Entry]]:
        """Every transition of `m` from every local state, guards and assignments evaluated."""
        mi = self.machine_info[m.index]
        builtins = self.builtins(m)
        table: list[list[_Entry]] = [[] for _ in range(mi.size)]
        for tr in m.template.transitions:
            if not self._guard_can_hold(tr, builtins, mi):
                continue  # never enabled here, so a vehicle id it names need not be a neighbour
            trig = tr.trigger
            sources: tuple[int, ...] = (-1,)
            if trig.kind == "receive":
                sources = self._endpoint(m, trig.source, tr.loc, errors, "receive from")
            chan = self.channel_id.get(trig.channel, -1)
            fifo_receive = chan >= 0 and self.channels[chan].kind == "fifo"
            ci = mi.controls.index(tr.src)
            same = tr.src == tr.dst  # staying in the control state keeps the clock
            for src in sources:
                ops, rendezvous = self._compile_actions(m, tr.actions, src, errors)
                qslot = self.queue_slot[(trig.channel, src, m.vehicle)] if fifo_receive else -1
                for vi, values in enumerate(mi.valuation_list):
                    env = {**builtins, **values}
                    if trig.kind == "receive":
                        env["sender"] = src
                    outcome = self._evaluate(m, mi, tr, env)
                    if outcome is None:
                        continue
                    dst, overflow = outcome
                    for c in range(mi.clocks):
                        available, urgent = mi.plan.trigger(trig.kind, trig.name, ci, c)
                        if not available:
                            continue
                        table[mi.local(ci, vi, c)].append(_Entry(
                            tr.index, _KIND[trig.kind], trig.name,
                            self._sig_id.get(trig.name, 0), chan, src, qslot,
                            self.head_tables.get(chan, []), self.pop_tables.get(chan, []),
                            dst + (c if same else 0), ops, rendezvous, overflow, urgent))
        return table

    @staticmethod
    def _guard_can_hold(tr, builtins: dict, mi: MachineInfo) -> bool:
        """Whether the guard of `tr` holds for some valuation on this machine."""
        if tr.guard is None:
            return True
        for values in mi.valuation_list:
            try:
                if tr.guard.evaluate({**builtins, **values}):
                    return True
            except ZeroDivisionError:
                return True
        return False

    def _compile_actions(self, m: Machine, actions, sender: int, errors: Collector):
        ops: list[tuple] = []
        rendezvous = None
        for a in actions:
            if isinstance(a, Send):
                chan = self.channel_id[a.channel]
                dsts = (sender,) if a.to == SENDER else \
                    self._endpoint(m, a.to, a.loc, errors, "send to")
                sig = self._sig_id[a.signal]
                if self.channels[chan].kind == "rendezvous":
                    rendezvous = (chan, dsts[0], sig) if dsts else None
                else:
                    ops.extend((PUSH, self.queue_slot[(a.channel, m.vehicle, w)], sig,
                                self.push_tables[chan]) for w in dsts)
            elif isinstance(a, Acquire):
                ops.append((ACQ, self.resource_slot[(m.vehicle, a.resource)]))
            elif isinstance(a, Release):
                ops.append((REL, self.resource_slot[(m.vehicle, a.resource)]))
        return tuple(ops), rendezvous

    def _evaluate(self, m: Machine, mi: MachineInfo, tr, env: dict) -> tuple[int, str] | None:
        """(destination local state, overflow message) of a transition, None if its guard fails."""
        try:
            if tr.guard is not None and not tr.guard.evaluate(env):
                return None
            for a in tr.actions:
                if isinstance(a, Assign):
                    v = a.expr.evaluate(env)
                    decl = mi.decl[a.var]
                    if decl.type.kind == "int" and not decl.lo <= v <= decl.hi:
                        return 0, (f"{m.full_name}: assignment {a.var} := {a.expr.text} gives "
                                   f"{v}, outside [{decl.lo}, {decl.hi}]")
                    env[a.var] = v
        except ZeroDivisionError as exc:
            return 0, f"{m.full_name}: {exc} in transition {tr.src}->{tr.dst}"
        return mi.index(tr.dst, {k: env[k] for k in mi.decl}), ""

    def _endpoint(self, m: Machine, who: str | int, loc, errors: Collector,
                  what: str) -> tuple[int, ...]:
        if who == PEER:
            return (m.peer,)  # type: ignore[return-value]
        if who in (ANY, ALL):
            return self.neighbours[m.vehicle]
        text = str(who)
        if isinstance(who, VehicleExpr):
            try:
                who = who.evaluate(self.builtins(m))
            except ZeroDivisionError:
                errors.error(loc, f"templates.{m.template.name}", f"on vehicle {m.vehicle}, "
                             f"'{what} {text}' divides by zero")
                return ()
            text = f"{text}' (= {who})"
        else:
            text += "'"
        assert isinstance(who, int)
        if who not in self.neighbours[m.vehicle]:
            errors.error(loc, f"templates.{m.template.name}",
                         f"on vehicle {m.vehicle}, '{what} {text} names a vehicle that is not "
                         f"a neighbour (neighbours: {list(self.neighbours[m.vehicle])})",
                         "use peer/any/all, or a topology where they are linked")
            return ()
        return (who,)

    # ---- the successor relation -------------------------------------------------------------
    def successor_states(self, state: State) -> list[State]:
        """All successor states (with repetitions when two steps lead to the same state)."""
        return [s for _, s in self.expand_state(state)]

    def successors(self, state: State) -> list[tuple[Step, State]]:
        """All enabled steps with their target states, in a deterministic order."""
        return [(self._step(state, info), s) for info, s in self.expand_state(state)]

    def enabled(self, state: State) -> list[Step]:
        return [step for step, _ in self.successors(state)]

    def apply(self, state: State, step: Step) -> State:
        """The state reached by taking `step` (which must be enabled in `state`)."""
        for candidate, target in self.successors(state):
            if candidate == step:
                return target
        raise ValueError(f"step is not enabled in this state: {step}")

    def expand_state(self, state: State, rows=None, partners=None) -> list[tuple[tuple, State]]:
        """(step info, successor) pairs; the single implementation of the successor relation.

        The work is done by the compiled kernel `fsmspec.semantics.kernel.expand` (which the
        compiled checker calls too); this decodes its step descriptors into ("local", m, entry) |
        ("rv", m, entry, m2, entry2) | ("loss", slot, content). With `rows=self.overflow_rows` it
        lists the out-of-range assignments that would otherwise be enabled (trigger available, not
        blocked), which `violation` reports; with `partners=self.passive_overflow_rows`, the
        rendezvous whose receiver's assignment is.
        """
        buf, out, desc = self._sbuf, self._out, self._desc
        buf[:] = np.frombuffer(state, np.uint8) if self.pack is bytes else state
        k = kernel.expand(buf, self.program.prog, int(rows is self.overflow_rows),
                          int(partners is self.passive_overflow_rows), rows is None, out, desc)
        entries = self.program.entries
        if self.pack is bytes:
            blob, w = out[:k].tobytes(), self.program.width
            succ = [blob[i * w:(i + 1) * w] for i in range(k)]
        else:
            succ = [tuple(row) for row in out[:k].tolist()]
        result: list[tuple[tuple, State]] = []
        for (kind, m, e, m2, e2, slot), s in zip(desc[:k].tolist(), succ, strict=True):
            if kind == kernel.LOCAL:
                result.append((("local", m, entries[e]), s))
            elif kind == kernel.RV:
                result.append((("rv", m, entries[e], m2, entries[e2]), s))
            elif kind == kernel.TICK:
                result.append((("tick",), s))
            else:
                result.append((("loss", slot, state[slot]), s))
        return result

    def _step(self, state: State, info: tuple) -> Step:
        if info[0] == "tick":
            return Step("tick", "tick", "", (), (), ())
        if info[0] == "loss":
            _, slot, content = info
            chan, i, j = self.queues[slot - len(self.machines)]
            sig = self.queue_contents[self.channel_id[chan]][content][0]
            return Step("loss", "loss", "", (), (), (), Message(chan, i, j, self.signals[sig - 1]))
        parts = [(info[1], info[2])]
        if info[0] == "rv":
            parts.append((info[3], info[4]))
        moves, sent, received = [], [], []
        for m, e in parts:
            machine = self.machines[m]
            tr = machine.template.transitions[e.transition]
            moves.append(Move(m, e.transition, tr.src, tr.dst))
            if e.kind == RECEIVE:
                received.append(Message(self.channels[e.channel].name, e.source,
                                        machine.vehicle, self.signals[e.signal - 1]))
            for op in e.ops:
                if op[0] == PUSH:
                    chan, i, j = self.queues[op[1] - len(self.machines)]
                    sent.append(Message(chan, i, j, self.signals[op[2] - 1]))
            if e.rendezvous is not None:
                chan, dst, sig = e.rendezvous
                sent.append(Message(self.channels[chan].name, machine.vehicle, dst,
                                    self.signals[sig - 1]))
        first = parts[0][1]
        return Step("rendezvous" if info[0] == "rv" else "local", _CAUSE[first.kind],
                    first.input, tuple(moves), tuple(sent), tuple(received))

    # ---- predicates -------------------------------------------------------------------------
    def is_valid_end(self, state: State) -> bool:
        """Every machine rests in a state declared `end`."""
        end = self.end_states
        return all(end[m][state[m]] for m in range(len(self.machines)))

    def not_at_end(self, state: State) -> list[int]:
        """The machines that are not resting in an `end` state."""
        return [m for m in range(len(self.machines)) if not self.end_states[m][state[m]]]

    def require_invariants(self) -> None:
        """Raise the SpecError of invariant instances too large to table on this network:
        the searches and the export read the tables (the simulator's monitor, which checks
        one state at a time, evaluates those instances directly)."""
        if self.invariant_errors:
            raise SpecError(self.invariant_errors)

    def violation(self, state: State, invariants: bool = True) -> str | None:
        """A semantic error enabled in this state (an out-of-range assignment) or, with
        `invariants`, a declared invariant that fails in it; None when there is neither."""
        return self.semantic_error(state) or (self.broken_invariant(state) if invariants
                                              else None)

    def broken_invariant(self, state: State) -> str | None:
        """Which instance of a declared invariant fails in `state`, or None (the tabled ones
        first, then those too large to table, evaluated directly)."""
        failed = None
        if self.conjuncts:
            c = holds(np.frombuffer(state, np.uint8) if self.pack is bytes
                      else np.asarray(state, np.int64), self.invariant_program)
            failed = self.conjuncts[c] if c >= 0 else None
        if failed is None:
            failed = next((d.conjunct for d in self.direct_conjuncts
                           if not d.holds_in(self, state)), None)
        if failed is None:
            return None
        inv = failed.invariant
        return failed.describe() + (f": {inv.description}" if inv.description else "")

    def semantic_error(self, state: State) -> str | None:
        """An out-of-range assignment or division by zero enabled in `state`, or None."""
        enabled = self.expand_state(state, self.overflow_rows)
        if enabled:
            return enabled[0][0][2].overflow
        if any(row[state[m]] for m, row in enumerate(self.passive_overflow_rows)):
            for rows in (self.active_rows, self.overflow_rows):  # the receiver of a rendezvous
                for info, _ in self.expand_state(state, rows, self.passive_overflow_rows):
                    if info[0] == "rv":
                        return info[2].overflow or info[4].overflow
        return None

    # ---- reading a state --------------------------------------------------------------------
    def local(self, state: State, machine: int) -> tuple[str, dict]:
        """(control state, variable values) of one machine."""
        mi = self.machine_info[machine]
        ci, vi, _ = mi.split(state[machine])
        return mi.controls[ci], dict(mi.valuation_list[vi])

    def clock(self, state: State, machine: int) -> int:
        """Ticks since the machine entered its control state, up to the state's cap (0 untimed)."""
        return self.machine_info[machine].split(state[machine])[2]

    def clock_matters(self, state: State, machine: int) -> bool:
        """Whether the machine's current control state compares its clock (discrete time)."""
        mi = self.machine_info[machine]
        return mi.plan.caps[mi.split(state[machine])[0]] > 0

    def queue(self, state: State, channel: str, src: int, dst: int) -> tuple[str, ...]:
        slot = self.queue_slot[(channel, src, dst)]
        content = self.queue_contents[self.channel_id[channel]][state[slot]]
        return tuple(self.signals[s - 1] for s in content)

    def owner(self, state: State, vehicle: int, resource: str) -> int | None:
        """Index of the machine holding a vehicle's resource, or None when free."""
        o = state[self.resource_slot[(vehicle, resource)]]
        return None if o == 0 else o - 1

    def machines_of(self, vehicle: int) -> Sequence[int]:
        return tuple(self.machines_at[vehicle])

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
            **({"clocks": {m.full_name: self.clock(state, m.index) for m in self.machines
                           if self.clock_matters(state, m.index)}} if self.timed else {}),
        }


class MachineInfo:
    """Numbering of a machine's local states: control index × valuation index × clock value
    (mixed radix; one clock value untimed)."""

    def __init__(self, m: Machine, plan) -> None:
        t = m.template
        self.controls = tuple(s.name for s in t.states)
        self.decl = {d.name: d for d in t.variables}
        domains = [d.domain for d in t.variables]
        self.valuation_list = [dict(zip(self.decl, combo, strict=True))
                               for combo in itertools.product(*domains)]
        self.valuations = len(self.valuation_list)
        self._val_index = {tuple(v.values()): i for i, v in enumerate(self.valuation_list)}
        self.plan = plan
        self.clocks = plan.size
        self.size = len(self.controls) * self.valuations * self.clocks
        self.end_names = frozenset(s.name for s in t.states if s.end)

    def index(self, control: str, values: dict) -> int:
        """The local state (control, values) with clock 0."""
        key = tuple(values[k] for k in self.decl)
        return self.local(self.controls.index(control), self._val_index[key], 0)

    def local(self, control: int, valuation: int, clock: int) -> int:
        return (control * self.valuations + valuation) * self.clocks + clock

    def split(self, local: int) -> tuple[int, int, int]:
        """(control index, valuation index, clock) of a local state."""
        rest, clock = divmod(local, self.clocks)
        control, valuation = divmod(rest, self.valuations)
        return control, valuation, clock

    def after_tick(self, local: int) -> int:
        control, valuation, clock = self.split(local)
        return self.local(control, valuation, self.plan.after_tick(control, clock))


def require_machines(protocol: Protocol, graph: nx.Graph) -> None:
    """Raise SpecError when `protocol` on `graph` has no machine (every template is per link
    and the graph has no edge: N = 1, or an empty edge list): there is nothing to check,
    export or draw. (The simulator runs such a network: a lone vehicle follows its path.)"""
    if graph.number_of_edges() or any(t.per != "link" for t in protocol.templates):
        return
    t = protocol.templates[0] if protocol.templates else None
    n = graph.number_of_nodes()
    raise SpecError([Diagnostic(
        "error", t.loc if t else None, f"templates.{t.name}.per" if t else "",
        f"the network has no machine: every template is per link, and the graph of {n} "
        f"vehicle{'s' if n != 1 else ''} has no link",
        "use at least 2 vehicles" if n < 2 else "use a topology with an edge")])


def compile_network(protocol: Protocol, graph: nx.Graph, time: str = "untimed") -> Network:
    """Instantiate `protocol` on `graph` under `time` ("untimed" or "discrete", which needs the
    protocol's `time:` section); raises SpecError for topology-dependent errors.

    The first expansion loads the compiled kernel (a few tenths of a second from numba's
    cache); doing it here keeps that out of the checker's exploration time and states/s.
    """
    net = Network(protocol, graph, time)
    net.successor_states(net.initial_state)
    return net
