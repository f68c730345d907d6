"""Regression tests for parser bugs found while writing docs/language.md and the JSON Schema."""

from __future__ import annotations

import pytest

from fsmspec import SpecError, parse_protocol_text
from fsmspec.model import Send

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
