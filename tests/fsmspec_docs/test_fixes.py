"""Regression tests for bugs found while writing docs/language.md and the JSON Schema."""

from __future__ import annotations

import pytest

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.lang.model import Send

SEND_KEY_NOT_FIRST = """\
signals: [a]
channels: {c: {kind: fifo, capacity: 1}}
templates:
  T:
    states: {S: {initial: true, end: true}}
    transitions:
      - {from: S, to: S, do: [{to: 0, send: a}]}
      - {from: S, to: S, on: {receive: a}}
"""


def test_the_action_verb_need_not_be_the_first_key():
    # YAML mappings are unordered: {to: 0, send: a} used to be "unknown action 'to'".
    protocol, _ = parse_protocol_text(SEND_KEY_NOT_FIRST)
    (action,) = protocol.templates[0].transitions[0].actions
    assert action == Send("a", 0, "c", action.loc)


def test_an_action_without_any_verb_is_still_an_unknown_action():
    text = SEND_KEY_NOT_FIRST.replace("{to: 0, send: a}", "{to: 0, via: c}")
    with pytest.raises(SpecError, match="unknown action 'to'"):
        parse_protocol_text(text)


def test_two_verbs_in_one_action_are_rejected():
    text = SEND_KEY_NOT_FIRST.replace("{to: 0, send: a}", "{to: 0, send: a, acquire: r}")
    with pytest.raises(SpecError, match="unknown key 'acquire'"):
        parse_protocol_text(text)


LEADER = """\
signals: [go]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  T:
    states:
      Start: {initial: true}
      Done: {end: true}
    transitions:
      - {from: Start, to: Done, guard: self == 0, do: [{send: go, to: all}]}
      - {from: Start, to: Done, guard: self != 0, on: {receive: go, from: 0}}
"""


def test_a_vehicle_id_need_not_be_a_neighbour_where_the_guard_excludes_the_transition():
    # 'from: 0' used to be an error on vehicle 0 (not its own neighbour) whatever the guard, so
    # a vehicle id could never be used in any template on any topology.
    protocol, _ = parse_protocol_text(LEADER)
    report = check_safety(protocol, build_topology("star", 3))
    assert report.verdict == "holds"
    assert report.stats.states == 5  # 0 sends to both, each leaf receives: 1 + 1 + 2 + 1


def test_a_vehicle_id_that_is_not_a_neighbour_where_the_guard_can_hold_is_still_an_error():
    protocol, _ = parse_protocol_text(LEADER.replace("guard: self != 0, ", ""))
    with pytest.raises(SpecError, match="on vehicle 0, 'receive from 0' names a vehicle that "
                                        "is not a neighbour"):
        compile_network(protocol, build_topology("star", 3))
