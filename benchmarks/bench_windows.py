"""The compositional livelock check with windows, against the full livelock check, as N grows.

    PYTHONPATH=. python benchmarks/bench_windows.py [--max-n 16] [--full-max-n 8]

docs/examples/hold.yaml on rings under discrete time: its link networks have cycles (a
stand-in holds the modem through every request), its windows (a link with the links sharing
its vehicles) have none, so the compositional check holds for every N with windows of one
size, while the full product grows eightfold with each vehicle. Then ACS and SCS on the rings
of 3 and 4 (a window is the whole network on the ring of 3). One process, kernels warmed.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.compose.livelock import check_compositional_livelock
from fsmspec.checks.liveness import check_livelock

ROOT = Path(__file__).resolve().parents[1]


def row(name: str, path: Path, n: int, full: bool) -> str:
    net = compile_network(load_protocol(str(path)), build_topology("ring", n), "discrete")
    t0 = time.perf_counter()
    comp = check_compositional_livelock(net)
    t1 = time.perf_counter()
    c = comp.composition
    cells = [name, str(n), comp.verdict, str(c.links), str(c.windows), f"{c.largest_window:,}",
             f"{comp.stats.states:,}", f"{t1 - t0:.2f}"]
    if full:
        r = check_livelock(net)
        cells += [r.verdict, f"{r.stats.states:,}", f"{time.perf_counter() - t1:.2f}"]
    else:
        cells += ["-", "-", "-"]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=16)
    ap.add_argument("--full-max-n", type=int, default=8)
    args = ap.parse_args()
    hold = ROOT / "docs" / "examples" / "hold.yaml"
    row("warm-up", hold, 3, True)
    print(f"# {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.2f}")
    print("| protocol (ring, discrete) | N | compositional | link networks | windows | "
          "largest window | states (summed) | time [s] | full | full states | full time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in range(3, args.max_n + 1):
        print(row("hold", hold, n, n <= args.full_max_n), flush=True)
    for name in ("acs_v2", "scs_v2", "acs", "scs"):  # before the poll, and the shipped ones
        for n in (3, 4):
            path = ROOT / "examples" / "protocols" / f"{name}.yaml"
            print(row(name, path, n, n <= 4), flush=True)


if __name__ == "__main__":
    main()
