"""Vehicle model, allocation with saturation, RK4 integrator and angle wrapping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from hybrid.numerics import wrap_angle, wrap_angles
from hybrid.vehicle.dynamics import (
    ALLOC_CLIP,
    ALLOC_YAW_PRIORITY,
    allocate,
    generalized_forces,
    rhs_numpy,
    rk4_step,
    simulate_open_loop,
)
from hybrid.vehicle.presets import FAROL, IST2013, get_preset, pack_params

finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(deadline=None)
@given(finite)
def test_wrap_angle_range_and_congruence(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    k = (a - w) / (2 * math.pi)
    assert abs(k - round(k)) < 1e-6
    assert wrap_angles(np.array([a]))[0] == w


def test_wrap_angle_boundaries() -> None:
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-0.0) == 0.0


def test_presets_derived_quantities() -> None:
    p = get_preset()
    assert p is FAROL and (p.m_u, p.m_v, p.m_r, p.m_uv) == (50.0, 60.0, 4.64, -10.0)
    assert p.max_yaw_moment == pytest.approx(10.8)
    assert p.top_speed == pytest.approx(1.62, abs=0.005)
    assert p.d_u(0.5) == pytest.approx(13.75) and p.d_v(-0.1) == pytest.approx(65.2)
    assert IST2013.m_r == pytest.approx(9.69)
    with pytest.raises(KeyError):
        get_preset("remus")


@settings(deadline=None)
@given(finite, finite, st.sampled_from([FAROL, IST2013]))
def test_allocation_saturates_thrusters_and_keeps_yaw_priority(tau_u: float, tau_r: float,
                                                               p) -> None:
    f_ps, f_sb = allocate(tau_u, tau_r, p.arm, p.f_max, ALLOC_YAW_PRIORITY)
    assert abs(f_ps) <= p.f_max + 1e-9 and abs(f_sb) <= p.f_max + 1e-9
    tu, tr = generalized_forces(f_ps, f_sb, p.arm)
    tr_max = p.max_yaw_moment
    # The yaw moment is kept whenever it is feasible at all, else it saturates at its maximum.
    assert tr == pytest.approx(max(-tr_max, min(tr_max, tau_r)), rel=1e-9, abs=1e-9)
    if abs(tau_u) / 2 + abs(tau_r) / (2 * p.arm) <= p.f_max:  # feasible: exact inverse
        assert tu == pytest.approx(tau_u, rel=1e-9, abs=1e-9)
    else:  # surge gets what is left, same sign, never more than asked
        assert abs(tu) <= abs(tau_u) + 1e-9 and tu * tau_u >= 0.0
    c_ps, c_sb = allocate(tau_u, tau_r, p.arm, p.f_max, ALLOC_CLIP)
    assert abs(c_ps) <= p.f_max and abs(c_sb) <= p.f_max


def _rk4_numpy(X: np.ndarray, tau: np.ndarray, dt: float, cur=(0.0, 0.0)) -> np.ndarray:
    k1 = rhs_numpy(X, tau, FAROL, cur)
    k2 = rhs_numpy(X + dt / 2 * k1, tau, FAROL, cur)
    k3 = rhs_numpy(X + dt / 2 * k2, tau, FAROL, cur)
    k4 = rhs_numpy(X + dt * k3, tau, FAROL, cur)
    return X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_compiled_rk4_matches_independent_numpy_form() -> None:
    rng = np.random.default_rng(3)
    X = rng.normal(size=(5, 6)) * [10, 10, 2, 0.5, 0.2, 0.3]
    thrust = rng.uniform(-36, 36, size=(5, 2))
    tau = np.column_stack([thrust.sum(1), FAROL.arm * (thrust[:, 0] - thrust[:, 1])])
    cur = (0.1, -0.05)
    Xk = X.copy()
    rk4_step(Xk, thrust, pack_params(FAROL, 5), np.array(cur), 0.01)
    np.testing.assert_allclose(Xk, _rk4_numpy(X, tau, 0.01, cur), rtol=1e-12, atol=1e-12)


def test_rk4_is_fourth_order_against_tight_solve_ivp() -> None:
    X0 = np.array([[0.0, 0.0, 0.3, 0.8, -0.1, 0.2]])  # no sign change of u, v, r: smooth
    thrust = np.array([[30.0, 10.0]])
    P = pack_params(FAROL, 1)
    tau = np.array([[40.0, FAROL.arm * 20.0]])
    T = 4.0
    ref = solve_ivp(lambda t, x: rhs_numpy(x[None, :], tau, FAROL)[0], (0, T), X0[0],
                    method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    errs = []
    for dt in (0.2, 0.1):
        traj = simulate_open_loop(X0, thrust, P, dt, int(round(T / dt)))
        errs.append(np.max(np.abs(traj[-1, 0] - ref)))
    assert 12.0 < errs[0] / errs[1] < 20.0  # ~2^4


def test_top_speed_and_mirror_symmetry() -> None:
    P = pack_params(FAROL, 2)
    X0 = np.zeros((2, 6))
    traj = simulate_open_loop(X0, np.array([[36.0, 36.0], [36.0, 20.0]]), P, 0.05, 1200)
    assert traj[-1, 0, 3] == pytest.approx(FAROL.top_speed, rel=1e-6)
    mirror = simulate_open_loop(X0[:1], np.array([[20.0, 36.0]]), pack_params(FAROL, 1), 0.05,
                                1200)
    np.testing.assert_allclose(mirror[:, 0, [0, 3]], traj[:, 1, [0, 3]], atol=1e-9)
    np.testing.assert_allclose(mirror[:, 0, [1, 2, 4, 5]], -traj[:, 1, [1, 2, 4, 5]], atol=1e-9)


def test_open_loop_rejects_mismatched_vehicle_counts() -> None:
    """Regression: a 2-vehicle state with 1-vehicle thrust read past the arrays (flaky)."""
    with pytest.raises(ValueError, match="vehicles"):
        simulate_open_loop(np.zeros((2, 6)), np.zeros((1, 2)), pack_params(FAROL, 1), 0.1, 1)


def test_current_adds_to_kinematics_only() -> None:
    X0 = np.zeros((1, 6))
    traj = simulate_open_loop(X0, np.zeros((1, 2)), pack_params(FAROL, 1), 0.1, 100,
                              current=(0.2, -0.1))
    np.testing.assert_allclose(traj[-1, 0], [2.0, -1.0, 0, 0, 0, 0], atol=1e-12)
