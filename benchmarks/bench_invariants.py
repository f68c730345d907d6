"""What compiling a network's invariants costs: the truth table of every invariant instance
(`fsmspec.lang.invariants.compile_invariants`), timed in `compile_network` after a warm-up.

    python benchmarks/bench_invariants.py [--repeat 3]

Cases: the shipped protocols' invariants on the complete graph of 6 (split per vehicle pair,
small tables), and an invariant that cannot be split — any(...) over every link machine plus a
resource, on the line of 3 and the complete graph of 3 (one table of 6^4 x 5 and one of
6^6 x 7 = 326,592 entries; the cap is 2^20).
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from fsmspec import build_topology, compile_network, parse_protocol_text
from tests.fsmspec.test_invariants import BASE  # one link template, a modem, a FIFO

ROOT = Path(__file__).resolve().parents[1]
ANY = ('  some-busy: "any(link(i, j) == Busy for i in vehicles for j in neighbours(i)) '
       'or owns(link(0, 1), modem)"\n')


def cases():
    for name in ("acs", "scs"):
        text = (ROOT / "examples" / "protocols" / f"{name}.yaml").read_text(encoding="utf-8")
        yield f"{name}.yaml complete 6", text, "complete", 6
    yield "any(...) line 3", BASE + ANY, "line", 3
    yield "any(...) complete 3", BASE + ANY, "complete", 3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, python "
          f"{platform.python_version()}")
    print(f"{'case':28} {'instances':>9} {'entries':>10} {'compile (best)':>15}")
    for label, text, topo, n in cases():
        protocol, _ = parse_protocol_text(text, "bench.yaml")
        graph = build_topology(topo, n)
        compile_network(protocol, graph)  # warm-up: kernels loaded
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            net = compile_network(protocol, graph)
            best = min(best, time.perf_counter() - t0)
        entries = len(net.invariant_program) - 1 - sum(2 + 3 * len(c.slots)
                                                       for c in net.conjuncts)
        print(f"{label:28} {len(net.conjuncts):>9,} {entries:>10,} {best:>13.3f} s")


if __name__ == "__main__":
    main()
