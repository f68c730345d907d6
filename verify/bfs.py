"""Breadth-first search with parent links: reachable states, deadlocks, state violations.

States are any hashable values. The visited set maps each state to its discovery index; parents
are kept in a compact integer array, and the discovery list doubles as the BFS queue, so a
counterexample is rebuilt by walking parent indices back to an initial state. Because states are
expanded in order of depth, the first deadlock or violation found is at minimal depth: the
counterexample is a shortest one.
"""

from __future__ import annotations

import time
from array import array
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, field

from verify.memory import budget, over_budget, peak_rss, rss_bytes

S = Hashable


@dataclass(frozen=True)
class Limits:
    """When to stop with an inconclusive verdict (None = no limit; a time limit already
    spent stops at once). max_memory: the bytes the process may occupy (None: 90 % of the
    machine's or container's memory, `verify.memory`); a limit the process already passes
    stops at the first check. started: the `time.perf_counter()` reading the time limit
    counts from (None: the start of each search); a command line sets it at its start, so
    that parsing and compiling count, as its user reads `--time-limit`."""

    max_states: int | None = None
    time_limit: float | None = None
    max_memory: int | None = None
    started: float | None = None

    def __post_init__(self) -> None:
        if self.max_states is not None and self.max_states < 0:
            raise ValueError(f"max_states must be at least 0 (None: no limit), not "
                             f"{self.max_states}")
        if self.max_memory is not None and self.max_memory <= 0:
            raise ValueError(f"max_memory must be a positive number of bytes (None: the "
                             f"default), not {self.max_memory}")

    def spent(self) -> bool:
        """Whether the time limit, counted from `started`, has passed (False without both)."""
        return (self.time_limit is not None and self.started is not None
                and time.perf_counter() - self.started >= self.time_limit)

    @property
    def memory(self) -> int:
        """The memory budget in bytes (max_memory or the default)."""
        return budget(self.max_memory)


@dataclass(frozen=True)
class Stats:
    states: int
    transitions: int
    depth: int
    elapsed: float
    peak_rss: int  # bytes, whole process
    note: str = ""  # what the caller adds for the progress line (not a statistic)

    @property
    def states_per_s(self) -> float:
        return self.states / self.elapsed if self.elapsed > 0 else float("inf")

    def as_dict(self) -> dict:
        return {"states": self.states, "transitions": self.transitions, "depth": self.depth,
                "elapsed_s": round(self.elapsed, 4),
                "states_per_s": round(self.states_per_s) if self.elapsed > 0 else None,
                "peak_rss_bytes": self.peak_rss}


@dataclass(frozen=True)
class Result:
    """The outcome of one exploration.

    verdict: "holds", "violated" or "inconclusive".
    kind: for a violation, "deadlock" or "violation" (a state predicate failed); `reason` says
    which. trace: the states from an initial state to the bad one (shortest).
    """

    verdict: str
    kind: str = ""
    reason: str = ""
    trace: tuple = ()
    stats: Stats = field(default_factory=lambda: Stats(0, 0, 0, 0.0, 0))
    limit: str = ""


class Watch:
    """What every engine checks between batches of work: the time and memory limits, and
    progress reports."""

    CHECK_EVERY = 0.05  # seconds between two checks of `due` callers: a state of a large team
    # takes a large fraction of a second to expand, 1024 of them minutes (issue: --time-limit 5
    # stopped after 26 s, --max-memory 1G at 5 GiB)

    def __init__(self, limits: Limits, progress: Callable[[Stats], None] | None,
                 every: float, clock: Callable[[], float], start: float) -> None:
        self.limits, self.progress, self.every, self.clock = limits, progress, every, clock
        self.start = start if limits.started is None else min(start, limits.started)
        self.next_report = start + every
        self.next_check = start
        self.memory = limits.memory

    def due(self, stats: Callable[[], Stats]) -> Result | None:
        """`poll`, at most every CHECK_EVERY seconds (a clock reading otherwise): callable
        after every unit of work, however small or large."""
        if self.clock() < self.next_check:
            return None
        self.next_check = self.clock() + self.CHECK_EVERY
        return self.poll(stats)

    def fits(self, extra: int = 0) -> bool:
        """Whether the process, and `extra` bytes more, stay under the memory limit."""
        return rss_bytes() + extra < self.memory

    def poll(self, stats: Callable[[], Stats]) -> Result | None:
        """An inconclusive result once a limit is reached; else report progress if due."""
        now = self.clock()
        if self.limits.time_limit is not None and now - self.start >= self.limits.time_limit:
            return Result("inconclusive", limit=f"time limit {self.limits.time_limit:g} s",
                          stats=stats())
        if not self.fits():
            return Result("inconclusive", limit=over_budget(self.memory), stats=stats())
        if self.progress is not None and now >= self.next_report:
            self.progress(stats())
            self.next_report = now + self.every
        return None


def explore(
    initial: Sequence[S],
    successors: Callable[[S], Iterable[S]],
    *,
    is_deadlock: Callable[[S], bool] | None = None,
    violation: Callable[[S], str | None] | None = None,
    limits: Limits = Limits(),
    progress: Callable[[Stats], None] | None = None,
    progress_every: float = 0.5,
    clock: Callable[[], float] = time.perf_counter,
    canon: Callable[[S], S] | None = None,
    visit: Callable[[S], None] | None = None,
) -> Result:
    """Explore every reachable state.

    is_deadlock(s) is asked of states without successors (None: every such state is one);
    violation(s) returns a reason when `s` is bad. Stops at the first deadlock or violation.
    canon(s), when given, replaces every initial state and successor before it is looked up
    (a canonical representative of its symmetry class: the search then stores one state per
    class, and the trace is one of representatives); visit(s) is told of every state stored.
    """
    start = clock()
    index: dict[S, int] = {}
    order: list[S] = []
    parent = array("q")
    for s in initial:
        if canon is not None:
            s = canon(s)
        if s not in index:
            index[s] = len(order)
            order.append(s)
            parent.append(-1)
            if visit is not None:
                visit(s)
    transitions = 0
    depth = 0
    level_end = len(order)
    watch = Watch(limits, progress, progress_every, clock, start)
    cursor = 0

    def stats() -> Stats:
        return Stats(len(order), transitions, depth, clock() - start, peak_rss())

    def path_to(k: int) -> tuple:
        path = []
        while k >= 0:
            path.append(order[k])
            k = parent[k]
        return tuple(reversed(path))

    try:
        if (stop := watch.poll(stats)) is not None:  # a limit passed already
            return stop
        while cursor < len(order):
            if cursor == level_end:
                depth += 1
                level_end = len(order)
            state = order[cursor]
            if violation is not None and (reason := violation(state)) is not None:
                return Result("violated", "violation", reason, path_to(cursor), stats())
            has_successor = False
            for succ in successors(state):
                has_successor = True
                transitions += 1
                if canon is not None:
                    succ = canon(succ)
                if succ not in index:
                    index[succ] = len(order)
                    order.append(succ)
                    parent.append(cursor)
                    if visit is not None:
                        visit(succ)
            if not has_successor and (is_deadlock is None or is_deadlock(state)):
                return Result("violated", "deadlock", "no step is enabled",
                              path_to(cursor), stats())
            cursor += 1
            if (stop := watch.due(stats)) is not None:
                return stop
            if limits.max_states is not None and len(order) > limits.max_states:
                return Result("inconclusive", limit=f"max states {limits.max_states}",
                              stats=stats())
    except KeyboardInterrupt:
        return Result("inconclusive", limit="interrupted", stats=stats())
    return Result("holds", stats=stats())
