"""`fsmspec check --trace-out FILE`: the first counterexample as a sequence chart (Markdown,
Mermaid, SVG) or JSON."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from fsmspec.cli.args import usage_error
from fsmspec.output.diagram import (
    chart_as_dict,
    sequence_chart,
)
from textio.outfiles import check_output, write_file

if TYPE_CHECKING:  # the option is defined without the checks (fsmspec --help)
    from fsmspec.checks.report import CheckReport

TRACE_SUFFIXES = (".md", ".mmd", ".svg", ".json")


# ---- fsmspec check --trace-out --------------------------------------------------------------
def add_trace_out_option(c: argparse.ArgumentParser) -> None:
    c.add_argument("--trace-out", metavar="FILE", default=None,
                   help="write the counterexample as a sequence chart: .md (Mermaid in "
                        "Markdown), .mmd (Mermaid), .svg, or .json")


def check_trace_out(args: argparse.Namespace, runs: list) -> None:
    """Usage errors of --trace-out, raised before anything is explored."""
    from fsmspec.semantics.topology import topology_files  # networkx: loaded by the check

    path = getattr(args, "trace_out", None)
    if path is None:
        return
    check_output(path, "--trace-out", [args.file, *topology_files(getattr(args, "topology", None))])
    if Path(path).suffix.lower() not in TRACE_SUFFIXES:
        raise usage_error("--trace-out", f"cannot tell the format of '{path}'",
                     "name a .md, .mmd, .svg or .json file")
    if len(runs) != 1:
        raise usage_error("--trace-out", f"--trace-out writes one counterexample, but {len(runs)} "
                     "checks were asked for", "give a single --vehicles N and --topology T")
    target, folder = Path(path), Path(path).parent
    if target.is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK) or (
            target.exists() and not os.access(target, os.W_OK)):
        why = ("it is a folder" if target.is_dir() else
               f"no folder {folder}" if not folder.is_dir() else "not writable")
        raise usage_error("--trace-out", f"cannot write '{path}': {why}",
                     "checked before the search, so that its result is not lost")


def trace_verdict(report: CheckReport) -> str:
    net = report.network
    if report.kind == "deadlock":
        last = report.trace.states[-1]
        stuck = ", ".join(net.machines[m].full_name for m in net.not_at_end(last))
        return f"DEADLOCK: {report.reason}; not in a valid end state: {stuck}"
    if report.kind == "livelock":
        return f"LIVELOCK: {report.reason}; the cycle starts after step {report.cycle_start}"
    return f"VIOLATION: {report.reason}"


def trace_chart_text(report: CheckReport, protocol_name: str, n: int, topology: str,
                     suffix: str, file: str = "") -> str:
    """The counterexample of `report` in the --trace-out format named by `suffix`."""
    from fsmspec.output import mermaid as render_mermaid  # noqa: PLC0415
    from fsmspec.output import svg as render_svg  # noqa: PLC0415
    from fsmspec.output.tracetext import trace_json  # the network's tables

    title = f"{protocol_name} on {topology}, N={n}: counterexample, {len(report.trace)} steps"
    chart = sequence_chart(report.network, report.trace, title, trace_verdict(report))
    if suffix == ".svg":
        return render_svg.sequence(chart)
    if suffix == ".json":
        return json.dumps({"protocol": protocol_name, "file": file, "vehicles": n,
                           "topology": topology, "verdict": report.verdict,
                           "property": report.kind, "reason": report.reason,
                           "cycle_start": report.cycle_start,
                           "counterexample": trace_json(report.network, report.trace),
                           "sequence": chart_as_dict(chart)}, indent=2,
                          ensure_ascii=False) + "\n"
    text = render_mermaid.sequence(chart)
    if suffix == ".md":
        return f"# {title}\n\n{render_mermaid.fenced(text)}"
    return text


def write_trace_out(args: argparse.Namespace, protocol_name: str, n: int, topology: str,
                    report: CheckReport) -> None:
    path = getattr(args, "trace_out", None)
    if path is None:
        return
    if report.trace is None:
        print(f"no counterexample ({report.verdict}): {path} not written", file=sys.stderr)
        return
    from fsmspec.output.mermaid import TooLong  # noqa: PLC0415 (renderers load on demand)

    try:
        text = trace_chart_text(report, protocol_name, n, topology, Path(path).suffix.lower(),
                                args.file)
    except TooLong as exc:  # the check's verdict and exit code stand; the chart is refused
        print(f"--trace-out:1:1: error: {path} not written: {exc}; write a .svg or .json; "
              "the counterexample is above", file=sys.stderr)
        return
    try:
        write_file(path, text.encode("utf-8"))
    except (OSError, ValueError) as exc:
        print(f"--trace-out:1:1: error: cannot write {path}: {exc.strerror or exc}; the "
              "counterexample is above", file=sys.stderr)
        return
    print(f"wrote the counterexample chart to {path}", file=sys.stderr)
