"""Livelock checking: weakly fair non-progress cycles of a compiled network, with a lasso.

Semantics (docs/language.md, "Valid end states and deadlock"): a global state is a progress
state when some machine is in a control state flagged `progress: true`. The agents of weak
fairness are the machines, one *loss agent*, which moves on loss steps (enabled when some
lossy queue is non-empty), and *time*, which moves on ticks (discrete time: a cycle on which
time could pass everywhere but never does is not fair). A step involves the machines that
move in it (sender and receiver of a rendezvous), the loss agent or time; an agent is
enabled in a state when it takes part in some step enabled there. A livelock is a reachable
cycle through no progress state and no loss step on which every agent enabled in all of its
states moves somewhere (weak fairness).

When states are bytes (the compiled engine), only the states are stored, as the safety check stores
them (`fsmspec.checks.safety`), and `fsmspec.checks.fairscc` searches them for a fair component,
expanding states again instead of keeping edges (about 23 bytes a state in all); the states stored
so far are searched the same way at 65,536, 524,288, ... states, so that a livelock near the initial
state ends the check early (`EARLY_FIRST`). Otherwise, and for the link networks of
`fsmspec.checks.compose.safety`, the whole reachable graph is built — through
`Network.expand_state`, or by the same compiled search followed by a listing of every stored state's
steps and who moves on them — and handed to `verify.liveness`, which knows nothing of fsmspec. Both
report the fair component with the first-discovered state (BFS order), so the lasso's stem is a
shortest path to it, and both give the same lasso (tests/fsmspec/test_liveness.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from fsmspec.checks import fairscc
from fsmspec.checks import safety as fastcheck
from fsmspec.checks.report import CheckReport
from fsmspec.semantics import kernel
from fsmspec.semantics.network import Network, State, Step, require_machines
from fsmspec.semantics.trace import Trace
from verify import Limits, Stats
from verify import fastbfs as _fastbfs
from verify.bfs import Watch
from verify.fastbfs import (
    STATES,
    packed_width,
    slot_bits,
    unpack,
)
from verify.jitcache import refresh
from verify.liveness import fair_cycles, fair_lasso, mark_enabled
from verify.memory import over_budget, peak_rss, rss_bytes

refresh(__file__, kernel.__file__, _fastbfs.__file__, fairscc.__file__, fastcheck.__file__)

FAIRNESS = ("default", "weak")  # --fairness: is a lost message progress? (check_livelock)
EDGE_STATES = 1 << 16  # states whose steps `_graph_compiled` lists in one compiled call


@dataclass(frozen=True)
class Graph:
    """The reachable graph: states in BFS order, edges with their movers (-1: none; the loss
    agent is number len(net.machines), time the next) and whether they are loss steps."""

    states: int
    src: np.ndarray
    dst: np.ndarray
    movers: np.ndarray  # (edges, 2)
    loss: np.ndarray
    progress: np.ndarray  # per state
    parent: np.ndarray
    depth: int
    decode: Callable[[int], State]  # a state index -> the network's state


def progress_table(net: Network) -> list[tuple[bool, ...]]:
    """Per machine, per local state: whether its control state is flagged `progress`."""
    out = []
    for m, mi in zip(net.machines, net.machine_info, strict=True):
        flags = {s.name: s.progress for s in m.template.states}
        out.append(tuple(flags[mi.controls[mi.split(lo)[0]]] for lo in range(mi.size)))
    return out


@njit(cache=True)
def _progress_flags(store, n, bits, width, ptab, locbase, nm) -> np.ndarray:
    flags = np.zeros(n, np.bool_)
    row = np.zeros(width, np.uint8)
    for s in range(n):
        unpack(store[s], bits, row)
        flags[s] = fairscc.is_progress(row, ptab, locbase, nm)
    return flags


def progress_arrays(net: Network) -> tuple[np.ndarray, np.ndarray]:
    """`progress_table` flattened for the kernels: (flags, each machine's first entry)."""
    tab = progress_table(net)
    locbase = np.concatenate([[0], np.cumsum([len(t) for t in tab])]).astype(np.int64)
    return np.array([f for t in tab for f in t] or [False], np.bool_), locbase


def _graph_compiled(net: Network, limits: Limits, progress) -> tuple[Graph | None, object]:
    """The graph through the safety check's search (`fsmspec.checks.safety`, nothing checked),
    then every stored state's steps listed by `fairscc.component_edges` (in BFS order, each
    state's steps in expansion order, as `_graph_python` lists them)."""
    flat = net.program
    bits = slot_bits(flat.radix)
    out, desc = flat.buffers()
    width = packed_width(bits)
    last: dict = {}

    def keep(store, parent, table, counters) -> None:
        last.update(store=store, parent=parent, table=table, n=int(counters[STATES]))

    result = fastcheck.explore_network(net, limits, progress, deadlocks=False, invariants=False,
                                       semantic=False, on_stop=keep)
    if result.verdict == "inconclusive":
        return None, result
    store, table, n = last["store"], last["table"], last["n"]
    rindex, packed = np.zeros(n, np.int32), np.zeros(width, np.uint8)
    ptab, locbase = progress_arrays(net)
    graph = fairscc.Stored(store, table, bits, flat.prog, ptab, locbase, out, desc, packed, 1)
    parts = []
    watch = Watch(limits, progress, 0.5, time.perf_counter,
                  time.perf_counter() - result.stats.elapsed)
    try:
        for lo in range(0, n, EDGE_STATES):  # a block at a time: bounded buffers, and polls
            parts.append(fairscc.component_edges(-1, np.arange(lo, min(n, lo + EDGE_STATES)),
                                                 graph, rindex, flat.bound)[:3])
            if (stop := watch.poll(lambda: result.stats)) is not None:
                return None, stop
    except KeyboardInterrupt:
        return None, _Stop("interrupted", result.stats)
    src, dst, mov = (np.concatenate(p) for p in zip(*parts, strict=True))
    row = np.zeros(flat.width, np.uint8)

    def decode(k: int) -> bytes:
        unpack(store[k], bits, row)
        return row.tobytes()

    flags = _progress_flags(store, n, bits, flat.width, ptab, locbase, len(net.machines))
    graph = Graph(n, src, dst, mov, mov[:, 0] == len(net.machines), flags,
                  last["parent"][:n].copy(), result.stats.depth, decode)
    return graph, result


def _graph_python(net: Network, limits: Limits, progress,
                  partial: bool = False) -> tuple[Graph | None, object]:
    """The same graph through `Network.expand_state` (any states, e.g. tuples). With `partial`, a
    states limit still gives a graph: the states stored, every step among them, and the
    steps to unstored states ending in one extra progress state (index: the count stored),
    so that they count for who is enabled but belong to no cycle."""
    start = time.perf_counter()
    index: dict[State, int] = {net.initial_state: 0}
    order: list[State] = [net.initial_state]
    parent, src, dst, mov = [-1], [], [], []
    loss_agent = len(net.machines)
    tab = progress_table(net)
    depth, level_end, cursor = 0, 1, 0
    watch = Watch(limits, progress, 0.5, time.perf_counter, start)

    def stats() -> Stats:
        return Stats(len(order), len(src), depth, time.perf_counter() - start, peak_rss())

    stop = None  # set when a states limit cut the search (with `partial`: no new states)
    try:
        if (late := watch.poll(stats)) is not None:  # a limit passed already
            return None, late
        while cursor < len(order):
            if stop is None and cursor == level_end:
                depth += 1
                level_end = len(order)
            for info, succ in net.expand_state(order[cursor]):
                if stop is None:
                    j = index.setdefault(succ, len(order))
                    if j == len(order):
                        order.append(succ)
                        parent.append(cursor)
                else:  # a state not stored: the extra progress state
                    j = index.get(succ, len(order))
                src.append(cursor)
                dst.append(j)
                mov.append(info_movers(net, info))
            cursor += 1
            if (late := watch.due(stats)) is not None:  # also after a states limit: the
                return None, late  # stored states' steps are still to list (minutes at N=1000)
            if stop is None and limits.max_states is not None and len(order) > limits.max_states:
                stop = _Stop(f"max states {limits.max_states}", stats())
                if not partial:
                    return None, stop
    except KeyboardInterrupt:
        return None, _Stop("interrupted", stats())
    extra = [] if stop is None else [True]
    mov = np.array(mov, np.int32).reshape(-1, 2)
    flags = np.array([any(tab[m][s[m]] for m in range(loss_agent)) for s in order] + extra, bool)
    return Graph(len(order) + len(extra), np.array(src, np.int64), np.array(dst, np.int64), mov,
                 mov[:, 0] == loss_agent, flags, np.array(parent + [-1] * len(extra), np.int64),
                 depth, order.__getitem__), stop


def info_movers(net: Network, info: tuple) -> tuple[int, int]:
    """The agents of a step of `Network.expand_state` (-1: none), numbered as `fairscc.movers`."""
    nm = len(net.machines)
    if info[0] == "loss":
        return nm, -1
    if info[0] == "tick":
        return nm + 1, -1
    return info[1], info[3] if info[0] == "rv" else -1


@dataclass(frozen=True)
class _Stop:
    limit: str
    stats: Stats


def build_graph(net: Network, limits: Limits | None = None,
                progress: Callable[[Stats], None] | None = None,
                engine: str = "auto", partial: bool = False) -> tuple[Graph | None, object]:
    """The reachable graph of `net` (None and the stopping result when a limit was hit; with
    `partial` and the pure engine, a states limit gives the graph of the states stored, as
    `_graph_python` says, and the stopping result)."""
    limits = limits or Limits()
    if engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes)):
        return _graph_compiled(net, limits, progress)
    return _graph_python(net, limits, progress, partial)


def step_movers(net: Network, step: Step) -> frozenset[int]:
    """The agents taking part in a step (the loss agent is len(net.machines), the time agent,
    which moves on ticks, the one after it)."""
    if step.kind == "loss":
        return frozenset({len(net.machines)})
    if step.kind == "tick":
        return frozenset({time_agent(net)})
    return frozenset(mv.machine for mv in step.moves)


def time_agent(net: Network) -> int:
    """The number of the agent that moves on ticks (after the machines and the loss agent)."""
    return len(net.machines) + 1


def agents(net: Network) -> int:
    """The number of agents of weak fairness: the machines, the loss agent and time."""
    return time_agent(net) + 1


def agent_name(net: Network, agent: int) -> str:
    if agent == time_agent(net):
        return "time"
    return "the loss of messages" if agent == len(net.machines) else net.machines[agent].full_name


BYTES_PER_STATE = 600  # measured ~495 on acs ring 3 (docs/benchmarks.md, Livelock), with margin
# Besides the packed state: its parent, table slots, and the component search's arrays (4-17),
# with margin; measured 25 bytes a state in all for 10-byte states (acs ring 4), 52 for 34-byte
# ones (acs complete 6; docs/benchmarks.md).
BYTES_PER_STATE_COMPILED = 38


def memory_state_limit(per_state: int, fraction: float, memory: int) -> int:
    """How many states of `per_state` bytes fit in `fraction` of `memory` bytes."""
    return max(int(memory * fraction) // per_state, 1000)


LASSO_BYTES_PER_STEP = 96  # fair_lasso's arrays for a step of the component, with margin
SCC_CHUNK = 1 << 16  # expansions of the component search between two returns to Python
STATES_LIMITS = ("max states", "state store full")  # stops after which the stored are searched


# While the states are being stored, those stored so far are searched at 65,536, 524,288,
# 4,194,304 ... states (8 times more each time; a fair component among them is a livelock of
# the network, as after a states limit), so a livelock near the initial state is reported
# without storing the whole state space, as SPIN's nested search does; when none is found, the
# overhead is a search of at most 1/7 of the states more than the last one.
EARLY_FIRST, EARLY_FACTOR = 1 << 16, 8


class EarlySearches:
    """The `on_chunk` and `on_stop` of a compiled exploration whose stored states are searched
    for a livelock at EARLY_FIRST, EARLY_FIRST * EARLY_FACTOR, ... states (`search(store,
    parent, table, k, base)`: the report of a search of the first k, base their statistics;
    `noun`: what the reason calls them). `found` gets the first report that ends the check
    (a livelock, or a limit that passed during the search); `last`, the final arrays."""

    def __init__(self, search: Callable, noun: str) -> None:
        self.search, self.noun = search, noun
        self.checkpoint = EARLY_FIRST
        self.found: list[CheckReport] = []
        self.last: dict = {}

    def keep(self, store, parent, table, counters) -> None:
        self.last.update(store=store, parent=parent, table=table, n=int(counters[STATES]))

    def __call__(self, store, parent, table, counters) -> bool:
        n = int(counters[STATES])
        if n < self.checkpoint:
            return False
        k = self.checkpoint
        while self.checkpoint <= n:
            k, self.checkpoint = self.checkpoint, self.checkpoint * EARLY_FACTOR
        base = Stats(k, int(counters[_fastbfs.TRANSITIONS]), int(counters[_fastbfs.DEPTH]),
                     0.0, 0)
        report = self.search(store, parent, table, k, base)
        if report.verdict == "violated":
            self.found.append(replace(report, reason=report.reason + f" (found among the first "
                                      f"{k:,} {self.noun}, searched while the exploration went "
                                      "on)"))
        elif report.verdict == "inconclusive" and report.limit:  # a limit passed, or Ctrl-C
            # the states stored, not the k searched
            self.found.append(replace(report, stats=replace(report.stats, states=n)))
        return bool(self.found)


def _check_compiled(net: Network, limits: Limits, progress, t0: float,
                    weak: bool = False) -> CheckReport:
    """The livelock check without the graph: the states are stored as by the safety check,
    then searched for a fair component by `fsmspec.checks.fairscc` (see there).

    When a states limit (--max-states, the memory guard, a full store) cut the exploration,
    the states stored are searched all the same, in the graph they span (steps to unstored
    states left out): a fair component there is a livelock of the whole network (its steps
    are steps of it, and an agent counts as enabled wherever the full expansion enables it),
    so the verdict is "violated" with a genuine lasso; otherwise it stays "inconclusive",
    with the components searched counted. The same search runs on the first EARLY_FIRST,
    EARLY_FIRST * EARLY_FACTOR, ... states while the exploration goes on, and a livelock
    found there ends the check."""
    watch = Watch(limits, progress, 0.5, time.perf_counter, t0)
    early = EarlySearches(lambda store, parent, table, k, base: _search_stored(
        net, store, parent, table, k, "", base, watch, t0, weak), "states")
    result = fastcheck.explore_network(net, limits, progress, deadlocks=False, invariants=False,
                                       semantic=False, on_stop=early.keep, on_chunk=early)
    if early.found:
        return early.found[0]
    partial = result.verdict == "inconclusive"
    if partial and not result.limit.startswith(STATES_LIMITS):
        return CheckReport(net, "inconclusive", "livelock", "", None, result.stats,
                           result.limit, ("livelock",))
    last = early.last
    return _search_stored(net, last["store"], last["parent"], last["table"], last["n"],
                          result.limit if partial else "", result.stats, watch, t0, weak)


def _search_stored(net: Network, store, parent, table, n: int, cut: str, base: Stats,
                   watch: Watch, t0: float, weak: bool = False) -> CheckReport:
    """The component search over the first n states stored, and the lasso through the fair
    component it finds (`cut`: the states limit that ended the exploration, "" if none; `base`:
    the exploration's statistics). "holds" is only said when `cut` is "" and n is every
    reachable state; a search of the states stored so far asks for "violated" only."""
    flat = net.program
    bits = slot_bits(flat.radix)
    out, desc = flat.buffers()
    props = ("livelock",)
    ptab, locbase = progress_arrays(net)
    counters, arrays = fairscc.new_search(n, len(net.machines), flat.width)
    packed = np.zeros(packed_width(bits), np.uint8)
    graph = fairscc.Stored(store, table, bits, flat.prog, ptab, locbase, out, desc, packed,
                           int(not weak))

    def stats() -> Stats:
        return Stats(n, base.transitions, base.depth, time.perf_counter() - t0, peak_rss())

    try:
        while not fairscc.scc_chunk(SCC_CHUNK, counters, n, graph, arrays):
            if (stop := watch.poll(stats)) is not None:
                return CheckReport(net, "inconclusive", "livelock", "", None, stop.stats,
                                   stop.limit, props)
    except KeyboardInterrupt:
        return CheckReport(net, "inconclusive", "livelock", "", None, stats(), "interrupted",
                           props)
    components, c = int(counters[fairscc.COMPONENTS]), int(counters[fairscc.BEST_C])
    if c < 0:
        return livelock_report(net, cut, stats(), components)
    rindex = arrays.rindex
    members = np.flatnonzero(rindex == c)
    # The component's steps, EDGE_STATES states per call: who is enabled where (any step), and
    # the steps inside it (all the lasso needs), so memory and Ctrl-C wait for one call only.
    enabled = np.zeros((len(members), agents(net)), bool)
    kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    no_room = CheckReport(
        net, "inconclusive", "livelock", f"a weakly fair cycle without progress lies among the "
        f"{len(members):,} states of one component, but the lasso through it does not fit in "
        "the memory left (--max-states cuts the search sooner, --max-memory raises the limit)",
        None, stats(), over_budget(watch.memory), props, components=components)
    try:
        for a in range(0, len(members), EDGE_STATES):
            src, dst, mov, inner = fairscc.component_edges(
                c, members[a:a + EDGE_STATES], graph, rindex, flat.bound)
            mark_enabled(enabled, members, src, mov)
            kept.append((src[inner], dst[inner], mov[inner]))
            if not watch.fits():
                return no_room
    except KeyboardInterrupt:
        return CheckReport(net, "inconclusive", "livelock", "", None, stats(), "interrupted",
                           props)
    src, dst, mov = (np.concatenate(x) for x in zip(*kept, strict=True))
    if not watch.fits(LASSO_BYTES_PER_STEP * len(src)):
        return no_room
    row = np.zeros(flat.width, np.uint8)

    def decode(k: int) -> bytes:
        unpack(store[k], bits, row)
        return row.tobytes()

    lasso = fair_lasso(int(counters[fairscc.BEST]), np.arange(len(src)), src, dst, mov,
                       agents(net), [int(a) for a in np.flatnonzero(enabled.all(0))],
                       parent, enabled=enabled)
    graph = Graph(n, src, dst, mov, mov[:, 0] == len(net.machines), np.zeros(0, bool), parent,
                  base.depth, decode)
    found = (*lasso_trace(net, graph, lasso, weak), lasso.cycle_start)
    return livelock_report(net, cut, stats(), components, found)


def check_livelock(net: Network, limits: Limits | None = None,
                   progress: Callable[[Stats], None] | None = None,
                   engine: str = "auto", fairness: str = "default") -> CheckReport:
    """Search `net` for a weakly fair non-progress cycle (see the module docstring; over the
    orbits of its symmetry group: `fsmspec.checks.symmetry.livelock.check_livelock_reduced`).
    fairness: "default" (a lost message counts as progress: cycles through loss steps are
    not livelocks) or "weak" (plain weak fairness: they are, as SPIN's non-progress cycles
    with weak fairness; the loss agent must then move on the cycle where it stays enabled).

    The verdict is "violated" with a lasso as the trace (`cycle_start`: the index of the state
    where the cycle begins; the last state equals it), "holds", or "inconclusive" when a limit
    stopped the exploration and no livelock lies among the states stored (after a states
    limit they are searched all the same: `_check_compiled`, `_graph_python`).
    """
    require_machines(net.protocol, net.graph)
    if fairness not in FAIRNESS:
        raise ValueError(f"fairness must be one of {FAIRNESS}")
    weak = fairness == "weak"
    t0 = time.perf_counter()
    limits = limits or Limits()
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if limits.max_states is not None:
        return _check(net, limits, progress, engine, compiled, t0, weak)
    # No states limit: stop where the states and the component search would fill `fraction`
    # of the memory left under the limit, and search the states stored (the memory limit
    # itself would stop the search with nothing searched).
    width = packed_width(slot_bits(net.program.radix)) if compiled else 0
    per_state, fraction = (BYTES_PER_STATE_COMPILED + width, 0.75) if compiled \
        else (BYTES_PER_STATE, 0.5)
    return memory_capped(limits, per_state, fraction, "state",
                         lambda capped: _check(net, capped, progress, engine, compiled, t0,
                                               weak))


def memory_capped(limits: Limits, per_state: int, fraction: float, unit: str,
                  run: Callable[[Limits], CheckReport]) -> CheckReport:
    """run(limits) with a states cap where `per_state` bytes a `unit` would fill `fraction` of
    the memory left under the limit; the report says where the cap came from."""
    memory = max(limits.memory - rss_bytes(), 0)
    cap = memory_state_limit(per_state, fraction, memory)
    report = run(replace(limits, max_states=cap))
    said, says = f"max states {cap}", (
        f"memory's states cap {cap:,} ({fraction:.0%} of the {memory / 2**20:,.0f} MiB left "
        f"under the memory limit, at {per_state} bytes a {unit})")
    return replace(report, limit=report.limit.replace(said, says),
                   reason=report.reason.replace(said, says))


def _check(net: Network, limits: Limits, progress: Callable[[Stats], None] | None,
           engine: str, compiled: bool, t0: float, weak: bool = False) -> CheckReport:
    if compiled:
        return _check_compiled(net, limits, progress, t0, weak)
    graph, stop = build_graph(net, limits, progress, engine, partial=True)
    if graph is None:
        return CheckReport(net, "inconclusive", "livelock", "", None, stop.stats, stop.limit,
                           ("livelock",))
    found = fair_cycles(graph.states, graph.src, graph.dst, graph.movers, agents(net),
                        graph.progress, np.zeros_like(graph.loss) if weak else graph.loss,
                        graph.parent)
    # After a states limit: counts as at the cut, less the extra state standing for the rest.
    states, edges = (graph.states, len(graph.src)) if stop is None else \
        (graph.states - 1, stop.stats.transitions)
    components = found.components - (stop is not None)
    stats = Stats(states, edges, graph.depth, time.perf_counter() - t0, peak_rss())
    cut = "" if stop is None else stop.limit
    if found.lasso is None:
        return livelock_report(net, cut, stats, components)
    return livelock_report(net, cut, stats, components, (
        *lasso_trace(net, graph, found.lasso, weak), found.lasso.cycle_start))


def livelock_report(net: Network, cut: str, stats: Stats, components: int,
            found: tuple | None = None) -> CheckReport:
    """The verdict of a finished component search, either engine: `found` is (trace, reason,
    cycle start) of the livelock, or None; `cut` the states limit that stopped the
    exploration ("" when none), after which finding none is inconclusive."""
    if found is None:
        return CheckReport(net, "inconclusive" if cut else "holds", "livelock", "", None,
                           stats, cut, ("livelock",), components=components)
    trace, reason, start = found
    if cut:
        reason += f" (found among the {stats.states:,} states stored before the {cut})"
    return CheckReport(net, "violated", "livelock", reason, trace, stats, cut, ("livelock",),
                       cycle_start=start, components=components)


def lasso_trace(net: Network, graph: Graph, lasso, weak: bool = False) -> tuple[Trace, str]:
    """The lasso as a trace of `net` (each edge matched to its step, movers included), and
    the reason a report gives."""
    states = tuple(graph.decode(k) for k in lasso.states)
    steps = []
    for a, b, e in zip(states, states[1:], lasso.edges, strict=False):
        want = None if e < 0 else frozenset(int(x) for x in graph.movers[e] if x >= 0)
        steps.append(next(st for st, t in net.successors(a)
                          if t == b and (want is None or step_movers(net, st) == want)))
    cycling = sorted(set().union(*(step_movers(net, s) for s in steps[lasso.cycle_start:]))
                     - {time_agent(net)})  # time passing is no machine's doing
    reason = ("a weakly fair cycle without progress: " +
              ", ".join(agent_name(net, a) for a in cycling) + " move forever, no machine "
              "reaches a progress state" + ("" if weak else " and no message is lost"))
    return Trace(states, tuple(steps)), reason
