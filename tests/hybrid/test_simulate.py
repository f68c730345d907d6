"""Full protocol runs of the hybrid simulator: the seed's claims and the runtime's timing."""

from __future__ import annotations

import dataclasses
import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from fsmspec.semantics.network import Network
from hybrid.cli import main
from hybrid.run.outputs import metrics, timeseries_columns, write_run
from hybrid.run.simulate import SimResult, simulate
from hybrid.scenario.loader import Scenario, load_scenario
from hybrid.team.formation import Z_SN

HOLDING = {"Wait", "Search", "Serve", "Comm", "Listen", "Sent", "Got"}  # modem-holding states


def variant(strategy: str = "acs", **kw: object) -> Scenario:
    sc = load_scenario("example")
    if strategy != "acs":
        sc = sc.with_overrides(protocol=strategy)
    return dataclasses.replace(sc, **kw)


@cache
def full_run(strategy: str) -> SimResult:
    return simulate(variant(strategy))


@pytest.mark.parametrize("strategy", ["acs", "scs"])
def test_no_vehicle_searches_or_communicates_on_two_links_at_once(strategy: str) -> None:
    res = full_run(strategy)
    net = res.net
    assert res.violation is None
    worst, overlaps_tried = 0, 0
    for a in res.applied:
        for v in range(net.n):
            states = [net.local(a.after, m)[0] for m in net.machines_of(v)]
            worst = max(worst, sum(s in HOLDING for s in states))
            # a neighbour's request waits on another link while one link holds the modem
            overlaps_tried += sum(s in HOLDING for s in states) == 1 and any(
                "req" in net.queue(a.after, "acoustic", net.machines[m].peer, v)
                for m, s in zip(net.machines_of(v), states, strict=True) if s not in HOLDING)
    assert worst == 1  # links were used, never two at once
    assert overlaps_tried > 0  # a second link was pending while one held the modem
    assert res.optical_sent.sum() >= 3


@pytest.mark.parametrize("strategy", ["acs", "scs"])
def test_search_time_is_the_time_two_modems_point_at_each_other(strategy: str) -> None:
    """Search time counts a vehicle's modem only while the neighbour it points at points back
    (both sweep); it used to count every moment the modem was held, which with the modem
    reserved at the request equalled the communicating time. Recomputed here from the
    applied steps' states."""
    res = full_run(strategy)
    net: Network = res.net  # type: ignore[assignment]
    expected = np.zeros(net.n)
    since = [np.nan] * net.n
    for a in (*res.applied, None):
        t = res.t[-1] if a is None else a.time
        target = [-1] * net.n
        if a is not None:
            for v in range(net.n):
                o = net.owner(a.after, v, "modem")
                if o is not None:
                    target[v] = int(net.machines[o].peer)  # type: ignore[arg-type]
        for v in range(net.n):
            mutual = target[v] >= 0 and target[target[v]] == v
            if mutual and np.isnan(since[v]):
                since[v] = t
            elif not mutual and not np.isnan(since[v]):
                expected[v] += t - since[v]
                since[v] = np.nan
    assert np.allclose(res.search_time, expected, atol=1e-9), (res.search_time, expected)
    assert 0 < res.search_time.sum() < res.comm_time.sum()
    assert np.all(res.search_time <= res.comm_time + 1e-9)


def test_every_applied_step_replays_on_the_verified_network() -> None:
    res = full_run("acs")
    net: Network = res.net  # type: ignore[assignment]
    state = net.initial_state
    for a in res.applied:
        assert (a.step, a.after) in net.successors(state)
        state = a.after


def test_timeouts_expire_in_simulated_time_and_packets_take_their_airtime() -> None:
    res = full_run("acs")
    entered: dict[int, float] = {}
    timeouts, on_time = 0, 0
    sent_at: dict[tuple, list[float]] = {}
    for a in res.applied:
        st = a.step
        for k, mv in enumerate(st.moves):
            if k == 0 and st.cause == "timeout":
                tmo = res.net.machines[mv.machine].template.state(mv.src).timeout
                deadline = entered[mv.machine] + tmo
                assert a.time >= deadline - 1e-9  # never early; late only while blocked
                timeouts += 1
                on_time += a.time <= deadline + 0.0101
            if mv.src != mv.dst:
                entered[mv.machine] = a.time
        for m in st.received:  # FIFO per link: the head was the oldest message sent
            if m.channel == "acoustic":
                assert a.time - sent_at[(m.src, m.dst)].pop(0) >= 512 / 640.0
        if st.lost is not None:
            sent_at[(st.lost.src, st.lost.dst)].pop(0)
        for m in st.sent:
            if m.channel == "acoustic":
                sent_at.setdefault((m.src, m.dst), []).append(a.time)
    assert timeouts > 0 and on_time >= 0.8 * timeouts


def test_optical_exchange_resets_the_link_estimators_acs() -> None:
    """With ideal navigation the exchanged parameters are the true ones (with a navigation
    filter they are the estimate's, test_navigation.py)."""
    res = simulate(variant(navigation=None))
    t = res.t
    checked = 0
    for a in res.applied:
        if a.step.kind != "rendezvous":
            continue
        msg = next(m for m in a.step.sent if m.channel == "optical")
        r = int(np.searchsorted(t, a.time + 1e-9))  # first sample after the exchange
        if r >= t.size or t[r] - a.time > 0.1:
            continue
        S = res.Z[r, :, Z_SN]
        i, j = msg.src, msg.dst
        # Fresh estimates: the error is what the vehicles moved apart from nominal in < 0.1 s.
        assert abs(res.est[r, i, j] - S[j]) * 110 < 0.1
        assert abs(res.est[r, j, i] - S[i]) * 110 < 0.1
        checked += 1
    assert checked >= 3


def test_spacing_band_shrinks_with_th() -> None:
    """Along-path spread after convergence: th = 0.01 settles in a tighter band than 0.04."""
    sc = variant()
    vs = tuple(dataclasses.replace(v, s0=s) for v, s in zip(sc.vehicles, (0.0, 1.0, -1.0),
                                                              strict=True))
    band = {}
    for th in (0.04, 0.01):
        band[th] = [metrics(simulate(dataclasses.replace(
            sc, vehicles=vs, th=th, seed=seed, duration=300.0, converged_after_given=100.0)))
            ["formation_spread_m"]["max"] for seed in (1, 2)]
    assert max(band[0.01]) < min(band[0.04])
    assert max(band[0.01]) < 0.5 * 0.04 * 110.0  # well inside the coarse band


def test_same_seed_identical_outputs_other_seed_differs(tmp_path: Path) -> None:
    sc = variant(duration=120.0)
    dirs = []
    for k, seed in enumerate((7, 7, 8)):
        d = tmp_path / f"run{k}"
        write_run(simulate(dataclasses.replace(sc, seed=seed)), d)
        dirs.append(d)
    for name in ("timeseries.csv", "events.jsonl", "metrics.json"):
        assert (dirs[0] / name).read_bytes() == (dirs[1] / name).read_bytes()
    assert (dirs[0] / "events.jsonl").read_bytes() != (dirs[2] / "events.jsonl").read_bytes()
    header = (dirs[0] / "timeseries.csv").read_text().splitlines()[0]
    assert header.split(",") == timeseries_columns(3, navigation=True)
    first = json.loads((dirs[0] / "events.jsonl").read_text().splitlines()[0])
    assert {"t", "vehicle", "machine", "from", "to", "trigger", "message"} <= set(first)


def test_monitor_stops_a_deliberately_inconsistent_runtime(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture) -> None:
    real_apply = Network.apply

    def broken_apply(self: Network, state: bytes, step: object) -> bytes:
        after = real_apply(self, state, step)  # type: ignore[arg-type]
        if getattr(step, "input", "") == "threshold":
            return state  # "forgets" the transition: the request is never recorded
        return after

    monkeypatch.setattr(Network, "apply", broken_apply)
    res = simulate(variant(duration=60.0))
    assert res.violation is not None and res.violation.kind == "not-a-transition"
    assert res.t[-1] < 60.0  # stopped early
    assert main(["simulate", "example", "--duration", "60", "--no-plots",
                 "--out", str(tmp_path / "run")]) == 1
    assert "monitor violation" in capsys.readouterr().err
    report = json.loads((tmp_path / "run" / "violation.json").read_text())
    assert report["kind"] == "not-a-transition" and "Idle->Wait" in report["step"]


def test_cli_runs_the_example_and_writes_the_run_folder(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "example", "--duration", "40", "--seed", "3",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "along-path formation error" in text and str(out) in text
    for name in ("timeseries.csv", "events.jsonl", "metrics.json"):
        assert (out / name).stat().st_size > 0
    pngs = {p.name for p in (out / "plots").glob("*.png")}
    assert pngs == {"trajectories.png", "path_parameters.png", "u_ref.png", "links.png",
                    "modem_angles.png"}
    m = json.loads((out / "metrics.json").read_text())
    assert m["seed"] == 3 and m["completed"] and len(m["vehicles"]) == 3
    assert main(["list"]) == 0
    assert "example" in capsys.readouterr().out
