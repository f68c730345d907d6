"""`hybrid replay TRACE.json`: counterexamples of `fsmspec check --trace-out` driven through the
simulator — acs_naive's deadlock on three vehicles, acs_v1's livelock lasso on two, and traces
that do not fit the scenario."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fsmspec.cli.main import main as fsmspec_main
from hybrid.cli import main

ROOT = Path(__file__).resolve().parents[2]
PROTOCOLS = ROOT / "examples" / "protocols"
EXAMPLE = ROOT / "hybrid" / "data" / "example.scenario.yaml"


def trace_of(tmp: Path, name: str, *args: str) -> Path:
    """The counterexample of examples/protocols/NAME.yaml, as `fsmspec check` writes it."""
    out = tmp / f"{name}.json"
    assert fsmspec_main(["check", str(PROTOCOLS / f"{name}.yaml"), "-q", *args,
                         "--trace-out", str(out)]) == 1
    return out


def pair_scenario(tmp: Path) -> Path:
    """The example with its first two vehicles on a line (the team of a two-vehicle trace)."""
    text = EXAMPLE.read_text(encoding="utf-8")
    text = text.replace("scenario: example", "scenario: pair").replace(
        "graph: complete", "graph: line").replace("protocol: acs", f"protocol: "
                                                  f"{ROOT / 'hybrid' / 'data' / 'acs.yaml'}")
    lines = [ln for ln in text.splitlines() if "name: starboard" not in ln]
    path = tmp / "pair.scenario.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def naive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return trace_of(tmp_path_factory.mktemp("naive"), "acs_naive", "-n", "3", "-p", "deadlock")


def test_the_naive_deadlock_replayed_leaves_the_links_stuck(naive: Path, tmp_path: Path,
                                                           capsys) -> None:
    out = tmp_path / "run"
    assert main(["replay", str(naive), "--scenario", "example", "--duration", "120",
                 "--no-plots", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["protocol"] == "acs_naive.yaml"
    rep = m["replay"]
    assert [s["number"] for s in rep["steps"]] == list(range(1, 10)) and rep["completed"]
    assert rep["physical"] + rep["forced"] == 9
    assert {s["how"] for s in rep["steps"]} <= {"physical", "forced"}
    # the deadlock: every machine stuck, no link ever exchanges again
    stuck = {"v0.link->1", "v0.link->2", "v1.link->0", "v1.link->2", "v2.link->0", "v2.link->1"}
    assert set(m["blocked_machines_at_end"]) == stuck
    assert set(rep["after"]["stuck_machines"]) == stuck
    assert rep["after"]["protocol_steps"] == 0 and m["protocol_steps"] == 9
    assert rep["after"]["links_never_exchanging"] == ["0-1", "0-2", "1-2"]
    assert m["optical_messages"] == 0
    assert "realized physically" in text and "stuck: v0.link->1 in Wait" in text
    # the run folder of simulate, animation included, with the forced steps marked
    page = (out / "animation.html").read_text(encoding="utf-8")
    data = json.loads(re.search(r"^const D = (.*);$", page, re.M).group(1))
    assert data["title"].endswith("; replay of acs_naive.json (deadlock)")
    assert data["forced"] == [s["index"] for s in rep["steps"] if s["how"] == "forced"]
    assert sum(p["lost"] is not None for p in data["packets"]) == 3  # the three acks


def test_a_replayed_lasso_repeats_its_cycle(tmp_path: Path, capsys) -> None:
    trace = trace_of(tmp_path, "acs_v1", "-n", "2", "-t", "line", "--time", "discrete",
                     "-p", "livelock")
    doc = json.loads(trace.read_text(encoding="utf-8"))
    c = doc["cycle_start"]
    moves = [s["step"] for s in doc["counterexample"][1:] if s["kind"] != "tick"]
    cycle = [k for k in moves if k > c]
    assert c is not None and cycle
    out = tmp_path / "run"
    assert main(["replay", str(trace), "--scenario", str(pair_scenario(tmp_path)),
                 "--repeat", "2", "--duration", "200", "--no-plots", "--no-animation",
                 "--out", str(out)]) == 0
    rep = json.loads((out / "metrics.json").read_text(encoding="utf-8"))["replay"]
    assert rep["completed"] and rep["cycle_repeats"] == 2
    assert [(s["number"], s["repetition"]) for s in rep["steps"]] == \
        [(k, 0) for k in moves] + [(k, r) for r in (1, 2) for k in cycle]
    times = [s["time"] for s in rep["steps"]]
    assert times == sorted(times) and times[-1] < 200
    assert "cycle of" in capsys.readouterr().out
    assert not (out / "animation.html").exists()


def test_a_trace_of_another_team_is_a_located_error(naive: Path, tmp_path: Path,
                                                    capsys) -> None:
    assert main(["replay", str(naive), "--scenario", str(pair_scenario(tmp_path)),
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    line = next(k for k, ln in enumerate(naive.read_text().splitlines(), 1) if '"vehicles"' in ln)
    assert f"{naive}:{line}:" in err and "the trace has 3 vehicles but scenario pair has 2" in err
    assert "Traceback" not in err and not (tmp_path / "run" / "metrics.json").exists()


def test_a_step_not_of_the_protocol_is_a_located_error(naive: Path, tmp_path: Path,
                                                       capsys) -> None:
    doc = json.loads(naive.read_text(encoding="utf-8"))
    doc["counterexample"][2]["moves"][0]["to"] = "Comm"  # Idle -> Comm: no such transition
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    assert main(["replay", str(bad), "--duration", "10", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    lines = bad.read_text().splitlines()
    line = next(k for k, ln in enumerate(lines, 1) if ln.strip() == '"step": 2,') - 1
    assert f"{bad}:{line}:5: error:" in err  # the "{" that opens step 2
    assert "step 2 is not a step of protocol acs_naive" in err and "the steps there:" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(("text", "message"), [
    ("[1, 2]", "expected the JSON object of `fsmspec check --trace-out FILE.json`"),
    ('{"protocol": "acs_naive"}', "missing 'file'"),
    ("{not json", "error"),
])
def test_a_file_that_is_no_trace_is_a_located_error(tmp_path: Path, capsys, text: str,
                                                    message: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(text, encoding="utf-8")
    assert main(["replay", str(bad), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:1:" in err and message in err and "Traceback" not in err


@pytest.mark.parametrize(("args", "message"), [
    (["--repeat", "-1"], "expected a number of repetitions >= 0, got -1 (at --repeat)"),
    (["--patience", "inf"], "(at --patience)"),
])
def test_bad_replay_options_exit_2(naive: Path, tmp_path: Path, capsys, args: list[str],
                                   message: str) -> None:
    assert main(["replay", str(naive), "--out", str(tmp_path / "run"), *args]) == 2
    assert message in capsys.readouterr().err


def test_a_trace_on_another_graph_is_a_located_error(tmp_path: Path, capsys) -> None:
    line = trace_of(tmp_path, "acs_naive", "-n", "3", "-t", "line", "-p", "deadlock")
    assert main(["replay", str(line), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    at = next(k for k, ln in enumerate(line.read_text().splitlines(), 1) if '"topology"' in ln)
    assert f"{line}:{at}:" in err and "the trace is on topology 'line' (0-1, 1-2) but scenario " \
        "example's graph has the links 0-1, 0-2, 1-2" in err


def test_an_input_not_raised_in_time_is_forced_and_marked(naive: Path, tmp_path: Path) -> None:
    """With no patience, the first request (an estimator error past th, which no vehicle has
    at t = 0) is forced at once; the steps that wait for packets are not forced early."""
    out = tmp_path / "run"
    assert main(["replay", str(naive), "--patience", "0", "--duration", "30", "--no-plots",
                 "--no-animation", "--out", str(out)]) == 0
    steps = json.loads((out / "metrics.json").read_text(encoding="utf-8"))["replay"]["steps"]
    assert (steps[0]["number"], steps[0]["time"], steps[0]["how"]) == (1, 0.0, "forced")
    assert steps[1]["number"] == 2 and steps[1]["time"] > 0.0  # ?req waits for the packet


def test_an_invariant_violation_replayed_stops_the_run_at_its_step(tmp_path: Path,
                                                                    capsys) -> None:
    trace = tmp_path / "counter.json"
    assert fsmspec_main(["check", str(ROOT / "docs" / "examples" / "counter.yaml"), "-n", "3",
                         "-q", "--trace-out", str(trace)]) == 1
    out = tmp_path / "run"
    assert main(["replay", str(trace), "--duration", "5", "--no-plots", "--out", str(out)]) == 1
    cap = capsys.readouterr()
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    last = json.loads(trace.read_text(encoding="utf-8"))["counterexample"][-1]["step"]
    assert m["replay"]["stopped_at_step"] == last and m["violation"]["kind"] == "invariant"
    assert f"the trace's step {last} is where the monitor stopped the run" in cap.out
    assert "monitor violation" in cap.err and (out / "violation.json").is_file()
    assert (out / "animation.html").is_file()
