"""The Gauss–Markov ocean current (hybrid.vehicle.current, docs/model.md §2): its statistics,
its use in a run (reproducible per seed, the constant form unchanged) and its located errors."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hybrid.cli import main
from hybrid.numerics import JIT_ENABLED
from hybrid.run.outputs import CURRENT_COLUMNS, metrics, timeseries_columns
from hybrid.run.simulate import simulate
from hybrid.scenario.loader import DATA, load_scenario
from hybrid.vehicle.current import CurrentStream, GaussMarkovCurrent, current_rng
from tests.hybrid.helpers import run_pure_python

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = (DATA / "example.scenario.yaml").read_text(encoding="utf-8").replace(
    "duration: 600", "duration: 3")
CONSTANT = "current: [0.0, 0.0]"
GM = "current: {mean: [0.1, 0.0], sigma: 0.05, tau: 60}"


def scenario_file(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


@pytest.mark.parametrize("dt", [0.1, 5.0])
def test_stationary_std_mean_and_correlation_time_match(dt: float) -> None:
    """1000 correlation times: mean, std and tau (from the lag-dt autocorrelation, exp(-dt/tau)
    exactly for the exact discretisation, however coarse dt is) within sampling error."""
    model = GaussMarkovCurrent((0.1, -0.05), 0.05, 20.0)
    n = int(round(20_000.0 / dt))
    v = model.series(np.random.default_rng(7), dt, n)
    x = v - v.mean(axis=0)
    assert v.mean(axis=0) == pytest.approx([0.1, -0.05], abs=0.01)  # ~ sigma sqrt(2 tau / T)
    assert v.std(axis=0) == pytest.approx([0.05, 0.05], rel=0.06)
    rho = (x[:-1] * x[1:]).sum(axis=0) / (x * x).sum(axis=0)
    assert -dt / np.log(rho) == pytest.approx([20.0, 20.0], rel=0.12)
    lag = int(round(20.0 / dt))  # one tau: exp(-1)
    rho_tau = (x[:-lag] * x[lag:]).sum(axis=0) / (x * x).sum(axis=0)
    assert rho_tau == pytest.approx([math.exp(-1.0)] * 2, abs=0.06)
    assert abs(np.corrcoef(v.T)[0, 1]) < 0.1  # independent components


def test_stream_windows_give_the_same_series_however_asked() -> None:
    model = GaussMarkovCurrent((0.0, 0.2), 0.1, 5.0)
    whole = model.series(np.random.default_rng(3), 0.01, 10_000)
    s = CurrentStream(model, 0.01, np.random.default_rng(3))
    parts, k = [], 0
    for size in (1, 7, 4096, 1, 5000, 895):
        parts.append(s.window(k, size).copy())
        k += size
    assert np.array_equal(np.concatenate(parts), whole)
    assert np.array_equal(s.window(9_999, 1)[0], whole[9_999])


def test_zero_sigma_is_the_constant_mean_exactly() -> None:
    v = GaussMarkovCurrent((0.1, -0.3), 0.0, 60.0).series(current_rng(1), 0.01, 1000)
    assert (v == np.array([0.1, -0.3])).all()


def _gm_example(seed: int = 1, sigma: float = 0.05, duration: float = 20.0):
    sc = load_scenario("example")
    return dataclasses.replace(sc, seed=seed, duration=duration, current=(0.1, 0.0),
                               current_variation=GaussMarkovCurrent((0.1, 0.0), sigma, 60.0))


def test_gauss_markov_run_is_reproducible_per_seed_and_recorded() -> None:
    a, b, c = simulate(_gm_example(1)), simulate(_gm_example(1)), simulate(_gm_example(2))
    assert a.current is not None and a.current.shape == (a.t.size, 2)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.current, b.current)
    assert not np.array_equal(a.current, c.current)
    assert np.ptp(a.current, axis=0).min() > 0.0  # it varies
    m = metrics(a)["current_m_s"]
    assert m["mean"] == pytest.approx(a.current.mean(axis=0).tolist())
    assert m["std"] == pytest.approx(a.current.std(axis=0).tolist())


def test_zero_sigma_run_is_the_constant_run_bit_for_bit() -> None:
    """The per-step current array path of the kernel = the constant path, protocol included
    (the current's generator is not the run's: the channel's draws are unchanged)."""
    gm = simulate(_gm_example(sigma=0.0))
    const = simulate(dataclasses.replace(_gm_example(), current_variation=None))
    assert const.current is None
    assert np.array_equal(gm.X, const.X) and np.array_equal(gm.Z, const.Z)
    assert [a.time for a in gm.applied] == [a.time for a in const.applied]


def test_run_folder_current_columns_only_when_it_varies(tmp_path: Path) -> None:
    for form, varying in ((CONSTANT, False), (GM, True)):
        out = tmp_path / ("gm" if varying else "const")
        f = scenario_file(tmp_path, EXAMPLE.replace(CONSTANT, form))
        assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 0
        header = (out / "timeseries.csv").read_text(encoding="utf-8").split("\n", 1)[0]
        assert header.split(",") == timeseries_columns(3, varying, navigation=True)
        assert (",".join(CURRENT_COLUMNS) in header) == varying
        m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
        assert ("current_m_s" in m) == varying


def _kernel_run() -> np.ndarray:
    res = simulate(_gm_example(duration=8.0))
    assert res.current is not None
    return np.concatenate([res.X.ravel(), res.Z.ravel(), res.current.ravel()])


@pytest.mark.skipif(not JIT_ENABLED, reason="compiled kernels not active")
def test_compiled_varying_current_identical_to_pure_python() -> None:
    pure = run_pure_python("tests.hybrid.test_current", "_kernel_run")
    assert np.array_equal(pure, _kernel_run())


@pytest.mark.parametrize(("form", "located"), [
    ("{mean: [0.1, 0], sigma: -0.05, tau: 60}",
     "s.yaml:24:34: error: -0.05 is out of range [0, 20] (at current.sigma)"),
    ("{mean: [0.1, 0], sigma: 0.05, tau: 0}",
     "s.yaml:24:45: error: expected a positive number, got 0 (at current.tau)"),
    ("{mean: [0.1, 0], sigma: 0.05, tau: -3}",
     "s.yaml:24:45: error: expected a positive number, got -3 (at current.tau)"),
    ("{mean: [30, 0], sigma: 0.05, tau: 60}",
     "s.yaml:24:17: error: a current of 30 m/s is out of range [0, 20] m/s (at current.mean)"),
    ("{mean: [0.1, 0], sigma: 0.05, tua: 60}", "unknown key 'tua' (at current.tua)"),
    ("{mean: [0.1, 0], sigma: 0.05}", "missing required key 'tau' (at current)"),
    ("strong", "expected a pair [North, East] of numbers or a mapping"),
])
def test_bad_gauss_markov_current_is_located(tmp_path: Path, capsys, form: str,
                                             located: str) -> None:
    f = scenario_file(tmp_path, EXAMPLE.replace(CONSTANT, f"current: {form}"))
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 2
    assert not out.exists()
    assert located in capsys.readouterr().err


def test_gauss_markov_current_loads(tmp_path: Path) -> None:
    sc = load_scenario(scenario_file(tmp_path, EXAMPLE.replace(CONSTANT, GM)))
    assert sc.current == (0.1, 0.0)
    assert sc.current_variation == GaussMarkovCurrent((0.1, 0.0), 0.05, 60.0)
    assert load_scenario("example").current_variation is None
