"""Checking a protocol on a topology: the bridge between the compiled network and `verify`."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import networkx as nx

from fsmspec.checks.coverage import Coverage
from fsmspec.checks.safety import explore_network
from fsmspec.lang.model import Protocol
from fsmspec.output.trace import Trace, label_trace
from fsmspec.semantics.network import Network, compile_network, require_machines
from verify import Limits, Stats, explore

if TYPE_CHECKING:
    from fsmspec.checks.compose.safety import CompositionReport
    from fsmspec.checks.symmetry.safety import SymmetryReport

PROPERTIES = ("deadlock", "invariants", "livelock")
SAFETY = ("deadlock", "invariants")  # checked together, in one breadth-first search
ENGINES = ("auto", "compiled", "python")
# States a depth-first probe stores before the breadth-first search (`check_network`): SPIN's
# depth-first search met the deadlock of every deadlocking example within 107 stored states
# (N = 2..8), and this many take 0.02-0.05 s (acs.yaml: ring of 4, complete graph of 8).
PROBE_STATES = 1 << 16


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
    # a violation: whether its counterexample is a shortest one (breadth-first), and, when a
    # breadth-first search stopped at a limit after a depth-first probe had found it, the
    # length every counterexample has at least (the depth the search had checked completely)
    shortest: bool = True
    at_least: int | None = None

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
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    if invariants:
        net.require_invariants()
    if compositional:
        if symmetry:
            raise ValueError("choose symmetry or compositional, not both")
        from fsmspec.checks.compose.safety import check_compositional

        return check_compositional(net, properties, limits, progress, coverage)
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if search == "dfs" and (symmetry or not compiled):
        raise ValueError("the depth-first search runs on the compiled engine, unreduced")
    if symmetry:
        from fsmspec.checks.symmetry.safety import check_reduced  # it builds on this module

        return check_reduced(net, limits, progress, engine, properties, coverage)
    cover = Coverage(net, coverage)
    if not compiled:
        result = explore([net.initial_state], net.successor_states,
                         is_deadlock=(lambda s: not net.is_valid_end(s)) if deadlocks
                         else (lambda s: False),
                         violation=lambda s: net.violation(s, invariants),
                         limits=limits or Limits(), progress=progress, visit=cover.visit)
        return _report(net, result, properties, search, cover)

    def run(started: float | None = None,
            progress: Callable[[Stats], None] | None = progress) -> CheckReport:
        result = explore_network(net, limits or Limits(), progress, deadlocks=deadlocks,
                                 invariants=invariants, search=search, on_stop=cover.keep,
                                 started=started)
        return _report(net, result, properties, search, cover)

    return probed(net, limits, deadlocks, invariants, properties, progress, run) \
        if search == "bfs" \
        else run()


def probed(net: Network, limits: Limits | None, deadlocks: bool, invariants: bool,
           properties: tuple[str, ...], progress: Callable[[Stats], None] | None,
           search: Callable[[float, Callable[[Stats], None] | None], CheckReport]
           ) -> CheckReport:
    """The breadth-first check `search(started, progress)` after the depth-first `probe`: its
    time counts from the probe's start (a time limit covers both), and should it stop at a
    limit first, the probe's violation is the verdict, with `at_least` the depth it had checked
    completely (no counterexample is shorter; reduced, the representatives' depth, which is
    their orbits': the group preserves steps and invariants). While it runs, the progress
    statistics carry the probe's violation as their `note`, so that whoever watches knows
    there is one to keep."""
    started = time.perf_counter()
    found = probe(net, limits, deadlocks, invariants, properties)
    if found.limit == "interrupted":
        return found
    noted = progress
    if progress is not None and found.verdict == "violated":
        def noted(stats: Stats, note: str = known_note(found)) -> None:
            progress(replace(stats, note=note))
    report = search(started, noted)
    if found.verdict == "violated" and report.verdict == "inconclusive":
        return replace(found, stats=report.stats, limit=report.limit, symmetry=report.symmetry,
                       at_least=report.stats.depth)
    return report


def known_note(found: CheckReport) -> str:
    """The progress line's word on a violation the probe found: the breadth-first search looks
    for a shortest one, and stopping it keeps this one."""
    what = {"deadlock": "a deadlock", "invariant": "a broken invariant"}.get(found.kind,
                                                                           "a violation")
    return f"{what} of {len(found.trace)} steps found depth-first (Ctrl-C keeps it)"


def probe(net: Network, limits: Limits | None, deadlocks: bool, invariants: bool,
          properties: tuple[str, ...]) -> CheckReport:
    """A depth-first search (unreduced) of at most PROBE_STATES states: a deep violation is
    often met after a few (where the breadth-first search must first store every state closer
    to the initial one), and is kept should the breadth-first search stop at a limit."""
    result = explore_network(net, probe_limits(limits, PROBE_STATES), deadlocks=deadlocks,
                             invariants=invariants, search="dfs")
    return _report(net, result, properties, "dfs", Coverage(net))


def probe_limits(limits: Limits | None, states: int) -> Limits:
    """A probe's limits: the check's, with at most `states` states (fewer if it asks)."""
    limits = limits or Limits()
    return replace(limits, max_states=states if limits.max_states is None
                   else min(states, limits.max_states))


def _report(net: Network, result, properties, search: str, cover: Coverage) -> CheckReport:
    """The report of a search's `result`, its trace labelled."""
    trace = label_trace(net, result.trace) if result.trace else None
    kind = violation_kind(net, result.kind, result.trace)
    return CheckReport(net, result.verdict, kind, result.reason, trace, result.stats,
                       result.limit, tuple(p for p in SAFETY if p in properties),
                       shortest=search == "bfs", **cover.fields(result.verdict))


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
