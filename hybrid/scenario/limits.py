"""Limits of a scenario's numbers that are not a type's range: a run is a whole number of
fixed steps, its samples fit in memory, lanes, paths and speeds are physically sensible (the
speeds within the vehicles' top speed, the presets of docs/model.md §2: about 1.6 m/s), the gains
finite and bounded, and every vehicle's yaw LQR, designed at u_f as the run designs it, stable.
The checks that need several keys report on a :class:`Fields`, located at the key to change."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

from hybrid.scenario.fields import Fields
from hybrid.vehicle.control import DEFAULT_V_MAX, default_maxima, design_yaw_lqr
from hybrid.vehicle.presets import VehicleParams
from textio.yamlload import Node

MAX_OFFSET = 1e6  # |offset| [m]: a lane 1000 km from the path is a typo, not a formation
MAX_CURRENT = 20.0  # |current| [m/s]: twice the fastest tidal races (about 10 m/s)
MIN_STEP = 1e-6  # [s]: a duration over the step stays finite (1e300 s is 1e306 steps)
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


# Paths. Positions and arc lengths are float64 metres, and a vehicle moves 5 mm a step (0.5 m/s
# at the 0.01 s step) and is steered on millimetre errors: at 1e9 m the float spacing is
# 1.2e-7 m (2^-23), 40,000 times finer than a step's motion, and a run with its path 1e9 m out
# gives the same metrics as at the origin; from about 1e11 m they drift (spacing 1.5e-5 m), at
# 1e15 m (0.125 m) the vehicles' motion is lost: path.start [1e300, 0] gave "rms 0.000 m". The
# same bound holds for a path's length (its arc lengths) and matches MAX_START_S.
MAX_PATH_START = 1e9  # |path.start[i]| [m]
MAX_PATH_LENGTH = 1e9  # one lap or the whole open path [m]
MAX_HEADING_DEG = 360.0  # |path.heading_deg|: one turn either way (1e300 lost the closure)
MAX_LEGS = 10_000  # lawn-mower legs: 1e8 legs took minutes to build, then gigabytes per lane

# Gains of the coordination law, the yaw LQR's Bryson maxima and the guidance (docs/model.md
# §3-5): (lo, hi, unit, why). Finite is checked by Fields.number; positive where lo > 0.
GAINS: dict[str, tuple[float, float, str, str]] = {
    "coordination.K_u": (0.0, 100.0, "1/s", "at 100 1/s one centimetre of along-path error "
                         "asks for 1 m/s, most of the vehicles' speed range (top speed about "
                         "1.6 m/s): a larger gain only switches the speed reference between "
                         "u_min and u_max, and at 1e300 the correction overflows"),
    "coordination.K_sn": (1e-3, 1e9, "m", "K_sn is the length that one unit of the "
                          "normalised parameter S stands for (the seed's 110 m, about a lap): "
                          "from a millimetre to the longest path"),
    "control.v_max": (1e-6, 1e6, "m/s", "a Bryson maximum of the yaw LQR (weight 1/v_max^2): "
                      "the default is 1 m/s; beyond 1e+-6 of it no weight is meant"),
    "control.r_max": (1e-6, 1e6, "rad/s", "a Bryson maximum of the yaw LQR (weight "
                      "1/r_max^2): the default is 0.4 rad/s; beyond 1e+-6 of it no weight is "
                      "meant"),
    "control.psi_max": (1e-6, math.pi, "rad", "a Bryson maximum of the yaw LQR (weight "
                        "1/psi_max^2): the heading error is wrapped to (-pi, pi], so no larger "
                        "error can occur"),
    "guidance.delta": (1e-3, 1e9, "m", "the LOS look-ahead distance (the seed's 5 m, a few "
                       "vehicle lengths): below a millimetre the heading reference is bang-bang "
                       "(at 1e-300 m ILOS divided 0 by 0), beyond the longest path it steers "
                       "nowhere"),
    "guidance.sigma": (0.0, 1e3, "m/s", "the ILOS integral gain, a speed (sigma y_int is "
                       "metres): at 1000 times the vehicles' top speed the integral already "
                       "saturates the heading reference at +-90 degrees"),
}


def gain(f: Fields, node: Node | None, path: str, default: float) -> float:
    """A gain of :data:`GAINS` (the default when absent or reported)."""
    lo, hi, unit, why = GAINS[path]
    v = f.number(node, path, default, lo=0.0 if lo == 0.0 else None, positive=lo > 0.0)
    if not lo <= v <= hi:
        f.err(node, path, f"{path.split('.')[-1]} {v:g} {unit} is out of range "
              f"[{lo:g}, {hi:g}] {unit}", why)
        return default
    return v


def surge_gain(f: Fields, node: Node | None, default: float, step: float) -> float:
    """control.surge_gain k > 0 with k step < 2: the surge force is held over a step, so the
    speed error is multiplied by about (1 - k step) a step, and from 2 on it grows."""
    k = f.number(node, "control.surge_gain", default, positive=True)
    if k * step >= 2.0:
        f.err(node, "control.surge_gain", f"surge_gain {k:g} 1/s is too high for the step "
              f"{step:g} s: expected less than 2 / step = {2.0 / step:g} 1/s",
              "the surge force is held over a step: at surge_gain * step >= 2 the speed error "
              "grows from step to step and only the thrusters' saturation bounds it (the "
              "thrust switches between -f_max and +f_max)")
        return default
    return k


def path_start(f: Fields, node: Node | None, start: tuple[float, float]) -> tuple[float, float]:
    """path.start within +-MAX_PATH_START on both axes (see the comment there)."""
    ok = True
    for i, c in enumerate(start):
        if abs(c) > MAX_PATH_START:
            assert node is not None and node.is_seq
            f.err(node.value[i], f"path.start[{i}]", f"path start {c:g} m is out of range "
                  f"[{-MAX_PATH_START:g}, {MAX_PATH_START:g}]", "farther out float positions "
                  "are too coarse for the vehicles' motion (spacing 1.2e-7 m at 1e9 m)")
            ok = False
    return start if ok else (0.0, 0.0)


def path_too_long(length: float) -> tuple[str, str] | tuple[()]:
    """Why a path of ``length`` is refused (empty when it is not)."""
    if length <= MAX_PATH_LENGTH:
        return ()
    return (f"the path is {length:g} m long (a lap or end to end), more than "
            f"{MAX_PATH_LENGTH:g} m", "farther along, float arc lengths are too coarse for the "
            "vehicles' motion (a start 3 m behind 0 on a 2e300 m lap is 0)")


def legs(f: Fields, node: Node | None) -> int:
    """lawn_mower legs, 1 to MAX_LEGS."""
    n = f.integer(node, "path.legs", 4, lo=1)
    if n > MAX_LEGS:
        f.err(node, "path.legs", f"expected at most {MAX_LEGS:,} legs, got {n:,}",
              "every leg is two segments of every lane, built before the run")
        return 4
    return n


# The masses of the model with added mass (docs/model.md §2): (total, rigid, added, what).
MASSES = (("m_u", "m", "X_udot", "surge mass", "kg"), ("m_v", "m", "Y_vdot", "sway mass", "kg"),
          ("m_r", "I_z", "N_rdot", "yaw inertia", "kg m^2"))


def vehicle_params(f: Fields, pn: Node, p: str, params: VehicleParams) -> bool:
    """Check custom vehicle params (``pn``, at YAML path ``p``): m, I_z, arm and f_max
    positive, then m_u, m_v and m_r (the model divides by them). True when all are fine."""
    ok = True
    for key in ("m", "I_z", "arm", "f_max"):
        if getattr(params, key) <= 0.0:
            f.err(pn.get(key) or pn, f"{p}.params.{key}", f"{key} must be positive")
            ok = False
    for key in ("thruster_pole", "thruster_delay", "thruster_dead_zone"):
        if not getattr(params, key) >= 0.0:
            f.err(pn.get(key) or pn, f"{p}.params.{key}", f"{key} must be 0 or positive",
                  "all three 0: ideal thrusters")
            ok = False
    for total, rigid, added, what, unit in MASSES if ok else ():
        if not getattr(params, total) > 0.0:
            key = added if pn.get(added) is not None or pn.get(rigid) is None else rigid
            f.err(pn.get(key) or pn, f"{p}.params.{key}", f"{total} = {rigid} - {added} = "
                  f"{getattr(params, total):g} {unit} must be positive",
                  f"it is the {what} with added mass (SNAME added-mass derivatives are "
                  f"negative: {added} < {rigid})")
            ok = False
    return ok


@functools.lru_cache(maxsize=4096)
def yaw_failure(params: VehicleParams, u0: float, bryson: tuple[float, float, float],
                sway_feedback: bool) -> str:
    """Why the yaw LQR of ``params`` designed at surge ``u0`` fails ("" when it does not)."""
    try:
        design_yaw_lqr(params, u0, *bryson, sway_feedback=sway_feedback)
    except ValueError as exc:  # YawDesignError: never scipy's own
        return str(exc)
    return ""


def _down(x: float) -> float:
    """``x`` rounded down to 3 significant digits."""
    d = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.floor(x / d) * d


@dataclass(frozen=True, eq=False)
class YawCase:
    """One vehicle whose yaw LQR is designed at u_f with the scenario's control."""

    params: VehicleParams
    preset: VehicleParams
    path: str  # "vehicles[k]"
    item: Node  # the vehicle's YAML
    pn: Node | None  # its params mapping

    @property
    def given(self) -> tuple[str, ...]:
        fields = {x.name for x in dataclasses.fields(VehicleParams)} - {"name", "source"}
        return tuple(k for k in self.pn.value if k in fields) if self.pn else ()

    @property
    def who(self) -> str:
        return f"{self.path} ({self.params.name})"


def yaw_lqr_errors(case: YawCase, u_f: float, bryson: tuple[float, float, float],
                   given_bryson: tuple[str, ...], sway: bool) -> list[tuple[str, str, str]]:
    """(key, message, hint) of the yaw LQR failure of one vehicle, [] when it designs; key
    says where: "u_f", "params.KEY", "params", "control.KEY" or "" (the vehicle)."""
    p, why = case.params, yaw_failure(case.params, u_f, bryson, sway)
    if not why:
        return []
    default_b = (DEFAULT_V_MAX, None, None)  # r_max, psi_max: the vehicle's defaults
    lo, hi = u_f / 64.0, u_f
    if not yaw_failure(p, lo, bryson, sway):  # stable at lower speeds: u_f is too fast
        for _ in range(16):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if yaw_failure(p, mid, bryson, sway) else (mid, hi)
        alt = ["control.sway_feedback: true"] if not sway and not yaw_failure(
            p, u_f, bryson, True) else []
        if given_bryson and not yaw_failure(p, u_f, default_b, sway):
            alt.append(f"the default {', '.join(given_bryson)}")
        return [("u_f", f"u_f {u_f:g} m/s is too fast for the yaw LQR of {case.who}, designed "
                 f"at u_f: {why}", f"expected u_f at most {_down(lo):.3g} m/s for this vehicle"
                 + "".join(f", or {a}" for a in alt))]
    lead = f"the yaw LQR of {case.who} has no stable design at u_f {u_f:g} m/s: {why}"
    fixes = [k for k in case.given if not yaw_failure(
        dataclasses.replace(p, **{k: getattr(case.preset, k)}), u_f, bryson, sway)]
    if fixes:
        return [(f"params.{k}", f"with {k} {getattr(p, k):g} {lead}", f"expected a {k} for "
                 "which the sway-yaw model linearised at u_f can be stabilised (preset "
                 f"{case.preset.name} has {getattr(case.preset, k):g})") for k in fixes]
    if case.given and not yaw_failure(case.preset, u_f, bryson, sway):
        return [("params", f"with these params {lead}", "expected parameters for which the "
                 f"sway-yaw model linearised at u_f can be stabilised (preset "
                 f"{case.preset.name}'s are)")]
    fixes = [k for i, k in enumerate(("v_max", "r_max", "psi_max")) if k in given_bryson
             and not yaw_failure(p, u_f, bryson[:i] + default_b[i:i + 1] + bryson[i + 1:],
                                 sway)]
    names = ("v_max", "r_max", "psi_max")
    own = (DEFAULT_V_MAX, *default_maxima(p))  # this vehicle's defaults (thrusters: §3.1)
    off = tuple(k for i, k in enumerate(names) if k in given_bryson and bryson[i] != own[i])
    if not fixes and off:  # no single maximum fixes it: the given non-defaults at once?
        if not yaw_failure(p, u_f, tuple(default_b[i] if k in off else bryson[i]
                                         for i, k in enumerate(names)), sway):
            given = ", ".join(f"{k} {bryson[names.index(k)]:g}" for k in off)
            dflt = ", ".join(f"{own[names.index(k)]:g}" for k in off)
            return [(f"control.{off[0]}", f"with {given} {lead}", "expected Bryson maxima for "
                     f"which the design is stable (this vehicle's default {', '.join(off)} "
                     f"are {dflt})")]
    return [(f"control.{k}", f"with {k} {bryson[names.index(k)]:g} "
             f"{lead}", f"expected Bryson maxima for which the design is stable (the default "
             f"{k} is)") for k in fixes] or [("", lead, "")]


def yaw_designs(f: Fields, cases: list[YawCase], coord: Node | None, ctl: Node | None,
                u_f: float, bryson: tuple[float, float, float], sway: bool) -> None:
    """Each vehicle's yaw LQR, designed at u_f as the run designs it, must be stable: report
    where it is not, at the key to change (u_f and control keys once)."""
    given_b = tuple(k for k in ("v_max", "r_max", "psi_max") if _get(ctl, k) is not None)
    seen: set[str] = set()
    for case in cases:
        for key, msg, hint in yaw_lqr_errors(case, u_f, bryson, given_b, sway):
            if key.startswith("params") or not key:  # the vehicle's own
                sub = key.partition(".")[2]
                where = (_get(case.pn, sub) if sub else None) or case.pn or case.item
                path = f"{case.path}.{key}" if key else case.path
            elif key in seen:
                continue
            elif key == "u_f":
                where, path = _get(coord, "u_f") or coord or case.item, "coordination.u_f"
            else:
                where, path = _get(ctl, key.partition(".")[2]) or case.item, key
            seen.add(key)
            f.err(where, path, msg, hint)


def speed_order(f: Fields, m: Node | None, node: Node | None, kw: dict[str, float]) -> bool:
    """u_min <= u_f <= u_max, reported at u_f where it is given, else at the other speed
    (the top-speed checks run on the same numbers, so both are reported at once)."""
    ok = True
    for low, high in (("u_min", "u_f"), ("u_f", "u_max")):
        if kw[low] <= kw[high]:
            continue
        ok = False
        key = "u_f" if _get(m, "u_f") is not None else high if low == "u_f" else low
        other = high if key == low else low
        what = "faster" if key == low else "slower"
        f.err(_get(m, key) or node, f"coordination.{key}", f"{key} {kw[key]:g} m/s is {what} "
              f"than {other} {kw[other]:g} m/s{'' if _get(m, other) else ' (the default)'}",
              "expected u_min <= u_f <= u_max: the coordination law keeps the speed "
              "reference in [u_min, u_max] around u_f")
    return ok


def _get(node: Node | None, key: str) -> Node | None:
    return node.get(key) if node is not None else None
