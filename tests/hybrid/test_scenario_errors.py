"""Scenario files that used to crash `hybrid simulate` or `hybrid sweep`: located errors, exit 2."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.scenario.loader import DATA, load_scenario

# The example with instant thrust and the instant-thrust yaw maxima given, as these cases were
# measured (with DSOR's thrusters, control.r_max 0.4 would itself be refused, test_thrusters.py)
EXAMPLE = (DATA / "example.scenario.yaml").read_text(encoding="utf-8").replace(
    "duration: 600", "duration: 3").replace(
    "v_max: 1.0,", "v_max: 1.0, r_max: 0.4, psi_max: 0.15,") + "ideal: [thrusters]\n"
PATH_LINE = re.compile(r"^path: .*$", re.M)


def scenario(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


def with_path(path: str) -> str:
    return PATH_LINE.sub(f"path: {path}", EXAMPLE)


def simulate_err(tmp_path: Path, capsys, text: str, *extra: str) -> str:
    """Run `hybrid simulate` on ``text``; it must exit 2 and write no run folder."""
    f = scenario(tmp_path, text)
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out), *extra]) == 2
    assert not out.exists()
    return capsys.readouterr().err


def test_unknown_vehicle_parameter_is_located(tmp_path: Path, capsys) -> None:
    text = EXAMPLE.replace("{name: leader, preset: farol,",
                           "{name: leader, preset: farol, params: {mass: 17, I_zz: 1},")
    err = simulate_err(tmp_path, capsys, text)
    assert "s.yaml:12:44: error: unknown key 'mass' (at vehicles[0].params.mass)" in err
    assert "unknown key 'I_zz'" in err and "did you mean 'I_z'?" in err


def test_unknown_vehicle_parameter_in_a_sweep_base_is_located(tmp_path: Path, capsys) -> None:
    scenario(tmp_path, EXAMPLE.replace("{name: leader, preset: farol,",
                                       "{name: leader, preset: farol, params: {mass: 17},"),
             "base.yaml")
    sw = scenario(tmp_path, "base: base.yaml\nvary: {seed: [1, 2]}\n", "sw.yaml")
    assert main(["sweep", str(sw), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    assert "base.yaml:12:44: error: unknown key 'mass'" in capsys.readouterr().err


def test_unknown_piece_kind_names_the_kinds(tmp_path: Path, capsys) -> None:
    err = simulate_err(tmp_path, capsys, with_path("{type: segments, pieces: [{spline: 3}]}"))
    assert "s.yaml:10:34: error: unknown piece kind 'spline' (at path.pieces[0].spline)" in err
    assert "{line: LENGTH} or {arc: {radius: R, angle_deg: A}}" in err


@pytest.mark.parametrize(("path", "where"), [
    ("{type: race_track, straight: 30, radius: 3}", ["14:46"]),
    ("{type: circle, radius: 4}", ["14:46"]),
    ("{type: lawn_mower, leg: 50, spacing: 1, legs: 3}", ["13:41", "14:46"]),
])
def test_lanes_that_collapse_an_arc_are_an_input_error(tmp_path: Path, capsys, path: str,
                                                        where: list[str]) -> None:
    err = simulate_err(tmp_path, capsys, with_path(path))
    for w in where:
        assert re.search(rf"s\.yaml:{w}: error: lane offset -?5\.0 m collapses an arc of radius "
                         r"[\d.]+ m of the path \(at vehicles\[\d\]\.offset\)", err), err
    assert f"{len(where)} error" in err


@pytest.mark.parametrize(("change", "located"), [
    (("step: 0.01", "step: 10"), "s.yaml:8:7: error: 10 is out of range (0, 1] (at step)"),
    (("path: {type: race_track, straight: 30, radius: 12,",
      "path: {type: race_track, length: 40, radius: 12,"),
     "s.yaml:10:26: error: 'length' does not apply to a race_track path (at path.length); a "
     "race_track path takes straight, radius (and start, heading_deg, turn)"),
    (("path: {type: race_track, straight: 30, radius: 12, start: [0, 0], heading_deg: 0}",
      "path: {type: segments, pieces: []}"),
     "s.yaml:10:32: error: a segments path needs at least one piece (at path.pieces)"),
    (("name: port", "name: leader"), "s.yaml:13:12: error: duplicate vehicle name 'leader' "
                                     "(at vehicles[1].name); vehicles[0] has it already"),
    (("graph: complete", "graph: {edges: [[0, 1], [1, 7]]}"),
     "s.yaml:15:25: error: expected a pair of distinct vehicle indices in 0..2, got [1, 7]"),
    (("scenario: example", "scenario: /abs"),
     "s.yaml:4:11: error: '/abs' is not a simple name (at scenario)"),
    (("scenario: example", "scenario: ../../etc/x"),
     "s.yaml:4:11: error: '../../etc/x' is not a simple name (at scenario)"),
])
def test_review_findings_are_single_located_errors(tmp_path: Path, capsys,
                                                   change: tuple[str, str], located: str) -> None:
    assert change[0] in EXAMPLE
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace(*change))
    assert located in err and err.endswith("1 error\n"), err


def test_a_team_over_the_cap_is_located(tmp_path: Path, capsys) -> None:
    many = "".join(f"  - {{name: v{k}}}\n" for k in range(1001))
    text = re.sub(r"^vehicles:\n(  - .*\n)+", "vehicles:\n" + many, EXAMPLE, flags=re.M)
    err = simulate_err(tmp_path, capsys, text.replace("graph: complete", "graph: line"))
    assert "s.yaml:12:3: error: 1001 vehicles: at most 1000 (at vehicles)" in err


def test_protocol_option_naming_a_folder_says_so(tmp_path: Path, capsys) -> None:
    assert main(["simulate", "example", "--protocol", str(tmp_path)]) == 2
    assert f"protocol file {tmp_path} is a folder (at --protocol)" in capsys.readouterr().err


@pytest.mark.parametrize("s", ["5e18", "1e19", "1e20", "-1e12"])
def test_a_start_far_out_on_the_path_is_located(tmp_path: Path, capsys, s: str) -> None:
    """Regression: `start: {s: 1e20}` hung `hybrid simulate`; such a start is no place on a
    path that a float arc length can move along."""
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace(
        "{name: port, preset: farol, offset: -5, start: {s: 4}}",
        f"{{name: port, preset: farol, offset: -5, start: {{s: {s}}}}}"))
    assert re.search(r"s\.yaml:13:\d+: error: start arc length -?\de\+\d+ m is out of range "
                     r"\[-1e\+09, 1e\+09\] \(at vehicles\[1\]\.start\.s\)", err), err
    assert err.endswith("1 error\n")


def test_a_duration_shorter_than_a_step_is_located(tmp_path: Path, capsys) -> None:
    """Regression: duration 0.005 with step 0.01 simulated 0 s and exited 0 silently."""
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace("duration: 3", "duration: 0.005"))
    assert ("s.yaml:7:11: error: expected a duration of at least one step (0.01 s), got "
            "0.005 s (at duration)") in err


@pytest.mark.parametrize(("change", "located"), [
    (("duration: 3", "duration: 3.005"),
     "s.yaml:7:11: error: expected a duration that is a multiple of the step 0.01 s, got 3.005 s "
     "(300.5 steps) (at duration); the run is a whole number of steps: give 3 s or 3.01 s"),
    (("duration: 3\nstep: 0.01", "step: 0.07"),
     "s.yaml:7:7: error: expected a duration that is a multiple of the step 0.07 s, got 600 s "
     "(8571.42857143 steps), the default duration (at step); the run is a whole number of "
     "steps: give 599.97 s or 600.04 s"),
])
def test_a_duration_that_is_not_whole_steps_is_located(tmp_path: Path, capsys,
                                                       change: tuple[str, str],
                                                       located: str) -> None:
    """Regression: duration 3.005 at step 0.01 simulated 3 s (and 20.004 at step 0.007
    simulated 20.006 s) without a word."""
    text = EXAMPLE.replace(*change).replace("sample_every: 0.1", "sample_every: 0.7")
    assert change[0] in EXAMPLE
    err = simulate_err(tmp_path, capsys, text)
    assert located in err and err.endswith("\n1 error\n"), err


def test_durations_of_whole_steps_load_despite_float_noise(tmp_path: Path) -> None:
    f = scenario(tmp_path, EXAMPLE.replace("duration: 3", "duration: 0.3").replace(
        "step: 0.01", "step: 0.1"))
    sc = load_scenario(f)  # 0.3 / 0.1 is 2.9999999999999996
    assert (sc.duration, sc.step) == (0.3, 0.1)
    assert sc.with_overrides(duration=0.7).duration == 0.7


PORT = "{name: port, preset: farol, offset: -5, start: {s: 4}}"
COORDINATION = "{u_f: 0.5, K_u: 0.1, K_sn: 110, u_min: 0.0, u_max: 1.0, form: laplacian}"
FAROL_TOP = "the top speed 1.618 m/s of vehicles[0] (farol) (at coordination.{})"


@pytest.mark.parametrize(("change", "located"), [
    # offsets: -1e300 and -1e7 (outer lanes) ran silently on lanes 1e300 m away
    ((PORT, PORT.replace("-5", "-1e300")),
     "13:41: error: lane offset -1e+300 m is out of range [-1e+06, 1e+06] "
     "(at vehicles[1].offset)"),
    ((PORT, PORT.replace("-5", "-1.0e7")),
     "13:41: error: lane offset -1e+07 m is out of range [-1e+06, 1e+06]"),
    ((PORT, PORT.replace("-5", "1e300")), "13:41: error: lane offset 1e+300 m is out of range"),
    ((PORT, PORT.replace("-5", ".nan")), "13:41: error: expected a number, got float nan"),
    ((PORT, PORT.replace("-5", "-.inf")), "13:41: error: expected a number, got float -inf"),
    # start speeds: 1e300 and 100 m/s ran (the rms errors of a vehicle that shoots off)
    ((PORT, PORT.replace("{s: 4}", "{s: 4, speed: 1e300}")),
     "13:66: error: start speed 1e+300 m/s is faster than the vehicle's top speed 1.618 m/s "
     "(farol) (at vehicles[1].start.speed); the top speed is the steady speed with both "
     "thrusters at full force (f_max)"),
    ((PORT, PORT.replace("{s: 4}", "{s: 4, speed: 5}")),
     "13:66: error: start speed 5 m/s is faster than the vehicle's top speed 1.618 m/s"),
    ((PORT, PORT.replace("{s: 4}", "{s: 4, speed: -1}")),
     "13:66: error: -1 is out of range [0, inf) (at vehicles[1].start.speed)"),
    ((PORT, PORT.replace("{s: 4}", "{s: 4, speed: .inf}")),
     "13:66: error: expected a number, got float inf (at vehicles[1].start.speed)"),
    # formation speeds: u_f 10 was a traceback (an unstable yaw LQR), 1e300 one of scipy's,
    # u_f 0 a run that stands still, u_max 1e300 a cap that caps nothing
    ((COORDINATION, COORDINATION.replace("u_f: 0.5", "u_f: 10").replace("u_max: 1.0",
                                                                       "u_max: 20")),
     "17:21: error: u_f 10 m/s is faster than " + FAROL_TOP.format("u_f")),
    ((COORDINATION, COORDINATION.replace("u_f: 0.5", "u_f: 1e300").replace("u_max: 1.0",
                                                                          "u_max: 1e300")),
     "17:21: error: u_f 1e+300 m/s is faster than " + FAROL_TOP.format("u_f")),
    ((COORDINATION, COORDINATION.replace("u_f: 0.5", "u_f: 0")),
     "17:21: error: expected a positive number, got 0 (at coordination.u_f)"),
    ((COORDINATION, COORDINATION.replace("u_f: 0.5", "u_f: .nan")),
     "17:21: error: expected a number, got float nan (at coordination.u_f)"),
    ((COORDINATION, COORDINATION.replace("u_max: 1.0", "u_max: 1e300")),
     "17:66: error: u_max 1e+300 m/s is faster than " + FAROL_TOP.format("u_max")),
    # the current: 1e300 m/s gave an infinite cross-track error, exit 0
    (("current: [0.0, 0.0]", "current: [1e300, 0.0]"),
     "24:10: error: a current of 1e+300 m/s is out of range [0, 20] m/s (at current)"),
    (("current: [0.0, 0.0]", "current: [15, -15]"),
     "24:10: error: a current of 21.2132 m/s is out of range [0, 20] m/s (at current)"),
    (("current: [0.0, 0.0]", "current: [.inf, 0.0]"),
     "24:11: error: expected a number, got float inf (at current[0])"),
])
def test_offsets_and_speeds_out_of_range_are_located(tmp_path: Path, capsys,
                                                     change: tuple[str, str],
                                                     located: str) -> None:
    assert change[0] in EXAMPLE
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace(*change))
    assert f"s.yaml:{located}" in err and "Traceback" not in err, err
    assert err.endswith(("\n1 error\n", "\n2 errors\n")), err  # u_max with u_f: 2


def test_the_top_speed_of_a_slower_vehicle_bounds_the_formation_speed(tmp_path: Path,
                                                                      capsys) -> None:
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace(PORT, PORT.replace(
        "preset: farol,", "preset: farol, params: {f_max: 2},")))
    assert ("s.yaml:17:21: error: u_f 0.5 m/s is faster than the top speed 0.3814 m/s of "
            "vehicles[1] (farol*) (at coordination.u_f)") in err
    assert "s.yaml:17:66: error: u_max 1 m/s is faster than the top speed 0.3814 m/s" in err


def test_offsets_and_speeds_within_range_load(tmp_path: Path) -> None:
    text = EXAMPLE.replace(PORT, "{name: port, preset: farol, offset: -1.0e6, "
                                 "start: {s: 4, speed: 1.6}}").replace(
        "{name: leader, preset: farol, offset: 0, start: {s: 0}}",
        "{name: leader, preset: ist2013, offset: 0, start: {s: 0, speed: 0}}").replace(
        "u_f: 0.5", "u_f: 1.6").replace("u_max: 1.0", "u_max: 1.6").replace(
        "current: [0.0, 0.0]", "current: [10, 0]")
    sc = load_scenario(scenario(tmp_path, text))
    assert [(v.offset, v.speed) for v in sc.vehicles] == [(0.0, 0.0), (-1e6, 1.6), (5.0, 1.6)]
    assert sc.consensus.u_f == 1.6 and sc.current == (10.0, 0.0)


RACE_TRACK = "path: {type: race_track, straight: 30, radius: 12, start: [0, 0], heading_deg: 0}"


@pytest.mark.parametrize(("path", "located"), [
    # path.start [1e300, 0] ran and reported "rms 0.000 m" (positions too coarse to move)
    ("start: [1e300, 0], heading_deg: 0}",
     "10:60: error: path start 1e+300 m is out of range [-1e+09, 1e+09] (at path.start[0])"),
    ("start: [0, -1.0e10], heading_deg: 0}",
     "10:63: error: path start -1e+10 m is out of range [-1e+09, 1e+09] (at path.start[1])"),
    ("start: [.nan, 0], heading_deg: 0}", "10:60: error: expected a number, got float nan"),
    # a heading of 1e300 deg was "closed path does not return to its start"
    ("start: [0, 0], heading_deg: 1e300}",
     "10:80: error: 1e+300 is out of range [-360, 360] (at path.heading_deg)"),
])
def test_a_path_start_far_out_is_located(tmp_path: Path, capsys, path: str,
                                         located: str) -> None:
    text = EXAMPLE.replace("start: [0, 0], heading_deg: 0}", path)
    err = simulate_err(tmp_path, capsys, text)
    assert f"s.yaml:{located}" in err and err.endswith("\n1 error\n"), err


@pytest.mark.parametrize(("path", "located"), [
    # a 1e300 m race-track ran: the vehicle starting 3 m behind 0 started at 0
    ("{type: race_track, straight: 1e300, radius: 12}",
     "10:7: error: the path is 2e+300 m long (a lap or end to end), more than 1e+09 m (at path)"),
    ("{type: segments, pieces: [{line: 10}, {arc: {radius: 20, angle_deg: 1e300}}]}",
     "10:7: error: the path is 3.49066e+299 m long"),
    # 1e8 legs did not finish building the path in minutes
    ("{type: lawn_mower, leg: 50, spacing: 20, legs: 100000000}",
     "10:54: error: expected at most 10,000 legs, got 100,000,000 (at path.legs)"),
])
def test_a_path_too_long_to_resolve_is_located(tmp_path: Path, capsys, path: str,
                                               located: str) -> None:
    err = simulate_err(tmp_path, capsys, with_path(path))
    assert f"s.yaml:{located}" in err and err.endswith("\n1 error\n"), err


def test_paths_within_range_load(tmp_path: Path) -> None:
    sc = load_scenario(scenario(tmp_path, EXAMPLE.replace(
        RACE_TRACK, "path: {type: race_track, straight: 4.9e8, radius: 12, start: [1e9, -1e9], "
        "heading_deg: -360}")))
    assert sc.path.point(0.0) == pytest.approx((1e9, -1e9))


CONTROL = "{surge_gain: 1.0, v_max: 1.0, r_max: 0.4, psi_max: 0.15, sway_feedback: false}"
GUIDANCE = "{mode: ilos, delta: 5, sigma: 0.5}"


@pytest.mark.parametrize(("change", "located"), [
    # all of these ran without complaint (delta 1e-300 and v_max 1e-300 were tracebacks)
    ((COORDINATION, COORDINATION.replace("K_sn: 110", "K_sn: 1e300")),
     "17:42: error: K_sn 1e+300 m is out of range [0.001, 1e+09] m (at coordination.K_sn); "
     "K_sn is the length that one unit of the normalised parameter S stands for"),
    ((COORDINATION, COORDINATION.replace("K_sn: 110", "K_sn: 1e-300")),
     "17:42: error: K_sn 1e-300 m is out of range [0.001, 1e+09] m"),
    ((COORDINATION, COORDINATION.replace("K_sn: 110", "K_sn: 0")),
     "17:42: error: expected a positive number, got 0 (at coordination.K_sn)"),
    ((COORDINATION, COORDINATION.replace("K_u: 0.1", "K_u: 1e300")),
     "17:31: error: K_u 1e+300 1/s is out of range [0, 100] 1/s (at coordination.K_u)"),
    ((COORDINATION, COORDINATION.replace("K_u: 0.1", "K_u: -1")),
     "17:31: error: -1 is out of range [0, inf) (at coordination.K_u)"),
    ((CONTROL, CONTROL.replace("surge_gain: 1.0", "surge_gain: 1e300")),
     "18:23: error: surge_gain 1e+300 1/s is too high for the step 0.01 s: expected less than "
     "2 / step = 200 1/s (at control.surge_gain)"),
    ((CONTROL, CONTROL.replace("surge_gain: 1.0", "surge_gain: 200")),
     "18:23: error: surge_gain 200 1/s is too high for the step 0.01 s"),
    ((CONTROL, CONTROL.replace("v_max: 1.0", "v_max: 1e-300")),
     "18:35: error: v_max 1e-300 m/s is out of range [1e-06, 1e+06] m/s (at control.v_max)"),
    ((CONTROL, CONTROL.replace("r_max: 0.4", "r_max: 1e300")),
     "18:47: error: r_max 1e+300 rad/s is out of range [1e-06, 1e+06] rad/s (at control.r_max)"),
    ((CONTROL, CONTROL.replace("psi_max: 0.15", "psi_max: 4")),
     "18:61: error: psi_max 4 rad is out of range [1e-06, 3.14159] rad (at control.psi_max)"),
    ((GUIDANCE, GUIDANCE.replace("delta: 5", "delta: 1e-300")),
     "19:31: error: delta 1e-300 m is out of range [0.001, 1e+09] m (at guidance.delta)"),
    ((GUIDANCE, GUIDANCE.replace("delta: 5", "delta: 1e300")),
     "19:31: error: delta 1e+300 m is out of range [0.001, 1e+09] m (at guidance.delta)"),
    ((GUIDANCE, GUIDANCE.replace("sigma: 0.5", "sigma: 1e300")),
     "19:41: error: sigma 1e+300 m/s is out of range [0, 1000] m/s (at guidance.sigma)"),
])
def test_gains_out_of_range_are_located(tmp_path: Path, capsys, change: tuple[str, str],
                                        located: str) -> None:
    assert change[0] in EXAMPLE
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace(*change))
    assert f"s.yaml:{located}" in err and "Traceback" not in err, err
    assert err.endswith("\n1 error\n"), err


def test_gains_within_range_load(tmp_path: Path) -> None:
    text = EXAMPLE.replace(COORDINATION, COORDINATION.replace("K_u: 0.1", "K_u: 100").replace(
        "K_sn: 110", "K_sn: 1e-3")).replace(CONTROL, CONTROL.replace(
            "surge_gain: 1.0", "surge_gain: 199").replace("psi_max: 0.15", "psi_max: 3.14159")
    ).replace(GUIDANCE, "{mode: ilos, delta: 1e-3, sigma: 1000}")
    sc = load_scenario(scenario(tmp_path, text))
    assert (sc.consensus.K_u, sc.consensus.K_sn, sc.surge_gain) == (100.0, 1e-3, 199.0)
    assert sc.bryson[2] == 3.14159 and (sc.guidance.delta, sc.guidance.sigma) == (1e-3, 1e3)


def fast_team(params: str, u_f: float) -> str:
    """The example with every vehicle's ``params`` and u_f = u_max = ``u_f``."""
    return EXAMPLE.replace("preset: farol,", f"preset: farol, params: {params},").replace(
        "u_f: 0.5", f"u_f: {u_f:g}").replace("u_max: 1.0", f"u_max: {u_f:g}")


@pytest.mark.parametrize(("text", "located"), [
    # f_max 1000 makes the top speed 8.5 m/s; with the yaw moment of farol (arm 0.0054 m)
    # u_f 5 m/s gave an unstable yaw LQR: a ValueError traceback
    (fast_team("{f_max: 1000, arm: 0.0054}", 5),
     "17:21: error: u_f 5 m/s is too fast for the yaw LQR of vehicles[0] (farol*), designed at "
     "u_f: its closed loop without sway feedback is unstable (poles 0.529±0.773j) (at "
     "coordination.u_f); expected u_f at most 3.73 m/s for this vehicle, or "
     "control.sway_feedback: true"),
    # negative sway damping: unstable at every speed (a ValueError traceback)
    (EXAMPLE.replace(PORT, PORT.replace("preset: farol,", "preset: farol, params: {Y_v: 55.1},")),
     "13:47: error: with Y_v 55.1 the yaw LQR of vehicles[1] (farol*) has no stable design at "
     "u_f 0.5 m/s: its closed loop without sway feedback is unstable (poles 0.856, 1.46) (at "
     "vehicles[1].params.Y_v); expected a Y_v for which the sway-yaw model linearised at u_f "
     "can be stabilised (preset farol has -55.1)"),
    # scipy's LinAlgError traceback
    (EXAMPLE.replace(PORT, PORT.replace("preset: farol,", "preset: farol, params: {m: 1e300},")),
     "13:45: error: with m 1e+300 the yaw LQR of vehicles[1] (farol*) has no stable design at "
     "u_f 0.5 m/s: the Riccati equation has no stabilising solution"),
    # a zero sway mass: a ZeroDivisionError traceback
    (EXAMPLE.replace(PORT, PORT.replace("preset: farol,", "preset: farol, params: {Y_vdot: 30},")),
     "13:50: error: m_v = m - Y_vdot = 0 kg must be positive (at vehicles[1].params.Y_vdot); it "
     "is the sway mass with added mass (SNAME added-mass derivatives are negative: Y_vdot < m)"),
], ids=["u_f-too-fast", "Y_v", "m", "Y_vdot"])
def test_a_yaw_lqr_that_cannot_be_designed_is_located(tmp_path: Path, capsys, text: str,
                                                      located: str) -> None:
    err = simulate_err(tmp_path, capsys, text)
    assert f"s.yaml:{located}" in err and "Traceback" not in err, err
    assert err.endswith("\n1 error\n"), err


def test_a_fast_vehicle_whose_yaw_lqr_designs_runs(tmp_path: Path, capsys) -> None:
    f = scenario(tmp_path, fast_team("{f_max: 1000, arm: 0.0054}", 3.73))
    assert main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "run")]) == 0
    assert "rms" in capsys.readouterr().out


def test_a_formation_speed_above_u_max_and_the_top_speed_reports_both(tmp_path: Path,
                                                                     capsys) -> None:
    """u_f 3 > u_max 1 said only "need u_min <= u_f <= u_max" (at coordination): the top speed
    error came once that was fixed."""
    err = simulate_err(tmp_path, capsys, EXAMPLE.replace("u_f: 0.5", "u_f: 3"))
    assert ("s.yaml:17:21: error: u_f 3 m/s is faster than u_max 1 m/s (at coordination.u_f); "
            "expected u_min <= u_f <= u_max") in err
    assert "s.yaml:17:21: error: u_f 3 m/s is faster than " + FAROL_TOP.format("u_f") in err
    assert err.endswith("\n2 errors\n"), err


def test_speeds_out_of_order_are_located_at_the_given_speed(tmp_path: Path, capsys) -> None:
    text = EXAMPLE.replace(COORDINATION, "{u_min: 0.6, u_max: 0.4}")
    err = simulate_err(tmp_path, capsys, text)
    assert ("s.yaml:17:23: error: u_min 0.6 m/s is faster than u_f 0.5 m/s (the default) (at "
            "coordination.u_min)") in err
    assert "s.yaml:17:35: error: u_max 0.4 m/s is slower than u_f 0.5 m/s (the default)" in err
