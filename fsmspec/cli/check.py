"""`fsmspec check`: compile the protocol for each team size and topology asked for, and run the
searches for the properties asked for (or all the file declares)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from fsmspec.checks.api import check_options, run_checks, with_envelope
from fsmspec.checks.report import SAFETY, envelope_exit_code, resolve_properties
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
    print_diagnostics(warnings)
    enveloped = [with_envelope(p, args.envelope, args.time) for p in protocols]
    protocols = [p for p, _ in enveloped]
    protocol, breach = enveloped[0]
    args.envelope_breach = breach
    if args.envelope is not None:
        print_envelope(args, protocol, breach)
    counts = vehicle_counts(args.vehicles, "e.g. --vehicles 3 or --vehicles 2..6")
    topologies = list(dict.fromkeys(split_topologies(args.topology)))  # each once
    limits = Limits(args.max_states, args.time_limit, args.max_memory,
                    getattr(args, "started", None))
    args.properties = resolve_properties(args.property, protocol)
    check_options(protocol, args.properties, args.symmetry, args.compositional, args.search,
                  args.coverage, args.store,
                  args.scheduler is not None or args.workers is not None, args.fairness)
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
            if limits.spent():  # the runs left are not checked (below)
                break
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
        if reports and limits.spent():  # each run left would stop at once, after compiling
            args.not_checked = not_checked(args, graphs[k:])
            print(f"stopped at the time limit: not checked: {left_text(args, graphs[k:])}",
                  file=sys.stderr)
            break
        label = " ".join(filter(None, [run_params(args, p), f"N={g.number_of_nodes()} {t}"]))
        progress = progress_printer(label, limits.memory) if show_progress else None
        net = compile_network(p, g, args.time)  # once, for both searches
        for report in run_checks(net, args.properties, limits, progress, args.symmetry,
                                 args.compositional, args.search, args.coverage,
                                 store=args.store, scheduler=args.scheduler,
                                 workers=args.workers, fairness=args.fairness):
            if show_progress:
                print(file=sys.stderr)
            reports.append((g.number_of_nodes(), t, report))
        if reports[-1][2].limit == "interrupted":  # Ctrl-C stops the sweep, not one run
            args.not_checked = not_checked(args, graphs[k + 1:])
            if args.not_checked:
                print(f"stopped by Ctrl-C: not checked: {left_text(args, graphs[k + 1:])}",
                      file=sys.stderr)
            break
    if "livelock" in args.properties and set(args.properties) & set(SAFETY):
        code = print_properties(args, protocol.name, reports)
    elif len(graphs) == 1:
        n, t, report = reports[0]
        print_single(args, protocol.name, n, t, report)
        write_trace_out(args, protocol.name, n, t, report)
        code = report.exit_code
    else:
        print_sweep(args, protocol.name, reports)
        code = worst_exit_code(r.exit_code for _, _, r in reports)
    if breach and code == 0 and not args.json:
        print(f"verdict under the envelope: INCONCLUSIVE — {breach}")
    return envelope_exit_code(code, breach or "")


def not_checked(args: argparse.Namespace, graphs: list) -> list[dict]:
    """The runs a stopped sweep did not check, for the JSON document."""
    return [{**({"params": run_values(args, p)} if args.set_names else {}),
             "vehicles": g.number_of_nodes(), "topology": t} for p, t, g in graphs]


def left_text(args: argparse.Namespace, graphs: list) -> str:
    """The runs a stopped sweep did not check, for the message on stderr."""
    return ", ".join(" ".join(filter(None, [run_params(args, p), f"N={g.number_of_nodes()} {t}"]))
                     for p, t, g in graphs)


def print_envelope(args: argparse.Namespace, protocol, breach: str | None) -> None:
    """On stderr: the delays the check uses from --envelope, and its latency breach."""
    delays = ", ".join(f"{d.name} {d.lo:g}-{d.hi:g} s" for d in protocol.delays) or "none"
    print(f"envelope {args.envelope}: checking with input delays {delays} (rounded outward "
          "to whole ticks)", file=sys.stderr)
    if breach:
        print(f"envelope {args.envelope}: {breach}", file=sys.stderr)
