"""Scenario files: the built-in example, located errors for bad files, protocol copies."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.scenario.loader import DATA, builtin_scenarios, load_scenario
from textio.errors import SpecError

ROOT = Path(__file__).resolve().parents[2]

BAD = """\
scenario: bad
protocol: acs
duration: -5
path: {type: race_trak, straight: 30}
vehicles:
  - {preset: farol, offest: 0}
  - {preset: medusa, offset: 5}
guidance: {mode: ilos, delta: zero}
graph: {edges: [[0, 7]]}
seed: 1
seed: 2
"""


def test_example_is_the_ist_trial_formation() -> None:
    sc = load_scenario("example")
    assert "example" in builtin_scenarios()
    assert [v.offset for v in sc.vehicles] == [0.0, -5.0, 5.0]
    assert {v.params.name for v in sc.vehicles} == {"farol"}
    assert sc.strategy == "acs" and Path(sc.protocol_file).name == "acs.yaml"
    assert sc.consensus.u_f == 0.5 and sc.step == 0.01 and sc.duration == 600.0
    assert math.isclose(sc.path.length, 2 * 30.0 + 2 * math.pi * 12.0)
    assert sc.graph.number_of_edges() == 3


def test_bad_file_reports_every_error_with_its_location(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(BAD)
    with pytest.raises(SpecError) as exc:
        load_scenario(f)
    text = str(exc.value)
    expected = [(3, "expected a positive number"), (4, "race_trak"), (6, "unknown key 'offest'"),
                (7, "medusa"), (8, "expected a number"), (9, "vehicle indices"),
                (11, "duplicate key 'seed'")]
    for line, what in expected:
        hit = [d for d in exc.value.errors if d.location and d.location.line == line]
        assert hit, f"no error on line {line}: {text}"
        assert any(what in str(d) for d in hit), text
    assert all(str(d).startswith(f"{f}:") for d in exc.value.errors)
    assert "did you mean 'offset'?" in text and "did you mean 'race_track'?" in text


def test_cli_exit_2_and_located_message_for_a_bad_file(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(BAD)
    assert main(["simulate", str(f), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert f"{f}:4:" in err and "errors" in err
    assert not (tmp_path / "run").exists()


def test_missing_protocol_and_bad_overrides_exit_2(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture) -> None:
    assert main(["simulate", "example", "--protocol", "nope.yaml"]) == 2
    assert main(["simulate", "example", "--duration", "-1"]) == 2
    assert main(["simulate", "no_such_file.yaml"]) == 2
    err = capsys.readouterr().err
    assert "protocol file not found" in err and \
        "no_such_file.yaml:1:1: error: cannot read a scenario file: No such file" in err


def test_builtin_protocols_are_copies_of_the_examples() -> None:
    for name in ("acs", "scs"):
        assert (DATA / f"{name}.yaml").read_text() == \
            (ROOT / "examples" / "protocols" / f"{name}.yaml").read_text()


SHORT = """\
scenario: short
protocol: scs
path: {type: circle, radius: 20}
vehicles:
  - {preset: farol, offset: 0}
  - {preset: farol, offset: 4}
"""


def test_duration_override_moves_the_default_start_of_the_error_metrics(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Regression: `--duration 60` kept the default converged_after of the file's duration
    (200 s), so every error metric of the run came out empty."""
    f = tmp_path / "short.yaml"
    f.write_text(SHORT)
    sc = load_scenario(f)
    assert sc.converged_after == min(200.0, sc.duration / 3.0)
    assert sc.with_overrides(duration=60.0).converged_after == 20.0
    given = tmp_path / "given.yaml"
    given.write_text(SHORT + "output: {converged_after: 5}\n")
    assert load_scenario(given).with_overrides(duration=60.0).converged_after == 5.0
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--duration", "60", "--no-plots", "--out", str(out)]) == 0
    assert "error after 20 s: rms" in capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text())
    assert m["converged_after_s"] == 20.0


def test_a_protocol_file_named_scs_something_runs_scs_estimators(tmp_path: Path) -> None:
    """Regression: only acs.yaml/scs.yaml selected the strategy, so scs_naive.yaml ran with
    ACS estimators unless the scenario said otherwise."""
    naive = str(ROOT / "examples" / "protocols" / "scs_naive.yaml")
    f = tmp_path / "naive.yaml"
    f.write_text(SHORT.replace("protocol: scs", f"protocol: {naive}"))
    assert load_scenario(f).strategy == "scs"
    assert load_scenario("example").with_overrides(protocol=naive).strategy == "scs"
    v1 = str(ROOT / "examples" / "protocols" / "acs_v1.yaml")
    assert load_scenario(f).with_overrides(protocol=v1).strategy == "acs"
    f.write_text(SHORT.replace("protocol: scs", f"protocol: {naive}")
                 + "estimators: {strategy: acs}\n")
    assert load_scenario(f).strategy == "acs"
    ranging = str(ROOT / "examples" / "protocols" / "ranging.yaml")
    f.write_text(SHORT.replace("protocol: scs", f"protocol: {ranging}"))
    assert load_scenario(f).strategy == "acs"


def test_a_run_too_long_to_record_is_refused_before_it_starts(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Regression: duration 1e12 allocated its sample arrays first (a MemoryError traceback)."""
    f = tmp_path / "long.yaml"
    f.write_text(SHORT + "duration: 1.0e12\n")
    assert main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "a")]) == 2
    assert "more than 10,000,000: raise output.sample_every" in capsys.readouterr().err
    assert main(["simulate", "example", "--duration", "1e12", "--no-plots",
                 "--out", str(tmp_path / "b")]) == 2
    assert "(at --duration)" in capsys.readouterr().err
    f.write_text(SHORT + "duration: 1.0e6\noutput: {sample_every: 1}\n")
    assert load_scenario(f).duration == 1.0e6  # 1,000,001 samples: allowed
