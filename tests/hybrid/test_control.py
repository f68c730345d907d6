"""Seed s.3.1 claims: LQR yaw loop with and without sway feedback; exponential surge error."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from hybrid.vehicle.control import (
    SurgeController,
    YawDesignError,
    bryson_weights,
    design_yaw_lqr,
    surge_force,
    sway_yaw_linearization,
)
from hybrid.vehicle.dynamics import ALLOC_YAW_PRIORITY, allocate, rhs, rk4_step
from hybrid.vehicle.presets import FAROL, IST2013, NOMINAL_SPEED
from tests.hybrid.helpers import heading_step, settling_time

# The instant-thrust design claims below are for ideal thrusters (test_thrusters has the rest).
FAROL_I = FAROL.with_ideal_thrusters()


def test_linearization_matches_jacobian_of_nonlinear_model() -> None:
    """A of docs/model.md §3.1 equals the numerical Jacobian of the full model at (u0, 0, 0)."""
    p = FAROL
    u0 = NOMINAL_SPEED
    a, b = sway_yaw_linearization(p, u0)
    row = p.as_array()
    h = 1e-7

    def f(v: float, r: float, tau_r: float) -> np.ndarray:
        d = rhs(0.0, u0, v, r, 0.0, tau_r, row, 0.0, 0.0)
        return np.array([d[4], d[5]])

    dv = (f(h, 0, 0) - f(-h, 0, 0)) / (2 * h)
    dr = (f(0, h, 0) - f(0, -h, 0)) / (2 * h)
    jac = np.column_stack([dv, dr])
    np.testing.assert_allclose(a[:2, :2], jac, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(b[:2, 0], (f(0, 0, 1.0) - f(0, 0, -1.0)) / 2.0, rtol=1e-9)


def test_bryson_weights_are_diagonal_inverse_squares() -> None:
    q, r = bryson_weights(2.0, 0.5, 0.25, 10.0)
    np.testing.assert_allclose(q, np.diag([0.25, 4.0, 16.0]))
    np.testing.assert_allclose(r, [[0.01]])
    with pytest.raises(ValueError):
        bryson_weights(0.0, 1.0, 1.0, 1.0)


@pytest.mark.parametrize("params", [FAROL, IST2013], ids=lambda p: p.name)
def test_lqr_stable_with_and_without_sway_feedback(params) -> None:
    ctrl = design_yaw_lqr(params)
    assert ctrl.k_v == 0.0 and ctrl.K_full[0] != 0.0
    assert ctrl.is_stable(ctrl.K_full)
    assert ctrl.is_stable()
    # CARE residual: the gain is the optimal one for (A, B, Q, R).
    a, b, p_, q, r = ctrl.A, ctrl.B, ctrl.P, ctrl.Q, ctrl.R
    res = a.T @ p_ + p_ @ a - p_ @ b @ np.linalg.solve(r, b.T) @ p_ + q
    assert np.max(np.abs(res)) < 1e-8 * np.max(np.abs(q))


def test_poles_alike_with_and_without_sway_feedback() -> None:
    """Seed: the eigenvalues are quite similar; with the default maxima all are real."""
    ctrl = design_yaw_lqr(FAROL_I)
    full = np.sort(ctrl.poles(ctrl.K_full).real)
    kv0 = np.sort(ctrl.poles().real)
    assert np.all(np.abs(ctrl.poles().imag) < 1e-9), "k_v = 0 loop should not oscillate"
    assert np.all(np.abs(ctrl.poles(ctrl.K_full).imag) < 1e-9)
    np.testing.assert_allclose(kv0, full, rtol=0.25)


@pytest.mark.parametrize("step_deg", [30.0, 45.0])
def test_yaw_step_settles_under_4s_without_oscillation(step_deg: float) -> None:
    """Nonlinear farol model at 0.5 m/s, thrusters saturated: < 4 s (2 % band), tiny overshoot."""
    ctrl = design_yaw_lqr(FAROL_I)
    step = math.radians(step_deg)
    t, psi = heading_step(FAROL_I, ctrl, step)
    ts = settling_time(t, psi, step)
    overshoot = (psi.max() - step) / step
    assert ts < 4.0, f"settling {ts:.2f} s"
    assert overshoot < 0.01, f"overshoot {100 * overshoot:.2f} %"
    err = psi - step
    crossings = np.count_nonzero(np.diff(np.sign(err[np.abs(err) > 1e-4])))
    assert crossings <= 1, "heading oscillates around the reference"


def test_yaw_step_alike_with_and_without_sway_feedback() -> None:
    step = math.radians(30.0)
    ctrl = design_yaw_lqr(FAROL_I)
    full = design_yaw_lqr(FAROL_I, sway_feedback=True)
    t, psi0 = heading_step(FAROL_I, ctrl, step)
    _, psi1 = heading_step(FAROL_I, full, step)
    assert np.max(np.abs(psi0 - psi1)) < 0.1 * step
    assert abs(settling_time(t, psi0, step) - settling_time(t, psi1, step)) < 1.0


def test_weak_design_is_slower_showing_the_test_can_fail() -> None:
    """Soft Bryson maxima (psi_max = 0.5 rad) miss the 4 s target: the criterion discriminates."""
    ctrl = design_yaw_lqr(FAROL_I, v_max=0.5, r_max=0.5, psi_max=0.5)
    t, psi = heading_step(FAROL_I, ctrl, math.radians(30.0))
    assert settling_time(t, psi, math.radians(30.0)) > 3.0


@pytest.mark.parametrize("k", [0.5, 1.0, 2.0])
def test_surge_error_decays_exponentially(k: float) -> None:
    """Straight run from 0.3 to 0.5 m/s: log|e| has slope -k while the thrusters are unsaturated."""
    p = FAROL
    ctrl = SurgeController.for_vehicle(p, k)
    dt, u_d = 0.01, 0.5
    X = np.zeros((1, 6))
    X[0, 3] = 0.3
    P, cur, thrust = p.as_array()[None, :], np.zeros(2), np.zeros((1, 2))
    t, e = [], []
    for n in range(int(4.0 / (k * dt))):
        f = ctrl.force(X[0, 3], u_d)
        thrust[0] = allocate(f, 0.0, p.arm, p.f_max, ALLOC_YAW_PRIORITY)
        assert abs(thrust[0, 0]) < p.f_max
        t.append(n * dt)
        e.append(X[0, 3] - u_d)
        rk4_step(X, thrust, P, cur, dt)
    slope, _ = np.polyfit(np.array(t), np.log(np.abs(e)), 1)
    assert slope == pytest.approx(-k, rel=0.01)


def test_surge_force_formula_feedforward_sign() -> None:
    """F = beta u|u| + d_lin u + m_u du_d - m_u k e (the seed's -m du_d is a typo)."""
    p = IST2013
    f = surge_force(0.7, p.m_u, p.beta, p.d_lin, 0.4, 0.5, 0.2)
    expect = p.beta * 0.16 + p.d_lin * 0.4 + p.m_u * 0.2 - p.m_u * 0.7 * (0.4 - 0.5)
    assert f == pytest.approx(expect, rel=1e-12)
    with pytest.raises(ValueError):
        SurgeController.for_vehicle(p, 0.0)


@pytest.mark.parametrize(("change", "u0", "why"), [
    ({}, 4.0, "its closed loop without sway feedback is unstable (poles 0.119±"),
    ({"Y_v": 55.1}, 0.5, "its closed loop without sway feedback is unstable"),
    ({"Y_vdot": 30.0}, 0.5, "its sway-yaw model or Bryson weights are not finite"),
    ({"m": 1e300}, 0.5, "the Riccati equation has no stabilising solution"),
    ({"Y_v": 0.0, "N_r": 0.0, "Y_vv": 0.0}, 0.5, "the Riccati equation has no"),
])
def test_a_failed_yaw_design_is_a_yaw_design_error(change: dict, u0: float, why: str) -> None:
    """Regression: scipy's LinAlgError, a ZeroDivisionError or a bare ValueError came out
    (and scipy's RuntimeWarnings); every failure is now one YawDesignError saying why."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(YawDesignError) as exc:
            design_yaw_lqr(dataclasses.replace(FAROL_I, **change), u0)
    assert str(exc.value).startswith(why), exc.value
