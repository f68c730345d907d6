"""The library's `fsmspec.check` checks what `fsmspec check` checks, with the same defaults,
and says it in data a program can read: verdicts, per-search reports and counterexamples by
vehicle, machine and state name."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsmspec import (
    CheckResult,
    Counterexample,
    SpecError,
    build_topology,
    check,
    check_safety,
    load_protocol,
)
from fsmspec.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "protocols"
NAIVE = str(EXAMPLES / "acs_naive.yaml")
HOLD = str(ROOT / "docs" / "examples" / "hold.yaml")


def cli_json(capsys, *args: str) -> dict:
    main(["check", *args, "--json", "-q"])
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("file,n,topology,time", [
    (NAIVE, 3, "ring", "untimed"),
    (str(EXAMPLES / "acs.yaml"), 3, "line", "discrete"),
    (HOLD, 2, "ring", "untimed"),
    (str(EXAMPLES / "scs_naive.yaml"), 3, "complete", "untimed"),
])
def test_check_runs_what_the_command_line_runs_by_default(capsys, file, n, topology, time):
    result = check(file, topology, vehicles=n, time=time)
    doc = cli_json(capsys, file, "-n", str(n), "-t", topology, "--time", time)
    assert isinstance(result, CheckResult)
    assert result.verdict == doc["verdict"]
    assert [(r.verdict, r.properties, r.stats.states, r.stats.transitions)
            for r in result.reports] == \
        [(run["verdict"], tuple(run["properties"]), run["statistics"]["states"],
          run["statistics"]["transitions"]) for run in doc["runs"]]
    assert result.exit_code == {"holds": 0, "violated": 1, "inconclusive": 3}[result.verdict]


def test_a_protocol_object_and_a_graph_give_the_same_result_as_a_path_and_a_name():
    a = check(load_protocol(NAIVE), build_topology("ring", 3))
    b = check(NAIVE, "ring", vehicles=3)
    assert [r.stats.states for r in a.reports] == [r.stats.states for r in b.reports]
    assert (a.verdict, a.kind, a.properties) == (b.verdict, b.kind, ("deadlock", "livelock"))


def test_the_deadlock_counterexample_names_vehicles_machines_and_states():
    result = check(NAIVE, "ring", vehicles=3, properties="deadlock")
    cx = result.counterexample
    assert isinstance(cx, Counterexample) and result.kind == "deadlock"
    assert len(cx) == len(result.violation.trace) == 9 and cx.cycle_start is None
    first = cx.steps[0]
    assert (first.number, first.cause, first.input) == (1, "input", "threshold")
    move = first.moves[0]
    assert (move.vehicle, move.machine, move.source, move.target) == (0, "link->1", "Idle", "Wait")
    assert first.per_vehicle == {0: "link->1: Idle->Wait [threshold]; !req->1 (acoustic)"}
    assert cx.initial["machines"]["v0.link->1"] == "Idle"
    assert str(cx).splitlines()[0] == "1: v0 link->1: Idle->Wait [threshold]; !req->1 (acoustic)"
    assert cx.steps[-1].state["machines"]["v1.link->2"] == "Wait"


def test_a_livelock_counterexample_is_a_lasso():
    result = check(HOLD, "ring", vehicles=2, properties=["livelock"])
    assert (result.verdict, result.kind, result.properties) == ("violated", "livelock",
                                                                ("livelock",))
    cx = result.counterexample
    assert cx.cycle_start is not None and 0 <= cx.cycle_start < len(cx)
    assert "cycle:" in str(cx).splitlines()


def test_a_holding_check_has_no_counterexample():
    result = check(str(EXAMPLES / "acs.yaml"), "line", vehicles=3, time="discrete")
    assert (result.verdict, result.kind, result.counterexample, result.violation) == \
        ("holds", "", None, None)
    assert result.properties == ("deadlock", "invariants", "livelock")


def test_check_safety_is_one_safety_search():
    report = check_safety(load_protocol(NAIVE), build_topology("ring", 3))
    assert (report.verdict, report.kind, report.properties) == ("violated", "deadlock",
                                                                ("deadlock", "invariants"))


@pytest.mark.parametrize("kwargs,message", [
    ({"properties": "deadlok"}, "unknown property 'deadlok'"),
    ({"properties": "invariants"}, "declares no invariants"),
    ({"symmetry": True, "compositional": True}, "two ways to check"),
    ({"search": "dfs", "symmetry": True}, "--search dfs runs unreduced"),
    ({"coverage": True, "properties": "livelock"}, "--coverage reports with the search"),
])
def test_options_that_cannot_run_are_refused_as_on_the_command_line(kwargs, message):
    with pytest.raises(SpecError, match=message):
        check(str(EXAMPLES / "acs_naive.yaml"), "ring", vehicles=2, **kwargs)
