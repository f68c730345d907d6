"""Control states that no reachable global state visits, after a complete search.

A verdict is only as good as the behaviour it covers: a protocol whose `Comm` state is never
reached is trivially free of deadlocks in `Comm`. SPIN reports "unreached in proctype" after a
full search; `check_network` does the same per template (a state counts as reached when some
instance of the template is in it in some reachable global state). Computed from the states
the search stored, so it costs one pass over them and no more exploration.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from verify import fastbfs
from verify.fastbfs import packed_width, slot_bits, unpack
from verify.jitcache import refresh

from .network import Network, State

refresh(__file__, fastbfs.__file__)


@njit(cache=True)
def _seen(store, n, bits, nm, radix):
    """seen[m, v]: machine slot m holds local state v in one of the n stored rows."""
    seen = np.zeros((nm, radix), np.bool_)
    row = np.zeros(bits.shape[0], np.uint8)
    for s in range(n):
        unpack(store[s], bits, row)
        for m in range(nm):
            seen[m, row[m]] = True
    return seen


class Coverage:
    """Collects the local states of every machine over the states of a search."""

    def __init__(self, net: Network) -> None:
        self.net = net
        self.seen = np.zeros((len(net.machines), max(
            [mi.size for mi in net._minfo] or [1])), bool)

    def visit(self, state: State) -> None:
        """One stored state (the explicit engine's `visit`)."""
        for m in range(len(self.net.machines)):
            self.seen[m, state[m]] = True

    def rows(self, store: np.ndarray, n: int) -> None:
        """The first n rows of a compiled store (packed as `fsmspec.fastcheck` packs them)."""
        flat = self.net._flat
        bits = slot_bits(flat.radix)
        assert store.shape[1] == packed_width(bits)
        nm = len(self.net.machines)
        self.seen[:, :] |= _seen(store, n, bits, nm, self.seen.shape[1])

    def unreached(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """(template, control states no instance ever visits), for templates with instances
        and such states, in declaration order."""
        reached: dict[str, set[int]] = {}
        for m, machine in enumerate(self.net.machines):
            mi = self.net._minfo[m]
            got = reached.setdefault(machine.template.name, set())
            got.update(mi.split(int(v))[0] for v in np.flatnonzero(self.seen[m]))
        out = []
        for t in self.net.protocol.templates:
            if t.name in reached:
                missing = tuple(s.name for k, s in enumerate(t.states) if k not in reached[t.name])
                if missing:
                    out.append((t.name, missing))
        return tuple(out)
