"""`fsmspec export --promela OUT.pml`: the composed network as a Promela model for SPIN."""

from __future__ import annotations

import argparse
import shlex
import sys

from textio.errors import (
    EXIT_HOLDS,
    Diagnostic,
    Location,
    SpecError,
)
from textio.outfiles import check_output, write_file


def add_export_parser(sub, epilog: str) -> None:
    e = sub.add_parser("export", help="write the composed network as a Promela model for SPIN",
                       epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("file")
    e.add_argument("--promela", required=True, metavar="OUT.pml", help="the Promela file to write")
    e.add_argument("--vehicles", "-n", type=int, default=None, help="number of vehicles N")
    e.add_argument("--topology", "-t", default="ring",
                   help="complete, ring, line, star, an edge list '0-1,1-2', or a YAML file")
    e.add_argument("--livelock", action="store_true",
                   help="for SPIN's non-progress-cycle search: a loss passes a progress label")
    e.add_argument("--fairness", choices=("default", "weak"), default="default",
                   help="with --livelock, weak: a loss passes no progress label (as fsmspec "
                        "check --fairness weak)")
    e.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="a parameter's value (as fsmspec check --set; one value each)")
    e.add_argument("--attr", action="append", default=None, metavar="V.NAME=VALUE",
                   help="a vehicle attribute (as fsmspec check --attr)")
    e.add_argument("--time", choices=("untimed", "discrete"), default="untimed",
                   help="untimed (default), or discrete: each machine's clock is a byte, and a "
                   "process 'tick' advances the clocks when no urgent step is enabled")
    e.set_defaults(func=cmd_export)


def cmd_export(args) -> int:
    # here, not above: the parser is built without the network (fsmspec --help)
    from fsmspec.cli.params import one_value_each
    from fsmspec.lang.parse import load_protocol_with_warnings
    from fsmspec.output.promela import export_promela, pan_flags
    from fsmspec.semantics.network import compile_network
    from fsmspec.semantics.topology import build_topology, set_attributes, topology_files

    check_output(args.promela, "--promela", [args.file, *topology_files(args.topology)])
    protocol, warnings = load_protocol_with_warnings(args.file, one_value_each(args.set))
    topology_warnings: list = []
    graph = build_topology(args.topology, args.vehicles, topology_warnings)
    set_attributes(graph, args.attr)
    for w in (*warnings, *topology_warnings):
        print(w, file=sys.stderr)
    net = compile_network(protocol, graph, args.time)
    text = export_promela(net, args.livelock, args.fairness)
    try:
        write_file(args.promela, text.encode("utf-8"))
    except (OSError, ValueError) as exc:  # ValueError: an empty or NUL-bearing path
        raise cannot_write(args.promela, exc) from None
    if protocol.time is not None and args.time == "untimed":
        print(f"note: the Promela model is untimed: the time: section of '{protocol.name}' is "
              f"exported with --time discrete", file=sys.stderr)
    build = " ".join(pan_flags(text, args.livelock))
    search = "-l -f " if args.livelock else ""
    piped = args.promela == "-"  # the model is stdout: this line goes to stderr
    print(f"{'<stdout>' if piped else args.promela}: Promela model of '{protocol.name}', "
          f"N={net.n}, {len(net.machines)} machine processes"
          f"{', discrete time' if net.timed else ''}; verify with: spin -o2 -a "
          f"{'OUT.pml' if piped else shlex.quote(args.promela)} && "
          f"gcc -O2 {build} -o pan pan.c && ./pan {search}-m10000000",
          file=sys.stderr if piped else sys.stdout)
    return EXIT_HOLDS


def cannot_write(path: str, exc: Exception):
    reason = getattr(exc, "strerror", None) or str(exc)
    return SpecError([Diagnostic("error", Location("--promela", 1, 1), "",
                                 f"cannot write {path!r}: {reason}")])
