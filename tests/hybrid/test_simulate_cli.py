"""`hybrid simulate` on bad options, unwritable run folders, Ctrl-C and a reused folder."""

from __future__ import annotations

import errno
import json
import re
from pathlib import Path

import pytest

import hybrid.run.outputs
import hybrid.run.simulate
import hybrid.scenario.loader
import hybrid.team.formation
from hybrid.cli import main
from hybrid.comms.monitor import Violation

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["simulate", "example", "--duration", "3", "--no-plots"]


def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any simulation fail the test: the error must come before it."""
    def refuse(*_a: object, **_k: object) -> None:
        raise AssertionError("simulated before checking the options")
    monkeypatch.setattr(hybrid.run.simulate, "simulate", refuse)


@pytest.mark.parametrize(("args", "message"), [
    (["--duration", "inf"], "expected a positive, finite number of seconds, got inf (at "
                            "--duration)"),
    (["--duration", "nan"], "(at --duration)"),
    (["--seed", "-1"], "expected a seed >= 0, got -1 (at --seed)"),
    (["--duration", "0.005"], "expected a duration of at least one step (0.01 s), got 0.005 s "
                              "(at --duration)"),  # regression: simulated 0 s, exit 0
    (["--duration", "3.005"], "expected a duration that is a multiple of the step 0.01 s, got "
                              "3.005 s (300.5 steps) (at --duration); the run is a whole number "
                              "of steps: give 3 s or 3.01 s"),  # regression: simulated 3 s
])
def test_bad_duration_and_seed_exit_2_naming_the_option(tmp_path: Path, capsys, monkeypatch,
                                                        args: list[str], message: str) -> None:
    no_simulation(monkeypatch)
    assert main([*QUICK, "--out", str(tmp_path / "run"), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["file", "proc"])
def test_unusable_out_is_reported_before_the_run(tmp_path: Path, capsys, monkeypatch,
                                                 kind: str) -> None:
    no_simulation(monkeypatch)
    out = tmp_path / "taken"
    out.write_text("not a folder\n", encoding="utf-8")
    if kind == "proc":
        out = Path("/proc/hybrid-run")
    assert main([*QUICK, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "(at --out)" in err
    assert ("exists and is not a folder" if kind == "file" else "cannot create the folder") in err


def test_a_failed_write_is_a_clean_error_with_the_summary(tmp_path: Path, capsys,
                                                          monkeypatch) -> None:
    def full(*_a: object, **_k: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(hybrid.run.outputs, "write_timeseries", full)
    out = tmp_path / "run"
    assert main([*QUICK, "--out", str(out)]) == 3
    cap = capsys.readouterr()
    assert "along-path formation error" in cap.out and f"run folder: {out}" in cap.out
    assert f"error: cannot write {out / 'timeseries.csv'}: No space left on device" in cap.err


def test_ctrl_c_writes_the_partial_run_and_exits_130(tmp_path: Path, capsys,
                                                     monkeypatch) -> None:
    real, calls = hybrid.team.formation.formation_kernel, [0]

    def kernel(*args: object) -> int:
        calls[0] += 1
        if calls[0] == 300:
            raise KeyboardInterrupt
        return real(*args)
    monkeypatch.setattr(hybrid.team.formation, "formation_kernel", kernel)
    out = tmp_path / "run"
    assert main(["simulate", "example", "--duration", "100000", "--no-plots",
                 "--out", str(out)]) == 130
    cap = capsys.readouterr()
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["interrupted"] and not m["completed"] and 0 < m["duration_s"] < 100000
    assert f"interrupted at t = {m['duration_s']:g} s: the partial run is in {out}" in cap.err
    assert "INTERRUPTED (Ctrl-C)" in cap.out
    assert (out / "timeseries.csv").stat().st_size > 0


def test_a_reused_run_folder_keeps_only_this_runs_outputs(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    (out / "plots").mkdir(parents=True)
    for name in ("plots/links.png", "plots/trajectories.png", "violation.json"):
        (out / name).write_text("from an earlier run\n", encoding="utf-8")
    assert main([*QUICK, "--seed", "7", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["animation.html", "events.jsonl",
                                                      "metrics.json", "timeseries.csv"]


def test_summary_prints_blocked_machines_and_step_causes_readably(tmp_path: Path,
                                                                  capsys) -> None:
    assert main([*QUICK, "--out", str(tmp_path / "run")]) == 0
    text = capsys.readouterr().out
    assert "warning: machines blocked at the end: v2.link->0 since 2.59 s" in text
    assert "protocol steps: 1 (threshold 1)" in text


def test_monitor_report_shows_the_variables_before_and_after(tmp_path: Path, capsys) -> None:
    """Regression: "state before" and "state after" showed control states only, identical for
    an overflowing `n := n + 1`; the variables were only in violation.json."""
    protocol = tmp_path / "counter.yaml"
    protocol.write_text((ROOT / "docs" / "examples" / "counter.yaml").read_text("utf-8"),
                        encoding="utf-8")
    assert main([*QUICK, "--out", str(tmp_path / "run"), "--protocol", str(protocol)]) == 1
    err = capsys.readouterr().err
    assert "assignment n := n + 1 gives 3, outside [0, 2]" in err
    assert ("  state before: v0.counter=Count(n=0), v1.counter=Count(n=1), "
            "v2.counter=Count(n=0)\n") in err
    assert "  state after:  v1.counter=Count(n=2) (other machines as before)" in err


def test_monitor_report_says_when_no_machine_changed() -> None:
    state = {"machines": {"v0.link->1": "Wait", "v1.link->0": "Idle"}, "variables": {}}
    text = Violation(1.0, "not-a-transition", "the step is not enabled in this state",
                     "v0.link->1: Idle->Wait [threshold]", state, state).report()
    assert text.endswith("  state before: v0.link->1=Wait, v1.link->0=Idle\n"
                         "  state after:  machines as before")


def test_the_monitor_checks_invariants_too_large_to_table(tmp_path, capsys) -> None:
    """acs.yaml on the complete graph of 12: one vehicle's `modem-serves-one-link` reads 11
    machines, too many to table (the checker refuses it). The simulator ran into that error;
    its monitor now evaluates such an instance at every protocol step."""
    vehicles = "".join(f"  - {{name: v{i}, offset: {i * 0.5}, start: {{s: {2 * i}}}}}\n"
                       for i in range(12))
    scenario = tmp_path / "twelve.yaml"
    scenario.write_text("protocol: acs\nduration: 60\npath: {type: race_track}\n"
                        f"graph: complete\nvehicles:\n{vehicles}")
    out = tmp_path / "r"
    assert main(["simulate", str(scenario), "--no-plots", "--out", str(out)]) == 0
    steps = re.search(r"protocol steps: (\d+)", capsys.readouterr().out)
    assert steps and int(steps.group(1)) > 20  # each checked against all 12 instances
    sim = hybrid.run.simulate.Simulation(hybrid.scenario.loader.load_scenario(str(scenario)))
    assert len(sim.net.direct_conjuncts) == 12 and sim.net.invariant_errors
