"""The `hybrid` command line: run scenarios of the hybrid simulator.

    hybrid list                                  built-in scenarios
    hybrid simulate example                      run a built-in scenario
    hybrid simulate my.yaml --out runs/a --seed 3 --duration 120 --protocol scs

Exit codes: 0 ok, 1 a monitor violation stopped the run, 2 invalid input or usage.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from fsmspec.errors import EXIT_INVALID, EXIT_VIOLATED, SpecError
from hybrid.scenario import builtin_scenarios, load_scenario

EXIT_OK = 0
EPILOG = """exit codes:
  0  the run completed
  1  a monitor violation stopped the run (report printed, violation.json written)
  2  invalid input or usage (errors name file:line:column)"""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="hybrid", description=__doc__.splitlines()[0], epilog=EPILOG,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("simulate", help="run a scenario and write a run folder", epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("scenario", help="a built-in scenario name (see `hybrid list`) or a YAML file")
    s.add_argument("--protocol", help="protocol: a built-in name (acs, scs) or a YAML file")
    s.add_argument("--out", help="run folder (default runs/NAME-seedSEED)")
    s.add_argument("--seed", type=int, help="random seed (acoustic losses, choices)")
    s.add_argument("--duration", type=float, help="simulated seconds")
    s.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    s.set_defaults(func=cmd_simulate)
    ls = sub.add_parser("list", help="list the built-in scenarios")
    ls.set_defaults(func=cmd_list)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except SpecError as exc:
        for d in exc.diagnostics:
            print(d, file=sys.stderr)
        n = sum(d.severity == "error" for d in exc.diagnostics)
        print(f"{n} error{'s' if n != 1 else ''}", file=sys.stderr)
        return EXIT_INVALID


def cmd_list(_args: argparse.Namespace) -> int:
    for name, path in builtin_scenarios().items():
        sc = load_scenario(path)
        print(f"{name:12s} {sc.description}  ({sc.n} vehicles, {Path(sc.protocol_file).stem}, "
              f"{sc.duration:g} s)")
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    from hybrid.outputs import write_run
    from hybrid.simulate import simulate

    sc = load_scenario(args.scenario).with_overrides(args.protocol, args.duration, args.seed)
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-seed{sc.seed}"
    res = simulate(sc)
    m = write_run(res, out)
    if not args.no_plots:
        from hybrid.plots import plot_run
        plot_run(res, out / "plots")
    print(summary(m, out))
    if res.violation is not None:
        print(res.violation.report(), file=sys.stderr)
        return EXIT_VIOLATED
    return EXIT_OK


def summary(m: dict, out: Path) -> str:
    """A short human summary of metrics.json."""
    def f(d: dict) -> str:
        return "n/a" if d["rms"] is None else f"rms {d['rms']:.3f} m, max {d['max']:.3f} m"
    lines = [
        f"scenario {m['scenario']} ({m['protocol']}, {m['strategy'].upper()}, th = {m['th']:g},"
        f" seed {m['seed']}): {m['duration_s']:g} s simulated in {m['wall_time_s']:.2f} s",
        f"  along-path formation error after {m['converged_after_s']:g} s: "
        f"{f(m['along_path_error_m'])}",
        f"  cross-track error: {f(m['cross_track_error_m'])}",
        f"  estimator error: {f(m['estimator_error_m'])}",
        f"  messages: {m['acoustic_messages']} acoustic, {m['optical_messages']} optical; "
        f"search {m['total_search_time_s']:.1f} s, communicating "
        f"{m['total_communicating_time_s']:.1f} s (all vehicles)",
        f"  protocol steps: {m['protocol_steps']} {m['protocol_steps_by_cause']}",
    ]
    if m["blocked_machines_at_end"]:
        lines.append(f"  warning: machines blocked at the end: {m['blocked_machines_at_end']}")
    if m["violation"] is not None:
        lines.append(f"  STOPPED by the monitor at t = {m['violation']['time']:.2f} s")
    lines.append(f"  run folder: {out}")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
