"""The breadth-first safety check on a Dask cluster: the states partitioned by hash over the
workers (`fsmspec.checks.partition`), level by level, the successors sent from worker to worker
by Dask. It reports what the single-process search reports (`fsmspec.checks.safety`): the same
verdict, state and transition counts, depth and counterexample (the keys of
`fsmspec.checks.partition` give each level the single-process order, so the first bad state is
the same one, and the counts at it are those the single process has when it meets it).

Between the levels' tasks the driver watches the limits (time; --max-memory, against each
worker's resident memory; --max-states after each level), reports progress, and checks that
every worker it started with is still there: a worker lost ends the check inconclusive (its
share of the states is gone), never with a verdict. Ctrl-C cancels the tasks.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from fsmspec.checks import partition
from fsmspec.checks.coverage import Unknown
from fsmspec.checks.report import CheckReport, safety_report
from fsmspec.lang.invariants import NO_INVARIANTS
from fsmspec.semantics.network import Network
from textio.errors import Diagnostic, Location, SpecError
from verify import Limits, Result, Stats
from verify.fastbfs import DEADLOCK, packed_row, row_hash, slot_bits
from verify.memory import over_budget, peak_rss

POLL = 0.2  # seconds between two looks at the workers while tasks run
CONNECT_TIMEOUT = 20  # seconds to reach a scheduler
FORGET_TIMEOUT = 5  # seconds the workers have to let a search's partitions go


class WorkerLost(Exception):
    """A worker of the search left the cluster, or its partition is gone."""


def connect(scheduler, workers: int | None) -> tuple:
    """(a Dask client, what to close after the check): `scheduler` a `distributed.Client`
    (used as it is, left open), the address of a cluster's scheduler (tcp://HOST:PORT), or
    None: a local cluster of `workers` processes (loopback only, one thread each)."""
    try:
        from dask.distributed import Client, LocalCluster  # noqa: PLC0415 (a heavy import)
    except ImportError:
        raise SpecError([Diagnostic("error", Location("--scheduler", 1, 1), "",
                                    "the distributed search needs dask.distributed",
                                    "pip install 'medusa-fsm[dask]'")]) from None

    if scheduler is not None and not isinstance(scheduler, str):
        return scheduler, ()
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SpecError([Diagnostic("error", Location("--scheduler", 1, 1), "",
                                        f"no Dask scheduler answers at {scheduler}: {exc}",
                                        "start one with `dask scheduler` and workers with "
                                        "`dask worker tcp://HOST:8786`, or use --workers N "
                                        "for a local cluster")]) from None
        return client, (client,)
    cluster = LocalCluster(n_workers=workers or 2, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    client = Client(cluster)
    return client, (client, cluster)


class _Run:
    """One distributed search: the driver's side of the level loop."""

    def __init__(self, client, net: Network, deadlocks: bool, invariants: bool,
                 limits: Limits, progress, start: float, clock) -> None:
        self.client, self.net, self.limits, self.clock = client, net, limits, clock
        self.progress, self.start = progress, start
        self.addresses = sorted(client.scheduler_info()["workers"])
        if not self.addresses:
            raise WorkerLost("the cluster has no workers")
        self.sid = uuid.uuid4().hex
        flat = net.program
        self.bits = slot_bits(flat.radix)
        self.params = {"bits": self.bits, "prog": flat.prog, "bound": flat.bound,
                       "width": flat.width, "deadlocks": deadlocks, "semantic": True,
                       "inv": net.invariant_program if invariants else NO_INVARIANTS,
                       "buffers": flat.buffers()}
        self.states = self.transitions = self.depth = 0
        self.worker_rss = 0
        self.next_report = start + 0.5

    def stats(self) -> Stats:
        return Stats(self.states, self.transitions, self.depth, self.clock() - self.start,
                     max(peak_rss(), self.worker_rss))

    def submit(self, fn, *args, on: int):
        return self.client.submit(fn, *args, workers=[self.addresses[on]],
                                  allow_other_workers=False, pure=False)

    def gather(self, futures: list) -> list:
        """The futures' results, watching the limits and the workers while they run."""
        from dask.distributed import wait  # noqa: PLC0415

        while True:
            try:
                wait(futures, timeout=POLL)
            except TimeoutError:
                pass
            done = [f for f in futures if f.status != "finished"]
            bad = [f for f in futures if f.status == "error"]
            if bad:
                raise WorkerLost(str(bad[0].exception()))
            if not done:
                return self.client.gather(futures)
            gone = set(self.addresses) - set(self.client.scheduler_info()["workers"])
            if gone:
                raise WorkerLost(f"worker {sorted(gone)[0]} left the cluster")
            self.watch()

    def watch(self) -> None:
        """Stop at the time limit; report progress when due."""
        now = self.clock()
        if self.limits.time_limit is not None and now - self.start >= self.limits.time_limit:
            raise _Stop(f"time limit {self.limits.time_limit:g} s")
        if self.progress is not None and now >= self.next_report:
            self.progress(self.stats())
            self.next_report = now + 0.5

    def search(self) -> Result:
        w = len(self.addresses)
        initial = packed_row(self.net.initial_state, self.bits)
        owner = partition.owner_of(np.uint64(row_hash(initial)), w)
        self.gather([self.submit(partition.init, self.sid, i, w, self.params,
                                 initial if i == owner else None, on=i) for i in range(w)])
        self.states = 1
        # One round trip a level: level d's successors are entered and level d+1 expanded
        # (ranked first) while the driver reads what level d found.
        expanded = [self.submit(partition.expand, self.sid, on=i) for i in range(w)]
        while True:
            absorbed = [self.submit(partition.absorb, self.sid,
                                    *[self.submit(partition.pick, e, 1, j, on=i)
                                      for i, e in enumerate(expanded)], on=j)
                        for j in range(w)]
            keys = [self.submit(partition.pick, a, 1, on=j) for j, a in enumerate(absorbed)]
            following = [self.submit(partition.expand, self.sid, *keys, on=i)
                         for i in range(w)]
            got = self.gather([self.submit(partition.pick, e, 0, on=i)
                               for i, e in enumerate(expanded)]
                              + [self.submit(partition.pick, a, 0, on=j)
                                 for j, a in enumerate(absorbed)])
            summaries, counts = got[:w], got[w:]
            self.worker_rss = max([self.worker_rss] + [c[1] for c in counts])
            bad = min(((b, i) for i, s in enumerate(summaries) for b in s[1]), default=None,
                      key=lambda b: b[0][0])
            if bad is not None:  # the counts the single process has when it meets it
                self.client.cancel(following)
                cutoff = bad[0][0] * (int(self.params["bound"]) + 1)
                self.transitions += sum(int(ks[ranks < bad[0][0]].sum())
                                        for _, _, ranks, ks in summaries)
                self.states += sum(self.gather([self.submit(partition.below, k, cutoff, on=j)
                                                for j, k in enumerate(keys)]))
                return self.violation(*bad)
            self.transitions += sum(s[0] for s in summaries)
            new = sum(c[0] for c in counts)
            if new == 0:
                self.client.cancel(following)
                return Result("holds", stats=self.stats())
            self.states += new
            self.depth += 1
            expanded = following
            if self.limits.max_memory is not None and self.worker_rss >= self.limits.max_memory:
                return Result("inconclusive", limit=over_budget(self.limits.max_memory),
                              stats=self.stats())
            if self.limits.max_states is not None and self.states > self.limits.max_states:
                return Result("inconclusive", limit=f"max states {self.limits.max_states}",
                              stats=self.stats())
            self.watch()

    def violation(self, bad: tuple, holder: int) -> Result:
        """The path to the first bad state of the level, `bad` = (rank, local index, code) on
        worker `holder`: parent by parent, from the workers that hold them."""
        ref, path = (holder << partition.REF) | bad[1], []
        while ref >= 0:
            i, index = ref >> partition.REF, ref & ((1 << partition.REF) - 1)
            state, ref = self.gather([self.submit(partition.lookup, self.sid, index, on=i)])[0]
            path.append(state)
        trace = tuple(reversed(path))
        stats = self.stats()
        if bad[2] == DEADLOCK:
            return Result("violated", "deadlock", "no step is enabled", trace, stats)
        reason = self.net.violation(trace[-1], self.params["inv"] is not NO_INVARIANTS) or ""
        return Result("violated", "violation", reason, trace, stats)

    def forget(self) -> None:
        """Let the partitions go on the workers still there (a few seconds at most)."""
        from dask.distributed import wait  # noqa: PLC0415

        try:
            present = set(self.client.scheduler_info()["workers"])
            futures = [self.submit(partition.forget, self.sid, on=i)
                       for i, a in enumerate(self.addresses) if a in present]
            wait(futures, timeout=FORGET_TIMEOUT)
        except Exception:  # noqa: BLE001 (a cluster going away: nothing left to free)
            pass


class _Stop(Exception):
    """A limit reached between two tasks (its text)."""


def explore_distributed(net: Network, client, limits: Limits | None = None,
                        progress: Callable[[Stats], None] | None = None, *,
                        deadlocks: bool = True, invariants: bool = True,
                        clock: Callable[[], float] = time.perf_counter) -> Result:
    """`fsmspec.checks.safety.explore_network`'s breadth-first search on the workers of the
    Dask `client`: the same result (but the timings, and counts where a limit stops it:
    --max-states is checked after each level)."""
    start = clock()
    run = _Run(client, net, deadlocks, invariants, limits or Limits(), progress, start, clock)
    try:
        return run.search()
    except _Stop as stop:
        return Result("inconclusive", limit=str(stop), stats=run.stats())
    except WorkerLost as lost:
        return Result("inconclusive", limit=f"a worker was lost ({lost}); the states it held "
                      "are gone", stats=run.stats())
    except KeyboardInterrupt:
        return Result("inconclusive", limit="interrupted", stats=run.stats())
    finally:
        run.forget()


def check_distributed(net: Network, limits: Limits | None,
                      progress: Callable[[Stats], None] | None, properties: tuple[str, ...],
                      scheduler=None, workers: int | None = None) -> CheckReport:
    """Deadlocks and invariants (as `properties` asks) on a cluster (`connect`: a client, a
    scheduler's address, or None: a local cluster of `workers` processes for this check)."""
    client, owned = connect(scheduler, workers)
    try:
        size = len(client.scheduler_info()["workers"])
        result = explore_distributed(net, client, limits, progress,
                                     deadlocks="deadlock" in properties,
                                     invariants="invariants" in properties)
    finally:
        for thing in owned:
            thing.close()
    report = safety_report(net, result, properties, "bfs", Unknown())
    return replace(report, workers=size)
