"""Time to verdict: fsmspec (compiled engine) against SPIN on the exported Promela model.

    PYTHONPATH=. python benchmarks/bench_vs_spin.py [--examples acs,scs,...] [--max-n 6]
        [--limit 300] [--ours-limit 60] [--topologies ring,complete] [--property livelock]
        [--time discrete] [--search dfs] [--spin-search bfs]

For each example (default: every examples/protocols/*.yaml; with `--time discrete`, those
with a `time:` section, exported with their clocks and tick) and topology,
N grows from 2 until SPIN needs over --limit s (that row is printed, then the next topology)
or N passes --max-n. SPIN runs first; its time includes `fsmspec export --promela`,
`spin -o2 -a`, `gcc -O2 -DNOREDUCE -DSAFETY` and `./pan` (exact state storage, stop at the
first error), killed after --limit s. fsmspec then runs with `Limits(time_limit=T)`: T = --limit
where SPIN finished, and the shorter --ours-limit where SPIN timed out (that row only has to
show SPIN > --limit); it reports "inconclusive" with the states stored and the limit it hit
(T, or the state store full at 2^31 - 2 states, verify/fastbfs.py MAX_ROWS). fsmspec's
time includes loading the protocol and compiling the network (the numba kernels are loaded by a
warm-up check first). The last column is SPIN time / fsmspec time where both reached a verdict.

With `--property livelock` both search for weakly fair non-progress cycles instead: the model is
exported with `livelock=True`, built with `gcc -O2 -DNOREDUCE -DNP -DNFAIR=<processes + 3>`
and searched with `./pan -l -f` (stops at the first cycle); fsmspec runs `check_livelock`.

`--search dfs` makes fsmspec search depth-first, as SPIN's pan does by default;
`--spin-search bfs` builds pan with `-DBFS` instead (SPIN's breadth-first search, safety only,
whose counterexamples are shortest, as fsmspec's default's are): like against like in both
search orders.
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
from fsmspec.checks.liveness import check_livelock
from fsmspec.output.promela import export_promela, pan_flags
from verify import Limits

ROOT = Path(__file__).resolve().parents[1] / "examples" / "protocols"
EXAMPLES = ("acs", "scs", "acs_naive", "scs_naive", "acs_v1", "scs_v1", "acs_v2", "scs_v2",
            "acs_symmetric", "ranging")


def spin_verdict(net, limit: float, livelock: bool = False,
                 search: str = "dfs") -> tuple[str, int, float]:
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        text = export_promela(net, livelock=livelock)
        Path(tmp, "model.pml").write_text(text)
        subprocess.run(["spin", "-o2", "-a", "model.pml"], cwd=tmp, check=True,
                       capture_output=True)
        subprocess.run(["gcc", "-O2", *pan_flags(text, livelock),
                        *(["-DBFS"] if search == "bfs" else []), "-DMEMLIM=16000", "-o", "pan",
                        "pan.c"], cwd=tmp, check=True, capture_output=True)
        left = limit - (time.perf_counter() - start)
        try:
            out = subprocess.run(["./pan", "-m10000000", *(["-l", "-f"] if livelock else [])],
                                 cwd=tmp, capture_output=True, text=True,
                                 timeout=max(left, 0.01)).stdout
        except subprocess.TimeoutExpired:
            return "timeout", 0, time.perf_counter() - start
    elapsed = time.perf_counter() - start
    m = re.search(r"([\d.e+]+) states, stored", out)
    states = int(float(m.group(1))) if m else 0
    if re.search(r"^pan:\d+: non-progress cycle", out, re.M):
        return "livelock", states, elapsed
    if re.search(r"^pan:\d+: invalid end state", out, re.M):
        return "deadlock", states, elapsed
    if re.search(r"^pan:\d+: assertion violated", out, re.M):
        return "violation", states, elapsed
    if "reached -DMEMLIM bound" in out or "out of memory" in out:
        return "out of memory", states, elapsed
    if "max search depth too small" in out:
        return "depth limit", states, elapsed
    errors = re.search(r"errors: (\d+)", out)
    if not m or not errors or int(errors.group(1)) or re.search(r"^pan: error", out, re.M):
        return "error", states, elapsed  # e.g. "VECTORSZ too small": no verdict, not "holds"
    return "holds", states, elapsed


def ours(path: str, topo: str, n: int, limit: float, search: str = "bfs",
         livelock: bool = False, semantics: str = "untimed") -> tuple[str, int, float]:
    start = time.perf_counter()
    net = compile_network(load_protocol(path), build_topology(topo, n), semantics)
    r = check_livelock(net, Limits(time_limit=limit)) if livelock else \
        check_network(net, Limits(time_limit=limit), search=search)
    verdict = r.kind if r.verdict == "violated" else r.verdict
    if r.verdict == "violated" and r.at_least is not None:  # the breadth-first search stopped
        verdict = f"{r.kind} (depth-first probe; {r.limit})"
    if r.verdict == "inconclusive":  # which limit: the time limit, or the state store full
        verdict = f"inconclusive ({r.limit})"
    return verdict, r.stats.states, time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", default=",".join(EXAMPLES),
                    help="names of examples/protocols/*.yaml")
    ap.add_argument("--max-n", type=int, default=6)
    ap.add_argument("--limit", type=float, default=300.0, help="SPIN seconds per check")
    ap.add_argument("--ours-limit", type=float, default=60.0,
                    help="fsmspec seconds per check where SPIN timed out")
    ap.add_argument("--topologies", default="ring,complete")
    ap.add_argument("--search", choices=("bfs", "dfs"), default="bfs",
                    help="fsmspec's search order (SPIN's pan searches depth-first)")
    ap.add_argument("--spin-search", choices=("dfs", "bfs"), default="dfs",
                    help="SPIN's search order (bfs: pan built with -DBFS, shortest trails; "
                         "safety only)")
    ap.add_argument("--property", choices=("safety", "livelock"), default="safety",
                    help="deadlocks and invariants (default), or weakly fair non-progress "
                         "cycles")
    ap.add_argument("--time", choices=("untimed", "discrete"), default="untimed",
                    help="the semantics of both (discrete: only examples with a time: section)")
    args = ap.parse_args()
    livelock = args.property == "livelock"
    if livelock and args.spin_search == "bfs":
        sys.exit("SPIN's breadth-first search (-DBFS) checks safety only")
    if shutil.which("spin") is None:
        sys.exit("spin is not installed (apt-get install spin)")
    print(f"# machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; SPIN limit {args.limit:g} s, fsmspec limit "
          f"{args.limit:g} s ({args.ours_limit:g} s where SPIN timed out); property "
          f"{args.property}; time {args.time}; fsmspec search {args.search}; SPIN search "
          f"{args.spin_search}; load average {os.getloadavg()[0]:.2f}")
    print("| protocol | topology | N | fsmspec verdict | fsmspec states | fsmspec [s] | "
          "SPIN verdict | SPIN states | SPIN [s] | SPIN / fsmspec |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    warm = compile_network(load_protocol(str(ROOT / "acs.yaml")), build_topology("ring", 2))
    check_livelock(warm) if livelock else check_network(warm, search=args.search)  # warm-up
    for name in args.examples.split(","):
        path = str(ROOT / f"{name}.yaml")
        if args.time == "discrete" and load_protocol(path).time is None:
            continue  # no time: section, no discrete semantics
        for topo in args.topologies.split(","):
            for n in range(2, args.max_n + 1):
                net = compile_network(load_protocol(path), build_topology(topo, n), args.time)
                sv, sst, stime = spin_verdict(net, args.limit, livelock, args.spin_search)
                del net
                spin_done = sv != "timeout"
                v, st, t = ours(path, topo, n, args.limit if spin_done else args.ours_limit,
                                args.search, livelock, args.time)
                decided = sv in ("holds", "deadlock", "violation", "livelock")  # not out of memory
                ratio = f"{stime / t:.1f}" if decided and "inconclusive" not in v else ""
                spin_states = f"{sst:,}" if spin_done else ""
                spin_v = f"> {args.limit:g} s" if not spin_done else sv
                print(f"| {name} | {topo} | {n} | {v} | {st:,} | {t:.2f} | {spin_v} | "
                      f"{spin_states} | {stime:.2f} | {ratio} |", flush=True)
                if not spin_done:
                    break


if __name__ == "__main__":
    main()
