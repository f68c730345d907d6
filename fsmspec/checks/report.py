"""What a check reports: the verdict of one search with its counterexample and statistics,
and the properties a check can be asked for."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fsmspec.checks.coverage import Coverage
from fsmspec.lang.model import Protocol
from fsmspec.semantics.network import Network
from fsmspec.semantics.trace import Counterexample, Trace, label_trace, readable
from textio.errors import Diagnostic, SpecError, did_you_mean
from verify import Stats

if TYPE_CHECKING:
    from fsmspec.checks.compose.safety import CompositionReport
    from fsmspec.checks.symmetry.safety import SymmetryReport
    from verify.stores import StoreFigures

PROPERTIES = ("deadlock", "invariants", "livelock")
SAFETY = ("deadlock", "invariants")  # checked together, in one breadth-first search
EXIT_CODE = {"holds": 0, "violated": 1, "inconclusive": 3}  # as the command line's
VERDICT = {code: verdict for verdict, code in EXIT_CODE.items()}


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
    symmetry: SymmetryReport | None = None  # symmetry reduction (checks.symmetry.safety)
    cycle_start: int | None = None  # livelock: the trace state where the cycle begins
    components: int | None = None  # livelock: strongly connected components examined
    composition: CompositionReport | None = None  # link by link (fsmspec.checks.compose.safety)
    # after a search that stored every reachable state: per template, the control states no
    # instance visits (fsmspec.checks.coverage); None when not known (a search cut short; with
    # --compositional, those no link network visits)
    unreached: tuple[tuple[str, tuple[str, ...]], ...] | None = None
    # the same for transitions (indices in the template), when asked for (coverage=True)
    untaken: tuple[tuple[str, tuple[int, ...]], ...] | None = None
    # a violation: whether its counterexample is a shortest one (breadth-first), and, when a
    # breadth-first search stopped at a limit after a depth-first probe had found it, the
    # length every counterexample has at least (the depth the search had checked completely)
    shortest: bool = True
    at_least: int | None = None
    # a store that keeps less than the states (hash compaction, bitstate): its figures, the
    # probability behind a "holds" (verify.stores)
    store: StoreFigures | None = None
    workers: int | None = None  # the distributed search (fsmspec.checks.distributed): workers

    @property
    def exit_code(self) -> int:
        return EXIT_CODE[self.verdict]

    @property
    def counterexample(self) -> Counterexample | None:
        """The trace with every machine, state and message named (None when there is none)."""
        if self.trace is None:
            return None
        return readable(self.network, self.trace, self.cycle_start)


def worst_exit_code(codes: Iterable[int]) -> int:
    """1 if any check is violated, else 3 if any is inconclusive, else 0."""
    codes = set(codes)
    return 1 if 1 in codes else 3 if 3 in codes else 0


def envelope_exit_code(code: int, breach: str) -> int:
    """A check that holds under an envelope breach is inconclusive (3); others keep theirs."""
    return 3 if breach and code == 0 else code


@dataclass(frozen=True)
class CheckResult:
    """Every search one check ran (the safety search, then the livelock search, as asked), and
    their verdict together: violated if one is, else inconclusive if one is, else holds."""

    reports: tuple[CheckReport, ...]
    # checked under an envelope file whose latency discrete time cannot represent
    # (fsmspec.lang.envelope.latency_breach): a verdict that holds is then inconclusive
    envelope_breach: str = ""

    @property
    def exit_code(self) -> int:
        return envelope_exit_code(worst_exit_code(r.exit_code for r in self.reports),
                                  self.envelope_breach)

    @property
    def verdict(self) -> str:
        return VERDICT[self.exit_code]

    @property
    def violation(self) -> CheckReport | None:
        """The first report whose property is violated."""
        return next((r for r in self.reports if r.verdict == "violated"), None)

    @property
    def kind(self) -> str:
        """What is violated: "deadlock", "invariant", "violation" (a semantic error) or
        "livelock"; "" when nothing is."""
        return self.violation.kind if self.violation is not None else ""

    @property
    def counterexample(self) -> Counterexample | None:
        """The violation's counterexample, for readers."""
        return self.violation.counterexample if self.violation is not None else None

    @property
    def properties(self) -> tuple[str, ...]:
        return tuple(p for r in self.reports for p in r.properties)


def default_properties(protocol: Protocol) -> tuple[str, ...]:
    """What `fsmspec check` verifies when no --property is given: everything the file
    declares. Deadlocks always; the invariants if it declares any; livelock if it declares a
    progress state (a file that says what progress is asks whether it can be avoided forever)."""
    declares_progress = any(s.progress for t in protocol.templates for s in t.states)
    return (("deadlock",) + (("invariants",) if protocol.invariants else ())
            + (("livelock",) if declares_progress else ()))


def safety_report(net: Network, result, properties, search: str, cover: Coverage) -> CheckReport:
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


def resolve_properties(asked: str | Sequence[str] | None, protocol: Protocol,
                       where: str = "--property") -> tuple[str, ...]:
    """The properties to check: those `asked` (a comma-separated text or names), checked
    against what exists and what the file declares, or, when None, what it declares."""
    if asked is None:
        return default_properties(protocol)
    parts = asked.split(",") if isinstance(asked, str) else asked
    names = tuple(dict.fromkeys(p.strip() for p in parts if p.strip()))
    errors = []
    for name in names:
        if name not in PROPERTIES:
            errors.append(Diagnostic("error", None, where, f"unknown property '{name}'",
                                     did_you_mean(name, PROPERTIES)
                                     or f"expected some of: {', '.join(PROPERTIES)}"))
    if "invariants" in names and not protocol.invariants:
        errors.append(Diagnostic("error", None, where,
                                 f"{protocol.file} declares no invariants",
                                 "add an 'invariants:' section or drop 'invariants'"))
    if not names:
        errors.append(Diagnostic("error", None, where, "no property named",
                                 f"expected some of: {', '.join(PROPERTIES)}"))
    if errors:
        raise SpecError(errors)
    return names
