"""Line-of-sight (LOS) and integral LOS (ILOS) path-following guidance (docs/model.md §4.2).

Conventions: alpha is the path tangent angle at the closest point (x_p, y_p), and the cross-track
error is positive when the vehicle is to starboard of the path direction:

    y_e = -(x - x_p) sin(alpha) + (y - y_p) cos(alpha)

LOS (seed eq. 17-18, sign fixed):  psi_ref = alpha - atan(y_e / Delta).
ILOS (seed eq. 19-20, Fossen's MSS ILOSpsi.m after Borhaug, Pavlov and Pettersen 2008):

    psi_ref = alpha - atan((y_e + sigma y_int) / Delta)
    y_int'  = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)

The integral state is advanced with forward Euler at the control rate (it is a discrete-time
guidance filter, like Fossen's and DSOR's implementations; RK4 is reserved for the plant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hybrid.numerics import jit

GUIDANCE_LOS = 0
GUIDANCE_ILOS = 1
_MODES = {"los": GUIDANCE_LOS, "ilos": GUIDANCE_ILOS}


@dataclass(frozen=True)
class GuidanceParams:
    """Look-ahead ``delta`` [m], integral gain ``sigma`` [-] and the projection window [m].

    ``window_back`` / ``window_ahead`` bound the local closest-point search around the previous
    path parameter, so that a vehicle never jumps to another leg of a lawn-mower or race-track.
    """

    mode: str = "ilos"
    delta: float = 5.0
    sigma: float = 0.5
    window_back: float = 5.0
    window_ahead: float = 10.0

    def __post_init__(self) -> None:
        if self.mode not in _MODES:
            raise ValueError(f"guidance mode must be one of {sorted(_MODES)}")
        if self.delta <= 0.0:
            raise ValueError("look-ahead distance delta must be positive")
        if self.sigma < 0.0:
            raise ValueError("ILOS gain sigma must be non-negative")
        if self.window_back < 0.0 or self.window_ahead <= 0.0:
            raise ValueError("projection window must be non-negative and look ahead")

    @property
    def mode_code(self) -> int:
        """Integer code of the mode, as read by the compiled formation step."""
        return _MODES[self.mode]


@jit
def cross_track_error(x: float, y: float, xp: float, yp: float, alpha: float) -> float:
    """Signed cross-track error [m], positive to starboard of the path direction."""
    return -(x - xp) * math.sin(alpha) + (y - yp) * math.cos(alpha)


@jit
def along_track_error(x: float, y: float, xp: float, yp: float, alpha: float) -> float:
    """Along-track offset [m] of the vehicle from (xp, yp) (zero at an exact projection)."""
    return (x - xp) * math.cos(alpha) + (y - yp) * math.sin(alpha)


@jit
def los_heading(alpha: float, y_e: float, delta: float) -> float:
    """LOS heading reference psi_ref = alpha - atan(y_e / delta) [rad]."""
    return alpha - math.atan(y_e / delta)


@jit
def ilos_heading(alpha: float, y_e: float, y_int: float, delta: float, sigma: float) -> float:
    """ILOS heading reference psi_ref = alpha - atan((y_e + sigma y_int) / delta) [rad]."""
    return alpha - math.atan((y_e + sigma * y_int) / delta)


@jit
def ilos_rate(y_e: float, y_int: float, delta: float, sigma: float) -> float:
    """Integral-state derivative delta y_e / (delta^2 + (y_e + sigma y_int)^2) [m/s-ish]."""
    e = y_e + sigma * y_int
    return delta * y_e / (delta * delta + e * e)


@jit
def guidance(mode: int, alpha: float, y_e: float, y_int: float, delta: float, sigma: float,
             dt: float) -> tuple:
    """One guidance update: returns (psi_ref, next y_int) for LOS (y_int untouched) or ILOS."""
    if mode == GUIDANCE_LOS:
        return los_heading(alpha, y_e, delta), y_int
    psi_ref = ilos_heading(alpha, y_e, y_int, delta, sigma)
    return psi_ref, y_int + dt * ilos_rate(y_e, y_int, delta, sigma)

