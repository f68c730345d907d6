"""The safety check through a store that keeps less than the states (`verify.stores`: hash
compaction, bitstate): the network kernel expands each level's frontier, and a counterexample,
re-derived by the store, is replayed on the network's own successor relation before it is
reported (a violation found is a real one; a "holds" carries the store's figures)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from fsmspec.checks.coverage import Unknown
from fsmspec.checks.report import CheckReport, safety_report
from fsmspec.lang import invariants as _invariants
from fsmspec.lang.invariants import NO_INVARIANTS, holds
from fsmspec.semantics import kernel
from fsmspec.semantics.network import Network
from textio.errors import Diagnostic
from verify import Limits, Result, Stats
from verify import stores as _stores
from verify.fastbfs import (
    BUDGET,
    CURSOR,
    DEADLOCK,
    DONE,
    GROW,
    MAX_STATES,
    STATES,
    TRANSITIONS,
    VIOLATION,
    pack,
    packed_width,
    slot_bits,
    unpack,
)
from verify.jit import njit
from verify.jitcache import refresh
from verify.stores import NEXT, STORES, explore_levels, must_grow, visit

refresh(__file__, kernel.__file__, _invariants.__file__, _stores.__file__)


class Level(NamedTuple):
    """What the level chunk reads besides the frontiers: the network, scratch buffers, the
    invariants and which violations count."""

    prog: np.ndarray
    out: np.ndarray
    desc: np.ndarray
    state: np.ndarray
    packed: np.ndarray
    inv: np.ndarray
    deadlocks: bool
    semantic: bool


@njit(cache=True, _nrt=False)
def _level_chunk(cur, ncur, nxt, npar, counters, vis, kind, budget, max_states, margin, bits,
                 t) -> int:
    """Expand up to `budget` states of the frontier `cur` (`verify.stores` convention)."""
    n, cursor, nn, transitions = counters[STATES], counters[CURSOR], counters[NEXT], \
        counters[TRANSITIONS]
    prog, out, desc, state, packed = t.prog, t.out, t.desc, t.state, t.packed
    checks = t.semantic and (prog[kernel.H_HAS_OVER] or prog[kernel.H_HAS_POVER])
    code = DONE
    done = 0
    while cursor < ncur:
        if done == budget:
            code = BUDGET
            break
        if must_grow(vis, kind, nn, margin, nxt):
            code = GROW
            break
        unpack(cur[cursor], bits, state)
        if (checks and kernel.violates(state, prog, out, desc)) or holds(state, t.inv) >= 0:
            code = VIOLATION
            break
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        if k == 0 and t.deadlocks and not kernel.all_end(state, prog):
            code = DEADLOCK
            break
        transitions += k
        for i in range(k):
            h = pack(out[i], bits, packed)
            if visit(vis, kind, h):
                for j in range(packed.shape[0]):
                    nxt[nn, j] = packed[j]
                npar[nn] = cursor
                nn += 1
                n += 1
        cursor += 1
        done += 1
        if 0 <= max_states < n:
            code = MAX_STATES
            break
    counters[STATES], counters[CURSOR], counters[NEXT] = n, cursor, nn
    counters[TRANSITIONS] = transitions
    return code


def explore_stored(net: Network, store: str, limits: Limits | None = None,
                   progress: Callable[[Stats], None] | None = None, *, deadlocks: bool = True,
                   invariants: bool = True, **kw) -> _stores.LevelResult:
    """`fsmspec.checks.safety.explore_network`'s breadth-first search through `store`
    ("hashcompact" or "bitstate"): the same states in the same order while no state is
    missed; its trace re-derived (`verify.stores.trace_of`)."""
    flat = net.program
    bits = slot_bits(flat.radix)
    try:
        out, desc = flat.buffers()
    except MemoryError:
        raise net.too_large() from None
    t = Level(flat.prog, out, desc, np.zeros(flat.width, np.uint8),
              np.zeros(packed_width(bits), np.uint8),
              net.invariant_program if invariants else NO_INVARIANTS, deadlocks, True)
    return explore_levels(net.initial_state, bits, _level_chunk, (t,), flat.bound, store,
                          reason=lambda s: net.violation(s, invariants) or "",
                          limits=limits, progress=progress, **kw)


def replays(net: Network, trace: tuple) -> bool:
    """Whether every step of `trace` (states) is a step of the network's successor relation
    from its initial state."""
    if not trace or trace[0] != net.initial_state:
        return False
    return all(b in net.successor_states(a) for a, b in zip(trace, trace[1:], strict=False))


def check_stored(net: Network, store: str, limits: Limits | None,
                 progress: Callable[[Stats], None] | None,
                 properties: tuple[str, ...]) -> CheckReport:
    """Deadlocks and invariants (as `properties` asks) through `store`: a violation with a
    counterexample that replays on the network's semantics, or a holds or inconclusive
    verdict with the store's figures (`CheckReport.store`)."""
    if store not in STORES[1:]:
        raise ValueError(f"store must be one of {STORES[1:]}")
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    run = explore_stored(net, store, limits or Limits(), progress, deadlocks=deadlocks,
                         invariants=invariants)
    result = run.result
    if result.verdict == "violated" and not replays(net, result.trace):
        result = Result("inconclusive", limit="a re-derived counterexample that does not "
                        "replay", stats=result.stats)
    report = safety_report(net, result, properties, "bfs", Unknown())
    return replace(report, store=run.figures)


def refusal(store: str, what: str, option: str, hint: str) -> Diagnostic:
    """Why `what` cannot run with `--store store`."""
    return Diagnostic("error", None, "--store",
                      f"--store {store} keeps no states, so {what} cannot run with it",
                      hint or f"drop {option} or use --store exact")
