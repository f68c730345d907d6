"""Visited sets that keep less than the states: hash compaction and bitstate (SPIN's -DHC and
-DBITSTATE), driven level by level so that the search is breadth-first.

Neither keeps the states it has seen, so neither can hold the BFS queue in the store as
`verify.fastbfs` does: the driver here keeps two frontiers (the level being expanded and the
next one, packed rows, each with its parent's index in the level before) and the visited set
apart. A state whose hash the set reports as seen is not explored again; with a collision
that state is missed (an *omission*): a violation found is a real one (every state explored
was reached by real steps), a "holds" is probabilistic, and the figures below say how likely
a miss was.

- hash compaction keeps each state's 64-bit hash in an open-addressing table (linear probing,
  at most 70 % full, doubled like the exact store's); n states stored miss, in expectation,
  at most n(n-1)/2^65 others (each new state collides with one of the i stored with
  probability i/2^64).
- bitstate sets K_BITS bits per state in a table of m bits sized once, from the memory limit;
  a new state is taken for seen when its k bits are all set already, with probability about
  (1 - e^(-k i/m))^k after i states; summed, the expected omissions. SPIN's hash factor is m/n.

No parents are kept: a counterexample is re-derived by running the same (deterministic) search
again, keeping each level's parent indices, then once more to collect the rows on the path
(`explore_levels`, `trace_of`). The caller writes the compiled *level chunk*:

    chunk(cur, ncur, nxt, npar, counters, vis, kind, budget, max_states, margin, bits, *args)
    counters = [states, cursor, nnext, depth, transitions] (int64, updated in place): expand
    cur[cursor] (cursor < ncur), `visit` each packed successor and append the new ones to
    nxt[nnext] with npar[nnext] = cursor; return GROW before a state when `must_grow`, DONE
    when the level is expanded, DEADLOCK or VIOLATION with the cursor at the bad state,
    MAX_STATES after the expansion that passed max_states, BUDGET after `budget` expansions.
"""

from __future__ import annotations

import math
import mmap
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from verify import fastbfs as _fastbfs
from verify.bfs import Limits, Result, Stats, Watch
from verify.fastbfs import (
    BUDGET,
    CURSOR,
    DEADLOCK,
    DEPTH,
    DONE,
    GROW,
    MAX_STATES,
    STATES,
    TRANSITIONS,
    VIOLATION,
    mix,
    packed_row,
    packed_width,
    row_hash,
    unpack,
)
from verify.jitcache import refresh
from verify.memory import over_budget, peak_rss, rss_bytes

refresh(__file__, _fastbfs.__file__)

STORES = ("exact", "hashcompact", "bitstate")
HASHCOMPACT, BITSTATE = 1, 2  # the `kind` a level chunk passes to `visit`
NEXT = 2  # counters[NEXT]: rows in the next level (where the exact store keeps its level end)
K_BITS = 3  # bits set per state in the bitstate table (SPIN's default, -k3)
HC_BITS = 64
HC_FILL_TENTHS = 7
CHUNK = 8192


@njit(cache=True, inline="always")
def _hc_visit(table, h) -> bool:
    """Enter hash h into the compaction table (its last entry: the count stored); True when it
    was not there. 0 marks an empty slot, so hash 0 is kept as 1."""
    h = np.uint64(h) if h != 0 else np.uint64(1)
    size = np.uint64(table.shape[0] - 1)
    i = ((h >> np.uint64(32)) * size) >> np.uint64(32)
    while True:
        k = table[i]
        if k == 0:
            table[i] = h
            table[table.shape[0] - 1] += np.uint64(1)
            return True
        if k == h:
            return False
        i += np.uint64(1)
        if i == size:
            i = np.uint64(0)


@njit(cache=True, inline="always")
def _bs_visit(table, h) -> bool:
    """Set the K_BITS bits of hash h (double hashing) in the bit table (uint64 words, a power
    of two of them); True when one was clear."""
    mask = np.uint64(table.shape[0] * 64 - 1)
    step = mix(h) | np.uint64(1)
    new = False
    b = h
    for _ in range(K_BITS):
        bit = b & mask
        w, s = np.int64(bit >> np.uint64(6)), bit & np.uint64(63)
        m = np.uint64(1) << s
        if not table[w] & m:
            table[w] |= m
            new = True
        b += step
    return new


@njit(cache=True, inline="always")
def visit(vis, kind, h) -> bool:
    """Enter hash h into the visited set `vis` of `kind`; True when the state is new."""
    if kind == HASHCOMPACT:
        return _hc_visit(vis, h)
    return _bs_visit(vis, h)


@njit(cache=True, inline="always")
def must_grow(vis, kind, nnext, margin, nxt) -> bool:
    """Whether `margin` more states might not fit the next frontier or the table's fill limit."""
    if nnext + margin > nxt.shape[0]:
        return True
    if kind == HASHCOMPACT:
        stored = vis[vis.shape[0] - 1]
        return (np.int64(stored) + margin) * 10 > (vis.shape[0] - 1) * HC_FILL_TENTHS
    return False


@njit(cache=True)
def _rehash(old, new) -> None:
    for j in range(old.shape[0] - 1):
        if old[j] != 0:
            _hc_visit(new, old[j])


def hc_table(states: int) -> np.ndarray:
    """An empty compaction table for `states` hashes at two thirds of its fill limit."""
    size = min(max(1 << 12, -(-states * 15 // HC_FILL_TENTHS)), (1 << 32) - 1)
    return np.zeros(size + 1, np.uint64)


def zeroed_words(words: int) -> np.ndarray:
    """A zeroed uint64 table from an anonymous mapping: pages cost memory once touched, one
    small page at a time (numpy's own large arrays ask for huge pages, and a bitstate table's
    scattered bits would then touch all of it at once)."""
    return np.frombuffer(mmap.mmap(-1, 8 * words), np.uint64)


def bitstate_words(memory: int) -> int:
    """The uint64 words of a bitstate table: the largest power of two whose bytes take at
    most half of the memory left under `memory` (the frontiers need the rest)."""
    room = max(memory - rss_bytes(), 1 << 16) // 2
    return 1 << max(10, (room // 8).bit_length() - 1)


@dataclass(frozen=True)
class StoreFigures:
    """What a search through a store that keeps less than the states says of its coverage."""

    store: str  # "hashcompact" | "bitstate"
    states: int  # states stored (those the set took for new)
    table_bytes: int
    bits: int  # hashcompact: bits kept per state; bitstate: the table's bits (m)
    hashes: int  # bits set per state (bitstate), 1 (hash compaction)
    expected_omissions: float  # states missed, in expectation (an upper bound, see module)

    @property
    def hash_factor(self) -> float | None:
        """Bitstate: table bits per state stored (SPIN's hash factor; >100 is comfortable)."""
        return self.bits / self.states if self.store == "bitstate" and self.states else None

    @property
    def coverage(self) -> float:
        """The expected fraction of the states met that the store kept apart."""
        return self.states / (self.states + self.expected_omissions) if self.states else 1.0

    def line(self) -> str:
        """The figures in words, for the report."""
        if self.store == "hashcompact":
            return (f"store: hash compaction, {self.bits}-bit hashes, {_size(self.table_bytes)}"
                    f": expected states missed {self.expected_omissions:.3g} (coverage "
                    f"{100 * self.coverage:.9g} %)")
        return (f"store: bitstate, {self.bits:,} bits ({_size(self.table_bytes)}), "
                f"{self.hashes} bits a state: hash factor {self.hash_factor or 0:,.1f}, "
                f"expected states missed {self.expected_omissions:.3g} (coverage "
                f"{100 * self.coverage:.6g} %)")

    def as_dict(self) -> dict:
        return {"store": self.store, "states_stored": self.states, "table_bytes": self.table_bytes,
                "bits": self.bits, "hashes": self.hashes,
                "expected_omissions": self.expected_omissions,
                "hash_factor": self.hash_factor, "coverage": self.coverage}


def _size(n: int) -> str:
    return f"{n / 2**20:,.0f} MiB" if n >= 1 << 20 else f"{n / 2**10:,.0f} KiB"


def hc_omissions(states: int, bits: int = HC_BITS) -> float:
    """Expected omissions of hash compaction after `states` stored: sum of i / 2^bits."""
    return states * (states - 1) / 2.0 ** (bits + 1)


def bitstate_omissions(states: int, m: int, k: int = K_BITS) -> float:
    """Expected omissions of a bitstate table of m bits, k per state, after `states` stored:
    the integral over i of (1 - e^(-k i / m))^k (Simpson's rule on 64 intervals)."""
    if states <= 0:
        return 0.0
    f = [(1 - math.exp(-k * states * j / 64 / m)) ** k for j in range(65)]
    return states / 64 / 3 * (f[0] + f[64] + 4 * sum(f[1:64:2]) + 2 * sum(f[2:63:2]))


def bitstate_figures(vis: np.ndarray, states: int) -> StoreFigures:
    m = vis.shape[0] * 64
    return StoreFigures("bitstate", states, vis.nbytes, m, K_BITS,
                        bitstate_omissions(states, m))


@dataclass(frozen=True)
class LevelResult:
    """A level-by-level search's outcome, with the figures of its store; `words`, the
    bitstate table's size, for a re-run that must make the same choices."""

    result: Result
    figures: StoreFigures
    words: int = 0


def explore_levels(initial: bytes, bits: np.ndarray, chunk, args: tuple, margin: int,
                   store: str, *, reason: Callable[[bytes], str],
                   deadlock_reason: str = "no step is enabled", limits: Limits | None = None,
                   progress: Callable[[Stats], None] | None = None, progress_every: float = 0.5,
                   clock: Callable[[], float] = time.perf_counter, started: float | None = None,
                   words: int = 0) -> LevelResult:
    """Breadth-first search from one initial row through the `store` ("hashcompact" or
    "bitstate"; `words`: the bitstate table's size, 0: from the memory limit), the level
    chunk's order being BFS's. A violation's trace is re-derived (`trace_of`)."""
    if store not in STORES[1:]:
        raise ValueError(f"store must be one of {STORES[1:]}")
    start = clock() if started is None else started
    limits = limits or Limits()
    watch = Watch(limits, progress, progress_every, clock, start)
    run = _Levels(initial, bits, chunk, args, margin, store, limits, watch, words)
    result = run.search(stats_of=lambda: Stats(run.states, run.transitions, run.depth,
                                               clock() - start, peak_rss()))
    if result.verdict == "violated":
        path = trace_of(initial, bits, chunk, args, margin, store, run.words, run.depth,
                        run.bad)
        if path is None:
            result = Result("inconclusive", limit="interrupted", stats=result.stats)
        else:
            reason_ = deadlock_reason if result.kind == "deadlock" else reason(path[-1])
            result = Result("violated", result.kind, reason_, path, result.stats)
    return LevelResult(result, run.figures(), run.words)


def trace_of(initial: bytes, bits: np.ndarray, chunk, args: tuple, margin: int, store: str,
             words: int, depth: int, bad: int) -> tuple | None:
    """The path to the state at index `bad` of level `depth`: the same search again, keeping
    each level's parent indices, then once more, keeping the rows on the path (None: Ctrl-C)."""
    if depth == 0:
        return (initial,)
    try:
        first = _Levels(initial, bits, chunk, args, margin, store, Limits(), None, words,
                        until=depth, keep_parents=True)
        first.search()
        chain = [bad]
        for level in range(depth, 0, -1):
            chain.append(int(first.parents[level][chain[-1]]))
        chain.reverse()
        second = _Levels(initial, bits, chunk, args, margin, store, Limits(), None, words,
                         until=depth, capture=chain)
        second.search()
    except KeyboardInterrupt:
        return None
    return tuple(second.captured)


class _Levels:
    """One level-by-level search (see the module): the frontiers, the visited set, counts."""

    def __init__(self, initial: bytes, bits, chunk, args, margin, store, limits: Limits,
                 watch: Watch | None, words: int, until: int | None = None,
                 keep_parents: bool = False, capture: list[int] | None = None) -> None:
        self.initial, self.bits, self.chunk, self.args, self.margin = initial, bits, chunk, \
            args, margin
        self.kind = HASHCOMPACT if store == "hashcompact" else BITSTATE
        self.store, self.limits, self.watch = store, limits, watch
        if self.kind == BITSTATE:
            self.words = words or bitstate_words(limits.memory)
            self.vis = zeroed_words(self.words)
        else:
            self.words, self.vis = 0, hc_table(4 * margin)
        self.until, self.keep_parents, self.capture = until, keep_parents, capture
        self.parents: list[np.ndarray] = [np.zeros(1, np.int32)]
        self.captured: list[bytes] = []
        self.states = self.transitions = self.depth = 0
        self.bad = -1

    def figures(self) -> StoreFigures:
        if self.kind == HASHCOMPACT:
            return StoreFigures("hashcompact", self.states, self.vis.nbytes, HC_BITS, 1,
                                hc_omissions(self.states))
        return bitstate_figures(self.vis, self.states)

    def _row(self, packed: np.ndarray) -> bytes:
        row = np.zeros(len(self.initial), np.uint8)
        unpack(packed, self.bits, row)
        return row.tobytes()

    def search(self, stats_of: Callable[[], Stats] | None = None) -> Result:
        width = packed_width(self.bits)
        first = packed_row(self.initial, self.bits)
        cur = np.zeros((max(1, 4 * self.margin), width), np.uint8)
        cur[0] = first
        ncur = 1
        visit_one(self.vis, self.kind, np.uint64(row_hash(first)))
        nxt = np.empty((4 * self.margin, width), np.uint8)
        npar = np.empty(4 * self.margin, np.int32)
        counters = np.array([1, 0, 0, 0, 0], np.int64)
        limits = self.limits
        max_states = -1 if limits.max_states is None else limits.max_states

        def sync() -> None:
            self.states, self.transitions = int(counters[STATES]), int(counters[TRANSITIONS])
            self.depth = int(counters[DEPTH])

        def stats() -> Stats:
            sync()
            return stats_of() if stats_of else Stats(self.states, self.transitions,
                                                      self.depth, 0.0, 0)

        if self.capture is not None:
            self.captured.append(self.initial)
        try:
            if self.watch is not None and (stop := self.watch.poll(stats)) is not None:
                return stop
            while True:
                code = self.chunk(cur, ncur, nxt, npar, counters, self.vis, self.kind, CHUNK,
                                  max_states, self.margin, self.bits, *self.args)
                if code == GROW:
                    nn = int(counters[NEXT])
                    if nn + self.margin > nxt.shape[0]:
                        if self.watch is not None and not self.watch.fits(
                                nxt.nbytes + npar.nbytes):
                            return Result("inconclusive", limit=over_budget(self.watch.memory),
                                          stats=stats())
                        cap = max(2 * nxt.shape[0], nn + self.margin)
                        nxt, npar = _fastbfs.grown(nxt, nn, cap), _fastbfs.grown(npar, nn, cap)
                    if self.kind == HASHCOMPACT and must_grow(self.vis, self.kind, 0,
                                                              self.margin, nxt):
                        n = int(self.vis[-1])
                        size = hc_table(n + self.margin)
                        if self.watch is not None and not self.watch.fits(size.nbytes):
                            return Result("inconclusive", limit=over_budget(self.watch.memory),
                                          stats=stats())
                        _rehash(self.vis, size)
                        size[-1] = n
                        self.vis = size
                    continue
                if code == DONE:
                    nn = int(counters[NEXT])
                    if nn == 0:
                        sync()
                        return Result("holds", stats=stats())
                    if self.keep_parents:
                        self.parents.append(npar[:nn].copy())
                    cur, nxt = nxt, cur
                    ncur = nn
                    npar = np.empty(max(nxt.shape[0], 1), np.int32)
                    counters[CURSOR], counters[NEXT] = 0, 0
                    counters[DEPTH] += 1
                    level = int(counters[DEPTH])
                    if self.capture is not None and level < len(self.capture):
                        self.captured.append(self._row(cur[self.capture[level]]))
                    if self.until is not None and level == self.until:
                        return Result("inconclusive", limit="depth", stats=stats())
                    continue
                if code in (DEADLOCK, VIOLATION):
                    self.bad = int(counters[CURSOR])
                    kind = "deadlock" if code == DEADLOCK else "violation"
                    return Result("violated", kind, stats=stats())
                if code == MAX_STATES:
                    return Result("inconclusive", limit=f"max states {limits.max_states}",
                                  stats=stats())
                if code != BUDGET:
                    raise AssertionError(f"level chunk returned {code}")
                if self.watch is not None and (stop := self.watch.poll(stats)) is not None:
                    return stop
        except KeyboardInterrupt:
            if self.watch is None:
                raise
            return Result("inconclusive", limit="interrupted", stats=stats())


@njit(cache=True)
def visit_one(vis, kind, h) -> bool:
    """`visit`, from Python."""
    return visit(vis, kind, h)
