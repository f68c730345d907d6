"""Acoustic and optical channel models (docs/model.md §7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.comms.channels import (
    WATER_ATTENUATION,
    AcousticConfig,
    AcousticState,
    OpticalConfig,
    OpticalModems,
    beer_lambert_range,
    channel_access,
    delivered,
    estimated_position,
    link_up,
    loss_cause,
    nested_scan_offset,
    pointing_angle,
    thorp_db_per_km,
    transmit,
)
from hybrid.vehicle import paths as P

coord = st.floats(-200.0, 200.0)
angle = st.floats(-10.0, 10.0)
HALF = math.radians(10.0)


@settings(deadline=None, max_examples=300)
@given(coord, coord, angle, coord, coord, angle, st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_optical_link_symmetric_when_both_point_at_each_other(xi, yi, pi_, xj, yj, pj, ei,
                                                               ej) -> None:
    if math.hypot(xj - xi, yj - yi) < 1e-3:
        return
    ti = pointing_angle(xi, yi, pi_, xj, yj) + ei
    tj = pointing_angle(xj, yj, pj, xi, yi) + ej
    up_ij = link_up(xi, yi, pi_, ti, xj, yj, pj, tj, 150.0, HALF)
    up_ji = link_up(xj, yj, pj, tj, xi, yi, pi_, ti, 150.0, HALF)
    assert up_ij == up_ji
    expected = math.hypot(xj - xi, yj - yi) <= 150.0 and abs(ei) <= HALF and abs(ej) <= HALF
    margin = 1e-9
    if min(abs(abs(ei) - HALF), abs(abs(ej) - HALF)) > margin:
        assert up_ij == expected


def test_link_needs_range_and_both_apertures() -> None:
    # i at origin heading North, j 50 m East heading West (its bow towards i).
    assert link_up(0, 0, 0.0, math.pi / 2, 0, 50, -math.pi / 2, 0.0, 100.0, HALF)
    assert not link_up(0, 0, 0.0, math.pi / 2 + 0.2, 0, 50, -math.pi / 2, 0.0, 100.0, HALF)
    assert not link_up(0, 0, 0.0, math.pi / 2, 0, 50, -math.pi / 2, 0.2, 100.0, HALF)
    assert not link_up(0, 0, 0.0, math.pi / 2, 0, 150, -math.pi / 2, 0.0, 100.0, HALF)


def test_beer_lambert_calibration() -> None:
    assert beer_lambert_range(WATER_ATTENUATION["clear_ocean"]) == pytest.approx(100.0)
    assert beer_lambert_range(WATER_ATTENUATION["coastal"]) == pytest.approx(37.94, abs=0.01)
    assert beer_lambert_range(WATER_ATTENUATION["harbour"]) < 7.0


def test_beam_positions_and_nested_scan_cover_all_pairs() -> None:
    cfg = OpticalConfig()
    offs = cfg.beam_offsets()
    np.testing.assert_allclose(np.degrees(offs), [0, 20, -20, 40, -40, 60, -60, 80, -80])
    pairs = {(nested_scan_offset(t + 0.5, 1.0, offs, 0), nested_scan_offset(t + 0.5, 1.0, offs, 1))
             for t in range(81)}
    assert len(pairs) == 81


def test_search_sweep_finds_a_neighbour_22_deg_off_in_both_directions() -> None:
    """Seed s.6 worked example: pointing error atan(2.028 / 5) = 22.07 deg > 10 deg."""
    cfg = OpticalConfig(rotation_rate=math.radians(30.0))
    err = math.atan(2.028 / 5.0)
    assert math.degrees(err) == pytest.approx(22.07, abs=0.01)
    for sign in (1.0, -1.0):
        # j is at bearing 0 from i, i heads North; i's estimate is err away (sign side).
        modems = OpticalModems(2)
        theta_est = -sign * err
        modems.theta[0] = theta_est
        modems.theta[1] = 0.0  # j points exactly at i (its bow faces i)
        modems.start_search(0, direction=+1.0)
        found, t, dt = None, 0.0, 0.01
        while t < 20.0 and found is None:
            th = modems.step(cfg, 0, theta_est, dt, searching=True)
            if link_up(0, 0, 0.0, th, 50, 0, math.pi, modems.theta[1], 100.0, HALF):
                found = t
            t += dt
        assert found is not None
        assert abs(modems.offset[0]) <= math.pi / 2 + 1e-12
        # Going the wrong way first costs the round trip to +90 deg and back to the centre.
        extra = 0.0 if sign > 0 else math.pi
        limit = (extra + err - HALF) / cfg.rotation_rate
        assert found <= limit + 0.05


def test_modem_rotation_is_rate_limited() -> None:
    cfg = OpticalConfig(rotation_rate=1.0)
    m = OpticalModems(1)
    assert m.step(cfg, 0, 2.0, 0.5, searching=False) == pytest.approx(0.5)
    # From 0.5 rad the short way to -3.0 rad goes through pi (+2.78 rad), not back (-3.5 rad).
    assert m.step(cfg, 0, -3.0, 0.5, searching=False) == pytest.approx(1.0)


def test_pointing_uses_the_estimate_on_the_known_path() -> None:
    lane = P.line((0, 10.0), 0.0, 500.0)
    seg, meta = P.pack_paths([lane])
    x, y = estimated_position(seg[0], meta[0], 0.5, 100.0)
    assert (x, y) == pytest.approx((50.0, 10.0))
    assert pointing_angle(50.0, 0.0, 0.0, x, y) == pytest.approx(math.pi / 2)


def test_acoustic_timing_and_half_duplex() -> None:
    cfg = AcousticConfig(loss_model="fixed")  # lossless in range (SNR: 4 % lost at 1.5 km)
    assert cfg.packet_duration(64 * 8) == pytest.approx(0.8)
    pos = np.array([[0.0, 0.0], [1500.0, 0.0], [0.0, 3000.0]])
    s = AcousticState(3)
    rng = np.random.default_rng(0)
    tx = transmit(cfg, s, rng, 1.0, 0, pos, 512)
    assert tx is not None
    np.testing.assert_allclose(tx.arrive_start, [np.inf, 2.0, 3.0])  # d / 1500 m/s
    assert tx.medium_ok[1] and not tx.medium_ok[2]  # 3 km is beyond the 2 km range
    assert transmit(cfg, s, rng, 1.5, 0, pos, 512) is None  # still transmitting
    # Vehicle 1 starts transmitting while 0's packet arrives: half-duplex loses it.
    tx1 = transmit(cfg, s, rng, 2.5, 1, pos, 512)
    assert tx1 is not None and not delivered(cfg, s, tx, 1)
    # Vehicle 0 was idle when 1's packet arrived at 3.5 s: received.
    assert delivered(cfg, s, tx1, 0)


def test_acoustic_collisions_at_a_receiver() -> None:
    cfg = AcousticConfig()
    pos = np.array([[0.0, 0.0], [300.0, 0.0], [600.0, 0.0]])
    s = AcousticState(3)
    rng = np.random.default_rng(0)
    a = transmit(cfg, s, rng, 0.0, 0, pos, 512)
    b = transmit(cfg, s, rng, 0.1, 2, pos, 512)
    assert not delivered(cfg, s, a, 1) and not delivered(cfg, s, b, 1)
    quiet = AcousticConfig(collisions=False)
    assert delivered(quiet, s, a, 1)


def run_lossy(seed: int) -> list[tuple[bool, ...]]:
    cfg = AcousticConfig(p_loss=0.3, loss_model="fixed")
    s = AcousticState(3)
    rng = np.random.default_rng(seed)
    pos = np.array([[0.0, 0.0], [500.0, 0.0], [0.0, 1800.0]])
    out = []
    for k in range(300):
        tx = transmit(cfg, s, rng, 2.0 * k, k % 3, pos, 256)
        out.append(tuple(bool(v) for v in tx.medium_ok))
    return out


def test_lossy_channel_is_deterministic_for_a_seed() -> None:
    a, b, c = run_lossy(7), run_lossy(7), run_lossy(8)
    assert a == b and a != c
    ok = np.array(a)
    rate = ok[[k for k in range(300) if k % 3 == 0], 1].mean()  # 0 -> 1 at 500 m
    assert rate == pytest.approx(0.7, abs=0.1)


def test_thorp_absorption_values() -> None:
    assert thorp_db_per_km(1.0) == pytest.approx(0.11 / 2 + 44 / 4101 + 2.75e-4 + 0.003)
    assert 5.0 < thorp_db_per_km(25.0) < 7.5
    assert AcousticConfig().loss_probability(2500.0) == 1.0


# ---- the shared acoustic medium (docs/model.md §7.1) -------------------------------------------

LINE = np.array([[0.0, 0.0], [8.0, 0.0], [4.0, 6.0]])  # three vehicles 7-8 m apart


def test_carrier_sense_hears_a_packet_addressed_to_another_vehicle() -> None:
    """0 and 1 both address 2: 1 hears 0's packet (not addressed to it) and defers."""
    cfg = AcousticConfig(p_loss=0.0)
    s, rng = AcousticState(3), np.random.default_rng(3)
    dur = cfg.packet_duration(512)
    a = transmit(cfg, s, rng, channel_access(s, rng, 0, 10.0, dur, 1.0), 0, LINE, 512)
    b = transmit(cfg, s, rng, channel_access(s, rng, 1, 10.0, dur, 1.0), 1, LINE, 512)
    assert a is not None and b is not None
    assert b.t_start >= a.arrive_end[1] + 0.05  # deferred past what it heard
    assert delivered(cfg, s, a, 2) and delivered(cfg, s, b, 2)
    # Without listen-before-talk (and no random delay) the same two packets collide at 2.
    s = AcousticState(3)
    a = transmit(cfg, s, rng, channel_access(s, rng, 0, 10.0, dur, 0.0, False), 0, LINE, 512)
    b = transmit(cfg, s, rng, channel_access(s, rng, 1, 10.0, dur, 0.0, False), 1, LINE, 512)
    assert loss_cause(cfg, s, a, 2) == "collision" and loss_cause(cfg, s, b, 2) == "collision"


def test_hidden_terminal_collides_at_the_receiver_between_the_senders() -> None:
    """0 and 2 are 3 km apart (range 2 km), 1 in the middle: neither hears the other."""
    cfg = AcousticConfig(p_loss=0.0, loss_model="fixed")
    pos = np.array([[0.0, 0.0], [1500.0, 0.0], [3000.0, 0.0]])
    s, rng = AcousticState(3), np.random.default_rng(0)
    dur = cfg.packet_duration(512)
    a = transmit(cfg, s, rng, channel_access(s, rng, 0, 0.0, dur, 0.0), 0, pos, 512)
    b = transmit(cfg, s, rng, channel_access(s, rng, 2, 0.0, dur, 0.0), 2, pos, 512)
    assert a is not None and b is not None
    assert b.t_start == 0.0  # carrier sense at 2 heard nothing
    assert not a.heard[2] and not b.heard[0]
    assert loss_cause(cfg, s, a, 1) == "collision" and loss_cause(cfg, s, b, 1) == "collision"
    assert loss_cause(cfg, s, a, 2) == "range"


def test_a_packet_for_another_vehicle_blocks_a_receiver() -> None:
    cfg = AcousticConfig(p_loss=0.0)
    s, rng = AcousticState(3), np.random.default_rng(0)
    a = transmit(cfg, s, rng, 0.0, 0, LINE, 512)  # for 1
    b = transmit(cfg, s, rng, 0.2, 2, LINE, 512)  # for 0, but 1 hears it too
    assert a is not None and b is not None
    assert loss_cause(cfg, s, a, 1) == "collision"
    s = AcousticState(3)
    a = transmit(cfg, s, rng, 0.0, 0, LINE, 512)  # for 2
    c = transmit(cfg, s, rng, 0.3, 2, LINE, 512)  # 2 talks to 1 while 0's packet arrives
    assert c is not None and loss_cause(cfg, s, a, 2) == "half_duplex"
    assert delivered(cfg, s, c, 1) is False  # 1 heard 0's packet too: collision


def test_snr_loss_grows_with_distance_over_the_floor() -> None:
    cfg = AcousticConfig(p_loss=0.05)
    d = np.array([1.0, 10.0, 100.0, 500.0, 1000.0, 1500.0, 1800.0, 2000.0])
    p = cfg.loss_probabilities(d)
    assert np.all(np.diff(p) >= 0.0) and p[-1] > p[0] + 0.2
    assert p[:4] == pytest.approx(0.05, abs=1e-4)  # short range: the floor
    snr = cfg.snr_db(2000.0)  # SL - TL - NL - 10 log B = 170 - 61.7 - 70 - 37 = 1.3 dB
    assert snr == pytest.approx(170.0 - 15.0 * math.log10(2000.0) - thorp_db_per_km(25.0) * 2.0
                                - 70.0 - 10.0 * math.log10(5000.0))
    assert p[-1] == pytest.approx(1.0 - 0.95 * (1.0 - 1.0 / (1.0 + math.exp(snr / 2.0))))
    assert cfg.loss_probability(2000.1) == 1.0
    fixed = AcousticConfig(p_loss=0.05, loss_model="fixed")
    assert np.all(fixed.loss_probabilities(d) == 0.05)
    # Measured through transmit: 2000 packets from 0 to modems at 100 m and 1900 m.
    pos = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 1900.0]])
    s, rng = AcousticState(3), np.random.default_rng(5)
    ok = np.array([transmit(cfg, s, rng, 2.0 * k, 0, pos, 512).medium_ok for k in range(2000)])
    assert ok[:, 1].mean() == pytest.approx(0.95, abs=0.02)
    assert 1.0 - ok[:, 2].mean() == pytest.approx(cfg.loss_probability(1900.0), abs=0.04)
