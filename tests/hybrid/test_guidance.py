"""LOS / ILOS: sign conventions and the seed's path-following claims (docs/model.md §4.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.team.formation import Z_S, Z_YE, Formation, FormationConfig
from hybrid.vehicle import paths as P
from hybrid.vehicle.guidance import (
    GUIDANCE_ILOS,
    GUIDANCE_LOS,
    GuidanceParams,
    cross_track_error,
    guidance,
    ilos_rate,
    los_heading,
)


def run(path: P.Path, mode: str, duration: float, X0: np.ndarray | None = None,
        current: tuple[float, float] = (0.0, 0.0), sigma: float = 0.5,
        bryson: tuple[float, float, float] | None = None) -> dict:
    kw = {} if bryson is None else {"bryson": bryson}
    cfg = FormationConfig(paths=(path,), guidance=GuidanceParams(mode=mode, sigma=sigma),
                          current=current, **kw)
    f = Formation.build(cfg)
    return f.record(f.initial_state(X0=X0), duration, every=10)


@settings(deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.1, 20.0))
def test_cross_track_positive_to_starboard_and_los_turns_back(alpha: float, d: float) -> None:
    # A point d metres to starboard of the path direction alpha.
    x, y = -d * math.sin(alpha), d * math.cos(alpha)
    ye = cross_track_error(x, y, 0.0, 0.0, alpha)
    assert ye == pytest.approx(d)
    psi = los_heading(alpha, ye, 5.0)
    assert -math.pi / 2 < psi - alpha < 0.0  # turn to port, toward the path
    assert guidance(GUIDANCE_LOS, alpha, ye, 3.0, 5.0, 0.5, 0.01) == (psi, 3.0)
    psi_i, y_int = guidance(GUIDANCE_ILOS, alpha, ye, 0.0, 5.0, 0.5, 0.01)
    assert psi_i == pytest.approx(psi) and y_int == pytest.approx(0.01 * ilos_rate(ye, 0, 5, 0.5))


def test_los_converges_to_a_straight_line_without_overshoot() -> None:
    X0 = np.array([[0.0, 10.0, 0.0, 0.5, 0.0, 0.0]])
    rec = run(P.line((0, 0), 0.0, 1000.0), "los", 150.0, X0)
    ye = rec["Z"][:, 0, Z_YE]
    assert abs(ye[-1]) < 1e-3
    assert ye.min() > -0.05


def test_ilos_converges_to_a_line_more_slowly_than_los() -> None:
    X0 = np.array([[0.0, 10.0, 0.0, 0.5, 0.0, 0.0]])
    line = P.line((0, 0), 0.0, 1000.0)
    times = []
    for mode in ("los", "ilos"):
        rec = run(line, mode, 150.0, X0)
        ye = rec["Z"][:, 0, Z_YE]
        times.append(rec["t"][np.flatnonzero(np.abs(ye) > 0.1)[-1]])
        assert abs(ye[-1]) < 0.05
    assert times[1] > times[0] * 1.3


def steady_circle_error(mode: str, turn: int, bryson=None) -> tuple[float, float]:
    rec = run(P.circle((0, 0), 0.0, 20.0, turn), mode, 400.0, bryson=bryson)
    tail = rec["Z"][-1000:, 0, Z_YE]
    return float(tail.mean()), float(tail.std())


@pytest.mark.parametrize("turn", [1, -1])
def test_los_keeps_a_constant_error_outside_a_circle_which_ilos_removes(turn: int) -> None:
    """R = 20 m, 0.5 m/s, farol: LOS settles outside the circle (0.17 m with the default yaw
    gains); ILOS drives the steady error to ~0."""
    mean, std = steady_circle_error("los", turn)
    assert std < 1e-3
    assert -turn * mean > 0.1  # outside: to port of a starboard turn and vice versa
    assert abs(mean) < 0.35
    mean_i, std_i = steady_circle_error("ilos", turn)
    assert abs(mean_i) < 5e-3 and std_i < 1e-3


def test_los_circle_error_with_unit_bryson_maxima_matches_the_seed() -> None:
    """With v_max = r_max = psi_max = 1 the slower yaw loop gives the seed's ~0.27 m."""
    mean, _ = steady_circle_error("los", 1, bryson=(1.0, 1.0, 1.0))
    assert -mean == pytest.approx(0.27, abs=0.02)


def test_cross_current_los_error_constant_ilos_removes_it() -> None:
    """0.1 m/s current across a line: LOS crabs at a constant offset ~ delta * tan(asin(.2))."""
    line = P.line((0, 0), 0.0, 1000.0)
    rec = run(line, "los", 300.0, current=(0.0, 0.1))
    tail = rec["Z"][-200:, 0, Z_YE]
    assert tail.mean() == pytest.approx(5.0 * math.tan(math.asin(0.1 / 0.5)), rel=0.05)
    assert tail.std() < 1e-3
    rec = run(line, "ilos", 300.0, current=(0.0, 0.1))
    assert abs(rec["Z"][-200:, 0, Z_YE].mean()) < 1e-2


def test_ilos_oscillates_after_arc_to_line_switch_los_does_not() -> None:
    rt = P.race_track(60.0, 20.0)
    changes = {}
    for mode in ("los", "ilos"):
        rec = run(rt, mode, 3 * rt.length / 0.5)
        s = rec["Z"][:, 0, Z_S] % rt.length
        ye = rec["Z"][:, 0, Z_YE]
        sel = (rec["t"] > 2 * rt.length / 0.5) & (s > 60 + 20 * math.pi) & (s < 120 + 20 * math.pi)
        y = ye[sel][np.abs(ye[sel]) > 1e-3]
        changes[mode] = int(np.count_nonzero(np.diff(np.sign(y))))
    assert changes["los"] == 0
    assert changes["ilos"] >= 2


def test_guidance_params_validate() -> None:
    with pytest.raises(ValueError):
        GuidanceParams(mode="pure-pursuit")
    with pytest.raises(ValueError):
        GuidanceParams(delta=0.0)
