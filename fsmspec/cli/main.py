"""The `fsmspec` command line: validate, check and draw protocol files.

Exit codes (also in `fsmspec check --help`):
  0  the property holds
  1  a property is violated (counterexample printed)
  2  invalid input or usage (located error messages)
  3  inconclusive: a limit was hit (--max-states, --time-limit, --max-memory, Ctrl-C)
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import replace

from fsmspec.checks.api import PROPERTIES, SAFETY, check_network, default_properties
from fsmspec.checks.compose.livelock import check_compositional_livelock
from fsmspec.checks.compose.safety import applicability
from fsmspec.checks.liveness import check_livelock
from fsmspec.checks.symmetry.livelock import check_livelock_reduced
from fsmspec.checks.symmetry.safety import symmetry_stats_line
from fsmspec.cli.diagram import (
    add_diagram_parser,
    add_trace_out_option,
    check_trace_out,
    write_trace_out,
)
from fsmspec.lang.parse import load_protocol_with_warnings
from fsmspec.output.promela import add_export_parser
from fsmspec.output.trace import format_table, trace_json
from fsmspec.semantics.clocks import TIMES, time_label
from fsmspec.semantics.network import compile_network, require_machines
from fsmspec.semantics.topology import build_topology, split_topologies
from textio.errors import (
    EXIT_HOLDS,
    EXIT_INCONCLUSIVE,
    EXIT_INVALID,
    Diagnostic,
    Location,
    SpecError,
    did_you_mean,
)
from textio.stdout import run_guarded
from verify import Limits, Stats, sigint

EXIT_CODES = """exit codes:
  0  the property holds
  1  a property is violated (the counterexample is printed)
  2  invalid input or usage (errors name file:line:column)
  3  inconclusive: a limit was hit (--max-states, --time-limit, --max-memory, Ctrl-C)"""
OTHER_EXIT_CODES = """exit codes:
  0  done (validate: the file is valid)
  2  invalid input or usage (errors name file:line:column)"""


MAX_SIZES = 1_000  # team sizes in one --vehicles range


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")


MOST = 1 << 62  # a limit past this is none: the searches count in 64-bit integers


def _at_least(kind: type, low: float):
    """An argparse type: a number of `kind` from `low` to MOST (exit 2 otherwise)."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"expected {what}, got '{text}'") from None
        if not value >= low or value == math.inf:  # nan and inf are no limits
            raise argparse.ArgumentTypeError(f"expected a finite number of at least {low:g}, "
                                             f"got '{text}'")
        if value > MOST:
            raise argparse.ArgumentTypeError(f"expected at most {MOST:,} (2^62), got '{text}'; "
                                             "leave the option out for no limit")
        return value
    return parse


UNITS = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
SIZE = re.compile(r"\s*([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*(?:([kmgt])i?b?|(b))?\s*", re.I)


def _memory_size(text: str) -> int:
    """An argparse type: a memory size in bytes, from 512M, 8G, 1.5GiB, 4096B or a plain
    number of MiB (as SPIN's -DMEMLIM); exit 2 otherwise."""
    m = SIZE.fullmatch(text)
    if m is None:
        raise argparse.ArgumentTypeError(f"expected a size such as 512M or 8G, got '{text}'")
    unit = 1 if m[3] else UNITS[m[2].lower()] if m[2] else 1 << 20
    number = float(m[1]) * unit
    if number == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite size, got '{text}'")
    if number > MOST:
        raise argparse.ArgumentTypeError(f"expected a size of at most 4E (2^62 bytes), got "
                                         f"'{text}'; leave the option out for the default")
    value = int(number)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a size of at least one byte, got '{text}'")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fsmspec", description=__doc__.splitlines()[0],
                     epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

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
    c.add_argument("--max-states", type=_at_least(int, 0), default=None,
                   help="stop after this many states")
    c.add_argument("--time-limit", type=_at_least(float, 0.0), default=None,
                   help="stop after this many seconds")
    c.add_argument("--max-memory", type=_memory_size, default=None, metavar="SIZE",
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
    c.add_argument("--coverage", action="store_true",
                   help="after a search that holds, also name the transitions no reachable "
                        "step takes (one more pass over the states)")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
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
    add_trace_out_option(c)
    c.set_defaults(func=cmd_check)
    add_diagram_parser(sub, OTHER_EXIT_CODES)
    add_export_parser(sub, OTHER_EXIT_CODES)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command and return its exit code. Stdout that cannot be written (a full disk)
    is one line on stderr and exit 2, as any output fsmspec cannot write; a reader that went
    away (`fsmspec check ... | head`) ends quietly with 141 (`fsmspec.stdout`)."""
    return run_guarded(lambda: _run(argv), EXIT_INVALID, EXIT_INVALID)


def _run(argv: Sequence[str] | None) -> int:
    args = build_parser().parse_args(argv)
    sigint.install()  # Ctrl-C while numba compiles waits for it (a traceback, or a hang)
    try:
        return int(args.func(args))
    except SpecError as exc:
        _print_diagnostics(exc.diagnostics)
        if getattr(args, "json", False):  # a reader of stdout learns why there is no verdict
            print(json.dumps({"verdict": "invalid", "errors": [
                _diagnostic_dict(d) for d in exc.diagnostics if d.severity == "error"]},
                indent=2))
        return EXIT_INVALID
    except KeyboardInterrupt:  # before a search began (a search reports its own statistics)
        print(f"fsmspec {args.command}: stopped by Ctrl-C before a verdict", file=sys.stderr)
        return EXIT_INCONCLUSIVE


def _diagnostic_dict(d: Diagnostic) -> dict:
    loc = d.location
    return {"file": loc.file if loc else None, "line": loc.line if loc else None,
            "column": loc.column if loc else None, "path": d.path or None,
            "message": d.message, "hint": d.hint or None}


def _stopped(limit: str) -> str:
    """How a search that hit `limit` ended, for the verdict line."""
    return "stopped by Ctrl-C" if limit == "interrupted" else f"stopped at the {limit}"


def _print_diagnostics(diags: Sequence[Diagnostic]) -> None:
    for d in diags:
        print(d, file=sys.stderr)
    n = sum(d.count for d in diags if d.severity == "error")
    if n:
        print(f"{n} error{'s' if n != 1 else ''}", file=sys.stderr)


def cmd_validate(args: argparse.Namespace) -> int:
    protocol, warnings = load_protocol_with_warnings(args.file)
    _print_diagnostics(warnings)
    counts = ", ".join(f"{t.name} ({t.per}): {len(t.states)} states, "
                       f"{len(t.transitions)} transitions" for t in protocol.templates)
    print(f"{args.file}: valid protocol '{protocol.name}' — {counts}")
    return EXIT_HOLDS


def _vehicle_counts(text: str | None, parser_hint: str) -> list[int | None]:
    if text is None:
        return [None]

    def bad(message: str) -> SpecError:
        return SpecError([Diagnostic("error", Location("--vehicles", 1, 1), "", message,
                                     parser_hint)])
    try:
        if ".." not in text:
            return list(dict.fromkeys(int(x) for x in text.split(",")))  # each size once
        lo, hi = (int(x) for x in text.split("..", 1))
    except ValueError:
        raise bad(f"expected N, N1,N2 or LO..HI, got {text!r}") from None
    if lo > hi:
        raise bad(f"the range {text} is empty: LO ({lo}) is greater than HI ({hi})")
    if hi - lo >= MAX_SIZES:
        raise bad(f"the range {text} holds {hi - lo + 1:,} sizes; a sweep checks at most "
                  f"{MAX_SIZES:,}")
    return list(range(lo, hi + 1))


def cmd_check(args: argparse.Namespace) -> int:
    protocol, warnings = load_protocol_with_warnings(args.file)
    _print_diagnostics(warnings)
    counts = _vehicle_counts(args.vehicles, "e.g. --vehicles 3 or --vehicles 2..6")
    topologies = list(dict.fromkeys(split_topologies(args.topology)))  # each once
    limits = Limits(args.max_states, args.time_limit, args.max_memory)
    args.properties = _properties(args.property, protocol)
    if args.compositional:
        _compositional_usage(args, protocol)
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
    _print_diagnostics(list(dict.fromkeys(topology_warnings)))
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
    show_progress = not args.quiet and not args.json and sys.stderr.isatty()
    reports = []
    for k, (t, g) in enumerate(graphs):
        progress = _progress_printer(f"N={g.number_of_nodes()} {t}", limits.memory) \
            if show_progress else None
        for report in _run_checks(args, protocol, g, limits, progress):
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
        return _print_properties(args, protocol.name, reports)
    if len(graphs) == 1:
        n, t, report = reports[0]
        _print_single(args, protocol.name, n, t, report)
        write_trace_out(args, protocol.name, n, t, report)
        return report.exit_code
    _print_sweep(args, protocol.name, reports)
    return worst_exit_code(r.exit_code for _, _, r in reports)


def _run_checks(args, protocol, graph, limits: Limits, progress) -> list:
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


def _next_tries(args, report) -> list[str]:
    """What else may decide a safety check that stopped at a limit."""
    tries = []
    if getattr(args, "search", "bfs") == "bfs" and not getattr(args, "symmetry", False) \
            and not getattr(args, "compositional", False):  # dfs and it are exclusive
        tries.append("--search dfs reaches a deep deadlock or violation after far fewer states")
    if not getattr(args, "compositional", False) \
            and not applicability(report.network.protocol):
        tries.append("--compositional proves the safety properties link by link, for any N")
    return tries


def _compositional_usage(args, protocol) -> None:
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


def worst_exit_code(codes) -> int:
    """1 if any check is violated, else 3 if any is inconclusive, else 0."""
    codes = set(codes)
    return 1 if 1 in codes else 3 if 3 in codes else 0


def _print_properties(args, name: str, reports) -> int:
    """Several properties: each run's report in turn (JSON: a list of them)."""
    if args.json:
        print(json.dumps({"protocol": name, "file": args.file, "time": args.time, "runs": [
            {"vehicles": n, "topology": t, **_result_dict(r, args),
             **({"counterexample": trace_json(r.network, r.trace)} if r.trace else {}),
             **({"cycle_start": r.cycle_start} if r.cycle_start is not None else {})}
            for n, t, r in reports], **_not_checked(args)}, indent=2))
    elif len({(n, t) for n, t, _ in reports}) == 1:
        for n, t, r in reports:
            _print_single(args, name, n, t, r)
        write_trace_out(args, name, reports[0][0], reports[0][1],
                        next((r for _, _, r in reports if r.trace), reports[0][2]))
    else:
        semantics = time_label(reports[0][2].network.protocol, args.time)
        print(f"{args.file}: protocol '{name}', {semantics}")
        header = f"{'N':>3}  {'topology':<10} {'property':<19} {'verdict':<13} " \
                 f"{'states':>10} {'depth':>6} {'time':>8}"
        print(header)
        print("-" * len(header))
        for n, t, r in reports:
            prop = "/".join(r.properties)
            verdict = r.kind if r.verdict == "violated" else r.verdict
            print(f"{n:>3}  {t:<10} {prop:<19} {verdict:<13} {r.stats.states:>10} "
                  f"{r.stats.depth:>6} {r.stats.elapsed:>7.2f}s")
        _print_run_notes(args, reports)
    return worst_exit_code(r.exit_code for _, _, r in reports)


def _print_single(args, name: str, n: int, topo: str, report) -> None:
    if args.json:
        out = {"protocol": name, "file": args.file, "vehicles": n, "topology": topo,
               "time": args.time, **_result_dict(report, args)}
        if report.trace is not None:
            out["counterexample"] = trace_json(report.network, report.trace)
        if report.cycle_start is not None:
            out["cycle_start"] = report.cycle_start
        print(json.dumps(out, indent=2))
        return
    if report.kind == "livelock":
        _print_livelock(args, name, n, topo, report)
        return
    count = len(report.network.machines)
    print(f"{args.file}: protocol '{name}', N={n}, topology {topo}, "
          f"{count} machine{'s' if count != 1 else ''}, "
          f"{time_label(report.network.protocol, args.time)}")
    claims = _claims(report.properties, report.network)
    comp = report.composition
    if report.verdict == "holds":
        print(f"verdict: HOLDS — {' and '.join(claims)}")
    elif comp is not None and comp.failure and report.verdict == "inconclusive":
        _print_composition_failure(comp)
    elif report.verdict == "inconclusive":
        found = [w for p, w in (("deadlock", "deadlock"), ("invariants", "invariant violation"))
                 if p in report.properties] or ["semantic error"]
        print(f"verdict: INCONCLUSIVE — {_stopped(report.limit)}; no "
              f"{' or '.join(found)} among the states explored")
        if tries := _next_tries(args, report):
            print(f"to go further: {'; '.join(tries)}")
    else:
        what = {"deadlock": "DEADLOCK", "invariant": "INVARIANT VIOLATED"}.get(report.kind,
                                                                              "VIOLATION")
        # not shortest: depth-first (--search dfs, or the probe), or one link network's path
        found = "shortest " if report.shortest else "" if comp is not None else "depth-first "
        print(f"verdict: {what} — {report.reason}; {found}counterexample, "
              f"{len(report.trace)} steps:")
        net = report.network
        stuck = [net.machines[m].full_name for m in net.not_at_end(report.trace.states[-1])]
        note = f"not in a valid end state: {', '.join(stuck)}" if report.kind == "deadlock" else ""
        print(format_table(report.network, report.trace, note))
        if report.at_least is not None:
            print(f"found by the depth-first probe before the breadth-first search, which "
                  f"{_stopped(report.limit)} at depth {report.at_least}: a shortest "
                  f"counterexample has at least {report.at_least} steps")
    if comp is not None:
        print(comp.line())
        print("link networks, summed: " + _stats_line(report.stats))
    elif report.symmetry is not None:
        print(report.symmetry.group.describe())
        print(symmetry_stats_line(report.symmetry, _stats_line(report.stats)))
    else:
        print(_stats_line(report.stats))
    _print_unreached(report, coverage=getattr(args, "coverage", False))


def _print_unreached(report, prefix: str = "", coverage: bool = False) -> None:
    """SPIN's 'unreached in proctype': a verdict that holds says nothing of states no run
    visits, so they are named (a protocol that never reaches Comm cannot deadlock there);
    with `coverage` (asked for), the transitions no step takes, or why they are not known."""
    if coverage and report.untaken is None:
        print(f"{prefix}note: --coverage reports after a search that holds; this one is "
              f"{report.verdict}", file=sys.stderr)
    for template, states in report.unreached or ():
        it = "it" if len(states) == 1 else "them"
        print(f"{prefix}warning: no reachable state has a '{template}' machine in "
              f"{', '.join(states)}: the verdict says nothing of {it} (guards, timing, the "
              f"topology or N may exclude {it})", file=sys.stderr)
    protocol = report.network.protocol
    for template, indices in report.untaken or ():
        for i in indices:
            tr = protocol.template(template).transitions[i]
            where = f"{tr.loc}: " if tr.loc else ""
            print(f"{prefix}{where}warning: no reachable step takes '{template}' transition "
                  f"{tr.src}->{tr.dst}: {tr.label()}", file=sys.stderr)
    if report.untaken == () and not report.unreached:
        # compositional: one-sided, the stand-ins do more than the links do
        where = " in some link network (the full network may use less)" \
            if report.composition is not None else ""
        print(f"{prefix}coverage: every control state is reached and every transition "
              f"taken{where}", file=sys.stderr)


def _properties(text: str | None, protocol) -> tuple[str, ...]:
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


def _claims(properties: tuple[str, ...], net) -> list[str]:
    """What a HOLDS verdict establishes, in words."""
    claims = []
    if "deadlock" in properties:
        claims.append("no deadlock is reachable")
    if "invariants" in properties:
        k = len(net.protocol.invariants)
        claims.append(f"the {k} invariants hold in every reachable state" if k != 1
                      else "the invariant holds in every reachable state")
    return claims or ["no semantic error is reachable"]


def _print_composition_failure(comp) -> None:
    """Why the compositional check could not conclude, with the path (or lasso) in the link
    network where it could not."""
    print(f"verdict: INCONCLUSIVE — the compositional check cannot conclude {comp.failure}")
    if comp.trace is not None and comp.link is not None:
        k = comp.cycle_start
        note = " (others:R stands for the vehicle's other links holding resource R)" \
            if comp.link.stand_ins else ""
        tail = "" if k is None else \
            f", {k} step{'s' if k != 1 else ''} to the cycle, then a cycle of {len(comp.trace) - k}"
        print(f"{'path' if k is None else 'lasso'} in the network of {comp.link.names()}"
              f"{note}{tail}:")
        print(format_table(comp.link.net, comp.trace, cycle_start=k))
    print("the full check decides: run without --compositional")


def _print_livelock(args, name: str, n: int, topo: str, report) -> None:
    count = len(report.network.machines)
    print(f"{args.file}: protocol '{name}', N={n}, topology {topo}, "
          f"{count} machine{'s' if count != 1 else ''}, "
          f"{time_label(report.network.protocol, args.time)}")
    comp = report.composition
    if report.verdict == "holds":
        print("verdict: HOLDS — no weakly fair cycle without progress is reachable")
    elif comp is not None and comp.failure and report.verdict == "inconclusive":
        _print_composition_failure(comp)
    elif report.verdict == "inconclusive" and report.reason:
        print(f"verdict: INCONCLUSIVE — {_stopped(report.limit)}: {report.reason}")
    elif report.verdict == "inconclusive" and report.components is not None:
        print(f"verdict: INCONCLUSIVE — {_stopped(report.limit)}; no weakly fair cycle "
              f"without progress among the {report.stats.states:,} states stored (their "
              f"components searched), the states beyond them unexplored")
    elif report.verdict == "inconclusive":
        print(f"verdict: INCONCLUSIVE — {_stopped(report.limit)}; the state graph is "
              f"incomplete, so no cycle is reported")
    else:
        k = report.cycle_start
        print(f"verdict: LIVELOCK — {report.reason}; counterexample, {k} step"
              f"{'s' if k != 1 else ''} to the cycle, then a cycle of {len(report.trace) - k}:")
        print(format_table(report.network, report.trace, cycle_start=k))
    line = _stats_line(report.stats)
    if comp is not None:
        print(comp.line())
        line = "link networks, summed: " + line
    if report.components is not None:
        line = line.replace("  time:", f"  components: {report.components:,}  time:")
    if report.symmetry is not None:
        print(report.symmetry.group.describe())
        line = symmetry_stats_line(report.symmetry, line)
    print(line)


def _print_sweep(args, name: str, reports) -> None:
    if args.json:
        print(json.dumps({"protocol": name, "file": args.file, "time": args.time, "runs": [
            {"vehicles": n, "topology": t, **_result_dict(r, args)} for n, t, r in reports],
            **_not_checked(args)}, indent=2))
        return
    semantics = time_label(reports[0][2].network.protocol, args.time)
    print(f"{args.file}: protocol '{name}', {semantics}")
    header = f"{'N':>3}  {'topology':<10} {'verdict':<13} {'states':>10} {'depth':>6} {'time':>8}"
    print(header)
    print("-" * len(header))
    for n, t, r in reports:
        verdict = r.kind if r.verdict == "violated" else r.verdict
        full = f"  (unreduced {r.symmetry.states_full:,}, group {r.symmetry.group_size})" \
            if r.symmetry is not None else ""
        if r.composition is not None:
            k = r.composition.links
            full = f"  (compositional: {k} link{'s' if k != 1 else ''}, largest " \
                   f"{r.composition.largest:,} states)"
        print(f"{n:>3}  {t:<10} {verdict:<13} {r.stats.states:>10} {r.stats.depth:>6} "
              f"{r.stats.elapsed:>7.2f}s{full}")
    _print_run_notes(args, reports)


def _print_run_notes(args, reports) -> None:
    """Per run of a table: what a verdict that holds says nothing of (stderr)."""
    for n, t, r in reports:
        if "livelock" in r.properties:
            continue  # the livelock search reports no coverage
        _print_unreached(r, f"N={n} {t}: ", getattr(args, "coverage", False))


def _not_checked(args) -> dict:
    """The runs of a sweep that Ctrl-C stopped before they started (JSON: `not_checked`)."""
    left = getattr(args, "not_checked", [])
    return {"not_checked": left} if left else {}


def _result_dict(report, args=None) -> dict:
    """A report as JSON: what the text says (`args`: the command's, for its hints)."""
    d = {"verdict": report.verdict, "properties": list(report.properties),
         "property": report.kind or None,
         "reason": report.reason or None, "limit": report.limit or None,
         "statistics": report.stats.as_dict()}
    if args is not None and report.verdict == "inconclusive" and report.limit \
            and report.kind != "livelock" and (tries := _next_tries(args, report)):
        d["to_go_further"] = tries
    if report.trace is not None:
        d["counterexample_length"] = len(report.trace)
        if report.kind != "livelock":
            d["counterexample_shortest"] = report.shortest
        if report.kind == "deadlock":
            net = report.network
            d["not_at_end"] = [net.machines[m].full_name
                               for m in net.not_at_end(report.trace.states[-1])]
    if report.at_least is not None:
        d["shortest_at_least"] = report.at_least
    if report.components is not None:
        d["components"] = report.components
    if report.symmetry is not None:
        d.update(report.symmetry.as_dict(report.stats.states))
    if report.composition is not None:
        d["compositional"] = report.composition.as_dict()
    if report.unreached is not None:
        d["unreached_states"] = {t: list(states) for t, states in report.unreached}
        # compositional: what is named is unused, what is not may still be unused
        d["coverage_exact"] = report.composition is None
    if report.untaken is not None:
        protocol = report.network.protocol
        d["untaken_transitions"] = {
            t: [{"index": i, "from": tr.src, "to": tr.dst, "label": tr.label(),
                 "line": tr.loc.line if tr.loc else None}
                for i in indices for tr in [protocol.template(t).transitions[i]]]
            for t, indices in report.untaken}
    return d


def _stats_line(s: Stats) -> str:
    rate = f"{s.states_per_s:,.0f} states/s" if s.elapsed > 0 else ""
    return (f"states: {s.states:,}  transitions: {s.transitions:,}  depth: {s.depth}  "
            f"time: {s.elapsed:.3f} s  {rate}  peak memory: {s.peak_rss / 2**20:.0f} MiB")


def _progress_printer(prefix: str, memory: int):
    """The progress line on stderr: states, depth, rate, and memory against its limit, then
    the check's note (a violation the depth-first probe found, kept should the search stop)."""
    def show(s: Stats) -> None:
        note = f"; {s.note}" if s.note else ""
        print(f"\r{prefix}: {s.states:,} states, depth {s.depth}, "
              f"{s.states_per_s:,.0f} states/s, {s.peak_rss / 2**20:,.0f} of "
              f"{memory / 2**20:,.0f} MiB{note}", end="", file=sys.stderr, flush=True)
    return show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
