"""Sweep files (docs/sweeps.md): a base scenario, fixed overrides and the keys to vary.

``load_sweep`` expands the grid (or a random sample drawn with a fixed seed) into runs and
validates every run's scenario up front through the scenario loader, so a bad value is a
located error in the sweep file before anything runs. Each run gets a key, a hash of the base
scenario's text, its protocol's text and the run's settings, which lets a rerun skip what the
results table holds.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fsmspec import parse_protocol_text
from fsmspec.lang.model import Protocol
from hybrid.scenario.fields import Fields
from hybrid.scenario.inputs import read_input, read_yaml
from hybrid.scenario.loader import Scenario, scenario_from_node, scenario_path, strategy_of
from hybrid.scenario.overrides import TIMEOUTS, canonical, check_key, set_key, to_node
from textio.errors import Collector, Location, SpecError, did_you_mean
from textio.yamlload import Node

MAX_RUNS = 1_000_000  # a larger grid or sample is a located error, before anything is built
SWEEP_KEYS = ("sweep", "description", "base", "set", "vary", "mode", "samples", "sample_seed")
MODES = ("grid", "random")


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: what it varies, its validated scenario and its protocol text."""

    index: int
    key: str
    params: tuple[tuple[str, Any], ...]  # varied key as written -> value
    scenario: Scenario
    protocol_text: str
    timeouts: tuple[tuple[str, float], ...]  # state name -> seconds


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep: its name, the varied keys (file order) and the expanded runs."""

    name: str
    description: str
    file: str
    base: str
    mode: str
    keys: tuple[str, ...]
    runs: tuple[RunSpec, ...]

    def inputs(self) -> list[Path]:
        """The files the sweep reads: the sweep file, its base scenario and its protocols."""
        protocols = sorted({r.scenario.protocol_file for r in self.runs})
        return [Path(self.file), Path(self.base), *map(Path, protocols)]


@dataclass(frozen=True)
class _Values:
    """The values of one varied key: a list, or a uniform range (random mode only)."""

    key: str
    node: Node
    items: tuple[Node, ...] = ()
    uniform: tuple[float, float] | None = None
    integers: tuple[int, int] | None = None  # {from: A, to: B}, never built as a list

    @property
    def size(self) -> int:
        """How many values (0 for a uniform range)."""
        if self.integers is not None:
            return self.integers[1] - self.integers[0] + 1
        return len(self.items)

    def value(self, k: int) -> Node:
        """The k-th value (0 <= k < size)."""
        if self.integers is not None:
            return Node(self.integers[0] + k, self.node.loc)
        return self.items[k]


def numeric_keys(path: str | Path) -> tuple[str, ...]:
    """The keys of this sweep file (not of its base scenario) read as numbers, each bounded
    there (`fields.out_of_bounds`)."""
    p = Path(path)
    out = Collector(str(p))
    root, _ = read_yaml(p, out, "a sweep file")
    loader = _SweepLoader(out, p)
    if root is not None:
        loader.sweep(root)
    return tuple(dict.fromkeys(loader.f.numeric))


def load_sweep(path: str | Path) -> Sweep:
    """Read, expand and validate a sweep file; raises SpecError with located errors."""
    p = Path(path)
    out = Collector(str(p))
    root, _ = read_yaml(p, out, "a sweep file")
    sweep = None if root is None else _SweepLoader(out, p).sweep(root)
    out.raise_if_errors()
    assert sweep is not None
    return sweep


class _SweepLoader:
    def __init__(self, out: Collector, path: Path) -> None:
        self.out, self.path, self.f = out, path, Fields(out)
        self.protocols: dict[str, tuple[Protocol, str] | None] = {}
        self.key_locs: dict[str | tuple[str, str], Location] = {}  # key, (section, key)

    def sweep(self, root: Node) -> Sweep | None:
        f = self.f
        r = f.mapping(root, "", SWEEP_KEYS, required=("base", "vary"))
        if r is None:
            return None
        base_name = f.string(r.get("base"), "base", "example")
        base = scenario_path(base_name)
        if base == Path(base_name) and not base.is_absolute():
            base = self.path.parent / base
        base_root, text = None, ""
        if r.get("base") is not None and not base.is_file():
            f.err(r.get("base"), "base", f"base scenario not found: {base}",
                  "a built-in name (`hybrid list`) or a scenario file relative to the sweep file")
        elif r.get("base") is not None:
            base_root, text = read_yaml(base, self.out, "a scenario file")
        fixed = self.pairs(self.open_map(r.get("set"), "set"), "set")
        vary = self.varied(r.get("vary"))
        mode = f.choice(r.get("mode"), "mode", MODES, "grid")
        samples = f.integer(r.get("samples"), "samples", 0, lo=1)
        if mode == "random" and r.get("samples") is None:
            f.err(r, "samples", "a random sweep needs 'samples' (how many runs)")
        if mode == "grid" and r.get("samples") is not None:
            f.err(r.get("samples"), "samples", "'samples' applies to mode: random only")
        seed = f.integer(r.get("sample_seed"), "sample_seed", 0, lo=0)
        name = f.name(r.get("sweep"), "sweep", self.path.stem.split(".")[0])
        self.no_twice([("set", k) for k, _ in fixed] + [("vary", v.key) for v in vary])
        if base_root is None or not vary:
            return None
        combos = (self.grid(vary, r.get("vary")) if mode == "grid" else
                  self.sample(vary, samples, seed, r.get("samples")))
        if combos is None:
            return None
        checks = self.every_value(vary, combos) if mode == "random" else []
        runs = self.runs(base, base_root, text, fixed, combos + checks)
        runs = None if runs is None else runs[:len(combos)]
        return None if runs is None else Sweep(
            name=name,
            description=f.string(r.get("description"), "description", ""), file=str(self.path),
            base=str(base), mode=mode, keys=tuple(v.key for v in vary), runs=runs)

    def no_twice(self, keys: list[tuple[str, str]]) -> None:
        """One scenario key is set or varied once (``th`` and ``estimators.th`` are one key);
        ``keys`` are (section, key) pairs, set's first."""
        seen: dict[str, tuple[str, str]] = {}
        for section, key in keys:
            if canonical(key) in seen:
                first_section, first = seen[canonical(key)]
                if first == key:  # the same spelling: a YAML mapping has it once, so set + vary
                    msg = f"'{key}' is both in {first_section}: and in {section}:"
                else:
                    msg = f"'{key}' is the same scenario key as '{first}'" + (
                        f" in {first_section}:" if first_section != section else "")
                self.f.err(self.key_locs[(section, key)], f"{section}.{key}", msg,
                           "set or vary each key once")
            seen.setdefault(canonical(key), (section, key))

    def open_map(self, node: Node | None, where: str) -> Node | None:
        """A mapping whose keys are scenario keys (checked by :meth:`pairs`)."""
        if node is None or node.value is None:
            return None
        if not node.is_map:
            self.f.err(node, where, f"expected a mapping of scenario keys, got {node.kind()}")
            return None
        return node

    def pairs(self, m: Node | None, where: str) -> list[tuple[str, Node]]:
        if m is None:
            return []
        assert m.key_locs is not None
        self.key_locs.update(m.key_locs)
        self.key_locs.update({(where, k): loc for k, loc in m.key_locs.items()})
        return [(key, node) for key, node in m.value.items()
                if check_key(key, m.key_locs[key], self.out, f"{where}.{key}")]

    def varied(self, node: Node | None) -> list[_Values]:
        f = self.f
        m = self.open_map(node, "vary")
        if node is not None and node.value is None:
            f.err(node, "vary", "nothing to vary", "give at least one key and its values")
        if m is None:
            return []
        if not m.value:
            f.err(m, "vary", "nothing to vary", "give at least one key and its values")
        out = []
        for key, vnode in self.pairs(m, "vary"):
            where = f"vary.{key}"
            if vnode.is_seq:
                if not vnode.value:
                    f.err(vnode, where, "empty list of values", "give at least one value")
                    continue
                out.append(_Values(key, vnode, tuple(vnode.value)))
            elif vnode.is_map and set(vnode.value) == {"from", "to"}:
                lo = f.integer(vnode.get("from"), f"{where}.from", 0)
                hi = f.integer(vnode.get("to"), f"{where}.to", 0)
                if hi < lo:
                    f.err(vnode, where, f"empty range: to ({hi}) < from ({lo})")
                    continue
                out.append(_Values(key, vnode, integers=(lo, hi)))
            elif vnode.is_map and set(vnode.value) == {"uniform"}:
                lo, hi = f.pair(vnode.get("uniform"), f"{where}.uniform", (0.0, 0.0))
                if not hi > lo:
                    f.err(vnode, f"{where}.uniform", f"expected low < high, got [{lo:g}, {hi:g}]")
                    continue
                out.append(_Values(key, vnode, uniform=(lo, hi)))
            else:
                hint = (did_you_mean(next(iter(vnode.value)), ("from", "to", "uniform"))
                        if vnode.is_map and vnode.value else "")
                f.err(vnode, where, f"expected a list of values, {{from: A, to: B}} (integers) "
                      f"or {{uniform: [LOW, HIGH]}}, got {vnode.kind()}", hint)
        return out

    def grid(self, vary: list[_Values], node: Node) -> list[list[tuple[str, Node]]] | None:
        ranges = [v for v in vary if v.uniform is not None]
        for v in ranges:
            self.f.err(v.node, f"vary.{v.key}", "a uniform range can only be sampled",
                       "use mode: random, or give a list of values")
        if ranges:
            return None
        total = math.prod(v.size for v in vary)
        if total > MAX_RUNS:
            self.f.err(node, "vary", f"the grid has {total:,} runs, more than {MAX_RUNS:,}",
                       "vary fewer values, or use mode: random with a number of samples")
            return None
        return [[(v.key, v.value(k)) for v, k in zip(vary, combo, strict=True)]
                for combo in itertools.product(*(range(v.size) for v in vary))]

    def sample(self, vary: list[_Values], samples: int, seed: int,
               node: Node | None) -> list[list[tuple[str, Node]]] | None:
        rng = np.random.default_rng(seed)
        if samples > MAX_RUNS:
            self.f.err(node, "samples", f"{samples:,} samples, more than {MAX_RUNS:,} runs",
                       "draw fewer samples")
            return None
        if all(v.uniform is None for v in vary):
            size = math.prod(v.size for v in vary)
            if size < samples:
                self.f.err(node, "samples", f"{samples} samples of {size} distinct combinations",
                           "use mode: grid, or fewer samples")
                return None
        seen: set[str] = set()
        combos = []
        for _ in range(100 * samples):
            combo = []
            for v in vary:
                if v.uniform is not None:
                    combo.append((v.key, Node(float(rng.uniform(*v.uniform)), v.node.loc)))
                else:
                    combo.append((v.key, v.value(_draw(rng, v.size))))
            sig = json.dumps([[k, n.plain()] for k, n in combo])
            if sig not in seen:
                seen.add(sig)
                combos.append(combo)
            if len(combos) == samples:
                break
        return combos

    @staticmethod
    def every_value(vary: list[_Values],
                    combos: list[list[tuple[str, Node]]]) -> list[list[tuple[str, Node]]]:
        """Combinations that validate each listed value (and the ends of a range) of a random
        sweep, whatever the draw: the first drawn run with that one value changed."""
        if not combos:
            return []
        first = combos[0]
        drawn = json.dumps([[k, n.plain()] for k, n in first])
        seen, checks = {drawn}, []
        for i, v in enumerate(vary):
            if v.uniform is not None:
                values = [Node(x, v.node.loc) for x in v.uniform]
            elif v.integers is not None:
                values = [v.value(0), v.value(v.size - 1)]
            else:
                values = list(v.items)
            for node in values:
                combo = [*first[:i], (v.key, node), *first[i + 1:]]
                sig = json.dumps([[k, n.plain()] for k, n in combo])
                if sig not in seen:
                    seen.add(sig)
                    checks.append(combo)
        return checks

    def runs(self, base: Path, base_root: Node, text: str, fixed: list[tuple[str, Node]],
             combos: list[list[tuple[str, Node]]]) -> tuple[RunSpec, ...] | None:
        runs = []
        seen_diag: set[str] = set()
        fixed_plain = [[k, n.plain()] for k, n in fixed]
        for index, combo in enumerate(combos):
            out = Collector(str(base))
            root = base_root
            timeouts: list[tuple[str, Node]] = []
            for key, node in fixed + combo:
                if canonical(key).split(".")[0] == TIMEOUTS:
                    timeouts.append((canonical(key).split(".")[1], node))
                    continue
                root = set_key(root, key, self.protocol_value(key, node), out, key,
                               self.key_locs.get(key))
                if canonical(key) == "protocol" and not any(
                        canonical(k) == "estimators.strategy" for k, _ in fixed + combo):
                    implied = strategy_of(str(node.value))  # as `simulate --protocol` does
                    if implied:
                        root = set_key(root, "estimators.strategy", to_node(implied, node.loc),
                                       out, key)
            sc = scenario_from_node(root, base, out, check_lanes=False)
            proto = None if sc is None or out.has_errors else self.protocol(sc, out)
            tos = self.timeouts(timeouts, proto[0] if proto else None, out)
            for d in out.items:
                if str(d) not in seen_diag:
                    seen_diag.add(str(d))
                    self.out.items.append(d)
            if out.has_errors or sc is None or proto is None:
                continue
            params = tuple((k, n.plain()) for k, n in combo)
            key = hashlib.sha1(json.dumps([text, proto[1], fixed_plain, [list(p) for p in params]],
                                          sort_keys=True).encode()).hexdigest()[:12]
            runs.append(RunSpec(index, key, params, sc, proto[1], tos))
        return None if self.out.has_errors else tuple(runs)

    def protocol_value(self, key: str, node: Node) -> Node:
        """Protocol files named in the sweep file are relative to the sweep file."""
        v = node.value
        if canonical(key) == "protocol" and isinstance(v, str) and (
                "/" in v or v.endswith((".yaml", ".yml"))) and not Path(v).is_absolute():
            return Node(str((self.path.parent / v).resolve()), node.loc)
        return node

    def protocol(self, sc: Scenario, out: Collector) -> tuple[Protocol, str] | None:
        """The scenario's protocol, parsed once per file (its errors are located there)."""
        if sc.protocol_file not in self.protocols:
            pout = Collector(sc.protocol_file)
            text = ""
            try:
                text = read_input(sc.protocol_file, "a protocol file")
                proto, _ = parse_protocol_text(text, sc.protocol_file)
                self.protocols[sc.protocol_file] = (proto, text)
            except SpecError as exc:
                pout.items.extend(exc.diagnostics)
                self.protocols[sc.protocol_file] = None
            out.items.extend(pout.items)
        return self.protocols[sc.protocol_file]

    def timeouts(self, items: list[tuple[str, Node]], proto: Protocol | None,
                 out: Collector) -> tuple[tuple[str, float], ...]:
        f = Fields(out)
        found = []
        for state, node in items:
            value = f.number(node, f"timeouts.{state}", 1.0, positive=True)
            if proto is None:
                continue
            timed = sorted({s.name for t in proto.templates for s in t.states
                            if s.timeout is not None})
            if state not in timed:
                f.err(node, f"timeouts.{state}",
                      f"protocol '{proto.name}' has no state '{state}' with a timeout",
                      did_you_mean(state, timed) or f"states with a timeout: {', '.join(timed)}")
                continue
            found.append((state, value))
        self.f.numeric.extend(f.numeric)
        return tuple(found)


def _draw(rng: np.random.Generator, size: int) -> int:
    """A uniform integer in 0..size-1, also for sizes beyond int64 (Python integers)."""
    if size < 2**63:
        return int(rng.integers(size))
    return int.from_bytes(rng.bytes(size.bit_length() // 8 + 9), "little") % size


def with_params(sweep: Sweep, params: dict[str, int | float]) -> Sweep:
    """The sweep with the protocol parameters of `hybrid sweep --set` in every run (checked
    against each protocol once: a SpecError names a bad one); each run's key changes with them,
    so that a results table of other values is not taken for these."""
    if not params:
        return sweep
    checked: set[str] = set()
    runs = []
    for r in sweep.runs:
        if r.scenario.protocol_file not in checked:
            parse_protocol_text(r.protocol_text, r.scenario.protocol_file, params)
            checked.add(r.scenario.protocol_file)
        key = hashlib.sha1(json.dumps([r.key, sorted(params.items())]).encode()).hexdigest()[:12]
        runs.append(replace(r, key=key, scenario=replace(r.scenario,
                                                          params=tuple(params.items()))))
    return replace(sweep, runs=tuple(runs))


def apply_timeouts(proto: Protocol, timeouts: tuple[tuple[str, float], ...]) -> Protocol:
    """A copy of ``proto`` whose named states have the given timeouts (every template)."""
    if not timeouts:
        return proto
    new = dict(timeouts)
    templates = tuple(replace(t, states=tuple(
        replace(s, timeout=new[s.name]) if s.name in new and s.timeout is not None else s
        for s in t.states)) for t in proto.templates)
    return replace(proto, templates=templates)
