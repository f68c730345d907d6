"""Cross-check the export of invariants against SPIN: random invariants on random protocols.

The export asserts the conjunction of the invariants in a monitor process that waits at an end
label (fsmspec/output/promela.py), so
SPIN's "assertion violated" must appear exactly when some reachable
state breaks an invariant or has a semantic error, and when nothing is violated SPIN gives the
same deadlock verdict and stores as many states as the checker reaches (the monitor's location
never changes).
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fsmspec import parse_protocol_text
from fsmspec.output.promela import export_promela
from tests.fsmspec.strategies import generated_network, protocol_yaml, topologies
from tests.fsmspec.test_invariants import BASE, invariant, with_invariants
from tests.promela.test_spin import JOBS, SPIN_BATCHES, ours, pytestmark, spin, verdict

__all__ = ["pytestmark"]
BATCH = 20
CHECKED: list[str] = []


@settings(SPIN_BATCHES, max_examples=6)
@given(st.data())
def test_random_invariants_agree_with_spin(data):
    models = []
    for _ in range(BATCH):
        text = data.draw(protocol_yaml())
        spec, n, _ = data.draw(topologies())
        base, _ = parse_protocol_text(text, "gen.yaml")
        invs = data.draw(st.lists(invariant(base), min_size=1, max_size=2))
        full = with_invariants(text, [t for t, _ in invs])
        net = generated_network(full, spec, n)
        if net is None:
            continue
        mine = ours(net, cap=3000)
        if mine is not None:
            models.append((full, spec, n, mine, export_promela(net)))
    with ThreadPoolExecutor(JOBS) as pool:
        results = list(pool.map(lambda m: spin(m[4], "-O0"), models))
    for (text, spec, n, mine, _), theirs in zip(models, results, strict=True):
        where = f"{spec} N={n}\n{text}"
        # after a failed assertion SPIN goes on from the monitor's next location, where a
        # stuck state is an invalid end state: compare deadlocks only when nothing failed
        assert ("violation" in theirs[0]) == ("violation" in mine[0]), f"differ: {where}"
        if "violation" not in mine[0]:
            assert verdict(theirs[0]) == verdict(mine[0]), f"verdicts differ: {where}"
            assert theirs[1] == mine[1], f"SPIN {theirs[1]} vs fsmspec {mine[1]}: {where}"
        CHECKED.append(verdict(mine[0]))


# run, and its models counted, by
# test_enough_invariants_were_cross_checked; not a test itself
# (derandomize draws the examples from its name and source, kept as they were)
test_random_invariants_agree_with_spin.__test__ = False


@pytest.mark.slow
def test_enough_invariants_were_cross_checked():
    CHECKED.clear()
    test_random_invariants_agree_with_spin()
    assert len(CHECKED) >= 100, f"only {len(CHECKED)} random invariants cross-checked"
    assert sum("violation" in v for v in CHECKED) >= 20, "too few violated invariants drawn"
    assert sum("violation" not in v for v in CHECKED) >= 20, "too few holding invariants drawn"


ARITH = """\
protocol: arith
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  T0:
    per: vehicle
    variables:
      x: {type: int, min: 0, max: 2, init: 2}
    states:
      S0: {initial: true, end: true}
      S1: {end: true}
    transitions:
      - {from: S0, to: S1, on: internal, do: [{set: {x: "x - 1"}}]}
      - {from: S1, to: S0, on: internal, guard: "x >= 1"}
"""


@pytest.mark.parametrize("inv,expected", [
    # regression: -T0(i).x and T0(i).x // -3 went to the guard translator, which cannot read
    # machines (ValueError from the export)
    ("all(-(T0(i).x // -3) + (T0(i).x % 2) >= 0 for i in vehicles)", "holds"),
    ("all((-T0(i).x if T0(i) == S1 else 2) > -1 for i in vehicles)", "violation"),
    # regression: a control state compared with 'a if c else b' of machines was looked up as
    # an enum value (KeyError from the export)
    ("all((T0(i) if T0(i).x == 2 else T0(i)) != S1 for i in vehicles)", "violation"),
    ("all((T0(i) if T0(i).x == 2 else T0(i)) in (S0, S1) for i in vehicles)", "holds"),
    ("all(S0 != (T0(0) if T0(i).x == 2 else T0(1)) for i in vehicles)", "violation"),
    ("sum(T0(i).x for i in vehicles) >= 4", "violation"),
])
def test_invariants_over_machine_reads_in_expressions_are_exported(inv, expected):
    """Machine reads inside arithmetic and conditional expressions: the export translates
    them, and SPIN's verdict is ours."""
    net = generated_network(with_invariants(ARITH, [inv]), "line", 2)
    mine, theirs = ours(net), spin(export_promela(net), "-O0")
    assert verdict(mine[0]) == verdict(theirs[0]) == expected, (inv, mine, theirs)


@pytest.mark.parametrize("inv", [
    "all(queued(acoustic, i, j) + queued(acoustic, j, i) <= 1 for i in vehicles "
    "for j in neighbours(i))",
    "sum(owns(link(i, j), modem) for i in vehicles for j in neighbours(i)) <= N",
    "all((1 if owns(link(i, j), modem) else 0) <= 1 for i in vehicles for j in neighbours(i))",
    "not any(link(i, j) == Busy and link(j, i) == Busy for i in vehicles for j in neighbours(i))",
    "all(sum(link(i, j) == Busy for j in neighbours(i)) * 2 <= 2 for i in vehicles)",
    "all((queued(acoustic, i, j) if link(i, j) == Idle else 0) < 1 for i in vehicles "
    "for j in neighbours(i))",
    "all(-queued(acoustic, i, j) > -2 for i in vehicles for j in neighbours(i))",
    "all((link(i, j) == Busy) == owns(link(i, j), modem) for i in vehicles "
    "for j in neighbours(i))",
    "sum(1 for i in vehicles) == N",
])
def test_invariant_shapes_agree_with_spin_on_a_ring(inv):
    """Queues, resources and counts inside arithmetic, conditionals and comparisons of
    booleans, on the ring of 3: SPIN's verdict is ours, and so is its state count when the
    invariant holds."""
    net = generated_network(BASE + f"  a: {json.dumps(inv)}\n", "ring", 3)  # after 'invariants:'
    mine, theirs = ours(net), spin(export_promela(net), "-O0")
    assert verdict(mine[0]) == verdict(theirs[0]), (inv, mine, theirs)
    if "violation" not in mine[0]:
        assert mine[1] == theirs[1], (inv, mine, theirs)
