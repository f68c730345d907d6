"""Invalid input: every class of error is reported with its file:line:column and exit code 2.

Each test writes a protocol (a valid base with one defect) to tmp_path and runs the CLI through
`fsmspec.cli.main`. Expected locations are computed from the text itself (the line and column
of the offending token), so a test fails when a message points elsewhere.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from fsmspec import SpecError, parse_protocol_text
from fsmspec.cli.main import main
from textio.errors import Collector
from textio.yamlload import load_yaml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "protocols"

BASE = """\
protocol: demo
signals: [request, answer]
inputs: [threshold]
resources: [modem]
channels:
  radio: {kind: fifo, capacity: 1}
  optical: {kind: rendezvous}
templates:
  node:
    per: link
    variables:
      count: {type: int, min: 0, max: 2}
      ok: {type: bool}
      mode: {type: enum, values: [low, high]}
    states:
      Idle: {initial: true, end: true}
      Wait: {timeout: 5}
    transitions:
      - {from: Idle, to: Wait, on: {input: threshold}, do: [{send: request, to: peer, via: radio}]}
      - {from: Wait, to: Idle, on: timeout, do: [{acquire: modem}, {release: modem}]}
      - {from: Idle, to: Idle, on: {receive: request, via: radio}, guard: "count < 2",
         do: [{set: {count: "count + 1"}}, {send: answer, to: sender, via: radio}]}
      - {from: Wait, to: Wait, on: {receive: answer, via: radio}}
"""


def at(text: str, needle: str, occurrence: int = 1) -> str:
    """'line:column' (1-based) of the start of the n-th occurrence of `needle` in `text`."""
    pos = -1
    for _ in range(occurrence):
        pos = text.index(needle, pos + 1)
    line = text.count("\n", 0, pos) + 1
    column = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return f"{line}:{column}"


def edit(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def run(capsys, tmp_path: Path, text: str, *args: str, command: str = "validate"):
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8")
    code = main([command, str(path), *args])
    out, err = capsys.readouterr()
    return code, out, err, str(path)


def errors(err: str) -> list[str]:
    return [line for line in err.splitlines() if ": error: " in line]


def assert_one_error(capsys, tmp_path, text, needle, message, *, occurrence=1, hint=None):
    code, out, err, path = run(capsys, tmp_path, text)
    assert code == 2, err
    assert out == ""
    errs = errors(err)
    expected = f"{path}:{at(text, needle, occurrence)}: error: "
    assert len(errs) == 1, err
    assert errs[0].startswith(expected), (errs[0], expected)
    assert re.search(message, errs[0]), errs[0]
    if hint is not None:
        assert hint in errs[0]
    assert err.rstrip().endswith("1 error")
    return errs[0]


def test_base_protocol_is_valid(capsys, tmp_path):
    code, out, err, path = run(capsys, tmp_path, BASE)
    assert code == 0, err
    assert "valid protocol 'demo'" in out
    assert err == ""


# ---- YAML level ---------------------------------------------------------------------------


def test_yaml_syntax_error(capsys, tmp_path):
    text = edit("protocol: demo", "protocol: demo: x")
    # the second ':' is where PyYAML gives up
    assert_one_error(capsys, tmp_path, text, ": x", "YAML syntax error: mapping values are "
                     "not allowed here")


def test_yaml_unclosed_flow_mapping(capsys, tmp_path):
    text = edit("  optical: {kind: rendezvous}\n", "  optical: {kind: rendezvous\n")
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    (e,) = errors(err)
    assert re.match(re.escape(path) + r":\d+:\d+: error: YAML syntax error", e)
    line = int(e.split(":")[1])
    assert line >= 7  # at or after the line where the mapping opened


def test_duplicate_key(capsys, tmp_path):
    text = edit("inputs: [threshold]\n", "inputs: [threshold]\ninputs: [threshold]\n")
    e = assert_one_error(capsys, tmp_path, text, "inputs:", "duplicate key 'inputs'",
                         occurrence=2)
    assert "first defined at line 3" in e


def test_duplicate_state_key(capsys, tmp_path):
    text = edit("      Wait: {timeout: 5}\n", "      Wait: {timeout: 5}\n      Wait: {}\n")
    assert_one_error(capsys, tmp_path, text, "Wait: {}", "duplicate key 'Wait'",
                     hint="first defined at line 17")


def test_empty_file(capsys, tmp_path):
    code, _, err, path = run(capsys, tmp_path, "")
    assert code == 2
    assert errors(err) == [f"{path}:1:1: error: the file is empty; expected a mapping"]


@pytest.mark.parametrize("command", ["validate", "check"])
def test_missing_file(capsys, tmp_path, command):
    missing = tmp_path / "nope.yaml"
    code = main([command, str(missing)] + (["-n", "2"] if command == "check" else []))
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert errors(err) == [f"{missing}:1:1: error: cannot read a protocol file: No such file or "
                           "directory"]


def test_on_key_stays_the_string_on():
    # YAML 1.1 reads on/off/yes/no as booleans; the loader must keep `on:` a key named "on".
    out = Collector("t.yaml")
    root = load_yaml("{on: {input: go}, off: yes, flag: true, other: False}\n", "t.yaml", out)
    assert root is not None and not out.items
    assert root.plain() == {"on": {"input": "go"}, "off": "yes", "flag": True, "other": False}
    protocol, _ = parse_protocol_text(BASE)
    triggers = [t.trigger.kind for t in protocol.templates[0].transitions]
    assert triggers == ["input", "timeout", "receive", "receive"]
    assert protocol.templates[0].transitions[0].trigger.name == "threshold"


def test_yes_is_not_a_boolean_flag(capsys, tmp_path):
    text = edit("Idle: {initial: true, end: true}", "Idle: {initial: true, end: yes}")
    assert_one_error(capsys, tmp_path, text, "yes}", r"expected true or false, got 'yes'")


# ---- schema -------------------------------------------------------------------------------


def test_unknown_top_level_key_with_did_you_mean(capsys, tmp_path):
    text = edit("resources: [modem]", "resource: [modem]")
    # the resource is then undeclared too: both are reported
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    errs = errors(err)
    assert errs[0] == (f"{path}:{at(text, 'resource:')}: error: unknown key 'resource' "
                       f"(at resource); did you mean 'resources'?")
    assert any("unknown resource 'modem'" in e for e in errs[1:])


def test_unknown_key_in_a_state_with_did_you_mean(capsys, tmp_path):
    text = edit("Wait: {timeout: 5}", "Wait: {timeout: 5, progres: true}")
    assert_one_error(capsys, tmp_path, text, "progres", "unknown key 'progres'",
                     hint="did you mean 'progress'?")


@pytest.mark.parametrize("old,new,needle,message", [
    ("capacity: 1}", "capacity: one}", "one}", r"capacity must be an integer from 1 to 255, "
                                                r"got 'one'"),
    ("capacity: 1}", "capacity: 256}", "256}", r"capacity must be an integer from 1 to 255, "
                                               r"got 256"),
    ("capacity: 1}", "capacity: 20}", "20}", r"a queue of 20 messages over 2 signals has "
     r"2,097,151 possible contents, more than the 65,536 that can be tabled"),
    ("capacity: 1}", "capacity: true}", "true}", r"capacity must be an integer .* got True"),
    ("per: link", "per: 3", "3", r"expected vehicle or link, got 3"),
    ("{timeout: 5}", "{timeout: soon}", "soon", r"expected a positive duration in seconds, "
                                                 r"got 'soon'"),
    ("{timeout: 5}", "{timeout: -1}", "-1", r"expected a positive duration in seconds, got -1"),
    ("radio: {kind: fifo, capacity: 1}", "radio: {kind: fifo, capacity: 1, lossy: 2}", "2}",
     r"expected true or false, got 2"),
    ("{kind: rendezvous}", "{kind: rendevous}", "rendevous", r"unknown channel kind "
                                                            r"'rendevous'.*did you mean "
                                                            r"'rendezvous'\?"),
    ("count: {type: int, min: 0, max: 2}", "count: {type: integer, min: 0, max: 2}", "integer",
     r"unknown variable type 'integer'.*did you mean 'int'\?"),
    ("count: {type: int, min: 0, max: 2}", "count: {type: int, min: 3, max: 2}", "3,",
     r"expected integers with min <= max"),
    ("count: {type: int, min: 0, max: 2}", "count: {type: int, min: 0, max: 2, init: 5}", "5}",
     r"init must be an integer in \[0, 2\], got 5"),
    ("signals: [request, answer]", "signals: request", "request", r"expected a list of signal "
                                                                  r"names, got str 'request'"),
])
def test_schema_type_errors(capsys, tmp_path, old, new, needle, message):
    text = edit(old, new)
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    errs = errors(err)
    where = f"{path}:{at(text, needle, text[:text.index(new)].count(needle) + 1)}: error: "
    first = [e for e in errs if e.startswith(where)]
    assert first and re.search(message, first[0]), (err, where)


def test_a_missing_capacity_of_a_fifo_is_located_at_the_channel(capsys, tmp_path):
    text = edit("radio: {kind: fifo, capacity: 1}", "radio: {kind: fifo}")
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    assert errors(err)[0].startswith(f"{path}:{at(text, '{kind: fifo}')}: error: a fifo channel "
                                     "needs a 'capacity'")


# ---- references with did-you-mean hints ---------------------------------------------------


@pytest.mark.parametrize("old,new,needle,message,hint", [
    ("from: Wait, to: Idle, on: timeout", "from: Wiat, to: Idle, on: timeout", "Wiat",
     "unknown state 'Wiat'", "did you mean 'Wait'?"),
    ("{send: request, to: peer, via: radio}", "{send: reqest, to: peer, via: radio}", "reqest",
     "unknown signal 'reqest'", "did you mean 'request'?"),
    ("{receive: answer, via: radio}", "{receive: answer, via: radoi}", "radoi",
     "unknown channel 'radoi'", "did you mean 'radio'?"),
    ("{input: threshold}", "{input: treshold}", "treshold", "unknown input 'treshold'",
     "did you mean 'threshold'?"),
    ("{acquire: modem}", "{acquire: modme}", "modme", "unknown resource 'modme'",
     "did you mean 'modem'?"),
    ("{set: {count: ", "{set: {cuont: ", "cuont", "unknown variable 'cuont'",
     "did you mean 'count'?"),
    ("{acquire: modem}", "{acquir: modem}", "acquir", "unknown action 'acquir'",
     "did you mean 'acquire'?"),
    ("to: peer, via: radio}]}", "to: pear, via: radio}]}", "pear", "expected peer, all, sender "
     "or a vehicle id, got 'pear'", "did you mean 'peer'?"),
])
def test_unknown_names_with_hints(capsys, tmp_path, old, new, needle, message, hint):
    assert_one_error(capsys, tmp_path, edit(old, new), needle, re.escape(message), hint=hint)


# ---- expressions --------------------------------------------------------------------------


@pytest.mark.parametrize("guard,token,message", [
    ("count < ok", "ok", r"cannot compare int with bool"),
    ("count < cuont", "cuont", r"unknown name 'cuont'.*did you mean 'count'\?"),
    ("mode == 'mid'", "'mid'", r"cannot compare enum\{low, high\} with enum\{mid\}"),
    ("mode < 1", "1", r"cannot compare enum\{low, high\} with int"),
    ("count ** 2 > 1", "count **", r"operator in 'count \*\* 2' is not allowed"),
    ("abs(count) > 1", "abs", r"'abs\(count\)' is not allowed in an expression"),
    ("count.real > 1", "count.real", r"'count.real' is not allowed"),
    ("count + 1", '"count + 1"', r"a guard must be bool, got int"),
    ("count <", "count <", r"syntax error"),
])
def test_guard_errors_point_into_the_expression(capsys, tmp_path, guard, token, message):
    text = edit('guard: "count < 2"', f'guard: "{guard}"')
    start = text.index(f'"{guard}"')
    needle_at = text.index(token, start)
    assert_one_error(capsys, tmp_path, text, text[needle_at:needle_at + len(token)], message,
                     occurrence=text[:needle_at].count(text[needle_at:needle_at + len(token)])
                     + 1)


def test_guard_syntax_error_location_is_inside_the_guard(capsys, tmp_path):
    text = edit('guard: "count < 2"', 'guard: "count < < 2"')
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    (e,) = errors(err)
    line, col = (int(x) for x in at(text, '"count < < 2"').split(":"))
    m = re.match(re.escape(path) + r":(\d+):(\d+): error: in expression", e)
    assert m and int(m[1]) == line and col < int(m[2]) <= col + len('"count < < 2"')


@pytest.mark.parametrize("var,expr,message", [
    ("count", "ok", r"cannot assign bool to 'count' of type int"),
    ("ok", "count + 1", r"cannot assign int to 'ok' of type bool"),
    ("mode", "'mid'", r"cannot assign enum\{mid\} to 'mode' of type enum\{low, high\}"),
])
def test_assignment_type_errors(capsys, tmp_path, var, expr, message):
    text = edit('{set: {count: "count + 1"}}', f'{{set: {{{var}: "{expr}"}}}}')
    assert_one_error(capsys, tmp_path, text, f'"{expr}"', message)


def test_builtin_names_are_read_only(capsys, tmp_path):
    text = edit('{set: {count: "count + 1"}}', '{set: {self: "1"}}')
    assert_one_error(capsys, tmp_path, text, "self:", "unknown variable 'self'",
                     hint="builtin names are read-only")


# ---- states, triggers and rendezvous rules -------------------------------------------------


def test_two_initial_states(capsys, tmp_path):
    text = edit("Wait: {timeout: 5}", "Wait: {timeout: 5, initial: true}")
    assert_one_error(capsys, tmp_path, text, "Idle: {", "expected exactly one initial state, "
                     "found Idle, Wait", hint="mark one state with 'initial: true'")


def test_no_initial_state(capsys, tmp_path):
    text = edit("Idle: {initial: true, end: true}", "Idle: {end: true}")
    assert_one_error(capsys, tmp_path, text, "Idle: {", "expected exactly one initial state, "
                     "found none")


def test_timeout_transition_from_a_state_without_timeout(capsys, tmp_path):
    text = edit("{from: Wait, to: Idle, on: timeout", "{from: Idle, to: Idle, on: timeout")
    assert_one_error(capsys, tmp_path, text, "timeout, do", "a timeout transition leaves state "
                     "'Idle', which has no timeout", hint="add 'timeout: SECONDS' to Idle")


def test_sender_needs_a_receive_trigger(capsys, tmp_path):
    text = edit("{send: request, to: peer, via: radio}", "{send: request, to: sender, via: radio}")
    assert_one_error(capsys, tmp_path, text, "sender, via", "'sender' needs a transition "
                     "triggered by receive")


def test_peer_outside_a_per_link_template(capsys, tmp_path):
    text = edit("per: link", "per: vehicle")
    assert_one_error(capsys, tmp_path, text, "peer, via", "'peer' is only defined in a template "
                     "with 'per: link'")


@pytest.mark.parametrize("old,new,needle,message", [
    ("{send: request, to: peer, via: radio}", "{send: request, to: all, via: optical}",
     "{send: request", "'to: all' needs a fifo channel; 'optical' is rendezvous"),
    ("do: [{send: request, to: peer, via: radio}]",
     "do: [{send: request, to: peer, via: optical}, {send: answer, to: peer, via: optical}]",
     "{send: answer", "at most once (one joint step)"),
    ("on: {receive: answer, via: radio}}",
     "on: {receive: answer, via: optical}, do: [{send: request, to: sender, via: optical}]}",
     "{send: request, to: sender", "a transition triggered by a rendezvous receive cannot "
     "itself send over a rendezvous channel"),
    ("optical: {kind: rendezvous}", "optical: {kind: rendezvous, capacity: 1}", "1}",
     "a rendezvous channel has no capacity"),
    ("optical: {kind: rendezvous}", "optical: {kind: rendezvous, lossy: true}", "true}",
     "a rendezvous channel cannot be lossy"),
])
def test_rendezvous_misuse(capsys, tmp_path, old, new, needle, message):
    text = edit(old, new)
    assert_one_error(capsys, tmp_path, text, needle, re.escape(message),
                     occurrence=text[:text.index(new)].count(needle) + 1)


def test_several_errors_in_one_file_are_all_reported_in_order(capsys, tmp_path):
    text = edit("per: link", "per: lnk")
    text = edit("{input: threshold}", "{input: treshold}", text)
    text = edit('guard: "count < 2"', 'guard: "count < ok"', text)
    text = edit("{acquire: modem}", "{acquire: modme}", text)
    text = edit("capacity: 1}", "capacity: 0}", text)
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    errs = errors(err)
    wanted = [(at(text, "0}"), "capacity must be"),
              (at(text, "lnk"), "expected vehicle or link"),
              (at(text, "treshold"), "unknown input"),
              (at(text, "modme"), "unknown resource"),
              (at(text, 'ok"'), "cannot compare int with bool")]
    for where, message in wanted:
        assert any(e.startswith(f"{path}:{where}: error: ") and message in e for e in errs), \
            (where, message, err)
    positions = [tuple(int(x) for x in e[len(path) + 1:].split(":")[:2]) for e in errs]
    assert positions == sorted(positions)
    assert err.rstrip().endswith(f"{len(errs)} errors")
    assert len(errs) >= len(wanted)


def test_check_reports_file_errors_with_exit_code_2(capsys, tmp_path):
    text = edit("{input: threshold}", "{input: treshold}")
    code, out, err, path = run(capsys, tmp_path, text, "-n", "2", command="check")
    assert code == 2
    assert out == ""
    assert errors(err)[0].startswith(f"{path}:{at(text, 'treshold')}: error: unknown input")


# ---- topology and command line ------------------------------------------------------------


def test_named_vehicle_that_is_not_a_neighbour(capsys, tmp_path):
    # 'to: 2' is fine on vehicle 1 of a line 0-1-2 but vehicle 0 is not linked to 2.
    text = edit("{send: request, to: peer, via: radio}", "{send: request, to: 2, via: radio}")
    protocol, _ = parse_protocol_text(text)  # valid on its own: depends on the topology
    assert protocol.templates[0].transitions[0].actions[0].to == 2
    code, out, err, path = run(capsys, tmp_path, text, "-n", "3", "-t", "line", command="check")
    assert code == 2
    assert out == ""
    errs = errors(err)
    where = f"{path}:{at(text, '{send: request, to: 2')}: error: "
    assert errs and all(e.startswith(where) for e in errs), err
    assert "on vehicle 0, 'send to 2' names a vehicle that is not a neighbour (neighbours: [1])" \
        in errs[0]


# ---- warnings -----------------------------------------------------------------------------


def test_warnings_are_printed_but_validate_succeeds(capsys, tmp_path):
    text = edit("      Wait: {timeout: 5}\n",
                "      Wait: {timeout: 5}\n      Lost: {}\n      Slow: {timeout: 3}\n")
    text = edit("{from: Wait, to: Wait, on: {receive: answer, via: radio}}",
                "{from: Wait, to: Slow, on: {receive: answer, via: radio}}", text)
    code, out, err, path = run(capsys, tmp_path, text)
    assert code == 0, err
    assert "valid protocol 'demo'" in out
    assert errors(err) == []
    warnings = [line for line in err.splitlines() if ": warning: " in line]
    assert f"{path}:{at(text, 'Lost:')}: warning: state 'Lost' is unreachable in template " \
           "'node' (at templates.node.states.Lost)" in warnings
    assert f"{path}:{at(text, 'Slow:')}: warning: state 'Slow' has a timeout but no timeout " \
           "transition (at templates.node.states.Slow)" in warnings
    assert len(warnings) == 2


def test_warning_for_a_signal_sent_but_never_received(capsys, tmp_path):
    text = edit("      - {from: Wait, to: Wait, on: {receive: answer, via: radio}}\n", "")
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 0
    assert f"{path}:{at(text, 'answer]')}: warning: signal 'answer' is sent but never received " \
           "(at signals)" in err  # located at its declaration (it had no location)


def test_a_name_declared_twice_across_kinds_is_located_at_the_second(capsys, tmp_path):
    """Regression: 'declared both as a signal and as a resource' had no location."""
    text = edit("resources: [modem]", "resources: [modem, answer]")
    code, _, err, path = run(capsys, tmp_path, text)
    assert code == 2
    assert f"{path}:{at(text, 'answer]', 2)}: error: 'answer' is declared both as a signal and " \
           "as a resource (at resources)" in err, err


def test_parse_protocol_text_raises_spec_error_with_all_diagnostics():
    text = edit("{input: threshold}", "{input: treshold}")
    text = edit("{acquire: modem}", "{acquire: modme}", text)
    with pytest.raises(SpecError) as info:
        parse_protocol_text(text, "mem.yaml")
    assert [str(d.location) for d in info.value.errors] == [
        f"mem.yaml:{at(text, 'treshold')}", f"mem.yaml:{at(text, 'modme')}"]


@pytest.mark.parametrize("lo, hi", [(0, 10**9), (-(10**23), 10**23)])
def test_a_wide_int_range_is_refused_by_its_size(capsys, tmp_path, lo, hi):
    """Regression: the range was listed before its size was checked (10^9 values filled the
    machine's memory; 10^23 gave an OverflowError traceback)."""
    text = edit("count: {type: int, min: 0, max: 2}", f"count: {{type: int, min: {lo}, max: {hi}}}")
    code, _, err, _ = run(capsys, tmp_path, text)
    assert code == 2
    assert "local states (control states × variable values), more than 200000" in err, err


@pytest.mark.parametrize("line, message", [
    ("protocol: !custom demo", "1:11: error: YAML tags are not supported: !custom"),
    ("protocol: !!int demo", "1:11: error: cannot read 'demo' as !!int"),
    ("protocol: !!python/object:os.system demo",
     "1:11: error: YAML tags are not supported: !!python/object:os.system"),
])
def test_yaml_tags_are_located_errors(capsys, tmp_path, line, message):
    """Regression: a tag gave a ConstructorError or ValueError traceback (exit 1)."""
    code, _, err, path = run(capsys, tmp_path, line + "\n" + BASE.split("\n", 1)[1])
    assert code == 2 and "Traceback" not in err
    assert errors(err) and errors(err)[0].startswith(f"{path}:{message}"), err
    assert len(errors(err)) == 1, err  # the tag only, not a cascade about the value


def test_yaml_1_2_floats_without_a_dot_are_numbers(capsys, tmp_path):
    """Regression: PyYAML (YAML 1.1) read 1e1 as the string '1e1'."""
    code, _, err, _ = run(capsys, tmp_path, edit("Wait: {timeout: 5}", "Wait: {timeout: 5e0}"))
    assert code == 0, err
    protocol, _ = parse_protocol_text(edit("Wait: {timeout: 5}", "Wait: {timeout: 2.5E+1}"))
    assert protocol.templates[0].state("Wait").timeout == 25.0


@pytest.mark.parametrize("old, new, message", [
    ("Wait: {timeout: 5}", "Wait: {timeout: .nan}", "expected a positive duration in seconds, "
                                                     "got nan"),
    ("Wait: {timeout: 5}", "Wait: {timeout: .inf}", "expected a positive duration in seconds, "
                                                     "got inf"),
    ("inputs: [threshold]", "time: {tick: .nan}\ninputs: [threshold]",
     "expected a positive number of seconds, got nan"),
    ("inputs: [threshold]", "time: {tick: 1}\ninputs: [threshold, {name: a, delay: [.nan, 2]}]",
     "expected [MIN, MAX] in seconds, got [nan, 2]"),
])
def test_nan_and_infinite_durations_are_refused(capsys, tmp_path, old, new, message):
    """Regression: .nan and .inf timeouts and ticks were valid (a timer that never fires), and
    a NaN delay gave a ValueError traceback."""
    code, _, err, _ = run(capsys, tmp_path, edit(old, new))
    assert code == 2 and message in err, err


def test_nesting_past_the_limits_is_a_located_error(capsys, tmp_path):
    """Regression: 300 nested lists, or a guard of 2000 'not's or 5000 terms, gave a
    RecursionError traceback."""
    code, _, err, path = run(capsys, tmp_path, "signals: " + "[" * 300 + "]" * 300 + "\n")
    assert code == 2 and "YAML nested more than 100 levels deep" in err, err
    for guard in ("not " * 2000 + "true", "+".join(["1"] * 5000) + " > 0"):
        text = edit('guard: "count < 2"', f"guard: '{guard}'")
        code, _, err, path = run(capsys, tmp_path, text)
        assert code == 2 and "Traceback" not in err
        assert "the expression is nested more than 200 levels deep" in err, err[:300]
        assert len(max(err.splitlines(), key=len)) < 400  # the text is not echoed whole
    # a flat sum of 150 terms is 150 levels of subexpressions, not 300 nodes: accepted
    text = edit('guard: "count < 2"', "guard: '" + "+".join(["count"] * 150) + " < 2'")
    code, _, err, _ = run(capsys, tmp_path, text, "-n", "2", command="check")
    assert code == 0, err


@pytest.mark.parametrize("old, new, message", [
    ("protocol: demo", "protocol: [1, 2]", "expected a protocol name (letters, digits, _), got "
                                           "a list"),
    ("- {from: Wait, to: Wait, on: {receive: answer, via: radio}}",
     "- {from: Wait, to: [Idle, Wait], on: {receive: answer, via: radio}}",
     "expected a state name, got a list"),
    ("- {from: Wait, to: Wait, on: {receive: answer, via: radio}}",
     "- {from: [[Wait]], to: Wait, on: [timeout]}", "expected a state name, got a list"),
    ("signals: [request, answer]", "signals: [request, answer, [x]]",
     "expected a signal name (letters, digits, _), got a list"),
])
def test_messages_quote_values_not_parser_nodes(capsys, tmp_path, old, new, message):
    """Regression: lists in unexpected places were shown as Node(value=..., loc=...) reprs."""
    code, _, err, _ = run(capsys, tmp_path, edit(old, new))
    assert code == 2 and message in err and "Node(" not in err, err


def test_yaml_syntax_errors_read_in_order_and_point_at_their_context(capsys, tmp_path):
    """Regression: PyYAML's problem and context were joined backwards ('but found another
    document expected a single document'), and an unclosed bracket did not say where it
    was opened."""
    code, _, err, path = run(capsys, tmp_path, "signals: [a]\n---\nsignals: [b]\n")
    assert code == 2 and "expected a single document in the stream, but found another " \
                         "document" in err, err
    code, _, err, path = run(capsys, tmp_path, "protocol: x\nsignals: [a\n")
    assert code == 2 and "while parsing a flow sequence, expected ',' or ']'" in err
    assert "the context is at line 2, column 10" in err, err
