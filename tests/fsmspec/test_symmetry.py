"""Symmetry reduction (`check(..., symmetry=True)`, `fsmspec check --symmetry`).

Random protocols (tests/fsmspec/strategies.py: guards on self/peer, explicit vehicle ids) on
rings, complete graphs, stars and lines: the valid group maps the successor relation, end states
and violations onto themselves; the reduced check gives the unreduced verdict, its unreduced
count is the number of reachable states, and its counterexample replays on the unreduced network
with the unreduced length, ending in a state of the reported kind.
"""

from __future__ import annotations

import json
from collections import deque
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from fsmspec import SpecError, build_topology, check_network, compile_network, parse_protocol_text
from fsmspec.checks.symmetry.group import symmetry_group
from fsmspec.cli.main import main
from fsmspec.lang.model import Assign, Send, VehicleExpr
from verify import Limits

from .strategies import protocol_yaml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "protocols"
CAP = 3000


def example(name: str, topology: str, n: int):
    path = EXAMPLES / f"{name}.yaml"
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    return compile_network(protocol, build_topology(topology, n))


def reachable(net, cap: int, partial: bool = False) -> list | None:
    """The reachable states in BFS order; beyond `cap`: None, or the first `cap` if partial."""
    seen = {net.initial_state}
    order = [net.initial_state]
    todo = deque(order)
    while todo:
        for t in net.successor_states(todo.popleft()):
            if t not in seen:
                if len(seen) >= cap:
                    return order if partial else None
                seen.add(t)
                order.append(t)
                todo.append(t)
    return order


def names_vehicles(protocol) -> bool:
    """Whether an expression names self/peer/sender or an endpoint is an explicit id or an
    expression (`(self + 1) % N` has a direction a reflection of the ring reverses)."""
    for t in protocol.templates:
        for tr in t.transitions:
            exprs = [tr.guard] + [a.expr for a in tr.actions if isinstance(a, Assign)]
            if any(e is not None and e.names & {"self", "peer", "sender"} for e in exprs):
                return True
            if isinstance(tr.trigger.source, int | VehicleExpr) or any(
                    isinstance(a, Send) and isinstance(a.to, int | VehicleExpr)
                    for a in tr.actions):
                return True
    return False


def assert_replays(net, report) -> None:
    """The report's trace is a concrete trace of `net` ending in a state of its kind."""
    trace = report.trace
    assert trace.states[0] == net.initial_state
    for k, step in enumerate(trace.steps):
        assert trace.states[k + 1] in [t for s, t in net.successors(trace.states[k]) if s == step]
    last = trace.states[-1]
    if report.kind == "deadlock":
        assert net.successors(last) == [] and not net.is_valid_end(last)
    else:
        assert net.violation(last) == report.reason is not None


symmetric_topologies = st.sampled_from(
    [("ring", 3), ("ring", 4), ("complete", 3), ("complete", 4), ("star", 3), ("star", 4),
     ("line", 2), ("line", 3), ("line", 4)])


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(protocol_yaml(), symmetric_topologies)
def test_reduced_check_agrees_with_unreduced(text, topo):
    spec, n = topo
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    try:
        net = compile_network(protocol, build_topology(spec, n))
    except SpecError:
        assume(False)
    states = reachable(net, CAP)
    assume(states is not None)
    group = symmetry_group(net)
    full = group.size == group.graph_size
    event(f"group {'trivial' if group.trivial else 'full' if full else 'partial'}")
    if not names_vehicles(protocol):
        assert group.size == group.graph_size, group.reason
    # The group is a symmetry of the transition system, state by state.
    for s in states[:200]:
        images = [group.apply(g, s) for g in range(group.size)]
        assert group.canon_and_stabiliser(s) == (min(images), images.count(s))
        succ = sorted(net.successor_states(s))
        for g in range(group.size):
            gs = group.apply(g, s)
            assert sorted(net.successor_states(gs)) == sorted(group.apply(g, t) for t in succ)
            assert net.is_valid_end(gs) == net.is_valid_end(s)
            assert (net.violation(gs) is None) == (net.violation(s) is None)
    plain = check_network(net, coverage=True)
    for engine in ("compiled", "python"):
        reduced = check_network(net, engine=engine, symmetry=True, coverage=True)
        assert (reduced.verdict, reduced.kind) == (plain.verdict, plain.kind)
        if plain.verdict == "holds":
            assert reduced.symmetry.states_full == plain.stats.states == len(states)
            assert reduced.stats.states == len({group.canon(s) for s in states})
            # what no run reaches, read off the representatives, is what the full search names
            assert (reduced.unreached, reduced.untaken) == (plain.unreached, plain.untaken)
            if plain.unreached:
                event("unreached states")
        else:
            assert len(reduced.trace) == len(plain.trace)
            assert_replays(net, reduced)
    event(plain.kind or plain.verdict)


@pytest.mark.parametrize("name", ["acs_naive", "scs_naive"])
@pytest.mark.parametrize("n", [3, 4, 5])
def test_naive_protocols_have_the_dihedral_group_on_rings(name, n):
    group = symmetry_group(example(name, "ring", n))
    rotations = {tuple((v + k) % n for v in range(n)) for k in range(n)}
    reflections = {tuple((k - v) % n for v in range(n)) for k in range(n)}
    assert {tuple(p) for p in group.perms.tolist()} == rotations | reflections
    assert group.size == group.graph_size == 2 * n


@pytest.mark.parametrize("n,order", [(3, 6), (4, 24)])
def test_naive_protocol_on_complete_graph_has_every_permutation(n, order):
    group = symmetry_group(example("acs_naive", "complete", n))
    assert group.size == order == len({tuple(p) for p in group.perms.tolist()})


@pytest.mark.parametrize("name", ["acs", "scs"])
@pytest.mark.parametrize("topology,n", [("ring", 4), ("complete", 3), ("line", 3)])
def test_id_priority_breaks_every_symmetry(name, topology, n):
    group = symmetry_group(example(name, topology, n))
    assert group.trivial and group.graph_size > 1
    assert "guards compare vehicle ids" in group.reason and "self" in group.reason


def test_id_priority_keeps_the_leaf_permutations_of_a_star():
    """On a star with hub 0 every link compares 0 with a leaf, whichever leaf it is."""
    net = example("acs", "star", 4)
    group = symmetry_group(net)
    assert group.size == group.graph_size == 6
    assert all(p[0] == 0 for p in group.perms.tolist())
    plain, reduced = check_network(net), check_network(net, symmetry=True)
    assert plain.verdict == reduced.verdict == "holds"
    assert reduced.symmetry.states_full == plain.stats.states > reduced.stats.states


@pytest.mark.parametrize("topology,n", [("complete", 5), ("ring", 6)])
def test_canonical_form_is_the_least_image(topology, n):
    """The pruned minimum over the group (skip tables) equals the plain one on large groups."""
    net = example("acs_naive", topology, n)
    group = symmetry_group(net)
    states = reachable(net, 400, partial=True)
    assert len(states) == 400
    for s in states:
        images = {group.apply(g, s) for g in range(group.size)}
        stab = sum(group.apply(g, s) == s for g in range(group.size))
        assert group.canon_and_stabiliser(s) == (min(images), stab)


def test_groups_too_large_to_enumerate_are_not_used():
    net = example("acs_naive", "complete", 4)
    group = symmetry_group(net, limit=10)
    assert group.trivial and not group.enumerated and "more than 10 automorphisms" in group.reason
    assert group.describe().startswith("symmetry: not used")


STORES_ID = """\
signals: [a]
channels:
  f: {kind: fifo, capacity: 1}
templates:
  t:
    per: link
    variables:
      who: {type: int, min: 0, max: 3, init: 0}
    states:
      S0: {initial: true, end: true}
      S1: {end: true}
    transitions:
      - {from: S0, to: S1, do: [{set: {who: peer}}, {send: a, to: peer}]}
      - {from: S1, to: S0, on: {receive: a}}
"""


def test_variables_holding_ids_break_the_symmetry():
    protocol, _ = parse_protocol_text(STORES_ID)
    net = compile_network(protocol, build_topology("ring", 4))
    group = symmetry_group(net)
    assert group.trivial and "variables store vehicle ids" in group.reason


WIDE = STORES_ID.replace("max: 3", "max: 299").replace("{set: {who: peer}}", "{set: {who: 7}}")


def test_tuple_states_reduce_with_the_pure_engine():
    protocol, _ = parse_protocol_text(WIDE)
    net = compile_network(protocol, build_topology("ring", 3))
    assert isinstance(net.initial_state, tuple)
    plain, reduced = check_network(net), check_network(net, symmetry=True)
    assert reduced.symmetry.group_size == 6
    assert plain.verdict == reduced.verdict == "holds"
    assert reduced.symmetry.states_full == plain.stats.states > reduced.stats.states


@pytest.mark.parametrize("topology,n", [("ring", 4), ("complete", 3), ("star", 4)])
def test_naive_counterexample_replays_and_both_engines_agree(topology, n):
    net = example("scs_naive", topology, n)
    plain = check_network(net)
    fast = check_network(net, engine="compiled", symmetry=True)
    pure = check_network(net, engine="python", symmetry=True)
    assert fast.kind == pure.kind == plain.kind == "deadlock"
    assert fast.trace.states == pure.trace.states
    assert (fast.stats.states, fast.symmetry.states_full) == \
        (pure.stats.states, pure.symmetry.states_full)
    assert len(fast.trace) == len(plain.trace)
    assert_replays(net, fast)


def test_max_states_counts_representatives():
    net = example("acs_naive", "complete", 4)
    report = check_network(net, Limits(max_states=100), symmetry=True)
    assert (report.verdict, report.limit) == ("inconclusive", "max states 100")
    assert 100 < report.stats.states < report.symmetry.states_full


def test_cli_reports_both_counts(capsys):
    path = str(EXAMPLES / "acs.yaml")
    assert main(["check", path, "-n", "4", "-t", "star", "--json", "-p", "deadlock"]) == 0
    plain = json.loads(capsys.readouterr().out)["runs"][0]
    assert main(["check", path, "-n", "4", "-t", "star", "--json", "--symmetry",
                 "-p", "deadlock,invariants"]) == 0
    reduced = json.loads(capsys.readouterr().out)["runs"][0]
    assert reduced["states_full"] == plain["statistics"]["states"]
    assert reduced["states_reduced"] == reduced["statistics"]["states"] < reduced["states_full"]
    assert reduced["group_size"] == reduced["graph_automorphisms"] == 6
    assert main(["check", path, "-n", "4", "-t", "star", "--symmetry", "-p",
                 "deadlock,invariants"]) == 0
    out = capsys.readouterr().out
    assert f"states: {reduced['states_reduced']:,} (reduced; {reduced['states_full']:,} " \
           "unreduced)" in out
    assert "symmetry: a group of 6 vehicle permutations" in out


def test_cli_names_what_no_run_reaches_with_symmetry(capsys):
    """--coverage under --symmetry: read off the representatives, the same states and
    transitions as the unreduced search (relay on a star: the hub relays, nobody hears back)."""
    relay = str(EXAMPLES.parents[1] / "docs" / "examples" / "relay.yaml")
    runs = {}
    for extra in ([], ["--symmetry"]):
        assert main(["check", relay, "-n", "4", "-t", "star,ring", "--coverage", "--json",
                     "-p", "deadlock", *extra]) == 0
        runs[bool(extra)] = json.loads(capsys.readouterr().out)["runs"]
    for plain, reduced in zip(runs[False], runs[True], strict=True):
        assert reduced["states_reduced"] < plain["statistics"]["states"] or \
            plain["statistics"]["states"] == 1
        for key in ("unreached_states", "untaken_transitions"):
            assert reduced[key] == plain[key]
    star = runs[True][0]
    assert star["group_size"] == 6 and star["unreached_states"] == {}
    assert [t["from"] + "->" + t["to"] for t in star["untaken_transitions"]["link"]] == \
        ["Relay->Idle"]
    assert main(["check", relay, "-n", "4", "-t", "ring", "--symmetry", "--coverage"]) == 0
    err = capsys.readouterr().err
    # the file declares progress states: by default livelock too, reduced as well
    assert "not run with --symmetry" not in err
    assert "no reachable state has a 'link' machine in Relay" in err
    assert "relay.yaml:14:9: warning: no reachable step takes 'link' transition Idle->Relay" \
        in err


def test_cli_says_when_no_symmetry_applies(capsys):
    assert main(["check", str(EXAMPLES / "acs.yaml"), "-n", "3", "-t", "ring",
                 "--symmetry", "--max-states", "2000", "-p", "deadlock,invariants"]) == 3
    out = capsys.readouterr().out
    assert "symmetry: no non-trivial automorphism preserves this protocol on this topology " \
           "(guards compare vehicle ids" in out
    assert "(no reduction)" in out


def test_cli_counterexample_is_concrete(capsys):
    args = ["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-t", "ring", "--json",
            "-p", "deadlock"]
    assert main(args) == 1
    plain = json.loads(capsys.readouterr().out)["runs"][0]
    assert main([*args, "--symmetry"]) == 1
    out = json.loads(capsys.readouterr().out)["runs"][0]
    assert out["property"] == "deadlock" and out["group_size"] == 6
    assert out["counterexample_length"] == len(out["counterexample"]) - 1 == \
        plain["counterexample_length"]
    assert out["counterexample"][0] == plain["counterexample"][0]
