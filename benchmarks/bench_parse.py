"""How long does `fsmspec validate` take on large generated protocol files? Each case is a
file an adversarial review found quadratic (or unbounded): it times `parse_protocol_text`
(load, validate, warnings) on sizes that double, so linear growth shows as a ratio near 2.

    python benchmarks/bench_parse.py [--quick]

Cases: a signal list (10,000 .. 40,000 names), a chain of states (1,250 .. 5,000 states and
transitions), misspelt references among 5,000 signals (50 .. 200, each with a did-you-mean),
and a billion-laughs alias file (refused at the alias cap); --quick runs the smallest size of
each. Then large protocols (20,000 .. 100,000 transitions of a template of 100 states, 7.8 MB
at 100,000), each in a fresh process: wall and CPU time and the process's peak memory.

    python benchmarks/bench_parse.py --transitions-only  # the large protocols only
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time

from fsmspec import parse_protocol_text
from textio.errors import SpecError

HEAD = "protocol: p\nsignals: [a]\ntemplates:\n  m:\n    states:\n"


def signals(n: int) -> str:
    names = ", ".join(f"s{i}" for i in range(n))
    return HEAD.replace("signals: [a]", f"signals: [{names}]") + \
        "      A: {initial: true, end: true}\n"


def chain(n: int) -> str:
    states = "".join(f"      S{i}: {{{'initial: true, ' if i == 0 else ''}end: true}}\n"
                     for i in range(n))
    steps = "".join(f"      - {{from: S{i}, to: S{i + 1}}}\n" for i in range(n - 1))
    return HEAD + states + "    transitions:\n" + steps


def misspelt(n: int) -> str:
    names = ", ".join(f"signal_name_{i}" for i in range(5000))
    steps = "".join(f"      - {{from: A, to: A, on: {{receive: sgnal_name_{i}x}}}}\n"
                    for i in range(n))
    return (HEAD.replace("signals: [a]", f"signals: [{names}]")
            + "      A: {initial: true, end: true}\n    transitions:\n" + steps)


def laughs(levels: int) -> str:
    lines = ["protocol: p", "description: &a0 [" + ", ".join(["lol"] * 9) + "]"]
    lines += [f"x{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]"
              for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


def transitions(n: int) -> str:
    """A template of 100 states and `n` transitions: receives, and inputs that send."""
    lines = ["protocol: big", "signals: [req, ack]", "channels:",
             "  acoustic: {kind: fifo, capacity: 2}",
             "inputs: [" + ", ".join(f"in{k}" for k in range(20)) + "]",
             "templates:", "  link:", "    per: link", "    states:"]
    lines += [f"      S{i}: {{{'initial: true, ' if i == 0 else ''}end: true}}"
              for i in range(100)]
    lines.append("    transitions:")
    for i in range(n):
        a, b = i % 100, (i * 7 + 1) % 100
        lines.append(f"      - {{from: S{a}, to: S{b}, on: {{input: in{i % 20}}}, "
                     "do: [{send: req, to: peer, via: acoustic}]}" if i % 2 else
                     f"      - {{from: S{a}, to: S{b}, on: {{receive: req, via: acoustic}}}}")
    return "\n".join(lines) + "\n"


ONE = """
import json, resource, sys, time
from benchmarks.bench_parse import timed, transitions
text = transitions(int(sys.argv[1]))
cpu = time.process_time()
wall, outcome = timed(text)
cpu = time.process_time() - cpu
with open("/proc/self/status") as f:
    peak = next(int(x.split()[1]) for x in f if x.startswith("VmHWM:")) * 1024
print(json.dumps([len(text), wall, cpu, peak, outcome]))
"""


def large(sizes: tuple[int, ...]) -> None:
    """Each size parsed in a fresh process (its peak memory is the parse's)."""
    print(f"{'transitions':>11} {'bytes':>10} {'wall':>8} {'cpu':>8} {'peak':>9}  outcome")
    for n in sizes:
        out = subprocess.run([sys.executable, "-c", ONE, str(n)], capture_output=True,
                             text=True, check=True).stdout
        size, wall, cpu, peak, outcome = json.loads(out)
        print(f"{n:>11,} {size:>10,} {wall:>7.2f}s {cpu:>7.2f}s {peak / 2**20:>6.0f} MiB  "
              f"{outcome}")


def timed(text: str) -> tuple[float, str]:
    start = time.perf_counter()
    try:
        parse_protocol_text(text, "bench.yaml")
        outcome = "valid"
    except SpecError as exc:
        outcome = f"{sum(d.count for d in exc.errors):,} errors"
    return time.perf_counter() - start, outcome


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--transitions-only", action="store_true")
    args = ap.parse_args()
    print(f"# {platform.node()}, Python {platform.python_version()}")
    if args.transitions_only:
        large((20_000,) if args.quick else (20_000, 50_000, 100_000))
        return
    cases = [("signals", signals, (10_000, 20_000, 40_000)),
             ("chain of states", chain, (1_250, 2_500, 5_000)),
             ("misspelt receives", misspelt, (50, 100, 200)),
             ("alias levels", laughs, (6, 9))]
    print(f"{'case':<18} {'size':>7} {'bytes':>10} {'time':>8} {'ratio':>6}  outcome")
    for name, make, sizes in cases:
        before = None
        for n in sizes[:1] if args.quick else sizes:
            text = make(n)
            t, outcome = timed(text)
            ratio = f"{t / before:.2f}" if before else ""
            print(f"{name:<18} {n:>7,} {len(text):>10,} {t:>7.2f}s {ratio:>6}  {outcome}")
            before = t
    large((20_000,) if args.quick else (20_000, 50_000, 100_000))


if __name__ == "__main__":
    main()
