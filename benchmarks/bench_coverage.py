"""What does naming the states no run reaches (`fsmspec.checks.coverage`) cost after a search that
holds? The pass reads every stored state once; this times it beside the search itself, and the
pass of `--coverage` (the transitions no step takes: every stored state expanded again).

    python benchmarks/bench_coverage.py [--quick]

Cases: acs.yaml on rings of 3 and 4, untimed and under discrete time; --quick runs the rings of
3 only.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.coverage import Coverage
from fsmspec.checks.safety import explore_network
from verify import Limits
from verify.fastbfs import STATES

ROOT = Path(__file__).resolve().parents[1]
ACS = ROOT / "examples" / "protocols" / "acs_v2.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {platform.python_version()}")
    print("| ring | time | states | search [s] | states pass [s] | share | --coverage pass [s] "
          "| share |")
    print("|---|---|---|---|---|---|---|---|")
    sizes = (3,) if args.quick else (3, 4)
    for n in sizes:
        for time_ in ("untimed", "discrete"):
            net = compile_network(load_protocol(ACS), build_topology("ring", n), time_)
            stored: dict = {}
            t0 = time.perf_counter()
            result = explore_network(net, Limits(), on_stop=lambda s, _p, _t, c, keep=stored:
                                     keep.update(store=s, n=int(c[STATES])))
            search = time.perf_counter() - t0
            assert result.verdict == "holds"
            cover = Coverage(net)
            t0 = time.perf_counter()
            cover.rows(stored["store"], stored["n"])
            unreached = cover.unreached()
            pass_s = time.perf_counter() - t0
            full = Coverage(net, transitions=True)
            t0 = time.perf_counter()
            full.rows(stored["store"], stored["n"])
            untaken = full.untaken()
            full_s = time.perf_counter() - t0
            print(f"| {n} | {time_} | {stored['n']:,} | {search:.2f} | {pass_s:.3f} | "
                  f"{pass_s / search:.1%} | {full_s:.2f} | {full_s / search:.0%} |  "
                  f"unreached: {unreached or 'none'}, untaken: {untaken or 'none'}")


if __name__ == "__main__":
    main()
