"""Regression tests for bugs found by the differential test (tests/fsmspec/test_oracle.py)."""

from __future__ import annotations

import pytest

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.lang.expr import INT, Type, compile_expr

RV_TO_ID = """\
protocol: rv_to_id
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  T:
    states:
      S0: {initial: true, end: true}
    transitions:
      - {from: S0, to: S0, do: [{send: a, to: 0, via: rv}]}
      - {from: S0, to: S0, on: {receive: a, via: rv}}
"""


def test_rendezvous_send_to_a_non_neighbour_id_is_a_located_error_not_a_crash():
    # On vehicle 0, 'to: 0' is not a neighbour: compile used to die with IndexError.
    protocol, _ = parse_protocol_text(RV_TO_ID, "rv.yaml")
    with pytest.raises(SpecError) as info:
        compile_network(protocol, build_topology("line", 2))
    (err,) = info.value.errors
    assert "not a neighbour" in err.message
    assert str(err.location) == "rv.yaml:10:33"


ENUM = Type("enum", ("lo", "hi"))


def test_conditional_between_two_enum_literals_has_the_union_type():
    # Used to fail with "branches have different types enum{lo} and enum{hi}".
    e = compile_expr("'lo' if e == 'hi' else 'hi'", {"e": ENUM})
    assert e.type.kind == "enum" and set(e.type.values) == {"lo", "hi"}
    assert e.evaluate({"e": "hi"}) == "lo"
    assert e.evaluate({"e": "lo"}) == "hi"


def test_enum_conditional_assignment_parses_and_runs():
    text = """\
signals: [a]
templates:
  T:
    variables:
      e: {type: enum, values: [lo, hi]}
    states:
      S0: {initial: true, end: true}
    transitions:
      - {from: S0, to: S0, do: [{set: {e: "'lo' if e == 'hi' else 'hi'"}}]}
"""
    protocol, _ = parse_protocol_text(text)
    net = compile_network(protocol, build_topology("line", 1))
    assert net.local(net.initial_state, 0) == ("S0", {"e": "lo"})
    assert [net.local(s, 0) for s in net.successor_states(net.initial_state)] == [
        ("S0", {"e": "hi"})]


def test_enum_conditional_outside_the_target_enum_is_still_rejected():
    text = """\
signals: [a]
templates:
  T:
    variables:
      e: {type: enum, values: [lo, hi]}
    states:
      S0: {initial: true, end: true}
    transitions:
      - {from: S0, to: S0, do: [{set: {e: "'lo' if e == 'hi' else 'mid'"}}]}
"""
    with pytest.raises(SpecError, match="cannot assign"):
        parse_protocol_text(text)


def test_conditional_with_branches_of_different_kinds_is_rejected():
    with pytest.raises(Exception, match="branches have different types"):
        compile_expr("1 if x == 0 else true", {"x": INT})


RV_OVERFLOW = """\
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  T:
    per: link
    variables:
      x: {type: int, min: 0, max: 0}
    states:
      S0: {initial: true}
    transitions:
      - {from: S0, to: S0, do: [{send: a, to: peer}]}
      - {from: S0, to: S0, on: {receive: a}, guard: "GUARD", do: [{set: {x: "x + 1"}}]}
"""


def test_out_of_range_assignment_of_a_rendezvous_receiver_is_a_violation():
    # The joint step is enabled but the receiver's x := x + 1 leaves [0, 0]: a violation.
    # It used to be silently dropped, and the state reported as a deadlock instead.
    protocol, _ = parse_protocol_text(RV_OVERFLOW.replace("GUARD", "true"))
    net = compile_network(protocol, build_topology("line", 2))
    assert net.successor_states(net.initial_state) == []
    reason = net.violation(net.initial_state)
    assert reason is not None and "x := x + 1 gives 1, outside [0, 0]" in reason
    report = check_safety(protocol, build_topology("line", 2))
    assert (report.verdict, report.kind, len(report.trace)) == ("violated", "violation", 0)


def test_rendezvous_receiver_whose_guard_fails_is_no_violation():
    protocol, _ = parse_protocol_text(RV_OVERFLOW.replace("GUARD", "x > 0"))
    net = compile_network(protocol, build_topology("line", 2))
    assert net.violation(net.initial_state) is None
    assert check_safety(protocol, build_topology("line", 2)).kind == "deadlock"


def test_rendezvous_receiver_violation_next_to_an_enabled_local_step():
    text = RV_OVERFLOW.replace("GUARD", "true") + "      - {from: S0, to: S0, on: {input: go}}\n"
    protocol, _ = parse_protocol_text("inputs: [go]\n" + text)
    net = compile_network(protocol, build_topology("line", 2))
    assert len(net.successor_states(net.initial_state)) == 2  # the input, on either vehicle
    assert "x := x + 1 gives 1" in net.violation(net.initial_state)
