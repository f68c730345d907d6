"""Livelock checking with symmetry reduction: fair components from the orbits' graph.

The reduced search stores one representative per orbit of the valid group G
(`fsmspec.checks.symmetry.group`), as the safety check does (`fsmspec.checks.symmetry.safety`).
Fairness cannot be read off the graph of representatives: a step of machine m from a representative
may reach another representative only through a permutation that renames m. So the components are
found there and tested in the full network, one lift each:

- Q, the quotient graph: an edge r -> canon(t) for every non-loss step r -> t between
  non-progress states (G maps loss steps to loss steps, progress states to progress states).
- For a strongly connected component C of Q with an edge inside it, the states of its orbits,
  Full(C), with the full network's non-loss steps among them, split into components that G
  maps onto each other, and every state of Full(C) lies in one: lifting a cycle of Q from a
  state s gives a path s -> ... -> g(s), and repeating it with g, g^2, ... closes it. No
  step leaves a component of Full(C) for another: after s -> v, a lifted path from v back to
  the orbit of s ends in some h(s), and s -> v -> ... -> h(s) with its images under h, h^2,
  ... returns to s. Hence the states reached from any s in Full(C) within Full(C) are
  exactly s's component D, and D is fair iff every component of Full(C) is (they are images
  of one another, and weak fairness is preserved by renaming the machines). Each lift
  starts at C's first representative; the lasso's stem is a path to it from the initial
  state (the reduced path made concrete, mapped back onto the representative by an element
  of G).
- Every component of the full non-progress graph with an edge inside lies in one Full(C), so
  the network has a livelock iff the lift D of some such C is fair (`verify.liveness`: every
  agent enabled in all of D's states moves inside D).

The components of Q are tried in the order of their first-discovered representative, so the
one reported, if any, has the least breadth-first depth of all fair components (the initial
state is fixed by G): the lasso's stem is a shortest path, as in the unreduced check, and its
cycle is the one `verify.liveness.fair_lasso` finds in D. The compiled engine lists Q's edges
(8 bytes each) and lifts with a kernel; the pure engine does the same over `Network.expand_state`
(states that are tuples, and a cross-check).
As in `fsmspec.checks.liveness`, a states limit leaves the representatives stored to be searched
(a fair lift among them is a livelock), and the stored ones are searched while the
exploration goes on, at EARLY_FIRST, EARLY_FIRST * EARLY_FACTOR, ... representatives.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import NamedTuple, Protocol

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from fsmspec.checks import fairscc
from fsmspec.checks import liveness as _liveness
from fsmspec.checks import safety as fastcheck
from fsmspec.checks.liveness import (
    BYTES_PER_STATE,
    BYTES_PER_STATE_COMPILED,
    EARLY_FIRST,
    EDGE_STATES,
    STATES_LIMITS,
    EarlySearches,
    Graph,
    agents,
    check_livelock,
    info_movers,
    lasso_trace,
    memory_capped,
    progress_arrays,
    progress_table,
)
from fsmspec.checks.report import CheckReport
from fsmspec.checks.symmetry import group as _symmetry
from fsmspec.checks.symmetry.group import Symmetry, canonical, symmetry_group
from fsmspec.checks.symmetry.safety import SymmetryReport
from fsmspec.checks.unreduced import probe_limits
from fsmspec.semantics import kernel
from fsmspec.semantics.network import Network, State, require_machines
from fsmspec.semantics.trace import Trace, label_trace
from verify import Limits, Result, Stats
from verify import fastbfs as _fastbfs
from verify.bfs import Watch
from verify.fastbfs import (
    find,
    grown,
    insert,
    new_table,
    pack,
    packed_width,
    slot_bits,
    unpack,
)
from verify.jit import njit  # _nrt=False where numba has the option
from verify.jitcache import refresh
from verify.liveness import fair_lasso
from verify.memory import peak_rss

refresh(__file__, kernel.__file__, _fastbfs.__file__, fairscc.__file__, _symmetry.__file__,
        fastcheck.__file__, _liveness.__file__)

# Per representative, besides the reduced search's own bytes: Q's edges (8 bytes each, about
# 10 a state) and the component labels, with margin.
QUOTIENT_BYTES = 120
PROBE_STATES = EARLY_FIRST  # the unreduced search before the reduced one (its first early one)
LIFT_FIRST = 1 << 10  # the states a lift has room for at first (doubled as it grows)
LIFT_CHUNK = 1 << 14  # expansions of a lift between two returns to Python (limits, Ctrl-C)


@njit(cache=True, _nrt=False)
def _quotient_edges(lo, hi, n, g, sym, state, src, dst) -> int:
    """Q's edges from the representatives lo .. hi-1 of g (`fairscc.Stored`; non-progress
    ones; non-loss steps to non-progress states whose representative, by the group sym, a
    `Canon`, is among the first n stored) into src, dst (room for (hi - lo) * g.out.shape[0]);
    returns their number."""
    store, table, bits, prog, ptab, locbase = g.store, g.table, g.bits, g.prog, g.ptab, \
        g.locbase
    out, desc, packed, best = g.out, g.desc, g.packed, sym.best
    nm = prog[kernel.H_NM]
    e = 0
    for u in range(lo, hi):
        unpack(store[u], bits, state)
        if fairscc.is_progress(state, ptab, locbase, nm):
            continue
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        for i in range(k):
            if desc[i, 0] == kernel.LOSS or fairscc.is_progress(out[i], ptab, locbase, nm):
                continue
            canonical(out[i], sym.src, sym.skip, sym.owner, sym.res_base, best, sym.cand)
            w = find(store, table, packed, pack(best, bits, packed))
            if 0 <= w < n:
                src[e], dst[e] = u, w
                e += 1
    return e


DONE, BUDGET, GROW_STATES, GROW_EDGES = range(4)  # what _lift_chunk returns
COUNT, CURSOR, EDGES = range(3)  # its counters


class Lift(NamedTuple):
    """A lift's own arrays (`_lift_chunk`), rebuilt when they grow."""

    store: np.ndarray  # the full states lifted, packed, and their hash table
    table: np.ndarray
    src: np.ndarray  # the steps among them: source, target, agents
    dst: np.ndarray
    movers: np.ndarray
    enabled: np.ndarray  # enabled[k, a]: agent a takes part in some step of state k
    state: np.ndarray  # scratch: an unpacked row, a packed one, a step's agents
    packed: np.ndarray
    ag: np.ndarray


@njit(cache=True, _nrt=False)
def _lift_chunk(budget, counters, c, label, n, g, sym, lift) -> int:
    """Go on, for up to `budget` expansions, with the breadth-first lift into lift.store (a
    `Lift`; its first row: where it starts) of the full states reached by non-loss steps to
    non-progress states whose representative (by sym, a `Canon`) is one of component c's in
    g, the representatives (`fairscc.Stored`; label[w] == c, w < n). The steps among them go
    to lift.src, lift.dst, lift.movers, and lift.enabled says who is enabled where. Returns
    DONE, BUDGET, or GROW_STATES / GROW_EDGES before an expansion whose new states or steps
    might not fit (the caller grows the arrays and calls again)."""
    store, table, bits, prog, ptab, locbase = g.store, g.table, g.bits, g.prog, g.ptab, \
        g.locbase
    out, desc, packed, best = g.out, g.desc, g.packed, sym.best
    lstore, ltable, lsrc, ldst, lmov = lift.store, lift.table, lift.src, lift.dst, lift.movers
    enabled, state, lpacked, ag = lift.enabled, lift.state, lift.packed, lift.ag
    nm = prog[kernel.H_NM]
    bound = out.shape[0]
    count, cursor, e = counters[COUNT], counters[CURSOR], counters[EDGES]
    code = DONE
    done = 0
    while cursor < count:
        if done == budget:
            code = BUDGET
            break
        if _fastbfs.must_grow(count, bound, lstore, ltable):
            code = GROW_STATES
            break
        if e + bound > lsrc.shape[0]:
            code = GROW_EDGES
            break
        done += 1
        unpack(lstore[cursor], bits, state)
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        for i in range(k):
            fairscc.movers(desc, i, nm, ag)
            for a in ag:
                if a >= 0:
                    enabled[cursor, a] = True
            if desc[i, 0] == kernel.LOSS or fairscc.is_progress(out[i], ptab, locbase, nm):
                continue
            h = pack(out[i], bits, lpacked)
            v = find(lstore, ltable, lpacked, h)
            if v < 0:  # not lifted yet: is its representative one of c's?
                canonical(out[i], sym.src, sym.skip, sym.owner, sym.res_base, best, sym.cand)
                w = find(store, table, packed, pack(best, bits, packed))
                if w < 0 or w >= n or label[w] != c:
                    continue
                v = insert(lstore, ltable, count, lpacked, h)
                count += 1
            lsrc[e], ldst[e], lmov[e, 0], lmov[e, 1] = cursor, v, ag[0], ag[1]
            e += 1
        cursor += 1
    counters[COUNT], counters[CURSOR], counters[EDGES] = count, cursor, e
    return code


@dataclass(frozen=True)
class _Lifted:
    """A lifted component: its states (index 0: where the lift started), steps and who is
    enabled in each state."""

    states: int
    src: np.ndarray
    dst: np.ndarray
    movers: np.ndarray
    enabled: np.ndarray
    decode: Callable[[int], State]


class _Quotient(Protocol):
    """The reduced search's stored representatives, over either engine: Q's edges among the
    first n, the reduced path to a representative, and the lift of one of Q's components."""

    group: Symmetry

    def edges(self, n: int, watch: Watch,
              stats: Callable[[], Stats]) -> tuple[np.ndarray, np.ndarray] | Result: ...

    def path(self, k: int) -> tuple[State, ...]: ...

    def lift(self, start: State, c: int, label: np.ndarray, n: int, watch: Watch,
             stats: Callable[[], Stats]) -> _Lifted | Result: ...


class _CompiledQuotient:
    """The compiled reduced search's store (`fsmspec.checks.safety`), listed and lifted by
    kernels."""

    def __init__(self, net: Network, group: Symmetry, store, parent, table) -> None:
        self.net, self.group = net, group
        flat = net.program
        self.store, self.parent, self.table = store, parent, table
        self.bits = slot_bits(flat.radix)
        out, desc = flat.buffers()
        ptab, locbase = progress_arrays(net)
        self.graph = fairscc.Stored(store, table, self.bits, flat.prog, ptab, locbase, out,
                                    desc, np.zeros(packed_width(self.bits), np.uint8), 1)
        self.sym = group.tables(np.zeros(flat.width, np.uint8), np.zeros(flat.width, np.int64))
        self.state, self.ag = np.zeros(flat.width, np.uint8), np.zeros(2, np.int64)

    def edges(self, n, watch, stats):
        parts = []
        cap = EDGE_STATES * self.graph.out.shape[0]
        src, dst = np.empty(cap, np.int32), np.empty(cap, np.int32)
        for lo in range(0, n, EDGE_STATES):
            e = _quotient_edges(lo, min(n, lo + EDGE_STATES), n, self.graph, self.sym,
                                self.state, src, dst)
            parts.append((src[:e].copy(), dst[:e].copy()))
            if (stop := watch.poll(stats)) is not None:
                return stop
        return tuple(np.concatenate(p) for p in zip(*parts, strict=True))

    def path(self, k):
        row, out = np.zeros(self.net.program.width, np.uint8), []
        while k >= 0:
            unpack(self.store[k], self.bits, row)
            out.append(row.tobytes())
            k = int(self.parent[k])
        return tuple(reversed(out))

    def lift(self, start, c, label, n, watch, stats):
        flat, width = self.net.program, packed_width(self.bits)
        room = LIFT_FIRST + flat.bound
        lstore, ltable = np.zeros((room, width), np.uint8), new_table(room)
        edges = room * 4
        lsrc, ldst = np.empty(edges, np.int32), np.empty(edges, np.int32)
        lmov = np.empty((edges, 2), np.int32)
        enabled = np.zeros((room, agents(self.net)), np.bool_)
        _fastbfs.add(lstore, ltable, 0, _fastbfs.packed_row(start, self.bits))
        counters = np.array([1, 0, 0], np.int64)
        lift = Lift(lstore, ltable, lsrc, ldst, lmov, enabled, self.state,
                    np.zeros(width, np.uint8), self.ag)
        while (code := _lift_chunk(LIFT_CHUNK, counters, c, label, n, self.graph, self.sym,
                                   lift)) != DONE:
            count, e = int(counters[COUNT]), int(counters[EDGES])
            if code == GROW_STATES:
                room = 2 * room
                lstore, enabled = grown(lstore, count, room), grown(enabled, count, room)
                enabled[count:] = False
                ltable = new_table(room)
                _fastbfs.rehash(lstore, count, ltable)
            elif code == GROW_EDGES:
                edges = 2 * edges
                lsrc, ldst, lmov = (grown(x, e, edges) for x in (lsrc, ldst, lmov))
            lift = lift._replace(store=lstore, table=ltable, src=lsrc, dst=ldst, movers=lmov,
                                 enabled=enabled)
            if (stop := watch.poll(stats)) is not None:
                return stop
        count, e = int(counters[COUNT]), int(counters[EDGES])
        row = np.zeros(flat.width, np.uint8)

        def decode(k: int) -> bytes:
            unpack(lstore[k], self.bits, row)
            return row.tobytes()

        return _Lifted(count, lsrc[:e], ldst[:e], lmov[:e], enabled[:count], decode)


class _PythonQuotient:
    """The reduced breadth-first search itself, over `Network.expand_state` and `Symmetry.canon`."""

    def __init__(self, net: Network, group: Symmetry, limits: Limits, watch: Watch,
                 t0: float) -> None:
        self.net, self.group = net, group
        tab = progress_table(net)
        self.is_progress = lambda s: any(tab[m][s[m]] for m in range(len(net.machines)))
        start = group.canon(net.initial_state)
        self.index: dict[State, int] = {start: 0}
        self.order, self.parents = [start], [-1]
        self.full, self.transitions, self.depth = group.orbit_size(start), 0, 0
        self.stop: object = None
        self.src: list[int] = []
        self.dst: list[int] = []
        cursor, level_end = 0, 1
        while cursor < len(self.order):
            if cursor == level_end:
                self.depth, level_end = self.depth + 1, len(self.order)
            self._expand(cursor, True)
            cursor += 1
            if limits.max_states is not None and len(self.order) > limits.max_states:
                self.stop = f"max states {limits.max_states}"
                break
            if (cursor & 1023) == 0 and (stop := watch.poll(self.stats)) is not None:
                self.stop = stop
                break
        self.expanded = cursor
        self.elapsed = time.perf_counter() - t0

    def _expand(self, k: int, store: bool) -> None:
        """Q's edges from representative k (storing new representatives when `store`)."""
        s, group = self.order[k], self.group
        quiet = not self.is_progress(s)
        for info, t in self.net.expand_state(s):
            r = group.canon(t)
            if store:
                self.transitions += 1
                j = self.index.setdefault(r, len(self.order))
                if j == len(self.order):
                    self.order.append(r)
                    self.parents.append(k)
                    self.full += group.orbit_size(r)
            else:
                j = self.index.get(r, -1)
            if quiet and j >= 0 and info[0] != "loss" and not self.is_progress(t):
                self.src.append(k)
                self.dst.append(j)

    def stats(self) -> Stats:
        return Stats(len(self.order), self.transitions, self.depth, 0.0, peak_rss())

    def edges(self, n, watch, stats):
        for k in range(self.expanded, n):  # stored after a cut, not expanded yet
            self._expand(k, False)
        self.expanded = max(self.expanded, n)
        src, dst = np.array(self.src, np.int64), np.array(self.dst, np.int64)
        keep = (src < n) & (dst < n)
        return src[keep], dst[keep]

    def path(self, k):
        out = []
        while k >= 0:
            out.append(self.order[k])
            k = self.parents[k]
        return tuple(reversed(out))

    def lift(self, start, c, label, n, watch, stats):
        net, group = self.net, self.group
        index, order = {start: 0}, [start]
        src, dst, mov, enabled = [], [], [], []
        cursor = 0
        while cursor < len(order):
            here = np.zeros(agents(net), bool)
            for info, t in net.expand_state(order[cursor]):
                ag = info_movers(net, info)
                here[[a for a in ag if a >= 0]] = True
                if info[0] == "loss" or self.is_progress(t):
                    continue
                w = self.index.get(group.canon(t), -1)
                if w < 0 or w >= n or label[w] != c:
                    continue
                v = index.setdefault(t, len(order))
                if v == len(order):
                    order.append(t)
                src.append(cursor)
                dst.append(v)
                mov.append(ag)
            enabled.append(here)
            cursor += 1
            if (cursor & 1023) == 0 and (stop := watch.poll(stats)) is not None:
                return stop
        return _Lifted(len(order), np.array(src, np.int64), np.array(dst, np.int64),
                       np.array(mov, np.int64).reshape(-1, 2), np.array(enabled, bool),
                       order.__getitem__)


def _search(net: Network, q: _Quotient, n: int, cut: str, base: Stats, watch: Watch,
            t0: float, report: SymmetryReport) -> CheckReport:
    """Q's components among the first n representatives, each lifted and tested in turn (see
    the module docstring); the verdict as `fsmspec.checks.liveness` gives it."""
    props = ("livelock",)

    def stats() -> Stats:
        return Stats(n, base.transitions, base.depth, time.perf_counter() - t0, peak_rss())

    def stopped(stop) -> CheckReport:
        return CheckReport(net, "inconclusive", "livelock", "", None, stop.stats, stop.limit,
                           props, report)

    try:
        listed = q.edges(n, watch, stats)
        if not isinstance(listed, tuple):
            return stopped(listed)
        src, dst = listed
        graph = csr_matrix((np.ones(len(src), np.int8), (src, dst)), shape=(n, n))
        count, label = connected_components(graph, directed=True, connection="strong")
        label = label.astype(np.int32)
        inner = label[src] == label[dst]
        cyclic = np.zeros(count, bool)
        cyclic[label[src[inner]]] = True
        firsts = np.full(count, n, np.int64)
        np.minimum.at(firsts, label, np.arange(n))
        order = np.flatnonzero(cyclic)
        order = order[np.argsort(firsts[order])]
        lifted = 0
        for c in order:
            path = q.path(int(firsts[c]))
            d = q.lift(path[-1], int(c), label, n, watch, stats)  # from the representative
            if not isinstance(d, _Lifted):
                return stopped(d)
            lifted += d.states
            moved = np.zeros(agents(net), bool)
            moved[d.movers[d.movers >= 0]] = True
            always = d.enabled.all(axis=0)
            if not (always & ~moved).any():
                return _violated(net, d, _stem(net, q.group, path), always, cut, stats(),
                                 int(count), replace(report, lifted=lifted))
            if (stop := watch.poll(stats)) is not None:
                return stopped(stop)
    except KeyboardInterrupt:
        return CheckReport(net, "inconclusive", "livelock", "", None, stats(), "interrupted",
                           props, report)
    return replace(_liveness.livelock_report(net, cut, stats(), int(count)),
                   symmetry=replace(report, lifted=lifted))


def _stem(net: Network, group: Symmetry, path: tuple[State, ...]) -> tuple[State, ...]:
    """A path of the network from its initial state to path[-1], a representative: the
    reduced path made concrete reaches some x = g(path[-1]); its image under the element
    that maps x back is a path to the representative itself (G fixes the initial state)."""
    stem = group.concretize(net, path)
    back = next(g for g in range(group.size) if group.apply(g, stem[-1]) == path[-1])
    stem = tuple(group.apply(back, s) for s in stem)
    assert stem[0] == net.initial_state, "the group moves the initial state"
    return stem


def _violated(net: Network, d: _Lifted, stem: tuple[State, ...], always: np.ndarray, cut: str,
              stats: Stats, components: int, report: SymmetryReport) -> CheckReport:
    """The livelock found in lift d: the concrete stem to its first state, then the fair
    cycle `verify.liveness.fair_lasso` finds through every agent's service."""
    lasso = fair_lasso(0, np.arange(len(d.src)), d.src, d.dst, d.movers, agents(net),
                       [int(a) for a in np.flatnonzero(always)], np.array([-1]),
                       enabled=d.enabled)
    graph = Graph(d.states, d.src, d.dst, d.movers, np.zeros(len(d.src), bool),
                  np.zeros(0, bool), np.array([-1]), 0, d.decode)
    cycle, reason = lasso_trace(net, graph, lasso)
    head = label_trace(net, stem)
    trace = Trace(head.states + cycle.states[1:], head.steps + cycle.steps)
    found = (trace, reason, len(stem) - 1)
    return replace(_liveness.livelock_report(net, cut, stats, components, found), symmetry=report)


def check_livelock_reduced(net: Network, limits: Limits | None = None,
                           progress: Callable[[Stats], None] | None = None,
                           engine: str = "auto", probe: bool = True) -> CheckReport:
    """`fsmspec.checks.liveness.check_livelock` over the orbits of the valid symmetry group of
    `net` (see the module docstring); unreduced when the group is trivial. The statistics
    count representatives; report.symmetry gives the states they stand for and the states of
    the components lifted.

    With `probe`, the unreduced check of the first PROBE_STATES states runs first: a livelock
    near the initial state is found there in a fraction of a second, where the reduced check
    must lift the whole fair component around it (up to millions of states) before it can
    say so. Its livelock is the verdict (a lasso of the network, its statistics unreduced,
    `symmetry` None); when it finds none, the reduced check runs, its time limit counted from
    the probe's start."""
    require_machines(net.protocol, net.graph)
    t0 = time.perf_counter()
    limits = limits or Limits()
    group = symmetry_group(net)
    if group.trivial:
        report = check_livelock(net, limits, progress, engine)
        return replace(report, symmetry=SymmetryReport(group, report.stats.states))
    if probe:
        capped = probe_limits(limits, PROBE_STATES)
        most = capped.max_states
        found = check_livelock(net, capped, progress, engine)
        if found.verdict == "violated":
            reason = found.reason.partition(" (found among")[0]
            which = f"the first {most:,}" if found.stats.states >= most \
                else f"all {found.stats.states:,}"
            return replace(found, limit="", reason=f"{reason} (found by the unreduced search "
                           f"of {which} states, which runs before the reduced one)")
        if found.limit == "interrupted" or found.limit.startswith("time limit"):
            return replace(found, reason=f"in the unreduced search of the first {most:,} "
                           "states, which runs before the reduced one (its states are "
                           "counted unreduced); no cycle is reported")
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if limits.max_states is not None:
        return _check(net, group, limits, progress, compiled, t0)
    width = packed_width(slot_bits(net.program.radix)) if compiled else 0
    per_state = BYTES_PER_STATE_COMPILED + width + QUOTIENT_BYTES if compiled \
        else BYTES_PER_STATE
    return memory_capped(limits, per_state, 0.5, "representative",
                         lambda capped: _check(net, group, capped, progress, compiled, t0))


def _check(net: Network, group: Symmetry, limits: Limits, progress, compiled: bool,
           t0: float) -> CheckReport:
    watch = Watch(limits, progress, 0.5, time.perf_counter, t0)
    if not compiled:
        q = _PythonQuotient(net, group, limits, watch, t0)
        stop = q.stop
        base = replace(q.stats(), elapsed=q.elapsed)
        symrep = SymmetryReport(group, q.full, 0)
        if stop is not None and not isinstance(stop, str):
            return CheckReport(net, "inconclusive", "livelock", "", None, stop.stats,
                               stop.limit, ("livelock",), symrep)
        return _search(net, q, len(q.order), stop or "", base, watch, t0, symrep)
    full = np.zeros(1, np.int64)
    early = EarlySearches(lambda store, parent, table, k, base: _search(
        net, _CompiledQuotient(net, group, store, parent, table), k, "", base, watch, t0,
        SymmetryReport(group, int(full[0]), 0)), "representatives")
    result = fastcheck.explore_network(net, limits, progress, deadlocks=False, invariants=False,
                                       semantic=False, symmetry=group, full=full,
                                       on_stop=early.keep, on_chunk=early, started=t0)
    if early.found:
        return early.found[0]
    symrep = SymmetryReport(group, int(full[0]), 0)
    partial = result.verdict == "inconclusive"
    if partial and not result.limit.startswith(STATES_LIMITS):
        return CheckReport(net, "inconclusive", "livelock", "", None, result.stats,
                           result.limit, ("livelock",), symrep)
    last = early.last
    q = _CompiledQuotient(net, group, last["store"], last["parent"], last["table"])
    return _search(net, q, last["n"], result.limit if partial else "", result.stats, watch,
                   t0, symrep)
