"""Destinations as expressions (`to: (self + 1) % N`), vehicle attributes (the protocol's
`attributes:`, set by a topology file's `vehicles:` or `--attr`), `--fairness weak`, and the
warning for a per-link receive that hears only its peer."""

from __future__ import annotations

import pytest

from fsmspec import SpecError, build_topology, check, compile_network, parse_protocol_text
from fsmspec.cli.main import main
from fsmspec.semantics.topology import set_attributes
from tests.fsmspec.test_errors import at, errors, run

from .test_errors import EXAMPLES

CLASSIC = EXAMPLES / "classic"
RING = str(CLASSIC / "token_ring.yaml")
ABP = str(CLASSIC / "alternating_bit.yaml")
PAIR = str(CLASSIC / "pair.yaml")


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_one_ring_file_for_every_n(n):
    result = check(RING, "ring", vehicles=n)
    assert result.verdict == "holds", [r.reason for r in result.reports]


def test_a_destination_that_is_no_neighbour_names_the_vehicle(capsys):
    code = main(["check", RING, "-n", "3", "-t", "line"])
    err = capsys.readouterr().err
    assert code == 2
    text = (CLASSIC / "token_ring.yaml").read_text()
    assert f"{RING}:{at(text, '{from: Idle')}: error: on vehicle 0, 'receive from " \
           "(self + N - 1) % N' (= 2) names a vehicle that is not a neighbour " \
           "(neighbours: [1])" in err
    assert "on vehicle 2, 'send to (self + 1) % N' (= 0) names a vehicle that is not a " \
           "neighbour" in err


LINE = """\
signals: [hop]
channels:
  c: {kind: fifo, capacity: 1}
templates:
  relay:
    states:
      Wait: {initial: true, end: true}
      Done: {end: true, progress: true}
    transitions:
      - {from: Wait, to: Done, guard: "self == 0 and self + 1 < N",
         do: [{send: hop, to: self + 1}]}
      - {from: Wait, to: Done, on: {receive: hop, from: self - 1},
         guard: "0 < self and self + 1 == N"}
      - from: Wait
        to: Done
        on: {receive: hop, from: self - 1}
        guard: "0 < self and self + 1 < N"
        do: [{send: hop, to: self + 1}]
"""


@pytest.mark.parametrize("n", [2, 3, 5])
def test_a_guard_that_cannot_hold_leaves_its_destination_unchecked(n):
    """On a line the last vehicle has no `self + 1`: its guard excludes the send there."""
    p, _ = parse_protocol_text(LINE)
    net = compile_network(p, build_topology("line", n))
    result = check(p, build_topology("line", n))
    assert result.verdict == "holds"
    assert net.successor_states(net.initial_state)


@pytest.mark.parametrize("old,new,needle,message", [
    ("to: self + 1}]}", "to: self == 1}]}", "self == 1}]}", "a vehicle expression must be "
     "an int, got bool"),
    ("to: self + 1}]}", "to: self + x}]}", "x}]}", "unknown name 'x'"),
    ("from: self - 1},\n         guard: \"0 < self and self + 1 == N\"",
     "from: sef - 1},\n         guard: \"0 < self and self + 1 == N\"", "sef",
     "unknown name 'sef'"),
])
def test_bad_destination_expressions(capsys, tmp_path, old, new, needle, message):
    text = LINE.replace(old, new)
    assert text != LINE
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    first = errors(err)[0]
    assert first.startswith(f"{path}:{at(text, needle)}: error: "), err
    assert message in first


def test_attributes_from_a_topology_file_give_the_roles():
    """Without a transmitter nothing is sent; pair.yaml makes vehicle 0 one."""
    idle = check(ABP, "line", "deadlock", vehicles=2)
    busy = check(ABP, build_topology(PAIR, None), "deadlock")
    assert idle.verdict == busy.verdict == "holds"
    assert idle.reports[0].stats.states < busy.reports[0].stats.states


def test_attr_on_the_command_line_as_the_topology_file(capsys):
    main(["check", ABP, "-t", PAIR, "-p", "deadlock", "--json"])
    by_file = capsys.readouterr().out
    main(["check", ABP, "-n", "2", "-t", "line", "-p", "deadlock", "--json",
          "--attr", "0.role=transmitter"])
    by_option = capsys.readouterr().out
    states = [line for line in by_file.splitlines() if '"states"' in line]
    assert states and states == [line for line in by_option.splitlines() if '"states"' in line]


@pytest.mark.parametrize("attr,message", [
    ("0.rol=transmitter", "--attr:1:1: error: vehicle 0: unknown attribute 'rol'; did you mean "
     "'role'?"),
    ("1.role=transmiter", "--attr:1:1: error: vehicle 1: attribute 'role' is enum{receiver, "
     "transmitter}, got 'transmiter'; did you mean 'transmitter'?"),
    ("role=x", "--attr:1:1: error: expected V.NAME=VALUE, got 'role=x'"),
    ("7.role=receiver", "--attr:1:1: error: '7.role=receiver' names vehicle 7, outside 0..1"),
])
def test_bad_attributes(capsys, attr, message):
    code = main(["check", ABP, "-n", "2", "-t", "line", "--attr", attr])
    err = capsys.readouterr().err
    assert code == 2
    assert errors(err)[0].startswith(message), err


def test_bad_attributes_in_a_topology_file(capsys, tmp_path):
    topo = tmp_path / "t.yaml"
    topo.write_text("edges: [[0, 1]]\nvehicles:\n  0: {role: boss}\n  5: {role: receiver}\n")
    code = main(["check", ABP, "-t", str(topo)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{topo}:4:3: error: expected a vehicle id from 0 to 1, got 5" in err
    topo.write_text("edges: [[0, 1]]\nvehicles:\n  0: {role: boss}\n")
    code = main(["check", ABP, "-t", str(topo)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{topo}:3:13: error: vehicle 0: attribute 'role' is enum{{receiver, " \
           "transmitter}, got 'boss'" in err


def test_an_attribute_declaration_is_checked_as_a_variable_is():
    bad = """\
attributes:
  uid: {type: int, min: 0, max: 3, default: 7}
signals: []
templates:
  t:
    states:
      S: {initial: true, end: true}
"""
    with pytest.raises(SpecError, match=r"init must be an integer in \[0, 3\], got 7"):
        parse_protocol_text(bad)
    with pytest.raises(SpecError, match="variable 'uid' has the name of a vehicle attribute"):
        parse_protocol_text(bad.replace("default: 7", "default: 1") + "    variables:\n"
                            "      uid: {type: bool}\n")


def test_weak_fairness_finds_the_endless_losses():
    graph = build_topology(PAIR, None)
    default = check(ABP, graph, "livelock")
    weak = check(ABP, graph, "livelock", fairness="weak")
    assert default.verdict == "holds"
    assert weak.verdict == "violated"
    report = weak.reports[0]
    assert "the loss of messages" in report.reason
    assert any(step.kind == "loss" for step in report.trace.steps[report.cycle_start:])
    python = check(ABP, graph, "livelock", fairness="weak", engine="python")
    assert python.verdict == "violated" and len(python.reports[0].trace) == len(report.trace)


def test_weak_fairness_is_refused_with_the_reductions(capsys):
    code = main(["check", ABP, "-t", PAIR, "--fairness", "weak", "--symmetry"])
    err = capsys.readouterr().err
    assert code == 2 and "--fairness weak runs the unreduced livelock search" in err


def test_the_per_link_receive_warning(capsys, tmp_path):
    text = """\
signals: [go]
channels:
  c: {kind: fifo, capacity: 1}
templates:
  leader:
    states:
      S: {initial: true}
      D: {end: true}
    transitions:
      - {from: S, to: D, guard: self == 0, do: [{send: go, to: all}]}
  link:
    per: link
    states:
      W: {initial: true}
      D: {end: true}
    transitions:
      - {from: W, to: D, on: {receive: go}}
"""
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 0
    assert f"{path}:{at(text, '{receive: go}')}: warning: this per-link receive of 'go' hears " \
           "only the link's peer ('from' left out: from: peer), but template 'leader' " \
           "(vehicle) sends it to all" in err
    assert "write from: any" in err
    code, _, err, _ = run(capsys, tmp_path, text.replace("{receive: go}",
                                                         "{receive: go, from: any}"))
    assert code == 0 and "warning" not in err
    # what it warns of: the link machines of 1 and 2 to each other wait forever
    assert check(parse_protocol_text(text)[0], "ring", "deadlock", vehicles=3).kind == \
        "deadlock"


def test_set_attributes_leaves_other_graphs_alone():
    g = build_topology("line", 2)
    set_attributes(g, ["0.role=transmitter"])
    assert g.nodes[0]["attributes"] == {"role": "transmitter"}
    assert "attributes" not in build_topology("line", 2).nodes[0]


def test_the_product_diagram_takes_the_attributes(capsys):
    assert main(["diagram", ABP, "--product", "-t", PAIR]) == 0
    by_file = capsys.readouterr().out
    assert main(["diagram", ABP, "--product", "-n", "2", "-t", "line",
                 "--attr", "0.role=transmitter"]) == 0
    by_option = capsys.readouterr().out
    assert "69 reachable states" in by_file and "69 reachable states" in by_option
    assert main(["diagram", ABP, "--attr", "0.role=transmitter"]) == 2
    assert "--attr applies to the reachable product" in capsys.readouterr().err
