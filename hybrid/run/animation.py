"""animation.html: one self-contained page that plays a run (no network, no server).

The page (template hybrid/data/animation.template.html, plain JavaScript on a canvas) draws
the lanes, each vehicle with its heading and trail, the optical modem's beam cone (turning while
the modem is held for a search), acoustic packets as rings from the sender (lost ones marked
red, and crossed at the addressee when they are lost), a line for each optical link while both
modems are aligned and for a moment after each optical exchange, per vehicle the state of each
protocol machine and its estimate errors against th, and a timeline (play/pause, speed, scrubber,
the protocol steps as ticks that jump there). ``#t=SECONDS`` in the address opens it paused at
that time; ``#t=...&play=1`` plays from there. It reports what it shows in the element
``#status`` (``data-t``, ``data-frame``, ``data-errors``), which the browser test reads.

Size budget: the samples are decimated to at most ``MAX_NUMBERS`` numbers (frames × (4 ×
vehicles + 2 × links)), rounded to cm and mrad, so a page stays under about 2 MB (the 600 s
example: 6,001 frames of 18 values, 0.75 MB); events are all kept.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hybrid.comms.channels import link_up
from hybrid.comms.monitor import describe_step
from hybrid.run.simulate import MODEM, SimResult
from hybrid.run.writes import writing
from hybrid.team.formation import Z_SN

TEMPLATE = Path(__file__).resolve().parents[1] / "data" / "animation.template.html"
ANIMATION_FILE = "animation.html"
MAX_NUMBERS = 250_000  # sample values embedded (the decimation's budget)
PACKET_SHOW_S = 1.5  # seconds of run time a packet's ring is drawn (sound itself is faster)
LINK_SHOW_S = 2.0  # seconds an optical exchange stays drawn (the alignment itself is brief)


def frame_numbers(res: SimResult) -> int:
    """Sample values the page embeds per frame: x, y, psi, theta per vehicle, an estimate
    error per link and direction."""
    return 4 * res.scenario.n + 2 * res.scenario.graph.number_of_edges()


def _frames(res: SimResult) -> np.ndarray:
    """Indices of the samples the page shows: evenly decimated, the last one kept."""
    m, n = res.X.shape[:2]
    stride = max(1, math.ceil(m * frame_numbers(res) / MAX_NUMBERS))
    idx = np.arange(0, m, stride)
    if m and idx[-1] != m - 1:
        idx = np.append(idx, m - 1)
    return idx


def _rounded(a: np.ndarray, scale: float) -> list:
    """Rows of ``a`` (flattened after the first axis) rounded to 1/scale, nan as null."""
    r = np.round(np.asarray(a, dtype=float) * scale) / scale
    r = r.reshape(r.shape[0], int(np.prod(r.shape[1:])))  # no samples: (0, k)
    finite = np.isfinite(r)
    if finite.all():
        return r.tolist()
    o = r.astype(object)
    o[~finite] = None
    return o.tolist()


def _packets(res: SimResult, fifo: set[str]) -> list[dict]:
    """Every acoustic message sent, and whether (and when) it was lost."""
    sent: list[dict] = []
    for a in res.applied:
        for msg in a.step.sent:
            if msg.channel in fifo:
                sent.append({"t": round(a.time, 3), "src": msg.src, "dst": msg.dst,
                             "signal": msg.signal, "lost": None})
        lost = a.step.lost
        if lost is not None:
            for p in sent:
                if p["lost"] is None and (p["src"], p["dst"], p["signal"]) == (
                        lost.src, lost.dst, lost.signal):
                    p["lost"] = round(a.time, 3)
                    break
    return sent


def _holders(res: SimResult) -> list[list]:
    """[t, vehicle, peer]: from t the vehicle's modem is held for the link to peer (-1: free)."""
    net = res.net
    if MODEM not in net.protocol.resources:  # type: ignore[attr-defined]
        return []
    out, now = [], [-1] * res.scenario.n
    for a in res.applied:
        for v in range(res.scenario.n):
            o = net.owner(a.after, v, MODEM)  # type: ignore[attr-defined]
            peer = -1 if o is None or net.machines[o].peer is None else \
                int(net.machines[o].peer)  # type: ignore[attr-defined]
            if peer != now[v]:
                now[v] = peer
                out.append([round(a.time, 3), v, peer])
    return out


def _links(res: SimResult, idx: np.ndarray, holders: list[list]) -> list[list]:
    """[t0, t1, i, j]: intervals (over the shown frames) with both modems aligned."""
    n, o = res.scenario.n, res.scenario.optical
    t = res.t[idx]
    holder = np.full((len(idx), n), -1)
    for when, v, peer in holders:
        holder[t >= when - 1e-9, v] = peer
    out: list[list] = []
    open_: dict[tuple[int, int], float] = {}
    for r, k in enumerate(idx):
        X, th = res.X[k], res.theta[k]
        up = set()
        for i in range(n):
            j = int(holder[r, i])
            if j > i and holder[r, j] == i and link_up(
                    X[i, 0], X[i, 1], X[i, 2], th[i], X[j, 0], X[j, 1], X[j, 2], th[j],
                    o.range_max, o.half_aperture):
                up.add((i, j))
        for pair in up - open_.keys():
            open_[pair] = float(t[r])
        for pair in set(open_) - up:
            out.append([round(open_.pop(pair), 3), round(float(t[r]), 3), *pair])
    end = float(t[-1]) if len(t) else 0.0
    out += [[round(t0, 3), round(end, 3), *pair] for pair, t0 in open_.items()]
    return sorted(out)


def _exchanges(res: SimResult, rendezvous: set[str]) -> list[list]:
    """[t, i, j]: an optical message from i to j (the modems were aligned then)."""
    return [[round(a.time, 3), m.src, m.dst] for a in res.applied for m in a.step.sent
            if m.channel in rendezvous]


def animation_data(res: SimResult, extra: dict | None = None) -> dict:
    """What the page plays, as JSON-ready data (decimated samples, all events)."""
    sc, net = res.scenario, res.net
    K = sc.consensus.K_sn
    idx = _frames(res)
    X = res.X[idx]
    S = res.Z[idx][:, :, Z_SN]
    pairs = [(int(i), int(j)) for a, b in sc.graph.edges for i, j in ((a, b), (b, a))]
    rows = np.array([i for i, _ in pairs], dtype=int)
    cols = np.array([j for _, j in pairs], dtype=int)
    # err[r, k]: vehicle i's estimate of vehicle j's position minus the truth [m], (i, j) = pairs[k]
    err = K * (res.est[idx][:, rows, cols] - S[:, cols]) if pairs else np.zeros((len(idx), 0))
    machines = [{"name": m.full_name, "vehicle": m.vehicle, "peer": m.peer,
                 "initial": m.template.initial.name}
                for m in net.machines]  # type: ignore[attr-defined]
    moves, events = [], []
    for a in res.applied:
        for mv in a.step.moves:
            if mv.src != mv.dst:
                moves.append([round(a.time, 3), mv.machine, mv.dst])
        events.append({"t": round(a.time, 3), "i": a.index, "text": describe_step(net, a.step),
                       "kind": a.step.input or a.step.cause})
    fifo = {c.name for c in net.channels if c.kind == "fifo"}  # type: ignore[attr-defined]
    rendezvous = {c.name for c in net.channels  # type: ignore[attr-defined]
                  if c.kind == "rendezvous"}
    holders = _holders(res)
    rep = (extra or {}).get("replay")
    forced = [] if rep is None else [s["index"] for s in rep["steps"] if s["how"] == "forced"]
    return {
        "title": f"{sc.name}: {Path(sc.protocol_file).stem}, {sc.strategy.upper()}, "
                 f"th = {sc.th:g}, seed {sc.seed}" + ("" if rep is None else
                 f"; replay of {Path(rep['trace']).name} ({rep['property']})"),
        "names": [v.name for v in sc.vehicles],
        "lanes": [_rounded(lane.sample(240), 100) for lane in sc.lanes()],
        "t": [round(float(v), 3) for v in res.t[idx]],
        "x": _rounded(X[:, :, 0], 100), "y": _rounded(X[:, :, 1], 100),
        "psi": _rounded(X[:, :, 2], 1000), "theta": _rounded(res.theta[idx], 1000),
        "pairs": [list(p) for p in pairs], "err": _rounded(err, 100),
        "th_m": sc.th * K,
        "half_aperture": sc.optical.half_aperture, "beam_m": min(sc.optical.range_max, 25.0),
        "packet_show_s": PACKET_SHOW_S,
        "machines": machines, "moves": moves, "events": events, "forced": forced,
        "packets": _packets(res, fifo), "holders": holders, "links": _links(res, idx, holders),
        "exchanges": _exchanges(res, rendezvous), "link_show_s": LINK_SHOW_S,
        "edges": [list(e) for e in sc.graph.edges],
        "stuck": {str(m): round(since, 3) for m, since in res.blocked.items()},
        "violation": None if res.violation is None else res.violation.time,
    }


def animation_html(res: SimResult, extra: dict | None = None) -> str:
    """The page: the template with the run's data in it."""
    data = json.dumps(animation_data(res, extra), separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")  # no "</script>" inside the script
    return TEMPLATE.read_text(encoding="utf-8").replace("/*RUN_DATA*/null", data)


def write_animation(res: SimResult, path: Path, extra: dict | None = None) -> None:
    """Write animation.html (``extra``: a replay's summary marks its forced steps)."""
    text = animation_html(res, extra)
    with writing(path):
        path.write_text(text, encoding="utf-8")
