"""Compiled search over fixed-width uint8 state rows: breadth-first, or in the order of the
caller's chunk (`fsmspec.checks.safety` also has a depth-first one).

The same search as `verify.bfs.explore` (same discovery order, counts, depth, verdicts and
shortest counterexamples), with the visited set as an open-addressing hash table (uint32 slots,
linear probing, filled to 70 % at most and to 47 % after it grows) over a packed store of rows
(uint8, one row per state), parents in an int32 array, and the discovery order doubling as the
BFS queue.

The system is not passed in as a compiled function (numba's first-class functions): a search
taking one is specialised per function passed, we did not verify that numba's on-disk cache
(`cache=True`) serves it, and cold-start latency matters for the command line. Instead the caller
writes a compiled *chunk* function (see `fsmspec.checks.safety`) that expands up to `budget` states
with `pack`, `insert` and `unpack` below and returns one of the codes below. This module drives
it: it grows the store and the table between chunks, checks the time limit and reports progress
every chunk, and builds the same `Result` and `Stats` as `verify.explore`.

Rows are stored bit-packed (`pack`, `unpack`: slot i in bits[0, i] bits, `slot_bits`); at most
MAX_ROWS (2^31 - 2, the int32 parents) states are stored, beyond that the result is
inconclusive. The
store and parent arrays are reserved for half the RAM up front: pages that are never written
cost nothing, so they grow without copies.

Chunk convention:
    chunk(store, parent, table, counters, budget, max_states, margin, bits, *args)
    counters = [states, cursor, level_end, depth, transitions] (int64, updated in place); it
    unpacks store[cursor] to expand it and packs each successor before `insert`;
    return GROW before expanding a state when `must_grow(...)`; DEADLOCK or VIOLATION with
    counters[CURSOR] at the bad state; MAX_STATES after the expansion that exceeded max_states
    (max_states < 0: none); BUDGET after `budget` expansions; DONE when the queue is empty;
    FULL before expanding a state when storage of the chunk's own (a stack) might overflow.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numba import njit

from verify import jit
from verify.bfs import Limits, Result, Stats, Watch
from verify.jit import prefetch_item as _prefetch_item  # an LLVM intrinsic, or a no-op
from verify.jitcache import refresh
from verify.memory import over_budget, peak_rss, reservable, rss_bytes

refresh(__file__, jit.__file__)  # the prefetch intrinsic is compiled into the kernels here

DONE, BUDGET, GROW, DEADLOCK, VIOLATION, MAX_STATES, FULL = range(7)
STATES, CURSOR, LEVEL_END, DEPTH, TRANSITIONS = range(5)

CHUNK = 8192  # expansions between two returns to Python, at most
CHUNK_FIRST = 64  # the first chunk's: a state of a large team takes milliseconds to expand
CHUNK_SECONDS = 0.05  # a chunk's aim: the limits and Ctrl-C are checked between two


def chunk_budget(budget: int, seconds: float) -> int:
    """The next chunk's expansions after `budget` took `seconds`: doubled while chunks are
    quick, halved while slow (8192 states of 400 machines took minutes past a time limit);
    the search order does not depend on it."""
    if seconds < CHUNK_SECONDS / 2:
        return min(2 * budget, CHUNK)
    if seconds > 2 * CHUNK_SECONDS:
        return max(budget // 2, 1)
    return budget


@njit(cache=True, inline="always")
def mix(x) -> np.uint64:
    """splitmix64's finaliser: a bijection of the 64-bit words that scatters every input bit."""
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


_SEED = np.uint64(0x9E3779B97F4A7C15)


@njit(cache=True, inline="always")
def row_hash(row) -> np.uint64:
    """The hash of a packed row: its little-endian 8-byte words chained through `mix`. For a
    row of at most 8 bytes it is a bijection of the row."""
    h = _SEED
    w = np.uint64(0)
    for j in range(row.shape[0]):
        w |= np.uint64(row[j]) << np.uint64(8 * (j & 7))
        if j & 7 == 7:
            h = mix(h ^ w)
            w = np.uint64(0)
    if row.shape[0] & 7:
        h = mix(h ^ w)
    return h


# A table has size + 1 uint32 entries: slots 0 .. size - 1 (linear probing from `_home`, at most
# FILL_TENTHS / 10 full, 47 % after it grows) and, last, ib = size.bit_length(). A slot holds the
# row index + 1 in its low ib bits (0: empty) and the bits of the hash above them as a tag, so
# that a probe rarely reads a stored row that differs.
MAX_ROWS = (1 << 31) - 2  # parents are int32
FILL_TENTHS = 7


@njit(cache=True, inline="always")
def _home(h, size) -> np.uint64:
    """The slot probing starts at: the high 32 bits of h scaled to 0 .. size - 1 (size < 2^32)."""
    return ((h >> np.uint64(32)) * np.uint64(size)) >> np.uint64(32)


@njit(cache=True, inline="always")
def prefetch(table, h) -> None:
    """Start fetching the first slot `h` probes."""
    _prefetch_item(table, np.intp(_home(h, table.shape[0] - 1)))


@njit(cache=True, inline="always")
def _index_mask(table) -> np.uint64:
    """The low bits of a slot that hold the row index + 1 (their number is the last entry)."""
    return (np.uint64(1) << np.uint64(table[table.shape[0] - 1])) - np.uint64(1)


@njit(cache=True, inline="always")
def _tag(h, index) -> np.uint64:
    """The bits of hash h that a slot keeps above the index."""
    return h & ~index & np.uint64(0xFFFFFFFF)


@njit(cache=True, inline="always")
def _next(i, size) -> np.uint64:
    """The slot linear probing looks at after slot i."""
    i += np.uint64(1)
    return i if i < size else np.uint64(0)


@njit(cache=True, inline="always")
def touch(store, table, h) -> np.uint64:
    """Read the first slot and row `h` probes (lets a batch of probes overlap in memory)."""
    index = _index_mask(table)
    k = np.uint64(table[_home(h, table.shape[0] - 1)])
    if k == 0 or (k & ~index) != _tag(h, index):
        return np.uint64(0)
    return np.uint64(store[np.int64(k & index) - 1, 0])


@njit(cache=True, inline="always")
def _probe(store, table, row, h) -> tuple:
    """Linear probing for packed `row` (hash h): (its slot, its index), or (the empty slot
    that ends the probe, -1) when the row is not stored."""
    size = table.shape[0] - 1
    index = _index_mask(table)
    tag = _tag(h, index)
    width = store.shape[1]
    i = _home(h, size)
    while True:
        k = np.uint64(table[i])
        if k == 0:
            return i, -1
        if (k & ~index) == tag:
            r = np.int64(k & index) - 1
            same = True
            for j in range(width):
                if store[r, j] != row[j]:
                    same = False
                    break
            if same:
                return i, r
        i = _next(i, size)


@njit(cache=True, inline="always")
def insert(store, table, n, row, h) -> int:
    """The index of packed `row` (hash h) in the store; a new one is appended at index n."""
    i, r = _probe(store, table, row, h)
    if r >= 0:
        return r
    for j in range(store.shape[1]):
        store[n, j] = row[j]
    table[i] = np.uint32(_tag(h, _index_mask(table)) | np.uint64(n + 1))
    return n


@njit(cache=True, inline="always")
def find(store, table, row, h) -> int:
    """The index of packed `row` (hash h) in the store, -1 when it is not there."""
    return _probe(store, table, row, h)[1]


@njit(cache=True)
def add(store, table, n, row) -> int:
    """`insert`, hashing the row."""
    return insert(store, table, n, row, row_hash(row))


def table_size(states: int) -> int:
    """The entries of `new_table(states)`: slots at two thirds of the fill limit, and one."""
    # Slots are found from 32 bits of the hash (`_home`); 2^32 - 1 of them take MAX_ROWS.
    return min(max(1 << 12, -(-states * 15 // FILL_TENTHS)), (1 << 32) - 1) + 1


def new_table(states: int) -> np.ndarray:
    """An empty table for `states` rows, at two thirds of the fill limit."""
    size = table_size(states) - 1
    table = np.zeros(size + 1, dtype=np.uint32)
    table[size] = size.bit_length()
    return table


@njit(cache=True)
def rehash(store, n, table) -> None:
    """Enter rows 0 .. n-1 (all different) into an empty table, 64 at a time: hash,
    prefetch, then place."""
    size = table.shape[0] - 1
    index = _index_mask(table)
    hs = np.empty(64, np.uint64)
    for base in range(0, n, 64):
        m = min(64, n - base)
        for j in range(m):
            hs[j] = row_hash(store[base + j])
            prefetch(table, hs[j])
        for j in range(m):  # rows differ: the first empty slot is the row's (as `insert`)
            i = _home(hs[j], size)
            while table[i] != 0:
                i = _next(i, size)
            table[i] = np.uint32(_tag(hs[j], index) | np.uint64(base + j + 1))


@njit(cache=True, inline="always")
def table_full(n, margin, table) -> bool:
    """Whether `margin` more states than `n` might pass the table's fill limit."""
    return (n + margin) * 10 > (table.shape[0] - 1) * FILL_TENTHS


@njit(cache=True, inline="always")
def must_grow(n, margin, store, table) -> bool:
    """Whether `margin` more states might not fit the store or the table's fill limit."""
    return n + margin > store.shape[0] or table_full(n, margin, table)


@njit(cache=True, inline="always")
def pack(row, bits, out) -> np.uint64:
    """Pack a row of small integers into bytes `out` as the layout `bits` (`slot_bits`) says,
    little-endian; returns `row_hash(out)`."""
    if out.shape[0] <= 8:  # one word, so `row_hash(out)` is one `mix` of it
        w = np.uint64(0)
        for i in range(row.shape[0]):  # independent shifts: the loop vectorizes
            w |= np.uint64(row[i]) << np.uint64(bits[1, i])
        for j in range(out.shape[0]):
            out[j] = (w >> np.uint64(8 * j)) & np.uint64(255)
        return mix(_SEED ^ w)
    acc = np.uint64(0)
    fill = 0
    j = 0
    for i in range(row.shape[0]):
        acc |= np.uint64(row[i]) << np.uint64(fill)
        fill += bits[0, i]
        if fill >= 8:  # bits[0, i] <= 8: one byte at most is complete
            out[j] = acc & np.uint64(255)
            acc >>= np.uint64(8)
            fill -= 8
            j += 1
    if j < out.shape[0]:
        out[j] = acc & np.uint64(255)
    return row_hash(out)


@njit(cache=True, inline="always")
def unpack(packed, bits, row) -> None:
    """The inverse of `pack`."""
    acc = np.uint64(0)
    fill = 0
    j = 0
    for i in range(row.shape[0]):
        b = bits[0, i]
        if fill < b:  # b <= 8: one more byte is enough
            acc |= np.uint64(packed[j]) << np.uint64(fill)
            fill += 8
            j += 1
        row[i] = acc & ((np.uint64(1) << np.uint64(b)) - np.uint64(1))
        acc >>= np.uint64(b)
        fill -= b


def slot_bits(radix) -> np.ndarray:
    """The layout of a packed row for slots holding 0 .. radix[i] - 1: row 0 the bits of each
    slot (at most 8: rows are uint8), row 1 the bit where it starts (below 64 for rows of at most
    8 bytes, where `pack` shifts each slot into one word by it)."""
    width = np.array([max(0, int(r - 1).bit_length()) for r in radix], dtype=np.int64)
    offset = np.concatenate([[0], np.cumsum(width)[:-1]]).astype(np.int64) & 63
    return np.stack([width, offset])


def packed_width(bits: np.ndarray) -> int:
    """The bytes of a row packed with the layout `bits` (at least one)."""
    return (int(bits[0].sum()) + 7) // 8 or 1


def packed_row(state: bytes, bits: np.ndarray) -> np.ndarray:
    """`state` (one byte a slot) packed as the layout `bits` says."""
    row = np.zeros(packed_width(bits), np.uint8)
    pack(np.frombuffer(state, np.uint8).copy(), bits, row)
    return row


def _reserve(rows: int, width: int, max_memory: int | None = None) -> int:
    """Rows to reserve: untouched pages cost no memory, so reserve for half of what the memory
    limit, the RAM and the address-space limit allow (`verify.memory.reservable`)."""
    return max(rows, min(MAX_ROWS, reservable(max_memory) // (width + 4)))


def explore_rows(initial: bytes, bits: np.ndarray, chunk, args: tuple, margin: int, *,
                 reason: Callable[[bytes], str], deadlock_reason: str = "no step is enabled",
                 limits: Limits | None = None, progress: Callable[[Stats], None] | None = None,
                 progress_every: float = 0.5,
                 clock: Callable[[], float] = time.perf_counter,
                 started: float | None = None,
                 on_chunk: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
                                    bool | None] | None = None,
                 on_stop: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], None] | None
                 = None,
                 ) -> Result:
    """Explore from one initial row (packed in the store as the layout `bits` says); `reason(state)`
    explains a VIOLATION. States in the trace are bytes, one per slot, like `initial`.
    `on_chunk(store, parent, table, counters)`, when given, is called after every chunk (e.g.
    to collect what the chunk recorded besides states, or to search the states stored so far);
    when it returns True the search ends there, inconclusive with the limit "stopped" (the
    caller has its answer); `on_stop`, the same once, with the final
    arrays, whatever the outcome but Ctrl-C (e.g. to search the stored states further).
    `started`: the clock's reading when the check began, if before this search (a probe ran
    first): the time limit and the elapsed time count from it."""
    start = clock() if started is None else started
    width = packed_width(bits)
    limits = limits or Limits()
    max_states = -1 if limits.max_states is None else limits.max_states
    cap = _reserve(4 * margin, width, limits.max_memory)
    if max_states >= 0:
        cap = min(cap, max_states + 2 * margin + 1)
    while True:  # an address-space limit we could not read: reserve less
        try:
            store = np.empty((cap, width), dtype=np.uint8)
            parent = np.empty(cap, dtype=np.int32)
            break
        except MemoryError:
            if cap <= 4 * margin:
                raise
            cap = max(4 * margin, cap // 2)
    table = new_table(4 * margin)
    add(store, table, 0, packed_row(initial, bits))
    parent[0] = -1
    counters = np.array([1, 0, 1, 0, 0], dtype=np.int64)
    watch = Watch(limits, progress, progress_every, clock, start)

    def stats() -> Stats:
        return Stats(int(counters[STATES]), int(counters[TRANSITIONS]), int(counters[DEPTH]),
                     clock() - start, peak_rss())

    def path_to(k: int) -> tuple:
        path = []
        row = np.zeros(len(initial), dtype=np.uint8)
        while k >= 0:
            unpack(store[k], bits, row)
            path.append(row.tobytes())
            k = int(parent[k])
        return tuple(reversed(path))

    def search() -> Result:
        nonlocal store, parent, table
        try:
            if (stop := watch.poll(stats)) is not None:  # a limit passed already
                return stop
            budget = CHUNK_FIRST
            while True:
                began = clock()
                code = chunk(store, parent, table, counters, budget, max_states, margin, bits,
                             *args)
                budget = chunk_budget(budget, clock() - began)
                if on_chunk is not None and on_chunk(store, parent, table, counters):
                    return Result("inconclusive", limit="stopped", stats=stats())
                if code == GROW:
                    n = int(counters[STATES])
                    if n + margin > MAX_ROWS:
                        return Result("inconclusive", limit=f"state store full ({MAX_ROWS} states)",
                                      stats=stats())
                    cap = _room(n, margin, store, table, watch.memory)
                    if cap < 0:
                        return Result("inconclusive", limit=over_budget(watch.memory),
                                      stats=stats())
                    if cap > store.shape[0]:
                        store = grown(store, n, cap)
                        parent = grown(parent, n, cap)
                    if table_full(n, margin, table):
                        del table  # before the new one is allocated: the rows are in the store
                        table = new_table(n + margin)
                        rehash(store, n, table)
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
                if code == FULL:
                    return Result("inconclusive", limit=f"state store full "
                                  f"({int(counters[STATES])} states)", stats=stats())
                if (stop := watch.poll(stats)) is not None:
                    return stop
        except KeyboardInterrupt:
            return Result("inconclusive", limit="interrupted", stats=stats())

    result = search()
    if on_stop is not None and result.limit != "interrupted":  # Ctrl-C may cut a rehash
        on_stop(store, parent, table, counters)
    return result


def _room(n: int, margin: int, store: np.ndarray, table: np.ndarray, memory: int) -> int:
    """The rows the store should have to go on from `n` stored (its present size when it
    need not grow), or -1 when growing it, or the table, would pass `memory` bytes: doubling
    copies the stored rows (both copies are resident a moment) and later fills the rest, a
    larger table replaces the old one."""
    rows = store.shape[0]
    need, avail = 0, memory - rss_bytes()
    if table_full(n, margin, table):
        need += 4 * (table_size(n + margin) - table.shape[0])
    if n + margin <= rows:
        return rows if need <= avail else -1
    row = store.shape[1] + 4  # a row and its parent
    rows = min(max(2 * rows, n + margin), MAX_ROWS + 1, n + max(avail - need, 0) // row)
    if rows < n + margin or need + max(n, rows - n) * row > avail:
        return -1
    return rows


def grown(a: np.ndarray, n: int, cap: int) -> np.ndarray:
    b = np.empty((cap,) + a.shape[1:], dtype=a.dtype)
    b[:n] = a[:n]
    return b
