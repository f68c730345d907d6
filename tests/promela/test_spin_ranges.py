"""Values past a byte in the Promela export: SPIN must agree where a byte would wrap round.

Clocks, control states, enum values, resource owners and rendezvous receive ids were all
exported as `byte`: a timeout of 256 ticks, a template of 300 states or an enum of 300 values
wrapped round and SPIN's verdict silently differed from fsmspec's (a deadlock missed, an
assertion violated that fsmspec does not see). `fsmspec.output.promela.ctype` picks the type.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.output.promela import export_promela
from tests.promela.test_spin import ours, pytestmark, spin, verdict  # noqa: F401

STATES = 300


def _chain() -> str:
    """A machine that walks S0 .. S299 then rests in End; S299 is a violation to reach."""
    steps = "\n".join(f"      - {{from: S{k}, to: S{k + 1}}}" for k in range(STATES - 1))
    states = "\n".join(f"      S{k}: {{{'initial: true' if k == 0 else ''}}}"
                       for k in range(STATES))
    return (f"protocol: chain\nsignals: []\ntemplates:\n  v:\n    states:\n{states}\n"
            f"      End: {{end: true}}\n    transitions:\n{steps}\n"
            f"      - {{from: S{STATES - 1}, to: End}}\n"
            f"invariants:\n  never_last: \"v(0) != S{STATES - 1}\"\n")


def _enum() -> str:
    """e0 -> e299 -> (stays); e43 -> e1 would be taken where e299 wraps round to e43."""
    values = ", ".join(f"e{k}" for k in range(STATES))
    return ("protocol: en\nsignals: []\ntemplates:\n  v:\n    variables:\n"
            f"      m: {{type: enum, values: [{values}], init: e0}}\n"
            "    states:\n      A: {initial: true, end: true}\n    transitions:\n"
            f"      - {{from: A, to: A, guard: m == e0, do: [{{set: {{m: e{STATES - 1}}}}}]}}\n"
            "      - {from: A, to: A, guard: m == e43, do: [{set: {m: e1}}]}\n"
            "invariants:\n  never_e1: \"v(0).m != 'e1'\"\n")


def _timeout(ticks: int) -> str:
    return ("protocol: bt\ntime: {tick: 1}\nsignals: []\ntemplates:\n  v:\n    states:\n"
            f"      Wait: {{initial: true, timeout: {ticks}}}\n      Stuck: {{}}\n"
            "    transitions:\n      - {from: Wait, to: Stuck, on: timeout}\n")


@pytest.mark.parametrize("name,text,time,expected", [
    ("300 control states", _chain(), "untimed", "violation"),
    ("an enum of 300 values", _enum(), "untimed", "holds"),
    ("a timeout of 256 ticks", _timeout(256), "discrete", "deadlock"),
    ("a timeout of 70,000 ticks", _timeout(70_000), "discrete", "deadlock"),
])
def test_spin_agrees_past_a_byte(tmp_path: Path, name, text, time, expected) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8")
    net = compile_network(load_protocol(path), build_topology("line", 1), time)
    mine = ours(net, cap=100_000)
    assert mine is not None and verdict(mine[0]) == expected
    theirs = spin(export_promela(net))
    assert verdict(theirs[0]) == expected, name
    if expected != "violation":  # after a failed assertion SPIN goes on (test_spin_invariants)
        assert theirs[1] == mine[1], f"{name}: SPIN stored {theirs[1]}, fsmspec {mine[1]}"
