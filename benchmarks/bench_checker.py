"""Checker throughput: states/s, bytes/state and time for a protocol on growing rings and
complete graphs, each run in a fresh process so that memory is measured per run, for both
engines: "compiled" (fsmspec.checks.safety) and "python" (verify.explore).

    python benchmarks/bench_checker.py [--protocol examples/protocols/acs_v2.yaml] [--limit 60]
        [--engines compiled,python] [--max-n 8] [--min-n 2] [--threads 1,2]

--threads runs the compiled engine with each FSMSPEC_THREADS value in turn, interleaved per
row (one thread, or fsmspec.checks.safety's two-thread breadth-first search), so that both are
measured under the same load.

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


def run(protocol: str, topo: str, n: int, limit: float, engine: str,
        threads: str = "") -> dict:
    env = dict(os.environ, **({"FSMSPEC_THREADS": threads} if threads else {}))
    out = subprocess.run([sys.executable, "-c", CHILD, protocol, topo, str(n), str(limit), engine],
                         capture_output=True, text=True, env=env)
    if out.returncode != 0:
        raise SystemExit(f"{topo} N={n} ({engine}) failed:\n{out.stderr}")
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol", default="examples/protocols/acs_v2.yaml")
    ap.add_argument("--limit", type=float, default=60.0, help="seconds per check")
    ap.add_argument("--max-n", type=int, default=8)
    ap.add_argument("--min-n", type=int, default=2)
    ap.add_argument("--threads", default="", help="e.g. 1,2 (compiled engine)")
    ap.add_argument("--engines", default="compiled,python")
    ap.add_argument("--topologies", default="ring,complete")
    args = ap.parse_args()
    print(f"# {args.protocol}, time limit {args.limit:g} s per check")
    print(f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print("| engine | threads | topology | N | verdict | states | time [s] | states/s | "
          "bytes/state |")
    print("|---|---|---|---|---|---|---|---|---|")
    for engine in args.engines.split(","):
        tries = args.threads.split(",") if args.threads and engine == "compiled" else [""]
        for topo in args.topologies.split(","):
            largest: dict[str, int | None] = dict.fromkeys(tries)
            for n in range(args.min_n, args.max_n + 1):
                stop = True
                for threads in tries:
                    r = run(args.protocol, topo, n, args.limit, engine, threads)
                    print(f"| {engine} | {threads or 'default'} | {topo} | {n} | {r['verdict']} "
                          f"| {r['states']:,} | {r['elapsed']:.2f} | {r['rate']:,.0f} | "
                          f"{r['bytes_per_state']:.1f} |", flush=True)
                    if r["verdict"] != "inconclusive":
                        largest[threads], stop = n, False
                if stop:
                    break
            for threads, n in largest.items():
                print(f"| {engine} | {threads or 'default'} | {topo} | largest N within "
                      f"{args.limit:g} s: {n} | | | | | |")


if __name__ == "__main__":
    main()
