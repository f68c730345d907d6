"""A product or trace diagram holds exactly the states and steps of the check it came from."""

from __future__ import annotations

import pytest

from fsmspec import build_topology, check_safety, compile_network, load_protocol
from fsmspec.output import mermaid as render_mermaid
from fsmspec.output.diagram import (
    PRODUCT_READABLE,
    SUMMARY_LIMIT,
    Arrow,
    Note,
    ProductTooLarge,
    control_key,
    explore_product,
    product_graph,
    product_summary,
    sequence_chart,
    step_label,
    trace_neighbourhood,
)
from verify import explore

from .helpers import ACS, EXAMPLES, NAIVE

CASES = [(NAIVE, "ring", 2), (NAIVE, "line", 3), (ACS, "ring", 2)]


@pytest.mark.parametrize(("path", "topo", "n"), CASES, ids=lambda x: getattr(x, "stem", str(x)))
def test_product_is_the_reachable_state_space(path, topo, n) -> None:
    net = compile_network(load_protocol(str(path)), build_topology(topo, n))
    report = check_safety(net.protocol, net.graph)
    prod = explore_product(net, limit=10_000)
    g = product_graph(net, report.trace, limit=10_000)
    # the same states and steps as an exhaustive exploration of the checker's successor relation
    full = explore([net.initial_state], net.successor_states, is_deadlock=lambda s: False)
    assert full.verdict == "holds"
    assert len(g.nodes) == len(prod.states) == full.stats.states
    assert len(g.edges) == len(prod.steps) == full.stats.transitions
    assert set(prod.states) == {s for s in _reachable(net)}
    for (src, step, dst), e in zip(prod.steps, g.edges, strict=True):
        assert (e.src, e.dst, e.label) == (f"p{src}", f"p{dst}", step_label(net, step))
        assert (step, prod.states[dst]) in net.successors(prod.states[src])
    # deadlocks: exactly the states without a step that are not valid ends
    ids = {s: f"p{k}" for k, s in enumerate(prod.states)}
    dead = {ids[s] for s in prod.states if not net.successors(s) and not net.is_valid_end(s)}
    assert {nd.id for nd in g.nodes if "deadlock" in nd.roles} == dead
    # the counterexample: its states outlined, its steps numbered 1..k in order
    if report.trace is None:
        assert not any("trace" in nd.roles for nd in g.nodes)
        return
    assert {nd.id for nd in g.nodes if "trace" in nd.roles} == {ids[s] for s in report.trace.states}
    numbered = sorted((e for e in g.edges if e.step), key=lambda e: e.step)
    assert [e.step for e in numbered] == list(range(1, len(report.trace) + 1))
    assert [(e.src, e.dst, e.label) for e in numbered] == [
        (ids[a], ids[b], step_label(net, st)) for a, st, b in
        zip(report.trace.states, report.trace.steps, report.trace.states[1:], strict=False)]
    assert "deadlock" in g.node(ids[report.trace.states[-1]]).roles


def _reachable(net):
    seen, todo = {net.initial_state}, [net.initial_state]
    while todo:
        for t in net.successor_states(todo.pop()):
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return seen


def test_product_refuses_beyond_the_limit_and_counts() -> None:
    net = compile_network(load_protocol(str(NAIVE)), build_topology("ring", 2))
    with pytest.raises(ProductTooLarge) as exc:
        explore_product(net, limit=10)
    assert exc.value.exact and exc.value.states == len(_reachable(net))
    with pytest.raises(ProductTooLarge) as exc:
        explore_product(net, limit=5, count_cap=12)
    assert not exc.value.exact and exc.value.states == 13


@pytest.mark.parametrize("path", [p for p in EXAMPLES if "naive" in p.stem], ids=lambda p: p.stem)
@pytest.mark.parametrize(("topo", "n"), [("ring", 2), ("ring", 3), ("star", 4)])
def test_sequence_chart_is_the_trace(path, topo, n) -> None:
    report = check_safety(load_protocol(str(path)), build_topology(topo, n))
    assert report.trace is not None
    net, trace = report.network, report.trace
    chart = sequence_chart(net, trace, verdict="DEADLOCK")
    assert chart.steps == len(trace) and chart.lifelines == tuple(f"v{v}" for v in range(n))
    steps = [e.step for e in chart.events]
    assert steps == sorted(steps) and set(range(1, len(trace) + 1)) <= set(steps)
    for k, step in enumerate(trace.steps, 1):
        arrows = [e for e in chart.events if isinstance(e, Arrow) and e.step == k]
        assert [(a.src, a.dst, a.label) for a in arrows] == \
            [(m.src, m.dst, f"{m.signal} ({m.channel})") for m in step.sent] + \
            [(m.src, m.dst, f"{m.signal} ({m.channel}) lost: queue full")
             for m in getattr(step, "dropped", ())]
        moves = [e for e in chart.events if isinstance(e, Note) and e.step == k
                 and e.role == "move"]
        assert len(moves) == len(step.moves)
        for note, mv in zip(moves, step.moves, strict=True):
            m = net.machines[mv.machine]
            assert note.over == (m.vehicle,)
            assert note.text.startswith(f"{k}. {m.name}: {mv.src} → {mv.dst}")
        losses = [e for e in chart.events if isinstance(e, Note) and e.step == k
                  and e.role == "loss"]
        assert len(losses) == (step.lost is not None)
        if step.lost is not None:
            assert losses[0].over == (step.lost.dst,)
    finals = [e for e in chart.events if isinstance(e, Note) and e.role == "final"]
    assert [f.over for f in finals] == [(v,) for v in range(n)]
    stuck = {net.machines[m].vehicle for m in net.not_at_end(trace.states[-1])}
    for f in finals:
        assert ("(end)" not in f.text) == (f.over[0] in stuck) or f.over[0] in stuck
    assert chart.events[-1].role == "verdict" and chart.events[-1].over == tuple(range(n))


@pytest.mark.parametrize(("path", "topo", "n"), CASES, ids=lambda x: getattr(x, "stem", str(x)))
def test_a_summary_merges_exactly_the_states_with_the_same_control_states(path, topo, n) -> None:
    net = compile_network(load_protocol(str(path)), build_topology(topo, n))
    report = check_safety(net.protocol, net.graph)
    prod = explore_product(net, limit=10_000)
    full = product_graph(net, report.trace, limit=10_000)
    g = product_summary(net, prod, report.trace)
    assert product_graph(net, report.trace, limit=10_000, summary_above=len(prod.states)) == full
    drawn = g if len(g.nodes) <= SUMMARY_LIMIT else trace_neighbourhood(net, prod, report.trace)
    assert product_graph(net, report.trace, 10_000, summary_above=len(prod.states) - 1) == drawn
    keys = [control_key(net, s) for s in prod.states]
    assert len(g.nodes) == len(set(keys))
    box = {key: f"g{k}" for k, key in enumerate(dict.fromkeys(keys))}
    counts = {nd.id: int(nd.notes[-1].split()[0]) for nd in g.nodes}
    assert counts == {b: keys.count(key) for key, b in box.items()}
    assert {(e.src, e.dst) for e in g.edges} == \
        {(box[keys[a]], box[keys[b]]) for a, _, b in prod.steps}
    for role in ("deadlock", "end", "trace", "initial"):  # a box has a role if a member has it
        members = {box[keys[int(nd.id[1:])]] for nd in full.nodes if role in nd.roles}
        assert {nd.id for nd in g.nodes if role in nd.roles} == members, role


def test_a_product_too_large_to_summarise_shows_the_counterexample_neighbourhood() -> None:
    """acs_naive on a complete graph of 3: 6,919 states in 1,074 combinations of control
    states, over Mermaid's text limit even summarised; the diagram is the counterexample's
    path, every state one step off it and the steps from the path."""
    net = compile_network(load_protocol(str(NAIVE)), build_topology("complete", 3))
    report = check_safety(net.protocol, net.graph)
    prod = explore_product(net, limit=10_000)
    assert len(product_summary(net, prod, report.trace).nodes) > SUMMARY_LIMIT
    g = product_graph(net, report.trace, 10_000, summary_above=PRODUCT_READABLE)
    index = {s: k for k, s in enumerate(prod.states)}
    path = {index[s] for s in report.trace.states}
    near = path | {b for a, _, b in prod.steps if a in path}
    assert {n.id for n in g.nodes} == {f"p{k}" for k in near}
    assert sorted((e.src, e.dst) for e in g.edges) == \
        sorted((f"p{a}", f"p{b}") for a, _, b in prod.steps if a in path)
    assert sorted(e.step for e in g.edges if e.step) == list(range(1, len(report.trace) + 1))
    assert "one step off it" in g.notes[0] and "--full" in g.notes[0]
    assert len(render_mermaid.graph(g)) < render_mermaid.TEXT_LIMIT
