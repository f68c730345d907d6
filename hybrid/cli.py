"""The `hybrid` command line: run scenarios of the hybrid simulator.

    hybrid list                                  built-in scenarios
    hybrid simulate example                      run a built-in scenario
    hybrid simulate my.yaml --out runs/a --seed 3 --duration 120 --protocol scs
    hybrid sweep SWEEP.yaml [--out runs/NAME] [--jobs 2 | --scheduler tcp://HOST:8786]
    hybrid report runs/NAME/results.csv [--out report.md]
    hybrid envelope example [--protocol acs] [-o envelope.yaml]
    hybrid replay TRACE.json [--scenario example] [--out runs/replay-TRACE]

Exit codes: 0 ok, 1 a monitor violation stopped the run (sweep: some runs failed), 2 invalid
input or usage, 3 an output (a file, stdout) could not be written, 130 interrupted (Ctrl-C),
143 stopped by SIGTERM (as Ctrl-C), 141 stdout was a pipe that its reader closed.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import argparse

# Above, only modules the interpreter has loaded at its start: the console script's
# `from hybrid.cli import main` costs nothing and Ctrl-C reaches `main` at once. The parser is
# built from light modules; each command imports the simulator (numpy, numba, networkx) when it
# runs, all within `main`'s handling of Ctrl-C.

EXIT_OK = 0
EXIT_VIOLATED = 1  # as textio.errors
EXIT_INVALID = 2
EXIT_WRITE = 3  # as hybrid.run.writes
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + 15  # SIGTERM, handled as Ctrl-C: the finished work is kept
_terminated: list[int] = []  # the SIGTERM received, if one was


def _on_sigterm(signum: int, frame: object) -> None:
    """SIGTERM (a job scheduler, `kill`) stops the command as Ctrl-C does, through the same
    handler (`verify.sigint`); the exit code then says SIGTERM."""
    import signal

    _terminated.append(signum)
    signal.raise_signal(signal.SIGINT)
EPILOG = """exit codes:
  0    the run completed
  1    a monitor violation stopped the run (report printed, violation.json written)
  2    invalid input or usage (errors name file:line:column, or the option)
  3    an output file could not be written (disk full, no permission); summary printed
       (also: stdout could not be written)
  130  interrupted with Ctrl-C (the partial run is written, without plots)
  143  stopped by SIGTERM: as Ctrl-C
  141  the reader of stdout went away (a closed pipe): the run is written, nothing said"""


def build_parser() -> argparse.ArgumentParser:
    import argparse

    class _Parser(argparse.ArgumentParser):
        def error(self, message: str) -> None:  # type: ignore[override]
            self.print_usage(sys.stderr)
            self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")

    def path(text: str) -> str:
        """A path option: an empty one names no file (it wrote to the default folder)."""
        if not text:
            raise argparse.ArgumentTypeError("an empty path; give a file or folder name, or "
                                             "leave the option out for the default")
        return text

    p = _Parser(prog="hybrid", description=__doc__.splitlines()[0], epilog=EPILOG,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("simulate", help="run a scenario and write a run folder", epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("scenario", help="a built-in scenario name (see `hybrid list`) or a YAML file")
    s.add_argument("--protocol", help="protocol: a built-in name (acs, scs) or a YAML file")
    s.add_argument("--out", type=path, help="run folder (default runs/NAME-seedSEED)")
    s.add_argument("--seed", type=int, help="random seed (acoustic losses, choices)")
    s.add_argument("--duration", type=float, help="simulated seconds")
    s.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    s.add_argument("--ideal", metavar="PARTS",
                   help="idealise the world, replacing the scenario's `ideal`: all, none, or a "
                   "comma list of thrusters, navigation, acoustic")
    s.add_argument("--no-animation", action="store_true", help="skip animation.html")
    s.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="set a parameter of the protocol's 'params:' section (as fsmspec "
                        "check --set; one value each)")
    s.set_defaults(func=cmd_simulate)
    rp = sub.add_parser("replay", help="drive a simulation along a counterexample of "
                        "`fsmspec check --trace-out TRACE.json`", epilog=EPILOG,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    rp.add_argument("trace", help="a counterexample written by fsmspec check --trace-out X.json")
    rp.add_argument("--scenario", default="example",
                    help="the scenario (built-in name or YAML file) whose team and physics run "
                         "the trace's protocol (default: example)")
    rp.add_argument("--out", help="run folder (default runs/replay-TRACENAME)")
    rp.add_argument("--repeat", type=int, default=3,
                    help="times a livelock's cycle is taken after the trace (default 3)")
    rp.add_argument("--patience", type=float, default=60.0,
                    help="seconds an input of the trace is waited for before it is forced "
                         "(default 60)")
    rp.add_argument("--seed", type=int, help="random seed (acoustic losses, choices)")
    rp.add_argument("--duration", type=float, help="simulated seconds")
    rp.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    rp.add_argument("--no-animation", action="store_true", help="skip animation.html")
    rp.set_defaults(func=cmd_replay)
    ls = sub.add_parser("list", help="list the built-in scenarios")
    ls.set_defaults(func=cmd_list)
    w = sub.add_parser("sweep", help="run a parameter sweep into a results table",
                       epilog=SWEEP_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("sweep", help="a sweep file (docs/sweeps.md)")
    w.add_argument("--out", type=path,
                   help="results folder (default runs/SWEEPNAME); holds results.csv")
    w.add_argument("--jobs", type=int, help="local worker processes (default: all cores)")
    w.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://HOST:PORT)")
    w.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    w.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="set a parameter of the protocol's 'params:' section in every run")
    w.set_defaults(func=cmd_sweep)
    r = sub.add_parser("report", help="plots and a Markdown summary of a sweep's results")
    r.add_argument("results", help="a results.csv written by `hybrid sweep`")
    r.add_argument("--out", type=path, help="Markdown file (default: report.md beside the table)")
    r.add_argument("--figures", type=path,
                   help="folder of the figures (default: FOLDER-of-out/img)")
    r.add_argument("--title", help="title of the summary")
    r.add_argument("--intro", type=path, help="a Markdown file placed after the title")
    r.set_defaults(func=cmd_report)
    e = sub.add_parser("envelope", help="the timing bounds a scenario's physics gives its "
                       "protocol, beside the declared ones", epilog=ENVELOPE_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("scenario", help="a built-in scenario name or a YAML file")
    e.add_argument("--protocol", help="protocol: a built-in name (acs, scs) or a YAML file")
    e.add_argument("-o", "--out", help="write the envelope file (YAML) for "
                   "`fsmspec check --time discrete --envelope FILE`")
    e.set_defaults(func=cmd_envelope)
    return p


ENVELOPE_EPILOG = """exit codes:
  0    derived (and written): the verdict line says whether the declared timing covers it
  2    invalid input or usage (an untimed protocol; errors name file:line:column)
  3    the envelope file could not be written"""


def cmd_envelope(args: argparse.Namespace) -> int:
    from hybrid.run.writes import WriteError
    from hybrid.scenario.bounds import derive_envelope, write_envelope
    from hybrid.scenario.loader import load_scenario
    from textio.outfiles import check_output

    sc = load_scenario(args.scenario).with_overrides(args.protocol)
    check_output(args.out, "--out", [sc.file, sc.protocol_file])
    derived = derive_envelope(sc)
    print(derived.table())
    if args.out:
        try:
            write_envelope(derived, args.out)
        except OSError as exc:
            raise WriteError(Path(args.out), exc.strerror or str(exc)) from None
        print(f"envelope file: {args.out}")
    return EXIT_OK


SWEEP_EPILOG = """exit codes:
  0    every run completed
  1    the sweep completed, some runs failed or were stopped by the monitor (see results.csv)
  2    invalid input or usage (errors name file:line:column, or the option)
  3    the results table could not be written (disk full): the finished runs are in it, rerun
       (also: stdout could not be written)
  130  interrupted with Ctrl-C: the finished runs are in results.csv, rerun to continue
  143  stopped by SIGTERM: as Ctrl-C (the workers end too)
  141  the reader of stdout went away (a closed pipe): nothing said"""


def cmd_sweep(args: argparse.Namespace) -> int:
    from fsmspec.cli.params import one_value_each
    from hybrid.run.writes import WriteError, check_not_input, make_folder
    from hybrid.sweeps.runner import check_pool, run_sweep
    from hybrid.sweeps.spec import load_sweep, with_params

    check_pool(args.jobs, args.scheduler)
    sweep = with_params(load_sweep(args.sweep), one_value_each(args.set))
    out = Path(args.out) if args.out else Path("runs") / sweep.name
    check_not_input([(out / "results.csv", "--out"), (out / "results.csv.tmp", "--out")],
                    sweep.inputs())
    make_folder(out, "--out")
    try:
        res = run_sweep(sweep, out, args.jobs, args.scheduler, not args.no_progress)
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are in {out / 'results.csv'}; rerun to continue",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except WriteError as exc:
        print(f"error: {exc}; the finished runs are in {out / 'results.csv'}; rerun to "
              "continue", file=sys.stderr)
        return EXIT_WRITE
    print(f"sweep {sweep.name}: {res.total} runs, {res.skipped} already done, {res.ran} run now"
          f" ({res.failed} failed or stopped); table: {res.table}")
    return EXIT_VIOLATED if res.failed_total else EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from hybrid.run.writes import WriteError, check_not_input
    from hybrid.scenario.inputs import read_input, scenario_error
    from hybrid.sweeps.report import FIGURE, write_report

    table = Path(args.results)
    out = Path(args.out) if args.out else table.with_name("report.md")
    figures = Path(args.figures) if args.figures else out.parent / "img"
    figures_option = "--figures" if args.figures else "--out (the figures go to its img/)"
    check_not_input([(out, "--out"), (figures / FIGURE, figures_option)],
                    [table] + ([Path(args.intro)] if args.intro else []))
    intro = read_input(Path(args.intro), "the --intro Markdown file") if args.intro else ""
    if out.is_dir():
        raise scenario_error(f"{out} is a folder", "--out", "give the Markdown file to write")
    for folder, option in ((out.parent, "--out"), (figures, figures_option)):
        if folder.exists() and not folder.is_dir():
            raise scenario_error(f"{folder} exists and is not a folder", option)
    try:
        write_report(table, out, figures, args.title or f"Sweep report: {report_name(table)}",
                     intro)
    except WriteError as exc:
        raise scenario_error(str(exc), figures_option if exc.path.parent == figures
                             else "--out") from None
    print(f"report: {out} (figures in {figures})")
    return EXIT_OK


def report_name(table: Path) -> str:
    """What a report is named after: the table's folder (of the absolute path, so a bare
    file name names the current folder), else the file's name."""
    return Path(os.path.abspath(table)).parent.name or table.name


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command and return its exit code. A failed write to stdout is one line on
    stderr and exit 3 (unless the command failed otherwise: its code is kept); a closed pipe
    (`hybrid list | head -1`) ends quietly with 141, as Unix tools killed by SIGPIPE
    (`textio.stdout`). Ctrl-C at any moment, while the modules load too, is one line on
    stderr and exit 130."""
    command = ["hybrid"]  # named once the arguments are parsed
    try:
        from textio.stdout import run_guarded

        code = run_guarded(lambda: run_command(argv, command), EXIT_WRITE, EXIT_INVALID)
    except KeyboardInterrupt:
        print(f"{' '.join(command)}: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    return EXIT_TERMINATED if code == EXIT_INTERRUPTED and _terminated else code


def run_command(argv: Sequence[str] | None, command: list[str] | None = None) -> int:
    """Parse ``argv`` and run its command; input errors and failed file writes become their
    exit codes (Ctrl-C is `main`'s); `command` gets the command's name."""
    import signal
    import threading

    from hybrid.run.writes import WriteError
    from textio.errors import SpecError
    from verify import sigint

    args = build_parser().parse_args(argv)
    if command is not None:
        command.append(args.command)
    sigint.install()  # Ctrl-C while numba compiles waits for it (verify.sigint)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)  # as Ctrl-C: the finished work is kept
    try:
        return int(args.func(args))
    except SpecError as exc:
        return print_errors(exc)
    except WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_WRITE


def print_errors(exc) -> int:
    """Print located diagnostics and their count on stderr; the exit code of invalid input."""
    for d in exc.diagnostics:
        print(d, file=sys.stderr)
    n = sum(d.severity == "error" for d in exc.diagnostics)
    print(f"{n} error{'s' if n != 1 else ''}", file=sys.stderr)
    return EXIT_INVALID


def cmd_list(_args: argparse.Namespace) -> int:
    from hybrid.scenario.loader import builtin_scenarios, load_scenario

    for name, path in builtin_scenarios().items():
        sc = load_scenario(path)
        print(f"{name:12s} {sc.description}  ({sc.n} vehicles, {Path(sc.protocol_file).stem}, "
              f"{sc.duration:g} s)")
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    from fsmspec.cli.params import one_value_each
    from hybrid.run.simulate import simulate
    from hybrid.scenario.loader import load_scenario

    ideal = None if args.ideal is None else {"all": True, "none": False}.get(
        args.ideal, args.ideal.split(","))
    sc = load_scenario(args.scenario, ideal).with_overrides(args.protocol, args.duration,
                                                            args.seed, one_value_each(args.set))
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-seed{sc.seed}"
    prepare_run_folder(out, [Path(sc.file), Path(sc.protocol_file)])
    return finish_run(args, simulate(sc, interruptible=True), out)


def cmd_replay(args: argparse.Namespace) -> int:
    from hybrid.run.replay import load_trace, replay, summary_lines, trace_protocol_file
    from hybrid.scenario.inputs import scenario_error
    from hybrid.scenario.loader import load_scenario

    if args.repeat < 0:
        raise scenario_error(f"expected a number of repetitions >= 0, got {args.repeat}",
                             "--repeat")
    if not (args.patience >= 0.0 and args.patience < float("inf")):
        raise scenario_error(f"expected a finite number of seconds >= 0, got "
                             f"{args.patience:g}", "--patience")
    trace = load_trace(args.trace)
    sc = load_scenario(args.scenario).with_overrides(None, args.duration, args.seed)
    out = Path(args.out) if args.out else Path("runs") / f"replay-{Path(args.trace).stem}"
    prepare_run_folder(out, [Path(sc.file), Path(trace_protocol_file(trace)), Path(args.trace)])
    rep = replay(trace, sc, args.repeat, args.patience, interruptible=True)
    return finish_run(args, rep.result, out, {"replay": rep.summary},
                      summary_lines(rep.summary))


def prepare_run_folder(out: Path, inputs: list[Path]) -> None:
    """Before the run: the folder can be made and writing it destroys no input."""
    from hybrid.run.outputs import PLOT_FILES, RUN_FILES
    from hybrid.run.writes import check_not_input, make_folder

    check_not_input([(out / f, "--out") for f in RUN_FILES]
                    + [(out / "plots" / f, "--out") for f in PLOT_FILES], inputs)
    make_folder(out, "--out")  # before the run: a bad folder must not cost the simulation


def finish_run(args: argparse.Namespace, res, out: Path, extra: dict | None = None,
               lines: Sequence[str] = ()) -> int:
    """Write the run folder (metrics with ``extra``; plots and animation unless skipped or
    interrupted), print the summary (with ``lines``) and return the exit code."""
    from hybrid.run.outputs import metrics, write_run
    from hybrid.run.writes import WriteError

    m = {**metrics(res), **(extra or {})}
    text = summary(m, out, lines)
    try:
        write_run(res, out, m)
        if not args.no_plots and not res.interrupted:
            from hybrid.run.plots import plot_run
            plot_run(res, out / "plots")
        if not args.no_animation and not res.interrupted:
            from hybrid.run.animation import write_animation
            write_animation(res, out / "animation.html", extra)
    except WriteError as exc:
        print(text)
        print(f"error: {exc}; the run's results are incomplete in {out}", file=sys.stderr)
        if res.violation is not None:
            print(res.violation.report(), file=sys.stderr)
        return EXIT_WRITE
    print(text)
    if res.interrupted:
        print(f"interrupted at t = {m['duration_s']:g} s: the partial run is in {out}"
              f"{'' if args.no_plots else ' (no plots)'}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.violation is not None:
        print(res.violation.report(), file=sys.stderr)
        return EXIT_VIOLATED
    return EXIT_OK


def nav_lines(m: dict) -> list[str]:
    """The summary's line on the navigation estimate, or on the models idealised."""
    nav, ideal = m.get("navigation_error"), m.get("ideal") or []
    lines = []
    if nav is not None and nav["position_m"]["rms"] is not None:
        lines.append(f"  navigation error: position rms {nav['position_m']['rms']:.3f} m, "
                     f"heading rms {nav['heading_deg']['rms']:.2f}°")
    if ideal:
        lines.append(f"  idealised: {', '.join(ideal)} (the scenario's `ideal`)")
    return lines


def summary(m: dict, out: Path, extra: Sequence[str] = ()) -> str:
    """A short human summary of metrics.json."""
    from hybrid.comms.envelope import envelope_line

    def f(d: dict) -> str:
        return "n/a" if d["rms"] is None else f"rms {d['rms']:.3f} m, max {d['max']:.3f} m"
    lines = [
        f"scenario {m['scenario']} ({m['protocol']}, {m['strategy'].upper()}, th = {m['th']:g},"
        f" seed {m['seed']}): {m['duration_s']:g} s simulated in {m['wall_time_s']:.2f} s",
        f"  along-path formation error after {m['converged_after_s']:g} s: "
        f"{f(m['along_path_error_m'])}",
        f"  cross-track error: {f(m['cross_track_error_m'])}",
        f"  estimator error: {f(m['estimator_error_m'])}",
        *nav_lines(m),
        f"  messages: {m['acoustic_messages']} acoustic, {m['optical_messages']} optical; "
        f"search {m['total_search_time_s']:.1f} s, communicating "
        f"{m['total_communicating_time_s']:.1f} s (all vehicles)",
        f"  protocol steps: {m['protocol_steps']}" + (" (" + ", ".join(
            f"{cause} {k}" for cause, k in m["protocol_steps_by_cause"].items()) + ")"
            if m["protocol_steps_by_cause"] else ""),
    ]
    lines.append(envelope_line(m["envelope"]))
    if m["blocked_machines_at_end"]:
        blocked = ", ".join(f"{name} since {since:.2f} s"
                            for name, since in m["blocked_machines_at_end"].items())
        lines.append(f"  warning: machines blocked at the end: {blocked}")
    if m["violation"] is not None:
        lines.append(f"  STOPPED by the monitor at t = {m['violation']['time']:.2f} s")
    if m["interrupted"]:
        lines.append(f"  INTERRUPTED (Ctrl-C) at t = {m['duration_s']:.2f} s")
    lines += extra
    lines.append(f"  run folder: {out}")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
