"""Hash compaction and bitstate against the exact store: while no state is missed, the same
breadth-first search (counts, depth, verdict, counterexample); a store that misses states
still reports only real violations, with counterexamples that replay on the semantics."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings

from fsmspec import (
    SpecError,
    build_topology,
    check,
    check_network,
    compile_network,
    parse_protocol_text,
)
from fsmspec.checks.safety import explore_network
from fsmspec.checks.stores import explore_stored, replays
from fsmspec.cli.main import main
from verify import Limits

from .strategies import generated_network, protocol_yaml, topologies

EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "protocols").glob("*.yaml"))
SCHEMA = json.loads((Path(__file__).parents[2] / "fsmspec" / "cli" /
                     "check_output.schema.json").read_text(encoding="utf-8"))
WORDS = 1 << 20  # a bitstate table of 64 Mbit: the tests' searches miss nothing in it


def network(name: str, spec: str, n: int, time: str = "untimed"):
    path = Path(__file__).parents[2] / "examples" / "protocols" / f"{name}.yaml"
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    return compile_network(protocol, build_topology(spec, n), time)


def agree(net, limits: Limits) -> None:
    """Both stores run the exact store's search: the same result in every field."""
    exact = explore_network(net, limits, threads=1)
    for store in ("hashcompact", "bitstate"):
        run = explore_stored(net, store, limits, words=WORDS)
        got = run.result
        assert (got.verdict, got.kind, got.reason, got.limit) == \
            (exact.verdict, exact.kind, exact.reason, exact.limit), store
        assert (got.stats.states, got.stats.transitions, got.stats.depth) == \
            (exact.stats.states, exact.stats.transitions, exact.stats.depth), store
        assert got.trace == exact.trace, store
        assert run.figures.store == store and run.figures.states == got.stats.states
        assert run.figures.expected_omissions < 1e-3


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
@pytest.mark.parametrize("spec,n", [("ring", 2), ("star", 3), ("ring", 3)])
def test_examples_agree_with_the_exact_store(path, spec, n):
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    agree(compile_network(protocol, build_topology(spec, n)), Limits(max_states=30_000))


@pytest.mark.parametrize("max_states", [1, 50, 400])
def test_a_states_limit_cuts_where_the_exact_store_does(max_states):
    agree(network("acs", "ring", 3), Limits(max_states=max_states))


@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(protocol_yaml(), topologies())
def test_generated_protocols_agree_with_the_exact_store(text, topo):
    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is not None:
        agree(net, Limits(max_states=3000))


def test_a_crowded_bitstate_table_misses_states_and_says_so():
    """16 words (1,024 bits) for ~1,000 states: states are missed, the figure says many, and
    the search still never reports a violation that is not one."""
    net = network("acs", "ring", 3)
    exact = explore_network(net, Limits(max_states=20_000), threads=1)
    run = explore_stored(net, "bitstate", Limits(max_states=20_000), words=16)
    assert run.result.stats.states < exact.stats.states
    assert run.figures.expected_omissions > 1
    assert run.figures.coverage < 1
    assert run.result.verdict != "violated"


def test_a_crowded_table_still_finds_real_deadlocks():
    net = network("acs_naive", "ring", 3)
    found = 0
    for words in (16, 32, 64, 256):
        run = explore_stored(net, "bitstate", Limits(), words=words)
        if run.result.verdict == "violated":
            found += 1
            last = run.result.trace[-1]
            assert replays(net, run.result.trace)
            assert run.result.kind == "deadlock"
            assert not net.successor_states(last) and not net.is_valid_end(last)
    assert found


def test_timed_networks_agree():
    agree(network("acs", "ring", 2, "discrete"), Limits(max_states=50_000))


def test_the_api_takes_the_store():
    result = check("examples/protocols/acs_naive.yaml", "ring", "deadlock", vehicles=3,
                   store="hashcompact")
    exact = check("examples/protocols/acs_naive.yaml", "ring", "deadlock", vehicles=3)
    assert result.kind == exact.kind == "deadlock"
    assert len(result.counterexample.steps) == len(exact.counterexample.steps)
    report = result.reports[0]
    assert report.store is not None and report.store.store == "hashcompact"
    assert exact.reports[0].store is None


def test_cli_holds_is_labelled_probabilistic(capsys):
    code = main(["check", "examples/protocols/acs.yaml", "-n", "2", "-p", "deadlock",
                 "--store", "bitstate", "--max-memory", "1G", "-q"])
    out = capsys.readouterr().out
    assert code == 0
    assert "verdict: HOLDS (probabilistic:" in out
    assert "store: bitstate" in out and "hash factor" in out


def test_cli_json_names_the_store_and_its_figures(capsys):
    code = main(["check", "examples/protocols/acs_naive.yaml", "-n", "3", "-p", "deadlock",
                 "--store", "hashcompact", "--json", "-q"])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, SCHEMA)
    run = doc["runs"][0]
    assert code == 1
    assert run["store"]["store"] == "hashcompact"
    assert run["store"]["expected_omissions"] < 1e-6
    main(["check", "examples/protocols/acs_naive.yaml", "-n", "3", "-p", "deadlock", "--json",
          "-q"])
    exact = json.loads(capsys.readouterr().out)["runs"][0]
    assert run["counterexample_length"] == exact["counterexample_length"]
    assert run["statistics"]["states"] == exact["statistics"]["states"]
    code = main(["check", "examples/protocols/acs.yaml", "-n", "2", "-p", "deadlock",
                 "--store", "hashcompact", "--json", "-q"])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, SCHEMA)
    assert code == 0 and doc["runs"][0]["probabilistic"] is True


@pytest.mark.parametrize("options,named", [
    (["-p", "livelock"], "livelock"), (["--symmetry"], "symmetry"),
    (["--search", "dfs"], "depth-first"), (["--compositional"], "compositional"),
    (["-p", "deadlock", "--coverage"], "coverage")])
def test_what_a_store_cannot_do_is_refused_naming_it(capsys, options, named):
    code = main(["check", "examples/protocols/acs.yaml", "-n", "2", "--store", "hashcompact",
                 *options])
    err = capsys.readouterr().err
    assert code == 2
    assert "--store hashcompact keeps no states" in err and named in err


def test_a_sweep_names_the_store_per_row(capsys):
    code = main(["check", "examples/protocols/acs.yaml", "-n", "2,3", "-p", "deadlock",
                 "--store", "hashcompact", "-q"])
    out = capsys.readouterr().out
    assert code == 0
    assert out.count("(hashcompact:") == 2 and "states expected missed" in out


def test_a_network_whose_states_are_not_bytes_is_refused_naming_the_store():
    text = """protocol: wide
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  T:
    per: vehicle
    variables:
      x: {type: int, min: 0, max: 260, init: 0}
    states:
      s: {initial: true, end: true}
    transitions:
      - {from: s, to: s, guard: "self == 0 and x < 260", do: [{set: {x: "x + 1"}}]}
"""
    protocol, _ = parse_protocol_text(text, "wide.yaml")
    net = compile_network(protocol, build_topology("line", 2))
    with pytest.raises(SpecError, match="--store bitstate runs the compiled search"):
        check_network(net, store="bitstate")


@pytest.mark.parametrize("store", ["hashcompact", "bitstate"])
def test_ctrl_c_and_the_time_limit_end_inconclusive(store):
    net = network("acs", "ring", 3)
    calls = {"n": 0}

    def clock() -> float:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return 0.0

    run = explore_stored(net, store, Limits(), clock=clock, words=WORDS)
    assert (run.result.verdict, run.result.limit) == ("inconclusive", "interrupted")
    ticks = iter(range(10**6))
    run = explore_stored(net, store, Limits(time_limit=2), clock=lambda: next(ticks),
                         words=WORDS)
    assert (run.result.verdict, run.result.limit) == ("inconclusive", "time limit 2 s")
