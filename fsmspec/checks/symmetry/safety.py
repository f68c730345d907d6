"""The check with symmetry reduction: search one representative per orbit, count the orbits'
states, and turn the counterexample back into a trace of the unreduced network.

Both engines take the canonicalisation of `fsmspec.checks.symmetry.group`: the compiled one
(`fsmspec.checks.safety`) inside its kernel, the pure one (`verify.explore`) as its `canon`
function. The reduced search reaches a deadlock or a violation exactly when the unreduced one
does (the group maps the successor relation, the end states and the violations onto
themselves), at the same depth, so the verdicts agree and the concrete trace is a shortest one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from fsmspec.checks.coverage import Coverage
from fsmspec.checks.report import SAFETY, CheckReport, violation_kind
from fsmspec.checks.safety import explore_network
from fsmspec.checks.symmetry.group import Symmetry, symmetry_group
from fsmspec.checks.unreduced import check_unreduced, probed
from fsmspec.semantics.network import Network, State
from fsmspec.semantics.trace import label_trace
from verify import Limits, Stats, explore


@dataclass(frozen=True)
class SymmetryReport:
    """What the reduction did: the group used and the unreduced count of the states stored."""

    group: Symmetry
    states_full: int
    lifted: int | None = None  # livelock: the full states of the components lifted (symlive)

    @property
    def group_size(self) -> int:
        return self.group.size

    def as_dict(self, states_reduced: int) -> dict:
        lifted = {} if self.lifted is None else {"states_lifted": self.lifted}
        return {"group_size": self.group.size, "graph_automorphisms": self.group.graph_size,
                "symmetry_reason": self.group.reason or None,
                "states_reduced": states_reduced, "states_full": self.states_full, **lifted}


def symmetry_stats_line(report: SymmetryReport, stats_line: str) -> str:
    """The statistics line of the command line with both counts: "states: 1,234 (reduced;
    7,890 unreduced)  transitions: ..." (a livelock check adds the full states of the
    components it lifted to test their fairness: "; 56 lifted"). """
    head, sep, tail = stats_line.partition("  ")
    if report.group.trivial:
        return f"{head} (no reduction){sep}{tail}"
    lifted = "" if report.lifted is None else f"; {report.lifted:,} lifted"
    return f"{head} (reduced; {report.states_full:,} unreduced{lifted}){sep}{tail}"


def check_reduced(net: Network, limits: Limits | None = None,
                  progress: Callable[[Stats], None] | None = None,
                  engine: str = "auto", properties: tuple[str, ...] = SAFETY,
                  coverage: bool = False) -> CheckReport:
    """`check_network` over the orbits of the valid symmetry group of `net` (the permutations
    that preserve its compiled transitions and its invariants).

    When the group is trivial the check runs unreduced (the report says why, through
    `report.symmetry.group.reason`). The report's trace is a concrete trace of `net`; its
    statistics count representatives, and `report.symmetry.states_full` the states they stand
    for (for a complete search: every reachable state).

    Coverage (`unreached`, and `untaken` with `coverage`) is read off the representatives: a
    permutation in the group moves a machine to one of the same template in the same local
    state, and a step of machine m by transition t to a step of its image by the same t, so
    every control state and transition used in some orbit is used by its representative.
    """
    group = symmetry_group(net)
    if group.trivial:
        compiled = engine == "compiled" or (engine == "auto"
                                            and isinstance(net.initial_state, bytes))
        report = check_unreduced(net, limits, progress, compiled, properties, "bfs", coverage)
        return replace(report, symmetry=SymmetryReport(group, report.stats.states))
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    limits = limits or Limits()
    cover = Coverage(net, coverage)

    def finish(result, states_full: int) -> CheckReport:
        trace, reason = None, result.reason
        if result.trace:
            states = group.concretize(net, result.trace)
            trace = label_trace(net, states)
            if result.kind == "violation":
                reason = net.violation(states[-1], invariants) or reason
        kind = violation_kind(net, result.kind, trace.states if trace is not None else ())
        return CheckReport(net, result.verdict, kind, reason, trace, result.stats,
                           result.limit, tuple(p for p in SAFETY if p in properties),
                           SymmetryReport(group, states_full), **cover.fields(result.verdict))

    if engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes)):
        def reduced(started: float,
                    progress: Callable[[Stats], None] | None) -> CheckReport:
            full = np.zeros(1, np.int64)
            result = explore_network(net, limits, progress, deadlocks=deadlocks,
                                     invariants=invariants, symmetry=group, full=full,
                                     on_stop=cover.keep, started=started)
            return finish(result, int(full[0]))

        return probed(net, limits, deadlocks, invariants, properties, progress, reduced)
    total = [0]

    def visit(state: State) -> None:
        total[0] += group.orbit_size(state)
        cover.visit(state)

    result = explore([net.initial_state], net.successor_states,
                     is_deadlock=(lambda s: not net.is_valid_end(s)) if deadlocks
                     else (lambda s: False),
                     violation=lambda s: net.violation(s, invariants), limits=limits,
                     progress=progress, canon=group.canon, visit=visit)
    return finish(result, total[0])
