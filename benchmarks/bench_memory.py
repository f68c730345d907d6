"""Does `fsmspec check --max-memory` keep the process under its limit? Each case runs the CLI
in a child process and reads the child's peak resident memory from the kernel (wait4), beside
the verdict, the limit that stopped it and the states.

    python benchmarks/bench_memory.py [--limit 1G] [--quick]

Cases (acs.yaml): the safety search on the complete graph of 4 under discrete time (more than
551 M states: it must stop at the limit), the livelock check there (its states cap comes from
the memory left), and the livelock check on the ring of 4 untimed (a livelock whose fair
component is large: the lasso is built within the limit).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ACS = str(ROOT / "examples" / "protocols" / "acs_v2.yaml")


def cases(quick: bool) -> list[tuple[str, list[str]]]:
    out = [("safety, complete 4, discrete", ["-n", "4", "-t", "complete", "--time", "discrete",
                                             "-p", "deadlock,invariants"]),
           ("livelock, complete 4, discrete", ["-n", "4", "-t", "complete", "--time", "discrete",
                                               "-p", "livelock"]),
           ("livelock, ring 4, untimed", ["-n", "4", "-t", "ring", "-p", "livelock"])]
    return out[2:] if quick else out


def run(args: list[str], limit: str) -> tuple[dict, int, float]:
    """(the JSON report of the one search, the child's peak RSS in bytes, seconds)."""
    cmd = [sys.executable, "-m", "fsmspec.cli.main", "check", ACS, *args, "--max-memory", limit,
           "--json"]
    t0 = time.perf_counter()
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                          cwd=ROOT) as child:
        out = child.stdout.read() if child.stdout else b""
        _, _, usage = os.wait4(child.pid, 0)
        child.returncode = 0  # reaped here; Popen must not wait again
    return json.loads(out)["runs"][0], usage.ru_maxrss * 1024, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", default="1G", help="--max-memory for every case")
    ap.add_argument("--quick", action="store_true", help="the last case only")
    args = ap.parse_args()
    print(f"# {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"--max-memory {args.limit}")
    print("| case | verdict | stopped at | states | peak RSS | time |")
    print("|---|---|---|---|---|---|")
    for name, cli in cases(args.quick):
        report, peak, seconds = run(cli, args.limit)
        print(f"| {name} | {report['verdict']} | {report.get('limit') or '-'} | "
              f"{report['statistics']['states']:,} | {peak / 2**20:,.0f} MiB | {seconds:.1f} s |",
              flush=True)


if __name__ == "__main__":
    main()
