"""Control states that no reachable global state visits, and transitions that no reachable
step takes, after a complete search.

A verdict is only as good as the behaviour it covers: a protocol whose `Comm` state is never
reached is trivially free of deadlocks in `Comm`. SPIN reports "unreached in proctype" after a
full search; `check_network` does the same per template (a state counts as reached when some
instance of the template is in it in some reachable global state; a transition as taken when
some instance takes it in some step between reachable states). States come from one pass over
the states the search stored; transitions (asked for: `fsmspec check --coverage`) expand every
stored state once more, about the search's own time.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fsmspec.lang.model import Protocol
from fsmspec.semantics import kernel
from fsmspec.semantics.network import Network, State
from verify import fastbfs
from verify.fastbfs import packed_width, slot_bits, unpack
from verify.jitcache import refresh

refresh(__file__, fastbfs.__file__, kernel.__file__)


@njit(cache=True)
def _seen(store, n, bits, nm, radix):
    """seen[m, v]: machine slot m holds local state v in one of the n stored rows."""
    seen = np.zeros((nm, radix), np.bool_)
    row = np.zeros(bits.shape[1], np.uint8)
    for s in range(n):
        unpack(store[s], bits, row)
        for m in range(nm):
            seen[m, row[m]] = True
    return seen


@njit(cache=True)
def _taken(store, n, bits, prog, out, desc, entry_transition, taken):
    """taken[m, t]: machine m takes its template's transition t in a step from a stored row."""
    state = np.zeros(prog[kernel.H_W], np.uint8)
    for s in range(n):
        unpack(store[s], bits, state)
        k = kernel.expand(state, prog, kernel.ACTIVE, 0, True, out, desc)
        for i in range(k):
            if desc[i, 0] == kernel.LOCAL or desc[i, 0] == kernel.RV:
                taken[desc[i, 1], entry_transition[desc[i, 2]]] = True
            if desc[i, 0] == kernel.RV:
                taken[desc[i, 3], entry_transition[desc[i, 4]]] = True


class Coverage:
    """Collects the local states of every machine over the states of a search, and with
    `transitions` the transitions taken in their steps."""

    def __init__(self, net: Network, transitions: bool = False) -> None:
        self.net = net
        self.seen = np.zeros((len(net.machines), max(
            [mi.size for mi in net.machine_info] or [1])), bool)
        self.taken = np.zeros((len(net.machines), max(
            [len(m.template.transitions) for m in net.machines] or [1])), bool) \
            if transitions else None
        self._stored: tuple[np.ndarray, int] | None = None  # a compiled search's store (keep)

    def visit(self, state: State) -> None:
        """One stored state (the explicit engine's `visit`)."""
        for m in range(len(self.net.machines)):
            self.seen[m, state[m]] = True
        if self.taken is not None:
            for step, _ in self.net.successors(state):
                for move in step.moves:
                    self.taken[move.machine, move.transition] = True

    def keep(self, store: np.ndarray, _parent, _table, counters: np.ndarray) -> None:
        """The `on_stop` of a compiled search: its store, read by `fields` if it holds."""
        self._stored = (store, int(counters[fastbfs.STATES]))

    def fields(self, verdict: str) -> dict:
        """`CheckReport`'s `unreached` and `untaken` for a search that ended with `verdict`:
        known only when it holds (it stored every reachable state), else None."""
        stored, self._stored = self._stored, None  # the store is let go
        if verdict != "holds":
            return {"unreached": None, "untaken": None}
        if stored is not None:
            self.rows(*stored)
        return {"unreached": self.unreached(), "untaken": self.untaken()}

    def rows(self, store: np.ndarray, n: int) -> None:
        """The first n rows of a compiled store (packed as `fsmspec.checks.safety` packs them)."""
        flat = self.net.program
        bits = slot_bits(flat.radix)
        assert store.shape[1] == packed_width(bits)
        nm = len(self.net.machines)
        self.seen[:, :] |= _seen(store, n, bits, nm, self.seen.shape[1])
        if self.taken is not None:
            out, desc = flat.buffers()
            entry_transition = np.array([e.transition for e in flat.entries] or [0], np.int64)
            _taken(store, n, bits, flat.prog, out, desc, entry_transition, self.taken)

    def _used(self, used) -> dict[str, set[int]]:
        """Per template name, what its instances used: `used(m)` gives machine m's used item
        numbers (state or transition indices)."""
        got: dict[str, set[int]] = {}
        for m, machine in enumerate(self.net.machines):
            got.setdefault(machine.template.name, set()).update(used(m))
        return got

    def states_used(self) -> dict[str, set[int]]:
        """Per template name, the indices of the control states some instance visits."""
        minfo = self.net.machine_info
        return self._used(
            lambda m: {minfo[m].split(int(v))[0] for v in np.flatnonzero(self.seen[m])})

    def transitions_used(self) -> dict[str, set[int]] | None:
        """Per template name, the indices of the transitions some instance takes (None when
        transitions were not collected)."""
        if self.taken is None:
            return None
        return self._used(lambda m: {int(t) for t in np.flatnonzero(self.taken[m])})

    def unreached(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """(template, control states no instance ever visits), for templates with such states,
        in declaration order; a template with no instance on this topology has all of them."""
        return unreached(self.net.protocol, [self])

    def untaken(self) -> tuple[tuple[str, tuple[int, ...]], ...] | None:
        """(template, indices of the transitions no instance takes), as `unreached`; None
        when transitions were not collected."""
        return untaken(self.net.protocol, [self])


def _missing(protocol: Protocol, used: list[dict[str, set[int]]], items) -> tuple:
    """(template, what of `items(template)` no instance used in any of `used`), for the
    protocol's templates missing any (templates not in the protocol, such as the compositional
    check's stand-ins, are not reported)."""
    out = []
    for t in protocol.templates:
        got = set().union(*(u.get(t.name, set()) for u in used))
        missing = tuple(x for k, x in items(t) if k not in got)
        if missing:
            out.append((t.name, missing))
    return tuple(out)


def unreached(protocol: Protocol, covers: list[Coverage]) -> tuple:
    """`Coverage.unreached` over several searches (the compositional check's link networks):
    a state counts as reached when one of them reaches it."""
    return _missing(protocol, [c.states_used() for c in covers],
                    lambda t: ((k, s.name) for k, s in enumerate(t.states)))


def untaken(protocol: Protocol, covers: list[Coverage]) -> tuple | None:
    """`Coverage.untaken` over several searches, as `unreached`."""
    used = [c.transitions_used() for c in covers]
    if any(u is None for u in used):
        return None
    return _missing(protocol, used,  # type: ignore[arg-type]
                    lambda t: ((tr.index, tr.index) for tr in t.transitions))


class Unknown:
    """The coverage of a search whose states are not at hand afterwards (a store that keeps
    hashes, states spread over workers): not known, whatever the verdict."""

    def fields(self, verdict: str) -> dict:
        return {"unreached": None, "untaken": None}
