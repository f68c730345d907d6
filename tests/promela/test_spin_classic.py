"""The classic protocols of examples/protocols/classic/ against SPIN: the verdict and the
number of reachable states of the Promela export agree with fsmspec's, and the verdicts are
those docs/classic.md states (parameters, attributes and computed endpoints included)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsmspec import build_topology, load_protocol, parse_protocol_text
from tests.promela.test_spin import (
    cross_check,
    pytestmark,  # noqa: F401  (skip without SPIN)
)

CLASSIC = Path(__file__).resolve().parents[2] / "examples" / "protocols" / "classic"

# (file, topology, N, parameters, verdict)
CASES = [
    ("token_ring", "ring", 3, {}, "holds"),
    ("token_ring", "ring", 5, {"LAPS": 3}, "holds"),
    ("alternating_bit", "pair.yaml", None, {}, "holds"),
    ("two_phase_commit", "star_coordinator.yaml", None, {}, "holds"),
    ("flooding", "ring", 4, {}, "holds"),
    ("flooding", "complete", 4, {"SOURCE": 2}, "holds"),
    ("flooding", "0-1,2-3", 4, {}, "deadlock"),
]


@pytest.mark.parametrize("name,topo,n,params,expected", CASES,
                         ids=[f"{c[0]}-{c[1]}-{c[2]}-{c[3]}" for c in CASES])
def test_classic_protocols_agree_with_spin(name, topo, n, params, expected):
    spec = str(CLASSIC / topo) if topo.endswith(".yaml") else topo
    protocol = load_protocol(CLASSIC / f"{name}.yaml", params)
    assert cross_check(protocol, build_topology(spec, n)) == expected


BURST = """\
signals: [m]
channels:
  c: {kind: fifo, capacity: CAP}
params:
  CAP: 200
templates:
  link:
    per: link
    variables:
      sent: {type: int, min: 0, max: 255}
    states:
      Send: {initial: true, end: true}
    transitions:
      - {from: Send, to: Send, guard: sent < CAP, do: [{send: m}, {set: {sent: sent + 1}}]}
"""


def test_a_queue_of_200_messages_agrees_with_spin():
    """SPIN's channels hold up to 255 messages, and so do fsmspec's: a burst that fills one."""
    protocol, _ = parse_protocol_text(BURST)
    assert cross_check(protocol, build_topology("line", 2)) == "holds"
