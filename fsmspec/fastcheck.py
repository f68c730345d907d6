"""The compiled checker: `verify.fastbfs` driving the network kernel (`fsmspec.kernel`).

It explores exactly what `verify.explore` explores with `Network.successor_states`,
`Network.violation` and "not every machine at an end state" as the deadlock predicate (same
order, counts, depth, verdict and counterexample); it needs states that are bytes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from verify import Limits, Result, Stats
from verify.fastbfs import (
    BUDGET,
    CURSOR,
    DEADLOCK,
    DEPTH,
    DONE,
    GROW,
    LEVEL_END,
    MAX_STATES,
    STATES,
    TRANSITIONS,
    VIOLATION,
    explore_rows,
    insert,
    must_grow,
    pack,
    slot_bits,
    touch,
    unpack,
)

from . import kernel
from .network import Network


@njit(cache=True)
def _chunk(store, parent, table, counters, budget, max_states, margin, bits, prog, out, desc,
           hashes, packed, state) -> int:
    n, cursor, level_end = counters[STATES], counters[CURSOR], counters[LEVEL_END]
    depth, transitions = counters[DEPTH], counters[TRANSITIONS]
    checks = prog[kernel.H_HAS_OVER] or prog[kernel.H_HAS_POVER]
    code = DONE
    done = 0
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
        unpack(store[cursor], bits, state)
        if checks and kernel.violates(state, prog, out, desc):
            code = VIOLATION
            break
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        transitions += k
        for i in range(k):  # pack and hash all, then probe all: the memory reads overlap
            hashes[i] = pack(out[i], bits, packed[i])
        for i in range(k):
            hashes[k] ^= touch(store, table, hashes[i])
        for i in range(k):
            if insert(store, table, n, packed[i], hashes[i]) == n:
                parent[n] = cursor
                n += 1
        if k == 0 and not kernel.all_end(state, prog):
            code = DEADLOCK
            break
        cursor += 1
        done += 1
        if 0 <= max_states < n:
            code = MAX_STATES
            break
    counters[STATES], counters[CURSOR], counters[LEVEL_END] = n, cursor, level_end
    counters[DEPTH], counters[TRANSITIONS] = depth, transitions
    return code


def explore_network(net: Network, limits: Limits | None = None,
                    progress: Callable[[Stats], None] | None = None, **kw) -> Result:
    """Check `net` (whose states must be bytes) for deadlocks and violations, compiled."""
    if not isinstance(net.initial_state, bytes):
        raise TypeError("the compiled checker needs a network whose states are bytes")
    flat = net._flat
    out, desc = flat.buffers()
    hashes = np.zeros(flat.bound + 1, np.uint64)
    bits = slot_bits(flat.radix)
    packed = np.zeros((flat.bound, (int(bits.sum()) + 7) // 8 or 1), np.uint8)
    state = np.zeros(flat.width, np.uint8)
    return explore_rows(net.initial_state, bits, _chunk,
                        (flat.prog, out, desc, hashes, packed, state), flat.bound,
                        reason=lambda s: net.violation(s) or "", limits=limits,
                        progress=progress, **kw)
