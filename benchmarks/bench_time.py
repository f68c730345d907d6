"""Untimed against discrete time: verdict, states and time of the compiled checker per protocol,
tick, N and topology, each check in a fresh process after a warm-up check.

    python benchmarks/bench_time.py [--protocols examples/protocols/acs_v2.yaml,...]
        [--ticks 10,5] [--sizes 2,3] [--topologies line,ring] [--limit 120]

A protocol without a `time:` section is checked under discrete time with `time: {tick: T}`
added for each T of --ticks (its timeouts must be multiples of T); one with a section uses its
own tick. Times are the checker's exploration time (compile and kernel loading excluded).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

CHILD = r"""
import json, sys
from fsmspec import build_topology, check_network, compile_network, parse_protocol_text
from verify import Limits
text, topo, n, time, limit = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], \
    float(sys.argv[5])
protocol, _ = parse_protocol_text(text, "bench.yaml")
check_network(compile_network(protocol, build_topology("line", 2), time), engine="compiled")
net = compile_network(protocol, build_topology(topo, n), time)
r = check_network(net, Limits(time_limit=limit), engine="compiled")
s = r.stats
print(json.dumps({"verdict": r.kind if r.verdict == "violated" else r.verdict,
                  "states": s.states, "depth": s.depth, "elapsed": s.elapsed,
                  "rate": s.states_per_s}))
"""


def run(text: str, topo: str, n: int, time: str, limit: float) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, text, topo, str(n), time, str(limit)],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{topo} N={n} ({time}) failed:\n{out.stderr}")
    return json.loads(out.stdout)


def variants(path: str, ticks: list[str]) -> list[tuple[str, str, str]]:
    """(label, time, protocol text) to check for one file."""
    text = open(path, encoding="utf-8").read()
    out = [("untimed", "untimed", text)]
    if any(line.startswith("time:") for line in text.splitlines()):
        return out + [("discrete (own tick)", "discrete", text)]
    return out + [(f"discrete, tick {t} s", "discrete", f"time: {{tick: {t}}}\n{text}")
                  for t in ticks]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocols", default="examples/protocols/acs_v2.yaml,"
                                           "examples/protocols/scs_v2.yaml")
    ap.add_argument("--ticks", default="10,5")
    ap.add_argument("--sizes", default="2,3")
    ap.add_argument("--topologies", default="line,ring")
    ap.add_argument("--limit", type=float, default=120.0, help="seconds per check")
    args = ap.parse_args()
    print(f"# compiled engine, time limit {args.limit:g} s per check")
    print(f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print("| protocol | semantics | topology | N | verdict | states | depth | time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for path in args.protocols.split(","):
        name = os.path.basename(path).removesuffix(".yaml")
        for label, time, text in variants(path, args.ticks.split(",")):
            for topo in args.topologies.split(","):
                for n in (int(x) for x in args.sizes.split(",")):
                    r = run(text, topo, n, time, args.limit)
                    print(f"| {name} | {label} | {topo} | {n} | {r['verdict']} | "
                          f"{r['states']:,} | {r['depth']} | {r['elapsed']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
