"""`fsmspec check --search dfs`: the depth-first order of the compiled checker.

On random protocols it must give the verdict of the breadth-first search, store the same states
when nothing is found, and return a counterexample that is a path of the network from its
initial state to a bad state (not necessarily a shortest one). On the naive protocols it finds
the deadlock after a few hundred states where the breadth-first search needs millions.
"""

from __future__ import annotations

import io
import json
import re
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.cli.main import main
from tests.fsmspec.strategies import protocol_yaml, topologies
from verify import Limits

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"


def _draw_network(data):
    """A random protocol on a random topology, untimed or discrete, compiled with byte states
    (the compiled engine's); None when it does not compile so."""
    timed = data.draw(st.booleans())
    protocol, _ = parse_protocol_text(data.draw(protocol_yaml(timed)), "gen.yaml")
    spec, n, _ = data.draw(topologies())
    time = "discrete" if timed else "untimed"
    graph = build_topology(spec, n)
    try:
        net = compile_network(protocol, graph, time)
    except SpecError:
        return None
    return (protocol, graph, time, net) if isinstance(net.initial_state, bytes) else None


def _is_counterexample(net, report) -> bool:
    """The trace is a path of `net` from its initial state to a state of the report's kind."""
    states = report.trace.states
    if states[0] != net.initial_state or any(
            b not in net.successor_states(a) for a, b in zip(states, states[1:], strict=False)):
        return False
    last = states[-1]
    if report.kind == "deadlock":
        return not net.successor_states(last) and not net.is_valid_end(last)
    return net.violation(last) is not None


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_depth_first_agrees_with_breadth_first(data):
    if (drawn := _draw_network(data)) is None:
        return
    protocol, graph, time, net = drawn
    limits = Limits(max_states=20_000)
    bfs = check_safety(protocol, graph, limits, time=time)
    dfs = check_safety(protocol, graph, limits, time=time, search="dfs")
    event(f"bfs {bfs.verdict}, dfs {dfs.verdict}")
    if bfs.verdict == "holds":
        assert dfs.verdict == "holds"
        assert dfs.stats.states == bfs.stats.states
        assert dfs.stats.transitions == bfs.stats.transitions
    if dfs.verdict == "holds":
        assert bfs.verdict != "violated"
    if dfs.verdict == "violated":
        assert bfs.verdict != "holds" and _is_counterexample(net, dfs)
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
    code = main(["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "3", "--search", "dfs",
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
    import fsmspec.checks.safety as fastcheck
    from fsmspec import load_protocol
    net = compile_network(load_protocol(str(EXAMPLES / "acs.yaml")), build_topology("ring", 3))
    monkeypatch.setattr(fastcheck, "reservable", lambda _: 4 * 5_000)
    r = fastcheck.explore_network(net, Limits(), search="dfs")
    assert r.verdict == "inconclusive" and r.limit.startswith("state store full")
    assert r.stats.states <= 5_000
    monkeypatch.undo()
    assert fastcheck.explore_network(net, Limits(), search="dfs").verdict == "holds"


# ---- the depth-first probe before the breadth-first search (fsmspec.check.PROBE_STATES) ----
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_a_cut_breadth_first_search_keeps_the_probes_violation(data):
    """Cut at a random states limit, the breadth-first search reports either its own shortest
    counterexample, or the probe's (then a real one, marked not shortest), with a bound that the
    shortest counterexample (a search without the cut) respects; never a lost violation."""
    if (drawn := _draw_network(data)) is None:
        return
    protocol, graph, time, net = drawn
    whole = check_safety(protocol, graph, Limits(max_states=20_000), time=time)
    if whole.verdict == "inconclusive":
        return
    lo = 0
    if whole.verdict == "violated":  # half of the caps leave the probe room to find one
        dfs = check_safety(protocol, graph, Limits(max_states=20_000), time=time, search="dfs")
        lo = data.draw(st.sampled_from([0, min(dfs.stats.states, whole.stats.states - 1)]))
    cap = data.draw(st.integers(lo, max(whole.stats.states - 1, lo)))
    cut = check_safety(protocol, graph, Limits(max_states=cap), time=time)
    event(f"{whole.verdict}; cut: {cut.verdict}" + (
        f", shortest {cut.shortest}" if cut.verdict == "violated" else ""))
    if whole.verdict == "violated" and cap >= dfs.stats.states:
        assert cut.verdict == "violated"  # the probe is that depth-first search
    if cut.verdict != "violated":
        assert cut.verdict == "inconclusive" or (cut.verdict == whole.verdict == "holds")
        return
    assert whole.verdict == "violated" and _is_counterexample(net, cut)
    if cut.shortest:
        assert cut.at_least is None and len(cut.trace) == len(whole.trace)
    else:
        assert cut.limit.startswith("max states") and cut.at_least == cut.stats.depth
        assert cut.at_least <= len(whole.trace) <= len(cut.trace)


def test_a_deep_deadlock_survives_the_breadth_first_limit(capsys):
    """acs_naive on the complete graph of 5: the breadth-first search stops at 200,000 states,
    far from the shortest deadlock; the verdict is the deadlock the probe found (exit 1), not
    inconclusive, and says how long a shortest one is at least."""
    path = str(EXAMPLES / "acs_naive.yaml")
    net = compile_network(parse_protocol_text(Path(path).read_text(), path)[0],
                          build_topology("complete", 5))
    r = check_safety(net.protocol, build_topology("complete", 5), Limits(max_states=200_000),
              properties=("deadlock",))
    assert r.verdict == "violated" and r.kind == "deadlock" and not r.shortest
    assert _is_counterexample(net, r)
    assert r.limit == "max states 200000" and r.stats.states > 200_000
    assert 1 <= r.at_least == r.stats.depth < len(r.trace)
    code = main(["check", path, "-n", "5", "-t", "complete", "--max-states", "200000",
                 "-p", "deadlock"])
    out = capsys.readouterr().out
    assert code == 1
    assert "verdict: DEADLOCK — no step is enabled; depth-first counterexample" in out
    assert (f"found by the depth-first probe before the breadth-first search, which stopped at "
            f"the max states 200000 at depth {r.at_least}: a shortest counterexample has at "
            f"least {r.at_least} steps") in out
    code = main(["check", path, "-n", "5", "-t", "complete", "--max-states", "200000",
                 "-p", "deadlock", "--json"])
    doc = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 1 and doc["verdict"] == "violated" and doc["limit"] == "max states 200000"
    assert doc["counterexample_shortest"] is False and doc["shortest_at_least"] == r.at_least


def test_a_breadth_first_counterexample_is_marked_shortest(capsys):
    code = main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock",
                 "--json"])
    doc = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 1 and doc["counterexample_shortest"] is True
    assert "shortest_at_least" not in doc


def test_the_probe_serves_the_reduced_search_too(capsys):
    """With --symmetry the breadth-first search over representatives, cut, also reports the
    probe's deadlock: a trace of the unreduced network, its bound the representatives' depth."""
    path = str(EXAMPLES / "acs_naive.yaml")
    protocol = parse_protocol_text(Path(path).read_text(), path)[0]
    net = compile_network(protocol, build_topology("complete", 5))
    r = check_safety(protocol, build_topology("complete", 5), Limits(max_states=20_000),
              properties=("deadlock",), symmetry=True)
    assert r.verdict == "violated" and not r.shortest and _is_counterexample(net, r)
    assert r.symmetry is not None and r.symmetry.group.size == 120
    assert r.at_least == r.stats.depth >= 1 and r.stats.states <= 20_001
    code = main(["check", path, "-n", "5", "-t", "complete", "--symmetry", "--max-states",
                 "20000", "-p", "deadlock"])
    out = capsys.readouterr().out
    assert code == 1 and "depth-first counterexample" in out and "(reduced;" in out


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_says_a_violation_is_known(capsys, monkeypatch):
    """While the breadth-first search looks for a shortest deadlock, the progress line (on a
    terminal) says that the probe has one, and that Ctrl-C keeps it."""
    path = str(EXAMPLES / "acs_naive.yaml")
    err = _Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    code = main(["check", path, "-n", "5", "-t", "complete", "--max-states", "3000000",
                 "-p", "deadlock"])
    out = capsys.readouterr().out
    steps = int(re.search(r"depth-first counterexample, (\d+) steps", out).group(1))
    lines = [line for line in err.getvalue().split("\r") if line.startswith("N=5 complete:")]
    assert code == 1 and lines, err.getvalue()
    assert all(line.rstrip().endswith(f"MiB; a deadlock of {steps} steps found depth-first "
                                      "(Ctrl-C keeps it)") for line in lines), lines


def test_the_time_limit_counts_the_probe(monkeypatch):
    """The breadth-first search (plain, or reduced for livelock) after a probe counts its time
    limit and elapsed time from the probe's start: it was handed a shifted clock, which its own
    `start = clock()` cancelled, so the probe's time was left out of both."""
    from fsmspec.checks import safety as fastcheck
    from fsmspec.checks.symmetry.livelock import check_livelock_reduced

    seen = []
    explore_rows = fastcheck.explore_rows

    def spy(*args, **kw):
        seen.append((kw.get("started"), time.perf_counter()))
        return explore_rows(*args, **kw)

    monkeypatch.setattr(fastcheck, "explore_rows", spy)
    before = time.perf_counter()
    check_safety(parse_protocol_text((EXAMPLES / "acs_naive.yaml").read_text())[0],
          build_topology("ring", 3), properties=("deadlock",))
    (probe_start, _), (started, called) = seen  # the probe, then the breadth-first search
    assert probe_start is None and started is not None and before <= started < called
    seen.clear()
    hold = Path(__file__).parents[2] / "docs" / "examples" / "hold.yaml"
    net = compile_network(parse_protocol_text(hold.read_text())[0], build_topology("ring", 4),
                          "discrete")
    before = time.perf_counter()
    check_livelock_reduced(net)  # holds: the unreduced probe, then the reduced search
    (_, probe_called), (started, called) = seen
    assert started is not None and before <= started <= probe_called < called
