"""Replay a counterexample of `fsmspec check --trace-out TRACE.json` in the simulator.

The trace names its protocol file; the scenario runs that protocol (compiled by fsmspec, the
one semantics) and :class:`TraceDirector` chooses the runtime's steps: each step of the trace
is taken as soon as the physics enables it — a receive when its packet has arrived and decoded,
a loss when the packet has arrived and did not decode, a timeout when its clock expires, an
input when the continuous layer raises it — and else is forced: a loss on a packet that did
decode, a receive of one that did not, an input not raised within ``patience`` seconds. Every
step says which. A lasso's cycle is taken ``repeats`` more times; then the run goes on freely.
Tick steps of a discrete-time trace are the passing of time, which the simulation does itself.

Before the run, :func:`fit_trace` walks the whole plan through the compiled network from its
initial state: a trace that does not fit the scenario's protocol, team or graph is a located
error (file:line:column of the trace step, exit 2), never a half-done run.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fsmspec.semantics.network import Network, Step
from fsmspec.semantics.topology import build_topology
from hybrid.comms.monitor import describe_step
from hybrid.comms.runtime import EPS, ProtocolRuntime
from hybrid.scenario.inputs import read_yaml
from hybrid.scenario.loader import Scenario
from hybrid.team.formation import Z_SN
from textio.errors import Collector, Location, SpecError
from textio.yamlload import Node

PHYSICAL, FORCED = "physical", "forced"
DEFAULT_REPEATS = 3  # a lasso's cycle is taken this many times after the trace
DEFAULT_PATIENCE = 60.0  # seconds an input of the trace is waited for before it is forced


@dataclass(frozen=True)
class TraceStep:
    """One step of the trace file (ticks left out): its number, what it does, where it is."""

    number: int
    signature: tuple
    loc: Location


@dataclass(frozen=True)
class ReplayTrace:
    """A counterexample read from `--trace-out` JSON."""

    file: str
    protocol: str
    protocol_file: str
    vehicles: int
    topology: str
    property: str
    reason: str
    steps: tuple[TraceStep, ...]
    cycle_start: int | None  # livelock: the steps numbered above it are the cycle
    locs: dict[str, Location] = field(default_factory=dict)

    @property
    def cycle(self) -> tuple[TraceStep, ...]:
        if self.cycle_start is None:
            return ()
        return tuple(s for s in self.steps if s.number > self.cycle_start)


def step_signature(net: Network, step: Step) -> tuple:
    """What a step does by vehicle, machine, state and message names (as the trace says it)."""
    def msgs(ms: tuple) -> tuple:
        return tuple((m.channel, m.src, m.dst, m.signal) for m in ms)
    moves = tuple((net.machines[mv.machine].vehicle, net.machines[mv.machine].name, mv.src,
                   mv.dst, mv.transition) for mv in step.moves)
    lost = None if step.lost is None else msgs((step.lost,))[0]
    return (step.kind, step.cause, step.input or None, moves, msgs(step.sent),
            msgs(step.received), lost)


# ---- reading the trace ------------------------------------------------------------------------
def load_trace(path: Path | str) -> ReplayTrace:
    """Read a `fsmspec check --trace-out` JSON file; raises SpecError (located) when invalid."""
    out = Collector(str(path))
    root, _ = read_yaml(path, out, "a counterexample (fsmspec check --trace-out FILE.json)")
    out.raise_if_errors()
    assert root is not None
    if not root.is_map:
        _fail(out, root.loc, "", f"expected the JSON object of `fsmspec check --trace-out "
              f"FILE.json`, got {root.kind()}")
    want = {"protocol": str, "file": str, "vehicles": int, "topology": str, "property": str,
            "counterexample": list}
    for key, kind in want.items():
        node = root.get(key)
        if node is None:
            out.error(root.loc, key, f"missing '{key}'", "write the trace with `fsmspec check "
                      "--trace-out FILE.json`")
        elif not isinstance(node.value, kind) or isinstance(node.value, bool):
            out.error(node.loc, key, f"expected {kind.__name__}, got {node.kind()}")
    out.raise_if_errors()
    cycle = root.get("cycle_start")
    cycle_start = None if cycle is None or cycle.value is None else cycle.value
    if cycle_start is not None and (not isinstance(cycle_start, int) or cycle_start < 0):
        _fail(out, cycle.loc, "cycle_start", f"expected a step number, got {cycle.kind()}")
    steps = [_trace_step(node, k, out) for k, node in enumerate(root.value["counterexample"].value)
             if k > 0]
    out.raise_if_errors()
    reason = root.get("reason")
    return ReplayTrace(
        str(path), root.value["protocol"].value, root.value["file"].value,
        root.value["vehicles"].value, root.value["topology"].value, root.value["property"].value,
        "" if reason is None else str(reason.value),
        tuple(s for s in steps if s is not None), cycle_start,
        {k: root.value[k].loc for k in want})


def _fail(out: Collector, loc: Location, path: str, message: str, hint: str = "") -> None:
    out.error(loc, path, message, hint)
    out.raise_if_errors()


def _trace_step(node: Node, k: int, out: Collector) -> TraceStep | None:
    """counterexample[k] as a TraceStep (None for a tick); errors go to ``out``."""
    where = f"counterexample[{k}]"
    try:
        d = node.plain()
        kind = d["kind"]
        if kind == "tick":
            return None

        def msg(m: dict) -> tuple:
            return (str(m["channel"]), int(m["src"]), int(m["dst"]), str(m["signal"]))
        moves = tuple((int(m["vehicle"]), str(m["machine"]), str(m["from"]), str(m["to"]),
                       int(m["transition"])) for m in d["moves"])
        sig = (kind, d["cause"], d.get("input"), moves, tuple(msg(m) for m in d["sent"]),
               tuple(msg(m) for m in d["received"]),
               None if d.get("lost") is None else msg(d["lost"]))
        return TraceStep(int(d.get("step", k)), sig, node.loc)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        out.error(node.loc, where, f"not a step of a counterexample ({type(exc).__name__}: "
                  f"{exc})", "each step has kind, cause, moves, sent, received and lost, as "
                  "`fsmspec check --trace-out FILE.json` writes them")
        return None


def trace_protocol_file(trace: ReplayTrace) -> str:
    """The trace's protocol file: as written (from the current folder), else beside the trace."""
    given = Path(trace.protocol_file)
    for candidate in (given, Path(trace.file).parent / given):
        if candidate.is_file():
            return str(candidate)
    out = Collector(trace.file)
    _fail(out, trace.locs["file"], "file", f"the trace's protocol file {given} is not found "
          f"(from here nor beside {trace.file})", "run the replay where `fsmspec check` ran")
    raise AssertionError  # pragma: no cover - _fail raises


# ---- fitting it to the scenario -----------------------------------------------------------
@dataclass(frozen=True)
class PlannedStep:
    """A step the director will take: the network's step, the trace's step, and which pass
    (0 the trace, 1.. the repetitions of a lasso's cycle)."""

    step: Step
    trace: TraceStep
    repetition: int


def fit_trace(trace: ReplayTrace, net: Network, sc: Scenario, protocol_name: str,
              repeats: int) -> tuple[PlannedStep, ...]:
    """The plan of the replay (the trace, then its cycle ``repeats`` times), walked through
    ``net`` from its initial state; raises a located SpecError where it does not fit."""
    out = Collector(trace.file)
    if protocol_name != trace.protocol:
        _fail(out, trace.locs["protocol"], "protocol", f"the trace is of protocol "
              f"'{trace.protocol}' but its file {trace.protocol_file} now defines "
              f"'{protocol_name}'", "check the protocol again and replay the new trace")
    if trace.vehicles != sc.n:
        _fail(out, trace.locs["vehicles"], "vehicles", f"the trace has {trace.vehicles} "
              f"vehicles but scenario {sc.name} has {sc.n}",
              f"give --scenario a scenario of {trace.vehicles} vehicles")
    try:
        graph = build_topology(trace.topology, trace.vehicles)
    except SpecError:
        graph = None  # a topology file of another folder: the walk below still checks the steps
    if graph is not None:
        theirs = {frozenset(e) for e in graph.edges}
        ours = {frozenset(e) for e in sc.graph.edges}
        if theirs != ours:
            def edges(es: set) -> str:
                return ", ".join(f"{min(e)}-{max(e)}" for e in sorted(es, key=sorted))
            _fail(out, trace.locs["topology"], "topology", f"the trace is on topology "
                  f"'{trace.topology}' ({edges(theirs)}) but scenario {sc.name}'s graph has "
                  f"the links {edges(ours)}", "give --scenario a scenario with the trace's graph")
    order = [(s, 0) for s in trace.steps]
    order += [(s, r) for r in range(1, repeats + 1) for s in trace.cycle]
    state, plan = net.initial_state, []
    for ts, rep in order:
        match = [(st, after) for st, after in net.successors(state)
                 if step_signature(net, st) == ts.signature]
        if not match:
            allowed = "; ".join(describe_step(net, st) for st, _ in net.successors(state)) \
                or "none (the state is a deadlock)"
            again = f" (repetition {rep} of the cycle)" if rep else ""
            _fail(out, ts.loc, f"counterexample[{ts.number}]",
                  f"step {ts.number}{again} is not a step of protocol {trace.protocol} on "
                  f"scenario {sc.name}'s team from the state before it", f"the steps there: "
                  f"{allowed}")
        step, state = match[0]
        plan.append(PlannedStep(step, ts, rep))
    return tuple(plan)


# ---- directing the runtime --------------------------------------------------------------------
@dataclass(frozen=True)
class Taken:
    """A planned step as the run took it."""

    number: int
    repetition: int
    time: float
    how: str  # PHYSICAL | FORCED
    waited_s: float
    step: str
    index: int  # the applied step's index in the run


class TraceDirector:
    """Takes the plan's steps one by one as the physics allows (see the module docstring)."""

    def __init__(self, net: Network, plan: tuple[PlannedStep, ...], patience: float) -> None:
        self.net = net
        self.plan = plan
        self.patience = patience
        self.pos = 0
        self.since = math.nan  # when the current step became the next one
        self.taken: list[Taken] = []

    @property
    def active(self) -> bool:
        return self.pos < len(self.plan)

    def next_step(self, runtime: ProtocolRuntime, t: float) -> Step | None:
        step = self.plan[self.pos].step
        due = next((d for st, d in runtime.candidates() if st == step), math.inf)
        if math.isnan(self.since):
            self.since = t
        if due < math.inf and runtime.present(step, due, t):
            how = PHYSICAL
        elif self._forceable(step, due, t):
            how = FORCED
        else:
            return None
        p = self.plan[self.pos]
        self.taken.append(Taken(p.trace.number, p.repetition, t, how, t - self.since,
                                describe_step(self.net, step), len(runtime.applied)))
        self.pos += 1
        self.since = math.nan
        return step

    def _forceable(self, step: Step, due: float, t: float) -> bool:
        if step.kind == "loss" or step.cause == "receive":
            return due <= t + EPS  # the packet has arrived: it is lost, or received, by force
        if step.cause == "timeout":
            return False  # its clock is all it waits for
        return t >= self.since + self.patience - EPS

    def next_time(self, t: float) -> float:
        step = self.plan[self.pos].step
        if step.cause in ("timeout", "receive") or step.kind == "loss" or math.isnan(self.since):
            return math.inf  # the runtime's own due times stop the physics there
        return self.since + self.patience

    def awaiting(self, awaiting: dict[str, frozenset[int]]) -> dict[str, frozenset[int]]:
        """Only the next step's input stops the physics (the others are not taken now)."""
        step = self.plan[self.pos].step
        if step.cause != "input":
            return {}
        mine = awaiting.get(step.input, frozenset()) & {step.moves[0].machine}
        return {step.input: frozenset(mine)} if mine else {}


# ---- what happened ------------------------------------------------------------------------
def replay_summary(res: object, trace: ReplayTrace, director: TraceDirector,
                   repeats: int) -> dict:
    """metrics.json's ``replay``: each planned step as taken, and the formation afterwards."""
    taken = director.taken
    net = res.net  # type: ignore[attr-defined]
    sc = res.scenario  # type: ignore[attr-defined]
    end = taken[-1].time if taken else 0.0
    last = taken[-1].index if taken else -1
    after = [a for a in res.applied if a.index > last]  # type: ignore[attr-defined]
    rendezvous = {c.name for c in net.channels if c.kind == "rendezvous"}
    exchanged: set[frozenset[int]] = set()
    for a in after:
        exchanged |= {frozenset((m.src, m.dst)) for m in a.step.sent if m.channel in rendezvous}
    links = sorted(tuple(sorted(e)) for e in sc.graph.edges)
    S = res.Z[:, :, Z_SN]  # type: ignore[attr-defined]
    spread = sc.consensus.K_sn * (S.max(axis=1) - S.min(axis=1))
    t = res.t  # type: ignore[attr-defined]
    at_end_of_trace = float(spread[min(int(np.searchsorted(t, end)), len(t) - 1)]) \
        if len(t) else None
    stuck = {net.machines[m].full_name: {"state": net.local(res.applied[-1].after, m)[0]
                                         if res.applied else None, "since": since}
             for m, since in sorted(res.blocked.items())}  # type: ignore[attr-defined]
    return {
        "trace": trace.file, "property": trace.property, "reason": trace.reason,
        "trace_steps": len(trace.steps), "cycle_steps": len(trace.cycle),
        "cycle_repeats": repeats if trace.cycle else 0,
        "completed": not director.active,
        "physical": sum(s.how == PHYSICAL for s in taken),
        "forced": sum(s.how == FORCED for s in taken),
        "steps": [dataclasses.asdict(s) for s in taken],
        "trace_end_s": end,
        # the step the monitor refused (an invariant violation reproduced), else None
        "stopped_at_step": taken[-1].number if taken and res.violation is not None  # type: ignore
        and taken[-1].index >= len(res.applied) else None,  # type: ignore[attr-defined]
        "after": {
            "protocol_steps": len(after),
            "links_exchanging": [f"{i}-{j}" for i, j in links if frozenset((i, j)) in exchanged],
            "links_never_exchanging": [f"{i}-{j}" for i, j in links
                                       if frozenset((i, j)) not in exchanged],
            "stuck_machines": stuck,
            "formation_spread_at_trace_end_m": at_end_of_trace,
            "formation_spread_at_end_m": float(spread[-1]) if len(t) else None,
            "formation_spread_max_after_m": float(spread[t >= end].max())
            if len(t) and (t >= end).any() else None,
        },
    }


def summary_lines(rep: dict) -> list[str]:
    """The replay's part of the command's summary."""
    forced = [s for s in rep["steps"] if s["how"] == FORCED]
    lines = [f"  replay of {rep['trace']} ({rep['property']}, {rep['trace_steps']} steps"
             + (f", cycle of {rep['cycle_steps']} taken {rep['cycle_repeats']} more times"
                if rep["cycle_steps"] else "") + f"): {rep['physical']} realized physically, "
             f"{rep['forced']} forced" + (" (" + ", ".join(
                 f"{s['number']}" + (f"/{s['repetition']}" if s["repetition"] else "")
                 + f" at {s['time']:.2f} s: {s['step']}" for s in forced[:6])
                 + (", ..." if len(forced) > 6 else "") + ")" if forced else "")]
    if rep["stopped_at_step"] is not None:
        lines.append(f"  the trace's step {rep['stopped_at_step']} is where the monitor stopped "
                     "the run: the violation the checker found happened in the simulation")
    if not rep["completed"]:
        lines.append(f"  the run ended before the trace did: {len(rep['steps'])} of its steps "
                     "taken")
    a = rep["after"]
    spread = "" if a["formation_spread_at_end_m"] is None else (
        f"; formation spread {a['formation_spread_at_trace_end_m']:.2f} m at the trace's end, "
        f"{a['formation_spread_at_end_m']:.2f} m at the end (max "
        f"{a['formation_spread_max_after_m']:.2f} m)")
    lines.append(f"  after the trace (t = {rep['trace_end_s']:.2f} s): {a['protocol_steps']} "
                 f"protocol steps; links exchanging again: "
                 f"{', '.join(a['links_exchanging']) or 'none'}; never again: "
                 f"{', '.join(a['links_never_exchanging']) or 'none'}{spread}")
    if a["stuck_machines"]:
        lines.append("  stuck: " + ", ".join(f"{name} in {v['state']} since {v['since']:.2f} s"
                                             for name, v in a["stuck_machines"].items()))
    return lines


@dataclass(frozen=True)
class Replay:
    """A replayed run: the simulation's result and metrics.json's ``replay`` section."""

    result: object  # SimResult
    summary: dict


def replay(trace: ReplayTrace, sc: Scenario, repeats: int = DEFAULT_REPEATS,
           patience: float = DEFAULT_PATIENCE, interruptible: bool = False) -> Replay:
    """Run scenario ``sc`` with the trace's protocol along the trace (module docstring)."""
    from hybrid.run.simulate import Simulation  # noqa: PLC0415 - numba, numpy: at run time

    sc = sc.with_overrides(protocol=trace_protocol_file(trace))
    sim = Simulation(sc)
    plan = fit_trace(trace, sim.net, sc, sim.protocol.name, repeats)
    director = TraceDirector(sim.net, plan, patience)
    sim.runtime.director = director
    res = sim.run(interruptible)
    return Replay(res, replay_summary(res, trace, director, repeats))
