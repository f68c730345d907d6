"""Hostile input: files built to crash, hang or fool the parser and the invariant compiler.

Each must give located errors (`file:line:col: error: ...`, exit 2) quickly, never a traceback
(exit 1 means "violated"), a hang or a false verdict.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsmspec.cli.main import main
from tests.fsmspec.test_errors import errors, run  # one runner for the error tests

SMALL = """\
protocol: p
signals: [a]
templates:
  m:
    variables:
      k: {type: int, min: 1, max: 3}
    states:
      A: {initial: true, end: true}
    transitions:
      - {from: A, to: A, on: {internal: true}, guard: "k < 3", do: [{set: {k: k + 1}}]}
"""


def assert_error(capsys, tmp_path, text, where: str, message: str, *args: str,
                 command: str = "validate") -> str:
    """Exit 2 and an error at `where` (line:col) matching `message`; returns that line."""
    code, _, err, path = run(capsys, tmp_path, text, *args, command=command)
    assert code == 2, err
    assert "Traceback" not in err
    found = [e for e in errors(err) if re.match(rf"{re.escape(path)}:{where}: error: ", e)]
    assert found, err
    assert re.search(message, found[0]), found[0]
    return found[0]


# ---- 1. alias bombs -------------------------------------------------------------------------
def test_a_billion_laughs_is_refused(capsys, tmp_path):
    lines = ["protocol: p", "description: &a0 [" + ", ".join(["lol"] * 9) + "]"]
    lines += [f"x{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    line = assert_error(capsys, tmp_path, "\n".join(lines) + "\n", r"\d+:\d+",
                        "aliases repeat more than")
    assert re.search(r":[4-9]:\d+: error", line)  # at the alias that passes the cap


def test_a_few_aliases_still_load(capsys, tmp_path):
    text = SMALL.replace("signals: [a]", "signals: &s [a]\nresources: []") \
        .replace("description", "description")
    code, _, err, _ = run(capsys, tmp_path, text)
    assert code == 0, err


# ---- 2. explicit core tags --------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "where", "message"), [
    ("protocol: p", "protocol: p\ndescription: !!bool x", "2:14", r"cannot read 'x' as !!bool"),
    ("protocol: p", "protocol: p\ndescription: !!bool", "2:14", r"as !!bool"),
    ("protocol: p", 'protocol: p\ndescription: !!int ""', "2:14", r"as !!int"),
    ("protocol: p", "protocol: p\ndescription: !!int _", "2:14", r"as !!int"),
    ("protocol: p", "protocol: p\ndescription: !!float", "2:14", r"as !!float"),
    ("protocol: p", "protocol: p\ntime: !!map x", "2:7", r"cannot read a plain value as !!map"),
    ("A: {initial: true, end: true}", "A: !!map garbage", "8:10", r"as !!map"),
    ("protocol: p", "protocol: p\nchannels: {c: {kind: fifo, capacity: !!timestamp 2}}",
     "2:38", r"YAML tags are not supported: !!timestamp"),
    ("protocol: p", "protocol: p\ndescription: !!int [1]", "2:14", r"a list as !!int"),
])
def test_explicit_tags_are_located_errors(capsys, tmp_path, old, new, where, message):
    assert_error(capsys, tmp_path, SMALL.replace(old, new), where, message)


def test_explicit_tags_in_a_topology_file(capsys, tmp_path):
    topo = tmp_path / "t.yaml"
    topo.write_text('edges: [[0, 1], [1, !!int ""]]\n', encoding="utf-8")
    code, _, err, _ = run(capsys, tmp_path, SMALL, "--topology", str(topo), command="check")
    assert code == 2, err
    assert f"{topo}:1:21: error: cannot read '' as !!int" in err


# ---- 3. durations of too many ticks -----------------------------------------------------------
@pytest.mark.parametrize(("tick", "delay", "timeout"), [("0.5", "1e308", "1e300"),
                                                        ("1e-300", "1", "1e300")])
@pytest.mark.parametrize("command", ["validate", "check"])
def test_durations_of_too_many_ticks(capsys, tmp_path, tick, delay, timeout, command):
    text = SMALL.replace("signals: [a]", f"signals: [a]\ntime: {{tick: {tick}}}\n"
                         f"inputs: [{{name: go, delay: [0, {delay}]}}]") \
        .replace("A: {initial: true, end: true}",
                 f"A: {{initial: true, end: true, timeout: {timeout}}}")
    args = ("--vehicles", "1", "--time", "discrete") if command == "check" else ()
    line = assert_error(capsys, tmp_path, text, r"10:\d+", "more than 2,147,483,648 ticks",
                        *args, command=command)
    assert "timeout" in line


# ---- 4. division by zero in vehicle arguments -------------------------------------------------
@pytest.mark.parametrize("expr", ["m(N // 0) == A", "m(N % 0) == A"])
@pytest.mark.parametrize("command", ["check", "export"])
def test_division_by_zero_in_a_vehicle_argument(capsys, tmp_path, expr, command):
    text = SMALL + f'invariants:\n  inv1: "{expr}"\n'
    args = ["--vehicles", "2"]
    if command == "export":
        args += ["--promela", str(tmp_path / "out.pml")]
    code, _, err, path = run(capsys, tmp_path, text, *args, command=command)
    assert code == 2, err
    assert "Traceback" not in err
    assert f"{path}:12:10: error: on this topology: division by zero in" in err, err


def test_no_doubled_topology_prefix(capsys, tmp_path):
    text = SMALL + 'invariants:\n  inv1: "m(2) == A"\n'
    code, _, err, path = run(capsys, tmp_path, text, "--vehicles", "2", command="check")
    assert code == 2
    assert f"{path}:12:10: error: on this topology: there is no machine m(2) (at" in err, err


# ---- 5. exact integers in invariants ----------------------------------------------------------
def _verdict(capsys, tmp_path, expr: str) -> int:
    text = SMALL + f'invariants:\n  inv1: "all({expr} for i in vehicles)"\n'
    code, _, err, _ = run(capsys, tmp_path, text, "--vehicles", "1", "-p", "invariants",
                          command="check")
    assert code in (0, 1), err
    return code


def _python(expr: str) -> int:
    holds = all(eval(expr.replace("m(i).k", f"({k})")) for k in (1, 2, 3))  # noqa: S307
    return 0 if holds else 1


@pytest.mark.parametrize("expr", [
    "m(i).k * 4611686018427387904 * 2 > 0",
    "m(i).k * 4611686018427387904 * 2 < 0",
    "m(i).k + 100000000000000000000 > 0",
    "m(i).k - 9223372036854775807 - 9223372036854775807 < -18446744073709551612",
    "-(m(i).k * 9223372036854775807) < 0",
    "(m(i).k * 10 ** 0 + 9223372036854775807) // 2 > 4611686018427387903".replace(
        " ** 0", ""),
    "(m(i).k * 18446744073709551616) % 7 == m(i).k * 2 % 7",
    "(99999999999999999999 if m(i).k > 1 else 1) > 2",
])
def test_invariant_integers_are_exact(capsys, tmp_path, expr):
    assert _verdict(capsys, tmp_path, expr) == _python(expr)


_CONST = st.sampled_from([1, 2, 3, 7, 4611686018427387904, 9223372036854775807,
                          100000000000000000000])


@st.composite
def _term(draw, depth: int = 0) -> str:
    if depth > 2 or draw(st.booleans()):
        return draw(st.sampled_from(["m(i).k", str(draw(_CONST))]))
    op = draw(st.sampled_from(["+", "-", "*", "//", "%"]))
    right = draw(_term(depth + 1))
    if op in ("//", "%"):
        right = f"({right} * 0 + {draw(_CONST)})"  # never zero
    return f"({draw(_term(depth + 1))} {op} {right})"


@settings(max_examples=25, deadline=None)
@given(left=_term(), op=st.sampled_from(["<", "<=", "==", "!=", ">"]), right=_term())
def test_invariant_arithmetic_matches_python(tmp_path_factory, left, op, right):
    tmp = tmp_path_factory.mktemp("inv")
    expr = f"{left} {op} {right}"
    text = SMALL + f'invariants:\n  inv1: "all({expr} for i in vehicles)"\n'
    (tmp / "p.yaml").write_text(text, encoding="utf-8")
    code = main(["check", str(tmp / "p.yaml"), "--vehicles", "1", "-p", "invariants"])
    assert code == _python(expr), expr


# ---- 6. quantifier bindings -------------------------------------------------------------------
def test_too_many_quantifier_bindings_are_refused_before_enumerating(capsys, tmp_path):
    fors = " ".join(f"for {n} in vehicles" for n in "ijabcde")
    text = SMALL + (f'invariants:\n  inv1: "all(m(i).k > 0 or i == j or j == a or a == b '
                    f'or b == c {fors})"\n')
    code, _, err, path = run(capsys, tmp_path, text, "--vehicles", "8", command="check")
    assert code == 2, err
    assert f"{path}:12:10: error: on this topology: the quantifier over i, j, a, b, c, d, e " \
        "has up to 2,097,152 bindings" in err, err


def test_nested_quantifiers_count_together(capsys, tmp_path, monkeypatch):
    from fsmspec.lang import invariants

    monkeypatch.setattr(invariants, "MAX_BINDINGS", 5_000)
    inner = " ".join(f"for {n} in vehicles" for n in "abc")
    text = SMALL + (f'invariants:\n  inv1: "all(sum(m(a).k {inner}) > 0 for i in vehicles '
                    'for j in vehicles)"\n')
    code, _, err, _ = run(capsys, tmp_path, text, "--vehicles", "8", command="check")
    assert code == 2, err
    assert "quantifiers have more than 5,000 bindings in all (N = 8)" in err, err
    code, _, err, _ = run(capsys, tmp_path, text, "--vehicles", "4", command="check")
    assert code == 0, err


# ---- 8. large files (their time: benchmarks/bench_parse.py) ----------------------------------
def test_many_signals_load(capsys, tmp_path):
    names = ", ".join(f"s{i}" for i in range(40_000))
    code, _, err, _ = run(capsys, tmp_path, SMALL.replace("signals: [a]", f"signals: [{names}]"))
    assert code == 0, err


def test_errors_are_capped(capsys, tmp_path):
    text = SMALL.replace("protocol: p\n", "protocol: p\n" + "description: x\n" * 500)
    code, _, err, _ = run(capsys, tmp_path, text)
    assert code == 2
    assert len(errors(err)) == 100, err[-300:]
    assert "error: and 399 more errors (only the first 100 are shown)" in err
    assert err.rstrip().endswith("\n499 errors"), err[-200:]  # the summary counts them all


def test_did_you_mean_over_thousands_of_names(capsys, tmp_path):
    names = ", ".join(f"signal_name_{i}" for i in range(5000))
    trs = "".join(f"      - {{from: A, to: A, on: {{receive: sgnal_name_{i}x}}}}\n"
                  for i in range(200))
    text = SMALL.replace("signals: [a]", f"signals: [{names}]").split("    transitions:")[0]
    code, _, err, _ = run(capsys, tmp_path, text + "    transitions:\n" + trs)
    assert code == 2
    assert "unknown signal 'sgnal_name_0x'" in err and "did you mean 'signal_name_" in err


def test_a_long_chain_of_states_loads(capsys, tmp_path):
    n = 5001
    states = "".join(f"      S{i}: {{{'initial: true, ' if i == 0 else ''}end: true}}\n"
                     for i in range(n))
    trs = "".join(f"      - {{from: S{i}, to: S{i + 1}, on: {{internal: true}}}}\n"
                  for i in range(n - 1))
    text = ("protocol: p\nsignals: [a]\ntemplates:\n  m:\n    states:\n" + states
            + "    transitions:\n" + trs)
    code, _, err, _ = run(capsys, tmp_path, text)
    assert code == 0, err


# ---- 9. keys and numbers of YAML 1.2 ----------------------------------------------------------
@pytest.mark.parametrize(("key", "shown"), [("~", "~"), (".inf", ".inf"),
                                            (".NaN", ".NaN"), ("010", "010"), ("0x1F", "0x1F"),
                                            ("1:30", "1:30"), ("true", "true")])
def test_keys_are_names_as_written(capsys, tmp_path, key, shown):
    text = SMALL.replace("      A: {initial: true, end: true}\n",
                         f"      A: {{initial: true, end: true}}\n      {key}: {{}}\n")
    line = assert_error(capsys, tmp_path, text, "9:7", "state name")
    assert f"'{shown}'" in line
    assert "None" not in line and "'nan'" not in line


def test_null_key_is_not_the_name_none(capsys, tmp_path):
    text = SMALL.replace("  m:\n", "  null:\n")
    code, out, err, _ = run(capsys, tmp_path, text)
    assert code == 0, err
    assert "null (vehicle)" in out and "None" not in out


@pytest.mark.parametrize(("text", "value"), [("010", 10), ("0o10", 8), ("0x10", 16),
                                             ("1_0", "1_0"), ("0b11", "0b11"),
                                             ("1:30", "1:30"), ("2024-01-01", "2024-01-01"),
                                             ("-7", -7), ("1e3", 1000.0)])
def test_yaml_1_2_core_numbers(text, value):
    from textio.errors import Collector
    from textio.yamlload import load_yaml

    out = Collector("x")
    node = load_yaml(f"v: {text}\n", "x", out)
    assert not out.items
    got = node.value["v"].value
    assert got == value and type(got) is type(value)


# ---- 10. free text ----------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "where"), [
    ("protocol: p", "protocol: p\ndescription: {a: 1}", "2:14"),
    ("A: {initial: true, end: true}", "A: {initial: true, end: true, description: [x]}", "8:50"),
    ("guard:", "name: {x: 1}, guard:", "10:54"),
])
def test_free_text_must_be_text(capsys, tmp_path, old, new, where):
    line = assert_error(capsys, tmp_path, SMALL.replace(old, new), where, "expected text, got")
    assert "Node(" not in line


# ---- 11. reserved words -----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["lambda", "for", "None", "in", "if", "sum", "implies",
                                  "vehicles", "neighbours"])
@pytest.mark.parametrize("kind", ["variable", "state"])
def test_keywords_and_expression_names_are_reserved(capsys, tmp_path, name, kind):
    if kind == "variable":
        text = SMALL.replace("      k: {type", f"      {name}: {{type: bool}}\n      k: {{type")
        where = "6:7"
    else:
        text = SMALL.replace("      A: {initial: true, end: true}\n",
                             f"      A: {{initial: true, end: true}}\n      {name}: {{}}\n")
        where = "9:7"
    line = assert_error(capsys, tmp_path, text, where, f"reserved {kind} name '{name}'")
    assert "reserved" in line


# ---- 12. messages without internals -----------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "absent"), [
    ("protocol: p", "protocol: p\nchannels: {c: {kind: fifo, capacity: [5]}}", "Node("),
    ("protocol: p", "protocol: p\nchannels: {c: {kind: fifo, capacity: 2024-01-01}}",
     "datetime"),
    ("protocol: p", "protocol: p\nchannels: {c: {kind: fifo, capacity: " + "9" * 5000 + "}}",
     "9" * 200),
    ("protocol: p", "protocol: p\nsignals2: [" + "x" * 200_000 + "]", "x" * 200),
    ("  m:", "  " + "m" * 200_000 + ":", "m" * 200),
    ('"k < 3"', '"k < ' + "9" * 5000 + '"', "set_int_max_str_digits"),
])
def test_messages_do_not_leak_internals(capsys, tmp_path, old, new, absent):
    code, _, err, _ = run(capsys, tmp_path, SMALL.replace(old, new))
    assert code == 2, err
    assert "Traceback" not in err
    assert absent not in err, err[:500]
    assert all(len(e) < 1000 for e in errors(err)), err[:2000]


# ---- 7. columns of errors inside expressions ----------------------------------------------------
BLOCK = SMALL[:SMALL.index("      - {from")] + """\
      - from: A
        to: A
        on: {internal: true}
        guard: GUARD
"""


def _at(text: str, needle: str) -> str:
    """line:column (1-based, in characters) of the last occurrence of `needle` in `text`."""
    index = text.rindex(needle)
    line = text.count("\n", 0, index) + 1
    return f"{line}:{index - (text.rfind(chr(10), 0, index) + 1) + 1}"


@pytest.mark.parametrize("guard", [
    '"k > 0 and\n          zz == 1"',
    ">-\n          k > 0 and\n          zz == 1",
    "|\n          k > 0 and\n          zz == 1",
    "k > 0 and\n          zz == 1",
    "'k > 0 and\n\n          zz == 1'",
    "'k > 0 and ''x'' == zz'",
    '"k > 0 and \\"x\\" == zz"',
    '"k > 0 and \\u0027x\\u0027 == zz"',
    '"k > 0 and \\\n          zz == 1"',
    '"  k == zz"',
    "\"'ééééé' != 'ééééé' or zz == 1\"",
    "k == 1 or 'ééééé' != 'ééééé' or zz == 1",
    "\"k > 0 and 'é' == 'é' or )\"",
])
def test_expression_errors_point_at_the_token(capsys, tmp_path, guard):
    text = BLOCK.replace("GUARD", guard)
    needle = ")" if guard.endswith(')"') else "zz"
    line = assert_error(capsys, tmp_path, text, _at(text, needle), "unknown name 'zz'|syntax")
    assert "zz" in line or "syntax" in line
    assert line.endswith("(at templates.m.transitions[0].guard)")


def test_invariant_errors_in_a_multi_line_double_quoted_scalar(capsys, tmp_path):
    text = SMALL + ('invariants:\n  inv1:\n    expr: "all(m(i).k > 0\n'
                    '           and m(i).kk == 1 for i in vehicles)"\n')
    assert_error(capsys, tmp_path, text, _at(text, ".kk") if False else _at(text, "m(i).kk"),
                 "has no variable 'kk'")


def test_a_hash_in_an_expression_is_no_comment(capsys, tmp_path):
    """`guard: "k == 0 # and false"` was k == 0: Python's parser dropped the rest."""
    text = ("protocol: h\nsignals: []\ntemplates:\n  m:\n"
            "    variables: {k: {type: int, min: 0, max: 3}}\n"
            "    states:\n      A: {initial: true, end: true}\n    transitions:\n"
            '      - {from: A, to: A, guard: "k == 0 # and false", do: [{set: {k: 1}}]}\n')
    assert_error(capsys, tmp_path, text, "9:41", "in expression 'k == 0 # and false': '#' is "
                 "not part of the expression language")


@pytest.mark.parametrize("timeout", ["1e-9", "5.000000001"])
def test_a_duration_off_the_tick_by_a_hair_is_refused(capsys, tmp_path, timeout):
    """Within 1e-9 s of a multiple of the tick counted as one: 1e-9 s at a 5 s tick was a
    timeout of 0 ticks (float noise, as 0.3 s at a 0.1 s tick, is still a whole number)."""
    text = ("protocol: h\nsignals: []\ntime: {tick: 5}\ntemplates:\n  m:\n    states:\n"
            f"      A: {{initial: true, timeout: {timeout}}}\n      B: {{end: true}}\n"
            "    transitions:\n      - {from: A, to: B, on: timeout}\n")
    assert_error(capsys, tmp_path, text, r"7:\d+", "is not a whole number of ticks")
    assert run(capsys, tmp_path, text.replace("tick: 5", "tick: 0.1").replace(
        timeout, "0.3"))[0] == 0
