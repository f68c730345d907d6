"""Cross-check the Promela export against SPIN: same verdicts, same number of states.

For each model: `spin -o2 -a`, `gcc -DNOREDUCE -DSAFETY -DMEMLIM=1024`, `./pan -m100000 -c0`
(the search does not stop at errors). SPIN's errors ("invalid end state", "assertion
violated") must be exactly the kinds of error states of a full exploration of the compiled
network (deadlock: no successor, not all machines at end, no violation enabled; violation:
`net.violation`), and SPIN's "states, stored" must equal the number of reachable states
(offset 0, see fsmspec/output/promela.py).
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fsmspec import (
    build_topology,
    check_safety,
    compile_network,
    load_protocol,
)
from fsmspec.output.promela import export_promela
from tests.fsmspec.strategies import generated_network, protocol_yaml, topologies
from tests.tools import needs

pytestmark = needs("spin", "gcc", reason="SPIN (apt-get install spin) and gcc are needed to "
                   "cross-check the Promela export")

EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "protocols").glob("*.yaml"))
# SPIN runs in parallel, one per core this test process has to itself (pytest -n gives each
# worker its share: more would oversubscribe the cores and let a pan run past its timeout)
JOBS = max((os.cpu_count() or 1) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")), 1)


def ours(net, cap: int = 200_000):
    """(error kinds, reachable state count) of a full exploration, or None beyond `cap`."""
    seen = {net.initial_state}
    todo = [net.initial_state]
    kinds = set()
    while todo:
        s = todo.pop()
        bad = net.violation(s) is not None
        if bad:
            kinds.add("violation")
        succ = net.successor_states(s)
        if not succ and not bad and not net.is_valid_end(s):
            kinds.add("deadlock")
        for t in succ:
            if t not in seen:
                seen.add(t)
                todo.append(t)
                if len(seen) > cap:
                    return None
    return kinds, len(seen)


def spin(text: str, opt: str = "-O2") -> tuple[set[str], int]:
    """(error kinds, states stored) of SPIN's exhaustive search of a Promela model."""
    with tempfile.TemporaryDirectory() as d:
        Path(d, "model.pml").write_text(text, encoding="utf-8")
        run = lambda *cmd: subprocess.run(cmd, cwd=d, capture_output=True, text=True,  # noqa: E731
                                          check=True, timeout=120).stdout
        run("spin", "-o2", "-a", "model.pml")  # -o2: keep write-only variables in the state
        run("gcc", opt, "-DNOREDUCE", "-DSAFETY", "-DMEMLIM=1024", "-o", "pan", "pan.c")
        out = run("./pan", "-m100000", "-c0")
    assert "max search depth too small" not in out, out
    kinds = set()
    if re.search(r"^pan:\d+: invalid end state", out, re.M):
        kinds.add("deadlock")
    if re.search(r"^pan:\d+: assertion violated", out, re.M):
        kinds.add("violation")
    stored = int(re.search(r"(\d+) states, stored", out).group(1))
    return kinds, stored


def verdict(kinds: set[str]) -> str:
    return "holds" if not kinds else "/".join(sorted(kinds))


def cross_check(protocol, graph, opt: str = "-O2") -> str:
    net = compile_network(protocol, graph)
    mine = ours(net)
    assert mine is not None
    theirs = spin(export_promela(net), opt)
    assert verdict(theirs[0]) == verdict(mine[0]), "SPIN's verdict differs"
    assert theirs[1] == mine[1], f"SPIN stored {theirs[1]} states, fsmspec reaches {mine[1]}"
    report = check_safety(protocol, graph)  # the checker's first error is one of them
    assert (report.verdict == "holds") == (not mine[0])
    if report.verdict == "violated":
        assert report.kind in mine[0]
    return verdict(mine[0])


CASES = [(p, "line", n) for p in EXAMPLES for n in (2, 3)]


@pytest.mark.parametrize("path,topo,n", CASES, ids=lambda x: getattr(x, "stem", str(x)))
def test_examples_agree_with_spin(path, topo, n):
    cross_check(load_protocol(path), build_topology(topo, n))


BATCH = 25
CHECKED: list[str] = []
# the random cross-checks: batches of BATCH models, SPIN runs in parallel; fixed draws, and no
# shrinking (shrinking a batch of 25 models takes too long)
SPIN_BATCHES = settings(max_examples=10, deadline=None, derandomize=True, database=None,
                        phases=[Phase.generate],
                        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@SPIN_BATCHES
@given(st.lists(st.tuples(protocol_yaml(), topologies()), min_size=BATCH, max_size=BATCH))
def test_random_protocols_agree_with_spin(cases):
    models = []
    for text, (spec, n, _) in cases:
        net = generated_network(text, spec, n)
        if net is None:
            continue
        mine = ours(net, cap=3000)
        if mine is not None:
            models.append((text, spec, n, mine, export_promela(net)))
    with ThreadPoolExecutor(JOBS) as pool:
        results = list(pool.map(lambda m: spin(m[4], "-O0"), models))
    for (text, spec, n, mine, _), theirs in zip(models, results, strict=True):
        where = f"{spec} N={n}\n{text}"
        assert verdict(theirs[0]) == verdict(mine[0]), f"verdicts differ: {where}"
        assert theirs[1] == mine[1], f"SPIN {theirs[1]} vs fsmspec {mine[1]} states: {where}"
        CHECKED.append(verdict(mine[0]))


# run, and its models counted, by
# test_enough_random_protocols_were_checked; not a test itself
# (derandomize draws the examples from its name and source, kept as they were)
test_random_protocols_agree_with_spin.__test__ = False


@pytest.mark.slow
def test_enough_random_protocols_were_checked():
    CHECKED.clear()
    test_random_protocols_agree_with_spin()
    assert len(CHECKED) >= 200, f"only {len(CHECKED)} random protocols cross-checked"


@pytest.mark.parametrize("name,topo,n", [("acs_naive", "complete", 7), ("acs", "complete", 8),
                                         ("scs", "ring", 12), ("ranging", "complete", 3)])
@pytest.mark.parametrize("livelock", [False, True])
def test_pan_flags_give_room_for_the_state_vector(name, topo, n, livelock):
    """Regression: past ~40 processes the state vector outgrew pan's default VECTORSZ (1,024
    bytes); pan stopped at depth 0 with "errors: 1" and "0 states", which the benchmark read as
    "holds" (acs_naive on the complete graph of 7). `pan_flags` sizes VECTORSZ from the model,
    and the vector pan reports fits it."""
    from fsmspec.output.promela import pan_flags
    net = compile_network(load_protocol(EXAMPLES[0].parent / f"{name}.yaml"),
                          build_topology(topo, n))
    text = export_promela(net, livelock=livelock)
    flags = pan_flags(text, livelock)
    with tempfile.TemporaryDirectory() as d:
        Path(d, "model.pml").write_text(text, encoding="utf-8")
        run = lambda *cmd: subprocess.run(cmd, cwd=d, capture_output=True, text=True,  # noqa: E731
                                          check=True, timeout=120).stdout
        run("spin", "-o2", "-a", "model.pml")
        run("gcc", "-O0", *flags, "-DMEMLIM=512", "-o", "pan", "pan.c")
        out = run("./pan", "-m2", "-w10", *(["-l", "-f"] if livelock else []))
    assert "VECTORSZ too small" not in out, out
    vector = int(re.search(r"State-vector (\d+) byte", out).group(1))
    size = next((int(f.split("=")[1]) for f in flags if f.startswith("-DVECTORSZ=")), 1024)
    assert vector <= size
    assert vector > 1024 or size == 1024 or vector * 4 > size, "not more than 4x the need"
