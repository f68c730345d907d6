"""The safety check of the full network (no reduction): the Python engine over the network's
successor function, or the compiled one, whose breadth-first search follows a depth-first probe
that keeps a deep violation should the breadth-first search stop at a limit."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

from fsmspec.checks.coverage import Coverage
from fsmspec.checks.report import CheckReport, safety_report
from fsmspec.checks.safety import explore_network
from fsmspec.semantics.network import Network
from verify import Limits, Stats, explore

# States a depth-first probe stores before the breadth-first search (`check_network`): SPIN's
# depth-first search met the deadlock of every deadlocking example within 107 stored states
# (N = 2..8), and this many take 0.02-0.05 s (acs.yaml: ring of 4, complete graph of 8).
PROBE_STATES = 1 << 16


def check_unreduced(net: Network, limits: Limits | None,
                    progress: Callable[[Stats], None] | None, compiled: bool,
                    properties: tuple[str, ...], search: str, coverage: bool) -> CheckReport:
    """Deadlocks and invariants (as `properties` asks) over every reachable state of `net`:
    compiled or not, breadth-first after a probe (search "bfs") or depth-first ("dfs")."""
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    cover = Coverage(net, coverage)
    if not compiled:
        result = explore([net.initial_state], net.successor_states,
                         is_deadlock=(lambda s: not net.is_valid_end(s)) if deadlocks
                         else (lambda s: False),
                         violation=lambda s: net.violation(s, invariants),
                         limits=limits or Limits(), progress=progress, visit=cover.visit)
        return safety_report(net, result, properties, search, cover)

    def run(started: float | None = None,
            progress: Callable[[Stats], None] | None = progress) -> CheckReport:
        result = explore_network(net, limits or Limits(), progress, deadlocks=deadlocks,
                                 invariants=invariants, search=search, on_stop=cover.keep,
                                 started=started)
        return safety_report(net, result, properties, search, cover)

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
    return safety_report(net, result, properties, "dfs", Coverage(net))


def probe_limits(limits: Limits | None, states: int) -> Limits:
    """A probe's limits: the check's, with at most `states` states (fewer if it asks)."""
    limits = limits or Limits()
    return replace(limits, max_states=states if limits.max_states is None
                   else min(states, limits.max_states))
