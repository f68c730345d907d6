"""Time to verdict: fsmspec (compiled engine) against SPIN on the exported Promela model.

    python benchmarks/bench_vs_spin.py [--max-n 4] [--limit 300] [--topologies ring,complete]

SPIN's time includes `fsmspec export --promela`, `spin -o2 -a`, `gcc -O2 -DNOREDUCE -DSAFETY`
and `./pan` (exact state storage, stop at the first error). fsmspec's time includes loading the
protocol and compiling the network. Each example grows in N until SPIN needs over --limit s.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fsmspec import build_topology, check_network, compile_network, load_protocol
from fsmspec.promela import export_promela

EXAMPLES = ("acs", "scs", "acs_naive", "scs_naive")


def spin_verdict(net, limit: float) -> tuple[str, int, float]:
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "model.pml").write_text(export_promela(net))
        subprocess.run(["spin", "-o2", "-a", "model.pml"], cwd=tmp, check=True,
                       capture_output=True)
        subprocess.run(["gcc", "-O2", "-DNOREDUCE", "-DSAFETY", "-DMEMLIM=16000", "-o", "pan",
                        "pan.c"], cwd=tmp, check=True, capture_output=True)
        try:
            out = subprocess.run(["./pan", "-m10000000"], cwd=tmp, capture_output=True,
                                 text=True, timeout=limit).stdout
        except subprocess.TimeoutExpired:
            return "timeout", 0, time.perf_counter() - start
    elapsed = time.perf_counter() - start
    states = int(re.search(r"([\d.e+]+) states, stored", out).group(1).split(".")[0])
    if re.search(r"^pan:\d+: invalid end state", out, re.M):
        return "deadlock", states, elapsed
    if re.search(r"^pan:\d+: assertion violated", out, re.M):
        return "violation", states, elapsed
    return "holds", states, elapsed


def ours(path: str, topo: str, n: int) -> tuple[str, int, float]:
    start = time.perf_counter()
    net = compile_network(load_protocol(path), build_topology(topo, n))
    r = check_network(net)
    verdict = r.kind if r.verdict == "violated" else r.verdict
    return verdict, r.stats.states, time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=4)
    ap.add_argument("--limit", type=float, default=300.0, help="SPIN seconds per check")
    ap.add_argument("--topologies", default="ring,complete")
    args = ap.parse_args()
    if shutil.which("spin") is None:
        sys.exit("spin is not installed (apt-get install spin)")
    print(f"# machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; SPIN limit {args.limit:g} s")
    print("| protocol | topology | N | fsmspec verdict | fsmspec states | fsmspec [s] | "
          "SPIN verdict | SPIN states | SPIN [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    root = Path(__file__).resolve().parents[1] / "examples" / "protocols"
    for name in EXAMPLES:
        for topo in args.topologies.split(","):
            for n in range(2, args.max_n + 1):
                path = str(root / f"{name}.yaml")
                v, st, t = ours(path, topo, n)
                net = compile_network(load_protocol(path), build_topology(topo, n))
                sv, sst, stime = spin_verdict(net, args.limit)
                print(f"| {name} | {topo} | {n} | {v} | {st:,} | {t:.2f} | {sv} | {sst:,} | "
                      f"{stime:.2f} |", flush=True)
                if sv == "timeout":
                    break


if __name__ == "__main__":
    main()
