"""Symmetry reduction: the permutations of the vehicles that the compiled network is invariant
under, and a canonical representative of each global state's orbit.

Candidates are the automorphisms π of the communication graph (networkx's GraphMatcher). A π
acts on a global state by moving slots — machine (v, template, peer) → (π v, template, π peer),
FIFO queue (channel, i, j) → (channel, π i, π j), resource (v, r) → (π v, r) — and by relabelling
the resource-owner values (machine index + 1) through the machine permutation; local states and
queue contents keep their numbers. That map is an automorphism of the transition system exactly
when it maps the compiled tables of the network (`Network.active_rows`, `overflow_rows`,
`passive_rows`,
`_passive_overflow`: per machine and local state, every entry with its destination local state,
the queue it reads, the source it accepts, the slots its effects touch and its rendezvous
partner) onto themselves, so `symmetry_group` keeps only the π for which they are equal as
multisets. A guard that compares vehicle ids (`self > peer`) or a variable that stores one makes
the tables of π-related machines differ, and those π are dropped, with the reason.

The valid π form a group G (the stabiliser of the tables). The canonical representative of a
state s is the lexicographically smallest g(s), g ∈ G; `canonical` (numba) computes it over
uint8 or int32 rows and, at no extra cost, the number of g reaching it, |Stab(s)|, so that the
orbit of s has |G| / |Stab(s)| states: summed over the representatives, the unreduced count.
`Symmetry.canon` is a plain state → state function any search can use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import networkx as nx
import numpy as np
from networkx.algorithms.isomorphism import GraphMatcher
from numba import njit

from fsmspec.lang import invariants as _invariants
from fsmspec.lang.invariants import conjunct_tables
from fsmspec.lang.model import Assign, Send
from fsmspec.semantics.network import Network, State
from verify.jitcache import refresh

refresh(__file__, _invariants.__file__)  # conservative: its kernels call nothing there yet

# More candidate automorphisms than this (complete graphs of 9 or more) are not enumerated: the
# canonical form costs one pass over the group per successor (see symmetry_group).
MAX_GROUP = 50_000
_ID_NAMES = frozenset({"self", "peer", "sender"})


@njit(cache=True)
def canonical(state, src, skip, owner, res_base, best, cand) -> int:
    """best := min over g of g(state), where g(state)[j] = state[src[g, j]] (relabelled through
    owner[g] for j >= res_base); returns #{g : g(state) = best}.

    The rows of src are sorted, src[0] being the identity, and skip[g, j] is the next row whose
    first j + 1 entries differ from row g's: when g's image exceeds best at slot j < res_base,
    so do the images of the rows up to skip[g, j] (same prefix, same values), which are passed.
    """
    ngroup, width = src.shape
    for j in range(width):
        best[j] = state[j]
    count = 1
    g = 1
    while g < ngroup:
        cmp = 0
        nxt = g + 1
        for j in range(width):
            x = np.int64(state[src[g, j]])
            if j >= res_base:
                x = owner[g, x]
            if cmp == 0:
                if x > best[j]:
                    cmp = 1
                    if j < res_base:
                        nxt = skip[g, j]
                    break
                if x < best[j]:
                    cmp = -1
            cand[j] = x
        if cmp < 0:
            for j in range(width):
                best[j] = cand[j]
            count = 1
        elif cmp == 0:
            count += 1
        g = nxt
    return count


@njit(cache=True)
def _skips(src):
    """skip[g, j]: the first row after g (rows sorted) whose first j + 1 entries differ."""
    ngroup, width = src.shape
    skip = np.empty((ngroup, width), np.int64)
    nxt = np.full(width, ngroup, np.int64)
    for g in range(ngroup - 1, -1, -1):
        skip[g, :] = nxt
        first = 0
        if g > 0:
            while first < width and src[g, first] == src[g - 1, first]:
                first += 1
        for j in range(first, width):
            nxt[j] = g
    return skip


class Canon(NamedTuple):
    """What `canonical` reads and writes, for kernels that canonicalise rows: the group's
    tables (see `Symmetry`) and two scratch rows, best (the representative) and cand."""

    src: np.ndarray
    skip: np.ndarray
    owner: np.ndarray
    res_base: int
    best: np.ndarray
    cand: np.ndarray


@dataclass(frozen=True, eq=False)
class Symmetry:
    """The valid group of a network: vehicle permutations and their tables over state slots.

    perms[g] maps vehicle v to perms[g][v] (perms[0] is the identity); src[g, j] is the slot of
    a state whose value g moves to slot j (rows sorted); skip: see `canonical`; owner[g]
    relabels a resource-owner value.
    graph_size counts the graph's automorphisms; reason says why the others were dropped.
    """

    perms: np.ndarray
    src: np.ndarray
    skip: np.ndarray
    owner: np.ndarray
    res_base: int
    graph_size: int
    reason: str
    enumerated: bool = True

    @property
    def size(self) -> int:
        return int(self.perms.shape[0])

    @property
    def trivial(self) -> bool:
        return self.size <= 1

    def _row(self, state: State) -> np.ndarray:
        return np.frombuffer(state, np.uint8) if isinstance(state, bytes) else \
            np.array(state, dtype=np.int32)

    def _pack(self, row: np.ndarray, like: State) -> State:
        return row.tobytes() if isinstance(like, bytes) else tuple(int(x) for x in row)

    def tables(self, best: np.ndarray, cand: np.ndarray) -> Canon:
        """The group's tables for a kernel, with the scratch rows best and cand."""
        return Canon(self.src, self.skip, self.owner, self.res_base, best, cand)

    def canon_and_stabiliser(self, state: State) -> tuple[State, int]:
        """(the canonical representative of state's orbit, |Stab(state)|)."""
        row = self._row(state)
        best, cand = np.empty_like(row), np.empty_like(row)
        count = canonical(row, self.src, self.skip, self.owner, self.res_base, best, cand)
        return self._pack(best, state), int(count)

    def canon(self, state: State) -> State:
        """The lexicographically smallest image of `state` under the group."""
        return self.canon_and_stabiliser(state)[0]

    def orbit_size(self, state: State) -> int:
        """How many distinct states the group maps `state` to."""
        return self.size // self.canon_and_stabiliser(state)[1]

    def apply(self, g: int, state: State) -> State:
        """The image of `state` under group element g."""
        row = self._row(state)
        out = row[self.src[g]].astype(np.int64)
        out[self.res_base:] = self.owner[g][out[self.res_base:]]
        return self._pack(out.astype(row.dtype), state)

    def concretize(self, net: Network, representatives: tuple[State, ...]) -> tuple[State, ...]:
        """A trace of the unreduced network through the same orbits as a reduced trace.

        From the real initial state, each step takes a successor whose canonical form is the
        next representative: one exists, because g(succ(s)) = succ(g(s)) for every g in G.
        """
        state = net.initial_state
        if self.canon(state) != representatives[0]:
            raise ValueError("the trace does not start in the orbit of the initial state")
        trace = [state]
        for rep in representatives[1:]:
            state = next((t for t in net.successor_states(state) if self.canon(t) == rep), None)
            if state is None:
                raise ValueError("the reduced trace has a step the network does not have")
            trace.append(state)
        return tuple(trace)

    def describe(self) -> str:
        """One line for the command line."""
        if not self.enumerated:
            return f"symmetry: not used ({self.reason})"
        if self.trivial:
            why = f" ({self.reason})" if self.reason else ""
            return ("symmetry: no non-trivial automorphism preserves this protocol on this "
                    f"topology{why}")
        if self.size == self.graph_size:
            return (f"symmetry: a group of {self.size} vehicle permutations (every automorphism "
                    f"of the graph)")
        return (f"symmetry: a group of {self.size} vehicle permutations, of the graph's "
                f"{self.graph_size} automorphisms ({self.reason})")


def graph_automorphisms(graph: nx.Graph, limit: int = MAX_GROUP) -> list[tuple[int, ...]]:
    """The automorphisms of `graph` as tuples perm[v], the identity first; at most `limit`."""
    n = graph.number_of_nodes()
    perms = [tuple(range(n))]
    for iso in GraphMatcher(graph, graph).isomorphisms_iter():
        p = tuple(iso[v] for v in range(n))
        if p != perms[0]:
            perms.append(p)
            if len(perms) > limit:
                break
    return perms


class _Layout:
    """Vectorised maps from a vehicle permutation to the permutations of machines and slots."""

    def __init__(self, net: Network) -> None:
        n = self.n = net.n
        names = [t.name for t in net.protocol.templates]
        self.nm = len(net.machines)
        self.mv = np.array([m.vehicle for m in net.machines])
        self.mt = np.array([names.index(m.template.name) for m in net.machines])
        self.mp = np.array([-1 if m.peer is None else m.peer for m in net.machines])
        self.ntempl = len(names)
        self.mlut = np.full(n * len(names) * (n + 1), -1, dtype=np.int64)
        self.mlut[self._mcode(self.mv, self.mp)] = np.arange(self.nm)
        chans = [c.name for c in net.channels]
        self.qc = np.array([chans.index(c) for c, _, _ in net.queues], dtype=np.int64)
        self.qi = np.array([i for _, i, _ in net.queues], dtype=np.int64)
        self.qj = np.array([j for _, _, j in net.queues], dtype=np.int64)
        self.qlut = np.full(len(chans) * n * n, -1, dtype=np.int64)
        self.qlut[(self.qc * n + self.qi) * n + self.qj] = np.arange(len(net.queues)) + self.nm
        res = list(net.protocol.resources)
        self.rv = np.array([v for v, _ in net.resource_slots], dtype=np.int64)
        self.rr = np.array([res.index(r) for _, r in net.resource_slots], dtype=np.int64)
        self.nres = len(res)
        self.res_base = self.nm + len(net.queues)

    def _mcode(self, v: np.ndarray, p: np.ndarray) -> np.ndarray:
        return (v * self.ntempl + self.mt) * (self.n + 1) + p + 1

    def machines(self, pi: np.ndarray) -> np.ndarray:
        """mperm[m]: the machine that π maps machine m to."""
        peer = np.where(self.mp >= 0, pi[np.maximum(self.mp, 0)], -1)
        return self.mlut[self._mcode(pi[self.mv], peer)]

    def slots(self, pi: np.ndarray, mperm: np.ndarray) -> np.ndarray:
        """sperm[i]: the slot that π moves slot i to."""
        n = self.n
        queues = self.qlut[(self.qc * n + pi[self.qi]) * n + pi[self.qj]]
        res = self.res_base + pi[self.rv] * self.nres + self.rr
        return np.concatenate([mperm, queues, res]).astype(np.int64)


# Column roles of the entry matrix: what a permutation does to the value in that column.
_MACHINE, _VEHICLE, _SLOT, _KEEP = range(4)


def _entry_matrix(net: Network) -> tuple[np.ndarray, np.ndarray]:
    """Every compiled entry as a row of ints, and the role of each column."""
    cats = (net.active_rows, net.overflow_rows, net.passive_rows, net.passive_overflow_rows)
    nops = max([len(e.ops) for c in cats for t in c for row in t for e in row] + [0])
    roles = [_MACHINE, _KEEP, _KEEP, _KEEP, _KEEP, _KEEP, _KEEP, _VEHICLE, _SLOT, _KEEP, _KEEP,
             _VEHICLE, _KEEP, _KEEP] + [_KEEP, _SLOT, _KEEP] * nops
    rows = []
    for c, table in enumerate(cats):
        for m, t in enumerate(table):
            for lo, row in enumerate(t):
                for e in row:
                    rv = e.rendezvous or (-1, -1, -1)
                    ops = [x for op in e.ops for x in (op[0], op[1], op[2] if len(op) > 2 else 0)]
                    ops += [-1, -1, -1] * (nops - len(e.ops))
                    rows.append([m, lo, c, e.transition, e.kind, e.signal, e.channel, e.source,
                                 e.qslot, e.dst_local, rv[0], rv[1], rv[2], int(bool(e.overflow)),
                                 *ops])
    return np.array(rows, dtype=np.int64).reshape(len(rows), len(roles)), np.array(roles)


_OPS = 14  # the first op column of the entry matrix


def _normalised(a: np.ndarray) -> np.ndarray:
    """Rows with their effects stably sorted by slot: effects on different slots commute (each
    touches its own slot, and a step is blocked when any one is), those on one slot do not."""
    nops = (a.shape[1] - _OPS) // 3
    if nops < 2:
        return a
    ops = a[:, _OPS:].reshape(len(a), nops, 3)
    key = np.where(ops[:, :, 1] >= 0, ops[:, :, 1], np.iinfo(np.int64).max)
    order = np.argsort(key, axis=1, kind="stable")
    out = a.copy()
    out[:, _OPS:] = np.take_along_axis(ops, order[:, :, None], axis=1).reshape(len(a), -1)
    return out


def _sorted_rows(a: np.ndarray) -> np.ndarray:
    return a[np.lexsort(a.T[::-1])] if len(a) else a


def _why(net: Network, rows: np.ndarray, moved: np.ndarray) -> str:
    """Why the tables differ under a permutation: the transitions of the first entries that
    have no image, described by what makes them depend on vehicle ids."""
    have = {tuple(r) for r in rows.tolist()}
    for r, image in zip(rows.tolist(), moved.tolist(), strict=True):
        if tuple(image) in have:
            continue
        m = net.machines[r[0]]
        tr = m.template.transitions[r[3]]
        where = f"template {m.template.name}, {tr.src} -> {tr.dst}"
        if tr.guard is not None and tr.guard.names & _ID_NAMES:
            return f"guards compare vehicle ids: {where}: guard {tr.guard.text}"
        if any(isinstance(a, Assign) and a.expr.names & _ID_NAMES for a in tr.actions):
            return f"variables store vehicle ids: {where}"
        if isinstance(tr.trigger.source, int) or any(
                isinstance(a, Send) and isinstance(a.to, int) for a in tr.actions):
            return f"transitions name vehicle ids: {where}"
        if tr.guard is not None and tr.guard.names:
            return f"guards depend on the vehicle: {where}: guard {tr.guard.text}"
        return f"the compiled transitions differ: {where}"
    return "the compiled transitions differ"


def _invariant_keys(tables, src: np.ndarray, owner: np.ndarray, res_base: int) -> set:
    """The invariant instances composed with the permutation (src, owner), each as (slots in
    order, table): the permutation preserves the invariants when it maps this set onto the
    identity's (the conjunction is then the same predicate)."""
    keys = set()
    for slots, table in tables:
        moved = src[np.asarray(slots, dtype=np.int64)]
        t = table
        for axis, slot in enumerate(slots):
            if slot >= res_base:  # c(g(s)) reads an owner value x of s as owner[x]
                t = np.take(t, owner[:t.shape[axis]], axis=axis)
        order = np.argsort(moved, kind="stable")
        t = np.ascontiguousarray(t.transpose(order))
        keys.add((tuple(int(x) for x in moved[order]), t.shape, t.tobytes()))
    return keys


def symmetry_group(net: Network, limit: int = MAX_GROUP) -> Symmetry:
    """The graph automorphisms under which `net` is invariant, as a `Symmetry`.

    When the graph has more than `limit` automorphisms the group is not enumerated and the
    result is trivial, with that reason.
    """
    autos = graph_automorphisms(net.graph, limit)
    layout = _Layout(net)
    width = len(net.initial_state)
    if len(autos) > limit:
        ident = np.arange(width, dtype=np.int64)[None, :]
        return Symmetry(np.arange(net.n)[None, :], ident, _skips(ident),
                        np.arange(layout.nm + 1, dtype=np.int64)[None, :], layout.res_base,
                        len(autos), f"the graph has more than {limit:,} automorphisms, too "
                        "many to enumerate", enumerated=False)
    rows, roles = _entry_matrix(net)
    original = _sorted_rows(_normalised(rows))
    tables = conjunct_tables(net)
    identity_keys = _invariant_keys(tables, np.arange(width, dtype=np.int64),
                                    np.arange(layout.nm + 1, dtype=np.int64), layout.res_base)
    initial = np.array(list(net.initial_state), dtype=np.int64)
    valid, srcs, owners, reasons = [], [], [], []
    for p in autos:
        pi = np.array(p, dtype=np.int64)
        mperm = layout.machines(pi)
        sperm = layout.slots(pi, mperm)
        moved = rows.copy()
        moved[:, roles == _MACHINE] = mperm[rows[:, roles == _MACHINE]]
        for role, perm in ((_VEHICLE, pi), (_SLOT, sperm)):
            cols = rows[:, roles == role]
            moved[:, roles == role] = np.where(cols >= 0, perm[np.maximum(cols, 0)], cols)
        src = np.empty(width, dtype=np.int64)
        src[sperm] = np.arange(width)
        owner = np.concatenate([[0], mperm + 1]).astype(np.int64)
        image = initial[src]
        image[layout.res_base:] = owner[image[layout.res_base:]]
        moved = _normalised(moved)
        if not np.array_equal(_sorted_rows(moved), original):
            if len(reasons) < 8:
                reasons.append(_why(net, _normalised(rows), moved))
            continue
        if not np.array_equal(image, initial):
            reasons.append("the initial state is not symmetric")
            continue
        if tables and _invariant_keys(tables, src, owner, layout.res_base) != identity_keys:
            reasons.append("the invariants name particular vehicles")
            continue
        valid.append(pi)
        srcs.append(src)
        owners.append(owner)
    reason = "; ".join(dict.fromkeys(reasons))
    srcs_a = np.array(srcs)
    order = np.lexsort(srcs_a.T[::-1])  # the identity (0, 1, 2, ...) stays first
    srcs_a = np.ascontiguousarray(srcs_a[order])
    return Symmetry(np.array(valid)[order], srcs_a, _skips(srcs_a),
                    np.ascontiguousarray(np.array(owners)[order]), layout.res_base,
                    len(autos), reason)
