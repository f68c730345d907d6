"""Parameters (`params:`): their uses, their overrides (`--set`, `params=`), the sweep table of
`fsmspec check --set NAME=LO..HI`, and every bad input as a located error."""

from __future__ import annotations

import json

import pytest

from fsmspec import (
    SpecError,
    build_topology,
    check,
    check_params,
    compile_network,
    load_protocol,
    parse_protocol_text,
)
from fsmspec.cli.main import main
from fsmspec.output.promela import export_promela
from tests.fsmspec.test_errors import at, errors, run

from .test_errors import EXAMPLES

TIMEOUT = str(EXAMPLES / "request_timeout.yaml")

RETRY = """\
protocol: retry
params:
  K: {default: 1, min: 0, max: 3, description: retries}
  CAP: 2
  T: {type: duration, default: 10}
signals: [ping]
channels:
  c: {kind: fifo, capacity: CAP}
templates:
  a:
    per: link
    variables:
      tries: {type: int, min: 0, max: 3}
    states:
      S: {initial: true}
      W: {timeout: T}
      D: {end: true}
    transitions:
      - {from: S, to: W, do: [{send: ping}]}
      - {from: W, to: S, on: timeout, guard: "tries < K", do: [{set: {tries: tries + 1}}]}
      - {from: W, to: D, on: timeout, guard: "tries >= K"}
      - {from: [S, W, D], to: D, on: {receive: ping}}
invariants:
  bounded: "all(a(i, j).tries <= K for i in vehicles for j in neighbours(i))"
"""


def test_values_are_substituted_where_the_names_stand():
    p, _ = parse_protocol_text(RETRY)
    assert [(d.name, d.kind, d.value) for d in p.params] == \
        [("K", "int", 1), ("CAP", "int", 2), ("T", "duration", 10)]
    assert p.channel("c").capacity == 2
    assert p.template("a").state("W").timeout == 10.0
    q, _ = parse_protocol_text(RETRY, params={"K": 3, "CAP": 1, "T": 2.5})
    assert q.channel("c").capacity == 1 and q.template("a").state("W").timeout == 2.5
    assert q.constants == {"K": 3, "CAP": 1}


def test_an_int_parameter_changes_the_reachable_states():
    """K bounds the retries: the guard reads it, so each value gives its own state space,
    and the invariant reads the same value."""
    graph = build_topology("line", 2)
    sizes = []
    for k in range(4):
        p, _ = parse_protocol_text(RETRY, params={"K": k})
        net = compile_network(p, graph)
        states, frontier = {net.initial_state}, [net.initial_state]
        while frontier:
            for s in net.successor_states(frontier.pop()):
                if s not in states:
                    states.add(s)
                    frontier.append(s)
        tries = {net.local(s, 0)[1]["tries"] for s in states}
        assert max(tries) == k
        sizes.append(len(states))
        assert check(p, graph).verdict == "holds"
    assert sizes == sorted(sizes) and len(set(sizes)) == 4


def test_an_invariant_reads_the_value_in_effect():
    text = RETRY.replace("tries <= K for", "tries < K for")
    assert check(parse_protocol_text(text)[0], "line", "invariants", vehicles=2).kind == \
        "invariant"


def test_the_promela_export_writes_the_values():
    p, _ = parse_protocol_text(RETRY, params={"K": 2})
    text = export_promela(compile_network(p, build_topology("line", 2)))
    assert "(m0_tries < 2)" in text and "(m0_tries <= 2)" in text  # the guard, the invariant


def test_the_sweep_table_and_its_exit_code(capsys):
    code = main(["check", TIMEOUT, "-n", "2", "-t", "line", "--time", "discrete", "-p",
                 "deadlock", "--set", "T=4..8:2", "-q"])
    out = capsys.readouterr().out.splitlines()
    assert code == 1
    assert out[1].split() == ["params", "N", "topology", "verdict", "states", "depth", "time"]
    rows = [line.split()[:4] for line in out[3:]]
    assert rows == [["T=4", "2", "line", "deadlock"], ["T=6", "2", "line", "deadlock"],
                    ["T=8", "2", "line", "holds"]]


def test_several_sets_check_every_combination_and_json_names_them(capsys):
    code = main(["check", TIMEOUT, "-n", "2,3", "-t", "line", "--time", "discrete", "-p",
                 "deadlock", "--set", "T=6,7", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 1
    assert [(r["params"], r["vehicles"], r["verdict"]) for r in doc["runs"]] == [
        ({"T": 6}, 2, "violated"), ({"T": 6}, 3, "violated"),
        ({"T": 7}, 2, "holds"), ({"T": 7}, 3, "holds")]


def test_one_set_names_its_value_in_the_header(capsys):
    code = main(["check", TIMEOUT, "-n", "2", "-t", "line", "--time", "discrete", "-p",
                 "deadlock", "--set", "T=7"])
    out = capsys.readouterr().out
    assert code == 0
    assert "N=2, topology line, T=7, 4 machines" in out


def test_the_api_equivalents():
    graph = build_topology("line", 2)
    assert check(TIMEOUT, graph, "deadlock", params={"T": 7}, time="discrete").verdict == \
        "holds"
    rows = check_params(TIMEOUT, {"T": range(5, 9)}, graph, "deadlock", time="discrete")
    assert [(v, r.verdict) for v, r in rows] == [
        ({"T": 5}, "violated"), ({"T": 6}, "violated"), ({"T": 7}, "holds"),
        ({"T": 8}, "holds")]
    assert load_protocol(TIMEOUT, {"T": 9}).template("ask").state("Wait").timeout == 9.0
    with pytest.raises(ValueError, match="pass its path"):
        check(load_protocol(TIMEOUT), graph, params={"T": 7})


@pytest.mark.parametrize("sets,message", [
    (["Tt=5"], "--set:1:1: error: unknown parameter 'Tt'; did you mean 'T'?"),
    (["T=100"], "--set:1:1: error: parameter 'T' = 100 is outside its declared range [1, 60]"),
    (["T=x"], "--set:1:1: error: expected a number in 'T=x', got 'x'"),
    (["T"], "--set:1:1: error: expected NAME=VALUE or NAME=LO..HI[:STEP], got 'T'"),
    (["T=9..3"], "--set:1:1: error: the range 'T=9..3' is empty"),
    (["T=1..5:0"], "--set:1:1: error: the step of 'T=1..5:0' must be positive"),
    (["T=5", "T=6"], "--set:1:1: error: parameter 'T' is set twice"),
    (["T=1..2000"], "--set:1:1: error: the range 'T=1..2000' holds 2,000 values"),
])
def test_bad_overrides(capsys, sets, message):
    argv = ["check", TIMEOUT, "-n", "2", "--time", "discrete"]
    for s in sets:
        argv += ["--set", s]
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert errors(err)[0].startswith(message), err


def test_an_override_that_makes_the_file_invalid_names_the_combination(capsys):
    code = main(["check", TIMEOUT, "-n", "2", "--time", "discrete", "--set", "T=2,2.5"])
    err = capsys.readouterr().err
    assert code == 2
    (e,) = errors(err)
    text = (EXAMPLES / "request_timeout.yaml").read_text()
    assert e.startswith(f"{TIMEOUT}:{at(text, 'T, description')}: error: T=2.5: timeout 2.5 s "
                        "is not a whole number of ticks"), err


def test_an_int_parameter_takes_no_fraction():
    with pytest.raises(SpecError, match="parameter 'K' is an integer, got 1.5"):
        parse_protocol_text(RETRY, params={"K": 1.5})


@pytest.mark.parametrize("old,new,needle,message", [
    ("  CAP: 2\n", "  CAP: two\n", "two", "expected an integer or {type, default, min, max}, "
     "got 'two'"),
    ("K: {default: 1,", "K: {default: 5,", "5", "the default 5 is outside [0, 3]"),
    ("K: {default: 1, min: 0, max: 3", "K: {default: 1, min: 4, max: 3", "4, max",
     "min (4) is greater than max (3)"),
    ("T: {type: duration", "T: {type: time", "time", "unknown parameter type 'time'"),
    ("T: {type: duration, default: 10}", "T: {type: duration}", "{type: duration}",
     "missing key 'default'"),
    ("  CAP: 2\n", "  self: 2\n", "self", "'self' is reserved"),
    ("capacity: CAP", "capacity: CAPP", "CAPP", "capacity must be an integer from 1 to 255, "
     "got 'CAPP' (did you mean 'CAP'?)"),
    ("capacity: CAP", "capacity: T", "T}", "capacity must be an integer from 1 to 255, got "
     "T (a duration parameter)"),
    ("W: {timeout: T}", "W: {timeout: TT}", "TT", "expected a positive duration in seconds, "
     "got 'TT' (did you mean 'T'?)"),
    ("tries: {type: int", "K: {type: int", "K: {type: int", "variable 'K' has the name of a "
     "parameter"),
    ('guard: "tries < K"', 'guard: "tries < T"', "T\"", "unknown name 'T'"),
])
def test_bad_declarations_and_uses(capsys, tmp_path, old, new, needle, message):
    assert RETRY.count(old) == 1, old
    text = RETRY.replace(old, new)
    code, out, err, path = run(capsys, tmp_path, text)
    assert code == 2, err
    first = errors(err)[0]
    assert first.startswith(f"{path}:{at(text, needle)}: error: "), err
    assert message in first, err


def test_the_simulator_runs_the_protocol_with_its_parameters(tmp_path, capsys):
    from hybrid.cli import main as hybrid

    code = hybrid(["simulate", "example", "--protocol", TIMEOUT, "--set", "Tx=3",
                   "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2
    assert "--set:1:1: error: unknown parameter 'Tx'; did you mean 'T'?" in err
    assert not (tmp_path / "run").exists()


def _acs_with_a_parameter(tmp_path):
    """acs.yaml with Wait's timeout a parameter W (default 10, as written)."""
    text = (EXAMPLES / "acs.yaml").read_text()
    assert text.count("Wait: {timeout: 10,") == 1
    text = text.replace("Wait: {timeout: 10,", "Wait: {timeout: W,").replace(
        "\nsignals:", "\nparams:\n  W: {type: duration, default: 10, min: 5, max: 40}\nsignals:", 1)
    path = tmp_path / "acs_w.yaml"
    path.write_text(text)
    return path


def test_a_scenario_runs_its_protocol_with_the_values_set(tmp_path):
    from hybrid.scenario.loader import load_scenario

    path = _acs_with_a_parameter(tmp_path)
    sc = load_scenario("example").with_overrides(str(path), params={"W": 20})
    assert sc.protocol().template("link").state("Wait").timeout == 20.0
    with pytest.raises(SpecError, match="parameter 'W' = 50 is outside"):
        load_scenario("example").with_overrides(str(path), params={"W": 50})


def test_a_sweep_sets_the_values_in_every_run_and_keys_them(tmp_path):
    from hybrid.sweeps.spec import load_sweep, with_params

    path = _acs_with_a_parameter(tmp_path)
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(f"sweep: s\nbase: example\nset: {{protocol: {path}}}\n"
                          "vary:\n  seed: [1, 2]\n")
    sweep = load_sweep(sweep_file)
    set_ = with_params(sweep, {"W": 20})
    assert [r.scenario.params for r in set_.runs] == [(("W", 20),)] * 2
    assert {r.key for r in set_.runs}.isdisjoint(r.key for r in sweep.runs)
    with pytest.raises(SpecError, match="unknown parameter 'V'; declared parameters: W"):
        with_params(sweep, {"V": 20})  # a one-letter name has no near miss
