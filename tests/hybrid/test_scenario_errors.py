"""Scenario files that used to crash `hybrid simulate` or `hybrid sweep`: located errors, exit 2."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.scenario import DATA

EXAMPLE = (DATA / "example.scenario.yaml").read_text(encoding="utf-8").replace(
    "duration: 600", "duration: 3")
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
