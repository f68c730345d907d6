"""Discrete time (`--time discrete`, docs/language.md "Time"): parsing, the clock rules of the
network, both engines, traces, the CLI, and that the untimed semantics is left as it was."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.checks.api import check_network
from fsmspec.cli.main import main
from fsmspec.output.promela import export_promela

ROOT = Path(__file__).resolve().parents[2]
RANGING = str(ROOT / "examples" / "protocols" / "ranging.yaml")
ACS = ROOT / "examples" / "protocols" / "acs.yaml"

TIMER = """\
time: {tick: 1}
signals: [ping]
inputs: [free, {name: slow, delay: [1, 2]}]
channels:
  c: {kind: fifo, capacity: 1}
templates:
  m:
    variables:
      k: {type: int, min: 0, max: 3}
    states:
      A: {initial: true, timeout: 3}
      B: {end: true}
    transitions:
      - {from: A, to: B, on: timeout}
      - {from: A, to: A, on: {input: free}, guard: k < 1, do: [{set: {k: k + 1}}]}
"""


def _net(text: str, time: str = "discrete", topology: str = "line", n: int = 1):
    protocol, _ = parse_protocol_text(text, "t.yaml")
    return compile_network(protocol, build_topology(topology, n), time)


def _causes(net, state) -> list[str]:
    return sorted(step.cause for step, _ in net.successors(state))


def _take(net, state, cause: str):
    return next(t for step, t in net.successors(state) if step.cause == cause)


# ---- the clock rules -------------------------------------------------------------------------

def test_a_timeout_fires_once_its_duration_has_elapsed():
    net = _net(TIMER)
    s = net.initial_state
    for clock in range(3):
        assert net.clock(s, 0) == clock
        assert "timeout" not in _causes(net, s)
        s = _take(net, s, "tick")
    assert net.clock(s, 0) == 3
    assert _causes(net, s) == ["input", "timeout"]  # the due timeout is urgent: no tick
    assert net.local(_take(net, s, "timeout"), 0)[0] == "B"


def test_untimed_the_timeout_may_fire_at_once_and_there_is_no_tick():
    net = _net(TIMER, "untimed")
    assert _causes(net, net.initial_state) == ["input", "timeout"]


def test_a_self_loop_keeps_the_clock_and_a_new_state_resets_it():
    net = _net(TIMER)
    s = _take(net, _take(net, net.initial_state, "tick"), "tick")
    looped = _take(net, s, "input")  # A -> A, k := 1
    assert net.local(looped, 0) == ("A", {"k": 1}) and net.clock(looped, 0) == 2
    s = _take(net, _take(net, looped, "tick"), "timeout")
    assert net.local(s, 0)[0] == "B" and net.clock(s, 0) == 0
    assert net.successors(s) == []  # B compares no clock: a tick would change nothing


DELAYED = TIMER.replace("on: {input: free}, guard: k < 1, do: [{set: {k: k + 1}}]",
                        "on: {input: slow}").replace("timeout: 3", "timeout: 5")


def test_a_delayed_input_waits_for_its_minimum_and_is_forced_at_its_maximum():
    net = _net(DELAYED)
    s = net.initial_state
    assert _causes(net, s) == ["tick"]
    s = _take(net, s, "tick")
    assert _causes(net, s) == ["input", "tick"]  # at 1 s it may happen, or time may pass
    s = _take(net, s, "tick")
    assert _causes(net, s) == ["input"]  # at 2 s it must happen before time passes
    assert not any(c == "timeout" for c in _causes(net, s))


RECEIVER = """\
time: {tick: 1}
signals: [ping]
channels:
  c: {kind: fifo, capacity: 1}
templates:
  m:
    per: link
    states:
      A: {initial: true}
      W: {timeout: 2}
      D: {end: true}
    transitions:
      - {from: A, to: W, guard: self == 0, do: [{send: ping}]}
      - {from: A, to: D, on: {receive: ping}}
      - {from: W, to: D, on: timeout}
"""


def test_a_receivable_message_is_urgent_and_sending_takes_no_time():
    net = _net(RECEIVER, n=2)
    s = net.initial_state
    assert _causes(net, s) == ["internal"]  # internal steps are urgent too
    s = _take(net, s, "internal")
    assert _causes(net, s) == ["receive"]  # the ping is consumed before any tick
    s = _take(net, s, "receive")
    assert _causes(net, s) == ["tick"]
    step, s = net.successors(s)[0]
    assert step.kind == "tick" and step.moves == () and net.clock(s, 0) == 1
    assert net.describe(s)["clocks"] == {"v0.m->1": 1}


# ---- checking: both engines, traces, untimed unchanged ---------------------------------------

@pytest.mark.parametrize("topology,n", [("line", 2), ("ring", 3), ("line", 3)])
def test_both_engines_agree_under_discrete_time(topology, n):
    text = Path(RANGING).read_text(encoding="utf-8")
    protocol, _ = parse_protocol_text(text, RANGING)
    short, _ = parse_protocol_text(text.replace("timeout: 10", "timeout: 5"), RANGING)
    for p in (protocol, short):
        net = compile_network(p, build_topology(topology, n), "discrete")
        a, b = check_network(net, engine="compiled"), check_network(net, engine="python")
        assert (a.verdict, a.kind, a.stats.states, a.stats.transitions, a.stats.depth) == \
            (b.verdict, b.kind, b.stats.states, b.stats.transitions, b.stats.depth)
        assert (a.trace is None) == (b.trace is None)
        if a.trace is not None:
            assert a.trace.states == b.trace.states
    assert check_safety(short, build_topology(topology, n), time="discrete").kind == "deadlock"


def test_declaring_time_leaves_the_untimed_network_unchanged():
    timed = ACS.read_text(encoding="utf-8")
    plain = timed.replace("time: {tick: 5}\n", "").replace(
        "inputs: [threshold, {name: aligned, delay: [5, 15]}]", "inputs: [threshold, aligned]")
    assert timed != plain
    a, b = _net(plain, "untimed", "ring", 2), _net(timed, "untimed", "ring", 2)
    assert np.array_equal(a.program.prog, b.program.prog)
    assert a.initial_state == b.initial_state
    ra, rb = check_network(a), check_network(b)
    assert (ra.verdict, ra.stats.states, ra.stats.transitions, ra.stats.depth) == \
        (rb.verdict, rb.stats.states, rb.stats.transitions, rb.stats.depth)


def test_the_promela_export_of_a_discrete_network_has_clocks_and_a_tick():
    timed, plain = export_promela(_net(TIMER)), export_promela(_net(TIMER, "untimed"))
    assert "active proctype tick()" in timed and "byte c_0 = 0;" in timed
    assert "tick" not in plain and "c_0" not in plain  # (SPIN's verdicts: tests/promela)


def test_export_time_discrete_from_the_command_line(capsys, tmp_path):
    out = tmp_path / "r.pml"
    assert main(["export", RANGING, "-n", "2", "--time", "discrete", "--promela", str(out)]) == 0
    said = capsys.readouterr()
    assert "discrete time; verify with: spin" in said.out and "note:" not in said.err
    assert "active proctype tick()" in out.read_text()
    plain = tmp_path / "plain.yaml"
    plain.write_text(TIMER.replace("time: {tick: 1}\n", ""))
    assert main(["export", str(plain), "-n", "2", "--time", "discrete", "--promela",
                 str(tmp_path / "p.pml")]) == 2
    assert "missing key 'time'" in capsys.readouterr().err


# ---- the command line ------------------------------------------------------------------------

def test_the_ranging_example_deadlocks_untimed_and_holds_in_discrete_time(capsys):
    assert main(["check", RANGING, "-n", "2", "-t", "line"]) == 1
    out = capsys.readouterr().out
    assert "2 machines, untimed" in out and "DEADLOCK" in out
    assert "Wait->GaveUp [timeout]" in out and "not in a valid end state: v1.link->0" in out
    assert main(["check", RANGING, "-n", "2", "-t", "line", "--time", "discrete"]) == 0
    out = capsys.readouterr().out
    assert "2 machines, discrete time, tick 1 s" in out and "HOLDS" in out


def test_a_discrete_counterexample_shows_runs_of_ticks_and_clocks(tmp_path, capsys):
    short = tmp_path / "short.yaml"
    short.write_text(Path(RANGING).read_text().replace("timeout: 10", "timeout: 5"))
    assert main(["check", str(short), "-n", "2", "-t", "line", "--time", "discrete",
                 "-p", "deadlock"]) == 1
    out = capsys.readouterr().out
    assert "ticks 4-8 | link->1@5" in out
    assert "link->1: Wait->GaveUp [timeout]" in out
    assert main(["check", str(short), "-n", "2", "-t", "line", "--time", "discrete",
                 "--json", "-p", "deadlock"]) == 1
    doc = json.loads(capsys.readouterr().out)
    data = doc["runs"][0]
    assert doc["time"] == "discrete"
    ticks = [s for s in data["counterexample"] if s.get("kind") == "tick"]
    assert len(ticks) == 5 and ticks[-1]["state"]["clocks"] == {"v0.link->1": 5,
                                                                "v1.link->0": 5}


def test_a_sweep_names_the_semantics(capsys):
    assert main(["check", RANGING, "-n", "2..3", "-t", "line", "--time", "discrete",
                 "-p", "deadlock"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].endswith("protocol 'ranging', discrete time, tick 1 s")
    assert out.count("holds") == 2


def test_discrete_time_without_a_time_section_is_a_located_error(tmp_path, capsys):
    f = tmp_path / "p.yaml"
    f.write_text(TIMER.replace("time: {tick: 1}\n", ""))
    assert main(["check", str(f), "-n", "1", "-t", "line"]) == 0
    capsys.readouterr()
    assert main(["check", str(f), "-n", "1", "-t", "line", "--time", "discrete"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:1:1: error: missing key 'time'" in err and "time: {tick: SECONDS}" in err


@pytest.mark.parametrize("old,new,where,fragment", [
    ("timeout: 3}", "timeout: 2.5}", "11:35", "timeout 2.5 s is not a whole number of ticks"),
    ("delay: [1, 2]", "delay: [1, 1.5]", "3:40", "delay 1.5 s is not a whole number of ticks"),
    ("delay: [1, 2]", "delay: [2, 1]", "3:36", "expected 0 <= MIN <= MAX, got [2, 1]"),
    ("time: {tick: 1}", "time: {tick: -1}", "1:14", "expected a positive number of seconds"),
])
def test_bad_times_are_located_errors(tmp_path, capsys, old, new, where, fragment):
    f = tmp_path / "p.yaml"
    assert old in TIMER
    f.write_text(TIMER.replace(old, new))
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:{where}: error: {fragment}" in err, err
    with pytest.raises(SpecError):
        parse_protocol_text(TIMER.replace(old, new))


def test_the_trace_chart_notes_a_run_of_ticks_over_every_vehicle(tmp_path, capsys):
    short = tmp_path / "short.yaml"
    short.write_text(Path(RANGING).read_text().replace("timeout: 10", "timeout: 5"))
    out = tmp_path / "trace.mmd"
    assert main(["check", str(short), "-n", "2", "-t", "line", "--time", "discrete",
                 "--trace-out", str(out)]) == 1
    capsys.readouterr()
    notes = [line.strip() for line in out.read_text().splitlines() if "tick" in line]
    assert notes == ["Note over v0,v1: 4-8. 5 ticks"]


def test_a_tick_too_small_for_the_timeouts_is_a_located_error(tmp_path, capsys):
    f = tmp_path / "p.yaml"
    f.write_text(TIMER.replace("time: {tick: 1}", "time: {tick: 0.0001}"))
    assert main(["check", str(f), "-n", "1", "-t", "line"]) == 0
    capsys.readouterr()
    assert main(["check", str(f), "-n", "1", "-t", "line", "--time", "discrete"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:1:7: error: with this tick, template 'm' has 240008 local states" in err
    assert "use a larger tick" in err
