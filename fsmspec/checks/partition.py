"""One worker's share of a distributed breadth-first search (`fsmspec.checks.distributed`):
the states whose hash it owns, in an exact store (`verify.fastbfs`'s table and packed rows),
and the tasks the driver runs on it, level by level.

A state's *key* in level d+1 is (the rank of its parent in level d) * B + (its index among the
parent's successors), B = the network's step bound + 1: the single-process search meets the
states of a level in the order of their keys, the first key of a state being the one it is
stored with. Each worker expands its share of level d (`expand`), sends each successor to its
owner with its key and its parent (worker << 40 | local index), and each owner enters the
candidates in key order (`absorb`, so the first key wins, as first discovery does); the ranks
of the new states, counted over every worker's keys (`rank`), are the order of level d+1.

The partitions live in this module's `PARTS`, per search id, in the worker's process: a worker
that dies takes its share with it, and the driver then ends the check inconclusive.
"""

from __future__ import annotations

import numpy as np

from fsmspec.lang import invariants as _invariants
from fsmspec.lang.invariants import holds
from fsmspec.semantics import kernel
from verify import fastbfs as _fastbfs
from verify.fastbfs import (
    DEADLOCK,
    DONE,
    VIOLATION,
    grown,
    insert,
    new_table,
    pack,
    packed_width,
    rehash,
    table_full,
    unpack,
)
from verify.jit import njit
from verify.jitcache import refresh
from verify.memory import rss_bytes

refresh(__file__, kernel.__file__, _invariants.__file__, _fastbfs.__file__)

PARTS: dict[str, Partition] = {}
SLICE = 1 << 14  # frontier states expanded per compiled call
REF = 40  # a parent reference: worker << REF | local index


@njit(cache=True, inline="always")
def _owner(h, workers) -> np.int64:
    """The worker that owns hash h: from bits the table's slot and tag do not lean on alone."""
    x = h ^ (h >> np.uint64(29))
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(32)
    return np.int64(x % np.uint64(workers))


@njit(cache=True)
def owner_of(h, workers) -> int:
    """`_owner`, from Python."""
    return _owner(np.uint64(h), workers)


@njit(cache=True, _nrt=False)
def _expand(store, c0, c1, ranks, r0, bits, prog, inv, deadlocks, semantic, out, desc, state,
            workers, base, rows, hashes, keys, srcs, owners, ks, bad, codes) -> int:
    """Expand local states c0 .. c1-1 (ranks[r0 + c - c0]: their ranks in the level): their
    successors, packed, into rows[m], hashes, keys (rank * base + index), srcs (the local
    state), owners; ks: each state's successor count; bad / codes: the bad states (a count in
    codes[0], their codes after it). Returns m."""
    checks = semantic and (prog[kernel.H_HAS_OVER] or prog[kernel.H_HAS_POVER])
    m = 0
    for c in range(c0, c1):
        unpack(store[c], bits, state)
        code = DONE
        k = 0
        if (checks and kernel.violates(state, prog, out, desc)) or holds(state, inv) >= 0:
            code = VIOLATION
        else:
            k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
            if k == 0 and deadlocks and not kernel.all_end(state, prog):
                code = DEADLOCK
        if code != DONE:
            bad[codes[0]] = c
            codes[codes[0] + 1] = code
            codes[0] += 1
            ks[c - c0] = 0
            continue
        ks[c - c0] = k
        rank = ranks[r0 + c - c0]
        for i in range(k):
            hashes[m] = pack(out[i], bits, rows[m])
            keys[m] = rank * base + i
            srcs[m] = c
            owners[m] = _owner(hashes[m], workers)
            m += 1
    return m


@njit(cache=True)
def _absorb(store, parent, table, n, rows, hashes, refs, order, fresh) -> int:
    """Enter candidates rows[order[j]] in that order; a new one is appended with its parent
    reference and marked in fresh[j]. Returns the new count of stored states."""
    for j in range(order.shape[0]):
        i = order[j]
        if insert(store, table, n, rows[i], hashes[i]) == n:
            parent[n] = refs[i]
            fresh[j] = True
            n += 1
    return n


class Partition:
    """The states one worker owns: store, table, parent references, and the level being
    expanded (local indices first .. n-1, with their global ranks)."""

    def __init__(self, index: int, workers: int, net: dict) -> None:
        self.index, self.workers, self.net = index, workers, net
        self.bits = net["bits"]
        self.width = packed_width(self.bits)
        self.store = np.empty((1 << 12, self.width), np.uint8)
        self.parent = np.empty(1 << 12, np.int64)
        self.table = new_table(1 << 12)
        self.n = self.first = 0
        self.ranks = np.zeros(0, np.int64)
        self.out, self.desc = net["buffers"]

    def room(self, more: int) -> None:
        """Make the store and the table take `more` states."""
        need = self.n + more
        if need > self.store.shape[0]:
            cap = max(2 * self.store.shape[0], need)
            self.store, self.parent = grown(self.store, self.n, cap), grown(self.parent,
                                                                             self.n, cap)
        if table_full(self.n, more, self.table):
            self.table = new_table(need)
            rehash(self.store, self.n, self.table)


def init(sid: str, index: int, workers: int, net: dict, initial: np.ndarray | None) -> int:
    """Create this worker's partition of search `sid`; the owner of the initial state (packed
    row `initial`, else None) stores it with rank 0. Returns the worker's pid."""
    import os  # noqa: PLC0415

    part = PARTS[sid] = Partition(index, workers, net)
    if initial is not None:
        part.store[0] = initial
        insert(part.store, part.table, 0, initial, np.uint64(_fastbfs.row_hash(initial)))
        part.parent[0] = -1
        part.n, part.ranks = 1, np.zeros(1, np.int64)
    return os.getpid()


def _part(sid: str) -> Partition:
    part = PARTS.get(sid)
    if part is None:
        raise LookupError(f"this worker holds no partition of search {sid} (it restarted)")
    return part


def expand(sid: str, *all_keys: np.ndarray) -> tuple:
    """Expand this worker's share of the level (after `rank`, given every worker's new keys):
    (summary, buckets). summary: (successors, bad states as (rank, local index, code), ranks
    and successor counts of the level's states); buckets[o]: the successors owner o gets
    (rows, hashes, keys, parent refs)."""
    if all_keys:
        rank(sid, *all_keys)
    part = _part(sid)
    net = part.net
    first, n = part.first, part.n
    bound = int(net["bound"])
    base = bound + 1
    pieces: list[list[tuple]] = [[] for _ in range(part.workers)]
    ks_all = np.zeros(n - first, np.int64)
    bad_all: list[tuple[int, int, int]] = []
    state = np.zeros(net["width"], np.uint8)
    for c0 in range(first, n, SLICE):
        c1 = min(n, c0 + SLICE)
        cap = (c1 - c0) * bound
        rows = np.empty((cap, part.width), np.uint8)
        hashes = np.empty(cap, np.uint64)
        keys, srcs, owners = (np.empty(cap, np.int64) for _ in range(3))
        bad = np.empty(c1 - c0, np.int64)
        codes = np.zeros(c1 - c0 + 1, np.int64)
        m = _expand(part.store, c0, c1, part.ranks, c0 - first, part.bits, net["prog"],
                    net["inv"], net["deadlocks"], net["semantic"], part.out, part.desc, state,
                    part.workers, base, rows, hashes, keys, srcs, owners,
                    ks_all[c0 - first:c1 - first], bad, codes)
        for j in range(int(codes[0])):
            c = int(bad[j])
            bad_all.append((int(part.ranks[c - first]), c, int(codes[j + 1])))
        refs = (np.int64(part.index) << REF) | srcs[:m]
        for o in range(part.workers):
            sel = owners[:m] == o
            pieces[o].append((rows[:m][sel], hashes[:m][sel], keys[:m][sel], refs[sel]))
    buckets = [tuple(np.concatenate([p[f] for p in ps]) if ps else
                     np.zeros((0, part.width) if f == 0 else 0,
                              np.uint8 if f == 0 else np.uint64 if f == 1 else np.int64)
                     for f in range(4)) for ps in pieces]
    summary = (int(ks_all.sum()), bad_all, part.ranks, ks_all)
    return summary, buckets


def absorb(sid: str, *buckets: tuple) -> tuple:
    """Enter the candidates every worker sent this one, in key order: (new states, this
    process's resident bytes) and the new states' keys."""
    part = _part(sid)
    rows = np.concatenate([b[0] for b in buckets])
    hashes = np.concatenate([b[1] for b in buckets])
    keys = np.concatenate([b[2] for b in buckets])
    refs = np.concatenate([b[3] for b in buckets])
    order = np.argsort(keys, kind="stable")
    part.room(len(order))
    fresh = np.zeros(len(order), np.bool_)
    old = part.n
    part.n = _absorb(part.store, part.parent, part.table, old, rows, hashes, refs, order, fresh)
    part.first = old
    new_keys = keys[order][fresh]
    return (part.n - old, rss_bytes()), new_keys


def below(keys: np.ndarray, cutoff: int) -> int:
    """How many of `keys` are below `cutoff`."""
    return int((keys < cutoff).sum())


def rank(sid: str, *all_keys: np.ndarray) -> int:
    """The ranks of this worker's new states in the next level: how many keys, over every
    worker, are below each of its own (keys are distinct: a parent and an index)."""
    part = _part(sid)
    mine = all_keys[part.index]
    ranks = np.zeros(len(mine), np.int64)
    for keys in all_keys:
        ranks += np.searchsorted(keys, mine)
    part.ranks = ranks
    return len(mine)


def lookup(sid: str, index: int) -> tuple[bytes, int]:
    """The state at local `index` (one byte a slot) and its parent reference (-1: none)."""
    part = _part(sid)
    row = np.zeros(part.net["width"], np.uint8)
    unpack(part.store[index], part.bits, row)
    return row.tobytes(), int(part.parent[index])


def forget(sid: str) -> bool:
    """Let the partition go."""
    return PARTS.pop(sid, None) is not None


def pick(value, *path: int):
    """value[path[0]][path[1]]...: one part of a task's result, where it lies."""
    for p in path:
        value = value[p]
    return value
