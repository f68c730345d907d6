"""Livelock checking with symmetry reduction (`check_livelock_reduced(...)`,
`fsmspec check --symmetry -p livelock`; `fsmspec.checks.symmetry.livelock`).

Random protocols on symmetric topologies, untimed and under discrete time: the reduced check
gives the unreduced verdict, its stem is as long, its lasso is a fair non-progress cycle of the
unreduced network (replayed against the definition, tests/fsmspec/test_liveness.py), its
unreduced count is the number of reachable states, and both engines give the same report.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.liveness import check_livelock
from fsmspec.checks.symmetry.group import symmetry_group
from fsmspec.checks.symmetry.livelock import PROBE_STATES, check_livelock_reduced
from fsmspec.cli.main import main
from tests.fsmspec.strategies import generated_network
from tests.fsmspec.test_liveness import assert_lasso, livelock_protocol_yaml
from tests.fsmspec.test_symmetry import reachable
from verify import Limits

ROOT = Path(__file__).parents[2]
HOLD = str(ROOT / "docs" / "examples" / "hold.yaml")
EXAMPLES = ROOT / "examples" / "protocols"
CAP = 3000

symmetric = st.sampled_from([("ring", 3), ("ring", 4), ("complete", 3), ("complete", 4),
                             ("star", 3), ("star", 4), ("line", 2), ("line", 3)])


def network(path: str, topology: str, n: int, time: str = "untimed"):
    return compile_network(load_protocol(path), build_topology(topology, n), time)


def assert_agrees(net, limits: Limits | None = None, pure: bool = True) -> tuple:
    """The reduced check (and with `pure` the pure engine's, which has no early searches:
    below EARLY_FIRST states) against the unreduced one; returns (plain, reduced)."""
    limits = limits or Limits(max_states=20_000)
    plain = check_livelock(net, limits)
    fast = check_livelock_reduced(net, limits, probe=False)
    if pure:
        slow = check_livelock_reduced(net, limits, engine="python", probe=False)
        assert (fast.verdict, fast.stats.states, fast.cycle_start, fast.components,
                fast.symmetry.states_full, fast.symmetry.lifted) == \
            (slow.verdict, slow.stats.states, slow.cycle_start, slow.components,
             slow.symmetry.states_full, slow.symmetry.lifted)
        assert fast.trace == slow.trace
    if not plain.limit and not fast.limit:  # both searched everything (a cut stores others)
        assert fast.verdict == plain.verdict
        assert fast.cycle_start == plain.cycle_start  # the stem is a shortest path
    if fast.verdict == "violated":
        assert_lasso(net, fast, shortest=False)
        assert fast.trace.states[0] == net.initial_state
    return plain, fast


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.filter_too_much])
@given(st.booleans().flatmap(lambda timed: st.tuples(st.just(timed),
                                                     livelock_protocol_yaml(timed))), symmetric)
def test_reduced_livelock_check_agrees_with_unreduced(drawn, topo) -> None:
    timed, text = drawn
    spec, n = topo
    net = generated_network(text, spec, n, "discrete" if timed else "untimed")
    if net is None:
        return
    states = reachable(net, CAP)
    if states is None:
        return
    group = symmetry_group(net)
    plain, reduced = assert_agrees(net)
    assert plain.verdict != "inconclusive"
    probed = check_livelock_reduced(net)  # the unreduced probe first: it stores them all here
    assert probed.verdict == plain.verdict and probed.trace == plain.trace
    assert reduced.symmetry.states_full == plain.stats.states == len(states)
    assert reduced.stats.states == len({group.canon(s) for s in states})
    event(f"group {'trivial' if group.trivial else 'non-trivial'}, {plain.verdict}")


@given(livelock_protocol_yaml(), symmetric, st.integers(1, 300))
@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
def test_a_states_limit_searches_the_representatives_stored(text, topo, cut) -> None:
    """After a states limit both engines search the same representatives; a livelock found
    there is one of the network (its lasso replays), and none found leaves it inconclusive
    unless the search was complete."""
    spec, n = topo
    net = generated_network(text, spec, n)
    if net is None:
        return
    plain, reduced = assert_agrees(net, Limits(max_states=cut))
    if reduced.verdict == "inconclusive" and not reduced.limit:
        raise AssertionError("an inconclusive verdict names its limit")
    event(reduced.verdict)


@pytest.mark.parametrize("topology,n", [("ring", 3), ("ring", 4), ("ring", 5),
                                        ("complete", 4), ("star", 4)])
def test_hold_livelocks_untimed_and_holds_under_discrete_time(topology, n) -> None:
    """docs/examples/hold.yaml (docs/language.md): every link can ask, time out and retry
    forever untimed; under discrete time a hold always ends in a grant."""
    plain, reduced = assert_agrees(network(HOLD, topology, n))
    assert reduced.verdict == "violated" and reduced.symmetry.lifted > 0
    plain, reduced = assert_agrees(network(HOLD, topology, n, "discrete"))
    assert reduced.verdict == "holds" and reduced.stats.states < reduced.symmetry.states_full


@pytest.mark.parametrize("name", ["acs_naive", "scs_naive", "acs_symmetric"])
def test_symmetric_examples_agree_on_a_ring_of_three(name) -> None:
    plain, reduced = assert_agrees(network(str(EXAMPLES / f"{name}.yaml"), "ring", 3),
                                   Limits(max_states=200_000), pure=name != "acs_symmetric")
    assert reduced.symmetry.group_size == 6
    assert reduced.verdict == ("violated" if name == "acs_symmetric" else "holds")


def test_a_trivial_group_runs_unreduced() -> None:
    net = network(str(EXAMPLES / "acs_v2.yaml"), "line", 2, "discrete")
    report = check_livelock_reduced(net)
    assert report.verdict == "holds" and report.symmetry.group.trivial
    assert report.symmetry.states_full == report.stats.states == 322


def test_the_livelock_of_a_large_network_is_found_while_the_exploration_goes_on() -> None:
    """acs_symmetric on the complete graph of 4 (over 124 M states unreduced, SPIN > 300 s):
    its crossing-request livelock lies among the first representatives (without the unreduced
    probe, which would find it first)."""
    net = network(str(EXAMPLES / "acs_symmetric.yaml"), "complete", 4)
    report = check_livelock_reduced(net, Limits(time_limit=120), probe=False)
    assert report.verdict == "violated", report.limit
    assert "searched while the exploration went on" in report.reason
    assert_lasso(net, report, shortest=False)


def test_cli_checks_livelock_under_symmetry(capsys) -> None:
    args = ["check", HOLD, "-n", "4", "-t", "ring", "--symmetry"]
    assert main(args) == 1
    captured = capsys.readouterr()
    assert "not run with --symmetry" not in captured.err
    out = captured.out
    assert "verdict: HOLDS — no deadlock is reachable" in out
    assert "verdict: LIVELOCK — a weakly fair cycle without progress" in out
    # the deadlock check is reduced; the livelock lies among the unreduced probe's states
    assert out.count("symmetry: a group of 8 vehicle permutations") == 1
    assert "(found by the unreduced search of all 4,064 states, which runs before the " \
           "reduced one)" in out
    assert main([*args, "--json", "-p", "livelock"]) == 1
    report = json.loads(capsys.readouterr().out)["runs"][0]
    assert report["verdict"] == "violated" and "group_size" not in report
    assert "which runs before the reduced one" in report["reason"]
    assert main(["check", HOLD, "-n", "4", "-t", "ring", "--symmetry", "--time", "discrete",
                 "-p", "livelock", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["runs"][0]
    assert report["verdict"] == "holds" and report["states_lifted"] == 0


def test_a_lift_grows_and_resumes(monkeypatch) -> None:
    """The compiled lift starts with room for LIFT_FIRST states, grows its arrays as it goes,
    and returns to Python every LIFT_CHUNK expansions (limits, Ctrl-C): with room for one
    state and one expansion a call, the same report (hold.yaml, a ring of 4)."""
    from fsmspec.checks.symmetry import livelock as symlive

    net = network(HOLD, "ring", 4)
    expected = check_livelock_reduced(net, probe=False)
    chunk, calls = symlive._lift_chunk, []

    def recording(*args):
        calls.append(chunk(*args))
        return calls[-1]

    monkeypatch.setattr(symlive, "LIFT_FIRST", 1)
    monkeypatch.setattr(symlive, "LIFT_CHUNK", 1)
    monkeypatch.setattr(symlive, "_lift_chunk", recording)
    report = check_livelock_reduced(net, probe=False)
    assert {symlive.BUDGET, symlive.GROW_STATES, symlive.GROW_EDGES} <= set(calls)
    assert (report.verdict, report.trace, report.symmetry.lifted) == \
        (expected.verdict, expected.trace, expected.symmetry.lifted)


def test_a_time_limit_stops_a_lift() -> None:
    """acs_symmetric on the complete graph of 5: the first component's lift (over 1 M states)
    is still going when the time limit passes; the check stops there, inconclusive (without
    the unreduced probe, which finds the livelock first: below)."""
    net = network(str(EXAMPLES / "acs_symmetric.yaml"), "complete", 5)
    report = check_livelock_reduced(net, Limits(time_limit=8), probe=False)
    assert (report.verdict, report.limit) == ("inconclusive", "time limit 8 s")
    assert report.stats.elapsed < 12


def test_the_unreduced_probe_finds_a_near_livelock_first() -> None:
    """The same network with the probe (the default, and the command line's): the unreduced
    search of the first 65,536 states holds a fair component, so the verdict is its livelock,
    a lasso of the network, without lifting the million states around the reduced one's."""
    net = network(str(EXAMPLES / "acs_symmetric.yaml"), "complete", 5)
    report = check_livelock_reduced(net, Limits(time_limit=8))
    assert report.verdict == "violated" and not report.limit and report.symmetry is None
    assert report.stats.states == PROBE_STATES
    assert report.reason.endswith("(found by the unreduced search of the first 65,536 states, "
                                  "which runs before the reduced one)")
    assert_lasso(net, report, shortest=False)


def test_a_time_limit_during_the_probe_says_so(capsys) -> None:
    """hold.yaml on the ring of 9 under discrete time, stopped by a time limit while the
    unreduced probe runs: the inconclusive verdict says its states are the probe's, counted
    unreduced (it printed them as if they were the reduced search's representatives)."""
    code = main(["check", "docs/examples/hold.yaml", "--vehicles", "9", "--topology", "ring",
                 "--time", "discrete", "-p", "livelock", "--symmetry", "--time-limit", "0.01"])
    out = capsys.readouterr().out
    assert code == 3
    assert ("stopped at the time limit 0.01 s: in the unreduced search of the first 65,536 "
            "states, which runs before the reduced one (its states are counted unreduced)"
            in out), out
