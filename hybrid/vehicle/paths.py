"""Planar paths of lines and circular arcs, parameterised by arc length (docs/model.md §4.1).

A path is a table of segments, one row each: (s0, L, x0, y0, alpha0, kappa, r0, rs) with s0 the
arc length where the segment starts, L its length, (x0, y0, alpha0) its start pose, kappa its
curvature (0 for a line; > 0 turns to starboard, i.e. alpha grows with s), and (r0, rs) the map
to the *abreast coordinate* s_ref = r0 + rs (s - s0): the arc length of the formation's reference
path.  Offsetting a path laterally keeps lines and arcs (radius R -/+ offset) and keeps r0, so
vehicles with equal s_ref are abreast whatever their lane (docs/model.md §4.1).

Closed paths (race-track) keep s unwrapped (laps accumulate) so progress is continuous; open
paths (lawn-mower) are extended beyond both ends by their tangent lines, which is what LOS does
there anyway.  The kernels below are scalar code used both by :class:`Path` and by the compiled
formation step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hybrid.numerics import jit, wrap_0_2pi

S0, SL, SX, SY, SA, SK, SR0, SRS = 0, 1, 2, 3, 4, 5, 6, 7
SEG_DIM = 8
# Rows of the packed path meta array: number of segments, total length, closed flag, ref length.
M_NSEG, M_LEN, M_CLOSED, M_REFLEN = 0, 1, 2, 3
BIG = 1.0e18


@jit
def seg_pose(seg: np.ndarray, k: int, sigma: float) -> tuple:
    """(x, y, alpha, kappa) at local arc length ``sigma`` of segment ``k``.

    Outside [0, L] the segment continues along its tangent line (kappa reported as 0).
    """
    x0 = seg[k, SX]
    y0 = seg[k, SY]
    a0 = seg[k, SA]
    kap = seg[k, SK]
    length = seg[k, SL]
    if kap == 0.0 or sigma < 0.0:
        return x0 + sigma * math.cos(a0), y0 + sigma * math.sin(a0), a0, kap if sigma >= 0 else 0.0
    rho = 1.0 / kap
    if sigma > length:  # tangent extension after the end of an arc
        ae = a0 + kap * length
        xe = x0 + rho * (math.sin(ae) - math.sin(a0))
        ye = y0 - rho * (math.cos(ae) - math.cos(a0))
        ds = sigma - length
        return xe + ds * math.cos(ae), ye + ds * math.sin(ae), ae, 0.0
    a = a0 + kap * sigma
    return x0 + rho * (math.sin(a) - math.sin(a0)), y0 - rho * (math.cos(a) - math.cos(a0)), a, kap


@jit
def find_segment(seg: np.ndarray, nseg: int, s_loc: float) -> int:
    """Index of the segment holding local arc length ``s_loc`` (binary search on s0)."""
    lo = 0
    hi = nseg - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if seg[mid, S0] <= s_loc:
            lo = mid
        else:
            hi = mid - 1
    return lo


@jit
def path_pose(seg: np.ndarray, meta: np.ndarray, s: float) -> tuple:
    """(x, y, alpha, kappa) at arc length ``s`` (unwrapped on closed paths, extended on open)."""
    nseg = int(meta[M_NSEG])
    total = meta[M_LEN]
    if meta[M_CLOSED] != 0.0:
        s = s - math.floor(s / total) * total
        if s >= total:
            s = 0.0
    elif s < 0.0:
        return seg_pose(seg, 0, s)
    elif s > total:
        k = nseg - 1
        return seg_pose(seg, k, s - seg[k, S0])
    k = find_segment(seg, nseg, s)
    return seg_pose(seg, k, s - seg[k, S0])


@jit
def _nearest_on_part(seg: np.ndarray, k: int, a: float, b: float, px: float,
                     py: float) -> tuple:
    """Nearest point to (px, py) on local arc lengths [a, b] of segment k: (sigma, dist^2).

    [a, b] lies entirely in one part: before the start (<= 0), on the segment, or after the
    end (>= L); the parts outside the segment are its tangent lines.
    """
    kap = seg[k, SK]
    length = seg[k, SL]
    if kap == 0.0 or b <= 0.0 or a >= length:
        base = 0.0 if (kap == 0.0 or b <= 0.0) else length
        x0, y0, a0, _ = seg_pose(seg, k, base)
        c = math.cos(a0)
        sn = math.sin(a0)
        sig = base + (px - x0) * c + (py - y0) * sn
        sig = min(max(sig, a), b)
        qx = x0 + (sig - base) * c - px
        qy = y0 + (sig - base) * sn - py
        return sig, qx * qx + qy * qy
    rho = 1.0 / kap
    a0 = seg[k, SA]
    cx = seg[k, SX] - rho * math.sin(a0)
    cy = seg[k, SY] + rho * math.cos(a0)
    theta0 = math.atan2(seg[k, SY] - cy, seg[k, SX] - cx)
    phi = math.atan2(py - cy, px - cx)
    sgn = 1.0 if kap > 0.0 else -1.0
    best_sig = a
    xa, ya, _, _ = seg_pose(seg, k, a)
    best_d = (xa - px) * (xa - px) + (ya - py) * (ya - py)
    xb, yb, _, _ = seg_pose(seg, k, b)
    db = (xb - px) * (xb - px) + (yb - py) * (yb - py)
    if db < best_d:
        best_sig = b
        best_d = db
    sig = wrap_0_2pi(sgn * (phi - theta0)) / abs(kap)
    if a < sig < b:
        xs, ys, _, _ = seg_pose(seg, k, sig)
        ds = (xs - px) * (xs - px) + (ys - py) * (ys - py)
        if ds < best_d:
            best_sig = sig
            best_d = ds
    return best_sig, best_d


@jit
def _nearest_on_segment(seg: np.ndarray, k: int, a: float, b: float, px: float,
                        py: float) -> tuple:
    """Nearest point on local [a, b] of segment k, split into before / on / after parts."""
    length = seg[k, SL]
    best_s = a
    best_d = BIG * BIG
    if a < 0.0:
        s, d2 = _nearest_on_part(seg, k, a, min(b, 0.0), px, py)
        best_s, best_d = s, d2
    lo = max(a, 0.0)
    hi = min(b, length)
    if hi >= lo:
        s, d2 = _nearest_on_part(seg, k, lo, hi, px, py)
        if d2 < best_d:
            best_s, best_d = s, d2
    if b > length:
        s, d2 = _nearest_on_part(seg, k, max(a, length), b, px, py)
        if d2 < best_d:
            best_s, best_d = s, d2
    return best_s, best_d


@jit
def _nearest_in_piece(seg: np.ndarray, nseg: int, a: float, b: float, px: float,
                      py: float) -> tuple:
    """Nearest point over path arc lengths [a, b] of one lap (may extend past the ends)."""
    best_s = a
    best_d = BIG * BIG
    for k in range(nseg):
        s0 = seg[k, S0]
        if k > 0 and b < s0:
            break
        if k < nseg - 1 and a > s0 + seg[k, SL]:
            continue
        lo = a - s0
        hi = b - s0
        if k > 0:
            lo = max(lo, 0.0)
        if k < nseg - 1:
            hi = min(hi, seg[k, SL])
        if hi < lo:
            continue
        sig, d2 = _nearest_on_segment(seg, k, lo, hi, px, py)
        if d2 < best_d:
            best_d = d2
            best_s = s0 + sig
    return best_s, best_d


@jit
def project_window(seg: np.ndarray, meta: np.ndarray, px: float, py: float, s_lo: float,
                   s_hi: float) -> tuple:
    """Closest point to (px, py) with arc length in [s_lo, s_hi]: returns (s, distance^2).

    Closed paths: the window is in unwrapped arc length and may span laps.  Open paths: the
    window may reach beyond the ends, onto the tangent extensions.
    """
    nseg = int(meta[M_NSEG])
    total = meta[M_LEN]
    if meta[M_CLOSED] == 0.0:
        return _nearest_in_piece(seg, nseg, s_lo, s_hi, px, py)
    best_s = s_lo
    best_d = BIG * BIG
    lap = math.floor(s_lo / total)
    # A bounded count of laps, not `while lap * total <= s_hi`: past 2**53 laps `lap += 1`
    # no longer changes lap, and that loop would never end (a start s of 1e20 m).
    for _ in range(int((s_hi - s_lo) / total) + 2):
        if lap * total > s_hi:
            break
        base = lap * total
        a = max(s_lo - base, 0.0)
        b = min(s_hi - base, total)
        if b >= a:
            s, d2 = _nearest_in_piece(seg, nseg, a, b, px, py)
            if d2 < best_d:
                best_d = d2
                best_s = base + s
        lap += 1.0
    return best_s, best_d


@jit
def project_global(seg: np.ndarray, meta: np.ndarray, px: float, py: float) -> tuple:
    """Closest point over the whole path: (s, distance^2); s in [0, L) on closed paths."""
    if meta[M_CLOSED] != 0.0:
        s, d2 = project_window(seg, meta, px, py, 0.0, meta[M_LEN])
        if s >= meta[M_LEN]:
            s -= meta[M_LEN]
        return s, d2
    return project_window(seg, meta, px, py, -BIG, BIG)


@jit
def abreast(seg: np.ndarray, meta: np.ndarray, s: float) -> float:
    """Abreast coordinate s_ref [m] (reference-path arc length) of own arc length ``s``."""
    nseg = int(meta[M_NSEG])
    if meta[M_CLOSED] != 0.0:
        total = meta[M_LEN]
        lap = math.floor(s / total)
        sl = s - lap * total
        k = find_segment(seg, nseg, sl)
        return lap * meta[M_REFLEN] + seg[k, SR0] + seg[k, SRS] * (sl - seg[k, S0])
    k = 0 if s < 0.0 else find_segment(seg, nseg, s)
    return seg[k, SR0] + seg[k, SRS] * (s - seg[k, S0])


@jit
def from_abreast(seg: np.ndarray, meta: np.ndarray, sr: float) -> float:
    """Inverse of :func:`abreast`: own arc length whose abreast coordinate is ``sr``."""
    nseg = int(meta[M_NSEG])
    lap = 0.0
    if meta[M_CLOSED] != 0.0:
        lap = math.floor(sr / meta[M_REFLEN])
        sr = sr - lap * meta[M_REFLEN]
    k = 0
    if sr >= 0.0:
        lo = 0
        hi = nseg - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if seg[mid, SR0] <= sr:
                lo = mid
            else:
                hi = mid - 1
        k = lo
    return lap * meta[M_LEN] + seg[k, S0] + (sr - seg[k, SR0]) / seg[k, SRS]


@dataclass(frozen=True, eq=False)
class Path:
    """A composite path of lines and arcs; see the module docstring for the segment table."""

    segments: np.ndarray
    closed: bool = False

    def __post_init__(self) -> None:
        seg = np.ascontiguousarray(self.segments, dtype=float)
        if seg.ndim != 2 or seg.shape[1] != SEG_DIM or seg.shape[0] == 0:
            raise ValueError("segments must be a non-empty (m, 8) array")
        if np.any(seg[:, SL] <= 0.0):
            raise ValueError("segment lengths must be positive")
        seg.setflags(write=False)
        object.__setattr__(self, "segments", seg)

    @property
    def length(self) -> float:
        """Total arc length [m] (of one lap when closed)."""
        return float(self.segments[-1, S0] + self.segments[-1, SL])

    @property
    def ref_length(self) -> float:
        """Length of the reference path in abreast coordinates [m]."""
        last = self.segments[-1]
        return float(last[SR0] + last[SRS] * last[SL])

    @property
    def meta(self) -> np.ndarray:
        """(nseg, length, closed, ref_length) as read by the kernels."""
        return np.array([len(self.segments), self.length, float(self.closed), self.ref_length])

    def pose(self, s: float) -> tuple[float, float, float, float]:
        """(x, y, tangent angle alpha, curvature kappa) at arc length ``s``."""
        return path_pose(self.segments, self.meta, float(s))

    def point(self, s: float) -> tuple[float, float]:
        x, y, _, _ = self.pose(s)
        return x, y

    def tangent(self, s: float) -> float:
        """Tangent angle alpha(s) [rad], unwrapped along arcs."""
        return self.pose(s)[2]

    def curvature(self, s: float) -> float:
        """Signed curvature d alpha / ds [1/m] (> 0 turning to starboard)."""
        return self.pose(s)[3]

    def project(self, x: float, y: float) -> float:
        """Arc length of the globally closest point."""
        return float(project_global(self.segments, self.meta, float(x), float(y))[0])

    def project_local(self, x: float, y: float, s_prev: float, back: float = 10.0,
                      ahead: float = 10.0) -> float:
        """Closest point within [s_prev - back, s_prev + ahead]: no jumps between lanes."""
        s_lo, s_hi = float(s_prev) - back, float(s_prev) + ahead
        if not self.closed:
            s_lo, s_hi = max(s_lo, -BIG), min(s_hi, BIG)
        return float(project_window(self.segments, self.meta, float(x), float(y), s_lo, s_hi)[0])

    def abreast(self, s: float) -> float:
        """Abreast coordinate [m]: equal values on offset lanes mean side by side."""
        return float(abreast(self.segments, self.meta, float(s)))

    def from_abreast(self, s_ref: float) -> float:
        return float(from_abreast(self.segments, self.meta, float(s_ref)))

    def sample(self, n: int = 200) -> np.ndarray:
        """(n, 2) points evenly spaced in arc length over [0, length]."""
        return np.array([self.point(s) for s in np.linspace(0.0, self.length, n)])

    def offset(self, d: float) -> Path:
        """Lateral offset by ``d`` metres (> 0 to starboard); arcs get signed radius 1/k - d."""
        seg = np.array(self.segments, copy=True)
        s0 = 0.0
        for row in seg:
            a0, kap, length = row[SA], row[SK], row[SL]
            shrink = 1.0 - kap * d
            if shrink <= 1e-9:
                raise ValueError(f"offset {d} m collapses an arc of radius {1.0 / abs(kap)} m")
            row[SX] += -d * math.sin(a0)
            row[SY] += d * math.cos(a0)
            row[SK] = kap / shrink
            row[SRS] = row[SRS] / shrink
            row[SL] = length * shrink
            row[S0] = s0
            s0 += row[SL]
        return Path(seg, self.closed)


def from_primitives(
    primitives: Sequence[tuple[str, float] | tuple[str, float, float]],
    start: tuple[float, float] = (0.0, 0.0),
    heading: float = 0.0,
    closed: bool = False,
) -> Path:
    """Chain ("line", length) and ("arc", radius, signed_angle) pieces, tangent-continuous.

    A positive arc angle turns to starboard (clockwise seen from above, alpha increasing).
    """
    rows: list[list[float]] = []
    x, y, a, s = float(start[0]), float(start[1]), float(heading), 0.0
    for prim in primitives:
        kind = prim[0]
        if kind == "line":
            length, kap = float(prim[1]), 0.0
        elif kind == "arc":
            radius, angle = float(prim[1]), float(prim[2])  # type: ignore[misc]
            if radius <= 0.0 or angle == 0.0:
                raise ValueError("arc needs radius > 0 and a non-zero angle")
            length, kap = radius * abs(angle), math.copysign(1.0 / radius, angle)
        else:
            raise ValueError(f"unknown primitive {kind!r}")
        rows.append([s, length, x, y, a, kap, s, 1.0])
        tmp = np.array([rows[-1]])
        x, y, a, _ = seg_pose(tmp, 0, length)
        s += length
    path = Path(np.array(rows), closed)
    if closed:
        x0, y0 = start
        if math.hypot(x - x0, y - y0) > 1e-6 * max(1.0, s):
            raise ValueError("closed path does not return to its start")
    return path


def line(start: tuple[float, float], heading: float, length: float) -> Path:
    """Straight line from ``start`` along ``heading`` [rad]."""
    return from_primitives([("line", length)], start, heading)


def arc(start: tuple[float, float], heading: float, radius: float, angle: float) -> Path:
    """Circular arc of ``radius`` turning by signed ``angle`` (> 0 starboard)."""
    return from_primitives([("arc", radius, angle)], start, heading)


def circle(start: tuple[float, float], heading: float, radius: float, turn: int = 1) -> Path:
    """Full closed circle through ``start`` (turn = +1 starboard, -1 port)."""
    return from_primitives([("arc", radius, turn * 2.0 * math.pi)], start, heading, closed=True)


def race_track(straight: float = 30.0, radius: float = 12.0, start: tuple[float, float] = (0, 0),
               heading: float = 0.0, turn: int = 1) -> Path:
    """Closed race-track: straight, half circle, straight, half circle (IST trial: 30 m, 12 m)."""
    half = turn * math.pi
    prims = [("line", straight), ("arc", radius, half), ("line", straight), ("arc", radius, half)]
    return from_primitives(prims, start, heading, closed=True)  # type: ignore[arg-type]


def lawn_mower(leg: float, spacing: float, n_legs: int, start: tuple[float, float] = (0, 0),
               heading: float = 0.0, first_turn: int = 1) -> Path:
    """Open lawn-mower survey: ``n_legs`` parallel legs joined by half circles of spacing/2."""
    if n_legs < 1:
        raise ValueError("need at least one leg")
    prims: list[tuple[str, float] | tuple[str, float, float]] = [("line", leg)]
    turn = first_turn
    for _ in range(n_legs - 1):
        prims.append(("arc", 0.5 * spacing, turn * math.pi))
        prims.append(("line", leg))
        turn = -turn
    return from_primitives(prims, start, heading)


def formation_paths(base: Path, offsets: Sequence[float]) -> list[Path]:
    """One lane per vehicle: ``base`` offset laterally by each entry (> 0 starboard)."""
    return [base if d == 0.0 else base.offset(d) for d in offsets]


def pack_paths(paths: Sequence[Path]) -> tuple[np.ndarray, np.ndarray]:
    """Stack paths for the kernels: segments (n, m_max, 8) zero-padded and meta (n, 4)."""
    m_max = max(len(p.segments) for p in paths)
    seg = np.zeros((len(paths), m_max, SEG_DIM))
    meta = np.zeros((len(paths), 4))
    for i, p in enumerate(paths):
        seg[i, : len(p.segments)] = p.segments
        meta[i] = p.meta
    return seg, meta
