"""The compositional check (`--compositional`): time to a verdict as N grows, ACS and SCS on
rings and complete graphs, untimed and under discrete time; each check in a fresh process.

    PYTHONPATH=. python benchmarks/bench_compositional.py [--max-n 10] [--protocols acs_v2,scs_v2]

Time includes compiling the full network (its invariant tables are what the link networks are
checked against) and building every link network. States are those of the link networks,
summed; the largest link network is given too. Peak RSS of the child process.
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
path, topo, n, timing = sys.argv[1:5]
p = load_protocol(path)
check_network(compile_network(p, build_topology("ring", 3), timing),
              properties=("deadlock", "invariants"), compositional=True)  # warm the kernels
start = time.perf_counter()
net = compile_network(p, build_topology(topo, int(n)), timing)
r = check_network(net, properties=("deadlock", "invariants"), compositional=True)
print(json.dumps({"verdict": r.verdict, "states": r.stats.states,
                  "links": r.composition.links, "largest": r.composition.largest,
                  "elapsed": time.perf_counter() - start, "rss": r.stats.peak_rss}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=10)
    ap.add_argument("--protocols", default="acs_v2,scs_v2")
    args = ap.parse_args()
    print(f"# machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; load average {os.getloadavg()[0]:.2f}")
    print("| protocol | time | topology | N | verdict | links | largest link network | "
          "states (summed) | time [s] | peak RSS [MiB] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.protocols.split(","):
        path = f"examples/protocols/{name}.yaml"
        for timing in ("untimed", "discrete"):
            for topo in ("ring", "complete"):
                for n in range(2, args.max_n + 1):
                    out = subprocess.run([sys.executable, "-c", CHILD, path, topo, str(n),
                                          timing], capture_output=True, text=True)
                    if out.returncode:
                        raise SystemExit(out.stderr)
                    r = json.loads(out.stdout)
                    print(f"| {name} | {timing} | {topo} | {n} | {r['verdict']} | "
                          f"{r['links']} | {r['largest']:,} | {r['states']:,} | "
                          f"{r['elapsed']:.2f} | {r['rss'] / 2**20:.0f} |", flush=True)
    print(f"# load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
