"""`fsmspec check`: compile the protocol for each team size and topology asked for, and run the
searches for the properties asked for (or all the file declares)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from fsmspec.checks.api import check_options, run_checks
from fsmspec.checks.report import SAFETY, resolve_properties
from fsmspec.cli.args import print_diagnostics, vehicle_counts
from fsmspec.cli.params import params_label, set_combinations
from fsmspec.cli.report import (
    print_properties,
    print_single,
    print_sweep,
    progress_printer,
    run_params,
    run_values,
    worst_exit_code,
)
from fsmspec.cli.traceout import check_trace_out, write_trace_out
from fsmspec.lang.parse import load_protocol_variants
from fsmspec.semantics.network import compile_network, require_machines
from fsmspec.semantics.topology import build_topology, set_attributes, split_topologies
from textio.errors import (
    Diagnostic,
    SpecError,
)
from verify import Limits


def _variants(args: argparse.Namespace) -> tuple[list, tuple]:
    """The protocol once per combination of the `--set` values (errors name the combination
    when there are several)."""
    combos = set_combinations(getattr(args, "set", None))
    args.set_names = list(combos[0]) if combos else []
    if len(combos) == 1:
        return load_protocol_variants(args.file, combos)
    protocols: list = []
    warnings: tuple = ()
    for values in combos:
        try:
            (protocol,), w = load_protocol_variants(args.file, [values])
        except SpecError as exc:
            raise SpecError([replace(d, message=f"{params_label(values)}: {d.message}")
                             if d.severity == "error" else d for d in exc.diagnostics]) from None
        warnings = warnings or w
        protocols.append(protocol)
    return protocols, warnings


def cmd_check(args: argparse.Namespace) -> int:
    protocols, warnings = _variants(args)
    protocol = protocols[0]
    print_diagnostics(warnings)
    counts = vehicle_counts(args.vehicles, "e.g. --vehicles 3 or --vehicles 2..6")
    topologies = list(dict.fromkeys(split_topologies(args.topology)))  # each once
    limits = Limits(args.max_states, args.time_limit, args.max_memory)
    args.properties = resolve_properties(args.property, protocol)
    check_options(protocol, args.properties, args.symmetry, args.compositional, args.search,
                  args.coverage, args.fairness)
    runs = [(p, n, t) for p in protocols for t in topologies for n in counts]
    check_trace_out(args, runs)  # several properties: the first counterexample is written
    topology_warnings: list[Diagnostic] = []
    built = {(n, t): build_topology(t, n, topology_warnings) for t in topologies for n in counts}
    for g in built.values():
        set_attributes(g, args.attr)
    graphs = [(p, t, built[(n, t)]) for p, n, t in runs]
    print_diagnostics(list(dict.fromkeys(topology_warnings)))
    for p, _, g in graphs:  # before any run: a sweep is not cut short by its last row
        require_machines(p, g)
    if len(graphs) > 1:  # nor by an error of one network (compiling is quick beside a check)
        for p, t, g in graphs:
            try:
                net = compile_network(p, g, args.time)
                if "invariants" in args.properties:
                    net.require_invariants()
            except SpecError as exc:
                where = " ".join(filter(None, [run_params(args, p), f"N={g.number_of_nodes()}",
                                               t]))
                raise SpecError([replace(d, message=f"{where}, {d.message}")
                                 for d in exc.diagnostics]) from None
            del net
    show_progress = not args.quiet and (getattr(args, "progress", False)
                                        or (not args.json and sys.stderr.isatty()))
    reports = []
    for k, (p, t, g) in enumerate(graphs):
        label = " ".join(filter(None, [run_params(args, p), f"N={g.number_of_nodes()} {t}"]))
        progress = progress_printer(label, limits.memory) if show_progress else None
        net = compile_network(p, g, args.time)  # once, for both searches
        for report in run_checks(net, args.properties, limits, progress, args.symmetry,
                                 args.compositional, args.search, args.coverage,
                                 fairness=args.fairness):
            if show_progress:
                print(file=sys.stderr)
            reports.append((g.number_of_nodes(), t, report))
        if reports[-1][2].limit == "interrupted":  # Ctrl-C stops the sweep, not one run
            args.not_checked = [{**({"params": run_values(args, p2)} if args.set_names else {}),
                                 "vehicles": g2.number_of_nodes(), "topology": t2}
                                for p2, t2, g2 in graphs[k + 1:]]
            if args.not_checked:
                left = ", ".join(" ".join(filter(None, [run_params(args, p2),
                                                        f"N={g2.number_of_nodes()} {t2}"]))
                                 for p2, t2, g2 in graphs[k + 1:])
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
