"""What the livelock check found in the shipped ACS and SCS, and that the fixed designs hold.

acs_v1.yaml / scs_v1.yaml (the previous designs) livelock under discrete
time (a stale cancel makes a waiting vehicle drop its own request; a request made while the modem
is busy lets the peer's Serve timer expire first); acs.yaml / scs.yaml fix both (README,
"Invariants, livelocks, time and symmetry").
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fsmspec import build_topology, check_safety, parse_protocol_text
from fsmspec.checks.liveness import check_livelock
from fsmspec.semantics.network import compile_network

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"


@pytest.mark.parametrize("name", ["acs_v1", "scs_v1"])
def test_the_previous_designs_livelock_under_discrete_time(name):
    protocol, _ = parse_protocol_text((EXAMPLES / f"{name}.yaml").read_text(), f"{name}.yaml")
    graph = build_topology("line", 2)
    assert check_safety(protocol, graph, time="discrete").verdict == "holds"  # deadlock, invariants
    report = check_livelock(compile_network(protocol, graph, "discrete"))
    assert report.verdict == "violated" and report.kind == "livelock"


@pytest.mark.parametrize("name", ["acs", "scs"])
@pytest.mark.parametrize("topo,n", [("line", 2), ("line", 3)])
def test_the_fixed_designs_hold_everything_under_discrete_time(name, topo, n):
    protocol, _ = parse_protocol_text((EXAMPLES / f"{name}.yaml").read_text(), f"{name}.yaml")
    graph = build_topology(topo, n)
    assert check_safety(protocol, graph, time="discrete").verdict == "holds"
    assert check_livelock(compile_network(protocol, graph, "discrete")).verdict == "holds"
