"""Checking a protocol on a topology: one entry point for every search the checker has."""

from __future__ import annotations

from collections.abc import Callable

import networkx as nx

from fsmspec.checks.compose.safety import check_compositional
from fsmspec.checks.report import SAFETY, CheckReport
from fsmspec.checks.symmetry.safety import check_reduced
from fsmspec.checks.unreduced import check_unreduced
from fsmspec.lang.model import Protocol
from fsmspec.semantics.network import Network, compile_network, require_machines
from verify import Limits, Stats

ENGINES = ("auto", "compiled", "python")


def check_network(net: Network, limits: Limits | None = None,
                  progress: Callable[[Stats], None] | None = None,
                  engine: str = "auto",
                  properties: tuple[str, ...] = SAFETY, symmetry: bool = False,
                  compositional: bool = False, search: str = "bfs",
                  coverage: bool = False) -> CheckReport:
    """Explore `net` exhaustively for deadlocks, declared invariants and semantic errors.

    properties: which of "deadlock" and "invariants" to report (semantic errors such as an
    out-of-range assignment are always reported). engine: "compiled" (`fsmspec.fastcheck`,
    needs states that are bytes), "python" (`verify.explore` over `Network.successor_states`),
    or "auto": compiled when it can be. Both explore the same states in the same order and
    give the same report (but for the compiled check's depth-first probe, below). kind of a
    violation: "deadlock", "invariant" or "violation".
    symmetry: explore one state per orbit of the vehicle permutations that preserve `net` and
    its invariants (`fsmspec.symcheck.check_reduced`). compositional: prove the properties
    link by link (`fsmspec.compose`; holds or inconclusive, or violated when a link's own path
    is a counterexample). search: "bfs" (shortest counterexamples) or "dfs" (depth-first, as
    SPIN; compiled engine, no symmetry; the counterexample need not be shortest). Before a
    compiled breadth-first search (reduced too) a depth-first probe stores up to PROBE_STATES
    states (`probed`): when it finds a violation and the breadth-first search then stops at a
    limit (or Ctrl-C), the verdict is that violation (`shortest` False; `at_least`, the length
    every counterexample has at least), not inconclusive. A search that holds reports the control
    states no reachable state visits (`unreached`) and, with `coverage`, the transitions no
    reachable step takes (`untaken`; one more pass over the states, `fsmspec.coverage`).
    """
    require_machines(net.protocol, net.graph)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    unknown = set(properties) - set(SAFETY)
    if unknown:
        raise ValueError(f"check_network checks {SAFETY}, not {sorted(unknown)}")
    if "invariants" in properties:
        net.require_invariants()
    if compositional:
        if symmetry:
            raise ValueError("choose symmetry or compositional, not both")
        return check_compositional(net, properties, limits, progress, coverage)
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if search == "dfs" and (symmetry or not compiled):
        raise ValueError("the depth-first search runs on the compiled engine, unreduced")
    if symmetry:
        return check_reduced(net, limits, progress, engine, properties, coverage)
    return check_unreduced(net, limits, progress, compiled, properties, search, coverage)


def check(protocol: Protocol, graph: nx.Graph, limits: Limits | None = None,
          progress: Callable[[Stats], None] | None = None, engine: str = "auto",
          properties: tuple[str, ...] = SAFETY, time: str = "untimed",
          symmetry: bool = False, compositional: bool = False,
          search: str = "bfs", coverage: bool = False) -> CheckReport:
    """Compile `protocol` on `graph` under `time` ("untimed" or "discrete") and check it."""
    return check_network(compile_network(protocol, graph, time), limits, progress, engine,
                         properties, symmetry, compositional, search, coverage)
