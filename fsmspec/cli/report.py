"""How `fsmspec check` prints its reports: verdict lines, counterexample tables, sweep tables,
statistics, coverage warnings, the progress line, and the JSON document."""

from __future__ import annotations

import json
import sys

from fsmspec.checks.compose.safety import applicability
from fsmspec.checks.report import CheckResult, worst_exit_code
from fsmspec.checks.symmetry.safety import symmetry_stats_line
from fsmspec.cli.traceout import write_trace_out
from fsmspec.output.tracetext import format_table, trace_json
from fsmspec.semantics.clocks import time_label
from verify import Stats


def run_values(args, protocol) -> dict:
    """The values of the parameters given by `--set` in the protocol of one run."""
    names = getattr(args, "set_names", [])
    return {p.name: p.value for p in protocol.params if p.name in names}


def run_params(args, protocol) -> str:
    """`T=15 K=2`: those values as the tables and headers show them ("" without --set)."""
    return " ".join(f"{k}={v:g}" for k, v in run_values(args, protocol).items())


def _params_cell(args, r, width: int) -> str:
    """A table row's parameter column ("" without --set)."""
    return f"{run_params(args, r.network.protocol):<{width}} " if width else ""


def _params_width(args, reports) -> int:
    """The parameter column's width (0: no column, without --set)."""
    if not getattr(args, "set_names", []):
        return 0
    return max(len("params"), *(len(run_params(args, r.network.protocol)) for *_, r in reports))


def _params_head(width: int) -> str:
    return f"{'params':<{width}} " if width else ""


def _header_params(args, report) -> str:
    """`, T=15` after the header's topology when parameters were set."""
    text = run_params(args, report.network.protocol)
    return f", {text}" if text else ""


def stopped(limit: str) -> str:
    """How a search that hit `limit` ended, for the verdict line."""
    return "stopped by Ctrl-C" if limit == "interrupted" else f"stopped at the {limit}"


def print_properties(args, name: str, reports) -> int:
    """Several properties: each run's report in turn (JSON: a list of them)."""
    if args.json:
        print_json(args, name, reports)
    elif len({(n, t, run_params(args, r.network.protocol)) for n, t, r in reports}) == 1:
        for n, t, r in reports:
            print_single(args, name, n, t, r)
        write_trace_out(args, name, reports[0][0], reports[0][1],
                        next((r for _, _, r in reports if r.trace), reports[0][2]))
    else:
        semantics = time_label(reports[0][2].network.protocol, args.time)
        print(f"{args.file}: protocol '{name}', {semantics}")
        pw = _params_width(args, reports)
        header = f"{_params_head(pw)}{'N':>3}  {'topology':<10} {'property':<19} " \
                 f"{'verdict':<13} {'states':>10} {'depth':>6} {'time':>8}"
        print(header)
        print("-" * len(header))
        for n, t, r in reports:
            prop = "/".join(r.properties)
            verdict = r.kind if r.verdict == "violated" else r.verdict
            print(f"{_params_cell(args, r, pw)}{n:>3}  {t:<10} {prop:<19} {verdict:<13} "
                  f"{r.stats.states:>10} "
                  f"{r.stats.depth:>6} {r.stats.elapsed:>7.2f}s")
        print_run_notes(args, reports)
    return worst_exit_code(r.exit_code for _, _, r in reports)


def print_single(args, name: str, n: int, topo: str, report) -> None:
    if args.json:
        print_json(args, name, [(n, topo, report)])
        return
    if report.kind == "livelock":
        print_livelock(args, name, n, topo, report)
        return
    count = len(report.network.machines)
    print(f"{args.file}: protocol '{name}', N={n}, topology {topo}{_header_params(args, report)}, "
          f"{count} machine{'s' if count != 1 else ''}, "
          f"{time_label(report.network.protocol, args.time)}")
    held = claims(report.properties, report.network)
    comp = report.composition
    if report.verdict == "holds" and report.store is not None:
        print(f"verdict: HOLDS (probabilistic: {report.store.expected_omissions:.3g} states "
              f"expected missed) — {' and '.join(held)} among the states the "
              f"{report.store.store} store kept apart")
    elif report.verdict == "holds":
        print(f"verdict: HOLDS — {' and '.join(held)}")
    elif comp is not None and comp.failure and report.verdict == "inconclusive":
        print_composition_failure(comp)
    elif report.verdict == "inconclusive":
        found = [w for p, w in (("deadlock", "deadlock"), ("invariants", "invariant violation"))
                 if p in report.properties] or ["semantic error"]
        print(f"verdict: INCONCLUSIVE — {stopped(report.limit)}; no "
              f"{' or '.join(found)} among the states explored")
        if tries := next_tries(args, report):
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
                  f"{stopped(report.limit)} at depth {report.at_least}: a shortest "
                  f"counterexample has at least {report.at_least} steps")
    if comp is not None:
        print(comp.line())
        print("link networks, summed: " + stats_line(report.stats))
    elif report.symmetry is not None:
        print(report.symmetry.group.describe())
        print(symmetry_stats_line(report.symmetry, stats_line(report.stats)))
    else:
        print(stats_line(report.stats))
    if report.store is not None:
        print(report.store.line())
    if report.workers is not None:
        print(f"distributed: {report.workers} worker{'s' if report.workers != 1 else ''}, the "
              f"states partitioned by hash; peak memory: the largest worker's")
    print_unreached(report, coverage=getattr(args, "coverage", False))


def print_unreached(report, prefix: str = "", coverage: bool = False) -> None:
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


def claims(properties: tuple[str, ...], net) -> list[str]:
    """What a HOLDS verdict establishes, in words."""
    claims = []
    if "deadlock" in properties:
        claims.append("no deadlock is reachable")
    if "invariants" in properties:
        k = len(net.protocol.invariants)
        claims.append(f"the {k} invariants hold in every reachable state" if k != 1
                      else "the invariant holds in every reachable state")
    return claims or ["no semantic error is reachable"]


def print_composition_failure(comp) -> None:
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


def print_livelock(args, name: str, n: int, topo: str, report) -> None:
    count = len(report.network.machines)
    print(f"{args.file}: protocol '{name}', N={n}, topology {topo}{_header_params(args, report)}, "
          f"{count} machine{'s' if count != 1 else ''}, "
          f"{time_label(report.network.protocol, args.time)}")
    comp = report.composition
    if report.verdict == "holds":
        print("verdict: HOLDS — no weakly fair cycle without progress is reachable")
    elif comp is not None and comp.failure and report.verdict == "inconclusive":
        print_composition_failure(comp)
    elif report.verdict == "inconclusive" and report.reason:
        print(f"verdict: INCONCLUSIVE — {stopped(report.limit)}: {report.reason}")
    elif report.verdict == "inconclusive" and report.components is not None:
        print(f"verdict: INCONCLUSIVE — {stopped(report.limit)}; no weakly fair cycle "
              f"without progress among the {report.stats.states:,} states stored (their "
              f"components searched), the states beyond them unexplored")
    elif report.verdict == "inconclusive":
        print(f"verdict: INCONCLUSIVE — {stopped(report.limit)}; the state graph is "
              f"incomplete, so no cycle is reported")
    else:
        k = report.cycle_start
        print(f"verdict: LIVELOCK — {report.reason}; counterexample, {k} step"
              f"{'s' if k != 1 else ''} to the cycle, then a cycle of {len(report.trace) - k}:")
        print(format_table(report.network, report.trace, cycle_start=k))
    line = stats_line(report.stats)
    if comp is not None:
        print(comp.line())
        line = "link networks, summed: " + line
    if report.components is not None:
        line = line.replace("  time:", f"  components: {report.components:,}  time:")
    if report.symmetry is not None:
        print(report.symmetry.group.describe())
        line = symmetry_stats_line(report.symmetry, line)
    print(line)


def print_sweep(args, name: str, reports) -> None:
    if args.json:
        print_json(args, name, reports)
        return
    semantics = time_label(reports[0][2].network.protocol, args.time)
    print(f"{args.file}: protocol '{name}', {semantics}")
    pw = _params_width(args, reports)
    header = f"{_params_head(pw)}{'N':>3}  {'topology':<10} {'verdict':<13} {'states':>10} " \
             f"{'depth':>6} {'time':>8}"
    print(header)
    print("-" * len(header))
    for n, t, r in reports:
        verdict = r.kind if r.verdict == "violated" else r.verdict
        full = f"  (unreduced {r.symmetry.states_full:,}, group {r.symmetry.group_size})" \
            if r.symmetry is not None else ""
        if r.store is not None:
            full = f"  ({r.store.store}: {r.store.expected_omissions:.2g} states expected " \
                   f"missed)"
        if r.composition is not None:
            k = r.composition.links
            full = f"  (compositional: {k} link{'s' if k != 1 else ''}, largest " \
                   f"{r.composition.largest:,} states)"
        print(f"{_params_cell(args, r, pw)}{n:>3}  {t:<10} {verdict:<13} {r.stats.states:>10} "
              f"{r.stats.depth:>6} {r.stats.elapsed:>7.2f}s{full}")
    print_run_notes(args, reports)


def print_run_notes(args, reports) -> None:
    """Per run of a table: what a verdict that holds says nothing of (stderr)."""
    for n, t, r in reports:
        if "livelock" in r.properties:
            continue  # the livelock search reports no coverage
        where = " ".join(filter(None, [run_params(args, r.network.protocol), f"N={n} {t}"]))
        print_unreached(r, f"{where}: ", getattr(args, "coverage", False))


def not_checked(args) -> dict:
    """The runs of a sweep that Ctrl-C or the time limit stopped before they started (JSON:
    `not_checked`)."""
    left = getattr(args, "not_checked", [])
    return {"not_checked": left} if left else {}


def print_json(args, name: str, reports) -> None:
    """The one JSON document of `fsmspec check --json`, whatever ran: the protocol, the
    verdict of all runs together, and `runs`, one object per search (a team size, a topology
    and the properties of that search), each with its counterexample when it has one
    (fsmspec/cli/check_output.schema.json)."""
    breach = getattr(args, "envelope_breach", None) or ""
    verdict = CheckResult(tuple(r for _, _, r in reports), breach).verdict
    envelope = {} if getattr(args, "envelope", None) is None else {
        "envelope": {"file": args.envelope, "breach": breach or None}}
    runs = [{**({"params": run_values(args, r.network.protocol)}
                if getattr(args, "set_names", []) else {}),
             "vehicles": n, "topology": t, **result_dict(r, args),
             **({"counterexample": trace_json(r.network, r.trace)} if r.trace else {}),
             **({"cycle_start": r.cycle_start} if r.cycle_start is not None else {})}
            for n, t, r in reports]
    print(json.dumps({"protocol": name, "file": args.file, "time": args.time,
                      "verdict": verdict, "runs": runs, **envelope, **not_checked(args)},
                     indent=2))


def result_dict(report, args=None) -> dict:
    """A report as JSON: what the text says (`args`: the command's, for its hints)."""
    d = {"verdict": report.verdict, "properties": list(report.properties),
         "property": report.kind or None,
         "reason": report.reason or None, "limit": report.limit or None,
         "statistics": report.stats.as_dict()}
    if args is not None and report.verdict == "inconclusive" and report.limit \
            and report.kind != "livelock" and (tries := next_tries(args, report)):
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
    if report.workers is not None:
        d["workers"] = report.workers
    if report.store is not None:
        d["store"] = report.store.as_dict()
        if report.verdict == "holds":
            d["probabilistic"] = True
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


def stats_line(s: Stats) -> str:
    rate = f"{s.states_per_s:,.0f} states/s" if s.elapsed > 0 else ""
    return (f"states: {s.states:,}  transitions: {s.transitions:,}  depth: {s.depth}  "
            f"time: {s.elapsed:.3f} s  {rate}  peak memory: {s.peak_rss / 2**20:.0f} MiB")


def progress_printer(prefix: str, memory: int):
    """The progress line on stderr: states, depth, rate, and memory against its limit, then
    the check's note (a violation the depth-first probe found, kept should the search stop)."""
    def show(s: Stats) -> None:
        note = f"; {s.note}" if s.note else ""
        print(f"\r{prefix}: {s.states:,} states, depth {s.depth}, "
              f"{s.states_per_s:,.0f} states/s, {s.peak_rss / 2**20:,.0f} of "
              f"{memory / 2**20:,.0f} MiB{note}", end="", file=sys.stderr, flush=True)
    return show


def next_tries(args, report) -> list[str]:
    """What else may decide a safety check that stopped at a limit."""
    tries = []
    if getattr(args, "search", "bfs") == "bfs" and not getattr(args, "symmetry", False) \
            and not getattr(args, "compositional", False):  # dfs and it are exclusive
        tries.append("--search dfs reaches a deep deadlock or violation after far fewer states")
    if not getattr(args, "compositional", False) \
            and not applicability(report.network.protocol):
        tries.append("--compositional proves the safety properties link by link, for any N")
    return tries
