"""3-DOF MEDUSA dynamics, thruster allocation and a fixed-step RK4 integrator (docs/model.md §2).

State of vehicle i is the row ``X[i] = (x, y, psi, u, v, r)``; ``X`` has shape (n, 6).
``u, v`` are velocities relative to the water: with a constant, irrotational ocean current the
hydrodynamics are those of the relative velocity and the current only adds to the kinematics.
A slowly varying current (hybrid.vehicle.current) is held over each step and treated the same way.

The compiled kernels (``rk4_step``, ``allocate``) are scalar ``math`` code looping over vehicles,
so one call advances the whole formation without temporaries; ``rhs_numpy`` is an independent,
vectorised numpy form of the same equations (used by the solve_ivp baseline and the tests).
"""

from __future__ import annotations

import math

import numpy as np

from hybrid.numerics import jit
from hybrid.vehicle.presets import (
    P_ARM,
    P_FMAX,
    P_MR,
    P_MU,
    P_MUV,
    P_MV,
    P_NR,
    P_NRR,
    P_TDELAY,
    P_TDZ,
    P_TPOLE,
    P_XU,
    P_XUU,
    P_YV,
    P_YVV,
    VehicleParams,
)

IX, IY, IPSI, IU, IV, IR = 0, 1, 2, 3, 4, 5
STATE_DIM = 6

#: Allocation policy when a thruster would exceed f_max.
#: ALLOC_YAW_PRIORITY keeps the yaw moment (up to 2 l f_max) and gives surge what is left, so a
#: saturated turn slows the vehicle instead of losing heading authority (what keeps LOS stable);
#: ALLOC_CLIP clips each thruster independently (what a naive mixer does; distorts both axes).
ALLOC_YAW_PRIORITY = 0
ALLOC_CLIP = 1


@jit
def allocate(tau_u: float, tau_r: float, arm: float, f_max: float, mode: int) -> tuple:
    """Map generalized forces (tau_u [N], tau_r [N m]) to saturated (F_ps, F_sb) [N].

    Inverse of tau_u = F_ps + F_sb, tau_r = l (F_ps - F_sb); each |F| <= f_max afterwards.
    """
    common = 0.5 * tau_u
    diff = 0.5 * tau_r / arm
    if mode == ALLOC_CLIP:
        f_ps = min(max(common + diff, -f_max), f_max)
        f_sb = min(max(common - diff, -f_max), f_max)
        return f_ps, f_sb
    diff = min(max(diff, -f_max), f_max)
    room = f_max - abs(diff)
    common = min(max(common, -room), room)
    return common + diff, common - diff


@jit
def generalized_forces(f_ps: float, f_sb: float, arm: float) -> tuple:
    """Thruster forces to (tau_u, tau_r): seed eq. 11."""
    return f_ps + f_sb, arm * (f_ps - f_sb)


@jit
def rhs(
    psi: float,
    u: float,
    v: float,
    r: float,
    tau_u: float,
    tau_r: float,
    p: np.ndarray,
    vcx: float,
    vcy: float,
) -> tuple:
    """Time derivative (xdot, ydot, psidot, udot, vdot, rdot) of one vehicle (seed eq. 10, 12)."""
    m_u = p[P_MU]
    m_v = p[P_MV]
    c = math.cos(psi)
    s = math.sin(psi)
    d_u = -p[P_XU] - p[P_XUU] * abs(u)
    d_v = -p[P_YV] - p[P_YVV] * abs(v)
    d_r = -p[P_NR] - p[P_NRR] * abs(r)
    du = (tau_u + m_v * v * r - d_u * u) / m_u
    dv = (-m_u * u * r - d_v * v) / m_v
    dr = (tau_r + p[P_MUV] * u * v - d_r * r) / p[P_MR]
    return u * c - v * s + vcx, u * s + v * c + vcy, r, du, dv, dr


@jit
def rk4_vehicle(
    X: np.ndarray, i: int, tau_u: float, tau_r: float, p: np.ndarray, vcx: float, vcy: float,
    dt: float,
) -> None:
    """Advance row ``i`` of ``X`` by one classical RK4 step with inputs held (zero-order hold)."""
    x0 = X[i, 0]
    y0 = X[i, 1]
    psi0 = X[i, 2]
    u0 = X[i, 3]
    v0 = X[i, 4]
    r0 = X[i, 5]
    h = 0.5 * dt
    a1, b1, c1, d1, e1, f1 = rhs(psi0, u0, v0, r0, tau_u, tau_r, p, vcx, vcy)
    a2, b2, c2, d2, e2, f2 = rhs(
        psi0 + h * c1, u0 + h * d1, v0 + h * e1, r0 + h * f1, tau_u, tau_r, p, vcx, vcy
    )
    a3, b3, c3, d3, e3, f3 = rhs(
        psi0 + h * c2, u0 + h * d2, v0 + h * e2, r0 + h * f2, tau_u, tau_r, p, vcx, vcy
    )
    a4, b4, c4, d4, e4, f4 = rhs(
        psi0 + dt * c3, u0 + dt * d3, v0 + dt * e3, r0 + dt * f3, tau_u, tau_r, p, vcx, vcy
    )
    w = dt / 6.0
    X[i, 0] = x0 + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    X[i, 1] = y0 + w * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    X[i, 2] = psi0 + w * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
    X[i, 3] = u0 + w * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
    X[i, 4] = v0 + w * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
    X[i, 5] = r0 + w * (f1 + 2.0 * f2 + 2.0 * f3 + f4)


@jit
def rk4_step(
    X: np.ndarray, thrust: np.ndarray, P: np.ndarray, current: np.ndarray, dt: float
) -> None:
    """Advance all vehicles in place by one RK4 step; ``thrust[i] = (F_ps, F_sb)`` held.

    ``P`` is (n, N_PARAMS) from :func:`hybrid.vehicle.presets.pack_params`, ``current`` = (V_cx,
    V_cy). psi is left unwrapped (continuous heading); wrap differences where they are used.
    """
    vcx = current[0]
    vcy = current[1]
    for i in range(X.shape[0]):
        arm = P[i, P_ARM]
        tau_u = thrust[i, 0] + thrust[i, 1]
        tau_r = arm * (thrust[i, 0] - thrust[i, 1])
        rk4_vehicle(X, i, tau_u, tau_r, P[i], vcx, vcy, dt)


@jit
def rk4_vehicle_lag(
    X: np.ndarray, i: int, TH: np.ndarray, d_ps: float, d_sb: float, p: np.ndarray,
    vcx: float, vcy: float, dt: float,
) -> None:
    """RK4 step of row ``i`` with first-order thrusters: Fdot = pole (d - F), d held.

    The applied forces (F_ps, F_sb) = ``TH[i, 0:2]`` are states of the same RK4 step as the
    vehicle, driven by the delayed, dead-zoned commands ``d_ps``, ``d_sb`` (docs/model.md §2).
    """
    pole = p[P_TPOLE]
    arm = p[P_ARM]
    x0 = X[i, 0]
    y0 = X[i, 1]
    psi0 = X[i, 2]
    u0 = X[i, 3]
    v0 = X[i, 4]
    r0 = X[i, 5]
    g0 = TH[i, 0]
    s0 = TH[i, 1]
    h = 0.5 * dt
    a1, b1, c1, d1, e1, f1 = rhs(psi0, u0, v0, r0, g0 + s0, arm * (g0 - s0), p, vcx, vcy)
    g1 = pole * (d_ps - g0)
    s1 = pole * (d_sb - s0)
    ga = g0 + h * g1
    sa = s0 + h * s1
    a2, b2, c2, d2, e2, f2 = rhs(psi0 + h * c1, u0 + h * d1, v0 + h * e1, r0 + h * f1,
                                 ga + sa, arm * (ga - sa), p, vcx, vcy)
    g2 = pole * (d_ps - ga)
    s2 = pole * (d_sb - sa)
    gb = g0 + h * g2
    sb = s0 + h * s2
    a3, b3, c3, d3, e3, f3 = rhs(psi0 + h * c2, u0 + h * d2, v0 + h * e2, r0 + h * f2,
                                 gb + sb, arm * (gb - sb), p, vcx, vcy)
    g3 = pole * (d_ps - gb)
    s3 = pole * (d_sb - sb)
    gc = g0 + dt * g3
    sc = s0 + dt * s3
    a4, b4, c4, d4, e4, f4 = rhs(psi0 + dt * c3, u0 + dt * d3, v0 + dt * e3, r0 + dt * f3,
                                 gc + sc, arm * (gc - sc), p, vcx, vcy)
    g4 = pole * (d_ps - gc)
    s4 = pole * (d_sb - sc)
    w = dt / 6.0
    X[i, 0] = x0 + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    X[i, 1] = y0 + w * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    X[i, 2] = psi0 + w * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
    X[i, 3] = u0 + w * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
    X[i, 4] = v0 + w * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
    X[i, 5] = r0 + w * (f1 + 2.0 * f2 + 2.0 * f3 + f4)
    TH[i, 0] = g0 + w * (g1 + 2.0 * g2 + 2.0 * g3 + g4)
    TH[i, 1] = s0 + w * (s1 + 2.0 * s2 + 2.0 * s3 + s4)


@jit
def delay_steps(delay: float, dt: float) -> int:
    """Transport delay as a whole number of steps: round(delay / dt), as DSOR's simulator."""
    return int(round(delay / dt))


@jit
def dead_zone(f: float, width: float) -> float:
    """Commanded force with the dead zone: 0 when |f| < width (DSOR: |input| < min_input)."""
    return 0.0 if abs(f) < width else f


@jit
def thruster_step(
    X: np.ndarray, i: int, TH: np.ndarray, f_ps: float, f_sb: float, p: np.ndarray,
    vcx: float, vcy: float, dt: float, k: int,
) -> None:
    """One RK4 step of vehicle ``i`` from commanded thrusts (F_ps, F_sb) at step index ``k``.

    Ideal thrusters (pole, delay and dead zone all 0): the commands are applied, the RK4 of
    :func:`rk4_vehicle` exactly as without thruster dynamics, and ``TH[i, 0:2]`` records them.
    Otherwise the commands go through the dead zone, then a ring buffer of round(delay / dt)
    steps in ``TH[i, 2:]`` (slot k mod n), then the lag (or straight on when the pole is 0).
    """
    pole = p[P_TPOLE]
    if pole == 0.0 and p[P_TDELAY] == 0.0 and p[P_TDZ] == 0.0:
        arm = p[P_ARM]
        rk4_vehicle(X, i, f_ps + f_sb, arm * (f_ps - f_sb), p, vcx, vcy, dt)
        TH[i, 0] = f_ps
        TH[i, 1] = f_sb
        return
    d_ps = dead_zone(f_ps, p[P_TDZ])
    d_sb = dead_zone(f_sb, p[P_TDZ])
    nd = delay_steps(p[P_TDELAY], dt)
    if nd > 0:
        slot = 2 + 2 * (k % nd)
        c_ps = TH[i, slot]
        c_sb = TH[i, slot + 1]
        TH[i, slot] = d_ps
        TH[i, slot + 1] = d_sb
        d_ps = c_ps
        d_sb = c_sb
    if pole == 0.0:
        arm = p[P_ARM]
        rk4_vehicle(X, i, d_ps + d_sb, arm * (d_ps - d_sb), p, vcx, vcy, dt)
        TH[i, 0] = d_ps
        TH[i, 1] = d_sb
        return
    rk4_vehicle_lag(X, i, TH, d_ps, d_sb, p, vcx, vcy, dt)


@jit
def rk4_step_thrusters(
    X: np.ndarray, TH: np.ndarray, thrust: np.ndarray, P: np.ndarray, current: np.ndarray,
    dt: float, k: int,
) -> None:
    """Advance all vehicles by one RK4 step at step index ``k`` from commanded ``thrust``.

    ``TH`` (n, 2 + 2 n_delay) holds the thruster states (see :func:`thruster_state`); with
    ideal thrusters this is :func:`rk4_step`, bit for bit.
    """
    vcx = current[0]
    vcy = current[1]
    for i in range(X.shape[0]):
        thruster_step(X, i, TH, thrust[i, 0], thrust[i, 1], P[i], vcx, vcy, dt, k)


def thruster_state(P: np.ndarray, dt: float, thrust: np.ndarray | None = None) -> np.ndarray:
    """Thruster states (n, 2 + 2 max n_delay): applied forces, then the delay ring buffer.

    Filled with ``thrust`` (n, 2) (default 0): the thrusters have been commanded that for
    longer than the delay, as a vehicle cruising before t = 0.
    """
    n = P.shape[0]
    nd = max([delay_steps(float(P[i, P_TDELAY]), dt) for i in range(n)] + [0])
    TH = np.zeros((n, 2 + 2 * nd))
    if thrust is not None:
        for i in range(n):
            f_ps = dead_zone(float(thrust[i, 0]), float(P[i, P_TDZ]))
            f_sb = dead_zone(float(thrust[i, 1]), float(P[i, P_TDZ]))
            TH[i, 0::2], TH[i, 1::2] = f_ps, f_sb
    return TH


@jit
def allocate_all(tau: np.ndarray, P: np.ndarray, mode: int, thrust: np.ndarray) -> None:
    """Allocate generalized forces ``tau`` (n, 2) to saturated thruster forces ``thrust``."""
    for i in range(tau.shape[0]):
        f_ps, f_sb = allocate(tau[i, 0], tau[i, 1], P[i, P_ARM], P[i, P_FMAX], mode)
        thrust[i, 0] = f_ps
        thrust[i, 1] = f_sb


def rhs_numpy(
    X: np.ndarray, tau: np.ndarray, params: VehicleParams, current: tuple[float, float] = (0, 0)
) -> np.ndarray:
    """Vectorised derivative of states ``X`` (n, 6) under generalized forces ``tau`` (n, 2)."""
    psi, u, v, r = X[:, 2], X[:, 3], X[:, 4], X[:, 5]
    p = params
    du = (tau[:, 0] + p.m_v * v * r - (-p.X_u - p.X_uu * np.abs(u)) * u) / p.m_u
    dv = (-p.m_u * u * r - (-p.Y_v - p.Y_vv * np.abs(v)) * v) / p.m_v
    dr = (tau[:, 1] + p.m_uv * u * v - (-p.N_r - p.N_rr * np.abs(r)) * r) / p.m_r
    c, s = np.cos(psi), np.sin(psi)
    return np.column_stack(
        (u * c - v * s + current[0], u * s + v * c + current[1], r, du, dv, dr)
    )


def simulate_open_loop(
    X0: np.ndarray,
    thrust: np.ndarray,
    P: np.ndarray,
    dt: float,
    n_steps: int,
    current: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """Integrate with constant thruster forces; returns the trajectory (n_steps + 1, n, 6)."""
    X = np.array(X0, dtype=float, copy=True)
    cur = np.asarray(current, dtype=float)
    th = np.ascontiguousarray(thrust, dtype=float)
    if not (X.shape[0] == th.shape[0] == P.shape[0]):
        raise ValueError(f"state, thrust and parameters must cover the same vehicles: "
                         f"{X.shape[0]}, {th.shape[0]}, {P.shape[0]}")
    out = np.empty((n_steps + 1,) + X.shape)
    out[0] = X
    for k in range(n_steps):
        rk4_step(X, th, P, cur, dt)
        out[k + 1] = X
    return out
