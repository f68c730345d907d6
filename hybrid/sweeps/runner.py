"""Running a sweep: a local process pool by default, or an existing Dask cluster.

Each run applies its validated scenario and protocol (timeouts included), simulates and
computes the metrics; any exception inside a run is caught there and becomes a ``failed`` row
with its error, so one bad run never stops the sweep. Rows go to the results table as runs
finish; runs whose key the table already holds are skipped.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Generator
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, TextIO

from fsmspec import parse_protocol_text
from fsmspec.lang.model import Protocol
from hybrid.run.writes import WriteError
from hybrid.scenario.inputs import scenario_error
from hybrid.sweeps.results import ResultsTable, metric_cells
from hybrid.sweeps.spec import RunSpec, Sweep, apply_timeouts

POOL_ATTEMPTS = 3


@lru_cache(maxsize=16)
def _protocol(text: str, file: str, timeouts: tuple[tuple[str, float], ...],
              params: tuple[tuple[str, int | float], ...] = ()) -> Protocol:
    return apply_timeouts(parse_protocol_text(text, file, dict(params))[0], timeouts)


def _row(spec: RunSpec) -> dict[str, Any]:
    """The cells of a run known before it runs."""
    sc = spec.scenario
    row: dict[str, Any] = {"run": spec.index, "key": spec.key, "scenario": sc.name,
                           "protocol": Path(sc.protocol_file).name, "strategy": sc.strategy,
                           "n": sc.n, "th": sc.th, "th_m": sc.th * sc.consensus.K_sn,
                           "seed": sc.seed, "duration_s": sc.duration}
    row.update({f"vary.{k}": v for k, v in spec.params})
    return row


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Simulate one run and return its table row (never raises for a failing scenario)."""
    from hybrid.run.outputs import metrics
    from hybrid.run.simulate import simulate

    row = _row(spec)
    t0 = time.perf_counter()
    try:
        res = simulate(spec.scenario, _protocol(spec.protocol_text, spec.scenario.protocol_file,
                                                spec.timeouts, spec.scenario.params))
        m = metrics(res)
    except Exception as exc:  # noqa: BLE001 - a failing run is recorded, the sweep goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    else:
        row.update(metric_cells(m), duration_s=m["duration_s"])
        if res.violation is None:
            row.update(status="ok", error=None)
        else:
            v = m["violation"]
            row.update(status="violation",
                       error=f"monitor: {v.get('kind')} at t = {v.get('time')}: "
                             f"{v.get('message')}")
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def lost_row(spec: RunSpec, why: str) -> dict[str, Any]:
    """The row of a run whose worker died or whose task the executor lost."""
    return {**_row(spec), "status": "failed", "error": why, "wall_time_s": None}


class Progress:
    """One line on stderr: done, failed, remaining and an ETA (redrawn in place on a TTY)."""

    def __init__(self, total: int, skipped: int, stream: TextIO | None = None) -> None:
        self.total, self.skipped = total, skipped
        self.stream = sys.stderr if stream is None else stream
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self.tty = self.stream.isatty()
        self.last = -1.0

    def update(self, status: str | None = None) -> None:
        if status is not None:
            self.done += 1
            self.failed += status != "ok"
        now = time.monotonic()
        todo = self.total - self.skipped
        left = todo - self.done
        final = left == 0
        if not final and now - self.last < (0.2 if self.tty else 10.0):
            return
        self.last = now
        rate = self.done / max(now - self.t0, 1e-9)
        eta = "--:--" if self.done == 0 else _clock(left / rate)
        width = 24
        fill = int(width * (self.skipped + self.done) / max(self.total, 1))
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {self.skipped + self.done}/{self.total} "
                f"done ({self.skipped} before), {self.failed} failed, {left} remaining, "
                f"ETA {eta}")
        self.stream.write(("\r" + line + "\x1b[K") if self.tty else line + "\n")
        if final and self.tty:
            self.stream.write("\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m}:{s:02d}"


@dataclass(frozen=True)
class SweepOutcome:
    """What a call of :func:`run_sweep` did."""

    table: Path
    total: int
    skipped: int
    ran: int
    failed: int  # of the runs made now
    failed_total: int  # rows of the table that are not ok


def run_sweep(sweep: Sweep, out: Path, jobs: int | None = None, scheduler: str | None = None,
              progress: bool = True, connect_timeout: float = 10.0) -> SweepOutcome:
    """Run every run of ``sweep`` that ``out/results.csv`` does not hold yet (a row of it
    that is cut short or malformed is dropped with a located warning on stderr, and its run
    runs again); a table that cannot be written raises WriteError (the rows written so far
    are kept)."""
    table = ResultsTable(out / "results.csv", sweep.keys, {r.key for r in sweep.runs})
    for note in table.notes:  # rows of the table that were not kept: never silently
        print(note, file=sys.stderr)
    todo = [r for r in sweep.runs if r.key not in table.rows]
    bar = Progress(len(sweep.runs), len(sweep.runs) - len(todo)) if progress else None
    failed = ran = 0
    results = (_dask_results(todo, scheduler, connect_timeout) if scheduler else
               _pool_results(todo, jobs))
    try:
        if bar:
            bar.update()
        for row in results:
            table.append(row)
            ran += 1
            failed += row["status"] != "ok"
            if bar:
                bar.update(row["status"])
    except WriteError:
        table.abort()  # the rows written so far stay; a rerun continues from them
        results.close()  # stop handing out runs (those in flight finish first)
        raise
    finally:
        if not table.closed:
            table.finish()
    bad = sum(r["status"] != "ok" for r in table.rows.values())
    return SweepOutcome(table.path, len(sweep.runs), len(sweep.runs) - len(todo), ran, failed,
                        bad)


PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent dies


def _worker_start(parent: int, pids: Any) -> None:
    """A pool worker's start: it ends when the sweep's process dies, by any signal (Linux's
    PR_SET_PDEATHSIG; a worker re-parented to init stayed for minutes, holding the table and
    the stdout pipe), takes SIGTERM's default action (the parent's handler is inherited),
    and says its process id, so that the sweep can end it at once when interrupted."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(OSError, AttributeError):  # no libc prctl: not Linux
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the parent died before prctl
        os._exit(1)
    pids.put(os.getpid())


def _end_workers(pids: Any) -> None:
    """SIGTERM to every worker that said its id (Ctrl-C or SIGTERM stops the sweep: a run in
    flight would hold the pool's shutdown, and the process's exit, to its end)."""
    while not pids.empty():
        with contextlib.suppress(ProcessLookupError):
            os.kill(pids.get(), signal.SIGTERM)


def _pool_results(todo: list[RunSpec], jobs: int | None) -> Generator[dict, None, None]:
    """Rows from a local process pool; a pool broken by a dying worker is restarted for the
    unfinished runs (twice), then they are recorded as failed. Interrupted (KeyboardInterrupt,
    which SIGTERM raises too, `hybrid.cli`), the workers are ended and no run is recorded."""
    pending = {r.key: r for r in todo}
    why = ""
    for _attempt in range(POOL_ATTEMPTS):
        if not pending:
            return
        workers = max(1, min(jobs or os.cpu_count() or 1, len(pending)))
        pids = multiprocessing.SimpleQueue()
        try:
            with cf.ProcessPoolExecutor(max_workers=workers, initializer=_worker_start,
                                        initargs=(os.getpid(), pids)) as pool:
                futures = {pool.submit(run_one, r): r for r in pending.values()}
                try:
                    for fut in cf.as_completed(futures):
                        row = fut.result()
                        del pending[futures[fut].key]
                        yield row
                except KeyboardInterrupt:
                    _end_workers(pids)
                    # the pool finds its workers gone and fails the runs left, before any is
                    # cancelled below (a cancelled one made its thread raise InvalidStateError)
                    pool.shutdown(wait=True)
                    raise
                finally:
                    for fut in futures:
                        fut.cancel()
        except BrokenProcessPool as exc:
            why = f"a worker process died while it ran ({exc})"
        finally:
            pids.close()
    for r in list(pending.values()):
        yield lost_row(r, why)


def check_pool(jobs: int | None, scheduler: str | None) -> None:
    """The pool options of `hybrid sweep` and the study: at least one job, or a scheduler
    (raises a SpecError naming the option)."""
    if jobs is not None and jobs < 1:
        raise scenario_error(f"expected a positive number of jobs, got {jobs}", "--jobs")
    if jobs is not None and scheduler:
        raise scenario_error("give either --jobs (local pool) or --scheduler (Dask)", "--jobs")
    if scheduler is not None:
        check_scheduler(scheduler)


def check_scheduler(address: str) -> None:
    """Reject a --scheduler that dask.distributed cannot use (missing, or a bad address)
    before anything runs."""
    try:
        from distributed.comm.addressing import get_address_host_port
    except ImportError:
        raise scenario_error("--scheduler needs dask.distributed: pip install "
                             "'medusa-fsm[dask]'", "--scheduler") from None
    try:
        get_address_host_port(address)
    except ValueError as exc:
        raise scenario_error(f"not a scheduler address: {address!r} ({exc})", "--scheduler",
                             "expected tcp://HOST:PORT, as `dask scheduler` prints it") from None


def _dask_results(todo: list[RunSpec], scheduler: str,
                  timeout: float) -> Generator[dict, None, None]:
    check_scheduler(scheduler)
    from distributed import Client, as_completed
    if not todo:
        return
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise scenario_error(f"cannot reach the Dask scheduler at {scheduler}: {exc}",
                             "--scheduler") from None
    with client:
        futures = {client.submit(run_one, r, pure=False): r for r in todo}
        try:
            for fut in as_completed(list(futures)):
                try:
                    yield fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: record the run
                    yield lost_row(futures[fut], f"{type(exc).__name__}: {exc}")
        finally:
            client.cancel(list(futures))

