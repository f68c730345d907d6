"""`fsmspec check --search dfs`: the depth-first order of the compiled checker.

On random protocols it must give the verdict of the breadth-first search, store the same states
when nothing is found, and return a counterexample that is a path of the network from its
initial state to a bad state (not necessarily a shortest one). On the naive protocols it finds
the deadlock after a few hundred states where the breadth-first search needs millions.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fsmspec import SpecError, build_topology, check, compile_network, parse_protocol_text
from fsmspec.cli import main
from tests.fsmspec.strategies import protocol_yaml, topologies
from verify import Limits

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_depth_first_agrees_with_breadth_first(data):
    timed = data.draw(st.booleans())
    protocol, _ = parse_protocol_text(data.draw(protocol_yaml(timed)), "gen.yaml")
    spec, n, _ = data.draw(topologies())
    time = "discrete" if timed else "untimed"
    try:
        net = compile_network(protocol, build_topology(spec, n), time)
    except SpecError:
        return
    if not isinstance(net.initial_state, bytes):
        return
    limits = Limits(max_states=20_000)
    bfs = check(protocol, build_topology(spec, n), limits, time=time)
    dfs = check(protocol, build_topology(spec, n), limits, time=time, search="dfs")
    event(f"bfs {bfs.verdict}, dfs {dfs.verdict}")
    if bfs.verdict == "holds":
        assert dfs.verdict == "holds"
        assert dfs.stats.states == bfs.stats.states
        assert dfs.stats.transitions == bfs.stats.transitions
    if dfs.verdict == "holds":
        assert bfs.verdict != "violated"
    if dfs.verdict == "violated":
        assert bfs.verdict != "holds"
        states = dfs.trace.states
        assert states[0] == net.initial_state
        for a, b in zip(states, states[1:], strict=False):
            assert b in net.successor_states(a)
        last = states[-1]
        if dfs.kind == "deadlock":
            assert not net.successor_states(last) and not net.is_valid_end(last)
        else:
            assert net.violation(last) is not None
        if bfs.verdict == "violated":
            assert len(bfs.trace) <= len(dfs.trace)


@pytest.mark.parametrize("name", ["acs_naive", "scs_naive"])
def test_depth_first_finds_the_naive_deadlock_quickly(capsys, name):
    code = main(["check", str(EXAMPLES / f"{name}.yaml"), "-n", "6", "-t", "complete",
                 "--search", "dfs", "--max-states", "100000"])
    out = capsys.readouterr().out
    assert code == 1
    assert "verdict: DEADLOCK — no step is enabled; depth-first counterexample" in out


def test_depth_first_proves_what_breadth_first_proves(capsys):
    code = main(["check", str(EXAMPLES / "acs.yaml"), "-n", "3", "--search", "dfs",
                 "-p", "deadlock,invariants"])
    out = capsys.readouterr().out
    assert code == 0 and "states: 219,024" in out


def test_depth_first_does_not_combine_with_symmetry(capsys):
    code = main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "--search", "dfs",
                 "--symmetry"])
    assert code == 2 and "--search dfs runs unreduced" in capsys.readouterr().err


def test_a_full_depth_first_stack_stops_inconclusive(monkeypatch) -> None:
    """Regression: the stack is sized from the memory it may reserve, and the store may outgrow it
    (swap, or a RAM size that cannot be read); the search then stops, inconclusive, instead of
    writing past the stack (numba does not check bounds)."""
    import fsmspec.fastcheck as fastcheck
    from fsmspec import load_protocol
    net = compile_network(load_protocol(str(EXAMPLES / "acs.yaml")), build_topology("ring", 3))
    monkeypatch.setattr(fastcheck, "reservable", lambda _: 4 * 5_000)
    r = fastcheck.explore_network(net, Limits(), search="dfs")
    assert r.verdict == "inconclusive" and r.limit.startswith("state store full")
    assert r.stats.states <= 5_000
    monkeypatch.undo()
    assert fastcheck.explore_network(net, Limits(), search="dfs").verdict == "holds"
