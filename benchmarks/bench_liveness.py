"""The livelock check against the deadlock check: time and memory on the same networks, each
check in a fresh process (compiled engine, kernels warmed up on a small network first).

    PYTHONPATH=. python benchmarks/bench_liveness.py [--cases acs_v2:ring:3,...]
        [--limit 120] [--max-states S] [--only livelock]

A case is protocol:topology:N, with :discrete for discrete time. bytes/state = (peak RSS of the
run - RSS before checking) / reachable states: for the livelock check it counts the packed
store, the hash table, the parents and the arrays of the component search (fsmspec.checks.fairscc:
one int32 per state, the DFS path and Pearce's stack).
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
from fsmspec.checks.liveness import check_livelock
from verify import Limits
path, topo, n, limit, prop = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), \
    sys.argv[5]
time = sys.argv[6]
max_states = int(sys.argv[7]) if sys.argv[7] != "none" else None
run = check_livelock if prop == "livelock" else check_network
net = compile_network(load_protocol(path), build_topology(topo, n), time)
run(compile_network(load_protocol(path), build_topology("line", 2), time))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
r = run(net, Limits(max_states, limit))
s = r.stats
print(json.dumps({"verdict": r.verdict, "states": s.states, "transitions": s.transitions,
                  "elapsed": s.elapsed, "components": r.components,
                  "bytes_per_state": (s.peak_rss - base) / max(s.states, 1)}))
"""

CASES = ("acs_v2:ring:3,scs_v2:ring:3,acs_naive:ring:3,scs_naive:ring:3,acs_naive:ring:4,"
         "scs_naive:ring:4,acs_v2:complete:3")


def run(protocol: str, topo: str, n: int, limit: float, prop: str,
        time: str = "untimed", max_states: int | None = None) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, protocol, topo, str(n), str(limit), prop,
                          time, str(max_states or "none")], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{protocol} {topo} N={n} ({prop}) failed:\n{out.stderr}")
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=CASES,
                    help="protocol:topology:N[:discrete], comma-separated")
    ap.add_argument("--limit", type=float, default=120.0, help="seconds per check")
    ap.add_argument("--max-states", type=int, default=None,
                    help="states limit per check (the livelock check then searches those stored)")
    ap.add_argument("--only", choices=("deadlock", "livelock"), default=None,
                    help="run one of the two checks")
    args = ap.parse_args()
    cut = f", max states {args.max_states:,}" if args.max_states else ""
    print(f"# time limit {args.limit:g} s per check{cut}; machine: "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    print("| protocol | topology | N | time | property | verdict | states | transitions | "
          "components | time [s] | bytes/state |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for case in args.cases.split(","):
        name, topo, n, *rest = case.split(":")
        time = rest[0] if rest else "untimed"
        for prop in (args.only,) if args.only else ("deadlock", "livelock"):
            r = run(f"examples/protocols/{name}.yaml", topo, int(n), args.limit, prop, time,
                    args.max_states)
            comps = "" if r["components"] is None else f"{r['components']:,}"
            print(f"| {name} | {topo} | {n} | {time} | {prop} | {r['verdict']} | {r['states']:,} | "
                  f"{r['transitions']:,} | {comps} | {r['elapsed']:.2f} | "
                  f"{r['bytes_per_state']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
