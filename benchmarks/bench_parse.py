"""How long does `fsmspec validate` take on large generated protocol files? Each case is a
file an adversarial review found quadratic (or unbounded): it times `parse_protocol_text`
(load, validate, warnings) on sizes that double, so linear growth shows as a ratio near 2.

    python benchmarks/bench_parse.py [--quick]

Cases: a signal list (10,000 .. 40,000 names), a chain of states (1,250 .. 5,000 states and
transitions), misspelt references among 5,000 signals (50 .. 200, each with a did-you-mean),
and a billion-laughs alias file (refused at the alias cap); --quick runs the smallest size of
each.
"""

from __future__ import annotations

import argparse
import platform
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
    args = ap.parse_args()
    print(f"# {platform.node()}, Python {platform.python_version()}")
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


if __name__ == "__main__":
    main()
