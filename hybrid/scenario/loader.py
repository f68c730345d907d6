"""Scenario files (YAML, documented in docs/scenarios.md) → a frozen :class:`Scenario`.

Loading reuses fsmspec's positioned YAML (duplicate keys rejected) and its diagnostics, so a bad
scenario reports every error as ``file:line:column: error: ... (at yaml.path)`` in one
:class:`textio.errors.SpecError`. Built-in scenarios and protocols live in ``hybrid/data``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath

import networkx as nx

from fsmspec import parse_protocol_text
from fsmspec.lang.model import Protocol
from hybrid.comms.channels import (
    LOSS_MODELS,
    WATER_ATTENUATION,
    AcousticConfig,
    OpticalConfig,
    beer_lambert_range,
)
from hybrid.scenario import limits as L
from hybrid.scenario.fields import Fields, get, out_of_bounds
from hybrid.scenario.inputs import read_input, read_yaml
from hybrid.scenario.limits import (
    MAX_CURRENT,
    MAX_OFFSET,
    TOP_SPEED,
    YawCase,
    not_whole_steps,
    too_many_samples,
    too_short,
    top_speed,
)
from hybrid.scenario.pathspec import read_path
from hybrid.scenario.realism import ideal_acoustic, read_ideal, read_navigation
from hybrid.team.consensus import ConsensusParams
from hybrid.vehicle import paths as P
from hybrid.vehicle.control import DEFAULT_PSI_MAX, DEFAULT_R_MAX, DEFAULT_SURGE_GAIN, DEFAULT_V_MAX
from hybrid.vehicle.current import GaussMarkovCurrent
from hybrid.vehicle.guidance import GuidanceParams
from hybrid.vehicle.navigation import Navigation
from hybrid.vehicle.presets import DEFAULT_PRESET, PRESETS, VehicleParams
from textio.errors import Collector, Location
from textio.inputs import file_kind
from textio.yamlload import Node

DATA = FsPath(__file__).resolve().parents[1] / "data"
TOP_KEYS = ("scenario", "description", "protocol", "vehicles", "path", "graph", "estimators",
            "coordination", "control", "guidance", "acoustic", "optical", "current", "duration",
            "step", "seed", "output", "navigation", "ideal")
PARAM_KEYS = tuple(f.name for f in dataclasses.fields(VehicleParams) if f.name not in
                   ("name", "source"))
GRAPHS = ("complete", "ring", "line", "star")
CURRENT_KEYS = ("mean", "sigma", "tau")  # the Gauss–Markov form of `current`
MAX_START_S = 1e9  # |start.s| [m]: float arc lengths stay fine (1e-7 m)
MAX_VEHICLES = 1000  # a larger team is a located error (its graph alone would not fit)


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle: parameters, lane offset [m] (> 0 starboard), start arc length and speed."""

    name: str
    params: VehicleParams
    offset: float
    s0: float
    speed: float


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a run needs; SI units and radians (YAML ``_deg`` keys are converted)."""

    name: str
    description: str
    file: str
    protocol_file: str
    vehicles: tuple[VehicleSpec, ...]
    path: P.Path
    graph: nx.Graph
    strategy: str
    th: float
    delay_compensation: bool
    consensus: ConsensusParams
    guidance: GuidanceParams
    surge_gain: float
    bryson: tuple[float, float, float]
    sway_feedback: bool
    allocation: str
    acoustic: AcousticConfig
    packet_bits: int
    backoff: float
    carrier_sense: bool
    backoff_max: float
    inbox_expiry: float | None
    optical: OpticalConfig
    dwell: float
    current: tuple[float, float]  # the mean current when current_variation is set
    duration: float
    step: float
    seed: int
    sample_every: float
    converged_after_given: float | None  # output.converged_after; None: the default below
    current_variation: GaussMarkovCurrent | None = None  # None: current is constant
    navigation: Navigation | None = None  # None: the vehicles read their true state
    ideal: frozenset[str] = frozenset()  # the parts of the world idealised (realism.IDEAL_PARTS)
    params: tuple[tuple[str, int | float], ...] = ()  # the protocol's parameters set (--set)

    @property
    def converged_after(self) -> float:
        """When the error metrics start: output.converged_after, by default min(200 s, a third
        of the duration) — of the duration in force, so `--duration` moves it too."""
        if self.converged_after_given is not None:
            return self.converged_after_given
        return min(200.0, self.duration / 3.0)

    @property
    def n(self) -> int:
        return len(self.vehicles)

    def lanes(self) -> tuple[P.Path, ...]:
        return tuple(P.formation_paths(self.path, [v.offset for v in self.vehicles]))

    def protocol(self) -> Protocol:
        """The protocol the scenario runs, its parameters set as `params` says."""
        text = read_input(self.protocol_file, "a protocol file")
        return parse_protocol_text(text, self.protocol_file, dict(self.params))[0]

    def with_overrides(self, protocol: str | None = None, duration: float | None = None,
                       seed: int | None = None,
                       params: dict[str, int | float] | None = None) -> Scenario:
        """A copy with command-line overrides (a protocol name or file, duration, seed, the
        protocol's parameters: `hybrid simulate --set NAME=VALUE`, checked here).

        A protocol file named after a strategy (`strategy_of`) also selects it.
        """
        out = Collector("<command line>")
        changes: dict = {}
        if protocol is not None:
            changes["protocol_file"] = resolve_protocol(protocol, FsPath.cwd(), None, out,
                                                        "--protocol")
            if strategy_of(changes["protocol_file"]):
                changes["strategy"] = strategy_of(changes["protocol_file"])
        if duration is not None:
            if not (duration > 0.0 and math.isfinite(duration)) or out_of_bounds(duration):
                out.error(None, "--duration", out_of_bounds(duration) if duration > 0.0 and
                          math.isfinite(duration) else
                          f"expected a positive, finite number of seconds, got {duration:g}")
            elif (short := too_short(duration, self.step)):
                out.error(None, "--duration", short)
            elif (odd := not_whole_steps(duration, self.step)):
                out.error(None, "--duration", *odd)
            elif (too_many := too_many_samples(duration, self.sample_every)):
                out.error(None, "--duration", too_many)
            changes["duration"] = duration
        if seed is not None:
            if seed < 0:
                out.error(None, "--seed", f"expected a seed >= 0, got {seed}")
            changes["seed"] = seed
        out.raise_if_errors()
        if params:
            changes["params"] = tuple(params.items())
            dataclasses.replace(self, **changes).protocol()  # a SpecError names a bad one
        return dataclasses.replace(self, **changes)


def strategy_of(protocol_file: str | FsPath) -> str | None:
    """The estimator strategy a protocol file's name implies: acs.yaml, acs_*.yaml → "acs";
    scs.yaml, scs_*.yaml → "scs" (scs_naive.yaml runs SCS estimators); else None."""
    stem = FsPath(protocol_file).stem
    return next((k for k in ("acs", "scs") if stem == k or stem.startswith(k + "_")), None)


def builtin_scenarios() -> dict[str, FsPath]:
    """Built-in scenario files by name (hybrid/data/*.scenario.yaml)."""
    return {p.name.removesuffix(".scenario.yaml"): p
            for p in sorted(DATA.glob("*.scenario.yaml"))}


def scenario_path(name_or_path: str | FsPath) -> FsPath:
    """The file of a built-in scenario name, or the path itself."""
    return builtin_scenarios().get(str(name_or_path), FsPath(name_or_path))


def load_scenario(name_or_path: str | FsPath,
                  ideal: bool | Sequence[str] | None = None) -> Scenario:
    """Load a built-in scenario by name, or a scenario file; raises SpecError when invalid.

    ``ideal`` replaces the file's ``ideal`` key (docs/scenarios.md): True, False or a list of
    the parts to idealise (``hybrid simulate --ideal``)."""
    path = scenario_path(name_or_path)
    out = Collector(str(path))
    root, _ = read_yaml(path, out, "a scenario file")
    if ideal is not None and root is not None and root.is_map:
        where = Location("<command line>", 1, 1)
        value = Node(ideal, where) if isinstance(ideal, bool) else \
            Node([Node(str(x), where) for x in ideal], where)
        root = Node({**root.value, "ideal": value}, root.loc,
                    {**(root.key_locs or {}), "ideal": where})
    scenario = None if root is None else scenario_from_node(root, path, out)
    out.raise_if_errors()
    assert scenario is not None
    return scenario


def numeric_keys(name_or_path: str | FsPath) -> tuple[str, ...]:
    """The keys that the reader of this scenario reads as numbers, each bounded there
    (`fields.out_of_bounds`): the scenario schema's numeric fields for this file (its path
    type's, one set per vehicle), whether the file gives them or not."""
    path = scenario_path(name_or_path)
    out = Collector(str(path))
    root, _ = read_yaml(path, out, "a scenario file")
    loader = _Loader(out, path)
    if root is not None:
        loader.scenario(root)
    return tuple(dict.fromkeys(loader.f.numeric))


def scenario_from_node(root: Node, path: FsPath, out: Collector,
                       check_lanes: bool = True) -> Scenario | None:
    """Validate parsed scenario YAML (errors go to ``out``); relative files resolve from
    ``path``'s folder. Sweeps use it on YAML with overridden keys, without ``check_lanes``
    (a run whose lanes collapse an arc is recorded as failed there, docs/sweeps.md)."""
    return _Loader(out, path, check_lanes).scenario(root)


def resolve_protocol(spec: str, base: FsPath, node: Node | None, out: Collector,
                     where: str) -> str:
    """A built-in protocol name (hybrid/data/NAME.yaml) or a file relative to ``base``."""
    if "/" not in spec and not spec.endswith((".yaml", ".yml")):
        p = DATA / f"{spec}.yaml"
        if not p.is_file():
            known = sorted(q.stem for q in DATA.glob("*.yaml") if ".scenario" not in q.name)
            out.error(node.loc if node else None, where, f"unknown built-in protocol '{spec}'",
                      f"known: {', '.join(known)}, or give a .yaml file")
        return str(p)
    p = FsPath(spec)
    p = p if p.is_absolute() else base / p
    kind = file_kind(p)
    if kind == "a folder":
        out.error(node.loc if node else None, where, f"protocol file {p} is a folder",
                  "give a protocol YAML file")
    elif kind == "missing":
        out.error(node.loc if node else None, where, f"protocol file not found: {p}")
    elif kind:  # /dev/zero: as the reader says it (a pipe, <(...), is read)
        out.error(node.loc if node else None, where,
                  f"protocol file {p} is not a regular file ({kind})", "give a protocol YAML file")
    return str(p)


class _Loader:
    def __init__(self, out: Collector, path: FsPath, check_lanes: bool = True) -> None:
        self.out = out
        self.f = Fields(out)
        self.path = path
        self.check_lanes = check_lanes

    def scenario(self, root: Node) -> Scenario | None:
        f = self.f
        r = f.mapping(root, "", TOP_KEYS, required=("vehicles", "path", "protocol"))
        if r is None:
            return None
        name = f.name(r.get("scenario"), "scenario", self.path.stem.split(".")[0])
        proto_node = r.get("protocol")
        proto = f.string(proto_node, "protocol", "acs")
        protocol_file = resolve_protocol(proto, self.path.parent, proto_node, self.out,
                                         "protocol")
        ideal = read_ideal(f, r.get("ideal"))
        before = len(self.out.items)
        consensus, speeds = self.coordination(r.get("coordination"))
        speeds_ok = len(self.out.items) == before
        vehicles = self.vehicles(r.get("vehicles"), consensus.u_f, "thrusters" in ideal)
        before = len(self.out.items)
        self.formation_speeds(r.get("coordination"), speeds, vehicles, r.get("vehicles"))
        speeds_ok = speeds_ok and len(self.out.items) == before
        before = len(self.out.items)
        path = read_path(self.f, r.get("path"))
        if self.check_lanes and len(self.out.items) == before:
            self.lanes(r.get("vehicles"), vehicles, path)
        graph = self.graph(r.get("graph"), len(vehicles))
        est = f.mapping(r.get("estimators"), "estimators", ("strategy", "th",
                                                            "delay_compensation"))
        default_strategy = strategy_of(protocol_file) or "acs"
        strategy = f.choice(get(est, "strategy"), "estimators.strategy", ("acs", "scs"),
                            default_strategy)
        th = f.number(get(est, "th"), "estimators.th", 0.02, lo=0.0)
        comp = f.boolean(get(est, "delay_compensation"), "estimators.delay_compensation", True)
        ctl = f.mapping(r.get("control"), "control", ("surge_gain", "v_max", "r_max", "psi_max",
                                                      "sway_feedback", "allocation"))
        # r_max, psi_max absent: None, each vehicle's default (control.default_maxima)
        bryson = (L.gain(f, get(ctl, "v_max"), "control.v_max", DEFAULT_V_MAX),
                  None if get(ctl, "r_max") is None else
                  L.gain(f, get(ctl, "r_max"), "control.r_max", DEFAULT_R_MAX),
                  None if get(ctl, "psi_max") is None else
                  L.gain(f, get(ctl, "psi_max"), "control.psi_max", DEFAULT_PSI_MAX))
        sway = f.boolean(get(ctl, "sway_feedback"), "control.sway_feedback", False)
        if speeds_ok:
            L.yaw_designs(f, self.yaw_cases, r.get("coordination"), ctl, consensus.u_f,
                          bryson, sway)
        acoustic, bits, backoff, backoff_max, csma, expiry = self.acoustic(r.get("acoustic"))
        if "acoustic" in ideal:
            acoustic = ideal_acoustic(acoustic)
        optical, dwell = self.optical(r.get("optical"))
        outn = f.mapping(r.get("output"), "output", ("sample_every", "converged_after"))
        current = self.varying_current(r.get("current"))
        step = f.number(r.get("step"), "step", 0.01, positive=True, hi=1.0)
        if step < L.MIN_STEP:  # 600 s over a step of 1e-308 is inf steps
            f.err(r.get("step"), "step", f"{step:g} is out of range [{L.MIN_STEP:g}, 1]")
            step = 0.01
        duration = f.number(r.get("duration"), "duration", 600.0, positive=True)
        sample = f.number(get(outn, "sample_every"), "output.sample_every", 0.1, positive=True)
        if sample < step or abs(sample / step - round(sample / step)) > 1e-6:
            f.err(get(outn, "sample_every") or r, "output.sample_every",
                  f"sample interval {sample:g} s must be a multiple of the step {step:g} s")
        if (short := too_short(duration, step)):
            f.err(r.get("duration") or r, "duration", short)
        elif (odd := not_whole_steps(duration, step)):
            given = r.get("duration")
            f.err(given or r.get("step") or r, "duration" if given else "step",
                  odd[0] + ("" if given else ", the default duration"), odd[1])
        elif (too_many := too_many_samples(duration, sample)):
            f.err(r.get("duration") or r, "duration", too_many)
        return Scenario(
            name=name, description=f.string(r.get("description"), "description", ""),
            file=str(self.path), protocol_file=protocol_file, vehicles=vehicles, path=path,
            graph=graph, strategy=strategy, th=th, delay_compensation=comp,
            consensus=consensus, guidance=self.guidance(r.get("guidance")),
            surge_gain=L.surge_gain(f, get(ctl, "surge_gain"), DEFAULT_SURGE_GAIN, step),
            bryson=bryson, sway_feedback=sway,
            allocation=f.choice(get(ctl, "allocation"), "control.allocation",
                                ("yaw_priority", "clip"), "yaw_priority"),
            acoustic=acoustic, packet_bits=bits, backoff=backoff, backoff_max=backoff_max,
            carrier_sense=csma,
            inbox_expiry=expiry,
            optical=optical, dwell=dwell,
            current=current.mean if current is not None else self.current(r.get("current")),
            current_variation=current,
            duration=duration, step=step, seed=f.integer(r.get("seed"), "seed", 1, lo=0),
            sample_every=sample,
            converged_after_given=None if get(outn, "converged_after") is None else f.number(
                get(outn, "converged_after"), "output.converged_after", 0.0, lo=0.0),
            navigation=read_navigation(f, r.get("navigation"), ideal), ideal=ideal)

    def vehicles(self, node: Node | None, u_f: float,
                 ideal_thrusters: bool = False) -> tuple[VehicleSpec, ...]:
        f = self.f
        items = f.seq(node, "vehicles")
        if node is not None and node.is_seq and not items:
            f.err(node, "vehicles", "a scenario needs at least one vehicle")
        if len(items) > MAX_VEHICLES:
            f.err(node, "vehicles", f"{len(items)} vehicles: at most {MAX_VEHICLES}")
            items = items[:MAX_VEHICLES]
        out = []
        seen: dict[str, int] = {}
        self.yaw_cases: list[YawCase] = []
        for k, item in enumerate(items):
            p = f"vehicles[{k}]"
            v = f.mapping(item, p, ("name", "preset", "params", "offset", "start"))
            preset_name = f.choice(get(v, "preset"), f"{p}.preset", tuple(PRESETS),
                                   DEFAULT_PRESET)
            preset = PRESETS[preset_name]
            params = preset
            pn = f.mapping(get(v, "params"), f"{p}.params", PARAM_KEYS)
            if pn is not None:
                over = {key: f.number(pn.get(key), f"{p}.params.{key}", getattr(params, key))
                        for key in pn.value if key in PARAM_KEYS}  # others: reported above
                params = dataclasses.replace(params, name=f"{params.name}*", **over)
            if ideal_thrusters:  # `ideal: [thrusters]`: whatever the preset and params say
                preset, params = preset.with_ideal_thrusters(), params.with_ideal_thrusters()
            if pn is None or L.vehicle_params(f, pn, p, params):
                self.yaw_cases.append(YawCase(params, preset, p, item, pn))
            st = f.mapping(get(v, "start"), f"{p}.start", ("s", "speed"))
            name = f.string(get(v, "name"), f"{p}.name", f"v{k}")
            if name in seen:
                f.err(get(v, "name") or item, f"{p}.name", f"duplicate vehicle name '{name}'",
                      f"vehicles[{seen[name]}] has it already" + ("" if get(v, "name") else
                                                                 f" (v{k} is the default name)"))
            seen.setdefault(name, k)
            out.append(VehicleSpec(
                name=name, params=params,
                offset=self.offset(get(v, "offset"), f"{p}.offset"),
                s0=self.start_s(get(st, "s"), f"{p}.start.s"),
                speed=self.start_speed(get(st, "speed"), f"{p}.start.speed", u_f, params)))
        return tuple(out)

    def within(self, node: Node | None, path: str, limit: float, what: str,
               hint: str) -> float:
        """A length in metres within +-limit (default 0; 0 after the error when it is not)."""
        d = self.f.number(node, path, 0.0)
        if abs(d) > limit:
            self.f.err(node, path, f"{what} {d:g} m is out of range [{-limit:g}, {limit:g}]",
                       hint)
            return 0.0
        return d

    def offset(self, node: Node | None, path: str) -> float:
        """A lane offset within +-MAX_OFFSET (inner arcs are checked by :meth:`lanes`)."""
        return self.within(node, path, MAX_OFFSET, "lane offset",
                           "an offset is the lateral distance of the vehicle's lane from the "
                           "path, metres to hundreds of metres in a formation")

    def start_speed(self, node: Node | None, path: str, u_f: float,
                    params: VehicleParams) -> float:
        """An initial surge speed from 0 to the vehicle's top speed (default: u_f)."""
        u = self.f.number(node, path, u_f, lo=0.0)
        top = top_speed(params)
        if node is not None and u > top:
            self.f.err(node, path, f"start speed {u:g} m/s is faster than the vehicle's top "
                       f"speed {top:.4g} m/s ({params.name})", TOP_SPEED)
            return min(u_f, top)
        return u

    def formation_speeds(self, node: Node | None, speeds: dict[str, float],
                         vehicles: tuple[VehicleSpec, ...], items: Node | None) -> None:
        """u_f (and u_max where given) at most the top speed of the slowest vehicle."""
        if not vehicles:
            return
        k = min(range(len(vehicles)), key=lambda i: top_speed(vehicles[i].params))
        top = top_speed(vehicles[k].params)
        m = node if node is not None and node.is_map else None
        for key in ("u_f", "u_max"):
            given = get(m, key)
            u = speeds[key]
            if u > top and (given is not None or key == "u_f"):
                veh = items.value[k] if items is not None and items.is_seq else None
                self.f.err(given or node or veh, f"coordination.{key}",
                           f"{key} {u:g} m/s{'' if given else ' (the default)'} is faster than "
                           f"the top speed {top:.4g} m/s of vehicles[{k}] "
                           f"({vehicles[k].params.name})", TOP_SPEED)

    def current(self, node: Node | None, path: str = "current") -> tuple[float, float]:
        """The ocean current (North, East) [m/s], at most MAX_CURRENT fast."""
        if node is not None and path == "current" and not node.is_seq:
            self.f.err(node, path, f"expected a pair [North, East] of numbers or a mapping "
                       f"{{mean: [North, East], sigma: S, tau: T}}, got {node.kind()}")
            return (0.0, 0.0)
        c = self.f.pair(node, path, (0.0, 0.0))
        if math.hypot(*c) > MAX_CURRENT:
            self.f.err(node, path, f"a current of {math.hypot(*c):g} m/s is out of range "
                       f"[0, {MAX_CURRENT:g}] m/s", "the fastest tidal currents are about "
                       "10 m/s, the vehicles' top speed about 1.6 m/s")
            return (0.0, 0.0)
        return c

    def varying_current(self, node: Node | None) -> GaussMarkovCurrent | None:
        """``current: {mean: [N, E], sigma: S, tau: T}``: a first-order Gauss–Markov current
        (hybrid.vehicle.current); None for the constant list form (or no current)."""
        if node is None or not node.is_map:
            return None
        m = self.f.mapping(node, "current", CURRENT_KEYS, required=("sigma", "tau"))
        mean = self.current(get(m, "mean"), "current.mean")
        sigma = self.f.number(get(m, "sigma"), "current.sigma", 0.0, lo=0.0, hi=MAX_CURRENT)
        tau = self.f.number(get(m, "tau"), "current.tau", 1.0, positive=True)
        return GaussMarkovCurrent(mean, sigma, tau)

    def start_s(self, node: Node | None, path: str) -> float:
        """A start arc length within +-MAX_START_S: farther out a float arc length is too
        coarse for the vehicle to move along it (at 1e20 m its spacing is 16 km)."""
        return self.within(node, path, MAX_START_S, "start arc length",
                           "farther out the arc length is too coarse to move along; on a "
                           "closed path, a start whole laps earlier is the same place")

    def lanes(self, node: Node | None, vehicles: tuple[VehicleSpec, ...], path: P.Path) -> None:
        """Every lane offset must keep the lane inside each arc of the path on its side."""
        items = node.value if node is not None and node.is_seq else []
        for k, v in enumerate(vehicles):
            if v.offset == 0.0:
                continue
            try:
                path.offset(v.offset)
            except ValueError as exc:
                where = get(items[k], "offset") if k < len(items) else None
                self.f.err(where, f"vehicles[{k}].offset", f"lane {exc} of the path",
                           "a lane must stay inside every arc it follows on the inside: "
                           "enlarge the path's radius or reduce the offset")

    def graph(self, node: Node | None, n: int) -> nx.Graph:
        f = self.f
        if node is None or isinstance(node.value, str):
            kind = f.choice(node, "graph", GRAPHS, "complete")
            if kind == "ring" and n >= 3:
                return nx.cycle_graph(n)
            if kind == "star":
                return nx.star_graph(max(n - 1, 0))
            return nx.path_graph(n) if kind in ("line", "ring") else nx.complete_graph(n)
        before = len(self.out.items)  # connectivity is checked only on a graph without errors
        m = f.mapping(node, "graph", ("edges",), required=("edges",))
        g = nx.Graph()
        g.add_nodes_from(range(n))
        for k, e in enumerate(f.seq(get(m, "edges"), "graph.edges")):
            pair = e.plain()
            ok = (isinstance(pair, list) and len(pair) == 2 and all(
                isinstance(x, int) and not isinstance(x, bool) and 0 <= x < n for x in pair)
                and pair[0] != pair[1])
            if not ok:
                f.err(e, f"graph.edges[{k}]",
                      f"expected a pair of distinct vehicle indices in 0..{n - 1}, got {pair!r}")
                continue
            g.add_edge(pair[0], pair[1])
        if m is not None and n > 1 and len(self.out.items) == before and not nx.is_connected(g):
            f.err(m, "graph", "the communication graph is not connected")
        return g

    def coordination(self, node: Node | None) -> tuple[ConsensusParams, dict[str, float]]:
        f = self.f
        m = f.mapping(node, "coordination", ("u_f", "K_u", "K_sn", "u_min", "u_max", "form"))
        d = ConsensusParams()
        kw: dict = {k: f.number(get(m, k), f"coordination.{k}", getattr(d, k), lo=0.0,
                                positive=k == "u_f") for k in ("u_f", "u_min", "u_max")}
        speeds = dict(kw)
        ordered = L.speed_order(f, m, node, speeds)
        kw.update({k: L.gain(f, get(m, k), f"coordination.{k}", getattr(d, k))
                   for k in ("K_u", "K_sn")})
        kw["form"] = f.choice(get(m, "form"), "coordination.form", ("laplacian", "mean"), d.form)
        return (ConsensusParams(**kw) if ordered else d), speeds

    def guidance(self, node: Node | None) -> GuidanceParams:
        f = self.f
        m = f.mapping(node, "guidance", ("mode", "delta", "sigma"))
        d = GuidanceParams()
        return GuidanceParams(mode=f.choice(get(m, "mode"), "guidance.mode", ("los", "ilos"),
                                            d.mode),
                              delta=L.gain(f, get(m, "delta"), "guidance.delta", d.delta),
                              sigma=L.gain(f, get(m, "sigma"), "guidance.sigma", d.sigma))

    def acoustic(self, node: Node | None) -> tuple[AcousticConfig, int, float, float, bool,
                                                   float | None]:
        f = self.f
        m = f.mapping(node, "acoustic", ("sound_speed", "bitrate", "packet_bits", "range",
                                         "p_loss", "half_duplex", "collisions", "backoff",
                                         "backoff_max", "carrier_sense", "inbox_expiry",
                                         "loss_model", "freq_khz", "source_level_db",
                                         "noise_level_db", "bandwidth_khz", "snr50_db",
                                         "snr_width_db"))
        d = AcousticConfig()
        expiry = get(m, "inbox_expiry")
        cfg = AcousticConfig(
            sound_speed=f.number(get(m, "sound_speed"), "acoustic.sound_speed", d.sound_speed,
                                 positive=True),
            bitrate=f.number(get(m, "bitrate"), "acoustic.bitrate", d.bitrate, positive=True),
            range_max=f.number(get(m, "range"), "acoustic.range", d.range_max, positive=True),
            p_loss=f.number(get(m, "p_loss"), "acoustic.p_loss", d.p_loss, lo=0.0, hi=1.0),
            half_duplex=f.boolean(get(m, "half_duplex"), "acoustic.half_duplex", d.half_duplex),
            collisions=f.boolean(get(m, "collisions"), "acoustic.collisions", d.collisions),
            loss_model=f.choice(get(m, "loss_model"), "acoustic.loss_model", LOSS_MODELS,
                                d.loss_model),
            freq_khz=f.number(get(m, "freq_khz"), "acoustic.freq_khz", d.freq_khz, lo=0.1,
                              hi=1000.0),
            source_level_db=f.number(get(m, "source_level_db"), "acoustic.source_level_db",
                                     d.source_level_db, lo=0.0, hi=300.0),
            noise_level_db=f.number(get(m, "noise_level_db"), "acoustic.noise_level_db",
                                    d.noise_level_db, lo=-100.0, hi=300.0),
            bandwidth_khz=f.number(get(m, "bandwidth_khz"), "acoustic.bandwidth_khz",
                                   d.bandwidth_khz, lo=1e-3, hi=1000.0),
            snr50_db=f.number(get(m, "snr50_db"), "acoustic.snr50_db", d.snr50_db, lo=-100.0,
                              hi=300.0),
            snr_width_db=f.number(get(m, "snr_width_db"), "acoustic.snr_width_db",
                                  d.snr_width_db, lo=1e-3, hi=100.0))
        backoff = f.number(get(m, "backoff"), "acoustic.backoff", 1.0, lo=0.0, hi=1e6)
        return (cfg, f.integer(get(m, "packet_bits"), "acoustic.packet_bits", 512, lo=1),
                backoff,
                f.number(get(m, "backoff_max"), "acoustic.backoff_max", 8.0 * backoff,
                         lo=backoff, hi=1e6),
                f.boolean(get(m, "carrier_sense"), "acoustic.carrier_sense", True),
                None if expiry is not None and expiry.value is None else
                f.number(expiry, "acoustic.inbox_expiry", 30.0, positive=True))

    def optical(self, node: Node | None) -> tuple[OpticalConfig, float]:
        f = self.f
        m = f.mapping(node, "optical", ("range", "water", "aperture_deg", "rotation_rate_deg",
                                        "search_arc_deg", "dwell", "bitrate"))
        d = OpticalConfig()
        rng = f.number(get(m, "range"), "optical.range", d.range_max, positive=True)
        if get(m, "water") is not None:
            if get(m, "range") is not None:
                f.err(get(m, "water"), "optical.water", "give either 'range' or 'water', not both")
            water = f.choice(get(m, "water"), "optical.water", tuple(WATER_ATTENUATION),
                             "clear_ocean")
            rng = beer_lambert_range(WATER_ATTENUATION[water])
        aperture = f.number(get(m, "aperture_deg"), "optical.aperture_deg", 20.0, lo=0.1, hi=360)
        rate = f.number(get(m, "rotation_rate_deg"), "optical.rotation_rate_deg", 90.0,
                        positive=True)
        cfg = OpticalConfig(
            range_max=rng, aperture=math.radians(aperture), rotation_rate=math.radians(rate),
            search_arc=math.radians(f.number(get(m, "search_arc_deg"), "optical.search_arc_deg",
                                             180.0, lo=aperture, hi=360.0)),
            bitrate=f.number(get(m, "bitrate"), "optical.bitrate", d.bitrate, positive=True))
        dwell = f.number(get(m, "dwell"), "optical.dwell",
                         (2.0 * math.degrees(cfg.search_arc) + 2.0 * aperture) / rate,
                         positive=True)
        return cfg, dwell
