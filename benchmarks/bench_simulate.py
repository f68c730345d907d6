"""Benchmark of the whole hybrid simulator: a built-in scenario, protocol runtime included.

Measures, in the same run and on the same machine:
  1. ``simulate(SCENARIO)`` (``--scenario``, the built-in ``example`` by default: 600 s simulated
     at dt = 0.01 s, 3 vehicles; ``line10``: 10 vehicles), ACS protocol runtime,
     acoustic and optical channels, monitor, samples every 0.1 s (best of ``--repeat`` runs,
     after one warm-up run that loads the compiled kernels);
  2. writing the run folder (CSV, events, metrics; plots excluded), then animation.html (its
     time and size);
  3. a straightforward scipy ``solve_ivp`` (RK45) baseline of the same closed-loop dynamics
     (bench_dynamics.bench_solve_ivp: 3-DOF model, LQR yaw, surge control, LOS, numpy RHS).

Run:  python benchmarks/bench_simulate.py [--scenario example] [--duration 600] [--repeat 3]
      [--ivp-duration 600]   (0 skips the solve_ivp baseline)
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from bench_dynamics import bench_solve_ivp  # noqa: E402

from hybrid.numerics import machine_description  # noqa: E402
from hybrid.run.animation import write_animation  # noqa: E402
from hybrid.run.outputs import write_run  # noqa: E402
from hybrid.run.simulate import simulate  # noqa: E402
from hybrid.scenario.loader import load_scenario  # noqa: E402


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="example",
                    help="a built-in scenario name or a scenario file [example]")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ivp-duration", type=float, default=600.0)
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    sc = dataclasses.replace(sc, duration=a.duration)
    print(f"machine: {machine_description()}")
    print(f"scenario: {sc.name}, {sc.n} vehicles, {sc.duration:g} s at dt = {sc.step:g} s, "
          f"{sc.strategy.upper()}, seed {sc.seed}, {sc.graph.number_of_edges()} links")
    simulate(dataclasses.replace(sc, duration=20.0))  # warm-up: load compiled kernels
    walls = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        res = simulate(sc)
        walls.append(time.perf_counter() - t0)
    best = min(walls)
    vsteps = sc.n * res.steps
    print(f"simulate (best of {a.repeat}): {best:.3f} s wall, {1e6 * best / vsteps:.2f} "
          f"us/vehicle-step, {sc.duration / best:.0f}x real time: {sc.duration:g} s simulated "
          f"in {best:.2f} s "
          f"({len(res.applied)} protocol steps; all runs: "
          f"{', '.join(f'{w:.3f}' for w in walls)} s)")
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_run(res, Path(d))
        print(f"write run folder (no plots): {time.perf_counter() - t0:.3f} s")
        t0 = time.perf_counter()
        write_animation(res, Path(d) / "animation.html")
        size = (Path(d) / "animation.html").stat().st_size
        print(f"write animation.html: {time.perf_counter() - t0:.3f} s, {size / 1e6:.2f} MB")
    if a.ivp_duration <= 0:
        return
    us, nfev = bench_solve_ivp(sc.n, a.ivp_duration, sc.step)
    print(f"scipy solve_ivp RK45 baseline: {us:.2f} us/vehicle-step "
          f"({us * sc.n * a.ivp_duration / sc.step / 1e6:.2f} s wall for {a.ivp_duration:g} s, "
          f"{nfev} RHS evaluations, dense output every dt)")


if __name__ == "__main__":
    main()
