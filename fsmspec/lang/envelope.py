"""Timing envelopes: the bounds a protocol's discrete-time model assumes, read from a file.

Under `--time discrete` (docs/language.md, "Time") a protocol is proved for the timing it
declares: each input's `delay: [MIN, MAX]`, and messages that arrive within one tick (steps
take no time; a receive is urgent). A physical system has its own bounds (`hybrid envelope`
derives them from a scenario's physics). An *envelope file* states them, so that
`fsmspec check P --time discrete --envelope FILE` proves P under those bounds instead of the
declared ones. The format (docs/language.md, "Envelope files"), YAML or JSON:

    format: fsmspec-envelope     # required, this text
    version: 1                   # required, ENVELOPE_VERSION
    protocol: acs                # required, the protocol's name
    tick_s: 5                    # optional; when given, the protocol's tick
    latency_s: 8.81              # optional: the largest one-way latency of a FIFO message
    inputs:                      # optional: delay bounds [MIN, MAX] in seconds, by input;
      aligned: [0, 24.0]         # MAX null: unbounded (the input may never come)
    source: {...}                # optional, free: what the bounds were derived from

Inputs the file leaves out keep their declared delay. The derived bounds need not be whole
ticks: `apply_envelope` rounds them outward (MIN down, MAX up to a multiple of the tick), which
only adds behaviours, so a proof under the rounded bounds covers the exact ones. A latency
longer than the tick is beyond what discrete time represents: `latency_breach` says so, and a
check that holds is then inconclusive (`fsmspec.checks.api.check`).

The monitor of simulated runs (hybrid/comms/envelope.py) reads the declared bounds through
`declared_envelope`, the single place that says what the timed model assumes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from fsmspec.lang.model import MAX_TICKS, InputDelay, Protocol
from textio.errors import Collector, Diagnostic, Location, SpecError, did_you_mean
from textio.yamlload import Node, load_yaml, read_yaml_file, unknown_keys

ENVELOPE_FORMAT = "fsmspec-envelope"
ENVELOPE_VERSION = 1
ENVELOPE_KEYS = ("format", "version", "protocol", "tick_s", "latency_s", "inputs", "source")


@dataclass(frozen=True)
class TimingEnvelope:
    """Bounds for a protocol's timed model: per input (lo, hi) seconds (hi None: unbounded),
    the largest one-way latency of a FIFO message (None: not stated), and the tick."""

    protocol: str
    tick: float
    delays: tuple[tuple[str, float, float | None], ...]
    latency: float | None = None
    file: str = ""

    def delay(self, name: str) -> tuple[float, float | None] | None:
        return next(((lo, hi) for n, lo, hi in self.delays if n == name), None)


def declared_envelope(protocol: Protocol) -> TimingEnvelope | None:
    """What the discrete-time model of `protocol` assumes: its declared delays, and messages
    within one tick; None for a protocol without a `time:` section (nothing timed)."""
    if protocol.time is None:
        return None
    return TimingEnvelope(protocol.name, protocol.time.tick,
                          tuple((d.name, d.lo, d.hi) for d in protocol.delays),
                          protocol.time.tick, protocol.file)


def latency_breach(protocol: Protocol, env: TimingEnvelope) -> str | None:
    """Why `env`'s latency is beyond `protocol`'s discrete time (None when it is not)."""
    if protocol.time is None or env.latency is None:
        return None
    tick = protocol.time.tick
    if env.latency <= tick * (1 + 1e-9):
        return None
    return (f"the envelope's message latency {env.latency:g} s is longer than the tick "
            f"{tick:g} s: discrete time delivers a message within one tick, so the check does "
            "not cover this latency")


def apply_envelope(protocol: Protocol, env: TimingEnvelope) -> Protocol:
    """`protocol` with its input delays replaced by `env`'s, rounded outward to whole ticks
    (an unbounded input loses its delay: it may happen at any time, or never)."""
    if protocol.time is None:
        raise ValueError("an envelope applies to a protocol with a 'time:' section")
    tick = protocol.time.tick
    old = {d.name: d for d in protocol.delays}
    names = [n for n in protocol.inputs if n in old or env.delay(n) is not None]
    delays = []
    for name in names:
        bounds = env.delay(name)
        if bounds is None:
            delays.append(old[name])
            continue
        lo, hi = bounds
        if hi is None or hi / tick > MAX_TICKS:  # beyond the clocks: as unbounded (sound)
            continue
        loc = old[name].loc if name in old else None
        delays.append(InputDelay(name, _round(lo, tick, math.floor),
                                 _round(hi, tick, math.ceil), loc))
    return replace(protocol, delays=tuple(delays))


def _round(seconds: float, tick: float, how) -> float:
    """`seconds` to a whole number of ticks (float noise first: 15.000000001 is 15)."""
    q = seconds / tick
    n = round(q)
    return (n if abs(q - n) <= 1e-9 * max(1.0, abs(q)) else how(q)) * tick


# ---- reading -------------------------------------------------------------------------------
def load_envelope(path: str | Path, protocol: Protocol) -> TimingEnvelope:
    """Read an envelope file for `protocol`; raises SpecError with every located error."""
    out = Collector(str(path))
    root = read_yaml_file(path, out, "an envelope file")
    return _finish(root, out, str(path), protocol)


def parse_envelope_text(text: str, protocol: Protocol, file: str = "<string>"
                        ) -> TimingEnvelope:
    """Parse an envelope document from a string (see `load_envelope`)."""
    out = Collector(file)
    return _finish(load_yaml(text, file, out), out, file, protocol)


def _finish(root: Node | None, out: Collector, file: str, protocol: Protocol
            ) -> TimingEnvelope:
    env = None if root is None else _read(root, out, file, protocol)
    out.raise_if_errors()
    if env is None:  # pragma: no cover - every None path reports why
        raise SpecError([Diagnostic("error", Location(file, 1, 1), "", "not an envelope")])
    return env


def _seconds(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) \
        and v >= 0


def _read(root: Node, out: Collector, file: str, protocol: Protocol) -> TimingEnvelope | None:
    if not root.is_map:
        out.error(root.loc, "", f"expected a mapping (an envelope document), got {root.kind()}",
                  f"format: {ENVELOPE_FORMAT}, version: {ENVELOPE_VERSION}, protocol: NAME")
        return None
    unknown_keys(root, ENVELOPE_KEYS, "", out)
    ok = True
    for key, want in (("format", ENVELOPE_FORMAT), ("version", ENVELOPE_VERSION),
                      ("protocol", protocol.name)):
        node = root.get(key)
        if node is None:
            out.error(root.loc, key, f"missing key '{key}'", f"expected {key}: {want}")
            ok = False
        elif node.value != want or isinstance(node.value, bool):
            what = {"format": "an envelope file says",
                    "version": f"this fsmspec reads envelope version {ENVELOPE_VERSION}, so",
                    "protocol": f"{protocol.file or 'the protocol'} is protocol "
                                f"'{protocol.name}', so"}[key]
            out.error(node.loc, key, f"expected {key}: {want}, got {node.show()}",
                      f"{what} {key}: {want}")
            ok = False
    if protocol.time is None:
        out.error(root.loc, "", f"protocol '{protocol.name}' has no 'time:' section: an "
                  "envelope bounds a discrete-time model", "add time: {tick: SECONDS}")
        return None
    tick = protocol.time.tick
    t = root.get("tick_s")
    if t is not None and (not _seconds(t.value) or abs(t.value - tick) > 1e-9 * tick):
        out.error(t.loc, "tick_s", f"expected the protocol's tick {tick:g}, got {t.show()}",
                  "the envelope was derived for another tick: derive it again")
        ok = False
    latency = None
    lat = root.get("latency_s")
    if lat is not None and lat.value is not None:
        if not _seconds(lat.value):
            out.error(lat.loc, "latency_s", f"expected a number of seconds >= 0, got "
                      f"{lat.show()}")
            ok = False
        else:
            latency = float(lat.value)
    delays = _inputs(root.get("inputs"), out, protocol)
    if root.get("source") is not None and not root.get("source").is_map:  # type: ignore
        out.error(root.get("source").loc, "source",  # type: ignore[union-attr]
                  f"expected a mapping, got {root.get('source').kind()}")  # type: ignore
        ok = False
    if not ok or delays is None:
        return None
    return TimingEnvelope(protocol.name, tick, delays, latency, file)


def _inputs(node: Node | None, out: Collector, protocol: Protocol
            ) -> tuple[tuple[str, float, float | None], ...] | None:
    if node is None or node.value is None:
        return ()
    if not node.is_map:
        out.error(node.loc, "inputs", f"expected a mapping INPUT: [MIN, MAX], got {node.kind()}")
        return None
    delays: list[tuple[str, float, float | None]] = []
    ok = True
    for name, item in node.value.items():
        path = f"inputs.{name}"
        where = (node.key_locs or {}).get(name, item.loc)
        if name not in protocol.inputs:
            out.error(where, path, f"protocol '{protocol.name}' has no input '{name}'",
                      did_you_mean(name, protocol.inputs)
                      or f"its inputs: {', '.join(protocol.inputs) or 'none'}")
            ok = False
            continue
        v = item.value
        good = item.is_seq and len(v) == 2 and _seconds(v[0].value) and (
            v[1].value is None or _seconds(v[1].value))
        if not good:
            bad = next((x for x in v if not (_seconds(x.value) or x is v[-1] and x.value is None)),
                       item) if item.is_seq and len(v) == 2 else item
            out.error(bad.loc, path, f"expected [MIN, MAX] in seconds with 0 <= MIN <= MAX "
                      f"(MAX null: unbounded), got {bad.show()}", "e.g. aligned: [0, 24.5]")
            ok = False
            continue
        lo = float(v[0].value)
        hi = None if v[1].value is None else float(v[1].value)
        if hi is not None and hi < lo:
            out.error(v[1].loc, path + "[1]", f"expected MAX >= MIN, got [{lo:g}, {hi:g}]")
            ok = False
            continue
        tick = protocol.time.tick if protocol.time is not None else 1.0
        far = next((k for k, x in enumerate((lo, hi)) if x is not None
                    and x / tick > MAX_TICKS), None)
        if far is not None:
            out.error(v[far].loc, f"{path}[{far}]", f"{(lo, hi)[far]:g} s is more than "
                      f"{MAX_TICKS:,} ticks (the tick is {tick:g} s)",
                      "write MAX null for an input that may never come")
            ok = False
            continue
        delays.append((name, lo, hi))
    return tuple(delays) if ok else None


# ---- writing -------------------------------------------------------------------------------
def envelope_text(protocol: Protocol, delays: dict[str, tuple[float, float | None]],
                  latency: float | None, source: dict | None = None,
                  comment: str = "") -> str:
    """An envelope document for `protocol` (YAML, readable by `load_envelope`); `comment`
    lines go first, as YAML comments."""
    import yaml

    if protocol.time is None:
        raise ValueError("an envelope bounds a protocol with a 'time:' section")
    doc: dict = {"format": ENVELOPE_FORMAT, "version": ENVELOPE_VERSION,
                 "protocol": protocol.name, "tick_s": protocol.time.tick,
                 "latency_s": None if latency is None else round(latency, 6),
                 "inputs": {k: [round(lo, 6), None if hi is None else round(hi, 6)]
                            for k, (lo, hi) in delays.items()}}
    head = "".join(f"# {line}\n" for line in comment.splitlines())
    tail = yaml.safe_dump({"source": source}, sort_keys=False) if source else ""
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None) + tail
