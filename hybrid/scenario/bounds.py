"""The verified envelope of a scenario: the timing bounds its physics gives (docs/model.md §8.2).

`fsmspec check --time discrete` proves a protocol under its declared timing: each input's delay,
messages within one tick, its timeouts. :func:`derive_envelope` derives, from a scenario's
channels, modems, estimators and formation, the bounds that timing stands for:

* ``aligned`` (the optical search): from 0 (the modems may point at each other already) to
  the worst case of the search the simulator runs (§7.2): both modems turn at most half a
  revolution, then the initiator, whose beam-position scan runs since its request at an
  unknown phase, reaches every position it needs within one cycle of m positions and dwells
  there a whole ``dwell``; the positions it needs are those within the largest pointing error
  the estimators allow, and in each of them the responder's sweep must pass over it within
  the dwell left after the modem has turned there. Unbounded (``None``) when the error is
  beyond the search arc, a dwell is too short, or the spread beyond the optical range.
* the pointing error: a link triggers when the self-estimator error reaches th, so a
  neighbour's estimate is at most th·K_sn metres of reference path from the truth, at most
  that times the largest lane-to-reference length ratio along the lane; seen from the closest
  neighbour lane (|offset difference| metres away) that is asin(chord / distance). With
  navigation on (docs/model.md §2.1) the chord grows by three standard deviations of the
  filter's radial position error at each end, and the angle by three of its heading error.
* the acoustic one-way latency at the formation's largest spread: the back-off cap, the
  packet's duration and the propagation d / c.
* other inputs: as declared.

The result is data (:class:`DerivedEnvelope`): rows of derived beside declared values, the
verdict, and the envelope file (``fsmspec.lang.envelope``'s format, written with its writer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fsmspec.lang.envelope import TimingEnvelope, declared_envelope, envelope_text
from fsmspec.lang.model import Protocol, Send
from hybrid.scenario.loader import Scenario
from hybrid.vehicle.navigation import Navigation
from hybrid.vehicle.paths import SRS
from textio.errors import Diagnostic, Location, SpecError

SEARCH_INPUT = "aligned"


@dataclass(frozen=True)
class Row:
    """One bound: what, derived, declared (seconds; None: unbounded or not stated), whether
    the declared timing respects the derived one, and how it was derived."""

    what: str
    derived: str
    declared: str
    ok: bool
    how: str


@dataclass(frozen=True)
class DerivedEnvelope:
    """A scenario's envelope for its protocol: the rows, the bounds, the verdict."""

    scenario: str
    protocol: Protocol
    delays: dict[str, tuple[float, float | None]]
    latency: float
    rows: tuple[Row, ...]
    source: dict

    @property
    def covered(self) -> bool:
        """Whether the declared timing covers every derived bound."""
        return all(r.ok for r in self.rows)

    def envelope(self) -> TimingEnvelope:
        """The bounds as fsmspec reads them (`fsmspec.check(..., envelope=)`)."""
        assert self.protocol.time is not None
        return TimingEnvelope(self.protocol.name, self.protocol.time.tick,
                              tuple((k, lo, hi) for k, (lo, hi) in self.delays.items()),
                              self.latency)

    def document(self) -> str:
        """The envelope file's text (format fsmspec-envelope, version 1)."""
        return envelope_text(self.protocol, self.delays, self.latency, self.source,
                             f"the timing envelope of scenario {self.scenario} for protocol "
                             f"{self.protocol.name}, derived by `hybrid envelope`\n"
                             f"check under it: fsmspec check PROTOCOL --time discrete "
                             f"--envelope FILE")

    def table(self) -> str:
        """The readable report: one line per bound, then the verdict."""
        w = max(len(r.what) for r in self.rows)
        lines = [f"scenario {self.scenario}, protocol {self.protocol.name}",
                 f"  {'bound':<{w}}  {'derived':>12}  {'declared':>12}       how"]
        for r in self.rows:
            lines.append(f"  {r.what:<{w}}  {r.derived:>12}  {r.declared:>12}  "
                         f"{'ok  ' if r.ok else 'OUT '}  {r.how}")
        out = [r.what for r in self.rows if not r.ok]
        lines.append("verdict: the declared timing covers this physics" if not out else
                     f"verdict: OUTSIDE — the declared timing does not cover: {', '.join(out)};"
                     " check the protocol under the derived bounds with fsmspec check "
                     "--time discrete --envelope FILE")
        return "\n".join(lines)


def _s(v: float | None) -> str:
    return "unbounded" if v is None else f"{v:.2f} s"


def _range(lo: float, hi: float | None) -> str:
    return f"{lo:.1f}–{'∞' if hi is None else f'{hi:.1f}'} s"


def pointing_error(sc: Scenario) -> tuple[float, float, float]:
    """(largest pointing error [rad], the along-lane chord [m], the closest lane distance
    [m]) the estimators and threshold allow (module doc)."""
    scale = max(float((1.0 / lane.segments[:, SRS]).max()) for lane in sc.lanes())
    chord = sc.th * sc.consensus.K_sn * scale
    heading = 0.0
    if sc.navigation is not None:  # 3 sigma of each end's position, and of its own heading
        pos, heading = navigation_3sigma(sc.navigation)
        chord += 2.0 * pos
    near = min((abs(sc.vehicles[i].offset - sc.vehicles[j].offset) for i, j in sc.graph.edges),
               default=math.inf)
    err = min(math.pi, math.asin(chord / near) + heading) if chord < near else math.pi
    return err, chord, near


def navigation_3sigma(nav: Navigation) -> tuple[float, float]:
    """Three standard deviations of the filter's radial position error [m] and heading error
    [rad] just before a fix, at steady state (docs/model.md §2.1: P = (P + qT) R / (P + qT + R)
    after a fix, P + qT before the next)."""
    def prior(q: float, rate: float, r: float) -> float:
        qt = q / rate
        return (-qt + math.sqrt(qt * qt + 4.0 * qt * r)) / 2.0 + qt
    p = prior(nav.position_walk, nav.gnss_rate, nav.gnss_sigma ** 2)
    h = prior(nav.heading_walk, nav.ahrs_rate, nav.heading_sigma ** 2)
    return 3.0 * math.sqrt(2.0 * p), 3.0 * math.sqrt(h)


def spread(sc: Scenario) -> float:
    """The formation's largest spread between linked vehicles [m]: lane offsets apart, plus
    an along-track allowance (the start offsets or th·K_sn, the larger) along the longest
    lane ratio."""
    scale = max(float((1.0 / lane.segments[:, SRS]).max()) for lane in sc.lanes())
    starts = [v.s0 for v in sc.vehicles]
    along = max(sc.th * sc.consensus.K_sn, max(starts) - min(starts)) * scale
    return max((abs(sc.vehicles[i].offset - sc.vehicles[j].offset) + along
                for i, j in sc.graph.edges), default=0.0)


def acoustic_latency(sc: Scenario) -> tuple[float, dict]:
    """The largest one-way latency of an acoustic message [s] and its parts."""
    d = spread(sc)
    parts = {"backoff_cap_s": sc.backoff_max,
             "packet_s": sc.acoustic.packet_duration(sc.packet_bits),
             "propagation_s": sc.acoustic.propagation_delay(d), "spread_m": d}
    return parts["backoff_cap_s"] + parts["packet_s"] + parts["propagation_s"], parts


def search_bound(sc: Scenario, err: float) -> tuple[float | None, str]:
    """The worst-case time from the start of a search to ``aligned`` [s] (None: unbounded),
    and why."""
    o = sc.optical
    w, a, arc, dwell = o.rotation_rate, o.aperture, o.search_arc, sc.dwell
    offsets = [float(x) for x in o.beam_offsets()]
    if spread(sc) > o.range_max:
        return None, f"the spread {spread(sc):.0f} m is beyond the optical range"
    if err > 0.5 * arc + 0.5 * a:
        return None, (f"pointing error {math.degrees(err):.0f}° is beyond the responder's "
                      f"sweep of ±{math.degrees(0.5 * arc):.0f}°")
    needed = [k for k, off in enumerate(offsets) if abs(off) - 0.5 * a < err]
    if max(abs(x) for x in offsets) + 0.5 * a < err:
        return None, (f"pointing error {math.degrees(err):.0f}° is beyond the initiator's beam "
                      "positions")
    gap = (arc + 2.0 * min(err, 0.5 * arc) - a) / w  # the sweep's longest miss
    for k in needed:
        turn = abs(offsets[k] - offsets[k - 1]) / w  # from the position before, cyclically
        if dwell - turn < gap:
            return None, (f"dwell {dwell:.2f} s minus the turn to beam position "
                          f"{math.degrees(offsets[k]):+.0f}° ({turn:.2f} s) is shorter than the "
                          f"responder's sweep leaves it uncovered ({gap:.2f} s)")
    hi = math.pi / w + (len(offsets) + 1) * dwell
    return hi, (f"turn {math.pi / w:.1f} s + ({len(offsets)} positions + 1) × dwell "
                f"{dwell:.2f} s; error {math.degrees(err):.0f}° needs {len(needed)} position"
                f"{'s' if len(needed) != 1 else ''}")


def derive_envelope(scenario: Scenario, protocol: Protocol | None = None) -> DerivedEnvelope:
    """The bounds `protocol` (default: the scenario's) assumes, derived from the scenario's
    physics, beside the declared ones (module doc); SpecError for an untimed protocol."""
    sc = scenario
    p = sc.protocol() if protocol is None else protocol
    declared = declared_envelope(p)
    if declared is None:
        raise SpecError([Diagnostic("error", Location(p.file or "<protocol>", 1, 1), "time",
                                    f"protocol '{p.name}' declares no 'time:' section: it "
                                    "assumes no timing, there is no envelope to derive",
                                    "add time: {tick: SECONDS} and input delays")])
    tick = declared.tick
    err, chord, near = pointing_error(sc)
    latency, lat_parts = acoustic_latency(sc)
    rows: list[Row] = []
    delays: dict[str, tuple[float, float | None]] = {}
    for name in p.inputs:
        dec = declared.delay(name)
        if name == SEARCH_INPUT:
            hi, how = search_bound(sc, err)
            delays[name] = (0.0, hi)
            ok = dec is not None and dec[0] <= 0.0 and hi is not None and dec[1] is not None \
                and hi <= dec[1] + 1e-9
            rows.append(Row(f"input {name}", _range(0.0, hi),
                            "any time" if dec is None else _range(*dec), ok, how))
        elif dec is not None:
            delays[name] = dec
            rows.append(Row(f"input {name}", _range(*dec), _range(*dec), True, "as declared"))
    rows.append(Row("acoustic latency", _s(latency), f"≤ tick {tick:g} s", latency <= tick,
                    f"back-off cap {lat_parts['backoff_cap_s']:g} s + packet "
                    f"{lat_parts['packet_s']:g} s + {lat_parts['spread_m']:.1f} m / c"))
    rows += timeout_rows(p, delays, latency)
    source = {"scenario": sc.name,
              "pointing_error_deg": round(math.degrees(err), 3),
              "estimate_chord_m": round(chord, 4), "closest_lane_m": near,
              **{k: round(v, 6) for k, v in lat_parts.items()},
              "rotation_rate_deg_s": round(math.degrees(sc.optical.rotation_rate), 6),
              "aperture_deg": round(math.degrees(sc.optical.aperture), 6),
              "search_arc_deg": round(math.degrees(sc.optical.search_arc), 6),
              "dwell_s": round(sc.dwell, 6), "covered": all(r.ok for r in rows)}
    return DerivedEnvelope(sc.name, p, delays, latency, tuple(rows), source)


def timeout_rows(p: Protocol, delays: dict[str, tuple[float, float | None]],
                 latency: float) -> list[Row]:
    """Per timed state, what its timer must outlast: a delayed input it awaits (its derived
    MAX), and, in a state entered by an acoustic (FIFO) send that awaits a receive, the
    message and its answer (2 × latency). A rule of thumb; the check decides."""
    fifo = {c.name for c in p.channels if c.kind == "fifo"}
    rows = []
    for t in p.templates:
        for s in t.states:
            if s.timeout is None:
                continue
            need, why = 0.0, []
            out = [tr for tr in t.transitions if tr.src == s.name and tr.dst != s.name]
            entered_by_send = any(
                tr.dst == s.name and tr.src != s.name and any(
                    isinstance(a, Send) and a.channel in fifo for a in tr.actions)
                for tr in t.transitions)
            for tr in out:
                k = tr.trigger
                if k.kind == "input" and k.name in delays:
                    hi = delays[k.name][1]
                    need = math.inf if hi is None else max(need, hi)
                    why.append(f"{k.name} by {_s(hi)}")
                elif k.kind == "receive" and entered_by_send and 2 * latency > need:
                    need = 2 * latency
                    why.append(f"an answer to its send: 2 × {latency:.2f} s")
            if why:
                rows.append(Row(f"timeout {t.name}.{s.name}", "≥ " + (
                    "∞" if math.isinf(need) else f"{need:.2f} s"), f"{s.timeout:g} s",
                    s.timeout >= need, "; ".join(dict.fromkeys(why))))
    return rows


def write_envelope(derived: DerivedEnvelope, path: str | Path) -> None:
    """Write the envelope file (`textio.outfiles.write_file`: whole or not at all)."""
    from textio.outfiles import write_file

    write_file(path, derived.document().encode("utf-8"))
