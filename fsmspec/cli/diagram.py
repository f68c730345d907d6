"""The `fsmspec diagram` subcommand and `fsmspec check --trace-out`, kept out of cli.py.

    fsmspec diagram FILE [--template NAME] [--format mermaid|dot|svg|png] [-o OUT]
    fsmspec diagram FILE --product --vehicles N [--topology T] [--max-states K] [...]
    fsmspec check FILE ... --trace-out trace.md|trace.mmd|trace.svg|trace.json
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from fsmspec.cli.args import usage_error
from fsmspec.lang.model import Protocol
from fsmspec.lang.parse import load_protocol_with_warnings
from fsmspec.output.diagram import (
    PRODUCT_LIMIT,
    PRODUCT_READABLE,
    Graph,
    ProductTooLarge,
    product_graph,
    template_graph,
)
from fsmspec.semantics.clocks import TIMES, time_label
from textio.errors import EXIT_HOLDS, did_you_mean
from textio.outfiles import check_output, write_file

if TYPE_CHECKING:  # the parser is built without the network and the checks (fsmspec --help)
    from fsmspec.checks.report import CheckReport

FORMATS = ("mermaid", "dot", "svg", "png")
_SUFFIX_FORMAT = {".mmd": "mermaid", ".mermaid": "mermaid", ".md": "mermaid", ".dot": "dot",
                  ".gv": "dot", ".svg": "svg", ".png": "png"}




# ---- fsmspec diagram ------------------------------------------------------------------------
def add_diagram_parser(sub, epilog: str) -> argparse.ArgumentParser:
    d = sub.add_parser(
        "diagram", help="draw each template, or the reachable product for small N",
        description="Draw one state diagram per template (states with their flags, transitions "
                    "labelled 'trigger [guard] / actions'), or with --product the reachable "
                    "global states for N vehicles, deadlocks and the counterexample highlighted. "
                    "mermaid and dot need nothing; svg and png run Graphviz's 'dot'.",
        epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("file")
    d.add_argument("--template", default=None, help="draw only this template")
    d.add_argument("--format", "-f", choices=FORMATS, default=None,
                   help="default: from the -o suffix (.mmd .md .dot .gv .svg .png), else mermaid")
    d.add_argument("-o", "--output", default=None,
                   help="write here (several templates: STEM.TEMPLATE.SUFFIX, or all in one .md)")
    d.add_argument("--product", action="store_true",
                   help="draw the reachable product of --vehicles N on --topology T")
    d.add_argument("--vehicles", "-n", type=int, default=None, help="N, with --product")
    d.add_argument("--topology", "-t", default="ring", help="with --product (default ring)")
    d.add_argument("--time", choices=TIMES, default="untimed",
                   help="with --product: untimed (default) or discrete (clocks as in "
                        "'fsmspec check --time discrete'; states show @ticks, steps 'tick')")
    d.add_argument("--max-states", type=int, default=PRODUCT_LIMIT,
                   help=f"refuse a product with more states (default {PRODUCT_LIMIT})")
    d.add_argument("--full", action="store_true",
                   help=f"with --product: draw every state; a product of more than "
                        f"{PRODUCT_READABLE} states is otherwise drawn as a summary, one box per "
                        "combination of control states")
    d.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="a parameter's value (as fsmspec check --set; one value each)")
    d.add_argument("--attr", action="append", default=None, metavar="V.NAME=VALUE",
                   help="a vehicle attribute, with --product (as fsmspec check --attr)")
    d.set_defaults(func=cmd_diagram)
    return d


def _format(args: argparse.Namespace) -> str:
    if args.format:
        return args.format
    if args.output and args.output != "-":
        name = Path(args.output).name.lower()
        suffix = Path(name).suffix or (name if name.startswith(".") else "")  # -o .png
        if suffix not in _SUFFIX_FORMAT:  # -o out.pdf wrote Mermaid text into out.pdf
            raise usage_error("--output", f"cannot tell the format of '{args.output}'",
                         "name a " + ", ".join(_SUFFIX_FORMAT) + " file, or give --format")
        return _SUFFIX_FORMAT[suffix]
    return "mermaid"


def cmd_diagram(args: argparse.Namespace) -> int:
    from fsmspec.output import dot as render_dot  # noqa: PLC0415 (renderers load on demand)
    from fsmspec.output import mermaid as render_mermaid  # noqa: PLC0415 (renderers load on demand)

    check_output(args.output, "--output", [args.file])  # first: the worst mistake
    fmt = _format(args)
    if fmt == "png" and not args.output:
        raise usage_error("--format", "png is binary: it needs -o FILE.png")
    if args.vehicles is not None and not args.product:
        raise usage_error("--vehicles", "--vehicles draws the reachable product",
                     "add --product (without it, one diagram per template is drawn)")
    if args.topology != "ring" and not args.product:
        raise usage_error("--topology", "--topology draws the reachable product",
                     "add --product (without it, one diagram per template is drawn)")
    for option, given in (("--time", args.time != "untimed"),
                          ("--max-states", args.max_states != PRODUCT_LIMIT),
                          ("--full", args.full)):
        if given and not args.product:  # they shape the product only: not silently ignored
            raise usage_error(option, f"{option} applies to the reachable product",
                         "add --product (without it, one diagram per template is drawn)")
    if args.max_states < 1:
        raise usage_error("--max-states", f"expected at least 1 state, got {args.max_states}")
    if fmt in ("svg", "png") and render_dot.dot_program() is None:
        raise usage_error("--format", f"Graphviz is not installed, so {fmt} cannot be drawn",
                     render_dot.INSTALL_HINT)
    from fsmspec.cli.params import one_value_each

    if args.attr and not args.product:
        raise usage_error("--attr", "--attr applies to the reachable product", "add --product")
    protocol, warnings = load_protocol_with_warnings(args.file, one_value_each(args.set))
    for w in warnings:
        print(w, file=sys.stderr)
    graphs = [_product(args, protocol)] if args.product else _templates(args, protocol)

    def mermaid(g: Graph) -> str:
        try:
            return render_mermaid.graph(g)
        except render_mermaid.TooLong as exc:
            raise usage_error("--format", f"{exc}: it would draw an error box",
                              "use --format svg or dot" + (", or leave out --full"
                                                           if args.product and args.full
                                                           else "")) from None

    def render(g: Graph) -> bytes:
        if fmt == "mermaid":
            return mermaid(g).encode("utf-8")
        dot = render_dot.graph(g)
        return dot.encode("utf-8") if fmt == "dot" else render_dot.run_dot(dot, fmt)

    out = Path(args.output) if args.output and args.output != "-" else None  # -o -: stdout
    # Several Mermaid diagrams on stdout are a Markdown page too: one block holds one diagram
    # (two in one block, joined by a comment, failed to parse where a user pasted them).
    if fmt == "mermaid" and (out.suffix.lower() == ".md" if out is not None
                             else len(graphs) > 1):
        page = [f"# {protocol.name}: diagrams\n"]
        for g in graphs:
            page += [f"\n## {g.title}\n", "\n" + render_mermaid.fenced(mermaid(g))]
            page += [f"\n{note}\n" for note in g.notes]
        text = "".join(page)
        if out is None:
            sys.stdout.write(text)
        else:
            _write(out, text.encode("utf-8"))
        return EXIT_HOLDS
    if len(graphs) > 1 and out is None and fmt in ("svg", "png"):
        raise usage_error("--output", f"{len(graphs)} templates give {len(graphs)} {fmt} files",
                     "name -o OUT.svg (written as OUT.TEMPLATE.svg) or pick one with --template")
    if out is None:
        sys.stdout.write("".join(render(g).decode("utf-8") for g in graphs))
        return EXIT_HOLDS
    for g in graphs:
        path = out if len(graphs) == 1 else out.with_name(f"{out.stem}.{g.name}{out.suffix}")
        _write(path, render(g))
    return EXIT_HOLDS


def _write(path: Path, data: bytes) -> None:
    try:
        write_file(path, data)
    except (OSError, ValueError) as exc:
        raise usage_error("--output", f"cannot write {path}: "
                     f"{getattr(exc, 'strerror', None) or exc}") from None
    if str(path) != "-":
        print(f"wrote {path}", file=sys.stderr)


def _templates(args: argparse.Namespace, protocol: Protocol) -> list[Graph]:
    templates = list(protocol.templates)
    if args.template is not None:
        names = [t.name for t in templates]
        if args.template not in names:
            raise usage_error("--template", f"no template '{args.template}' in {args.file}",
                         did_you_mean(args.template, names) or f"templates: {', '.join(names)}")
        templates = [protocol.template(args.template)]
    return [template_graph(t, protocol.name) for t in templates]


def _product(args: argparse.Namespace, protocol: Protocol) -> Graph:
    from fsmspec.checks.api import check_network  # the product needs the network and the check
    from fsmspec.semantics.network import compile_network
    from fsmspec.semantics.topology import build_topology, set_attributes

    if args.vehicles is None and not args.topology.endswith((".yaml", ".yml")):
        raise usage_error("--vehicles", "--product needs the number of vehicles",
                     "e.g. --product --vehicles 2 --topology ring")
    if args.template is not None:
        raise usage_error("--template", "--product draws every machine; --template does not apply")
    warnings: list = []
    graph = build_topology(args.topology, args.vehicles, warnings)
    set_attributes(graph, args.attr)
    for w in warnings:
        print(w, file=sys.stderr)
    net = compile_network(protocol, graph, args.time)
    semantics = "" if args.time == "untimed" else f", {time_label(protocol, args.time)}"
    where = f"'{protocol.name}' on {args.topology}, N={net.n}{semantics}"
    try:
        # Explore first: it refuses a large product before the checker would search it.
        product_graph(net, None, args.max_states)
    except ProductTooLarge as exc:
        raise usage_error("--max-states", f"the reachable product of {where} has "
                     f"{exc.states:,} states" if exc.exact else
                     f"the reachable product of {where} has more than {exc.states - 1:,} states",
                     f"a product diagram is limited to {exc.limit:,} states (--max-states); "
                     "draw a smaller N, or use 'fsmspec check' for this one") from None
    report = check_network(net)
    g = product_graph(net, report.trace, args.max_states,
                      title=f"{protocol.name} on {args.topology}, N={net.n}{semantics}: "
                            "reachable product", summary_above=None if args.full
                      else PRODUCT_READABLE)
    return dataclasses.replace(g, notes=g.notes + (_verdict_line(report),))


def _verdict_line(report: CheckReport) -> str:
    if report.verdict == "holds":  # the safety search's verdict: say what it does not cover
        p = report.network.protocol
        invariants = " or invariant violation" if p.invariants else ""
        progress = any(s.progress for t in p.templates for s in t.states)
        return (f"verdict: holds, no deadlock{invariants} is reachable"
                + ("; livelocks not checked (fsmspec check -p livelock)" if progress else ""))
    if report.verdict == "inconclusive":
        return f"verdict: inconclusive ({report.limit})"
    what = "deadlock" if report.kind == "deadlock" else "violation"
    shortest = "shortest " if report.shortest else ""
    return f"verdict: {what}, {shortest}counterexample of {len(report.trace)} steps highlighted"










