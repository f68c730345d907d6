"""Consensus on path parameters and the SCS / ACS event-triggered estimators (s.5, s.6)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from hybrid.team.consensus import (
    ConsensusParams,
    adjacency_matrix,
    consensus_speed,
    disagreement,
    laplacian,
)
from hybrid.team.estimators import EstimatorBank, EstimatorConfig, estimator_count
from hybrid.team.formation import Formation, FormationConfig
from hybrid.vehicle import paths as P
from hybrid.vehicle.presets import FAROL


def kinematic_consensus(graph: nx.Graph, S0: np.ndarray, cp: ConsensusParams, T: float,
                        dt: float = 0.01) -> np.ndarray:
    """Ideal vehicles dS/dt = u_ref / K_sn with exact neighbour values (forward Euler)."""
    A = adjacency_matrix(graph, len(S0))
    S = S0.astype(float).copy()
    for _ in range(int(T / dt)):
        S += dt * consensus_speed(cp, S, None, A) / cp.K_sn
    return S


@pytest.mark.parametrize("form", ["laplacian", "mean"])
@pytest.mark.parametrize("graph", [nx.complete_graph(3), nx.path_graph(4), nx.cycle_graph(5)],
                         ids=["K3", "P4", "C5"])
def test_exact_consensus_synchronizes(graph: nx.Graph, form: str) -> None:
    n = graph.number_of_nodes()
    S0 = np.linspace(0.0, 0.1, n)[::-1]
    cp = ConsensusParams(K_u=0.2, form=form)
    S = kinematic_consensus(graph, S0, cp, 200.0)
    assert disagreement(S) < 1e-3 * disagreement(S0)
    # The Laplacian form with a symmetric graph preserves the average progress offset.
    if form == "laplacian":
        assert np.mean(S) - np.mean(S0) == pytest.approx(200.0 * cp.nominal_rate, rel=1e-6)


def test_disconnected_graph_does_not_synchronize() -> None:
    g = nx.Graph([(0, 1), (2, 3)])
    S = kinematic_consensus(g, np.array([0.0, 0.0, 0.1, 0.1]), ConsensusParams(K_u=0.2), 100.0)
    assert disagreement(S) == pytest.approx(0.1)


def test_consensus_speed_formula_and_saturation() -> None:
    A = adjacency_matrix(nx.complete_graph(3))
    np.testing.assert_array_equal(laplacian(A), [[2, -1, -1], [-1, 2, -1], [-1, -1, 2]])
    cp = ConsensusParams(u_f=0.5, K_u=0.1, K_sn=110.0, u_min=0.2, u_max=0.8)
    S = np.array([0.0, 0.01, -0.01])
    S_hat = np.array([[0, 0.02, 0.0], [0, 0, 0], [0.0, 0.0, 0]])
    u = consensus_speed(cp, S, S_hat, A)
    assert u[0] == pytest.approx(0.5 - 0.1 * 110 * (0 - 0.02 + 0 - 0.0))
    assert u[1] == pytest.approx(0.5 - 0.1 * 110 * 0.02)
    big = consensus_speed(cp, np.array([1.0, 0.0, 0.0]), None, A)
    np.testing.assert_array_equal(big, [0.2, 0.8, 0.8])  # -21.5 and 11.5 saturated
    mean = consensus_speed(ConsensusParams(form="mean"), S, None, A)
    lap = consensus_speed(ConsensusParams(), S, None, A)
    np.testing.assert_allclose(mean - 0.5, (lap - 0.5) / 2)


def ist_trial(estimators: EstimatorConfig, lane_ff: bool = True) -> Formation:
    """IST sea trial layout: offsets 0, -5, +5 m, straights 30 m, arcs 12 m, 0.5 m/s."""
    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0), [0.0, -5.0, 5.0]))
    cfg = FormationConfig(paths=lanes, consensus=ConsensusParams(K_u=0.2),
                          estimators=estimators, lane_feedforward=lane_ff,
                          params=FAROL.with_ideal_thrusters())  # the consensus, not the thrust
    return Formation.build(cfg)


def test_formation_with_exact_estimates_synchronizes_on_offset_lanes() -> None:
    f = ist_trial(EstimatorConfig("exact"))
    st = f.initial_state(s0=[0.0, 4.0, -4.0])
    d0 = disagreement(st.S)
    rec = f.record(st, 300.0, every=50)
    S = rec["Z"][:, :, 7]
    assert d0 > 0.05
    assert disagreement(S[-1]) < 1e-3 * d0 + 1e-5
    # Stays abreast through later arcs too, thanks to the lane feed-forward of the inner/outer
    # speeds: measured 0.0023 (0.26 m) during the line/arc transients, 0.0067 without it.
    assert max(disagreement(s) for s in S[-200:]) < 3e-3
    assert np.max(np.abs(rec["Z"][-200:, :, 6])) < 0.25  # and on its lane (ILOS transients)


def test_without_lane_feedforward_arcs_break_the_formation() -> None:
    f = ist_trial(EstimatorConfig("exact"), lane_ff=False)
    rec = f.record(f.initial_state(), 300.0, every=50)
    assert max(disagreement(s) for s in rec["Z"][-200:, :, 7]) > 5e-3  # measured 0.0066


def test_estimator_counts() -> None:
    assert estimator_count("scs", 2) == 3 and estimator_count("acs", 2) == 4
    bank = EstimatorBank(EstimatorConfig("scs"), adjacency_matrix(nx.complete_graph(3)))
    assert bank.own.shape == (3, 1)
    bank = EstimatorBank(EstimatorConfig("acs"), adjacency_matrix(nx.complete_graph(3)))
    assert bank.own.shape == (3, 3)


def run_scs_instant(th: float, T: float = 400.0) -> tuple[list[float], Formation]:
    f = ist_trial(EstimatorConfig("scs", rate=0.5 / 110.0, th=th))
    st = f.initial_state(s0=[0.0, 4.0, -4.0])
    jumps: list[float] = []
    total = int(T / f.config.dt)
    while st.k < total:
        f.advance(st, total - st.k, stop_on_trigger=True)
        S = st.S
        for i in np.flatnonzero(st.bank.trig[:, 0]):
            jumps += st.bank.scs_broadcast_instant(int(i), float(S[i]), st.t)
    return jumps, f


@pytest.mark.parametrize("th", [0.01, 0.02])
def test_scs_instant_communication_jumps_have_size_th(th: float) -> None:
    jumps, f = run_scs_instant(th)
    assert len(jumps) >= 6
    # One step of mismatch between the true rate of S (at most u_max times the largest lane
    # stretch ds_ref/ds, on the inner arcs) and the nominal rate can be added to th.
    cp = f.config.consensus
    stretch = max(float(p.segments[:, P.SRS].max()) for p in f.config.paths)
    slack = f.config.dt * (1.05 * cp.u_max * stretch / cp.K_sn)
    mags = np.abs(jumps)
    assert np.all(mags > th) and np.all(mags <= th + slack)


def test_delay_compensation_on_receive() -> None:
    bank = EstimatorBank(EstimatorConfig("scs", rate=0.01, th=0.02), np.ones((2, 2)) - np.eye(2))
    bank.initialize(np.zeros(2))
    bank.receive(1, 0, 0.5, t_sent=10.0, t_now=12.0)
    assert bank.neighbour_estimates(12.0)[1, 0] == pytest.approx(0.52)
    nocomp = EstimatorBank(EstimatorConfig("scs", rate=0.01, delay_compensation=False),
                           bank.A)
    nocomp.receive(1, 0, 0.5, t_sent=10.0, t_now=12.0)
    assert nocomp.neighbour_estimates(12.0)[1, 0] == pytest.approx(0.5)


def test_acs_exchange_resets_both_ends_and_corrects_sub_threshold_errors() -> None:
    A = adjacency_matrix(nx.complete_graph(3))
    bank = EstimatorBank(EstimatorConfig("acs", rate=0.01, th=0.02), A)
    bank.initialize(np.zeros(3))
    t = 5.0
    S = np.array([0.05 + 0.03, 0.05 + 0.01, 0.05])  # nominal is 0.05 at t = 5
    trig = bank.triggers(S, t)
    assert trig[0, 1] and trig[0, 2] and not trig[1].any() and not trig[2].any()
    jump_01, jump_10 = bank.acs_exchange(0, 1, S[0], S[1], t, t)
    # Vehicle 1's error 0.01 < th is corrected too, on both vehicles' copies of the link.
    assert jump_01 == pytest.approx(0.01) and jump_10 == pytest.approx(0.03)
    est = bank.neighbour_estimates(t)
    own = bank.self_estimates(t)
    assert est[0, 1] == pytest.approx(S[1]) and est[1, 0] == pytest.approx(S[0])
    assert own[0, 1] == pytest.approx(S[0]) and own[1, 0] == pytest.approx(S[1])
    assert own[0, 2] == pytest.approx(0.05)  # the other link of vehicle 0 is untouched
    trig = bank.triggers(S, t)
    assert not trig[0, 1] and trig[0, 2]
    with pytest.raises(ValueError):
        EstimatorBank(EstimatorConfig("scs"), A).acs_exchange(0, 1, 0, 0, 0, 0)
