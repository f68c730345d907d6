"""Consensus on path parameters: the coordination law on surge references (docs/model.md §5).

    u_ref,i = sat( u_ff,i - K_u K_sn sum_j a_ij (S_i - S_hat_ij) )          (Laplacian form)
    u_ref,i = sat( u_ff,i - K_u K_sn (1/deg_i) sum_j a_ij (S_i - S_hat_ij) )  (mean form)

S_i is vehicle i's normalised path parameter (abreast coordinate / K_sn), S_hat_ij its estimate
of neighbour j, a_ij the communication graph's adjacency, u_ff,i the feed-forward speed (the
formation speed u_f, optionally scaled by the lane-length ratio on offset arcs), K_u [1/s]
translates along-path distance into speed and K_sn [m per unit of S] converts S to metres.
The seed's eq. 21 (S_i - sum S_j) is garbled; this is the standard form it intends.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from hybrid.numerics import jit

FORM_LAPLACIAN = 0
FORM_MEAN = 1
_FORMS = {"laplacian": FORM_LAPLACIAN, "mean": FORM_MEAN}


@dataclass(frozen=True)
class ConsensusParams:
    """Gains of the coordination law; speeds in m/s, K_u in 1/s, K_sn in m."""

    u_f: float = 0.5
    K_u: float = 0.1
    K_sn: float = 110.0
    u_min: float = 0.0
    u_max: float = 1.0
    form: str = "laplacian"

    def __post_init__(self) -> None:
        if self.form not in _FORMS:
            raise ValueError(f"consensus form must be one of {sorted(_FORMS)}")
        if self.K_sn <= 0.0 or self.K_u < 0.0:
            raise ValueError("need K_sn > 0 and K_u >= 0")
        if not self.u_min <= self.u_f <= self.u_max:
            raise ValueError("need u_min <= u_f <= u_max")

    @property
    def form_code(self) -> int:
        return _FORMS[self.form]

    @property
    def nominal_rate(self) -> float:
        """Open-loop growth rate of S at the formation speed, u_f / K_sn [1/s]."""
        return self.u_f / self.K_sn


def adjacency_matrix(graph: nx.Graph, n: int | None = None) -> np.ndarray:
    """Dense (n, n) adjacency of an undirected graph on nodes 0..n-1 (edge ``weight`` or 1)."""
    n = graph.number_of_nodes() if n is None else n
    nodes = list(range(n))
    missing = set(graph.nodes) - set(nodes)
    if missing:
        raise ValueError(f"graph nodes must be 0..{n - 1}; unexpected {sorted(missing)}")
    a = nx.to_numpy_array(graph, nodelist=nodes, weight="weight", dtype=float)
    np.fill_diagonal(a, 0.0)
    return np.ascontiguousarray(a)


def laplacian(a: np.ndarray) -> np.ndarray:
    """Graph Laplacian L = D - A."""
    return np.diag(a.sum(axis=1)) - a


@jit
def consensus_speeds(S: np.ndarray, S_hat: np.ndarray, A: np.ndarray, u_ff: np.ndarray,
                     K_u: float, K_sn: float, u_min: float, u_max: float, form: int,
                     out: np.ndarray) -> None:
    """Write u_ref for all vehicles into ``out``; S_hat[i, j] is i's estimate of S_j."""
    n = S.shape[0]
    for i in range(n):
        acc = 0.0
        deg = 0.0
        for j in range(n):
            a = A[i, j]
            if a != 0.0:
                acc += a * (S[i] - S_hat[i, j])
                deg += a
        if form == FORM_MEAN and deg > 0.0:
            acc /= deg
        u = u_ff[i] - K_u * K_sn * acc
        out[i] = min(max(u, u_min), u_max)


def consensus_speed(params: ConsensusParams, S: np.ndarray, S_hat: np.ndarray | None,
                    A: np.ndarray, u_ff: np.ndarray | None = None) -> np.ndarray:
    """u_ref (n,) from parameters ``S`` and estimates ``S_hat`` (None: exact neighbour values)."""
    S = np.ascontiguousarray(S, dtype=float)
    n = S.shape[0]
    sh = np.tile(S, (n, 1)) if S_hat is None else np.ascontiguousarray(S_hat, dtype=float)
    ff = np.full(n, params.u_f) if u_ff is None else np.ascontiguousarray(u_ff, dtype=float)
    out = np.empty(n)
    consensus_speeds(S, sh, np.ascontiguousarray(A, dtype=float), ff, params.K_u, params.K_sn,
                     params.u_min, params.u_max, params.form_code, out)
    return out


def disagreement(S: np.ndarray) -> float:
    """Spread max(S) - min(S) of the path parameters (0 when synchronised)."""
    return float(np.max(S) - np.min(S))
