"""Cross-check the discrete-time Promela export (`export_promela` of a network compiled with
`time="discrete"`) against SPIN: each clock is a byte, and a process `tick` advances them
when no urgent step is enabled (fsmspec/output/promela.py).

Safety: SPIN's errors and its "states, stored" (-DNOREDUCE) equal a full exploration's, on
every example with a `time:` section and on random timed protocols. Livelock: SPIN's weak
fairness covers the `tick` process as fsmspec's covers its time agent (a cycle on which time
could pass in every state but never does is no livelock), so SPIN finds a non-progress cycle
exactly when `check_livelock` finds a livelock.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.liveness import check_livelock
from fsmspec.output.promela import export_promela
from tests.fsmspec.strategies import generated_network, protocol_yaml, topologies
from tests.fsmspec.test_liveness import livelock_protocol_yaml
from tests.promela.test_spin import (  # pytestmark: skip without SPIN
    EXAMPLES,
    JOBS,
    SPIN_BATCHES,
    ours,
    pytestmark,  # noqa: F401
    spin,
    verdict,
)
from tests.promela.test_spin_livelock import spin_livelock
from verify import Limits

DOCS = Path(__file__).parents[2] / "docs" / "examples"
TIMED = [p for p in EXAMPLES if "\ntime:" in p.read_text(encoding="utf-8")]
CASES = [(p, "line", n) for p in TIMED for n in (2, 3)]


def test_the_examples_with_a_time_section_are_crosschecked():
    assert {p.stem for p in TIMED} >= {"acs", "scs", "acs_v1", "scs_v1", "ranging"}


@pytest.mark.parametrize("path,topo,n", CASES, ids=lambda x: getattr(x, "stem", str(x)))
def test_examples_agree_with_spin_under_discrete_time(path, topo, n):
    net = compile_network(load_protocol(path), build_topology(topo, n), "discrete")
    mine = ours(net, cap=500_000)
    assert mine is not None
    theirs = spin(export_promela(net))
    assert verdict(theirs[0]) == verdict(mine[0])
    assert theirs[1] == mine[1], f"SPIN stored {theirs[1]} states, fsmspec reaches {mine[1]}"


BATCH = 25
CHECKED: list[str] = []


@SPIN_BATCHES
@given(st.lists(st.tuples(protocol_yaml(timed=True), topologies()), min_size=BATCH,
                max_size=BATCH))
def test_random_timed_protocols_agree_with_spin(cases):
    models = []
    for text, (spec, n, _) in cases:
        net = generated_network(text, spec, n, "discrete")
        if net is None:
            continue
        mine = ours(net, cap=3000)
        if mine is not None:
            models.append((f"{spec} N={n}\n{text}", mine, export_promela(net)))
    with ThreadPoolExecutor(JOBS) as pool:
        results = list(pool.map(lambda m: spin(m[2], "-O0"), models))
    for (where, mine, _), theirs in zip(models, results, strict=True):
        assert verdict(theirs[0]) == verdict(mine[0]), f"verdicts differ: {where}"
        assert theirs[1] == mine[1], f"SPIN {theirs[1]} vs fsmspec {mine[1]} states: {where}"
        CHECKED.append(verdict(mine[0]))


# run, and its models counted, by
# test_enough_random_timed_protocols_were_checked; not a test itself
# (derandomize draws the examples from its name and source, kept as they were)
test_random_timed_protocols_agree_with_spin.__test__ = False


@pytest.mark.slow
def test_enough_random_timed_protocols_were_checked():
    CHECKED.clear()
    test_random_timed_protocols_agree_with_spin()
    assert len(CHECKED) >= 200, f"only {len(CHECKED)} random timed protocols cross-checked"
    assert 0.1 <= CHECKED.count("holds") / len(CHECKED) <= 0.9, CHECKED


LIVELOCK: list[tuple[str, bool]] = []


@SPIN_BATCHES
@given(st.lists(st.tuples(livelock_protocol_yaml(timed=True), topologies()), min_size=BATCH,
                max_size=BATCH))
def test_random_timed_livelocks_agree_with_spin(cases):
    models = []
    for text, (spec, n, _) in cases:
        net = generated_network(text, spec, n, "discrete")
        if net is None:
            continue
        report = check_livelock(net, Limits(max_states=3000))
        if not report.limit:  # every state searched (a livelock among 3,000 states of many
            # more would ask SPIN to search them all: millions, past its memory limit)
            models.append((f"{spec} N={n}\n{text}", report, export_promela(net, livelock=True)))
    with ThreadPoolExecutor(JOBS) as pool:
        theirs = list(pool.map(lambda m: spin_livelock(m[2]), models))
    for (where, report, _), found in zip(models, theirs, strict=True):
        assert (report.verdict == "violated") == found, \
            f"SPIN {'finds' if found else 'finds no'} non-progress cycle: {where}"
        LIVELOCK.append((report.verdict, found))


# run, and its models counted, by
# test_enough_random_timed_livelocks_were_checked; not a test itself
# (derandomize draws the examples from its name and source, kept as they were)
test_random_timed_livelocks_agree_with_spin.__test__ = False


@pytest.mark.slow
def test_enough_random_timed_livelocks_were_checked():
    LIVELOCK.clear()
    test_random_timed_livelocks_agree_with_spin()
    assert len(LIVELOCK) >= 200, f"only {len(LIVELOCK)} random timed protocols cross-checked"
    share = sum(found for _, found in LIVELOCK) / len(LIVELOCK)
    assert 0.15 <= share <= 0.85, f"SPIN finds a non-progress cycle in {share:.0%} of them"


LIVELOCK_CASES = [(p, n) for p in TIMED + [DOCS / "zeno.yaml", DOCS / "hold.yaml"]
                  for n in (2, 3)]


def test_example_livelocks_agree_with_spin_under_discrete_time():
    nets = [compile_network(load_protocol(p), build_topology("line", n), "discrete")
            for p, n in LIVELOCK_CASES]
    with ThreadPoolExecutor(JOBS) as pool:
        theirs = list(pool.map(lambda net: spin_livelock(export_promela(net, livelock=True),
                                                         "-O1" if net.n > 2 else "-O0"), nets))
    verdicts = {}
    for (p, n), net, found in zip(LIVELOCK_CASES, nets, theirs, strict=True):
        verdicts[p.stem, n] = check_livelock(net).verdict
        assert (verdicts[p.stem, n] == "violated") == found, f"{p.stem} line N={n}"
    assert verdicts["acs_v1", 2] == "violated" and verdicts["acs", 3] == "holds"


def test_a_cycle_on_which_time_never_passes_is_no_livelock():
    # zeno.yaml: the toggles flip forever while each waiter's 1-tick timer runs; a tick is
    # possible in every state of that cycle, so time (an agent of weak fairness) must pass,
    # the timers expire and the waiters reach Done: as SPIN's fairness over `tick` says
    net = compile_network(load_protocol(DOCS / "zeno.yaml"), build_topology("line", 2),
                          "discrete")
    assert check_livelock(net).verdict == "holds"
    assert not spin_livelock(export_promela(net, livelock=True))
