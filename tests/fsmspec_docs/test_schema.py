"""fsmspec/protocol.schema.json: a valid draft 2020-12 schema that accepts every example protocol
and every valid example of docs/language.md, and rejects malformed files that the parser rejects."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator

from fsmspec import SpecError, parse_protocol_text
from fsmspec.lang.schema import protocol_schema, schema_path
from textio.errors import Collector
from textio.yamlload import load_yaml

from .doc_blocks import ROOT, blocks

SCHEMA = protocol_schema()
VALIDATOR = Draft202012Validator(SCHEMA)
EXAMPLES = sorted((ROOT / "examples" / "protocols").glob("*.yaml"))
DOC_PROTOCOLS = [b for b in blocks() if b.lang == "yaml"
                 and not {"invalid", "topology"} & set(b.markers)]


def data(text: str) -> object:
    """The YAML as the parser reads it (YAML 1.2 booleans: `on:` is a string key)."""
    out = Collector("<test>")
    root = load_yaml(text, "<test>", out)
    assert root is not None, out.items
    return root.plain()


def schema_errors(text: str) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
            for e in VALIDATOR.iter_errors(data(text))]


def test_the_schema_is_a_valid_draft_2020_12_schema():
    Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_the_accessor_returns_the_packaged_file_as_a_fresh_dict():
    path = schema_path()
    assert path.name == "protocol.schema.json" and path.parent.name == "lang"
    assert json.loads(path.read_text(encoding="utf-8")) == protocol_schema()
    protocol_schema()["title"] = "changed"
    assert protocol_schema()["title"] == "fsmspec protocol"


def test_there_are_examples():
    assert len(EXAMPLES) >= 2
    assert len(DOC_PROTOCOLS) >= 20


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_protocol_validates(path: Path):
    assert schema_errors(path.read_text(encoding="utf-8")) == []


@pytest.mark.parametrize("block", DOC_PROTOCOLS, ids=lambda b: b.id)
def test_every_valid_example_of_the_language_reference_validates(block):
    assert schema_errors(block.text) == []


LINK = """\
protocol: base
signals: [req, ack]
inputs: [go]
resources: [modem]
channels:
  acoustic: {kind: fifo, capacity: 1, lossy: true}
  optical: {kind: rendezvous}
templates:
  link:
    per: link
    variables:
      n: {type: int, min: 0, max: 2}
      b: {type: bool}
      e: {type: enum, values: [lo, hi]}
    states:
      Idle: {initial: true, end: true}
      Wait: {timeout: 5}
    transitions:
      - {from: Idle, to: Wait, on: {input: go}, do: [{send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Idle, on: {receive: ack, via: acoustic}, guard: n < 2,
         do: [{set: {n: n + 1}}]}
      - {from: Wait, to: Idle, on: timeout}
      - {from: [Idle, Wait], to: Idle, on: {receive: req, via: acoustic},
         do: [{acquire: modem}, {send: ack, via: acoustic}, {release: modem}]}
"""

VEHICLE = """\
signals: [req]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  vehicle:
    states:
      Idle: {initial: true, end: true}
    transitions:
      - {from: Idle, to: Idle, guard: self == 0, do: [{send: req, to: all}]}
      - {from: Idle, to: Idle, on: {receive: req, from: any}}
"""

# (base, text to replace, replacement, a fragment of the parser's error)
INVALID = {
    "unknown top-level key": (LINK, "signals:", "signal:", "unknown key 'signal'"),
    "templates missing": (VEHICLE, "templates:\n", "other:\n", "missing key 'templates'"),
    "name not an identifier": (LINK, "[req, ack]", "[req, 2ack]", "expected a signal name"),
    "reserved name": (LINK, "[req, ack]", "[req, any]", "'any' is reserved"),
    "duplicate signal": (LINK, "[req, ack]", "[req, ack, req]", "duplicate signal 'req'"),
    "channel kind": (LINK, "kind: rendezvous", "kind: queue", "unknown channel kind 'queue'"),
    "fifo without capacity": (LINK, "capacity: 1, ", "", "a fifo channel needs a 'capacity'"),
    "capacity too large": (LINK, "capacity: 1", "capacity: 256", "capacity must be an integer"),
    "capacity not an integer": (LINK, "capacity: 1", "capacity: '1'",
                                "capacity must be an integer"),
    "lossy rendezvous": (LINK, "{kind: rendezvous}", "{kind: rendezvous, lossy: true}",
                         "a rendezvous channel cannot be lossy"),
    "rendezvous capacity": (LINK, "{kind: rendezvous}", "{kind: rendezvous, capacity: 1}",
                            "a rendezvous channel has no capacity"),
    "lossy yes": (LINK, "lossy: true", "lossy: yes", "expected true or false, got 'yes'"),
    "per team": (LINK, "per: link", "per: team", "expected vehicle or link"),
    "int without max": (LINK, "min: 0, max: 2", "min: 0", "needs 'min' and 'max'"),
    "enum without values": (LINK, "{type: enum, values: [lo, hi]}", "{type: enum}",
                            "needs a list of 'values'"),
    "bool init 1": (LINK, "b: {type: bool}", "b: {type: bool, init: 1}",
                    "expected true or false, got 1"),
    "variable type": (LINK, "b: {type: bool}", "b: {type: boolean}",
                      "unknown variable type 'boolean'"),
    "state flag typo": (LINK, "{timeout: 5}", "{timout: 5}", "unknown key 'timout'"),
    "timeout zero": (LINK, "{timeout: 5}", "{timeout: 0}", "expected a positive duration"),
    "timeout true": (LINK, "{timeout: 5}", "{timeout: true}", "expected a positive duration"),
    "initial not a flag": (LINK, "{initial: true, end: true}", "{initial: 1, end: true}",
                           "expected true or false"),
    "no states": (VEHICLE, "    states:\n      Idle: {initial: true, end: true}\n", "",
                  "missing key 'states'"),
    "transition without to": (LINK, "{from: Wait, to: Idle, on: timeout}",
                              "{from: Wait, on: timeout}", "missing key 'to'"),
    "transition key typo": (LINK, "{from: Wait, to: Idle, on: timeout}",
                            "{from: Wait, to: Idle, when: timeout}", "unknown key 'when'"),
    "unknown trigger string": (LINK, "on: timeout}", "on: later}", "unknown trigger 'later'"),
    "two trigger kinds": (LINK, "on: {input: go}", "on: {input: go, timeout: true}",
                          "exactly one of receive, input, timeout, internal"),
    "via on an input": (LINK, "on: {input: go}", "on: {input: go, via: acoustic}",
                        "'via' only applies to a receive trigger"),
    "receive from everyone": (LINK, "{receive: ack, via: acoustic}",
                              "{receive: ack, from: everyone, via: acoustic}",
                              "expected peer, any or a vehicle id"),
    "receive from -1": (LINK, "{receive: ack, via: acoustic}",
                        "{receive: ack, from: -1, via: acoustic}", "a vehicle id is >= 0"),
    "guard int": (LINK, "guard: n < 2", "guard: 2", "a guard must be bool"),
    "send to everyone": (LINK, "to: peer, via", "to: everyone, via",
                         "expected peer, all, sender or a vehicle id"),
    "send key typo": (LINK, "to: peer, via", "dest: peer, via", "unknown key 'dest'"),
    "unknown action": (LINK, "{acquire: modem}", "{lock: modem}", "unknown action 'lock'"),
    "empty action": (LINK, "{acquire: modem}", "{}", "expected an action"),
    "acquire with a key more": (LINK, "{acquire: modem}", "{acquire: modem, via: acoustic}",
                                "unknown key 'via'"),
    "set to null": (LINK, "{set: {n: n + 1}}", "{set: {n: null}}", "expected an expression"),
    "actions not a list": (LINK, "do: [{set: {n: n + 1}}]", "do: {set: {n: n + 1}}",
                           "expected a list of actions"),
    "peer per vehicle": (VEHICLE, "from: any", "from: peer",
                         "'peer' is only defined in a template with 'per: link'"),
    "send per vehicle without to": (VEHICLE, "{send: req, to: all}", "{send: req}",
                                    "missing key 'to'"),
    "sender without receive": (VEHICLE, "to: all", "to: sender",
                               "'sender' needs a transition triggered by receive"),
    "time without tick": (LINK, "signals:", "time: {}\nsignals:", "missing key 'tick'"),
    "tick zero": (LINK, "signals:", "time: {tick: 0}\nsignals:", "expected a positive number"),
    "time key typo": (LINK, "signals:", "time: {tick: 1, unit: s}\nsignals:",
                      "unknown key 'unit'"),
    "input without name": (LINK, "inputs: [go]", "inputs: [{delay: [1, 2]}]",
                           "missing key 'name'"),
    "input key typo": (LINK, "inputs: [go]", "inputs: [{name: go, delays: [1, 2]}]",
                       "unknown key 'delays'"),
    "delay of one number": (LINK, "inputs: [go]", "inputs: [{name: go, delay: [1]}]",
                            "expected [MIN, MAX] in seconds"),
    "negative delay": (LINK, "inputs: [go]", "inputs: [{name: go, delay: [-1, 2]}]",
                       "expected 0 <= MIN <= MAX"),
}


@pytest.mark.parametrize("case", sorted(INVALID))
def test_malformed_files_are_rejected_by_both_the_schema_and_the_parser(case):
    base, old, new, fragment = INVALID[case]
    assert old in base, "the test case does not apply to its base text"
    text = base.replace(old, new, 1)
    assert schema_errors(text), f"the schema accepts: {case}"
    with pytest.raises(SpecError) as info:
        parse_protocol_text(text)
    assert fragment in str(info.value)


def test_timed_inputs_are_accepted_by_both():
    text = LINK.replace("signals:", "time: {tick: 0.5}\nsignals:").replace(
        "inputs: [go]", "inputs: [{name: go, delay: [0.5, 2]}, {name: stop}]")
    assert schema_errors(text) == []
    protocol, _ = parse_protocol_text(text)
    assert protocol.time is not None and protocol.time.tick == 0.5
    assert protocol.inputs == ("go", "stop")
    assert [(d.name, d.lo, d.hi) for d in protocol.delays] == [("go", 0.5, 2.0)]


def test_the_bases_of_the_invalid_cases_are_valid():
    for base in (LINK, VEHICLE):
        parse_protocol_text(base)
        assert schema_errors(base) == []


def test_empty_templates_are_rejected_by_both():
    text = VEHICLE.split("templates:")[0] + "templates: {}\n"
    assert schema_errors(text)
    with pytest.raises(SpecError, match="no templates declared"):
        parse_protocol_text(text)
