"""Weakly fair non-progress cycles of a compiled network, without storing its edges.

`fsmspec.checks.liveness` defines what a livelock is (its docstring) and, for explicit graphs,
finds one through `verify.liveness`: every edge is kept, about 200 bytes a state. Here the
states alone are stored (`verify.fastbfs`, as the safety check stores them), and the graph
restricted to non-progress states and non-loss steps is searched for strongly connected
components by Pearce's space-efficient variant of Tarjan's algorithm (one int32 per state,
`rindex`, that is first a DFS number, then a component number), re-expanding a state through
`kernel.expand` each time the search returns to it, and looking successors up in the state
table. A component is examined when it is done: its states are expanded once more to learn
which agents are enabled in all of them and which move on its inner steps. About 20 bytes a
state more than the safety check, and each state expanded two to three times.

The fair component reported is the one with the first-discovered state (BFS order), as
`verify.liveness.fair_cycles` reports it, and its edges are listed in the same order, so the
lasso is the one the explicit graph gives.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fsmspec.semantics import kernel
from verify import fastbfs as _fastbfs
from verify.fastbfs import find, pack, unpack
from verify.jit import njit  # _nrt=False where numba has the option
from verify.jitcache import refresh

refresh(__file__, kernel.__file__, _fastbfs.__file__)

ROOT, SELF = np.uint8(1), np.uint8(2)  # frame flags: still a root; has a non-loss self-loop
NOT_ROOT = np.uint8(0xFE)


class Stored(NamedTuple):
    """The stored states a kernel searches, and what re-expanding them takes."""

    store: np.ndarray  # the packed rows and their hash table (`verify.fastbfs`)
    table: np.ndarray
    bits: np.ndarray  # the packing layout (`verify.fastbfs.slot_bits`)
    prog: np.ndarray  # the network (`fsmspec.semantics.kernel`)
    ptab: np.ndarray  # the progress flags (`fsmspec.checks.liveness.progress_arrays`)
    locbase: np.ndarray
    out: np.ndarray  # scratch: the successor rows and steps `kernel.expand` writes,
    desc: np.ndarray
    packed: np.ndarray  # and one packed row
    loss_progress: int  # 1: a loss step counts as progress (left out of cycles); 0: weak


class SccArrays(NamedTuple):
    """The arrays of a component search (`new_search`) besides its counters."""

    rindex: np.ndarray  # per state: 0 unvisited, then its DFS number, then its component
    fstate: np.ndarray  # the DFS path: state, next step to follow, flags (ROOT, SELF)
    fnext: np.ndarray
    fflag: np.ndarray
    stack: np.ndarray  # Pearce's S
    state: np.ndarray  # scratch: an unpacked row,
    always: np.ndarray  # agents enabled in every state of the component examined,
    moved: np.ndarray  # agents moving on its inner steps,
    here: np.ndarray  # agents enabled in one state,
    ag: np.ndarray  # the agents of one step


@njit(cache=True, inline="always")
def is_progress(row, ptab, locbase, nm) -> bool:
    """Whether some machine of `row` is in a progress state (ptab, locbase: the flags of
    `fsmspec.checks.liveness.progress_table`, flattened)."""
    for m in range(nm):
        if ptab[locbase[m] + row[m]]:
            return True
    return False


@njit(cache=True, inline="always")
def movers(desc, i, loss_agent, out2) -> None:
    """The agents of step i into out2 (-1: none; loss_agent for a loss step, the time agent
    loss_agent + 1 for a tick)."""
    if desc[i, 0] == kernel.LOSS:
        out2[0], out2[1] = loss_agent, -1
    elif desc[i, 0] == kernel.TICK:
        out2[0], out2[1] = loss_agent + 1, -1
    else:
        out2[0], out2[1] = desc[i, 1], desc[i, 3]


@njit(cache=True, inline="always")
def _inner_target(g, i, nm, n) -> int:
    """The stored index of step i (in g.out, g.desc; g: `Stored`) 's target when the step
    belongs to the searched graph (not a loss step, target not a progress state, among the
    first n states stored), else -1."""
    out, packed = g.out, g.packed
    if (g.loss_progress and g.desc[i, 0] == kernel.LOSS) \
            or is_progress(out[i], g.ptab, g.locbase, nm):
        return -1
    w = find(g.store, g.table, packed, pack(out[i], g.bits, packed))
    return w if w < n else -1  # a search still running stores more than the n searched


@njit(cache=True, _nrt=False)
def _examine(c, members, count, g, a) -> bool:
    """Whether component c (states members[0:count] of g, a `Stored`; a: `SccArrays`) holds a
    weakly fair cycle: it has an inner step, and every agent enabled in all its states moves
    on one of its inner steps."""
    store, bits, prog, out, desc = g.store, g.bits, g.prog, g.out, g.desc
    rindex, state, always, moved, here, ag = a.rindex, a.state, a.always, a.moved, a.here, a.ag
    nm = prog[kernel.H_NM]
    na = always.shape[0]
    always[:] = True
    moved[:] = False
    inner = False
    for t in range(count):
        u = members[t]
        unpack(store[u], bits, state)
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        here[:] = False
        for i in range(k):
            movers(desc, i, nm, ag)
            for x in ag:
                if x >= 0:
                    here[x] = True
            w = _inner_target(g, i, nm, rindex.shape[0])
            if w >= 0 and rindex[w] == c:
                inner = True
                for x in ag:
                    if x >= 0:
                        moved[x] = True
        for x in range(na):
            always[x] = always[x] and here[x]
    if not inner:
        return False
    for x in range(na):
        if always[x] and not moved[x]:
            return False
    return True


S0, TOP, INDEX, COMP, SP, COMPONENTS, FAIR, BEST, BEST_C = range(9)  # scc_chunk's counters


def new_search(n: int, nm: int, width: int) -> tuple[np.ndarray, SccArrays]:
    """The counters and arrays of a component search over n states (nm machines, and the
    loss and time agents); untouched pages of the DFS path and S cost nothing."""
    counters = np.zeros(9, np.int64)
    counters[INDEX], counters[COMP], counters[BEST], counters[BEST_C] = 1, n, n, -1
    agents = nm + 2
    arrays = SccArrays(np.zeros(n, np.int32), np.empty(n, np.int32), np.empty(n, np.int32),
                       np.empty(n, np.uint8), np.empty(n, np.int32), np.zeros(width, np.uint8),
                       np.zeros(agents, np.bool_), np.zeros(agents, np.bool_),
                       np.zeros(agents, np.bool_), np.zeros(2, np.int64))
    return counters, arrays


@njit(cache=True, _nrt=False)
def scc_chunk(budget, counters, n, g, a) -> bool:
    """Go on with the component search over the first n states of g (`Stored`; a: its
    `SccArrays`) for up to `budget` state expansions; True when it is over. Components are
    those of the non-progress, non-loss graph (a progress state counts as a component of its
    own, as in `verify.liveness`).
    counters[FAIR] ends as the number of fair components, counters[BEST_C] as the number of
    the fair one whose first-discovered state, counters[BEST], comes first (-1: none), and
    rindex as each non-progress state's component number."""
    store, bits, prog, out, desc = g.store, g.bits, g.prog, g.out, g.desc
    rindex, fstate, fnext, fflag, stack, state = a.rindex, a.fstate, a.fnext, a.fflag, \
        a.stack, a.state
    nm = prog[kernel.H_NM]
    s0, top, index, c = counters[S0], counters[TOP], counters[INDEX], counters[COMP]
    sp, components, fair = counters[SP], counters[COMPONENTS], counters[FAIR]
    best, best_c = counters[BEST], counters[BEST_C]
    done = 0
    over = False
    while True:
        if top == 0:  # the next unvisited non-progress state starts a DFS
            while s0 < n and top == 0:
                if rindex[s0] == 0:
                    unpack(store[s0], bits, state)
                    if is_progress(state, g.ptab, g.locbase, nm):
                        components += 1
                    else:
                        fstate[0], fnext[0], fflag[0] = s0, 0, ROOT
                        rindex[s0] = index
                        index += 1
                        top = 1
                s0 += 1
            if top == 0:
                over = True
                break
        if done >= budget:
            break
        done += 1
        v = fstate[top - 1]
        unpack(store[v], bits, state)
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        down = False
        for i in range(fnext[top - 1], k):
            w = _inner_target(g, i, nm, n)
            if w < 0:
                continue
            if w == v:
                fflag[top - 1] |= SELF
            if rindex[w] == 0:
                fnext[top - 1] = i + 1
                fstate[top], fnext[top], fflag[top] = w, 0, ROOT
                rindex[w] = index
                index += 1
                top += 1
                down = True
                break
            if rindex[w] < rindex[v]:
                rindex[v] = rindex[w]
                fflag[top - 1] &= NOT_ROOT
        if down:
            continue
        top -= 1
        if fflag[top] & ROOT:  # v closes a component: v and the states above it on S
            index -= 1
            pos = sp
            while pos > 0 and rindex[v] <= rindex[stack[pos - 1]]:
                pos -= 1
                rindex[stack[pos]] = c
                index -= 1
            rindex[v] = c
            stack[sp] = v  # the members are stack[pos:sp + 1]
            count = sp + 1 - pos
            components += 1
            done += count  # the examination expands each member once more
            if (count > 1 or fflag[top] & SELF) and _examine(c, stack[pos:], count, g, a):
                fair += 1
                first = v
                for t in range(pos, sp):
                    first = min(first, stack[t])
                if first < best:
                    best, best_c = first, c
            sp = pos
            c -= 1
        else:
            stack[sp] = v
            sp += 1
        if top > 0:
            p = fstate[top - 1]
            if rindex[v] < rindex[p]:
                rindex[p] = rindex[v]
                fflag[top - 1] &= NOT_ROOT
    counters[S0], counters[TOP], counters[INDEX], counters[COMP] = s0, top, index, c
    counters[SP], counters[COMPONENTS], counters[FAIR] = sp, components, fair
    counters[BEST], counters[BEST_C] = best, best_c
    return over


@njit(cache=True)
def component_edges(c, members, g, rindex, bound) -> tuple:
    """Every step leaving the states `members` of g (`Stored`; in that order, each state's
    steps in expansion order): source, target (-1: not among the states searched), agents,
    and whether it is inside component c (not a loss step, target in c: the component's own
    states are non-progress). bound: the most steps a state has."""
    store, table, bits, prog = g.store, g.table, g.bits, g.prog
    out, desc, packed = g.out, g.desc, g.packed
    nm = prog[kernel.H_NM]
    state = np.zeros(prog[kernel.H_W], np.uint8)
    cap = members.shape[0] * bound + 1
    src, dst = np.empty(cap, np.int32), np.empty(cap, np.int32)  # states < 2^31
    mov, inner = np.empty((cap, 2), np.int32), np.empty(cap, np.bool_)
    ag = np.zeros(2, np.int64)
    e = 0
    for u in members:
        unpack(store[u], bits, state)
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        for i in range(k):
            w = find(store, table, packed, pack(out[i], bits, packed))
            if w >= rindex.shape[0]:  # stored after the states searched: not in the graph
                w = -1
            movers(desc, i, nm, ag)
            src[e], dst[e], mov[e, 0], mov[e, 1] = u, w, ag[0], ag[1]
            inner[e] = not (g.loss_progress and desc[i, 0] == kernel.LOSS) and w >= 0 \
                and rindex[w] == c
            e += 1
    return src[:e], dst[:e], mov[:e], inner[:e]
