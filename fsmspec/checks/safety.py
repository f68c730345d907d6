"""The compiled checker: `verify.fastbfs` driving the network kernel (`fsmspec.semantics.kernel`).

It explores exactly what `verify.explore` explores with `Network.successor_states`,
`Network.violation` and "not every machine at an end state" as the deadlock predicate (same
order, counts, depth, verdict and counterexample); it needs states that are bytes.

With a `Symmetry` (fsmspec.checks.symmetry.group) every successor is replaced by its canonical
representative before it is looked up, so one state per orbit is stored, and the orbit sizes of the
stored states are summed: the unreduced count (`explore_network`'s `full` argument).

The chunks are compiled with numba's `_nrt=False` (as are the kernels of `fsmspec.checks.fairscc`
and `fsmspec.checks.symmetry.livelock`): arrays come in without a reference count, so a row view
made below them costs a null test, where its atomic count update took half the expansion time; such
a kernel may not allocate, so its scratch arrays come from the caller.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import NamedTuple

import numba
import numpy as np
from numba import prange

from fsmspec.checks.symmetry import group as _symmetry
from fsmspec.checks.symmetry.group import Canon, Symmetry, canonical
from fsmspec.lang import invariants as _invariants
from fsmspec.lang.invariants import NO_INVARIANTS, holds
from fsmspec.semantics import kernel
from fsmspec.semantics.network import Network
from verify import Limits, Result, Stats
from verify import fastbfs as _fastbfs
from verify.fastbfs import (
    BUDGET,
    CURSOR,
    DEADLOCK,
    DEPTH,
    DONE,
    FULL,
    GROW,
    LEVEL_END,
    MAX_ROWS,
    MAX_STATES,
    STATES,
    TRANSITIONS,
    VIOLATION,
    explore_rows,
    insert,
    must_grow,
    pack,
    packed_width,
    prefetch,
    slot_bits,
    touch,
    unpack,
)
from verify.jit import njit  # _nrt=False where numba has the option
from verify.jitcache import refresh
from verify.memory import reservable

refresh(__file__, kernel.__file__, _invariants.__file__, _fastbfs.__file__, _symmetry.__file__)


class Tables(NamedTuple):
    """What a chunk reads besides the store and the group (a `Canon`: src.shape[0] == 1 when
    trivial, the successors then taken as they are; not a field, as a parallel loop passes
    only one level of tuples), built once per search. The buffers have a leading axis of two:
    the state being entered and the next one, expanded meanwhile (`_chunk_par`'s: two blocks,
    hashes, packed, stabs and states then with an axis of BLOCK states after it)."""

    prog: np.ndarray  # the network (`fsmspec.semantics.kernel`)
    outs: np.ndarray  # successor rows and step descriptions `kernel.expand` writes
    descs: np.ndarray
    hashes: np.ndarray  # the successors' hashes, packed rows and stabiliser sizes
    packed: np.ndarray
    stabs: np.ndarray
    states: np.ndarray  # the unpacked state expanded
    inv: np.ndarray  # the invariants (`fsmspec.lang.invariants`; NO_INVARIANTS: none)
    deadlocks: bool  # whether a state without successors is a violation
    semantic: bool  # whether out-of-range assignments are
    full: np.ndarray  # full[0]: the sum of the orbit sizes of the states stored


class Blocks(NamedTuple):
    """`_chunk_par`'s own state: per half, the successor counts of a prepared block;
    pending = (whether, first, end, half): a block prepared by the last call; st: the
    counters while it runs; codes[0]: what the inserting thread returned."""

    ks: np.ndarray
    pending: np.ndarray
    st: np.ndarray
    codes: np.ndarray


@njit(cache=True, inline="always")
def _prepare(store, table, bits, t, sym, checks, c, state, out, desc, packed, hashes,
             stabs) -> int:
    """Expand store[c]: its successors canonicalised (when the group `sym` is not trivial),
    packed and hashed, their first probes prefetched; returns their number, or -1 when the
    state is a violation (then it is not expanded)."""
    prog = t.prog
    unpack(store[c], bits, state)
    if checks and kernel.violates(state, prog, out, desc):
        return -1
    if holds(state, t.inv) >= 0:
        return -1
    k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
    if sym.src.shape[0] > 1:
        for i in range(k):
            stabs[i] = canonical(out[i], sym.src, sym.skip, sym.owner, sym.res_base, sym.best,
                                 sym.cand)
            for j in range(out.shape[1]):
                out[i, j] = sym.best[j]
    for i in range(k):
        hashes[i] = pack(out[i], bits, packed[i])
        prefetch(table, hashes[i])
    return k


@njit(cache=True, inline="always")
def _bad(k, deadlocks, state, prog) -> int:
    """VIOLATION when the expansion said so (k < 0), DEADLOCK for a state without successors
    that is not a valid end (when deadlocks count), else DONE."""
    if k < 0:
        return VIOLATION
    if k == 0 and deadlocks and not kernel.all_end(state, prog):
        return DEADLOCK
    return DONE


@njit(cache=True, inline="always")
def _orbit(group, stab) -> int:
    """The number of states a stored representative stands for: |G| / |Stab|."""
    return group // stab if group > 1 else 1


@njit(cache=True, _nrt=False)
def _chunk(store, parent, table, counters, budget, max_states, margin, bits, t, sym) -> int:
    """Expand up to `budget` states (see verify.fastbfs). Software-pipelined by one state: the
    next state is expanded while the probes of this one's successors are being fetched; it has
    no effect on the store until its turn, so the search order is exactly BFS order.
    t (`Tables`): t.full[0] accumulates the orbit sizes |G| / |Stab| of the states stored
    (sym: `Canon`)."""
    n, cursor, level_end = counters[STATES], counters[CURSOR], counters[LEVEL_END]
    depth, transitions = counters[DEPTH], counters[TRANSITIONS]
    prog, states, stabs, full = t.prog, t.states, t.stabs, t.full
    outs, descs, packed, hashes = t.outs, t.descs, t.packed, t.hashes
    checks = t.semantic and (prog[kernel.H_HAS_OVER] or prog[kernel.H_HAS_POVER])
    code = DONE
    done = 0
    x, ready = 0, False  # buffer x holds the expansion of `cursor` (k_next steps) when `ready`
    k_next = 0
    while cursor < n:
        if done == budget:
            code = BUDGET
            break
        if must_grow(n, margin, store, table):
            code = GROW
            break
        if cursor == level_end:
            depth += 1
            level_end = n
        if ready:
            k = k_next
        else:
            k = _prepare(store, table, bits, t, sym, checks, cursor, states[x], outs[x], descs[x],
                         packed[x], hashes[x], stabs[x])
        bad = _bad(k, t.deadlocks, states[x], prog)
        if bad != DONE:
            code = bad
            break
        transitions += k
        y = 1 - x
        ready = cursor + 1 < n
        if ready:
            k_next = _prepare(store, table, bits, t, sym, checks, cursor + 1, states[y], outs[y],
                              descs[y], packed[y], hashes[y], stabs[y])
        hx, px, sx = hashes[x], packed[x], stabs[x]
        group = sym.src.shape[0]
        for i in range(k):  # probe all, then insert: the memory reads overlap
            hx[k] ^= touch(store, table, hx[i])
        for i in range(k):
            if insert(store, table, n, px[i], hx[i]) == n:
                parent[n] = cursor
                n += 1
                full[0] += _orbit(group, sx[i])
        cursor += 1
        done += 1
        x = y
        if 0 <= max_states < n:
            code = MAX_STATES
            break
    counters[STATES], counters[CURSOR], counters[LEVEL_END] = n, cursor, level_end
    counters[DEPTH], counters[TRANSITIONS] = depth, transitions
    return code


BLOCK = 128  # states a thread expands while the other inserts the previous block


@njit(cache=True)
def _prepare_block(store, table, bits, t, sym, checks, x, b0, b1, ks) -> None:
    """`_prepare` states b0 .. b1-1 (already stored) into half x of the block buffers (t:
    `Tables` of blocks), their successor counts into ks. The rows and descriptors of the
    successors go to one scratch buffer (t.outs[x], t.descs[x]), reused by each state: the
    block keeps only what insertion reads, which stays in cache."""
    states, out, desc = t.states[x], t.outs[x], t.descs[x]
    packed, hashes, stabs = t.packed[x], t.hashes[x], t.stabs[x]
    for j in range(b1 - b0):
        ks[j] = _prepare(store, table, bits, t, sym, checks, b0 + j, states[j], out, desc,
                         packed[j], hashes[j], stabs[j])


@njit(cache=True)
def _insert_block(store, parent, table, st, t, group, x, ks, b0, b1, max_states) -> int:
    """Enter the successors of the states b0 .. b1-1 prepared in half x of the block buffers
    (t: `Tables` of blocks; ks: their successor counts; group: |G|) in order, as `_chunk`
    does one state (st: the counters, updated); stops at a bad state (st[CURSOR] is then that
    state) or when more than max_states are stored. The first probes of the whole block are
    read first, so that their memory reads overlap."""
    deadlocks, prog, full = t.deadlocks, t.prog, t.full
    states, packed, hashes, stabs = t.states[x], t.packed[x], t.hashes[x], t.stabs[x]
    for j in range(b1 - b0):
        k, hx = ks[j], hashes[j]
        for i in range(k):
            hx[k] ^= touch(store, table, hx[i])
    for j in range(b1 - b0):
        c = b0 + j
        if c == st[LEVEL_END]:
            st[DEPTH] += 1
            st[LEVEL_END] = st[STATES]
        k = ks[j]
        bad = _bad(k, deadlocks, states[j], prog)
        if bad != DONE:
            st[CURSOR] = c
            return bad
        st[TRANSITIONS] += k
        hx, px, sx = hashes[j], packed[j], stabs[j]
        n = st[STATES]
        for i in range(k):
            if insert(store, table, n, px[i], hx[i]) == n:
                parent[n] = c
                n += 1
                full[0] += _orbit(group, sx[i])
        st[STATES] = n
        st[CURSOR] = c + 1
        if 0 <= max_states < n:
            return MAX_STATES
    return DONE


@njit(cache=True, parallel=True, _nrt=False)
def _chunk_par(store, parent, table, counters, budget, max_states, margin, bits, t, sym,
               b) -> int:
    """`_chunk` on two threads: while one enters the successors of a block of BLOCK states
    (in order, so the search order, counts and counterexamples are BFS's, exactly), the other
    expands the next block, whose states are already stored. margin must cover a block's
    successors. t: `Tables` of blocks, sym: `Canon`, b: `Blocks`."""
    checks = t.semantic and (t.prog[kernel.H_HAS_OVER] or t.prog[kernel.H_HAS_POVER])
    ks, pending, st, codes = b.ks, b.pending, b.st, b.codes
    group = sym.src.shape[0]
    st[:] = counters
    code = DONE
    done = 0
    while st[CURSOR] < st[STATES]:
        if done >= budget:
            code = BUDGET
            break
        if must_grow(st[STATES], margin, store, table):
            code = GROW
            break
        c0 = st[CURSOR]
        if not (pending[0] and pending[1] == c0):
            x, c1 = pending[3], min(c0 + BLOCK, st[STATES])
            _prepare_block(store, table, bits, t, sym, checks, x, c0, c1, ks[x])
            pending[0], pending[1], pending[2] = 1, c0, c1
        x, b0, b1 = pending[3], pending[1], pending[2]
        y = 1 - x
        e0, e1 = b1, min(b1 + BLOCK, st[STATES])  # the next block, stored before this one ends
        for thread in prange(2):
            if thread == 0:
                codes[0] = _insert_block(store, parent, table, st, t, group, x, ks[x], b0, b1,
                                         max_states)
            elif e1 > e0:
                _prepare_block(store, table, bits, t, sym, checks, y, e0, e1, ks[y])
        done += b1 - b0
        pending[0], pending[1], pending[2], pending[3] = e1 > e0, e0, e1, y
        if codes[0] != DONE:
            code = codes[0]
            break
    counters[:] = st
    return code


@njit(cache=True, _nrt=False)
def _chunk_dfs(store, parent, table, counters, budget, max_states, margin, bits, t, sym,
               stack, top) -> int:
    """The depth-first order (as SPIN searches): expand the newest state on `stack` (top[0]
    entries), push its new successors; counters[DEPTH] is the highest the stack has been,
    counters[CURSOR] the bad state when one is found (t: `Tables`, its first buffers used;
    sym: `Canon`)."""
    n, depth, transitions = counters[STATES], counters[DEPTH], counters[TRANSITIONS]
    prog, states, packed, hashes, stabs, full = t.prog, t.states, t.packed, t.hashes, \
        t.stabs, t.full
    checks = t.semantic and (prog[kernel.H_HAS_OVER] or prog[kernel.H_HAS_POVER])
    code = DONE
    done = 0
    group = sym.src.shape[0]
    while top[0] > 0:
        if done == budget:
            code = BUDGET
            break
        if must_grow(n, margin, store, table):
            code = GROW
            break
        if n + margin > stack.shape[0]:  # each state is pushed once: the stack could overflow
            code = FULL
            break
        c = stack[top[0] - 1]
        k = _prepare(store, table, bits, t, sym, checks, c, states[0], t.outs[0], t.descs[0],
                     packed[0], hashes[0], stabs[0])
        bad = _bad(k, t.deadlocks, states[0], prog)
        if bad != DONE:
            counters[CURSOR] = c
            code = bad
            break
        top[0] -= 1
        transitions += k
        for i in range(k - 1, -1, -1):  # the first successor is expanded first
            if insert(store, table, n, packed[0][i], hashes[0][i]) == n:
                parent[n] = c
                stack[top[0]] = n
                top[0] += 1
                n += 1
                full[0] += _orbit(group, stabs[0][i])
        depth = max(depth, top[0])
        done += 1
        if 0 <= max_states < n:
            code = MAX_STATES
            break
    counters[STATES], counters[DEPTH], counters[TRANSITIONS] = n, depth, transitions
    return code


SEARCHES = ("bfs", "dfs")


def default_threads() -> int:
    """Threads for the breadth-first search, from `FSMSPEC_THREADS`: 1 (one thread), 2 (two,
    from the start), or unset: 0, automatic (two where numba may run two, see `_Threads`)."""
    value = os.environ.get("FSMSPEC_THREADS", "").strip()
    if value.isdigit() and int(value) >= 1:
        return min(int(value), 2)
    return 0 if numba.config.NUMBA_NUM_THREADS >= 2 else 1


class _Threads:
    """The breadth-first chunk, on one thread (`_chunk`) or two (`_chunk_par`), chosen per
    chunk: both store the same states in the same order, so they may alternate. With
    `always`, two threads throughout. Otherwise one thread until FROM states are stored (a
    small store is in cache: two threads gain nothing), then whichever has been faster per
    state, trying the other after `every` chunks (TRY, doubled up to TRY_MAX while the other
    keeps losing): two threads are slower than one when another process holds the second core
    (each block waits for both)."""

    FROM, TRY, TRY_MAX = 1 << 20, 32, 1024

    def __init__(self, two: tuple, always: bool) -> None:
        self.two, self.always = two, always
        self.cost = [0.0, 0.0]  # seconds per state expanded, smoothed (0: not measured)
        self.calls, self.every = 0, self.TRY

    def __call__(self, store, parent, table, counters, budget, max_states, margin, bits,
                 *one) -> int:
        """One chunk (`verify.fastbfs` convention); `one`: the one-thread chunk's arguments
        (its `Tables` and `Canon`)."""
        measure = not self.always and counters[STATES] >= self.FROM
        trial = False
        if self.always:
            two = True
        elif not measure:
            two = False
        else:
            self.calls += 1
            best = not self.cost[1] or (bool(self.cost[0]) and self.cost[1] <= self.cost[0])
            trial = self.calls % self.every == 0
            two = best != trial
        start, cursor = time.perf_counter(), int(counters[CURSOR])
        if two:
            code = _chunk_par(store, parent, table, counters, budget, max_states, margin, bits,
                              *self.two)
        else:
            code = _chunk(store, parent, table, counters, budget, max_states, margin, bits,
                          *one)
        done = int(counters[CURSOR]) - cursor
        if measure and done >= 1024:
            per = (time.perf_counter() - start) / done
            old = self.cost[two]
            # A trial replaces the estimate: smoothed with the last one, a first measurement
            # that paid for starting the threads kept two threads losing for millions of states.
            self.cost[two] = per if not old or trial else 0.7 * old + 0.3 * per
            if trial:  # the other lost again: try it less often; it won: as often as at first
                won = (self.cost[1] <= self.cost[0]) == two
                self.every = self.TRY if won else min(2 * self.every, self.TRY_MAX)
        return code


def explore_network(net: Network, limits: Limits | None = None,
                    progress: Callable[[Stats], None] | None = None, *,
                    deadlocks: bool = True, invariants: bool = True, semantic: bool = True,
                    symmetry: Symmetry | None = None, full: np.ndarray | None = None,
                    search: str = "bfs", threads: int | None = None, **kw) -> Result:
    """Check `net` (whose states must be bytes) for deadlocks (if `deadlocks`), semantic
    errors (if `semantic`: without them, steps with an out-of-range assignment are simply not
    taken, as in the livelock check) and (if `invariants`) the declared invariants, compiled.

    With `symmetry`, the search is over canonical representatives (the trace is one of
    representatives too, starting at the canonical initial state), and `full[0]`, when given,
    receives the sum of the orbit sizes of the states stored. search: "bfs" (shortest
    counterexamples) or "dfs" (depth-first, as SPIN: often far fewer states to a deep
    deadlock, a counterexample that need not be shortest; depth is the stack's height).
    threads (breadth-first only; None: `default_threads()`): 1, 2, or 0 for automatic (`_Threads`);
    the result does not depend on it."""
    if search not in SEARCHES:
        raise ValueError(f"search must be one of {SEARCHES}")
    threads = default_threads() if threads is None else threads
    if not isinstance(net.initial_state, bytes):
        raise TypeError("the compiled checker needs a network whose states are bytes")
    flat = net.program
    bits = slot_bits(flat.radix)
    try:
        outs, descs = flat.buffers(2)
        hashes = np.zeros((2, flat.bound + 1), np.uint64)
        packed = np.zeros((2, flat.bound, packed_width(bits)), np.uint8)
    except MemoryError:
        raise net.too_large() from None
    states = np.zeros((2, flat.width), np.uint8)
    initial = net.initial_state
    best, cand = np.zeros(flat.width, np.uint8), np.zeros(flat.width, np.uint8)
    if symmetry is not None and not symmetry.trivial:
        initial, stab = symmetry.canon_and_stabiliser(initial)
        sym = symmetry.tables(best, cand)
        first = symmetry.size // stab
    else:
        none = np.zeros((1, 1), np.int64)
        sym = Canon(none, none, none, 0, best, cand)
        first = 1
    stabs = np.ones((2, flat.bound + 1), np.int64)
    full = np.zeros(1, np.int64) if full is None else full
    full[0] = first
    tables = Tables(flat.prog, outs, descs, hashes, packed, stabs, states,
                    net.invariant_program if invariants else NO_INVARIANTS, deadlocks, semantic,
                    full)
    chunk, args, margin = _chunk, (tables, sym), flat.bound
    if search == "bfs" and threads != 1:
        bshape = (2, BLOCK)
        blocks = tables._replace(
            hashes=np.zeros(bshape + hashes.shape[1:], np.uint64),
            packed=np.zeros(bshape + packed.shape[1:], np.uint8),
            stabs=np.ones(bshape + stabs.shape[1:], np.int64),
            states=np.zeros(bshape + states.shape[1:], np.uint8))
        two = (blocks, sym, Blocks(np.zeros(bshape, np.int64), np.zeros(4, np.int64),
                                   np.zeros(5, np.int64), np.zeros(2, np.int64)))
        chunk, margin = _Threads(two, threads == 2), BLOCK * flat.bound
    if search == "dfs":
        # One entry per state stored (a state costs more than 8 bytes; FULL guards the rest).
        cap = min(MAX_ROWS + 1, reservable(limits.max_memory if limits else None) // 4)
        if limits is not None and limits.max_states is not None:
            cap = min(cap, limits.max_states + flat.bound + 2)
        stack = np.empty(cap, np.int32)  # pages are touched only as deep as the stack goes
        stack[0] = 0
        chunk, args = _chunk_dfs, (tables, sym, stack, np.ones(1, np.int64))
    return explore_rows(initial, bits, chunk, args,
                        margin, reason=lambda s: net.violation(s, invariants) or "",
                        limits=limits,
                        progress=progress, **kw)
