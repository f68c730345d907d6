"""Benchmark of a Monte Carlo sweep: RUNS seeds of the built-in example, DURATION s each.

Measures, in the same process and on the same machine:
  1. one by one: ``run_one`` for every run in this process (kernels loaded by a warm-up run);
  2. the local pool of ``hybrid sweep`` (``run_sweep`` with --jobs processes, default all
     cores): pool start, kernel loading in each worker and the fsynced results table included.
The load average before each part is printed: other work on the machine slows both parts, so
CPU seconds (this process for 1, the pool's worker processes for 2) are printed beside wall time.

Run:  python benchmarks/bench_sweep.py [--runs 100] [--duration 600] [--jobs 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from hybrid.numerics import machine_description  # noqa: E402
from hybrid.sweeps.runner import run_one, run_sweep  # noqa: E402
from hybrid.sweeps.spec import load_sweep  # noqa: E402


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--skip-serial", action="store_true", help="measure the pool only")
    a = ap.parse_args(argv)
    print(f"machine: {machine_description()}")
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "mc.yaml"
        f.write_text(f"sweep: mc\nbase: example\nset: {{duration: {a.duration:g}}}\n"
                     f"vary: {{seed: {{from: 1, to: {a.runs}}}}}\n", encoding="utf-8")
        t0 = time.perf_counter()
        sweep = load_sweep(f)
        print(f"sweep: {len(sweep.runs)} runs of the example, {a.duration:g} s simulated each "
              f"(loaded and validated in {time.perf_counter() - t0:.2f} s)")
        if not a.skip_serial:
            warm = dataclasses.replace(sweep.runs[0], scenario=dataclasses.replace(
                sweep.runs[0].scenario, duration=20.0))
            run_one(warm)
            print(f"one by one: load average {os.getloadavg()[0]:.2f}")
            t0, c0 = time.perf_counter(), time.process_time()
            walls = [run_one(r)["wall_time_s"] for r in sweep.runs]
            serial, cpu = time.perf_counter() - t0, time.process_time() - c0
            print(f"one by one: {serial:.1f} s wall, {cpu:.1f} s CPU ({serial / len(walls):.3f} s "
                  f"per run, fastest {min(walls):.3f} s, slowest {max(walls):.3f} s)")
        print(f"pool of {a.jobs}: load average {os.getloadavg()[0]:.2f}")
        t0, c0 = time.perf_counter(), _children_cpu()
        res = run_sweep(sweep, Path(d) / "out", jobs=a.jobs, progress=False)
        pool, cpu = time.perf_counter() - t0, _children_cpu() - c0
        print(f"pool of {a.jobs}: {pool:.1f} s wall, {cpu:.1f} s CPU in the workers for "
              f"{res.ran} runs ({res.failed} failed), "
              f"table {res.table.stat().st_size} bytes"
              + ("" if a.skip_serial else f"; {serial / pool:.2f}x the one-by-one loop"))


def _children_cpu() -> float:
    """CPU seconds of the finished child processes (the pool's workers once it has shut down)."""
    t = os.times()
    return t.children_user + t.children_system


if __name__ == "__main__":
    main()
