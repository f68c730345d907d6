"""`fsmspec check`: compile the protocol for each team size and topology asked for, and run the
searches for the properties asked for (or all the file declares)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from fsmspec.checks.api import check_network
from fsmspec.checks.compose.livelock import check_compositional_livelock
from fsmspec.checks.compose.safety import applicability
from fsmspec.checks.liveness import check_livelock
from fsmspec.checks.report import PROPERTIES, SAFETY, default_properties
from fsmspec.checks.symmetry.livelock import check_livelock_reduced
from fsmspec.cli.args import print_diagnostics, vehicle_counts
from fsmspec.cli.report import (
    print_properties,
    print_single,
    print_sweep,
    progress_printer,
    worst_exit_code,
)
from fsmspec.cli.traceout import check_trace_out, write_trace_out
from fsmspec.lang.parse import load_protocol_with_warnings
from fsmspec.semantics.network import compile_network, require_machines
from fsmspec.semantics.topology import build_topology, split_topologies
from textio.errors import (
    Diagnostic,
    SpecError,
    did_you_mean,
)
from verify import Limits


def cmd_check(args: argparse.Namespace) -> int:
    protocol, warnings = load_protocol_with_warnings(args.file)
    print_diagnostics(warnings)
    counts = vehicle_counts(args.vehicles, "e.g. --vehicles 3 or --vehicles 2..6")
    topologies = list(dict.fromkeys(split_topologies(args.topology)))  # each once
    limits = Limits(args.max_states, args.time_limit, args.max_memory)
    args.properties = properties_asked(args.property, protocol)
    if args.compositional:
        compositional_usage(args, protocol)
    if args.search == "dfs" and args.symmetry:
        raise SpecError([Diagnostic("error", None, "--search",
                                    "--search dfs runs unreduced", "drop --symmetry")])
    if args.coverage and not set(args.properties) & set(SAFETY):
        raise SpecError([Diagnostic("error", None, "--coverage",
                                    "--coverage reports with the search for deadlocks and "
                                    "invariants", "add -p deadlock")])
    runs = [(n, t) for t in topologies for n in counts]
    check_trace_out(args, runs)  # several properties: the first counterexample is written
    topology_warnings: list[Diagnostic] = []
    graphs = [(t, build_topology(t, n, topology_warnings)) for n, t in runs]
    print_diagnostics(list(dict.fromkeys(topology_warnings)))
    for _, g in graphs:  # before any run: a sweep is not cut short by its last row
        require_machines(protocol, g)
    if len(graphs) > 1:  # nor by an error of one network (compiling is quick beside a check)
        for t, g in graphs:
            try:
                net = compile_network(protocol, g, args.time)
                if "invariants" in args.properties:
                    net.require_invariants()
            except SpecError as exc:
                raise SpecError([replace(d, message=f"N={g.number_of_nodes()} {t}, {d.message}")
                                 for d in exc.diagnostics]) from None
            del net
    show_progress = not args.quiet and (getattr(args, "progress", False)
                                        or (not args.json and sys.stderr.isatty()))
    reports = []
    for k, (t, g) in enumerate(graphs):
        progress = progress_printer(f"N={g.number_of_nodes()} {t}", limits.memory) \
            if show_progress else None
        for report in run_checks(args, protocol, g, limits, progress):
            if show_progress:
                print(file=sys.stderr)
            reports.append((g.number_of_nodes(), t, report))
        if reports[-1][2].limit == "interrupted":  # Ctrl-C stops the sweep, not one run
            args.not_checked = [{"vehicles": g.number_of_nodes(), "topology": t}
                                for t, g in graphs[k + 1:]]
            if args.not_checked:
                left = ", ".join(f"N={r['vehicles']} {r['topology']}" for r in args.not_checked)
                print(f"stopped by Ctrl-C: not checked: {left}", file=sys.stderr)
            break
    if "livelock" in args.properties and set(args.properties) & set(SAFETY):
        return print_properties(args, protocol.name, reports)
    if len(graphs) == 1:
        n, t, report = reports[0]
        print_single(args, protocol.name, n, t, report)
        write_trace_out(args, protocol.name, n, t, report)
        return report.exit_code
    print_sweep(args, protocol.name, reports)
    return worst_exit_code(r.exit_code for _, _, r in reports)


def run_checks(args, protocol, graph, limits: Limits, progress) -> list:
    """One report for the safety properties (deadlock, invariants: one search) and one for
    livelock, as asked."""
    safety = tuple(p for p in args.properties if p in SAFETY)
    net = compile_network(protocol, graph, args.time)  # once, for both searches
    reports = []
    if safety:
        reports.append(check_network(net, limits, progress, properties=safety,
                                     symmetry=args.symmetry, compositional=args.compositional,
                                     search=args.search, coverage=args.coverage))
    if reports and reports[-1].limit == "interrupted":
        return reports  # Ctrl-C: the livelock check is not started
    if "livelock" in args.properties:
        reports.append(check_compositional_livelock(net, limits, progress)
                       if args.compositional
                       else check_livelock_reduced(net, limits, progress) if args.symmetry
                       else check_livelock(net, limits, progress))
    return reports




def compositional_usage(args, protocol) -> None:
    """--compositional covers the safety properties of protocols made of links."""

    errors = []
    if args.symmetry:
        errors.append(Diagnostic("error", None, "--symmetry",
                                 "--symmetry and --compositional are two ways to check; "
                                 "choose one"))
    if args.search != "bfs":
        errors.append(Diagnostic("error", None, "--search",
                                 "--compositional searches each link network breadth-first",
                                 "drop --search dfs"))
    errors += applicability(protocol)
    if errors:
        raise SpecError(errors)


def properties_asked(text: str | None, protocol) -> tuple[str, ...]:
    """The --property list, checked against what exists and what the file declares."""
    if text is None:
        return default_properties(protocol)
    names = tuple(dict.fromkeys(p.strip() for p in text.split(",") if p.strip()))
    errors = []
    for name in names:
        if name not in PROPERTIES:
            errors.append(Diagnostic("error", None, "--property", f"unknown property '{name}'",
                                     did_you_mean(name, PROPERTIES)
                                     or f"expected some of: {', '.join(PROPERTIES)}"))
    if "invariants" in names and not protocol.invariants:
        errors.append(Diagnostic("error", None, "--property",
                                 f"{protocol.file} declares no invariants",
                                 "add an 'invariants:' section or drop 'invariants'"))
    if not names:
        errors.append(Diagnostic("error", None, "--property", "no property named",
                                 f"expected some of: {', '.join(PROPERTIES)}"))
    if errors:
        raise SpecError(errors)
    return names
