"""The compiled formation step: pure-Python reference identity, determinism, event stops."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path as FsPath

import numpy as np
import pytest

from hybrid.numerics import JIT_ENABLED
from hybrid.team.estimators import EstimatorConfig
from hybrid.team.formation import Z_S, Formation, FormationConfig
from hybrid.vehicle import paths as P
from tests.hybrid import scenario_small

ROOT = FsPath(__file__).resolve().parents[2]


@pytest.mark.skipif(not JIT_ENABLED, reason="compiled kernels not active")
def test_compiled_kernels_identical_to_pure_python() -> None:
    """Same scenario with NUMBA_DISABLE_JIT=1 in a subprocess: every float bit-identical."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-m", "tests.hybrid.scenario_small"], cwd=ROOT,
                         env=env, capture_output=True, text=True, check=True, timeout=300)
    pure = np.array([float.fromhex(v) for v in out.stdout.split()])
    fast = scenario_small.run()
    assert pure.shape == fast.shape
    assert np.array_equal(pure, fast), f"max diff {np.max(np.abs(pure - fast))}"


def test_runs_are_deterministic() -> None:
    assert np.array_equal(scenario_small.run(), scenario_small.run())


def formation(strategy: str = "scs", th: float = 0.005) -> Formation:
    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0), [0.0, -5.0, 5.0]))
    return Formation.build(FormationConfig(
        paths=lanes, estimators=EstimatorConfig(strategy, rate=0.5 / 110.0, th=th)))


def test_one_call_equals_many_single_steps() -> None:
    f = formation("exact")
    a = f.initial_state(s0=[0.0, 3.0, -2.0])
    b = f.initial_state(s0=[0.0, 3.0, -2.0])
    f.advance(a, 500)
    for _ in range(500):
        f.advance(b, 1)
    assert a.k == b.k == 500
    assert np.array_equal(a.X, b.X) and np.array_equal(a.Z, b.Z)


def test_stop_on_trigger_stops_at_the_crossing_and_waits_for_the_reset() -> None:
    f = formation("scs", th=0.005)
    st = f.initial_state(s0=[0.0, 3.0, -2.0])
    done = f.advance(st, 10_000, stop_on_trigger=True)
    assert 0 < done < 10_000 and st.bank.trig.any()
    err = np.abs(st.bank.self_estimates(st.t)[:, 0] - st.S)
    assert np.all(err[st.bank.trig[:, 0] == 1] > 0.005)
    assert f.advance(st, 10, stop_on_trigger=True) == 0  # still pending: no step taken
    for i in np.flatnonzero(st.bank.trig[:, 0]):
        st.bank.scs_broadcast_instant(int(i), float(st.S[i]), st.t)
    assert f.advance(st, 10, stop_on_trigger=True) > 0


def test_acs_triggers_per_link() -> None:
    f = formation("acs", th=0.005)
    st = f.initial_state(s0=[0.0, 3.0, -2.0])
    f.advance(st, 10_000, stop_on_trigger=True)
    trig = st.bank.trig
    assert trig.shape == (3, 3) and trig.any() and not np.diag(trig).any()


def test_refresh_keeps_the_projection_on_the_current_lap() -> None:
    f = formation("exact")
    st = f.initial_state()
    f.advance(st, int(1.2 * f.config.paths[0].length / 0.5 / f.config.dt))
    s = st.Z[0, Z_S]
    assert s > f.config.paths[0].length  # unwrapped: past one lap
    f.refresh(st)
    assert st.Z[0, Z_S] == s
