"""The `fsmspec` command line: validate, check and draw protocol files.

Exit codes (also in `fsmspec check --help`):
  0  the property holds
  1  a property is violated (counterexample printed)
  2  invalid input or usage (located error messages)
  3  inconclusive: a limit was hit (--max-states, --time-limit, --max-memory, Ctrl-C)
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import argparse

# Only `sys` is imported above: the console script's `from fsmspec.cli.main import main` is
# quick and Ctrl-C can reach `main` at once. The parser is built from light modules (argument
# types, option definitions); each command imports what it needs (numba, networkx, the checks)
# when it runs, inside `main`'s handling of Ctrl-C.


def build_parser() -> argparse.ArgumentParser:
    import argparse  # noqa: PLC0415 (see the imports)

    from fsmspec.cli.args import EXIT_CODES, OTHER_EXIT_CODES, Parser, at_least, memory_size
    from fsmspec.cli.diagram import add_diagram_parser
    from fsmspec.cli.export import add_export_parser
    from fsmspec.cli.traceout import add_trace_out_option
    from fsmspec.semantics.clocks import TIMES

    parser = Parser(prog="fsmspec", description=__doc__.splitlines()[0],
                     epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    v = sub.add_parser("validate", help="check a protocol file without exploring",
                       epilog=OTHER_EXIT_CODES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    v.add_argument("file")
    v.set_defaults(func=cmd_validate)

    c = sub.add_parser("check",
                       help="explore the composed network: deadlocks, invariants, livelocks",
                       epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("file")
    c.add_argument("--vehicles", "-n", default=None,
                   help="number of vehicles N, or a range like 2..6 for a sweep")
    c.add_argument("--topology", "-t", default="ring",
                   help="complete, ring, line, star, an edge list '0-1,1-2', or a YAML file "
                        "with 'edges: [[0, 1], ...]'; several, comma-separated names sweep")
    c.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="override a parameter of the protocol's 'params:' section; "
                        "NAME=LO..HI[:STEP] or NAME=A,B,C sweeps it, and several --set "
                        "check every combination (one verdict table)")
    c.add_argument("--attr", action="append", default=None, metavar="V.NAME=VALUE",
                   help="set attribute NAME of vehicle V (the protocol's 'attributes:'), as "
                        "a topology file's 'vehicles:' does")
    c.add_argument("--max-states", type=at_least(int, 0), default=None,
                   help="stop after this many states")
    c.add_argument("--time-limit", type=at_least(float, 0.0), default=None,
                   help="stop after this many seconds")
    c.add_argument("--max-memory", type=memory_size, default=None, metavar="SIZE",
                   help="stop before the process occupies this much memory: 512M, 8G, or "
                        "MiB as a plain number (default: 90%% of the machine's or the "
                        "container's memory)")
    c.add_argument("--property", "-p", default=None,
                   help="comma-separated properties to check: deadlock, invariants, "
                        "livelock (default: what the file declares: deadlock, its invariants if "
                        "any, livelock if it has a progress state)")
    c.add_argument("--time", choices=TIMES, default="untimed",
                   help="untimed (default): timeouts and inputs may happen whenever enabled; "
                        "discrete: clocks count ticks of the protocol's 'time: {tick: ...}'")
    c.add_argument("--envelope", metavar="FILE", default=None,
                   help="with --time discrete: check under the input delays of an envelope "
                        "file (`hybrid envelope` writes one) instead of the declared ones")
    c.add_argument("--fairness", choices=("default", "weak"), default="default",
                   help="the livelock search's: default, a lost message counts as progress; "
                        "weak, plain weak fairness (a cycle that loses messages forever is a "
                        "livelock, as SPIN's -f -l finds)")
    c.add_argument("--coverage", action="store_true",
                   help="after a search that holds, also name the transitions no reachable "
                        "step takes (one more pass over the states)")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    c.add_argument("--progress", action="store_true",
                   help="the progress line on stderr even when it is no terminal (a log, a "
                        "program that waits for the search to start), with --json too; each "
                        "report starts with a carriage return")
    c.add_argument("--symmetry", action="store_true",
                   help="symmetry reduction: explore one state per orbit of the vehicle "
                        "permutations (graph automorphisms) that preserve the protocol")
    c.add_argument("--compositional", action="store_true",
                   help="prove the properties link by link, with stand-ins for each "
                        "vehicle's other links (per-link protocols whose links meet only "
                        "through resources; any N); livelock, from each link's window too: "
                        "holds, inconclusive, or violated where a path needs no stand-in")
    c.add_argument("--search", choices=("bfs", "dfs"), default="bfs",
                   help="bfs (default): breadth-first, shortest counterexamples; dfs: "
                        "depth-first, as SPIN, often far fewer states to a deep deadlock, "
                        "a counterexample that need not be shortest")
    c.add_argument("--store", choices=("exact", "hashcompact", "bitstate"), default="exact",
                   help="exact (default): every state kept; hashcompact: a 64-bit hash of each "
                        "(as SPIN's -DHC), bitstate: 3 bits of a table sized from --max-memory "
                        "(-DBITSTATE); both breadth-first: a violation is real, a HOLDS is "
                        "probabilistic, with the expected number of states missed")
    c.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the breadth-first search on the Dask cluster of this scheduler "
                        "(`dask scheduler`, `dask worker`), the states partitioned by hash "
                        "over its workers")
    c.add_argument("--workers", type=at_least(int, 1), default=None, metavar="N",
                   help="run it on a local Dask cluster of N worker processes")
    add_trace_out_option(c)
    c.set_defaults(func=cmd_check)
    add_diagram_parser(sub, OTHER_EXIT_CODES)
    add_export_parser(sub, OTHER_EXIT_CODES)
    return parser


def cmd_validate(args: argparse.Namespace) -> int:
    from fsmspec.cli.validate import cmd_validate  # noqa: PLC0415 (commands load on demand)
    return cmd_validate(args)


def cmd_check(args: argparse.Namespace) -> int:
    from fsmspec.cli.check import cmd_check  # noqa: PLC0415 (commands load on demand)
    return cmd_check(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command and return its exit code. Stdout that cannot be written (a full disk)
    is one line on stderr and exit 2, as any output fsmspec cannot write; a reader that went
    away (`fsmspec check ... | head`) ends quietly with 141 (`textio.stdout`). Ctrl-C at any
    moment, while the modules load too, is one line on stderr and exit 3."""
    started = time.perf_counter()  # --time-limit counts from here: reading the file counts
    command = ["fsmspec"]  # named once the arguments are parsed
    try:
        from textio.errors import EXIT_INVALID  # noqa: PLC0415 (see the imports)
        from textio.stdout import run_guarded  # noqa: PLC0415

        return run_guarded(lambda: _run(argv, command, started), EXIT_INVALID, EXIT_INVALID)
    except KeyboardInterrupt:  # before a search began (a search reports its own statistics)
        print(f"{' '.join(command)}: stopped by Ctrl-C before a verdict", file=sys.stderr)
        return 3  # EXIT_INCONCLUSIVE (textio.errors), which may not be loaded yet


def _run(argv: Sequence[str] | None, command: list[str], started: float) -> int:
    import json  # noqa: PLC0415 (see the imports)

    from fsmspec.cli.args import diagnostic_dict, print_diagnostics  # noqa: PLC0415
    from textio.errors import EXIT_INVALID, SpecError  # noqa: PLC0415
    from verify import sigint  # noqa: PLC0415

    args = build_parser().parse_args(argv)
    args.started = started
    command.append(args.command)
    sigint.install()  # Ctrl-C while numba compiles waits for it (a traceback, or a hang)
    try:
        return int(args.func(args))
    except SpecError as exc:
        print_diagnostics(exc.diagnostics)
        if getattr(args, "json", False):  # a reader of stdout learns why there is no verdict
            print(json.dumps({"verdict": "invalid", "runs": [], "errors": [
                diagnostic_dict(d) for d in exc.diagnostics if d.severity == "error"]},
                indent=2))
        return EXIT_INVALID


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
