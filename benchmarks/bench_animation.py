"""What animation.html costs `hybrid simulate`: the whole command, with and without it.

Runs ``hybrid simulate SCENARIO --no-plots`` in fresh interpreters, alternating with and
without ``--no-animation`` (so that a change of load hits both), and prints the median and
range of each, their difference, and the page's size.

Run:  python benchmarks/bench_animation.py [--scenario example] [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_once(scenario: str, out: Path, animation: bool) -> float:
    args = [sys.executable, "-c", "import sys; from hybrid.cli import main; "
            "sys.exit(main(sys.argv[1:]))", "simulate", scenario, "--no-plots",
            "--out", str(out)] + ([] if animation else ["--no-animation"])
    t0 = time.perf_counter()
    subprocess.run(args, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="example")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        run_once(a.scenario, out, True)  # warm-up: numba's cache, the file system
        walls: dict[bool, list[float]] = {True: [], False: []}
        for _ in range(a.runs):
            for animation in (False, True):
                walls[animation].append(run_once(a.scenario, out, animation))
        size = (out / "animation.html").stat().st_size
    for animation in (False, True):
        w = walls[animation]
        print(f"hybrid simulate {a.scenario} --no-plots"
              f"{'' if animation else ' --no-animation'}: median {statistics.median(w):.2f} s "
              f"(min {min(w):.2f}, max {max(w):.2f}, {len(w)} runs)")
    diff = statistics.median(walls[True]) - statistics.median(walls[False])
    print(f"animation.html: {size / 1e6:.2f} MB, {diff:+.2f} s on the median")


if __name__ == "__main__":
    main()
