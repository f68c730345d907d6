"""Checker throughput: states/s, bytes/state and time for a protocol on growing rings and
complete graphs, each run in a fresh process so that memory is measured per run, for both
engines: "compiled" (fsmspec.fastcheck) and "python" (verify.explore).

    python benchmarks/bench_checker.py [--protocol examples/protocols/acs.yaml] [--limit 60]
        [--engines compiled,python] [--max-n 8]

bytes/state = (peak RSS of the run - RSS before exploring) / stored states, which counts the
visited set, the parent array and the state tuples (everything the search keeps per state).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

CHILD = r"""
import json, resource, sys
from fsmspec import load_protocol, build_topology, compile_network, check_network
from verify import Limits
path, topo, n, limit = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
engine = sys.argv[5]
net = compile_network(load_protocol(path), build_topology(topo, n))
check_network(compile_network(load_protocol(path), build_topology("line", 2)), engine=engine)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
r = check_network(net, Limits(time_limit=limit), engine=engine)
s = r.stats
print(json.dumps({"verdict": r.verdict, "states": s.states, "transitions": s.transitions,
                  "elapsed": s.elapsed, "rate": s.states_per_s,
                  "bytes_per_state": (s.peak_rss - base) / max(s.states, 1)}))
"""


def run(protocol: str, topo: str, n: int, limit: float, engine: str) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, protocol, topo, str(n), str(limit), engine],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{topo} N={n} ({engine}) failed:\n{out.stderr}")
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol", default="examples/protocols/acs.yaml")
    ap.add_argument("--limit", type=float, default=60.0, help="seconds per check")
    ap.add_argument("--max-n", type=int, default=8)
    ap.add_argument("--engines", default="compiled,python")
    ap.add_argument("--topologies", default="ring,complete")
    args = ap.parse_args()
    print(f"# {args.protocol}, time limit {args.limit:g} s per check")
    print(f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print("| engine | topology | N | verdict | states | time [s] | states/s | bytes/state |")
    print("|---|---|---|---|---|---|---|---|")
    for engine in args.engines.split(","):
        for topo in args.topologies.split(","):
            largest = None
            for n in range(2, args.max_n + 1):
                r = run(args.protocol, topo, n, args.limit, engine)
                print(f"| {engine} | {topo} | {n} | {r['verdict']} | {r['states']:,} | "
                      f"{r['elapsed']:.2f} | {r['rate']:,.0f} | {r['bytes_per_state']:.1f} |",
                      flush=True)
                if r["verdict"] == "inconclusive":
                    break
                largest = n
            print(f"| {engine} | {topo} | largest N within {args.limit:g} s: {largest} "
                  "| | | | | |")


if __name__ == "__main__":
    main()
