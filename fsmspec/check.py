"""Checking a protocol on a topology: the bridge between the compiled network and `verify`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import networkx as nx

from verify import Limits, Stats, explore

from .coverage import Coverage
from .fastcheck import explore_network
from .model import Protocol
from .network import Network, compile_network
from .trace import Trace, label_trace

if TYPE_CHECKING:
    from .compose import CompositionReport
    from .symcheck import SymmetryReport

PROPERTIES = ("deadlock", "invariants", "livelock")
SAFETY = ("deadlock", "invariants")  # checked together, in one breadth-first search
ENGINES = ("auto", "compiled", "python")


@dataclass(frozen=True)
class CheckReport:
    """The verdict of one check, with its counterexample (labelled) and statistics."""

    network: Network
    verdict: str  # "holds" | "violated" | "inconclusive"
    kind: str
    reason: str
    trace: Trace | None
    stats: Stats
    limit: str
    properties: tuple[str, ...] = SAFETY
    symmetry: SymmetryReport | None = None  # with symmetry reduction (fsmspec.symcheck)
    cycle_start: int | None = None  # livelock: the trace state where the cycle begins
    components: int | None = None  # livelock: strongly connected components examined
    composition: CompositionReport | None = None  # link by link (fsmspec.compose)
    # after a search that stored every reachable state: per template, the control states no
    # instance visits (fsmspec.coverage); None when not known (a search cut short; with
    # --compositional, those no link network visits)
    unreached: tuple[tuple[str, tuple[str, ...]], ...] | None = None
    # the same for transitions (indices in the template), when asked for (coverage=True)
    untaken: tuple[tuple[str, tuple[int, ...]], ...] | None = None

    @property
    def exit_code(self) -> int:
        return {"holds": 0, "violated": 1, "inconclusive": 3}[self.verdict]


def default_properties(protocol: Protocol) -> tuple[str, ...]:
    """What `fsmspec check` verifies when no --property is given: everything the file
    declares. Deadlocks always; the invariants if it declares any; livelock if it declares a
    progress state (a file that says what progress is asks whether it can be avoided forever)."""
    declares_progress = any(s.progress for t in protocol.templates for s in t.states)
    return (("deadlock",) + (("invariants",) if protocol.invariants else ())
            + (("livelock",) if declares_progress else ()))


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
    give the same report. kind of a violation: "deadlock", "invariant" or "violation".
    symmetry: explore one state per orbit of the vehicle permutations that preserve `net` and
    its invariants (`fsmspec.symcheck.check_reduced`). compositional: prove the properties
    link by link (`fsmspec.compose`; holds or inconclusive, or violated when a link's own path
    is a counterexample). search: "bfs" (shortest counterexamples) or "dfs" (depth-first, as
    SPIN; compiled engine, no symmetry; the counterexample need not be shortest). A search
    that holds reports the control states no reachable state visits (`unreached`) and, with
    `coverage`, the transitions no reachable step takes (`untaken`; one more pass over the
    states, `fsmspec.coverage`).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    unknown = set(properties) - set(SAFETY)
    if unknown:
        raise ValueError(f"check_network checks {SAFETY}, not {sorted(unknown)}")
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    if compositional:
        if symmetry:
            raise ValueError("choose symmetry or compositional, not both")
        from .compose import check_compositional

        return check_compositional(net, properties, limits, progress, coverage)
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if search == "dfs" and (symmetry or not compiled):
        raise ValueError("the depth-first search runs on the compiled engine, unreduced")
    if symmetry:
        from .symcheck import check_reduced  # it builds on this module

        return check_reduced(net, limits, progress, engine, properties, coverage)
    cover = Coverage(net, coverage)
    if compiled:
        result = explore_network(net, limits or Limits(), progress, deadlocks=deadlocks,
                                 invariants=invariants, search=search, on_stop=cover.keep)
    else:
        result = explore([net.initial_state], net.successor_states,
                         is_deadlock=(lambda s: not net.is_valid_end(s)) if deadlocks
                         else (lambda s: False),
                         violation=lambda s: net.violation(s, invariants),
                         limits=limits or Limits(), progress=progress, visit=cover.visit)
    trace = label_trace(net, result.trace) if result.trace else None
    kind = violation_kind(net, result.kind, result.trace)
    return CheckReport(net, result.verdict, kind, result.reason, trace, result.stats,
                       result.limit, tuple(p for p in SAFETY if p in properties),
                       **cover.fields(result.verdict))


def violation_kind(net: Network, kind: str, trace) -> str:
    """A "violation" whose final state has no semantic error is a broken invariant."""
    if kind == "violation" and net.semantic_error(trace[-1]) is None:
        return "invariant"
    return kind


def check(protocol: Protocol, graph: nx.Graph, limits: Limits | None = None,
          progress: Callable[[Stats], None] | None = None, engine: str = "auto",
          properties: tuple[str, ...] = SAFETY, time: str = "untimed",
          symmetry: bool = False, compositional: bool = False,
          search: str = "bfs", coverage: bool = False) -> CheckReport:
    """Compile `protocol` on `graph` under `time` ("untimed" or "discrete") and check it."""
    return check_network(compile_network(protocol, graph, time), limits, progress, engine,
                         properties, symmetry, compositional, search, coverage)
