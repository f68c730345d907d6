"""Livelock checking (`fsmspec.checks.liveness.check_livelock`, `fsmspec check --property
livelock`).

The differential test compares the checker with a brute-force oracle written here from the
definition: every reachable state through `Network.successors`, the simple cycles of the graph
without progress states and loss steps (networkx), and every connected union of them (a closed
walk can go round each cycle of a union, through every parallel step); a union is fair when each
agent enabled in all of its states moves on one of its steps. The lasso of every violation is
replayed step by step against the definition.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from fsmspec import build_topology, compile_network, load_protocol, parse_protocol_text
from fsmspec.checks.liveness import build_graph, check_livelock, step_movers
from fsmspec.cli.main import main
from tests.fsmspec.strategies import generated_network, protocol_yaml, topologies
from verify import Limits

ROOT = Path(__file__).parents[2]
RETRY = str(ROOT / "docs" / "examples" / "retry.yaml")
MAX_CYCLES = 12


@st.composite
def livelock_protocol_yaml(draw, timed: bool = False) -> str:
    """A random protocol (tests.fsmspec.strategies; `timed`: with a `time:` section) where,
    half of the time, every template also goes back from S1 to S0 (more cycles), and half of
    the time only S0 of the first template may be a progress state (a global state is a
    progress state when *some* machine is in one, so with several machines most are): both
    verdicts are then common."""
    text = draw(protocol_yaml(timed))
    if draw(st.booleans()):
        text = text.replace("    transitions:\n", "    transitions:\n      - {from: S1, to: S0}\n")
    if draw(st.booleans()):
        head, sep, tail = text.partition("      S1:")
        text = head + sep + tail.replace(", progress: true", "").replace(
            "progress: true, ", "").replace("{progress: true}", "{}")
    return text


def is_progress(net, state) -> bool:
    for m in range(len(net.machines)):
        control = net.local(state, m)[0]
        if next(s for s in net.machines[m].template.states if s.name == control).progress:
            return True
    return False


def enabled_agents(net, state) -> frozenset[int]:
    return frozenset().union(*(step_movers(net, st) for st, _ in net.successors(state)))


def brute_force(net, cap: int = 400):
    """Whether a weakly fair non-progress cycle is reachable (None: too big to enumerate)."""
    seen, todo = {net.initial_state}, [net.initial_state]
    graph = nx.DiGraph()
    movers: dict[tuple, set[int]] = {}
    while todo:
        s = todo.pop()
        for step, t in net.successors(s):
            if t not in seen:
                seen.add(t)
                todo.append(t)
                if len(seen) > cap:
                    return None
            if step.kind != "loss" and not is_progress(net, s) and not is_progress(net, t):
                graph.add_edge(s, t)
                movers.setdefault((s, t), set()).update(step_movers(net, step))
    cycles = list(itertools.islice(nx.simple_cycles(graph), MAX_CYCLES + 1))
    if len(cycles) > MAX_CYCLES:
        return None
    enabled = {s: enabled_agents(net, s) for s in graph.nodes}
    for r in range(1, len(cycles) + 1):
        for combo in itertools.combinations(cycles, r):
            states = set().union(*combo)
            if not nx.is_connected(nx.Graph([(a, b) for c in combo for a, b in
                                             zip(c, c[1:] + c[:1], strict=True)] +
                                            [(s, s) for s in states])):
                continue
            moved = set().union(*(movers[(a, b)] for c in combo
                                  for a, b in zip(c, c[1:] + c[:1], strict=True)))
            always = frozenset.intersection(*(enabled[s] for s in states))
            if always <= moved:
                return True
    return False


def assert_lasso(net, report, shortest: bool = True) -> None:
    """The lasso follows the successor relation, returns to its start, makes no progress, loses
    nothing, and is weakly fair; its stem is a shortest path (checked when `shortest`: it
    enumerates the reachable states)."""
    trace, k = report.trace, report.cycle_start
    assert 0 <= k < len(trace.states) - 1
    for a, step, b in zip(trace.states[:-1], trace.steps, trace.states[1:], strict=True):
        assert (step, b) in net.successors(a)
    assert trace.states[-1] == trace.states[k]
    cycle = trace.states[k:-1]
    assert not any(is_progress(net, s) for s in cycle)
    assert all(st.kind != "loss" for st in trace.steps[k:])
    always = frozenset.intersection(*(enabled_agents(net, s) for s in cycle))
    moved = set().union(*(step_movers(net, st) for st in trace.steps[k:]))
    assert always <= moved, f"unfair: {always - moved} never move"
    if not shortest:
        return
    assert _depth(net, trace.states[k], k) == k


def _depth(net, target, bound: int, cap: int = 200_000) -> int | None:
    """The breadth-first depth of `target` if at most `bound` (None otherwise). Only the layers
    up to `bound` are listed, which the checker stored too, so this stays as small as the
    check; `cap` keeps a wrong bound from listing a large product (it once listed 373,184
    states and 1.2 GiB of graph, and CI was killed for memory)."""
    seen, layer = {net.initial_state}, [net.initial_state]
    for depth in range(bound + 1):
        if target in layer:
            return depth
        nxt = [t for s in layer for t in net.successor_states(s) if t not in seen]
        layer = list(dict.fromkeys(nxt))
        seen.update(layer)
        assert len(seen) <= cap, f"more than {cap} states within depth {bound}"
    return None


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(livelock_protocol_yaml(), topologies())
@example(  # a fair cycle must pass where the chattering neighbours are blocked (full queues)
    "protocol: gen\nsignals: [a]\nchannels:\n  f: {kind: fifo, capacity: 1, lossy: true}\n"
    "templates:\n  T0:\n    per: link\n    states:\n      S0: {initial: true}\n"
    "      S1: {progress: true}\n    transitions:\n"
    "      - {from: S0, to: S0, guard: \"true\", do: [{send: a, to: all}]}\n"
    "      - {from: S0, to: S0, on: {receive: a}}\n",
    ("ring", 3, frozenset({(0, 1), (0, 2), (1, 2)})))
def test_livelock_agrees_with_brute_force(text, topo) -> None:
    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is None:
        return
    report = check_livelock(net, Limits(max_states=5000))
    python = check_livelock(net, Limits(max_states=5000), engine="python")
    assert (python.verdict, python.stats.states, python.stats.transitions, python.cycle_start,
            python.components) == (report.verdict, report.stats.states, report.stats.transitions,
                                   report.cycle_start, report.components)
    assert python.trace == report.trace
    if report.verdict == "inconclusive":
        return
    if report.verdict == "violated":
        assert_lasso(net, report)
    expected = brute_force(net)
    event(f"verdict {report.verdict}, oracle {'ran' if expected is not None else 'skipped'}")
    if expected is not None:
        assert (report.verdict == "violated") == expected


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(livelock_protocol_yaml(timed=True), topologies())
def test_timed_livelock_agrees_with_brute_force(text, topo) -> None:
    """Under discrete time, with time an agent of weak fairness (`step_movers` of a tick):
    both engines, and the oracle over every set of simple cycles."""
    spec, n, _ = topo
    net = generated_network(text, spec, n, "discrete")
    if net is None:
        return
    report = check_livelock(net, Limits(max_states=5000))
    python = check_livelock(net, Limits(max_states=5000), engine="python")
    assert (python.verdict, python.stats.states, python.cycle_start) == \
        (report.verdict, report.stats.states, report.cycle_start)
    if report.verdict == "violated":
        assert_lasso(net, report)
    expected = brute_force(net) if report.verdict != "inconclusive" else None
    event(f"verdict {report.verdict}, oracle {'ran' if expected is not None else 'skipped'}")
    if expected is not None:
        assert (report.verdict == "violated") == expected


def _net(text: str, topology: str = "line", n: int = 2):
    protocol, _ = parse_protocol_text(text, "t.yaml")
    return compile_network(protocol, build_topology(topology, n))


RETRY_TEXT = Path(RETRY).read_text(encoding="utf-8")


def test_both_time_out_and_retry_is_a_livelock() -> None:
    net = _net(RETRY_TEXT)
    report = check_livelock(net)
    assert (report.verdict, report.kind) == ("violated", "livelock")
    assert "v0.link->1" in report.reason and "v1.link->0" in report.reason
    assert_lasso(net, report)
    assert report.components is not None and report.components >= 2


def test_a_cycle_through_a_progress_state_is_not_a_livelock() -> None:
    text = RETRY_TEXT.replace("Asking: {timeout: 5,", "Asking: {timeout: 5, progress: true,")
    assert "progress: true," in text
    assert check_livelock(_net(text)).verdict == "holds"


UNFAIR = """\
protocol: unfair
signals: []
templates:
  spinner:
    states:
      Spin: {initial: true, end: true}
    transitions:
      - {from: Spin, to: Spin}
  worker:
    states:
      Busy: {initial: true}
      Done: {end: true, progress: true}
    transitions:
      - {from: Busy, to: Done}
"""


def test_an_unfair_cycle_is_not_a_livelock() -> None:
    # the spinner cycles alone while the worker, always enabled, never moves: unfair
    assert check_livelock(_net(UNFAIR, "ring", 1)).verdict == "holds"
    # without the worker's progress flag, the cycle where both move is a livelock
    report = check_livelock(_net(UNFAIR.replace(", progress: true", ""), "ring", 1))
    assert report.verdict == "violated"


CHATTER = """\
protocol: chatter
signals: [x]
channels:
  acoustic: {kind: fifo, capacity: 1, lossy: LOSSY}
templates:
  link:
    per: link
    states:
      Talk: {initial: true, end: true}
    transitions:
      - {from: Talk, to: Talk, do: [{send: x}]}
"""


def test_a_cycle_that_needs_a_loss_is_not_a_livelock() -> None:
    lossy = _net(CHATTER.replace("LOSSY", "true"))
    assert check_livelock(lossy).verdict == "holds"
    # the same chatter, drained by the receiver instead of by losses, is a livelock
    drained = CHATTER.replace("LOSSY", "false") + \
        "      - {from: Talk, to: Talk, on: {receive: x}}\n"
    report = check_livelock(_net(drained))
    assert report.verdict == "violated"
    assert_lasso(_net(drained), report)


def test_limits_make_the_livelock_check_inconclusive() -> None:
    net = compile_network(load_protocol(ROOT / "examples/protocols/acs.yaml"),
                          build_topology("ring", 3), "discrete")
    for engine in ("compiled", "python"):
        report = check_livelock(net, Limits(max_states=200), engine=engine)
        assert (report.verdict, report.exit_code) == ("inconclusive", 3)
        assert report.limit == "max states 200"
        assert report.components == report.stats.states  # the stored states were searched
        timed = check_livelock(net, Limits(time_limit=0), engine=engine)
        assert (timed.verdict, timed.limit, timed.components) == ("inconclusive", "time limit 0 s",
                                                                  None)


def _cuts(net, full) -> list[int]:
    return sorted({max(1, full.stats.states // d) for d in (16, 4, 2)})


@pytest.mark.parametrize("name,time", [("acs", "untimed"), ("scs_v1", "discrete"),
                                       ("acs_v1", "discrete"), ("acs", "discrete"),
                                       ("acs_naive", "untimed")])
@pytest.mark.parametrize("threads", ["1", "2"])
def test_a_states_limit_searches_the_states_stored(name, time, threads, monkeypatch) -> None:
    """Cut by --max-states, the livelock check still searches the states stored, in the graph
    they span: both engines agree (the compiled one on one thread and on two, which may stop
    inside a block), a livelock found there is a genuine one (replayed against the
    definition), and a network free of livelocks is never reported violated."""
    monkeypatch.setenv("FSMSPEC_THREADS", threads)
    protocol = load_protocol(ROOT / f"examples/protocols/{name}.yaml")
    net = compile_network(protocol, build_topology("line", 2), time)
    full = check_livelock(net)
    for cut in _cuts(net, full):
        compiled = check_livelock(net, Limits(max_states=cut), engine="compiled")
        python = check_livelock(net, Limits(max_states=cut), engine="python")
        key = ("verdict", "limit", "reason", "components", "cycle_start", "trace")
        assert [getattr(compiled, k) for k in key] == [getattr(python, k) for k in key]
        assert (compiled.stats.states, compiled.stats.transitions) == \
            (python.stats.states, python.stats.transitions)
        assert compiled.limit == f"max states {cut}" and compiled.components is not None
        if compiled.verdict == "violated":
            assert full.verdict == "violated"
            assert f"before the max states {cut})" in compiled.reason
            assert_lasso(net, compiled)
        else:
            assert compiled.verdict == "inconclusive"


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(livelock_protocol_yaml(), topologies(), st.integers(1, 300))
def test_a_random_states_limit_agrees_between_engines_and_with_the_full_search(
        text, topo, cut) -> None:
    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is None:
        return
    full = check_livelock(net, Limits(max_states=5000))
    compiled = check_livelock(net, Limits(max_states=cut), engine="compiled")
    python = check_livelock(net, Limits(max_states=cut), engine="python")
    key = ("verdict", "limit", "reason", "components", "cycle_start", "trace")
    assert [getattr(compiled, k) for k in key] == [getattr(python, k) for k in key]
    event(f"cut {compiled.verdict}, full {full.verdict}")
    if compiled.verdict == "violated":
        assert full.verdict != "holds"
        assert_lasso(net, compiled, shortest=full.verdict != "inconclusive")
    elif full.verdict != "inconclusive" and full.stats.states <= cut:
        assert compiled.verdict == full.verdict  # the cut was not reached


def test_a_states_limit_finds_the_livelock_of_a_large_network() -> None:
    """acs_v1 on a ring of 3 under discrete time (26.4 M states in all) livelocks among its
    first 200,000 states: found without exploring the rest."""
    net = compile_network(load_protocol(ROOT / "examples/protocols/acs_v1.yaml"),
                          build_topology("ring", 3), "discrete")
    report = check_livelock(net, Limits(max_states=200_000))
    assert report.verdict == "violated" and report.stats.states < 210_000
    assert_lasso(net, report, shortest=False)


def test_cli_reports_what_a_states_limit_left(capsys) -> None:
    acs = str(ROOT / "examples/protocols/acs_v2.yaml")
    args = ["check", acs, "-n", "3", "-t", "ring", "--time", "discrete", "-p", "livelock",
            "--max-states", "2000"]
    assert main(args) == 3
    out = capsys.readouterr().out
    assert "stopped at the max states 2000; no weakly fair cycle without progress among the " \
           "2,002 states stored" in out
    assert main([*args, "--json"]) == 3
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert (data["verdict"], data["limit"], data["components"]) == \
        ("inconclusive", "max states 2000", 2002)
    v1 = str(ROOT / "examples/protocols/acs_v1.yaml")
    assert main(["check", v1, "-n", "3", "-t", "ring", "--time", "discrete", "-p", "livelock",
                 "--max-states", "200000"]) == 1
    out = capsys.readouterr().out
    assert "verdict: LIVELOCK" in out and "before the max states 200000)" in out
    assert main(["check", v1, "-n", "2", "-t", "line", "--time", "discrete", "-p", "livelock",
                 "--max-states", "300", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert (data["verdict"], data["limit"]) == ("violated", "max states 300")


def test_cli_livelock_counterexample(capsys) -> None:
    code = main(["check", RETRY, "-n", "2", "-t", "line", "--property", "livelock"])
    out = capsys.readouterr().out
    assert code == 1
    assert "verdict: LIVELOCK" in out and "cycle:" in out and "↺" in out
    code = main(["check", RETRY, "-n", "2", "-t", "line", "-p", "livelock", "--json"])
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 1 and data["property"] == "livelock"
    assert data["cycle_start"] == 0 and len(data["counterexample"]) == 5


def test_cli_several_properties_exit_with_the_worst(capsys) -> None:
    assert main(["check", RETRY, "-n", "2", "-t", "line", "-p", "deadlock"]) == 0
    capsys.readouterr()
    assert main(["check", RETRY, "-n", "2", "-t", "line", "-p", "deadlock,livelock"]) == 1
    out = capsys.readouterr().out
    assert "no deadlock is reachable" in out and "LIVELOCK" in out
    naive = str(ROOT / "examples/protocols/acs_naive.yaml")
    assert main(["check", naive, "-n", "2", "-t", "line", "-p", "livelock"]) == 0
    assert "HOLDS" in capsys.readouterr().out
    acs = str(ROOT / "examples/protocols/acs.yaml")
    assert main(["check", acs, "-n", "3", "-t", "ring", "-p", "livelock,deadlock",
                 "--max-states", "100"]) == 3
    capsys.readouterr()
    assert main(["check", naive, "-n", "2..3", "-t", "line", "-p", "deadlock,livelock",
                 "--json"]) == 1
    runs = json.loads(capsys.readouterr().out)["runs"]
    assert [(r["vehicles"], r["verdict"]) for r in runs] == \
        [(2, "violated"), (2, "holds"), (3, "violated"), (3, "holds")]


def test_cli_unknown_property_is_a_usage_error(capsys) -> None:
    assert main(["check", RETRY, "-p", "deadlock,livlock"]) == 2
    err = capsys.readouterr().err
    assert "unknown property 'livlock'" in err and "did you mean 'livelock'?" in err


@pytest.mark.parametrize("name", ["acs", "scs"])
def test_shipped_protocols_livelock_on_a_line_of_two(name: str) -> None:
    net = compile_network(load_protocol(ROOT / f"examples/protocols/{name}.yaml"),
                          build_topology("line", 2))
    report = check_livelock(net)
    assert report.verdict == "violated"
    assert_lasso(net, report)


def test_cli_livelock_trace_out(tmp_path, capsys) -> None:
    out = tmp_path / "lasso.md"
    assert main(["check", RETRY, "-n", "2", "-t", "line", "-p", "livelock", "--trace-out",
                 str(out)]) == 1
    text = out.read_text(encoding="utf-8")
    assert "LIVELOCK" in text and "the cycle starts after step 0" in text


WIDE = """\
protocol: wide
signals: []
templates:
  counter:
    variables:
      x: {type: int, min: 0, max: 299}
    states:
      Count: {initial: true, PROGRESS}
    transitions:
      - {from: Count, to: Count, guard: "x < 299", do: [{set: {x: x + 1}}]}
      - {from: Count, to: Count, guard: "x == 299", do: [{set: {x: 0}}]}
"""


def test_networks_with_tuple_states_are_checked_too() -> None:
    net = _net(WIDE.replace(", PROGRESS", ""), "ring", 1)
    assert isinstance(net.initial_state, tuple)  # 300 local states: more than a byte
    report = check_livelock(net)
    assert report.verdict == "violated" and len(report.trace) == 300
    assert_lasso(net, report)
    assert check_livelock(_net(WIDE.replace("PROGRESS", "progress: true"), "ring", 1)).verdict \
        == "holds"


EXAMPLES = sorted((ROOT / "examples/protocols").glob("*.yaml"))
SEMANTICS = [(p.stem, time) for p in EXAMPLES for time in ("untimed", "discrete")
             if time == "untimed" or load_protocol(p).time is not None]


@pytest.mark.parametrize("name,time", SEMANTICS)
def test_compiled_search_matches_the_explicit_graph_on_every_example(name, time) -> None:
    """The component search without edges (fsmspec.checks.fairscc) against the explicit graph of
    verify.liveness: same verdict, counts, components and lasso, on every example (under
    discrete time where it declares `time:`)."""
    protocol = load_protocol(ROOT / f"examples/protocols/{name}.yaml")
    net = compile_network(protocol, build_topology("line", 2), time)
    compiled = check_livelock(net, engine="compiled")
    python = check_livelock(net, engine="python")
    assert (compiled.verdict, compiled.stats.states, compiled.stats.transitions,
            compiled.components, compiled.cycle_start, compiled.trace) == \
        (python.verdict, python.stats.states, python.stats.transitions, python.components,
         python.cycle_start, python.trace)
    if compiled.verdict == "violated":
        assert_lasso(net, compiled)


# the examples whose ring of 3 has under 20,000 states (request_timeout: under discrete time)
SMALL = ("acs_naive", "scs_naive", "ranging", "request_timeout/discrete")


@pytest.mark.parametrize("name,time", SEMANTICS)
def test_the_compiled_graph_is_the_explicit_one(name, time, monkeypatch) -> None:
    """`build_graph` (what the compositional livelock check hands to verify.liveness): the
    compiled listing of every stored state's steps, 7 states per call, equals
    `Network.expand_state`'s, edge for edge."""
    monkeypatch.setattr("fsmspec.checks.liveness.EDGE_STATES", 7)
    protocol = load_protocol(ROOT / f"examples/protocols/{name}.yaml")
    for spec, n in (("line", 2), ("ring", 3)):  # the ring: the examples under 20,000 states
        net = compile_network(protocol, build_topology(spec, n), time)
        compiled, _ = build_graph(net, Limits(max_states=20_000), engine="compiled")
        python, _ = build_graph(net, Limits(max_states=20_000), engine="python")
        small = name in SMALL or f"{name}/{time}" in SMALL
        assert (compiled is None) == (python is None) == (spec == "ring" and not small)
        if python is None:
            continue
        assert (compiled.states, compiled.depth) == (python.states, python.depth)
        for field in ("src", "dst", "movers", "loss", "progress", "parent"):
            assert np.array_equal(getattr(compiled, field), getattr(python, field)), field


def test_the_component_search_resumes_where_it_paused(monkeypatch) -> None:
    """The search pauses every SCC_CHUNK expansions (for Ctrl-C, the time limit and progress
    reports); pausing after every few must not change what it finds."""
    net = compile_network(load_protocol(ROOT / "examples/protocols/acs_v1.yaml"),
                          build_topology("ring", 3))
    whole = check_livelock(net)
    monkeypatch.setattr("fsmspec.checks.liveness.SCC_CHUNK", 3)
    paused = check_livelock(net)
    assert whole.verdict == "violated"
    assert (paused.verdict, paused.components, paused.cycle_start, paused.trace) == \
        (whole.verdict, whole.components, whole.cycle_start, whole.trace)


@pytest.mark.parametrize("name,time", [("acs_v1", "discrete"), ("acs", "untimed"),
                                       ("scs_v1", "discrete")])
def test_the_lasso_does_not_depend_on_how_the_component_is_listed(name, time,
                                                                   monkeypatch) -> None:
    """The fair component's steps are listed EDGE_STATES states per compiled call (memory and
    Ctrl-C wait for one call); one state per call gives the same report, lasso included."""
    protocol = load_protocol(ROOT / f"examples/protocols/{name}.yaml")
    net = compile_network(protocol, build_topology("line", 2), time)
    key = ("verdict", "reason", "components", "cycle_start", "trace")
    whole = check_livelock(net, engine="compiled")
    assert whole.verdict == "violated"
    monkeypatch.setattr("fsmspec.checks.liveness.EDGE_STATES", 1)
    split = check_livelock(net, engine="compiled")
    assert [getattr(split, k) for k in key] == [getattr(whole, k) for k in key]
    assert_lasso(net, split)


@pytest.mark.parametrize("name,time", SEMANTICS)
@pytest.mark.parametrize("threads", ["1", "2"])
def test_the_states_stored_so_far_are_searched_while_the_search_goes_on(
        name, time, threads, monkeypatch) -> None:
    """Early checks (EARLY_FIRST, EARLY_FACTOR: here at 40, 80, 160 ... states): the verdict
    is the full search's; a livelock found early is genuine (its lasso replays), found among
    the first checkpoint's states, no more; a network without livelocks is searched to the
    end and reported as without them (the same components)."""
    monkeypatch.setenv("FSMSPEC_THREADS", threads)
    protocol = load_protocol(ROOT / f"examples/protocols/{name}.yaml")
    net = compile_network(protocol, build_topology("ring", 3), time)
    full = check_livelock(net, Limits(max_states=3_000_000))
    assume_fits = full.verdict != "inconclusive"
    monkeypatch.setattr("fsmspec.checks.liveness.EARLY_FIRST", 40)
    monkeypatch.setattr("fsmspec.checks.liveness.EARLY_FACTOR", 2)
    early = check_livelock(net, Limits(max_states=3_000_000))
    if not assume_fits:
        assert early.verdict in ("violated", "inconclusive")
    else:
        assert early.verdict == full.verdict, (name, time)
    if early.verdict == "violated":
        assert_lasso(net, early, shortest=False)
        k = early.stats.states
        assert k < full.stats.states and k >= 40 and (k // 40) & (k // 40 - 1) == 0  # 40 * 2^i
        assert f"found among the first {k:,} states" in early.reason
    elif early.verdict == "holds":
        assert (early.stats.states, early.components) == (full.stats.states, full.components)


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(livelock_protocol_yaml(), topologies(), st.integers(1, 200))
def test_early_checks_agree_with_the_full_search(text, topo, first) -> None:
    """Random protocols, early checks from a random first checkpoint: the same verdict as the
    search without them, and every lasso found early replays on the network."""
    import fsmspec.checks.liveness as liveness

    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is None:
        return
    full = check_livelock(net, Limits(max_states=5000))
    saved = liveness.EARLY_FIRST, liveness.EARLY_FACTOR
    liveness.EARLY_FIRST, liveness.EARLY_FACTOR = first, 2
    try:
        early = check_livelock(net, Limits(max_states=5000))
    finally:
        liveness.EARLY_FIRST, liveness.EARLY_FACTOR = saved
    event(f"full {full.verdict}, early found it: {early.stats.states < full.stats.states}")
    if full.verdict != "inconclusive":
        assert early.verdict == full.verdict
    if early.verdict == "violated":
        assert_lasso(net, early, shortest=False)


def test_a_livelock_of_a_large_network_is_found_without_storing_it_all() -> None:
    """acs_v1 on a ring of 3 under discrete time has 26.4 M states; with no limit given, the
    second early check (524,288 states) finds its livelock."""
    net = compile_network(load_protocol(ROOT / "examples/protocols/acs_v1.yaml"),
                          build_topology("ring", 3), "discrete")
    report = check_livelock(net)
    assert report.verdict == "violated" and report.stats.states == 524_288
    assert "found among the first 524,288 states" in report.reason and report.limit == ""
    assert_lasso(net, report, shortest=False)


def test_a_limit_during_an_early_search_reports_the_states_stored(monkeypatch) -> None:
    """Regression: a time limit that passed while the states stored so far were searched
    reported the checkpoint's count (33,554,432 for ranging on the complete graph of 5) as the
    states explored; it is the count stored."""
    import fsmspec.checks.liveness as liveness

    net = compile_network(load_protocol(ROOT / "examples/protocols/acs_naive.yaml"),
                          build_topology("ring", 4))
    monkeypatch.setattr(liveness, "EARLY_FIRST", 1000)
    monkeypatch.setattr(liveness, "SCC_CHUNK", 10)  # the search polls its watch at once
    real = liveness.Watch
    # the component search's watch is out of time at once (the exploration keeps its own)
    monkeypatch.setattr(liveness, "Watch", lambda limits, *a: real(Limits(time_limit=0.0), *a))
    report = liveness.check_livelock(net, Limits(time_limit=600))
    assert report.verdict == "inconclusive" and report.limit.startswith("time limit")
    checkpoints = {1000 * 8**i for i in range(6)}  # what the searches covered
    assert 1000 < report.stats.states < 133_055 and report.stats.states not in checkpoints
