"""The compiled checker against the pure one: same counts, depth, verdict and counterexample.

`check_network(engine="compiled")` (fsmspec.checks.safety over verify.fastbfs) and
`check_network(engine="python")` (verify.explore over Network.successor_states) must explore the
same states in the same order, so everything in their reports agrees but the timings.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from fsmspec import build_topology, check_network, compile_network, parse_protocol_text
from fsmspec.checks.report import CheckReport
from verify import Limits

from .strategies import generated_network, protocol_yaml, topologies

EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "protocols").glob("*.yaml"))


def same(a: CheckReport, b: CheckReport) -> None:
    """`a` compiled, `b` pure: the same breadth-first search. Only the compiled check runs the
    depth-first probe, whose violation it reports where the search was cut (`at_least`)."""
    sa, sb = a.stats, b.stats
    assert (sa.states, sa.transitions, sa.depth) == (sb.states, sb.transitions, sb.depth)
    if a.at_least is not None:
        assert (a.verdict, b.verdict, a.limit) == ("violated", "inconclusive", b.limit)
        assert a.at_least == sb.depth and not a.shortest and a.trace is not None
        net, states = a.network, a.trace.states
        assert all(y in net.successor_states(x)
                   for x, y in zip(states, states[1:], strict=False))
        return
    assert (a.verdict, a.kind, a.reason, a.limit) == (b.verdict, b.kind, b.reason, b.limit)
    if a.trace is None:
        assert b.trace is None
    else:
        assert b.trace is not None
        assert a.trace.states == b.trace.states
        assert a.trace.steps == b.trace.steps


def both(net, limits: Limits | None = None) -> CheckReport:
    """The compiled engine on one thread and on two (fsmspec.checks.safety._chunk_par), and the
    pure engine: one report."""
    pure = check_network(net, limits, engine="python")
    for threads in ("1", "2"):
        with _threads(threads):
            fast = check_network(net, limits, engine="compiled")
        same(fast, pure)
    return fast


@contextmanager
def _threads(value: str):
    old = os.environ.get("FSMSPEC_THREADS")
    os.environ["FSMSPEC_THREADS"] = value
    try:
        yield
    finally:
        if old is None:
            del os.environ["FSMSPEC_THREADS"]
        else:
            os.environ["FSMSPEC_THREADS"] = old


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
@pytest.mark.parametrize("spec,n", [("line", 2), ("ring", 2), ("star", 3), ("ring", 3),
                                    ("complete", 3)])
def test_examples_same_report(path, spec, n):
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    net = compile_network(protocol, build_topology(spec, n))
    report = both(net, Limits(max_states=30_000))
    assert check_network(net, Limits(max_states=30_000)).stats.states == report.stats.states


@pytest.mark.parametrize("max_states", [1, 5, 50, 400])
def test_max_states_same_cut(max_states):
    path = EXAMPLES[0]
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    net = compile_network(protocol, build_topology("ring", 3))
    report = both(net, Limits(max_states=max_states))
    assert report.verdict == "inconclusive"
    assert report.limit == f"max states {max_states}"


def test_time_limit_is_inconclusive():
    path = EXAMPLES[0]
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    net = compile_network(protocol, build_topology("ring", 3))
    report = check_network(net, Limits(time_limit=0.0), engine="compiled")
    assert report.verdict == "inconclusive"
    assert report.limit == "time limit 0 s"


def test_tuple_states_use_the_pure_engine():
    text = """protocol: wide
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  T:
    per: vehicle
    variables:
      x: {type: int, min: 0, max: 260, init: 0}
    states:
      s: {initial: true, end: true}
    transitions:
      - {from: s, to: s, guard: "self == 0 and x < 260", do: [{set: {x: "x + 1"}}]}
"""
    protocol, _ = parse_protocol_text(text, "wide.yaml")
    net = compile_network(protocol, build_topology("line", 2))
    assert isinstance(net.initial_state, tuple)
    with pytest.raises(TypeError):
        check_network(net, engine="compiled")
    report = check_network(net)  # auto: the pure engine, over the same kernel
    assert report.verdict == "holds"
    assert report.stats.states == 261


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(protocol_yaml(), topologies())
def test_generated_protocols_same_report(text, topo):
    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is None:
        return
    both(net, Limits(max_states=3000))


@pytest.mark.parametrize("name,spec,n", [("acs_symmetric", "complete", 3),
                                         ("acs_naive", "ring", 4), ("scs_naive", "star", 4)])
def test_symmetry_reduction_is_the_same_on_two_threads(name, spec, n):
    """The reduced search (canonical successors, orbit sizes summed) on one thread and on two."""
    path = next(p for p in EXAMPLES if p.stem == name)
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    net = compile_network(protocol, build_topology(spec, n))
    reports = []
    for threads in ("1", "2"):
        with _threads(threads):
            reports.append(check_network(net, Limits(max_states=200_000), symmetry=True))
    same(*reports)
    one, two = (r.symmetry for r in reports)
    assert (one.group_size, one.states_full) == (two.group_size, two.states_full)
    assert one.group_size > 1


def test_automatic_threads_switch_once_a_trial_wins(monkeypatch):
    """Regression: the first chunk on two threads pays for starting them (and, on a cold cache,
    for compiling); smoothed into every later estimate, it kept a search on one thread for
    millions of states although two were faster. A trial's measurement now replaces the
    estimate, so two threads take over at their first trial that wins."""
    from fsmspec.checks import safety as fastcheck
    from verify.fastbfs import CURSOR, STATES

    clock = [0.0]
    calls: list[bool] = []

    def chunk(per_state):
        def run(store, parent, table, counters, budget, *rest):
            first = not calls or not any(calls)
            two = per_state is not None and per_state < 1.0
            cost = 1000.0 if two and first else per_state
            calls.append(two)
            counters[CURSOR] += budget
            counters[STATES] += budget
            clock[0] += cost * budget * 1e-6
            return 1
        return run

    monkeypatch.setattr(fastcheck, "_chunk", chunk(1.0))
    monkeypatch.setattr(fastcheck, "_chunk_par", chunk(0.8))
    monkeypatch.setattr(fastcheck.time, "perf_counter", lambda: clock[0])
    threads = fastcheck._Threads((), always=False)
    counters = np.array([fastcheck._Threads.FROM, fastcheck._Threads.FROM - 8192, 0, 0, 0],
                        np.int64)
    for _ in range(200):
        threads(None, None, None, counters, 8192, -1, 0, None)
    assert calls[0] is True, "two threads are tried first"
    assert calls[1] is False, "they lost the first chunk (it started the threads)"
    trial = fastcheck._Threads.TRY - 1  # the call that tries two threads again
    assert not any(calls[1:trial])
    assert all(calls[trial:trial + fastcheck._Threads.TRY]), "two threads win their first trial"
    assert sum(calls) > 150
