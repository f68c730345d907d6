"""Compiled breadth-first search over fixed-width uint8 state rows.

The same search as `verify.bfs.explore` (same discovery order, counts, depth, verdicts and
shortest counterexamples), with the visited set as an open-addressing hash table (int32 slots
holding a row index + 1, linear probing) over a packed store of rows (uint8, one row per state,
growable), parents in an int32 array, and the discovery order doubling as the BFS queue.

Numba cannot cache (`cache=True`) a compiled function that takes another compiled function as an
argument, and cold-start latency matters for the command line, so the system is not passed in as
a function: the caller writes a compiled *chunk* function (see `fsmspec.fastcheck`) that expands
up to `budget` states with `insert` below and returns one of the codes below. This module drives
it: it grows the store and the table between chunks, checks the time limit and reports progress
every chunk, and builds the same `Result` and `Stats` as `verify.explore`.

Chunk convention: chunk(store, parent, table, counters, budget, max_states, margin, *args)
    counters = [states, cursor, level_end, depth, transitions] (int64, updated in place);
    return GROW before expanding a state when `must_grow(...)`; DEADLOCK or VIOLATION with
    counters[CURSOR] at the bad state; MAX_STATES after the expansion that exceeded max_states
    (max_states < 0: none); BUDGET after `budget` expansions; DONE when the queue is empty.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numba import njit

from .bfs import Limits, Result, Stats, _peak_rss

DONE, BUDGET, GROW, DEADLOCK, VIOLATION, MAX_STATES = range(6)
STATES, CURSOR, LEVEL_END, DEPTH, TRANSITIONS = range(5)
LOAD = 0.7  # the largest fill of the hash table
CHUNK = 8192  # expansions between two returns to Python


_MIX = np.random.default_rng(20261213).integers(1, 2**63, size=256, dtype=np.uint64) | 1
_MIX.setflags(write=False)


@njit(cache=True, inline="always")
def row_hash(row) -> np.uint64:
    """A multilinear hash of a row (independent products, then a 64-bit finaliser)."""
    h = np.uint64(0x9E3779B97F4A7C15)
    for i in range(row.shape[0]):
        h += np.uint64(row[i] + 1) * _MIX[i & 255]
    h ^= h >> np.uint64(31)
    h *= np.uint64(0xBF58476D1CE4E5B9)
    return h ^ (h >> np.uint64(29))


@njit(cache=True, inline="always")
def touch(store, table, h) -> int:
    """Read the first slot and row `h` probes (lets a batch of probes overlap in memory)."""
    k = table[h & np.uint64(table.shape[0] - 1)]
    return np.int64(store[k - 1, 0]) if k else 0


@njit(cache=True)
def insert(store, table, n, row, h) -> int:
    """The index of `row` (hash h) in the store; when it is new, it is appended at index n."""
    mask = np.uint64(table.shape[0] - 1)
    width = store.shape[1]
    i = h & mask
    while True:
        k = table[i]
        if k == 0:
            for j in range(width):
                store[n, j] = row[j]
            table[i] = n + 1
            return n
        k -= 1
        same = True
        for j in range(width):
            if store[k, j] != row[j]:
                same = False
                break
        if same:
            return k
        i = (i + np.uint64(1)) & mask


@njit(cache=True)
def add(store, table, n, row) -> int:
    """`insert`, hashing the row."""
    return insert(store, table, n, row, row_hash(row))


@njit(cache=True)
def _rehash(store, n, table) -> None:
    mask = np.uint64(table.shape[0] - 1)
    for k in range(n):
        i = row_hash(store[k]) & mask
        while table[i] != 0:
            i = (i + np.uint64(1)) & mask
        table[i] = k + 1


@njit(cache=True, inline="always")
def must_grow(n, margin, store, table) -> bool:
    """Whether `margin` more states might not fit the store or the table's fill limit."""
    return n + margin > store.shape[0] or (n + margin) * 10 > table.shape[0] * 7


def explore_rows(initial: bytes, chunk, args: tuple, margin: int, *,
                 reason: Callable[[bytes], str], deadlock_reason: str = "no step is enabled",
                 limits: Limits | None = None, progress: Callable[[Stats], None] | None = None,
                 progress_every: float = 0.5,
                 clock: Callable[[], float] = time.perf_counter) -> Result:
    """Explore from one initial row; `reason(state)` explains a VIOLATION (states as bytes)."""
    start = clock()
    width = len(initial)
    cap = 1 << 12
    while cap < 2 * margin:
        cap <<= 1
    store = np.empty((cap, width), dtype=np.uint8)
    parent = np.empty(cap, dtype=np.int32)
    table = np.zeros(2 * cap, dtype=np.int32)
    row = np.frombuffer(initial, dtype=np.uint8).copy()
    add(store, table, 0, row)
    parent[0] = -1
    counters = np.array([1, 0, 1, 0, 0], dtype=np.int64)
    limits = limits or Limits()
    max_states = -1 if limits.max_states is None else limits.max_states
    next_report = start + progress_every

    def stats() -> Stats:
        return Stats(int(counters[STATES]), int(counters[TRANSITIONS]), int(counters[DEPTH]),
                     clock() - start, _peak_rss())

    def path_to(k: int) -> tuple:
        path = []
        while k >= 0:
            path.append(store[k].tobytes())
            k = int(parent[k])
        return tuple(reversed(path))

    try:
        while True:
            code = chunk(store, parent, table, counters, CHUNK, max_states, margin, *args)
            if code == GROW:
                n = int(counters[STATES])
                if n + margin > store.shape[0]:
                    cap = max(2 * store.shape[0], n + margin)
                    store = _grown(store, n, cap)
                    parent = _grown(parent, n, cap)
                if (n + margin) * 10 > table.shape[0] * 7:
                    size = table.shape[0]
                    while (n + margin) * 10 > size * 7:
                        size *= 2
                    del table
                    table = np.zeros(size, dtype=np.int32)
                    _rehash(store, n, table)
                continue
            if code == DONE:
                return Result("holds", stats=stats())
            if code == DEADLOCK:
                return Result("violated", "deadlock", deadlock_reason,
                              path_to(int(counters[CURSOR])), stats())
            if code == VIOLATION:
                trace = path_to(int(counters[CURSOR]))
                return Result("violated", "violation", reason(trace[-1]), trace, stats())
            if code == MAX_STATES:
                return Result("inconclusive", limit=f"max states {limits.max_states}",
                              stats=stats())
            now = clock()
            if limits.time_limit is not None and now - start >= limits.time_limit:
                return Result("inconclusive", limit=f"time limit {limits.time_limit:g} s",
                              stats=stats())
            if progress is not None and now >= next_report:
                progress(stats())
                next_report = now + progress_every
    except KeyboardInterrupt:
        return Result("inconclusive", limit="interrupted", stats=stats())


def _grown(a: np.ndarray, n: int, cap: int) -> np.ndarray:
    b = np.empty((cap,) + a.shape[1:], dtype=a.dtype)
    b[:n] = a[:n]
    return b
