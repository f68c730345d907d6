"""The built-in ten-vehicle scenario ``line10``: it loads and runs; an idle channel is free."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hybrid.run.simulate as simulate_module
from hybrid.run.outputs import timeseries_array, timeseries_columns
from hybrid.run.simulate import simulate
from hybrid.scenario.loader import builtin_scenarios, load_scenario
from hybrid.team.formation import Z_SN

#: the channel functions the simulation calls (hybrid.comms.channels, as imported there)
CHANNEL_FUNCTIONS = ("channel_access", "transmit", "loss_cause", "access_result", "link_up",
                     "estimated_position", "pointing_angle", "nested_scan_offset")


def test_line10_is_a_built_in_ring_of_ten_line_abreast() -> None:
    assert "line10" in builtin_scenarios()
    sc = load_scenario("line10")
    assert sc.n == 10 and sc.strategy == "acs"
    assert sorted(tuple(sorted(e)) for e in sc.graph.edges) == sorted(
        tuple(sorted((i, (i + 1) % 10))) for i in range(10))
    assert [v.offset for v in sc.vehicles] == [-18 + 4 * i for i in range(10)]


def test_line10_short_run_keeps_lanes_and_takes_protocol_steps() -> None:
    sc = dataclasses.replace(load_scenario("line10"), duration=30.0)
    res = simulate(sc)
    assert res.violation is None and not res.interrupted
    assert res.steps == 3000 and res.X.shape[1] == 10
    assert len(res.applied) > 0  # the protocol ran on the ring's links
    table = timeseries_array(res)
    y_e = table[:, timeseries_columns(sc.n).index("y_e")]
    assert np.all(np.isfinite(y_e)) and np.max(np.abs(y_e)) < 1.0  # on their lanes (4 m apart)
    assert np.all(np.isfinite(res.Z[-1, :, Z_SN]))


def test_an_idle_channel_calls_no_channel_function(monkeypatch: pytest.MonkeyPatch) -> None:
    """With th out of reach nobody communicates: the steps call no channel function at all, so
    the channel's idle work does not grow with the number of vehicle pairs (any N)."""
    calls: list[str] = []
    for name in CHANNEL_FUNCTIONS:
        real = getattr(simulate_module, name)

        def counted(*a: object, _name: str = name, _real: object = real, **kw: object) -> object:
            calls.append(_name)
            return _real(*a, **kw)  # type: ignore[operator]
        monkeypatch.setattr(simulate_module, name, counted)
    sc = dataclasses.replace(load_scenario("line10"), duration=20.0, th=1e6)
    res = simulate(sc)
    assert res.violation is None and len(res.applied) == 0 and res.steps == 2000
    assert calls == []
    assert res.acoustic_sent.sum() == 0 and res.optical_sent.sum() == 0
