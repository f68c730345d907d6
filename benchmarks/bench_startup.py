"""How long do the command lines take to start? Wall time of fresh processes (the median of
--runs, default 15), for commands that explore nothing: `fsmspec --help`, `fsmspec validate`,
`hybrid --help`, `hybrid list`, and `import fsmspec.cli.main` alone. The commands run as
`python -m ...` (the tree's code, as the console scripts run it once installed); the
interpreter's own start (`python -c pass`) is the first row, the floor of every other.

    python benchmarks/bench_startup.py [--runs N]

Prints a Markdown table (median, min and max in seconds, and the heavy modules each loaded).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "numba", "scipy", "networkx")
REPORT = (f"import sys, json; print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]),"
          " file=sys.stderr)")
ACS = "examples/protocols/acs.yaml"
CASES = [
    ("python -c pass", ["-c", "pass"]),
    ("import fsmspec.cli.main", ["-c", "import fsmspec.cli.main"]),
    ("fsmspec --help", ["-m", "fsmspec.cli.main", "--help"]),
    (f"fsmspec validate {ACS}", ["-m", "fsmspec.cli.main", "validate", ACS]),
    ("hybrid --help", ["-m", "hybrid.cli", "--help"]),
    ("hybrid list", ["-m", "hybrid.cli", "list"]),
]


def wall(args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=ROOT, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - start


def heavy(args: list[str]) -> str:
    """The heavy modules loaded by the command (run once more, in-process, with a report)."""
    if args[0] == "-c":
        code = f"{args[1]}\n{REPORT}"
    else:
        module, argv = args[1], args[2:]
        code = (f"import sys, runpy; sys.argv = ['x', *{argv!r}]\ntry:\n"
                f"    runpy.run_module({module!r}, run_name='__main__')\n"
                f"except SystemExit:\n    pass\n{REPORT}")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=False)
    lines = run.stderr.strip().splitlines()
    return ", ".join(json.loads(lines[-1])) or "none" if lines else "?"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="runs of each command (>= 10)")
    runs = max(parser.parse_args().runs, 1)
    print(f"{platform.python_implementation()} {platform.python_version()}, "
          f"{platform.machine()}, {runs} runs each, wall seconds\n")
    print("| command | median | min | max | heavy modules loaded |")
    print("|---|---:|---:|---:|---|")
    for name, args in CASES:
        wall(args)  # once first: the page cache and .pyc files warm
        times = [wall(args) for _ in range(runs)]
        print(f"| `{name}` | {statistics.median(times):.3f} | {min(times):.3f} | "
              f"{max(times):.3f} | {heavy(args)} |", flush=True)


if __name__ == "__main__":
    main()
