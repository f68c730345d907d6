"""Run folder: timeseries.csv (tidy, one row per sample and vehicle), events.jsonl, metrics.json.

Column meanings are documented in docs/scenarios.md ("Outputs"). Numbers are written with
``repr``-exact formatting so that two runs with the same seed give byte-identical files.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from fsmspec.semantics.network import Step
from hybrid.comms.envelope import Envelope
from hybrid.comms.runtime import Applied
from hybrid.run.simulate import SimResult
from hybrid.run.writes import writing
from hybrid.team.formation import Z_FPS, Z_FSB, Z_PSIREF, Z_S, Z_SN, Z_UREF, Z_YE, Z_YINT

PLOT_FILES = ("trajectories.png", "path_parameters.png", "u_ref.png", "links.png",
              "modem_angles.png")  # what hybrid.run.plots.plot_run draws into plots/
RUN_FILES = ("timeseries.csv", "events.jsonl", "metrics.json", "violation.json",
             "animation.html")  # the last: hybrid.run.animation
BASE_COLUMNS = ("t", "vehicle", "x", "y", "psi", "u", "v", "r", "s", "S", "y_e", "y_int",
                "psi_ref", "u_ref", "F_ps", "F_sb", "theta")


CURRENT_COLUMNS = ("current_north", "current_east")  # only when the current varies
NAV_COLUMNS = ("x_hat", "y_hat", "psi_hat", "u_hat", "v_hat", "r_hat")  # with navigation on


def timeseries_columns(n: int, varying_current: bool = False,
                       navigation: bool = False) -> list[str]:
    return (list(BASE_COLUMNS) + [f"est_{j}" for j in range(n)] + [f"own_{j}" for j in range(n)]
            + list(CURRENT_COLUMNS if varying_current else ())
            + list(NAV_COLUMNS if navigation else ()))


def timeseries_array(res: SimResult) -> np.ndarray:
    """(samples * n, columns) in the order of :func:`timeseries_columns`."""
    m, n = res.X.shape[:2]
    Z = res.Z
    cols = [np.repeat(res.t, n), np.tile(np.arange(n, dtype=float), m)]
    cols += [res.X[:, :, k].ravel() for k in range(6)]
    cols += [Z[:, :, k].ravel() for k in (Z_S, Z_SN, Z_YE, Z_YINT, Z_PSIREF, Z_UREF, Z_FPS,
                                          Z_FSB)]
    cols.append(res.theta.ravel())
    cols += [res.est[:, :, j].ravel() for j in range(n)]
    cols += [res.own[:, :, j].ravel() for j in range(n)]
    if res.current is not None:
        cols += [np.repeat(res.current[:, c], n) for c in range(2)]
    if res.nav is not None:
        cols += [res.nav[:, :, k].ravel() for k in range(6)]
    return np.column_stack(cols)


def write_timeseries(res: SimResult, path: Path) -> None:
    data = timeseries_array(res)
    header = ",".join(timeseries_columns(res.X.shape[1], res.current is not None,
                                         res.nav is not None))
    fmt = ["%.2f", "%d"] + ["%.9g"] * (data.shape[1] - 2)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt=fmt)


def event_records(res: SimResult) -> list[dict]:
    """One record per machine move (or per lost message) of every applied step, and after a
    step one per envelope violation found at it (``trigger`` "envelope"; those found at the end
    of the run come last, with ``step`` null)."""
    net = res.net
    out: list[dict] = []
    outside: dict[int, list[dict]] = {}
    for v in [] if res.envelope is None else res.envelope.violations:
        outside.setdefault(v.step, []).append(v.as_record())
    for a in res.applied:
        out += _step_records(net, a)
        out += outside.get(a.index, [])
    return out + outside.get(-1, [])  # found at the end of the run


def _step_records(net: object, a: Applied) -> list[dict]:
    """The records of one applied step: its machine moves, or its lost message."""
    st: Step = a.step
    if st.kind == "loss" and st.lost is not None:
        msg = st.lost
        return [{"t": round(a.time, 6), "step": a.index, "vehicle": msg.dst,
                 "machine": None, "from": None, "to": None, "trigger": "loss",
                 "message": f"lost {msg.signal} {msg.src}->{msg.dst} via {msg.channel}"}]
    out = []
    for k, mv in enumerate(st.moves):
        mach = net.machines[mv.machine]  # type: ignore[attr-defined]
        if k == 0:
            trigger = st.input if st.cause == "input" else st.cause
            if st.cause == "receive":
                trigger = f"?{st.received[0].signal}"
        else:
            trigger = f"?{st.received[-1].signal}"
        msgs = [f"sent {m.signal} {m.src}->{m.dst} via {m.channel}" for m in st.sent
                if m.src == mach.vehicle]
        msgs += [f"received {m.signal} {m.src}->{m.dst} via {m.channel}"
                 for m in st.received if m.dst == mach.vehicle]
        out.append({"t": round(a.time, 6), "step": a.index, "vehicle": mach.vehicle,
                    "machine": mach.full_name, "from": mv.src, "to": mv.dst,
                    "trigger": trigger, "message": "; ".join(msgs) or None})
    return out


def _stats(x: np.ndarray) -> dict:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"rms": None, "max": None}
    return {"rms": float(np.sqrt(np.mean(x * x))), "max": float(np.max(np.abs(x)))}


def metrics(res: SimResult) -> dict:
    """Formation, path-following, communication and estimator figures of one run."""
    sc = res.scenario
    K_sn = sc.consensus.K_sn
    after = res.t >= sc.converged_after
    S = res.Z[:, :, Z_SN]
    dev = K_sn * (S - S.mean(axis=1, keepdims=True))  # along-path deviation from the mean [m]
    spread = K_sn * (S.max(axis=1) - S.min(axis=1))
    true = S[:, None, :]
    est_err = K_sn * (res.est - true)
    own_err = K_sn * (res.own - S[:, :, None])
    n = sc.n
    per_vehicle = []
    for i in range(n):
        per_vehicle.append({
            "name": sc.vehicles[i].name,
            "cross_track_m": _stats(res.Z[after, i, Z_YE]),
            "along_path_deviation_m": _stats(dev[after, i]),
            "acoustic_sent": int(res.acoustic_sent[i]),
            "acoustic_lost_at_receiver": int(res.acoustic_lost[i]),
            "optical_sent": int(res.optical_sent[i]),
            "optical_received": int(res.optical_received[i]),
            "search_time_s": float(res.search_time[i]),
            "communicating_time_s": float(res.comm_time[i]),
            "estimate_error_m": _stats(est_err[after, i, :]),
        })
    causes: dict[str, int] = {}
    for a in res.applied:
        key = a.step.input or a.step.cause
        causes[key] = causes.get(key, 0) + 1
    return {
        "scenario": sc.name, "protocol": Path(sc.protocol_file).name, "strategy": sc.strategy,
        "seed": sc.seed, "th": sc.th, "duration_s": float(res.t[-1]) if res.t.size else 0.0,
        "step_s": sc.step, "converged_after_s": sc.converged_after,
        "completed": res.violation is None and not res.interrupted,
        "interrupted": res.interrupted,
        "violation": None if res.violation is None else res.violation.as_json(),
        "along_path_error_m": _stats(dev[after].ravel()),
        "formation_spread_m": _stats(spread[after]),
        "cross_track_error_m": _stats(res.Z[after, :, Z_YE].ravel()),
        "estimator_error_m": _stats(est_err[after].ravel()),
        "self_estimator_error_m": _stats(own_err[after].ravel()),
        "acoustic_messages": int(res.acoustic_sent.sum()),
        "optical_messages": int(res.optical_sent.sum()),
        "total_search_time_s": float(res.search_time.sum()),
        "total_communicating_time_s": float(res.comm_time.sum()),
        "protocol_steps": len(res.applied), "protocol_steps_by_cause": causes,
        "blocked_machines_at_end": {res.net.machines[m].full_name: since  # type: ignore
                                    for m, since in sorted(res.blocked.items())},
        "vehicles": per_vehicle,
        "envelope": envelope_metrics(res.envelope),
        "ideal": sorted(sc.ideal),
        "navigation_error": navigation_metrics(res, after),
        **({} if res.current is None else {"current_m_s": current_stats(res.current)}),
        "wall_time_s": res.wall_s,
    }


def envelope_metrics(env: Envelope | None) -> dict:
    """metrics.json's ``envelope``: whether the run stayed inside the protocol's declared
    timing (docs/model.md §8.1); a result built without a check says why."""
    if env is None:
        return {"held": None, "reason": "the run was not checked", "violations": {}}
    return env.as_json()


def navigation_metrics(res: SimResult, after: np.ndarray) -> dict | None:
    """How far the vehicles' navigation estimate was from the truth (after convergence):
    position [m], heading [deg], speed over ground [m/s]; None with ideal navigation."""
    if res.nav is None:
        return None
    X, N = res.X[after], res.nav[after]
    dpsi = np.degrees(np.angle(np.exp(1j * (N[..., 2] - X[..., 2]))))
    return {"position_m": _stats(np.hypot(N[..., 0] - X[..., 0], N[..., 1] - X[..., 1])),
            "heading_deg": _stats(dpsi),
            "yaw_rate_rad_s": _stats(N[..., 5] - X[..., 5])}


def current_stats(vc: np.ndarray) -> dict:
    """Sample mean and standard deviation (North, East) of a varying current [m/s]."""
    if vc.shape[0] == 0:
        return {"mean": None, "std": None}
    return {"mean": [float(x) for x in vc.mean(axis=0)],
            "std": [float(x) for x in vc.std(axis=0)]}


def clear_run(out: Path) -> None:
    """Remove what an earlier run left in ``out`` that this one may not write (its plots,
    violation.json, animation.html), so that the folder holds one run's results only."""
    for p in [out / "violation.json", out / "animation.html"] + [
            out / "plots" / name for name in PLOT_FILES]:
        with writing(p):
            p.unlink(missing_ok=True)
    with contextlib.suppress(OSError):
        (out / "plots").rmdir()  # only when empty


def write_run(res: SimResult, out: Path, m: dict | None = None) -> dict:
    """Write timeseries.csv, events.jsonl and metrics.json (wall time kept out of the file);
    ``m`` is the run's :func:`metrics` when already computed. Raises WriteError."""
    m = metrics(res) if m is None else m
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    clear_run(out)
    with writing(out / "timeseries.csv"):
        write_timeseries(res, out / "timeseries.csv")
    with writing(out / "events.jsonl"), open(out / "events.jsonl", "w", encoding="utf-8") as fh:
        for rec in event_records(res):
            fh.write(json.dumps(rec, sort_keys=False) + "\n")
    stored = {k: v for k, v in m.items() if k != "wall_time_s"}
    with writing(out / "metrics.json"):
        (out / "metrics.json").write_text(json.dumps(stored, indent=2) + "\n", encoding="utf-8")
    if res.violation is not None:
        with writing(out / "violation.json"):
            (out / "violation.json").write_text(
                json.dumps(res.violation.as_json(), indent=2) + "\n", encoding="utf-8")
    return m
