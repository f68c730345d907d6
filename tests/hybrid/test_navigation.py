"""Navigation sensors and filter (hybrid.vehicle.navigation, docs/model.md §2.1), the `ideal`
switch, and what the vehicles act on: the estimate, while the physics keeps the truth."""

from __future__ import annotations

import dataclasses
import json
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.cli import main
from hybrid.numerics import JIT_ENABLED
from hybrid.run.outputs import NAV_COLUMNS, metrics
from hybrid.run.simulate import SimResult, simulate
from hybrid.scenario.loader import DATA, load_scenario
from hybrid.team.formation import Formation, FormationConfig
from hybrid.vehicle import paths as P
from hybrid.vehicle.navigation import N_PH, N_PP, Navigation, NoiseStream, navigation_rng
from tests.hybrid.helpers import run_pure_python

EXAMPLE = (DATA / "example.scenario.yaml").read_text(encoding="utf-8")


def scenario_file(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "s.yaml"
    f.write_text(text, encoding="utf-8")
    return f


@cache
def example_run(ideal: tuple[str, ...] = (), duration: float = 300.0) -> SimResult:
    sc = load_scenario("example", list(ideal))
    return simulate(dataclasses.replace(sc, duration=duration))


def test_defaults_are_on_and_the_filter_beats_its_sensors() -> None:
    """The example navigates with noisy sensors by default; the filtered position is better than
    one GNSS fix (1 m per axis, 1.41 m radial rms) and the heading better than one AHRS sample
    (0.5 deg): measured 0.12 m and 0.22 deg rms."""
    sc = load_scenario("example")
    assert sc.navigation == Navigation() and sc.ideal == frozenset()
    assert sc.vehicles[0].params.thruster_pole > 0.0  # DSOR's thrusters by default too
    m = metrics(example_run())
    nav = m["navigation_error"]
    assert 0.02 < nav["position_m"]["rms"] < 0.5
    assert 0.02 < nav["heading_deg"]["rms"] < 0.5
    assert m["ideal"] == []


def test_the_vehicles_act_on_the_estimate_and_the_physics_on_the_truth() -> None:
    """Controllers read the estimate: navigation noise moves the trajectory (a different run
    from the same seed with ideal navigation), the recorded X is the true state, and the
    recorded estimate differs from it by the navigation error."""
    real, ideal = example_run(), example_run(("navigation",))
    assert real.nav is not None and ideal.nav is None
    assert not np.array_equal(real.X, ideal.X)
    err = np.hypot(real.nav[..., 0] - real.X[..., 0], real.nav[..., 1] - real.X[..., 1])
    assert 0.0 < err[1:].mean() < 0.5
    assert np.all(err[0] == 0.0)  # initialised at launch


def test_ideal_navigation_and_thrusters_reproduce_the_idealised_world() -> None:
    """`ideal: [navigation, thrusters]` is the world before these models: its run equals one
    built by hand with true-state feedback and instant thrust, bit for bit."""
    sc = load_scenario("example", ["navigation", "thrusters"])
    assert sc.navigation is None and all(v.params.ideal_thrusters for v in sc.vehicles)
    base = load_scenario("example")
    by_hand = dataclasses.replace(
        base, navigation=None,
        vehicles=tuple(dataclasses.replace(v, params=v.params.with_ideal_thrusters())
                       for v in base.vehicles))
    a = simulate(dataclasses.replace(sc, duration=60.0))
    b = simulate(dataclasses.replace(by_hand, duration=60.0))
    assert np.array_equal(a.X, b.X) and a.nav is None
    assert [x.time for x in a.applied] == [x.time for x in b.applied]


def test_ideal_acoustic_loses_nothing() -> None:
    sc = load_scenario("example", ["acoustic"])
    assert sc.acoustic.p_loss == 0.0 and not sc.acoustic.collisions
    assert not sc.acoustic.half_duplex and sc.acoustic.loss_model == "fixed"
    res = simulate(dataclasses.replace(sc, duration=200.0))
    assert res.acoustic_sent.sum() > 0 and res.acoustic_lost.sum() == 0


def _straight(nav: Navigation, seconds: float) -> Formation:
    lanes = (P.line((0.0, 0.0), 0.0, 1000.0),)
    return Formation.build(FormationConfig(paths=lanes, navigation=nav, seed=3))


def test_filter_variances_reach_the_kalman_steady_state() -> None:
    """Between fixes the variance grows by q dt a step, a fix multiplies it by R / (P + R): the
    steady state after a fix solves P = (P + q T) R / (P + q T + R), T the sensor period."""
    nav = Navigation()
    f = _straight(nav, 60.0)
    s = f.initial_state()
    f.advance(s, 20000)  # 200 s, a multiple of both periods: just after a fix of each
    for var, q, r, rate in ((s.NS[0, N_PP], nav.position_walk, nav.gnss_sigma ** 2,
                             nav.gnss_rate),
                            (s.NS[0, N_PH], nav.heading_walk, nav.heading_sigma ** 2,
                             nav.ahrs_rate)):
        qt = q / rate
        steady = (-qt + math.sqrt(qt * qt + 4.0 * qt * r)) / 2.0
        assert var == pytest.approx(steady, rel=1e-6)


def test_position_error_is_within_the_filter_variance() -> None:
    """Monte Carlo over the run's samples: the radial position error's mean square is at most
    about twice the per-axis variance the filter reports (two axes): the filter is consistent,
    or conservative where its random walk covers motion a straight run does not have
    (measured 0.56 of it)."""
    nav = Navigation()
    f = _straight(nav, 400.0)
    s = f.initial_state()
    errs, variances = [], []
    for _ in range(2000):
        f.advance(s, 20)
        errs.append((s.XN[0, 0] - s.X[0, 0]) ** 2 + (s.XN[0, 1] - s.X[0, 1]) ** 2)
        variances.append(s.NS[0, N_PP])
    ratio = np.mean(errs[200:]) / (2.0 * np.mean(variances[200:]))
    assert 0.2 < ratio < 1.3


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(1, 5000), min_size=1, max_size=6))
def test_noise_is_the_same_whatever_the_windows(sizes: list[int]) -> None:
    """The kernel asks for windows of any size (stops at events); the noise of a step does not
    depend on them, so a seed gives the same sensors whatever the protocol does."""
    one = NoiseStream(2, navigation_rng(5)).window(0, sum(sizes))
    s = NoiseStream(2, navigation_rng(5))
    k, parts = 0, []
    for m in sizes:
        parts.append(s.window(k, m).copy())
        k += m
    assert np.array_equal(np.concatenate(parts), one)


def test_noise_generator_is_not_the_currents_nor_the_runs() -> None:
    from hybrid.vehicle.current import current_rng

    a = navigation_rng(1).standard_normal(4)
    assert not np.array_equal(a, current_rng(1).standard_normal(4))
    assert not np.array_equal(a, np.random.default_rng(1).standard_normal(4))


def _nav_run() -> np.ndarray:
    res = example_run(duration=20.0)
    assert res.nav is not None
    return np.concatenate([res.X.ravel(), res.nav.ravel(), res.Z.ravel()])


@pytest.mark.skipif(not JIT_ENABLED, reason="compiled kernels not active")
def test_compiled_navigation_identical_to_pure_python() -> None:
    assert np.array_equal(run_pure_python("tests.hybrid.test_navigation", "_nav_run"),
                          _nav_run())


def test_run_folder_reports_navigation_and_ideal(tmp_path: Path, capsys) -> None:
    f = scenario_file(tmp_path, EXAMPLE.replace("duration: 600", "duration: 20"))
    out = tmp_path / "real"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 0
    header = (out / "timeseries.csv").read_text(encoding="utf-8").split("\n", 1)[0]
    assert header.endswith(",".join(NAV_COLUMNS))
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["navigation_error"]["position_m"]["rms"] > 0.0
    out = tmp_path / "ideal"
    assert main(["simulate", str(f), "--ideal", "all", "--no-plots", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["navigation_error"] is None and m["ideal"] == ["acoustic", "navigation",
                                                            "thrusters"]
    assert "x_hat" not in (out / "timeseries.csv").read_text(encoding="utf-8").split("\n")[0]


def test_a_noisier_gnss_from_the_scenario_degrades_the_estimate(tmp_path: Path) -> None:
    text = EXAMPLE + "navigation: {gnss: {sigma: 5.0, rate: 1}, ahrs: {heading_sigma_deg: 2}}\n"
    sc = load_scenario(scenario_file(tmp_path, text))
    assert sc.navigation is not None and sc.navigation.gnss_sigma == 5.0
    assert sc.navigation.heading_sigma == pytest.approx(math.radians(2.0))
    noisy = metrics(simulate(dataclasses.replace(sc, duration=300.0)))["navigation_error"]
    base = metrics(example_run())["navigation_error"]
    assert noisy["position_m"]["rms"] > 2.0 * base["position_m"]["rms"]
    assert noisy["heading_deg"]["rms"] > 2.0 * base["heading_deg"]["rms"]


@pytest.mark.parametrize(("extra", "located"), [
    ("ideal: [thrusters, navgation]\n",
     "26:20: error: unknown value 'navgation' (at ideal[1]); did you mean 'navigation'?"),
    ("ideal: 3\n", "26:8: error: expected true, false or a list, got int 3 (at ideal)"),
    ("navigation: {gnss: {sigma: -1}}\n",
     "26:28: error: -1 is out of range [0, 1000] (at navigation.gnss.sigma)"),
    ("navigation: {gps: {sigma: 1}}\n", "26:14: error: unknown key 'gps'"),
    ("navigation: {ahrs: {rate: 0}}\n",
     "26:27: error: expected a positive number, got 0 (at navigation.ahrs.rate)"),
])
def test_bad_navigation_keys_are_located(tmp_path: Path, capsys, extra: str,
                                         located: str) -> None:
    f = scenario_file(tmp_path, EXAMPLE + extra)
    assert main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert f"s.yaml:{located}" in err and "Traceback" not in err, err
    assert not (tmp_path / "run").exists()


def test_bad_ideal_on_the_command_line_is_an_error(tmp_path: Path, capsys) -> None:
    assert main(["simulate", "example", "--ideal", "thruster", "--duration", "5",
                 "--no-plots", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "unknown value 'thruster' (at ideal[0]); did you mean 'thrusters'?" in err
