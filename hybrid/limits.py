"""Limits of a scenario's numbers that are not a type's range: a run is a whole number of
fixed steps, its samples fit in memory, and lanes and speeds are physically sensible (the
speeds within the vehicles' top speed, docs/domain.md's presets: about 1.6 m/s)."""

from __future__ import annotations

import math

from hybrid.presets import VehicleParams

MAX_OFFSET = 1e6  # |offset| [m]: a lane 1000 km from the path is a typo, not a formation
MAX_CURRENT = 20.0  # |current| [m/s]: twice the fastest tidal races (about 10 m/s)
MAX_SAMPLES = 10_000_000  # recorded sample times: the arrays are allocated before the run


def too_short(duration: float, step: float) -> str:
    """Why ``duration`` is no run at the fixed ``step`` ("" when it is one): a run shorter
    than one step would simulate 0 s and look like a success."""
    if duration >= step * (1.0 - 1e-9):
        return ""
    return (f"expected a duration of at least one step ({step:g} s), got {duration:g} s")


def not_whole_steps(duration: float, step: float) -> tuple[str, str] | tuple[()]:
    """Why ``duration`` is not a whole number of fixed steps, and the two durations near it
    that are (empty when it is one): the simulation would round it to whole steps."""
    n = duration / step
    if abs(n - round(n)) <= 1e-6 + 1e-12 * n:  # float noise: 0.3 / 0.1 is 2.9999999999999996
        return ()
    lo, hi = math.floor(n) * step, math.ceil(n) * step
    return (f"expected a duration that is a multiple of the step {step:g} s, got "
            f"{duration:.12g} s ({n:.12g} steps)",
            f"the run is a whole number of steps: give {lo:.12g} s or {hi:.12g} s")


def too_many_samples(duration: float, sample_every: float) -> str:
    """Why `duration` at `sample_every` cannot be recorded ("" when it can)."""
    samples = duration / sample_every + 1
    if samples <= MAX_SAMPLES:
        return ""
    return (f"{duration:g} s sampled every {sample_every:g} s is {samples:,.0f} samples, more "
            f"than {MAX_SAMPLES:,}: raise output.sample_every or shorten the run")


TOP_SPEED = "the top speed is the steady speed with both thrusters at full force (f_max)"


def top_speed(params: VehicleParams) -> float:
    """The vehicle's top speed, inf where its parameters do not bound it (no drag, or
    parameters that are reported as errors on their own)."""
    try:
        top = params.top_speed
    except (ArithmeticError, ValueError):
        return math.inf
    return top if top > 0.0 and math.isfinite(top) else math.inf
