"""Scale: the safety check (deadlock, invariants) of one protocol under discrete time with each
store, and on a local Dask cluster against the single process, each run in a fresh process
after a warm-up check that loads the cached kernels.

    python benchmarks/bench_scale.py [--protocol examples/protocols/acs.yaml] [--time discrete]
        [--cases ring:3,ring:4] [--modes exact,hashcompact,bitstate,workers2]
        [--limit 600] [--max-memory 20G]

A mode is a store (exact, hashcompact, bitstate) or workersN (the exact store on a local
cluster of N processes, cluster start-up excluded). Prints one Markdown row per case and mode:
verdict, states, depth, time, peak memory (the driver's or, distributed, the largest
worker's) and the store's expected omissions.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, sys, time
from fsmspec import build_topology, check_network, compile_network, load_protocol
from verify import Limits
path, topo, n, semantics, mode, limit, memory = sys.argv[1:8]
protocol = load_protocol(path)
props = ("deadlock", "invariants") if protocol.invariants else ("deadlock",)
limits = Limits(time_limit=float(limit), max_memory=int(memory))
kw, owned = {}, ()
if mode.startswith("workers"):
    from dask.distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=int(mode[7:]), threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None, memory_limit=0)
    client = Client(cluster)
    kw, owned = {"scheduler": client}, (client, cluster)
else:
    kw = {"store": mode}
warm = compile_network(protocol, build_topology("line", 2), semantics)
check_network(warm, properties=props, **kw)
net = compile_network(protocol, build_topology(topo, int(n)), semantics)
r = check_network(net, limits, properties=props, **kw)
for thing in owned:
    thing.close()
s = r.stats
print(json.dumps({"verdict": r.kind if r.verdict == "violated" else r.verdict,
                  "limit": r.limit, "states": s.states, "depth": s.depth,
                  "elapsed": s.elapsed, "peak": s.peak_rss,
                  "omissions": r.store.expected_omissions if r.store else None}))
"""


def run(path: str, topo: str, n: int, semantics: str, mode: str, limit: float,
        memory: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, path, topo, str(n), semantics, mode,
                          str(limit), str(memory)], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{topo} N={n} {mode} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol", default="examples/protocols/acs.yaml")
    ap.add_argument("--time", default="discrete")
    ap.add_argument("--cases", default="ring:3,ring:4")
    ap.add_argument("--modes", default="exact,hashcompact,bitstate,workers2")
    ap.add_argument("--limit", type=float, default=600.0)
    ap.add_argument("--max-memory", type=int, default=20 << 30)
    args = ap.parse_args()
    print("| case | mode | verdict | states | depth | time | peak memory | expected missed |")
    print("|---|---|---|---|---|---|---|---|")
    for case in args.cases.split(","):
        topo, n = case.split(":")
        for mode in args.modes.split(","):
            r = run(args.protocol, topo, int(n), args.time, mode, args.limit, args.max_memory)
            verdict = r["verdict"] + (f" ({r['limit']})" if r["limit"] else "")
            missed = "" if r["omissions"] is None else f"{r['omissions']:.2g}"
            print(f"| {topo} {n} | {mode} | {verdict} | {r['states']:,} | {r['depth']} | "
                  f"{r['elapsed']:.1f} s | {r['peak'] / 2**20:,.0f} MiB | {missed} |",
                  flush=True)


if __name__ == "__main__":
    main()
