"""Symmetry reduction: the largest N checked within a time and memory budget, rings and complete
graphs, with `check_network(..., symmetry=True)`; each check in a fresh process.

    PYTHONPATH=. python benchmarks/bench_symmetry.py [--budget 600] [--memory-gib 8]
        [--protocols examples/protocols/acs_symmetric.yaml,examples/protocols/acs_naive.yaml]
        [--topologies ring,complete] [--min-n 2] [--max-n 10] [--unreduced]
        [--property safety|livelock] [--time untimed|discrete]

For each protocol and topology N grows from 2 until a check does not finish within the budget
(seconds per check) or its peak RSS passes the memory budget. The table gives the valid group
size, the states stored (one per orbit), the unreduced count they stand for (for a complete
search: every reachable state; for a deadlock, the orbits of the states stored until it was
found), time (group construction included), peak RSS and the verdict. --unreduced also runs
each N without reduction (same budgets), for comparison. --property livelock runs the livelock
check instead of the safety check (`fsmspec.checks.symmetry.livelock.check_livelock_reduced`;
its rows add the full states of the components lifted to test their fairness); --time picks
the semantics.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

CHILD = r"""
import json, sys, time
from fsmspec import load_protocol, build_topology, compile_network, check_network
from fsmspec.checks.liveness import check_livelock
from fsmspec.checks.symmetry.livelock import check_livelock_reduced
from verify import Limits
path, topo, n, budget, memory, sym, prop, semantics = sys.argv[1:9]
n, budget, memory, sym = int(n), float(budget), float(memory), sym == "1"
class OverMemory(Exception):
    pass
def watch(s):
    if s.peak_rss > memory:
        raise OverMemory
warm = compile_network(load_protocol(path), build_topology("ring", 3), semantics)
check_network(warm, symmetry=True)
check_livelock_reduced(warm)
start = time.perf_counter()
net = compile_network(load_protocol(path), build_topology(topo, n), semantics)
try:
    if prop == "livelock":
        r = (check_livelock_reduced if sym else check_livelock)(net, Limits(time_limit=budget),
                                                               watch)
    else:
        r = check_network(net, Limits(time_limit=budget), watch, symmetry=sym)
except OverMemory:
    print(json.dumps({"verdict": "memory budget", "elapsed": time.perf_counter() - start}))
    sys.exit(0)
s = r.stats
verdict = r.kind if r.verdict == "violated" else r.verdict
if r.verdict == "inconclusive":  # which limit: the time budget, or the state store full
    verdict = f"inconclusive ({r.limit})"
out = {"verdict": verdict, "states": s.states,
       "elapsed": time.perf_counter() - start, "rss": s.peak_rss,
       # reduced, a report without symmetry is the unreduced probe's livelock
       "group": r.symmetry.group_size if r.symmetry else "probe" if sym else 1,
       "full": r.symmetry.states_full if r.symmetry else s.states,
       "lifted": r.symmetry.lifted if r.symmetry else None}
print(json.dumps(out))
"""


def run(protocol: str, topo: str, n: int, budget: float, memory: float, sym: bool,
        prop: str = "safety", semantics: str = "untimed") -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, protocol, topo, str(n), str(budget),
                          str(memory), "1" if sym else "0", prop, semantics],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{topo} N={n} failed:\n{out.stderr}")
    return json.loads(out.stdout)


def row(protocol: str, topo: str, n: int, sym: bool, r: dict) -> str:
    name = os.path.basename(protocol).removesuffix(".yaml")
    if "states" not in r:
        return (f"| {name} | {topo} | {n} | {'on' if sym else 'off'} | | | | "
                f"{r['elapsed']:.1f} | > budget | {r['verdict']} |")
    lifted = "" if r.get("lifted") is None else f" ({r['lifted']:,} lifted)"
    group = "— (unreduced probe)" if r["group"] == "probe" else f"{r['group']:,}"
    return (f"| {name} | {topo} | {n} | {'on' if sym else 'off'} | {group} | "
            f"{r['states']:,} | {r['full']:,}{lifted} | {r['elapsed']:.1f} | "
            f"{r['rss'] / 2**20:,.0f} | {r['verdict']} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocols", default="examples/protocols/acs_symmetric.yaml,"
                                           "examples/protocols/acs_naive.yaml")
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per check")
    ap.add_argument("--memory-gib", type=float, default=8.0, help="peak RSS per check")
    ap.add_argument("--topologies", default="ring,complete")
    ap.add_argument("--min-n", type=int, default=2, help="first N (a rerun of the largest)")
    ap.add_argument("--max-n", type=int, default=10)
    ap.add_argument("--unreduced", action="store_true", help="also run without reduction")
    ap.add_argument("--property", choices=("safety", "livelock"), default="safety")
    ap.add_argument("--time", choices=("untimed", "discrete"), default="untimed")
    args = ap.parse_args()
    memory = args.memory_gib * 2**30
    print(f"# budget {args.budget:g} s and {args.memory_gib:g} GiB per check; "
          f"{args.property}, {args.time}")
    print(f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    print("| protocol | topology | N | symmetry | group | states stored | unreduced states | "
          "time [s] | peak RSS [MiB] | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for protocol in args.protocols.split(","):
        for topo in args.topologies.split(","):
            for sym in (True, False) if args.unreduced else (True,):
                largest = None
                for n in range(args.min_n, args.max_n + 1):
                    r = run(protocol, topo, n, args.budget, memory, sym, args.property,
                            args.time)
                    print(row(protocol, topo, n, sym, r), flush=True)
                    if r["verdict"].startswith("inconclusive") or r["verdict"] == "memory budget":
                        break
                    largest = n
                print(f"| largest N: **{largest}** | {topo} | | {'on' if sym else 'off'} "
                      "| | | | | | |", flush=True)


if __name__ == "__main__":
    main()
