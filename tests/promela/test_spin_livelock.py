"""Cross-check the livelock verdict against SPIN's weakly fair non-progress search.

Each model is exported with `export_promela(net, livelock=True)` (a loss passes a `progress`
label), compiled with `gcc -DNP -DNOREDUCE -DNFAIR=... -DMEMLIM=1024` and searched with
`./pan -l -f` (non-progress cycles, weak fairness). SPIN reports a non-progress cycle exactly when
`check_livelock` finds a livelock, on the shipped examples and on random protocols.
"""

from __future__ import annotations

import re
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.liveness import check_livelock
from fsmspec.output.promela import export_promela
from tests.fsmspec.strategies import generated_network, topologies
from tests.fsmspec.test_liveness import livelock_protocol_yaml
from tests.promela.test_spin import (  # pytestmark: skip without SPIN
    EXAMPLES,
    JOBS,
    SPIN_BATCHES,
    pytestmark,  # noqa: F401
)
from verify import Limits


def spin_livelock(text: str, opt: str = "-O0") -> bool:
    """Whether SPIN finds a weakly fair non-progress cycle in a Promela model."""
    procs = text.count("active proctype")
    with tempfile.TemporaryDirectory() as d:
        Path(d, "model.pml").write_text(text, encoding="utf-8")
        run = lambda *cmd: subprocess.run(cmd, cwd=d, capture_output=True, text=True,  # noqa: E731
                                          check=True, timeout=120).stdout
        run("spin", "-o2", "-a", "model.pml")
        run("gcc", opt, "-DNP", "-DNOREDUCE", f"-DNFAIR={procs + 3}", "-DMEMLIM=1024", "-o",
            "pan", "pan.c")
        out = run("./pan", "-m1000000", "-l", "-f")
    assert "max search depth too small" not in out and "too many processes" not in out, out
    assert "MEMLIM" not in out, out  # out of memory, SPIN says "errors: 0": no verdict
    errors = int(re.search(r"errors: (\d+)", out).group(1))
    assert errors == bool(re.search(r"^pan:\d+: non-progress cycle", out, re.M)), out
    return errors > 0


def test_livelock_export_differs_only_for_loss():
    net = compile_network(load_protocol(EXAMPLES[0]), build_topology("line", 2))
    assert export_promela(net, livelock=True) != export_promela(net)
    assert "progress_loss" in export_promela(net, livelock=True)
    assert "progress_loss" not in export_promela(net)


CASES = [(p, t, n) for p in EXAMPLES for t, n in (("line", 2), ("line", 3), ("ring", 3))]
CLASSIC = Path(__file__).resolve().parents[2] / "examples" / "protocols" / "classic"


@pytest.mark.parametrize("fairness", ["default", "weak"])
def test_weak_fairness_agrees_with_spin_on_the_alternating_bit(fairness):
    """A loss passes a progress label only by default: SPIN finds the endless losses the
    weakly fair check finds, and none where a loss is progress."""
    net = compile_network(load_protocol(CLASSIC / "alternating_bit.yaml"),
                          build_topology(str(CLASSIC / "pair.yaml"), None))
    ours = check_livelock(net, fairness=fairness).verdict == "violated"
    assert ours == (fairness == "weak")
    assert spin_livelock(export_promela(net, livelock=True, fairness=fairness)) == ours


@pytest.mark.slow
def test_examples_agree_with_spin():
    nets = [compile_network(load_protocol(p), build_topology(t, n)) for p, t, n in CASES]
    with ThreadPoolExecutor(JOBS) as pool:
        theirs = list(pool.map(lambda net: spin_livelock(export_promela(net, livelock=True),
                                                         "-O1" if net.n > 2 else "-O0"), nets))
    for (p, t, n), net, spin in zip(CASES, nets, theirs, strict=True):
        assert (check_livelock(net).verdict == "violated") == spin, f"{p.stem} {t} N={n}"


BATCH = 25
VERDICTS: list[str] = []


@SPIN_BATCHES
@given(st.lists(st.tuples(livelock_protocol_yaml(), topologies(),
                          st.sampled_from(["default", "default", "weak"])),
                min_size=BATCH, max_size=BATCH))
def test_random_protocols_agree_with_spin(cases):
    models = []
    for text, (spec, n, _), fairness in cases:
        net = generated_network(text, spec, n)
        if net is None:
            continue
        report = check_livelock(net, Limits(max_states=3000), fairness=fairness)
        if report.verdict != "inconclusive":
            models.append((f"{spec} N={n} fairness {fairness}\n{text}", report.verdict,
                           export_promela(net, livelock=True, fairness=fairness)))
    with ThreadPoolExecutor(JOBS) as pool:
        theirs = list(pool.map(lambda m: spin_livelock(m[2]), models))
    for (where, verdict, _), spin in zip(models, theirs, strict=True):
        assert (verdict == "violated") == spin, f"SPIN {'finds' if spin else 'finds no'} " \
            f"non-progress cycle: {where}"
        VERDICTS.append(verdict)


# run, and its models counted, by
# test_enough_random_protocols_of_both_verdicts; not a test itself
# (derandomize draws the examples from its name and source, kept as they were)
test_random_protocols_agree_with_spin.__test__ = False


@pytest.mark.slow
def test_enough_random_protocols_of_both_verdicts():
    VERDICTS.clear()
    test_random_protocols_agree_with_spin()
    assert len(VERDICTS) >= 200, f"only {len(VERDICTS)} random protocols cross-checked"
    share = VERDICTS.count("violated") / len(VERDICTS)
    print(f"livelock in {share:.0%} of {len(VERDICTS)} random protocols")
    assert 0.15 <= share <= 0.85, f"livelock in {share:.0%} of the random protocols"
