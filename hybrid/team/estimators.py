"""Event-triggered estimators of path parameters, SCS and ACS (docs/model.md §6).

Every estimate runs open loop at the nominal rate u_f / K_sn between communications and is reset
to the received value (plus rate x delay when the delay is known).  Because the rate is common
and constant, each estimate is stored as an *offset* o with S_hat(t) = o + rate t: propagation
is exact and costs nothing per step, and a reset is a single assignment.

Layout (n vehicles):
* ``nbr[i, j]``: vehicle i's estimate of neighbour j (meaningful where a_ij != 0).
* SCS: ``own`` has shape (n, 1): one self-estimator per vehicle, N_e = N_c + 1.
* ACS: ``own`` has shape (n, n): ``own[i, j]`` mirrors j's estimate of i, N_e = 2 N_c.

Triggers: SCS vehicle i must update all neighbours when |S_hat_self,i - S_i| > th; ACS link (i, j)
triggers on its own when |own[i, j] + rate t - S_i| > th.  An ACS exchange is bidirectional and
resets the four estimators of the link (both self-mirrors and both neighbour estimates).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hybrid.numerics import jit

EST_EXACT = 0  # no estimators: neighbours' true parameters are used (ideal network)
EST_SCS = 1
EST_ACS = 2
_STRATEGIES = {"exact": EST_EXACT, "scs": EST_SCS, "acs": EST_ACS}


@dataclass(frozen=True)
class EstimatorConfig:
    """Strategy ("exact", "scs", "acs"), open-loop ``rate`` [1/s] and trigger threshold ``th``."""

    strategy: str = "scs"
    rate: float = 0.5 / 110.0
    th: float = 0.02
    delay_compensation: bool = True

    def __post_init__(self) -> None:
        if self.strategy not in _STRATEGIES:
            raise ValueError(f"strategy must be one of {sorted(_STRATEGIES)}")
        if self.th < 0.0:
            raise ValueError("threshold th must be non-negative")

    @property
    def code(self) -> int:
        return _STRATEGIES[self.strategy]


def estimator_count(strategy: str, degree: int) -> int:
    """Number of estimators a vehicle with ``degree`` neighbours runs (seed s.5.2.1)."""
    if strategy == "scs":
        return degree + 1
    if strategy == "acs":
        return 2 * degree
    if strategy == "exact":
        return 0
    raise ValueError(f"unknown strategy {strategy!r}")


@jit
def estimate(offset: float, rate: float, t: float) -> float:
    """Open-loop estimate at time t of an estimator stored as ``offset``."""
    return offset + rate * t


@jit
def reset_offset(value: float, rate: float, t_measured: float, t_now: float,
                 compensate: bool) -> float:
    """Offset after a reset to ``value`` measured at ``t_measured`` and applied at ``t_now``."""
    return value - rate * (t_measured if compensate else t_now)


@jit
def compute_triggers(strategy: int, own: np.ndarray, A: np.ndarray, S: np.ndarray, rate: float,
                     t: float, th: float, trig: np.ndarray) -> bool:
    """Fill ``trig`` (shape of ``own``) with 1 where an estimator crossed th; True if any."""
    n = S.shape[0]
    fired = False
    if strategy == EST_SCS:
        for i in range(n):
            hit = abs(own[i, 0] + rate * t - S[i]) > th
            trig[i, 0] = 1 if hit else 0
            fired = fired or hit
    elif strategy == EST_ACS:
        for i in range(n):
            for j in range(n):
                hit = A[i, j] != 0.0 and abs(own[i, j] + rate * t - S[i]) > th
                trig[i, j] = 1 if hit else 0
                fired = fired or hit
    return fired


@dataclass
class EstimatorBank:
    """Explicit estimator state of a formation (mutable arrays, see the module docstring)."""

    config: EstimatorConfig
    A: np.ndarray
    nbr: np.ndarray = field(init=False)
    own: np.ndarray = field(init=False)
    trig: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.A.shape[0]
        self.A = np.ascontiguousarray(self.A, dtype=float)
        self.nbr = np.zeros((n, n))
        cols = n if self.config.strategy == "acs" else 1
        self.own = np.zeros((n, cols))
        self.trig = np.zeros((n, cols), dtype=np.int8)

    @property
    def n(self) -> int:
        return int(self.A.shape[0])

    def initialize(self, S: np.ndarray, t: float = 0.0) -> None:
        """Everybody starts knowing everybody's true parameter at time t."""
        r = self.config.rate
        S = np.asarray(S, dtype=float)
        self.nbr[:, :] = S[None, :] - r * t
        self.own[:, :] = (S - r * t)[:, None]

    def neighbour_estimates(self, t: float) -> np.ndarray:
        """(n, n) matrix of S_hat[i, j] at time t."""
        return self.nbr + self.config.rate * t

    def self_estimates(self, t: float) -> np.ndarray:
        """Self-estimators at time t: (n, 1) for SCS, (n, n) for ACS."""
        return self.own + self.config.rate * t

    def triggers(self, S: np.ndarray, t: float) -> np.ndarray:
        """0/1 trigger array at time t (SCS: per vehicle, ACS: per link)."""
        compute_triggers(self.config.code, self.own, self.A, np.asarray(S, dtype=float),
                         self.config.rate, t, self.config.th, self.trig)
        return self.trig

    def scs_send(self, i: int, S_i: float, t: float) -> None:
        """SCS: vehicle i broadcasts S_i at time t and resets its self-estimator."""
        self.own[i, 0] = S_i - self.config.rate * t

    def receive(self, j: int, i: int, S_i: float, t_sent: float, t_now: float) -> float:
        """Vehicle j receives S_i (measured at t_sent) at t_now; returns the jump of S_hat."""
        c = self.config
        before = self.nbr[j, i] + c.rate * t_now
        self.nbr[j, i] = reset_offset(S_i, c.rate, t_sent, t_now, c.delay_compensation)
        return self.nbr[j, i] + c.rate * t_now - before

    def acs_exchange(self, i: int, j: int, S_i: float, S_j: float, t_measured: float,
                     t_now: float) -> tuple[float, float]:
        """ACS link (i, j): both ends exchange S and reset the link's four estimators.

        Returns the jumps (S_hat_ij, S_hat_ji) seen by i and by j.
        """
        c = self.config
        if c.strategy != "acs":
            raise ValueError("acs_exchange needs the ACS strategy")
        oi = reset_offset(S_i, c.rate, t_measured, t_now, c.delay_compensation)
        oj = reset_offset(S_j, c.rate, t_measured, t_now, c.delay_compensation)
        jump_ij = oj - self.nbr[i, j]
        jump_ji = oi - self.nbr[j, i]
        self.own[i, j] = oi
        self.nbr[j, i] = oi
        self.own[j, i] = oj
        self.nbr[i, j] = oj
        return jump_ij, jump_ji

    def scs_broadcast_instant(self, i: int, S_i: float, t: float) -> list[float]:
        """SCS with instantaneous communication: send and deliver to all neighbours now."""
        self.scs_send(i, S_i, t)
        return [self.receive(j, i, S_i, t, t) for j in range(self.n) if self.A[i, j] != 0.0]
