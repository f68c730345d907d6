"""Inner loops: LQR yaw controller and nonlinear surge-speed controller (docs/model.md §3).

Yaw (seed s.3.1.1): the sway-yaw subsystem is linearised at the nominal surge u0 with state
x = [v, r, psi - psi_ref] and input tau_r; Q and R follow Bryson's rule (diagonal), the gain is
K = R^-1 B^T P with P from scipy's continuous algebraic Riccati solver, and the deployed
controller drops the sway feedback (k_v = 0) because sway is not measured.

Default Bryson maxima (chosen and checked on ``farol`` at 0.5 m/s, see tests/hybrid/test_control):
v_max = 1.0 m/s, r_max = 0.4 rad/s, psi_max = 0.15 rad, tau_max = 2 l f_max (10.8 N m).  They give
real closed-loop poles with and without sway feedback and a 30-45 deg heading step that settles
(2 % band) in about 2 s with < 1 % overshoot, thrusters saturated early in the turn.

Surge (seed s.3.1.2, sign of the feed-forward corrected): with m_u udot = F - beta u|u| - d_lin u,
F = beta u|u| + d_lin u + m_u udot_d - m_u k e gives edot = -k e, e = u - u_d.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_continuous_are

from hybrid.numerics import jit, wrap_angle
from hybrid.vehicle.presets import NOMINAL_SPEED, VehicleParams

DEFAULT_V_MAX = 1.0  # m/s
DEFAULT_R_MAX = 0.4  # rad/s
DEFAULT_PSI_MAX = 0.15  # rad
DEFAULT_SURGE_GAIN = 1.0  # 1/s
# Bryson maxima for vehicles with thruster dynamics (lag, delay, dead zone; docs/model.md §3.1):
# a slower heading loop whose rate gain stays below what the 0.345 s delay tolerates.
LAGGED_R_MAX = 1.0  # rad/s
LAGGED_PSI_MAX = 1.1  # rad


def default_maxima(params: VehicleParams) -> tuple[float, float]:
    """(r_max, psi_max) by default: the instant-thrust maxima, or the lagged-thruster ones."""
    if params.ideal_thrusters:
        return DEFAULT_R_MAX, DEFAULT_PSI_MAX
    return LAGGED_R_MAX, LAGGED_PSI_MAX


class YawDesignError(ValueError):
    """The yaw LQR cannot be designed: the model is not finite, the Riccati equation has no
    stabilising solution, or the deployed loop (k_v = 0 unless sway feedback) is unstable."""


def sway_yaw_linearization(params: VehicleParams, u0: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the sway-yaw-heading-error model linearised at ``u0`` (docs/model.md §3.1)."""
    p = params
    d_v0, d_r0 = -p.Y_v, -p.N_r
    a = np.array(
        [
            [-d_v0 / p.m_v, -p.m_u * u0 / p.m_v, 0.0],
            [p.m_uv * u0 / p.m_r, -d_r0 / p.m_r, 0.0],
            [0.0, 1.0, 0.0],
        ]
    )
    b = np.array([[0.0], [1.0 / p.m_r], [0.0]])
    return a, b


def bryson_weights(
    v_max: float, r_max: float, psi_max: float, tau_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """Bryson's rule: Q = diag(1/v_max^2, 1/r_max^2, 1/psi_max^2), R = [[1/tau_max^2]]."""
    if min(v_max, r_max, psi_max, tau_max) <= 0.0:
        raise ValueError("Bryson maxima must be positive")
    q = np.diag([1.0 / v_max**2, 1.0 / r_max**2, 1.0 / psi_max**2])
    return q, np.array([[1.0 / tau_max**2]])


@dataclass(frozen=True, eq=False)
class YawLQR:
    """Designed yaw controller: tau_r = -(k_v v + k_r r + k_psi wrap(psi - psi_ref))."""

    u0: float
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray
    K_full: np.ndarray  # (3,) optimal gain with sway feedback
    K: np.ndarray = field(repr=True)  # (3,) deployed gain (k_v = 0 unless sway_feedback)
    sway_feedback: bool = False

    @property
    def k_v(self) -> float:
        return float(self.K[0])

    @property
    def k_r(self) -> float:
        return float(self.K[1])

    @property
    def k_psi(self) -> float:
        return float(self.K[2])

    def closed_loop(self, gain: np.ndarray | None = None) -> np.ndarray:
        """A - B K for the deployed gain (or ``gain``)."""
        k = self.K if gain is None else np.asarray(gain, dtype=float)
        return self.A - self.B @ k.reshape(1, 3)

    def poles(self, gain: np.ndarray | None = None) -> np.ndarray:
        """Closed-loop eigenvalues of the linear model."""
        return np.linalg.eigvals(self.closed_loop(gain))

    def is_stable(self, gain: np.ndarray | None = None) -> bool:
        """True when all closed-loop eigenvalues have negative real part."""
        return bool(np.all(self.poles(gain).real < 0.0))


def design_yaw_lqr(
    params: VehicleParams,
    u0: float = NOMINAL_SPEED,
    v_max: float = DEFAULT_V_MAX,
    r_max: float | None = None,
    psi_max: float | None = None,
    tau_max: float | None = None,
    sway_feedback: bool = False,
) -> YawLQR:
    """LQR on the linearised sway-yaw model; raises :class:`YawDesignError` (a ValueError)
    whenever there is no stable design, never scipy's or an arithmetic error.

    ``r_max`` and ``psi_max`` default to :func:`default_maxima` of ``params``.
    """
    r_def, psi_def = default_maxima(params)
    r_max = r_def if r_max is None else r_max
    psi_max = psi_def if psi_max is None else psi_max
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # scipy warns (overflow, QZ) before it fails
        try:
            a, b = sway_yaw_linearization(params, u0)
            q, r = bryson_weights(v_max, r_max, psi_max, tau_max or params.max_yaw_moment)
            finite = all(np.all(np.isfinite(x)) for x in (a, b, q, r))
        except ArithmeticError:  # a zero mass m_v or m_r, a maximum whose square is 0
            finite = False
        if not finite:
            raise YawDesignError("its sway-yaw model or Bryson weights are not finite")
        try:
            p = solve_continuous_are(a, b, q, r)
            k_full = np.linalg.solve(r, b.T @ p).ravel()
        except (ValueError, ArithmeticError) as exc:  # LinAlgError is a ValueError
            raise YawDesignError("the Riccati equation has no stabilising solution "
                                 f"(scipy: {exc})") from None
        if not np.all(np.isfinite(k_full)):
            raise YawDesignError("the Riccati equation has no finite solution")
        k = k_full.copy()
        if not sway_feedback:
            k[0] = 0.0
        ctrl = YawLQR(u0, a, b, q, r, p, k_full, k, sway_feedback)
        poles = ctrl.poles()
    loop = f"its closed loop {'with' if sway_feedback else 'without'} sway feedback"
    if not np.all(poles.real < 0.0):
        raise YawDesignError(f"{loop} is unstable (poles {_unstable(poles)})")
    if params.thruster_pole > 0.0:  # the same gain through the thrusters' lag and delay
        aug = augmented_poles(ctrl, params)
        if not np.all(aug.real < 0.0):
            raise YawDesignError(f"{loop} is unstable through the thrusters' lag and delay "
                                 f"(augmented-model poles {_unstable(aug)}; docs/model.md §3.1)")
    return ctrl


def _unstable(poles: np.ndarray) -> str:
    """The poles with non-negative real part, one of each conjugate pair, as text."""
    return ", ".join(f"{z.real:.3g}" + (f"±{z.imag:.3g}j" if z.imag > 0.0 else "")
                     for z in poles if not z.real < 0.0 and z.imag >= 0.0)


def thruster_augmented_model(params: VehicleParams, u0: float = NOMINAL_SPEED,
                             pade: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the sway-yaw model with the thrusters' lag and a Pade delay (docs/model.md §3.1).

    State [v, r, psi - psi_ref, tau_a, z_1..z_pade], input the commanded moment tau_c: the
    applied moment tau_a' = pole (tau_d - tau_a), tau_d the delayed command, its delay
    e^{-sT} replaced by the (pade, pade) Pade approximant (pade = 0: no delay).  Both thrusters
    have the same lag, so the differential force, the yaw moment, has it too.  The dead zone
    is left out (it acts only on commands below 0.27 N, not near the cruise thrust).
    """
    a3, b3 = sway_yaw_linearization(params, u0)
    pole, delay = params.thruster_pole, params.thruster_delay
    if pole == 0.0:
        raise ValueError(f"{params.name} has no thruster lag")
    nz = pade if delay > 0.0 else 0
    n = 4 + nz
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    a[:3, :3] = a3
    a[:3, 3] = b3[:, 0]
    a[3, 3] = -pole
    if nz == 0:
        b[3, 0] = pole
        return a, b
    from scipy.interpolate import pade as pade_coeffs  # numerator, denominator in s
    from scipy.signal import tf2ss

    c = [delay**k / math.factorial(k) * (-1) ** k for k in range(2 * nz + 1)]
    num, den = pade_coeffs(c, nz)
    az, bz, cz, dz = tf2ss(num.coeffs, den.coeffs)
    a[4:, 4:] = az
    b[4:, 0] = bz[:, 0]
    a[3, 4:] = pole * cz[0]
    b[3, 0] = pole * dz[0, 0]
    return a, b


def augmented_poles(ctrl: YawLQR, params: VehicleParams, pade: int = 2,
                    gain: np.ndarray | None = None) -> np.ndarray:
    """Closed-loop poles of ``ctrl``'s static gain on :func:`thruster_augmented_model`."""
    a, b = thruster_augmented_model(params, ctrl.u0, pade)
    k = np.zeros(a.shape[0])
    k[:3] = ctrl.K if gain is None else gain
    return np.linalg.eigvals(a - b @ k.reshape(1, -1))


@jit
def yaw_moment(k_v: float, k_r: float, k_psi: float, v: float, r: float, psi: float,
               psi_ref: float) -> float:
    """LQR yaw moment tau_r [N m]; the heading error is wrapped to (-pi, pi]."""
    return -(k_v * v + k_r * r + k_psi * wrap_angle(psi - psi_ref))


@dataclass(frozen=True)
class SurgeController:
    """Feedback-linearising surge controller; error dynamics edot = -k e (unsaturated)."""

    k: float
    m_u: float
    beta: float
    d_lin: float

    @classmethod
    def for_vehicle(cls, params: VehicleParams, k: float = DEFAULT_SURGE_GAIN) -> SurgeController:
        if k <= 0.0:
            raise ValueError("surge gain k must be positive")
        return cls(k=k, m_u=params.m_u, beta=params.beta, d_lin=params.d_lin)

    def force(self, u: float, u_d: float, du_d: float = 0.0) -> float:
        """Surge force F [N] for speed ``u``, desired speed ``u_d`` and its derivative."""
        return surge_force(self.k, self.m_u, self.beta, self.d_lin, u, u_d, du_d)


@jit
def surge_force(k: float, m_u: float, beta: float, d_lin: float, u: float, u_d: float,
                du_d: float) -> float:
    """F = beta u|u| + d_lin u + m_u du_d - m_u k (u - u_d)  [N]."""
    return beta * u * abs(u) + d_lin * u + m_u * du_d - m_u * k * (u - u_d)
