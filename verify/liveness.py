"""Weakly fair non-progress cycles in an explicit graph, and a lasso that shows one.

Knows nothing of fsmspec: the graph is given as arrays. States are 0 .. n-1 (0 is the initial
state; a state's index is its BFS discovery order, `parent` gives the BFS tree). Edge e goes from
src[e] to dst[e] and is taken by the agents movers[e] (up to two per edge, -1 for none). An
agent is *enabled* in a state when it moves on some edge leaving it.

A *fair non-progress cycle* is a cycle through no progress state and no excluded edge on which
every agent that is enabled in every state of the cycle moves on some edge of the cycle (weak
fairness). It exists iff some strongly connected component of the graph restricted to
non-progress states and non-excluded edges has an edge inside it and, for every agent, either the
agent is disabled in some state of the component or it moves on some edge inside it: a cycle
through every edge of such a component is fair, and conversely an agent enabled throughout a
component that never moves inside it is not served by any cycle in it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, shortest_path


@dataclass(frozen=True)
class Lasso:
    """A path from state 0 to `states[cycle_start]`, then a cycle back to it.

    states: the state indices, the last equal to states[cycle_start]; edges: the edge taken
    between each consecutive pair (len(states) - 1 of them, -1 on the prefix, which follows BFS
    parents); always_enabled: the agents enabled in every state of the cycle's component.
    """

    states: tuple[int, ...]
    edges: tuple[int, ...]
    cycle_start: int
    always_enabled: tuple[int, ...]


@dataclass(frozen=True)
class FairCycles:
    """The result of `fair_cycles`: the components examined and a lasso (None: no fair cycle)."""

    components: int  # strongly connected components of the non-progress graph
    fair_components: int
    lasso: Lasso | None


def fair_cycles(n: int, src: np.ndarray, dst: np.ndarray, movers: np.ndarray, n_agents: int,
                progress: np.ndarray, excluded: np.ndarray, parent: np.ndarray,
                required: np.ndarray | None = None) -> FairCycles:
    """Find the weakly fair cycles without progress states or excluded edges (see the module).
    With `required` (an edge mask), only cycles that take at least one required edge count:
    a component needs a required edge inside it, and the lasso takes one."""
    src, dst = np.asarray(src), np.asarray(dst)  # int32 stays int32: edges dominate memory
    movers = np.asarray(movers).reshape(len(src), -1) if len(src) else \
        np.zeros((0, 1), np.int64)
    progress, excluded = np.asarray(progress, bool), np.asarray(excluded, bool)
    keep = ~excluded & ~progress[src] & ~progress[dst]
    ks, kd = src[keep], dst[keep]
    graph = csr_matrix((np.ones(len(ks), np.int8), (ks, kd)), shape=(n, n))
    count, label = connected_components(graph, directed=True, connection="strong")
    inner = np.flatnonzero(keep)[label[ks] == label[kd]]  # edge ids inside a component
    candidate = np.zeros(count, bool)
    must = inner if required is None else inner[np.asarray(required, bool)[inner]]
    candidate[label[src[must]]] = True
    size = np.bincount(label, minlength=count)
    # (component, agent) keys: enabled in every state of it, and moving inside it.
    a = np.int64(n_agents)
    on = candidate[label[src]]
    e_state, e_agent = np.repeat(src[on], movers.shape[1]), movers[on].ravel()
    pairs = np.unique(e_state[e_agent >= 0] * a + e_agent[e_agent >= 0])
    comp_keys, per = np.unique(label[pairs // a] * a + pairs % a, return_counts=True)
    always = comp_keys[per == size[comp_keys // a]]
    m_inner = movers[inner]
    moved = np.unique((np.repeat(label[src[inner]], movers.shape[1]) * a
                       + m_inner.ravel())[m_inner.ravel() >= 0])
    unserved = always[~np.isin(always, moved)]
    fair = candidate.copy()
    fair[unserved // a] = False
    nfair = int(fair.sum())
    if not nfair:
        return FairCycles(int(count), 0, None)
    start = int(np.flatnonzero(fair[label])[0])  # the first-discovered state of a fair SCC
    c = label[start]
    need = [int(k % a) for k in always[always // a == c]]
    edges = inner[label[src[inner]] == c]
    wanted = None if required is None else np.asarray(required, bool)[edges]
    return FairCycles(int(count), nfair,
                      fair_lasso(start, edges, src, dst, movers, n_agents, need, parent, wanted))


def mark_enabled(enabled: np.ndarray, nodes: np.ndarray, src: np.ndarray,
                 movers: np.ndarray) -> None:
    """enabled[k, a] = True where agent a moves on an edge (src, movers) leaving nodes[k]
    (nodes sorted; every src among them)."""
    at = np.searchsorted(nodes, src)
    for col in movers.T:
        ok = col >= 0
        enabled[at[ok], col[ok]] = True


def fair_lasso(start: int, edges: np.ndarray, src, dst, movers, n_agents: int, need: list[int],
           parent, wanted: np.ndarray | None = None,
           enabled: np.ndarray | None = None) -> Lasso:
    """The BFS-tree path to `start`, then a weakly fair cycle in its component (`edges`): from
    `start`, repeatedly to the nearest edge that serves an agent not yet served (it moves there,
    or is disabled in the edge's source state) or, while none is taken yet, to the nearest
    `wanted` edge; and back by a shortest path. `enabled[k, a]`: whether agent a moves on some
    step leaving the component's k-th state (in increasing order); by default read off the
    edges given, which must then include every edge leaving the component."""
    prefix = [start]
    while parent[prefix[-1]] >= 0:
        prefix.append(int(parent[prefix[-1]]))
    prefix.reverse()
    nodes, local = np.unique(np.concatenate([src[edges], dst[edges]]), return_inverse=True)
    ls, ld = local[: len(edges)], local[len(edges):]
    adj = csr_matrix((np.ones(len(edges)), (ls, ld)), shape=(len(nodes),) * 2)
    # the first of the parallel edges u -> v: keys u * |nodes| + v, sorted (arrays, not a dict:
    # 16 bytes an edge where a dict took ~150, on components of millions of edges)
    keys, first = np.unique(ls.astype(np.int64) * len(nodes) + ld, return_index=True)
    home = int(np.searchsorted(nodes, start))

    def first_edge(u: int, v: int) -> int:
        return int(first[np.searchsorted(keys, u * len(nodes) + v)])

    def reach(u: int) -> tuple[np.ndarray, np.ndarray]:
        return shortest_path(adj, directed=True, unweighted=True, indices=u,
                             return_predecessors=True)

    def path(pred: np.ndarray, u: int, v: int) -> list[int]:
        """Local edge numbers of the shortest path u -> v (predecessors of a search from u)."""
        out = []
        while v != u:
            p = int(pred[v])
            out.append(first_edge(p, v))
            v = p
        return out[::-1]

    # enabled[u, a]: agent a moves on some edge (of the whole graph) leaving local state u
    if enabled is None:
        enabled = np.zeros((len(nodes), n_agents), bool)
        out = np.isin(src, nodes)
        mark_enabled(enabled, nodes, src[out], movers[out])
    assert enabled.shape == (len(nodes), n_agents)
    # every agent is served by the cycle: it moves on it, or is disabled in one of its states
    todo = np.flatnonzero(enabled[home])
    cycle: list[int] = []  # local edge numbers
    here = home
    lacking = wanted is not None
    while len(todo) or lacking:
        dist, pred = reach(here)
        serves = np.isin(movers[edges], todo).any(axis=1) | ~enabled[ls][:, todo].all(axis=1)
        if lacking:
            serves = serves | wanted
        d = np.where(serves, dist[ls], np.inf)
        i = int(np.argmin(d))
        assert np.isfinite(d[i]), "an agent enabled throughout the component never moves in it"
        cycle += path(pred, here, int(ls[i])) + [i]
        here = int(ld[i])
        todo = todo[~np.isin(todo, movers[edges[cycle]])]
        todo = todo[enabled[ls[cycle]][:, todo].all(axis=0)]
        lacking = lacking and not wanted[cycle].any()
    dist, pred = reach(here)
    if cycle:
        cycle += path(pred, here, home)
    else:  # a shortest cycle through `home`: from it to the nearest state with an edge back
        into = np.flatnonzero(ld == home)
        i = int(into[np.argmin(dist[ls[into]])])
        cycle = path(pred, home, int(ls[i])) + [i]
    ids = [int(edges[i]) for i in cycle]
    states = prefix + [int(dst[e]) for e in ids]
    return Lasso(tuple(states), (-1,) * (len(prefix) - 1) + tuple(ids), len(prefix) - 1,
                 tuple(sorted(set(need))))
