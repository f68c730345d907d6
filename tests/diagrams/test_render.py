"""Renderers: DOT accepted by Graphviz, Mermaid well-formed, labels escaped, SVG well-formed."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from fsmspec import (
    build_topology,
    check_safety,
    compile_network,
    load_protocol,
    parse_protocol_text,
)
from fsmspec.output import dot as render_dot
from fsmspec.output import mermaid as render_mermaid
from fsmspec.output import svg as render_svg
from fsmspec.output.diagram import (
    Arrow,
    Edge,
    Graph,
    Node,
    Note,
    ProductTooLarge,
    SequenceChart,
    product_graph,
    sequence_chart,
    template_graph,
)

from .helpers import EXAMPLES, dot_to_svg, needs_dot, svg_texts
from .mermaid_lint import decode, lint_sequence, lint_state_diagram

NASTY = ['say "hi" [x] {y}', "a; b: c # d", "<b>bold</b> & 100% | `tick`", "ünïcødé → 日本 ✓",
         "back\\slash \\n not a newline", "#quot; literally", "[*] --> s0 : fake", "%% comment"]


def nasty_graph() -> Graph:
    nodes = tuple(Node(f"s{k}", text, (text,), frozenset({"initial"} if k == 0 else set()))
                  for k, text in enumerate(NASTY))
    edges = tuple(Edge(f"s{k}", f"s{(k + 1) % len(NASTY)}", text)
                  for k, text in enumerate(NASTY))
    return Graph("g", 'title with "quotes" and ; semicolons', nodes, edges, ("s0",))


def example_graphs():
    for path in EXAMPLES:
        p = load_protocol(str(path))
        for t in p.templates:
            yield f"{path.stem}.{t.name}", template_graph(t, p.name)


@pytest.mark.parametrize(("name", "graph"), list(example_graphs()))
def test_template_mermaid_is_well_formed(name, graph) -> None:
    parsed = lint_state_diagram(render_mermaid.graph(graph))
    assert list(parsed["states"].values()) == [n.label for n in graph.nodes]
    assert parsed["starts"] == list(graph.initial)
    assert [(a, b, label) for a, b, label in parsed["edges"]] == \
        [(e.src, e.dst, e.label) for e in graph.edges]
    for n in graph.nodes:
        assert parsed["descriptions"].get(n.id, []) == list(n.notes)


def test_template_graph_shows_flags_and_labels() -> None:
    p = load_protocol(str(EXAMPLES[0].parent / "acs.yaml"))
    g = template_graph(p.template("link"), p.name)
    notes = {n.label: n.notes for n in g.nodes}
    assert notes["Idle"] == ("initial", "valid end")
    assert notes["Wait"] == ("timeout 10 s",)
    assert notes["Comm"] == ("progress",)
    labels = [e.label for e in g.edges]
    assert "?req<-peer [self > peer] / !ack->peer" in labels
    assert "threshold / acquire modem; !req->peer" in labels
    assert labels == [t.label() for t in p.template("link").transitions]


@needs_dot
@pytest.mark.parametrize(("name", "graph"), list(example_graphs()))
def test_template_dot_is_accepted_by_graphviz(name, graph) -> None:
    texts = svg_texts(dot_to_svg(render_dot.graph(graph)))
    for e in graph.edges:
        assert e.label in texts
    for n in graph.nodes:
        assert n.label in texts


@needs_dot
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_product_dot_is_accepted_by_graphviz(path) -> None:
    net = compile_network(load_protocol(str(path)), build_topology("ring", 2))
    try:  # the larger products take Graphviz seconds each: the small ones keep the suite fast
        g = product_graph(net, check_safety(net.protocol, net.graph).trace, limit=40)
    except ProductTooLarge:
        pytest.skip("product larger than 40 states")
    root = dot_to_svg(render_dot.graph(g))
    assert sum(1 for el in root.iter() if el.get("class") == "node") == len(g.nodes) + 1
    assert sum(1 for el in root.iter() if el.get("class") == "edge") == \
        len(render_dot.drawn_edges(g)) + 1


@needs_dot
def test_a_states_self_loops_are_one_loop_with_every_label() -> None:
    """Regression: acs's Idle, Wait and Poll had stacked self-loops, drawn by Graphviz as
    nested ellipses whose lines ran through the inner labels ("?cancel<-peer")."""
    link = load_protocol(str(EXAMPLES[0])).template("link")
    g = template_graph(link)
    root = dot_to_svg(render_dot.graph(g))
    edges = ["".join(el.find("{*}title").itertext()) for el in root.iter()
             if el.get("class") == "edge"]
    ids = {s.name: f"s{k}" for k, s in enumerate(link.states)}
    for state in ("Idle", "Wait", "Poll"):
        loops = [e for e in g.edges if e.src == e.dst == ids[state]]
        assert len(loops) >= 2
        assert edges.count(f"{ids[state]}->{ids[state]}") == 1
    texts = svg_texts(root)
    assert all(e.label in texts for e in g.edges)


def test_mermaid_escapes_quotes_brackets_unicode() -> None:
    g = nasty_graph()
    text = render_mermaid.graph(g)
    parsed = lint_state_diagram(text)  # nothing ends a statement early
    assert list(parsed["states"].values()) == [" ".join(s.split()) for s in NASTY]
    assert [label for _, _, label in parsed["edges"]] == [" ".join(s.split()) for s in NASTY]
    assert "ünïcødé → 日本 ✓" in text  # unicode passes through unescaped
    assert "#quot;hi#quot;" in text and "#35;quot#59; literally" in text
    assert decode(render_mermaid.escape('a "b" ; c')) == 'a "b" ; c'


def test_mermaid_sequence_escapes_text() -> None:
    chart = SequenceChart("t", ("v0", "v1"), tuple(
        [Arrow(1, 0, 1, text, "fifo") for text in NASTY]
        + [Note(1, (1,), text, "move") for text in NASTY]), 1)
    parsed = lint_sequence(render_mermaid.sequence(chart))
    assert [m[3] for m in parsed["messages"]] == [" ".join(s.split()) for s in NASTY]
    arrows = {r: Arrow(1, 0, 1, "m", r) for r in ("fifo", "rendezvous", "dropped")}
    drawn = lint_sequence(render_mermaid.sequence(SequenceChart("t", ("v0", "v1"),
                                                                tuple(arrows.values()))))
    assert [m[1] for m in drawn["messages"]] == ["-)", "->>", "-x"]
    assert [n[1] for n in parsed["notes"]] == [" ".join(s.split()) for s in NASTY]


@needs_dot
def test_dot_escapes_quotes_brackets_unicode() -> None:
    g = nasty_graph()
    texts = svg_texts(dot_to_svg(render_dot.graph(g)))
    for s in NASTY:
        assert s in texts, s  # each label, as Graphviz lays it out, is exactly the text


def test_dot_quote() -> None:
    assert render_dot.quote('a "b" \\ c\nd') == '"a \\"b\\" \\\\ c\\nd"'


def test_svg_sequence_is_well_formed_xml_with_every_text() -> None:
    chart = SequenceChart('a "title" <&>', ("v0", "v1", "v2"), tuple(
        [Arrow(1, 0, 2, text, "rendezvous") for text in NASTY]
        + [Note(2, (0, 2), text, "verdict") for text in NASTY]), 2, ("queued <x>",))
    root = ET.fromstring(render_svg.sequence(chart).encode("utf-8"))
    flat = " ".join(" ".join(svg_texts(root)).split())
    for s in NASTY:
        for word in s.split():
            assert word in flat


GUARDED = """
protocol: guarded
description: 'labels with "quotes", <brackets> and unicode: ✓'
signals: [go]
inputs: [tick]
channels:
  radio: {kind: fifo, capacity: 1}
templates:
  t:
    per: vehicle
    variables:
      mode: {type: enum, values: [fast, slow], init: fast}
      count: {type: int, min: 0, max: 3, init: 0}
    states:
      A: {initial: true, end: true}
      B: {timeout: 2.5}
    transitions:
      - {from: A, to: B, on: {input: tick}, guard: "count < 2 and mode != 'slow'",
         do: [{set: {count: "count + 1"}}, {send: go, to: all, via: radio}]}
      - {from: B, to: A, on: {receive: go, via: radio}, do: [{set: {mode: "'slow'"}}]}
      - {from: B, to: A, on: timeout}
"""


def test_guards_with_quotes_and_comparisons_survive_every_format() -> None:
    p, _ = parse_protocol_text(GUARDED, "guarded.yaml")
    g = template_graph(p.template("t"), p.name)
    label = g.edges[0].label
    assert "count < 2 and mode != 'slow'" in label
    parsed = lint_state_diagram(render_mermaid.graph(g))
    assert parsed["edges"][0][2] == label
    assert g.node("s1").notes == ("timeout 2.5 s",)
    if shutil.which("dot"):
        assert label in svg_texts(dot_to_svg(render_dot.graph(g)))
    # the product and the trace carry the same label through a real network
    net = compile_network(p, build_topology("line", 2))
    prod = product_graph(net, None, limit=100)
    assert any(label in e.label for e in prod.edges)
    lint_state_diagram(render_mermaid.graph(prod))


def test_sequence_chart_of_a_rendezvous_is_one_solid_arrow() -> None:
    # acs N=2 reaches Comm: its product holds the optical rendezvous as one step
    p = load_protocol(str(EXAMPLES[0].parent / "acs.yaml"))
    net = compile_network(p, build_topology("ring", 2))
    g = product_graph(net, None, limit=500)
    joint = [e for e in g.edges if "Search→Comm" in e.label]
    assert joint and all(" + " in e.label for e in joint)
    rep = check_safety(load_protocol(str(EXAMPLES[0].parent / "acs_naive.yaml")),
                build_topology("ring", 3))
    chart = sequence_chart(rep.network, rep.trace)
    assert all(a.role == "fifo" for a in chart.events if isinstance(a, Arrow))


def test_a_transitions_name_is_drawn() -> None:
    """language.md: a transition's `name` is "free text, shown in diagrams"; it was not."""
    text = """\
signals: [ack]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Search: {end: true}
    transitions:
      - {name: start searching, from: Idle, to: Search}
      - {name: got it, from: Search, to: Idle, on: {receive: ack}}
      - {from: Search, to: Search, on: {receive: ack}}
"""
    protocol, _ = parse_protocol_text(text)
    labels = [e.label for e in template_graph(protocol.template("link")).edges]
    assert labels == ["start searching", "got it: ?ack<-peer", "?ack<-peer"]
    assert "start searching" in render_mermaid.graph(template_graph(protocol.template("link")))
