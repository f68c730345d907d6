"""What the livelock check's early searches cost when there is no livelock, and save when
there is one: `check_livelock` with the states stored so far searched at EARLY_FIRST,
EARLY_FIRST * EARLY_FACTOR, ... states, or (first = a number past the state count) only at the
end.

    PYTHONPATH=. python benchmarks/bench_early_livelock.py PROTOCOL TOPOLOGY N TIME FIRST

e.g. `acs ring 4 discrete 65536` (the default schedule) against `acs ring 4 discrete
10000000000000` (no early search); run them alternately, each in a fresh process.
"""

from __future__ import annotations

import sys
import time

import fsmspec.checks.liveness as liveness
from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.liveness import check_livelock


def main() -> None:
    name, topo, n, semantics, first = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], \
        int(sys.argv[5])
    liveness.EARLY_FIRST = first
    net = compile_network(load_protocol(f"examples/protocols/{name}.yaml"),
                          build_topology(topo, n), semantics)
    start = time.perf_counter()
    r = check_livelock(net)
    elapsed = time.perf_counter() - start
    print(name, topo, n, semantics, "first", first, r.verdict, r.stats.states, r.components,
          f"{elapsed:.2f}s", f"{r.stats.peak_rss / 2**20:.0f}MiB")


if __name__ == "__main__":
    main()
