"""The shared acoustic medium through the Simulation (docs/model.md §7.1)."""

from __future__ import annotations

import dataclasses

import numpy as np

from fsmspec.semantics.network import Message
from hybrid.run.simulate import Simulation, simulate
from hybrid.scenario.loader import load_scenario


def quiet_example(**acoustic: object) -> Simulation:
    sc = load_scenario("example")
    ac = dataclasses.replace(sc.acoustic, p_loss=0.0, **acoustic)
    return Simulation(dataclasses.replace(sc, acoustic=ac, duration=10.0))


def test_two_vehicles_addressing_a_third_defer_to_each_other() -> None:
    sim = quiet_example()
    for k in range(20):
        t = 5.0 + 10.0 * k
        p0 = sim.transmit(Message("acoustic", 0, 2, "req"), t)
        p1 = sim.transmit(Message("acoustic", 1, 2, "req"), t)
        assert sim.delivered(p0) and sim.delivered(p1)
        (a, _), (b, _) = p0.token, p1.token
        assert a.arrive_end[2] <= b.arrive_start[2] or b.arrive_end[2] <= a.arrive_start[2]
    assert sim.loss_causes == {}


def test_retries_are_not_periodic() -> None:
    """The old lock-step pattern: requests every 20 s from 103.47 s, 0->2 and 1->2 together.

    With the hidden pair made to collide (no carrier sense), the random back-off spreads the
    starts and, as windows grow after failures, some requests get through."""
    sim = quiet_example()
    sim.sc = dataclasses.replace(sim.sc, carrier_sense=False)
    starts, ok = [], 0
    for k in range(6):
        t = 103.47 + 20.0 * k
        p0 = sim.transmit(Message("acoustic", 0, 2, "req"), t)
        p1 = sim.transmit(Message("acoustic", 1, 2, "req"), t)
        ok += sim.delivered(p0) + sim.delivered(p1)
        starts.append((p0.token[0].t_start - t, p1.token[0].t_start - t))
    lag = np.array(starts)
    assert lag.min() >= 0.0 and np.ptp(lag[:, 0]) > 0.3 and np.ptp(lag[:, 1]) > 0.3
    assert not np.allclose(lag[:, 0], lag[:, 1], atol=0.8)
    assert ok >= 4


def test_example_loses_few_packets_and_runs_are_reproducible() -> None:
    sc = dataclasses.replace(load_scenario("example"), duration=300.0)
    a, b = simulate(sc), simulate(sc)
    assert np.array_equal(a.X, b.X) and [x.time for x in a.applied] == [x.time for x in b.applied]
    assert a.acoustic_loss_causes == b.acoustic_loss_causes
    sent, lost = int(a.acoustic_sent.sum()), int(a.acoustic_lost.sum())
    assert lost <= 0.15 * sent and a.acoustic_loss_causes.get("collision", 0) <= 1
