"""Paths: geometry, closest-point projection (vs dense sampling), offsets and abreast coordinate."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.numerics import wrap_angle
from hybrid.vehicle import paths as P


@st.composite
def composite_paths(draw) -> P.Path:
    n = draw(st.integers(1, 6))
    prims = []
    for _ in range(n):
        if draw(st.booleans()):
            prims.append(("line", draw(st.floats(0.5, 40.0))))
        else:
            radius = draw(st.floats(2.0, 30.0))
            angle = draw(st.floats(0.1, 1.9 * math.pi)) * draw(st.sampled_from([-1.0, 1.0]))
            prims.append(("arc", radius, angle))
    start = (draw(st.floats(-50, 50)), draw(st.floats(-50, 50)))
    return P.from_primitives(prims, start, draw(st.floats(-math.pi, math.pi)))


def dense_nearest(path: P.Path, x: float, y: float, s_lo: float, s_hi: float,
                  n: int = 20001) -> tuple[float, float]:
    s = np.linspace(s_lo, s_hi, n)
    pts = np.array([path.point(v) for v in s])
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    k = int(np.argmin(d))
    return float(s[k]), float(d[k])


@settings(max_examples=40, deadline=None)
@given(composite_paths(), st.floats(-80, 80), st.floats(-80, 80))
def test_global_projection_is_the_nearest_point(path: P.Path, dx: float, dy: float) -> None:
    x0, y0 = path.point(0.0)
    x, y = x0 + dx, y0 + dy
    s = path.project(x, y)
    px, py = path.point(s)
    d = math.hypot(px - x, py - y)
    # Dense sampling over the path and both tangent extensions, far enough to hold the nearest
    # point (the query is within 114 m of the start, so within L + 114 m of the end).
    ext = path.length + 230.0
    _, d_dense = dense_nearest(path, x, y, -ext, path.length + ext, 40001)
    step = (path.length + 2 * ext) / 40000
    assert d <= d_dense + 1e-9
    assert d >= d_dense - step  # sampling resolution bound


@settings(max_examples=40, deadline=None)
@given(composite_paths(), st.floats(0.0, 1.0), st.floats(-15, 15), st.floats(-15, 15))
def test_local_projection_is_nearest_within_window(path: P.Path, frac: float, dx: float,
                                                   dy: float) -> None:
    s_prev = frac * path.length
    x0, y0 = path.point(s_prev)
    x, y = x0 + dx, y0 + dy
    s = path.project_local(x, y, s_prev, back=5.0, ahead=10.0)
    assert s_prev - 5.0 - 1e-9 <= s <= s_prev + 10.0 + 1e-9
    px, py = path.point(s)
    _, d_dense = dense_nearest(path, x, y, s_prev - 5.0, s_prev + 10.0, 3001)
    assert math.hypot(px - x, py - y) <= d_dense + 1e-9


@settings(max_examples=30, deadline=None)
@given(composite_paths(), st.floats(0.0, 1.0))
def test_tangent_and_curvature_match_finite_differences(path: P.Path, frac: float) -> None:
    s = frac * path.length
    h = 1e-5
    (x1, y1), (x2, y2) = path.point(s - h), path.point(s + h)
    assert wrap_angle(math.atan2(y2 - y1, x2 - x1) - path.tangent(s)) == pytest.approx(0, abs=1e-5)
    # Curvature from the tangent angle away from segment joints.
    seg = path.segments
    joints = np.concatenate([seg[:, P.S0], [path.length]])
    if np.min(np.abs(joints - s)) > 1e-3:
        dk = (path.tangent(s + h) - path.tangent(s - h)) / (2 * h)
        assert dk == pytest.approx(path.curvature(s), abs=1e-6)


def test_paths_are_continuous_and_closed_paths_close() -> None:
    rt = P.race_track(30.0, 12.0)
    assert rt.length == pytest.approx(60.0 + 24.0 * math.pi)
    s = np.linspace(-10, 2.5 * rt.length, 5001)
    pts = np.array([rt.point(v) for v in s])
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    assert np.max(gaps) <= (s[1] - s[0]) * (1 + 1e-9)
    np.testing.assert_allclose(rt.point(rt.length), rt.point(0.0), atol=1e-9)
    with pytest.raises(ValueError):
        P.from_primitives([("line", 10.0), ("arc", 5.0, math.pi)], closed=True)


def test_lawn_mower_geometry() -> None:
    lm = P.lawn_mower(50.0, 20.0, 3)
    assert lm.length == pytest.approx(150.0 + 20.0 * math.pi)
    np.testing.assert_allclose(lm.point(lm.length), (50.0, 40.0), atol=1e-9)
    assert lm.tangent(lm.length) == pytest.approx(0.0, abs=1e-12)
    # Tangent extension past the end of an open path.
    np.testing.assert_allclose(lm.point(lm.length + 5.0), (55.0, 40.0), atol=1e-9)
    assert lm.project(60.0, 41.0) == pytest.approx(lm.length + 10.0)


def test_local_search_does_not_jump_between_lawn_mower_legs() -> None:
    """Legs 20 m apart: a point 11 m off leg 1 is nearer leg 2, but local search stays on leg 1."""
    lm = P.lawn_mower(50.0, 20.0, 3)
    x, y = 25.0, 11.0
    s_glob = lm.project(x, y)
    s_loc = lm.project_local(x, y, 25.0, back=5.0, ahead=10.0)
    assert s_glob > 50.0  # the global nearest is on the second leg
    assert s_loc == pytest.approx(25.0)


def test_closed_path_parameter_is_unwrapped_across_laps() -> None:
    rt = P.race_track(30.0, 12.0)
    s = rt.length - 0.5
    x, y = rt.point(s + 1.0)
    s_next = rt.project_local(x, y, s, back=2.0, ahead=4.0)
    assert s_next == pytest.approx(rt.length + 0.5)
    assert rt.abreast(s_next) == pytest.approx(rt.length + 0.5)


@settings(max_examples=40, deadline=None)
@given(st.floats(-8.0, 8.0), st.floats(0.0, 1.0), st.sampled_from([1, -1]))
def test_offset_lane_is_parallel_and_abreast(d: float, frac: float, turn: int) -> None:
    base = P.race_track(30.0, 12.0, turn=turn)
    lane = base.offset(d)
    s_ref = frac * base.length
    s_lane = lane.from_abreast(s_ref)
    assert lane.abreast(s_lane) == pytest.approx(s_ref, abs=1e-9)
    bx, by = base.point(s_ref)
    a = base.tangent(s_ref)
    lx, ly = lane.point(s_lane)
    # Abreast: the lane point is the base point moved d along the starboard normal.
    np.testing.assert_allclose((lx, ly), (bx - d * math.sin(a), by + d * math.cos(a)), atol=1e-9)
    assert wrap_angle(lane.tangent(s_lane) - a) == pytest.approx(0.0, abs=1e-9)
    # Arcs have radius R - d (turning to starboard) and the lane length follows.
    assert lane.length == pytest.approx(60.0 + 2 * math.pi * (12.0 - turn * d))
    assert lane.ref_length == pytest.approx(base.length)


def test_offset_that_collapses_an_arc_is_rejected() -> None:
    with pytest.raises(ValueError):
        P.race_track(30.0, 12.0).offset(12.0)


def test_pack_paths_pads_segments() -> None:
    a, b = P.line((0, 0), 0.0, 10.0), P.race_track()
    seg, meta = P.pack_paths([a, b])
    assert seg.shape == (2, 4, P.SEG_DIM)
    assert meta[0, P.M_NSEG] == 1 and meta[1, P.M_CLOSED] == 1.0


def test_projection_far_out_on_a_closed_path_finishes() -> None:
    """Regression: at s = 1e20 `lap += 1` no longer changed lap and the lap loop of
    project_window spun forever (`hybrid simulate` hung, deaf to Ctrl-C). In a subprocess, so
    that a regression fails on its timeout instead of hanging the suite."""
    code = ("from hybrid.vehicle import paths as P\n"
            "rt = P.race_track(30.0, 12.0)\n"
            "for s in (5e18, 1e19, 1e20):\n"
            "    print(rt.project_local(0.0, 0.0, s, back=5.0, ahead=5.0))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert len(out.stdout.split()) == 3
