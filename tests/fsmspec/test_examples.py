"""Verdicts of the shipped example protocols, through the CLI and the package API."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsmspec import build_topology, check_safety, compile_network, load_protocol
from fsmspec.cli.main import main
from verify import Limits

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "protocols"


def _file(name: str) -> str:
    return str(EXAMPLES / f"{name}.yaml")


@pytest.mark.parametrize("name", ["acs", "scs", "acs_naive", "scs_naive", "ranging"])
def test_examples_validate(name: str, capsys) -> None:
    assert main(["validate", _file(name)]) == 0
    out = capsys.readouterr()
    assert "valid protocol" in out.out
    assert "warning" not in out.err


@pytest.mark.parametrize("name", ["acs", "scs"])
@pytest.mark.parametrize("topology,n", [("ring", 2), ("line", 3), ("star", 3), ("complete", 2)])
def test_recommended_protocols_are_deadlock_free(name: str, topology: str, n: int) -> None:
    report = check_safety(load_protocol(_file(name)), build_topology(topology, n))
    assert report.verdict == "holds", report.trace
    assert report.stats.states > 10


@pytest.mark.parametrize("name", ["acs_naive", "scs_naive"])
@pytest.mark.parametrize("topology,n", [("ring", 2), ("ring", 3), ("complete", 3), ("line", 4)])
def test_naive_protocols_deadlock(name: str, topology: str, n: int) -> None:
    net_report = check_safety(load_protocol(_file(name)), build_topology(topology, n))
    assert net_report.verdict == "violated" and net_report.kind == "deadlock"
    net, trace = net_report.network, net_report.trace
    # The counterexample replays through the successor relation and ends stuck.
    state = net.initial_state
    for step, nxt in zip(trace.steps, trace.states[1:], strict=True):
        assert net.apply(state, step) == nxt
        state = nxt
    assert net.successors(state) == [] and not net.is_valid_end(state)


def test_naive_acs_ring2_counterexample_is_the_lost_answer(capsys) -> None:
    code = main(["check", _file("acs_naive"), "--vehicles", "2", "--topology", "ring"])
    out = capsys.readouterr().out
    assert code == 1
    assert "DEADLOCK" in out and "3 steps" in out
    assert "lost ack from 1" in out
    assert "not in a valid end state: v0.link->1, v1.link->0" in out


def test_json_output_carries_the_counterexample(capsys) -> None:
    code = main(["check", _file("scs_naive"), "-n", "2", "-t", "ring", "--json", "-p", "deadlock"])
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 1
    assert data["verdict"] == "violated" and data["property"] == "deadlock"
    steps = data["counterexample"]
    assert steps[0]["step"] == 0 and len(steps) == data["counterexample_length"] + 1
    assert {"moves", "sent", "received", "per_vehicle", "state"} <= set(steps[1])
    assert data["statistics"]["states"] > 0


def test_limits_give_inconclusive_exit_3(capsys) -> None:
    code = main(["check", _file("acs"), "-n", "3", "-t", "ring", "--max-states", "500",
                 "-p", "deadlock,invariants"])
    out = capsys.readouterr().out
    assert code == 3
    assert "INCONCLUSIVE" in out and "max states 500" in out
    assert "to go further: --search dfs" in out and "--compositional proves" in out
    main(["check", _file("acs"), "-n", "3", "--max-states", "500", "--search", "dfs",
          "-p", "deadlock,invariants"])
    out = capsys.readouterr().out
    assert "--search dfs" not in out and "--compositional proves" in out
    main(["check", _file("acs_symmetric"), "-n", "3", "--max-states", "500", "--symmetry",
          "-p", "deadlock"])
    out = capsys.readouterr().out
    assert "INCONCLUSIVE" in out and "--search dfs" not in out
    report = check_safety(load_protocol(_file("acs")), build_topology("ring", 3),
                   Limits(time_limit=0.0))
    assert report.verdict == "inconclusive" and report.limit.startswith("time limit")


def test_sweep_prints_one_table(capsys) -> None:
    code = main(["check", _file("acs_naive"), "--vehicles", "2..3",
                 "--topology", "ring,line", "--json", "-p", "deadlock"])
    runs = json.loads(capsys.readouterr().out)["runs"]
    assert code == 1
    assert [(r["vehicles"], r["topology"]) for r in runs] == [
        (2, "ring"), (3, "ring"), (2, "line"), (3, "line")]
    assert all(r["verdict"] == "violated" for r in runs)


def test_holds_exit_0_and_statistics(capsys) -> None:
    code = main(["check", _file("acs"), "-n", "2", "-t", "ring", "-p", "deadlock,invariants"])
    out = capsys.readouterr().out
    assert code == 0
    assert "HOLDS" in out
    for word in ("states:", "transitions:", "depth:", "time:", "states/s", "peak memory:"):
        assert word in out


def test_custom_topology_file_and_inline_edges(capsys) -> None:
    topo = str(EXAMPLES.parent / "topologies" / "triangle_tail.yaml")
    assert main(["check", _file("scs_naive"), "--topology", topo, "--json", "-p", "deadlock"]) == 1
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert data["vehicles"] == 4 and data["property"] == "deadlock"
    graph = build_topology(topo, None)
    assert sorted(graph.edges) == [(0, 1), (0, 2), (1, 2), (2, 3)]
    assert sorted(build_topology("0-1,1-2", None).edges) == [(0, 1), (1, 2)]


def test_timeout_false_is_rejected_not_read_as_a_timeout() -> None:
    from fsmspec import SpecError, parse_protocol_text

    text = """signals: [a]
channels: {c: {kind: fifo, capacity: 1}}
templates:
  t:
    states:
      A: {initial: true, end: true, timeout: 1}
    transitions:
      - {from: A, to: A, on: {timeout: false}}
"""
    with pytest.raises(SpecError) as err:
        parse_protocol_text(text, "t.yaml")
    assert "t.yaml:8:" in str(err.value) and "expected 'timeout: true'" in str(err.value)


def test_declared_twice_message_uses_the_right_article() -> None:
    from fsmspec import SpecError, parse_protocol_text

    with pytest.raises(SpecError, match="as a signal and as an input"):
        parse_protocol_text("signals: [go]\ninputs: [go]\ntemplates:\n  t:\n    states:\n"
                            "      A: {initial: true, end: true}\n", "x.yaml")


def test_a_bad_capacity_or_timeout_is_reported_once() -> None:
    from fsmspec import SpecError, parse_protocol_text

    text = """signals: [a]
channels: {radio: {kind: fifo, capacity: 0}}
templates:
  t:
    states:
      A: {initial: true, end: true, timeout: -1}
    transitions:
      - {from: A, to: A, on: timeout, do: [{send: a, to: all, via: radio}]}
      - {from: A, to: A, on: {receive: a, via: radio}}
"""
    with pytest.raises(SpecError) as err:
        parse_protocol_text(text, "x.yaml")
    messages = [d.message for d in err.value.errors]
    assert len(messages) == 2, messages
    assert "capacity must be an integer" in messages[0]
    assert "positive duration" in messages[1]


@pytest.mark.parametrize("path, topology, n, time, expected", [
    ("docs/examples/relay.yaml", "ring", 4, "untimed", (("link", ("Relay",)),)),
    ("docs/examples/relay.yaml", "star", 4, "untimed", ()),
    ("examples/protocols/ranging.yaml", "line", 2, "discrete", (("link", ("GaveUp",)),)),
    ("examples/protocols/acs.yaml", "ring", 3, "discrete", ()),
])
def test_states_no_run_reaches_are_the_same_for_every_engine(path, topology, n, time,
                                                             expected) -> None:
    """fsmspec.checks.coverage: the compiled breadth- and depth-first searches and the explicit
    engine name the same control states; a search cut by a limit names none."""
    from fsmspec.checks.api import check_network

    root = Path(__file__).resolve().parents[2]
    net = compile_network(load_protocol(root / path), build_topology(topology, n), time)
    untaken = set()
    for kw in ({}, {"engine": "python"}, {"search": "dfs"}):
        report = check_network(net, coverage=True, **kw)
        assert report.verdict == "holds" and report.unreached == expected, kw
        untaken.add(report.untaken)
        assert check_network(net, **kw).untaken is None  # transitions only when asked for
    assert len(untaken) == 1  # the same transitions, whichever engine
    (taken_not,) = untaken
    assert taken_not or not expected  # the ways into an unreached state are never taken
    cut = check_network(net, Limits(max_states=5))
    assert cut.verdict == "holds" or cut.unreached is None


def test_the_default_checks_everything_the_file_declares(capsys) -> None:
    """No --property: deadlocks, the invariants if declared, livelock if a progress state is
    declared (the issue: "the default checks all that the file declares")."""
    from fsmspec.checks.report import default_properties

    modem = EXAMPLES.parent.parent / "docs" / "examples" / "modem.yaml"
    assert default_properties(load_protocol(modem)) == ("deadlock", "invariants")
    assert default_properties(load_protocol(_file("ranging"))) == ("deadlock", "livelock")
    assert default_properties(load_protocol(_file("acs"))) == (
        "deadlock", "invariants", "livelock")
    # untimed, a timer may expire before the answer already on its way: ACS livelocks
    assert main(["check", _file("acs"), "-n", "3", "-t", "line", "--json"]) == 1
    runs = json.loads(capsys.readouterr().out)["runs"]
    assert [(r["properties"], r["verdict"]) for r in runs] == [
        (["deadlock", "invariants"], "holds"), (["livelock"], "violated")]
    # under discrete time it holds, all three
    assert main(["check", _file("acs"), "-n", "3", "-t", "line", "--time", "discrete"]) == 0
    out = capsys.readouterr().out
    assert "no deadlock is reachable and the 3 invariants hold" in out
    assert "no weakly fair cycle without progress" in out
    # and --help says so (it used to name deadlock and invariants only)
    with pytest.raises(SystemExit):
        main(["check", "--help"])
    assert "livelock if it has a progress state" in " ".join(capsys.readouterr().out.split())
