"""Thruster lag, delay and dead zone (docs/model.md §2) and the yaw design for them (§3.1)."""

from __future__ import annotations

import math
from pathlib import Path as FsPath

import numpy as np
import pytest

from hybrid.numerics import JIT_ENABLED
from hybrid.vehicle.control import SurgeController, augmented_poles, design_yaw_lqr, yaw_moment
from hybrid.vehicle.dynamics import (
    ALLOC_YAW_PRIORITY,
    allocate,
    delay_steps,
    rk4_step,
    rk4_step_thrusters,
    thruster_state,
)
from hybrid.vehicle.presets import FAROL
from tests.hybrid.helpers import run_pure_python, settling_time

ROOT = FsPath(__file__).resolve().parents[2]
STEP = math.radians(30.0)
FAROL_I = FAROL.with_ideal_thrusters()  # `ideal: [thrusters]`
OLD = design_yaw_lqr(FAROL_I)  # the instant-thrust design, K = [0, 33.7, 72]


def heading_step_thr(params, gain, step=STEP, u0=0.5, duration=20.0, dt=0.01):
    """Heading response to a step from steady surge u0, through the thruster model."""
    surge = SurgeController.for_vehicle(params)
    X = np.zeros((1, 6))
    X[0, 3] = u0
    P = params.as_array()[None, :]
    f0 = surge.force(u0, u0)
    TH = thruster_state(P, dt, np.array([[0.5 * f0, 0.5 * f0]]))
    thrust, cur = np.zeros((1, 2)), np.zeros(2)
    n = int(round(duration / dt))
    psi = np.empty(n + 1)
    psi[0] = 0.0
    for k in range(n):
        _, _, h, u, v, r = X[0]
        tau_r = yaw_moment(gain[0], gain[1], gain[2], v, r, h, step)
        thrust[0] = allocate(surge.force(u, u0), tau_r, params.arm, params.f_max,
                             ALLOC_YAW_PRIORITY)
        rk4_step_thrusters(X, TH, thrust, P, cur, dt, k)
        psi[k + 1] = X[0, 2]
    return np.arange(n + 1) * dt, psi


def test_step_in_command_reaches_63_percent_after_delay_plus_time_constant() -> None:
    p, dt = FAROL, 0.01
    P = p.as_array()[None, :]
    X, TH = np.zeros((1, 6)), thruster_state(P, dt)
    cmd = np.array([[10.0, 10.0]])
    nd = delay_steps(p.thruster_delay, dt)
    assert nd == 34  # round(0.345 / 0.01) = round(34.4999...), as DSOR rounds it: 0.34 s
    applied = []
    for k in range(200):
        rk4_step_thrusters(X, TH, cmd, P, np.zeros(2), dt, k)
        applied.append(TH[0, 0])
    t = (np.arange(200) + 1) * dt
    assert np.all(np.array(applied)[t <= nd * dt + 1e-9] == 0.0)  # nothing before the delay
    t63 = t[np.argmax(np.array(applied) >= 10.0 * (1 - math.exp(-1)))]
    assert abs(t63 - (nd * dt + 1.0 / p.thruster_pole)) <= dt
    expect = 10.0 * (1.0 - math.exp(-p.thruster_pole * (t[-1] - nd * dt)))
    assert abs(applied[-1] - expect) < 1e-6  # RK4 of the lag: exact to 1e-6 N


def test_command_inside_the_dead_zone_gives_no_force() -> None:
    p, dt = FAROL, 0.01
    assert p.thruster_dead_zone == pytest.approx(36.0 * 0.086**2)  # 8.6 % of the input range
    P = p.as_array()[None, :]
    X, TH = np.zeros((1, 6)), thruster_state(P, dt)
    cmd = np.array([[0.99 * p.thruster_dead_zone, -0.99 * p.thruster_dead_zone]])
    for k in range(100):
        rk4_step_thrusters(X, TH, cmd, P, np.zeros(2), dt, k)
    assert np.all(TH == 0.0) and np.all(X == 0.0)


def test_ideal_switch_reproduces_the_ideal_path_bit_for_bit() -> None:
    p = FAROL.with_ideal_thrusters()
    assert p.ideal_thrusters and not FAROL.ideal_thrusters
    P = p.as_array()[None, :]
    X0 = np.array([[0.0, 0.0, 0.1, 0.4, 0.05, 0.02]])
    a, b = X0.copy(), X0.copy()
    TH = thruster_state(P, 0.01)
    thrust = np.array([[12.0, -3.0]])
    for k in range(300):
        rk4_step(a, thrust, P, np.zeros(2), 0.01)
        rk4_step_thrusters(b, TH, thrust, P, np.zeros(2), 0.01, k)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("sway", [False, True])
def test_new_design_meets_the_claim_with_thrusters_on(sway: bool) -> None:
    """30 deg step: within 5 % (1.5 deg) in < 4 s, overshoot < 2 %, no sustained oscillation."""
    ctrl = design_yaw_lqr(FAROL, sway_feedback=sway)
    assert np.all(augmented_poles(ctrl, FAROL).real < 0.0)
    t, psi = heading_step_thr(FAROL, ctrl.K)
    assert settling_time(t, psi, STEP, band=0.05) < 4.0
    if not sway:
        assert settling_time(t, psi, STEP, band=0.02) < 4.0  # 0.6 deg: measured 3.72 s
    assert (psi.max() - STEP) / STEP < 0.02
    tail = psi[t > 10.0]
    assert tail.max() - tail.min() < math.radians(0.2)


def test_old_gains_oscillate_with_thrusters_on() -> None:
    """The instant-thrust gains: unstable on the lag + Pade model, a sustained oscillation."""
    assert np.any(augmented_poles(OLD, FAROL, gain=OLD.K).real > 0.0)
    t, psi = heading_step_thr(FAROL, OLD.K)
    tail = psi[t > 15.0]
    assert tail.max() - tail.min() > math.radians(10.0)  # measured 28.9 deg peak to peak
    assert (psi.max() - STEP) / STEP > 0.3  # measured 48.5 %


def _formation_run() -> np.ndarray:
    from hybrid.team.formation import Formation, FormationConfig
    from hybrid.vehicle import paths as P

    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0), [0.0, -5.0, 5.0]))
    f = Formation.build(FormationConfig(paths=lanes, params=FAROL))
    st = f.initial_state(s0=[0.0, 3.0, -2.0])
    f.advance(st, 400)
    return np.concatenate([st.X.ravel(), st.Z.ravel(), st.TH.ravel()])


@pytest.mark.skipif(not JIT_ENABLED, reason="compiled kernels not active")
def test_compiled_thrusters_identical_to_pure_python() -> None:
    pure = run_pure_python("tests.hybrid.test_thrusters", "_formation_run")
    fast = _formation_run()
    assert np.array_equal(pure, fast)


# --- farol's thrusters in a formation run (docs/model.md §3.1, §9) --------------------------


def _example_with(params, bryson=(1.0, None, None), duration=120.0):
    """The built-in example with every vehicle on ``params``, short, r_max/psi_max defaulted."""
    import dataclasses

    from hybrid.scenario.loader import load_scenario

    sc = load_scenario("example")
    vs = tuple(dataclasses.replace(v, params=params) for v in sc.vehicles)
    return dataclasses.replace(sc, vehicles=vs, bryson=bryson, duration=duration)


def test_lagged_formation_error_close_to_the_ideal_one() -> None:
    """Lagged thrusters with their own yaw design: along-path error < 2x the ideal thrusters'
    (measured 1.21 m against 0.69 m rms after 40 s), the heading loop not limit-cycling."""
    from hybrid.run.outputs import metrics
    from hybrid.run.simulate import simulate

    ideal = metrics(simulate(_example_with(FAROL_I)))["along_path_error_m"]["rms"]
    res = simulate(_example_with(FAROL))
    lagged = metrics(res)["along_path_error_m"]["rms"]
    assert lagged < 2.0 * ideal
    assert metrics(res)["cross_track_error_m"]["max"] < 0.5


def test_instant_thrust_maxima_are_refused_for_farol(tmp_path: FsPath) -> None:
    """Explicit r_max 0.4, psi_max 0.15 (the instant-thrust gains) with DSOR's thrusters:
    the old code ran it, the heading limit-cycling (r 0.53 rad/s rms, thrusters saturated 87 %
    of the time, u 0.45 against u_ref 1.0) and the along-path error reached 14 m rms; the design
    is now refused, at control.r_max, naming the defaults that design."""
    from hybrid.scenario.loader import load_scenario
    from hybrid.team.formation import Formation, FormationConfig
    from hybrid.vehicle import paths as P
    from hybrid.vehicle.control import YawDesignError
    from textio.errors import SpecError

    with pytest.raises(YawDesignError, match="thrusters' lag and delay"):
        design_yaw_lqr(FAROL, 0.5, 1.0, 0.4, 0.15)
    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0), [0.0, -5.0, 5.0]))
    with pytest.raises(YawDesignError):
        Formation.build(FormationConfig(paths=lanes, params=FAROL,
                                        bryson=(1.0, 0.4, 0.15)))
    text = (ROOT / "hybrid/data/example.scenario.yaml").read_text()
    assert "control: {surge_gain: 1.0, v_max: 1.0, sway_feedback: false}" in text
    f = tmp_path / "dsor.scenario.yaml"
    f.write_text(text.replace("v_max: 1.0,", "v_max: 1.0, r_max: 0.4, psi_max: 0.15,"))
    with pytest.raises(SpecError, match=r"control\.r_max.*r_max, psi_max are 1, 1\.1") as exc:
        load_scenario(f)
    assert "augmented-model poles 1.41±3.75j" in str(exc.value)
    f.write_text(f.read_text() + "ideal: [thrusters]\n")  # the instant-thrust vehicle takes them
    assert load_scenario(f).vehicles[0].params.ideal_thrusters


def test_thrusters_start_at_the_cruise_thrust_of_the_starting_speed() -> None:
    """A vehicle starting slower than u_f starts with its own cruise thrust, not u_f's."""
    import dataclasses

    from hybrid.run.simulate import Simulation

    sc = _example_with(FAROL)
    vs = (dataclasses.replace(sc.vehicles[0], speed=0.2),) + sc.vehicles[1:]
    sim = Simulation(dataclasses.replace(sc, vehicles=vs))
    f0 = SurgeController.for_vehicle(FAROL).force(0.2, 0.2)
    assert np.allclose(sim.fs.TH[0], 0.5 * f0)
    assert sim.fs.TH[1, 0] > 2.0 * sim.fs.TH[0, 0]
