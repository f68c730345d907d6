"""Invariants: random invariants on random protocols against a brute-force oracle, and the
language's errors and CLI.

The oracle draws an invariant as text together with a Python predicate written here over the
network's public readers (`Network.local`, `queue`, `owner`), independent of the truth tables
that `fsmspec.lang.invariants` compiles. Every reachable state must get the same answer, and the
checker's counterexample must be a shortest path to a violating state.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fsmspec import (
    SpecError,
    build_topology,
    check_network,
    check_safety,
    compile_network,
    parse_protocol_text,
)
from fsmspec.cli.main import main
from fsmspec.lang import invariants as invariants_module
from fsmspec.lang.invariants import conjunct_tables
from tests.fsmspec.strategies import protocol_yaml, topologies
from verify import Limits

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"


# ---- random invariants with their meaning ---------------------------------------------------
@st.composite
def atom(draw, protocol, link_ok: bool):
    """(text, fn(net, state, env)) of a boolean fact about machine T(i[, j])."""
    templates = [t for t in protocol.templates if t.per == "vehicle" or link_ok]
    choices = ["state", "in", "ifstate"]
    if protocol.resources:
        choices.append("owns")
    fifos = [c.name for c in protocol.channels if c.kind == "fifo"]
    if fifos and link_ok:
        choices.append("queued")
    if any(t.variables for t in templates):
        choices.append("var")
    if any(d.type.kind == "int" for t in templates for d in t.variables):
        choices += ["arith", "ifexp"]
    kind = draw(st.sampled_from(choices))
    if kind == "queued":
        c, k = draw(st.sampled_from(fifos)), draw(st.integers(0, 2))
        op = draw(st.sampled_from(["<", "<=", "=="]))
        cmp = {"<": int.__lt__, "<=": int.__le__, "==": int.__eq__}[op]
        return (f"queued({c}, i, j) {op} {k}",
                lambda net, s, e: cmp(len(net.queue(s, c, e["i"], e["j"])), k))
    if kind == "var":
        templates = [t for t in templates if t.variables]
    if kind in ("arith", "ifexp"):
        templates = [t for t in templates if any(d.type.kind == "int" for d in t.variables)]
    t = draw(st.sampled_from(templates))
    ref = f"{t.name}(i, j)" if t.per == "link" else f"{t.name}(i)"

    def machine(net, e):
        return net.machine_of[(t.name, e["i"], e["j"] if t.per == "link" else None)]
    names = [s.name for s in t.states]
    if kind == "state":
        s0, neg = draw(st.sampled_from(names)), draw(st.booleans())
        return (f"{ref} {'!=' if neg else '=='} {s0}",
                lambda net, s, e: (net.local(s, machine(net, e))[0] == s0) != neg)
    if kind == "ifstate":  # a conditional over control states (both branches: this machine)
        s0, s1 = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        return (f"({ref} if {ref} != {s1} else {ref}) == {s0}",
                lambda net, s, e: net.local(s, machine(net, e))[0] == s0)
    if kind == "in":
        group = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
        neg = draw(st.booleans())
        return (f"{ref} {'not in' if neg else 'in'} ({', '.join(group)},)",
                lambda net, s, e: (net.local(s, machine(net, e))[0] in group) != neg)
    if kind == "owns":
        r = protocol.resources[0]
        return (f"owns({ref}, {r})",
                lambda net, s, e: net.owner(s, net.machines[machine(net, e)].vehicle, r)
                == machine(net, e))
    if kind in ("arith", "ifexp"):  # arithmetic, chained comparisons, a if c else b
        d = draw(st.sampled_from([d for d in t.variables if d.type.kind == "int"]))
        op = draw(st.sampled_from(["+", "-", "*", "//", "%"]))
        k = draw(st.integers(-3, 3).filter(lambda k: k != 0 or op not in ("//", "%")))
        lo, hi = sorted(draw(st.lists(st.integers(-4, 4), min_size=2, max_size=2)))
        arith = {"+": int.__add__, "-": int.__sub__, "*": int.__mul__,
                 "//": int.__floordiv__, "%": int.__mod__}[op]
        if kind == "arith":
            return (f"{lo} <= -(-{ref}.{d.name} {op} {k}) < {hi}",
                    lambda net, s, e: lo <= -arith(-net.local(s, machine(net, e))[1][d.name], k)
                    < hi)
        s0 = draw(st.sampled_from(names))
        return (f"({ref}.{d.name} {op} {k} if {ref} == {s0} else {lo}) == {hi}",
                lambda net, s, e: (arith(net.local(s, machine(net, e))[1][d.name], k)
                                   if net.local(s, machine(net, e))[0] == s0 else lo) == hi)
    d = draw(st.sampled_from(t.variables))
    v = draw(st.sampled_from(d.domain))
    lit = ("true" if v else "false") if d.type.kind == "bool" else \
        (f"'{v}'" if d.type.kind == "enum" else str(v))
    return (f"{ref}.{d.name} == {lit}",
            lambda net, s, e: net.local(s, machine(net, e))[1][d.name] == v)


@st.composite
def formula(draw, protocol, link_ok: bool, depth: int = 0):
    if depth >= 2 or draw(st.integers(0, 2)) == 0:
        return draw(atom(protocol, link_ok))
    op = draw(st.sampled_from(["not", "and", "or", "implies"]))
    a = draw(formula(protocol, link_ok, depth + 1))
    if op == "not":
        return f"not ({a[0]})", lambda net, s, e: not a[1](net, s, e)
    b = draw(formula(protocol, link_ok, depth + 1))
    if op == "and":
        return f"({a[0]}) and ({b[0]})", lambda net, s, e: a[1](net, s, e) and b[1](net, s, e)
    if op == "or":
        return f"({a[0]}) or ({b[0]})", lambda net, s, e: a[1](net, s, e) or b[1](net, s, e)
    return (f"implies({a[0]}, {b[0]})",
            lambda net, s, e: (not a[1](net, s, e)) or b[1](net, s, e))


@st.composite
def invariant(draw, protocol):
    """(text, fn(net, state) -> bool) of a quantified invariant."""
    has_link = any(t.per == "link" for t in protocol.templates)
    has_vehicle = any(t.per == "vehicle" for t in protocol.templates)
    shapes = (["pairs", "count", "some"] if has_link else []) + (["each"] if has_vehicle else [])
    shape = draw(st.sampled_from(shapes))
    if shape == "each":
        text, f = draw(formula(protocol, False))
        return (f"all({text} for i in vehicles)",
                lambda net, s: all(f(net, s, {"i": i}) for i in range(net.n)))
    text, f = draw(formula(protocol, True))
    if shape == "pairs":
        return (f"all({text} for i in vehicles for j in neighbours(i) if i != j)",
                lambda net, s: all(f(net, s, {"i": i, "j": j}) for i in range(net.n)
                                   for j in net.neighbours[i]))
    if shape == "some":
        return (f"any({text} for i in vehicles for j in neighbours(i))",
                lambda net, s: any(f(net, s, {"i": i, "j": j}) for i in range(net.n)
                                   for j in net.neighbours[i]))
    k = draw(st.integers(0, 2))
    return (f"all(sum({text} for j in neighbours(i)) <= {k} for i in vehicles)",
            lambda net, s: all(sum(f(net, s, {"i": i, "j": j}) for j in net.neighbours[i]) <= k
                               for i in range(net.n)))


def with_invariants(text: str, invs: list[str]) -> str:
    return text + "invariants:\n" + "".join(
        f"  inv{k}: {json.dumps(t)}\n" for k, t in enumerate(invs))


def reachable(net, cap: int = 3000):
    """BFS levels of the reachable states (None beyond `cap`, checked at every state)."""
    depth = {net.initial_state: 0}
    frontier = [net.initial_state]
    while frontier:
        nxt = []
        for s in frontier:
            for t in net.successor_states(s):
                if t not in depth:
                    depth[t] = depth[s] + 1
                    nxt.append(t)
                    if len(depth) > cap:
                        return None
        frontier = nxt
    return depth


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_invariants_agree_with_the_oracle(data):
    text = data.draw(protocol_yaml())
    spec, n, _ = data.draw(topologies())
    base, _ = parse_protocol_text(text, "gen.yaml")
    invs = data.draw(st.lists(invariant(base), min_size=1, max_size=2))
    protocol, _ = parse_protocol_text(with_invariants(text, [t for t, _ in invs]), "gen.yaml")
    try:
        net = compile_network(protocol, build_topology(spec, n))
    except SpecError:
        return  # a vehicle id that is not a neighbour
    if net.invariant_errors:
        return  # an instance too large to table (reported by the checks that read it)
    depth = reachable(net)
    if depth is None:
        return
    bad_depths = []
    for s, d in depth.items():
        expected = all(f(net, s) for _, f in invs)
        assert (net.broken_invariant(s) is None) == expected, (text, [t for t, _ in invs])
        if not expected and net.semantic_error(s) is None:
            bad_depths.append(d)
    for engine in ("compiled", "python"):
        report = check_safety(protocol, build_topology(spec, n), engine=engine,
                       properties=("invariants",))
        if report.kind == "violation":
            continue  # a semantic error (out-of-range assignment) came first
        assert (report.verdict == "violated") == bool(bad_depths)
        if bad_depths:
            assert report.kind == "invariant"
            assert len(report.trace) == min(bad_depths)
            assert net.broken_invariant(report.trace.states[-1]) is not None


# ---- the language ---------------------------------------------------------------------------
BASE = """\
protocol: p
signals: [req]
resources: [modem]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    variables: {n: {type: int, min: 0, max: 2, init: 0}}
    states:
      Idle: {initial: true, end: true}
      Busy: {}
    transitions:
      - {from: Idle, to: Busy, do: [{acquire: modem}, {send: req, to: peer, via: acoustic}]}
      - {from: Busy, to: Idle, do: [{release: modem}]}
      - {from: [Idle, Busy], to: Idle, on: {receive: req, via: acoustic}}
invariants:
"""


def run(tmp_path, body: str, *args: str, capsys=None) -> tuple[int, str, str]:
    f = tmp_path / "p.yaml"
    f.write_text(BASE + body)
    code = main(["check", str(f), *args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("body,line,col,message", [
    ('  a: "link(0) == Idle"\n', 18, 7, "'link(0)' needs 2 vehicle arguments"),
    ('  a: "lnk(0, 1) == Idle"\n', 18, 7, "did you mean 'link'?"),
    ('  a: "link(0, 1) == Idel"\n', 18, 21, "did you mean 'Idle'?"),
    ('  a: "link(0, 1).m == 1"\n', 18, 7, "template 'link' has no variable 'm'"),
    ('  a: "all(link(i, j) == Idle for i in vehicles)"\n', 18, 19, "unknown name 'j'"),
    ('  a: "owns(link(0, 1), modm)"\n', 18, 24, "did you mean 'modem'?"),
    ('  a: "queued(optical, 0, 1) == 0"\n', 18, 14, "'optical' is not a FIFO channel"),
    ('  a: "link(0, 1) in (Idle, Wait)"\n', 18, 28, "unknown name 'Wait'"),
    ('  a: "all(link(i, link(0, 1).n) == Idle for i in vehicles)"\n', 18, 19,
     "vehicle arguments and quantifier conditions may use only quantified names"),
    ('  a: {expr: "true", descr: x}\n', 18, 21, "unknown key 'descr'"),
    ('  a: {description: x}\n', 18, 6, "missing key 'expr'"),
    ('  a: "link(0, 1) + 1"\n', 18, 7, "is enum{Idle, Busy}, expected int"),
])
def test_invariant_errors_are_located(tmp_path, capsys, body, line, col, message):
    code, _, err = run(tmp_path, body, "-n", "2", "-t", "line", capsys=capsys)
    assert code == 2
    assert f"p.yaml:{line}:{col}: error:" in err and message in err, err


def test_a_machine_missing_on_the_topology_is_an_error(tmp_path, capsys):
    code, _, err = run(tmp_path, '  a: "link(0, 2) == Idle"\n', "-n", "3", "-t", "line",
                       capsys=capsys)
    assert code == 2 and "p.yaml:18:7: error: on this topology: there is no machine link(0, 2)" \
        in err, err


def test_a_violated_invariant_is_reported_with_a_shortest_counterexample(tmp_path, capsys):
    body = ('  busy-holds-modem:\n    expr: "all(implies(link(i, j) == Busy, owns(link(i, j), '
            'modem)) for i in vehicles for j in neighbours(i))"\n'
            '  never-both-busy: "all(not (link(i, j) == Busy and link(j, i) == Busy) '
            'for i in vehicles for j in neighbours(i))"\n')
    code, out, _ = run(tmp_path, body, "-n", "2", "-t", "line", capsys=capsys)
    assert code == 1
    assert "verdict: INVARIANT VIOLATED — invariant 'never-both-busy' is violated (i = 0, j = 1)" \
        in out, out
    assert "2 steps" in out
    code, out, _ = run(tmp_path, body, "-n", "2", "-t", "line", "--property", "deadlock",
                       capsys=capsys)
    assert code == 0 and "HOLDS — no deadlock is reachable\n" in out, out
    code, out, _ = run(tmp_path, body.split("  never")[0], "-n", "3", "-t", "ring",
                       capsys=capsys)
    assert code == 0
    assert "HOLDS — no deadlock is reachable and the invariant holds in every reachable " \
        "state" in out, out


def test_properties_are_validated(tmp_path, capsys):
    code, _, err = run(tmp_path, '  a: "true"\n', "-n", "2", "-p", "deadlock,invariant",
                       capsys=capsys)
    assert code == 2 and "unknown property 'invariant'" in err and "'invariants'" in err
    code, _, err = run(tmp_path, '  a: "true"\n', "-n", "2", "-p", ",", capsys=capsys)
    assert code == 2 and "no property named" in err
    code = main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "2", "-p", "invariants"])
    assert code == 2 and "declares no invariants" in capsys.readouterr().err


def test_json_names_the_properties(tmp_path, capsys):
    code, out, _ = run(tmp_path, '  a: "all(link(i, j).n == 0 for i in vehicles for j in '
                                 'neighbours(i))"\n', "-n", "2", "--json", capsys=capsys)
    d = json.loads(out)["runs"][0]
    assert code == 0 and d["properties"] == ["deadlock", "invariants"]
    assert d["verdict"] == "holds"


def test_promela_export_asserts_the_invariants(tmp_path, capsys):
    f = tmp_path / "p.yaml"
    f.write_text(BASE + '  a: "all(sum(link(i, j) == Busy for j in neighbours(i)) <= 1 '
                        'for i in vehicles)"\n')
    out = tmp_path / "p.pml"
    assert main(["export", str(f), "--promela", str(out), "-n", "3", "-t", "ring"]) == 0
    text = out.read_text()
    assert "active proctype invariants()" in text and "assert(false)" in text
    assert "((st_0 == 1)) -> 1 : 0" in text  # link(0, 1) == Busy, Busy being state 1


def test_invariants_read_machines_under_discrete_time(tmp_path, capsys):
    """With clocks in the local states, invariants still read control states and variables."""
    text = (EXAMPLES / "ranging.yaml").read_text()
    f = tmp_path / "ranging_inv.yaml"
    f.write_text(text + 'invariants:\n  answered-before-sent: "all(implies(link(i, j) == Sent, '
                 'link(j, i) in (Answered, Done)) for i in vehicles for j in neighbours(i))"\n'
                 '  never-gave-up: "all(link(i, j) != GaveUp for i in vehicles for j in '
                 'neighbours(i))"\n')
    assert main(["check", str(f), "-n", "2", "-t", "line", "--time", "discrete",
                 "-p", "invariants"]) == 0
    assert "the 2 invariants hold" in capsys.readouterr().out
    assert main(["check", str(f), "-n", "2", "-t", "line", "-p", "invariants"]) == 1
    out = capsys.readouterr().out
    assert "invariant 'never-gave-up' is violated (i = 0, j = 1)" in out, out


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_symmetry_reduction_keeps_invariant_verdicts(data):
    """Reduction uses only permutations that also preserve the invariants: same verdicts, and
    a reduced counterexample is concrete and ends in a violating state."""
    text = data.draw(protocol_yaml())
    spec, n, _ = data.draw(topologies())
    base, _ = parse_protocol_text(text, "gen.yaml")
    invs = data.draw(st.lists(invariant(base), min_size=1, max_size=2))
    per_vehicle = [t for t in base.templates if t.per == "vehicle"]
    if per_vehicle and data.draw(st.booleans()):  # an invariant about one particular vehicle
        t = per_vehicle[0]
        invs.append((f"{t.name}(0) != {t.states[-1].name}", None))
    protocol, _ = parse_protocol_text(with_invariants(text, [t for t, _ in invs]), "gen.yaml")
    try:
        graph = build_topology(spec, n)
        # Capped: a draw may have tens of millions of states (one had 28.4 M, 50 s, 916 MiB)
        plain = check_safety(protocol, graph, Limits(max_states=3000), properties=("invariants",))
    except SpecError:
        return
    if plain.verdict == "inconclusive":
        return
    reduced = check_safety(protocol, graph, Limits(max_states=3000), properties=("invariants",),
                    symmetry=True)
    assert (reduced.verdict, reduced.kind) == (plain.verdict, plain.kind)
    if reduced.trace is not None:
        assert len(reduced.trace) == len(plain.trace)
        assert plain.network.violation(reduced.trace.states[-1]) is not None


def test_a_division_by_zero_in_an_invariant_is_a_violation(tmp_path, capsys):
    """Regression: the table builder first evaluates an invariant on the all-zero state to find
    the slots it reads; a division by zero there raised out of the checker (a traceback)."""
    code, out, _ = run(tmp_path, '  a: "all(2 // link(i, j).n == 1 for i in vehicles '
                       'for j in neighbours(i))"\n', "-n", "2", "-t", "line", capsys=capsys)
    assert code == 1 and "invariant 'a' is violated (i = 0, j = 1)" in out, out
    # where the divisor is never zero, the same shape holds
    code, out, _ = run(tmp_path, '  a: "all((link(i, j).n + 1) // (link(i, j).n + 1) == 1 '
                       'for i in vehicles for j in neighbours(i))"\n', "-n", "2", "-t", "line",
                       capsys=capsys)
    assert code == 0 and "HOLDS" in out, out


def test_an_unsplit_invariant_over_many_machines_gets_its_whole_table():
    """`any(...)` is one instance reading every link machine: on the complete graph of 3, six
    machines of 6 local states and a resource of 7 values, 326,592 combinations, evaluated at
    once; every 97th entry checked against the state it stands for."""
    text = BASE + ('  some-busy: "any(link(i, j) == Busy for i in vehicles for j in neighbours(i))'
                   ' or owns(link(0, 1), modem)"\n')
    protocol, _ = parse_protocol_text(text, "p.yaml")
    net = compile_network(protocol, build_topology("complete", 3))
    (slots, table), = conjunct_tables(net)
    assert table.shape == (6,) * 6 + (7,)
    m01 = net.machine_of[("link", 0, 1)]
    res = net.resource_slot[(0, "modem")]
    for combo in itertools.islice(itertools.product(*(range(k) for k in table.shape)), 0,
                                  None, 97):
        state = dict(zip(slots, combo, strict=True))
        busy = any(state[m] // net.machine_info[m].valuations == 1
                   for m in range(len(net.machines)))
        assert bool(table[combo]) == (busy or state[res] == m01 + 1), combo


def test_an_instance_past_the_table_cap_is_refused_where_it_is_declared(tmp_path, capsys):
    """An unsplit instance over the twelve links of the complete graph of 4 would need a table
    of 6^12 entries: refused with the invariant's line and column and what to do (exit 2)."""
    code, _, err = run(tmp_path, '  a: "any(link(i, j) == Busy for i in vehicles '
                       'for j in neighbours(i))"\n', "-n", "4", "-t", "complete", capsys=capsys)
    assert code == 2
    assert "p.yaml:18:7: error: on this topology: one instance reads 12 state slots " \
        "(2,176,782,336 combinations, at most 4,194,304 can be tabled)" in err, err
    assert "split it with all(... for i in vehicles) so each instance reads fewer machines, " \
        "or check without the invariants (-p deadlock,livelock)" in err


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_instances_too_large_to_table_are_evaluated_directly(data):
    """With no room for any table, every instance is evaluated state by state (what the
    simulator's monitor does for acs.yaml on a complete graph of 12): the same verdict as the
    oracle in every reachable state, while the checks that read tables refuse the network."""
    text = data.draw(protocol_yaml())
    spec, n, _ = data.draw(topologies())
    base, _ = parse_protocol_text(text, "gen.yaml")
    invs = data.draw(st.lists(invariant(base), min_size=1, max_size=2))
    protocol, _ = parse_protocol_text(with_invariants(text, [t for t, _ in invs]), "gen.yaml")
    saved, invariants_module.MAX_TABLE = invariants_module.MAX_TABLE, 0
    try:
        net = compile_network(protocol, build_topology(spec, n))
    except SpecError:
        return  # a vehicle id that is not a neighbour
    finally:
        invariants_module.MAX_TABLE = saved
    assert net.direct_conjuncts and not net.conjuncts and net.invariant_errors
    depth = reachable(net)
    if depth is None:
        return
    for s in depth:
        expected = all(f(net, s) for _, f in invs)
        assert (net.broken_invariant(s) is None) == expected, (text, [t for t, _ in invs])
    with pytest.raises(SpecError, match="can be tabled"):
        check_network(net, properties=("deadlock", "invariants"))
