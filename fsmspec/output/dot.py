"""Graphviz DOT text for the neutral state graphs, and SVG/PNG through the `dot` program.

DOT needs nothing installed. SVG and PNG run Graphviz's `dot` (found on PATH, or named by the
FSMSPEC_DOT environment variable); when it is missing, `GraphvizMissing` says how to install it.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess

from fsmspec.output.diagram import Graph

INSTALL_HINT = (
    "svg and png need Graphviz's 'dot' program, which was not found on PATH. Install Graphviz: "
    "Debian/Ubuntu 'sudo apt-get install graphviz', Fedora 'sudo dnf install graphviz', "
    "macOS 'brew install graphviz', conda 'conda install -c conda-forge graphviz', "
    "Windows 'winget install graphviz' (https://graphviz.org/download/); or use --format dot "
    "or --format mermaid, which need nothing")

XLABEL_EDGES = 60

_NODE_STYLE = {
    # role: DOT attributes, applied in this order (later ones win)
    "progress": {"fillcolor": "#dff3df"},
    "timeout": {"style": "rounded,filled,dashed"},
    "end": {"peripheries": "2"},
    "initial": {"penwidth": "2"},
    "violation": {"fillcolor": "#fbe3b5", "color": "#b06000"},
    "trace": {"color": "#b00000", "penwidth": "2.5"},
    "deadlock": {"fillcolor": "#f8c4c4", "color": "#b00000", "penwidth": "3"},
}


class GraphvizMissing(RuntimeError):
    """Graphviz's `dot` is not installed (or FSMSPEC_DOT names nothing runnable)."""

    def __init__(self) -> None:
        super().__init__(INSTALL_HINT)


# control characters other than line breaks: no SVG may hold them (XML 1.0), so they are drawn
# as U+FFFD (a transition `name: "x\u0001y"` made dot write a file no XML parser reads)
CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")


def quote(text: str) -> str:
    """A DOT double-quoted string: backslashes and quotes escaped, line breaks as \\n."""
    text = CONTROL.sub("\ufffd", str(text)).replace("\\", "\\\\").replace('"', '\\"')
    return '"' + "\\n".join(text.replace("\r", "").split("\n")) + '"'


def _attrs(attrs: dict[str, str]) -> str:
    return ", ".join(f"{k}={quote(v)}" for k, v in attrs.items())


def drawn_edges(g: Graph) -> list[tuple[str, str, tuple[str, ...], bool]]:
    """The arrows DOT draws: (src, dst, label lines, on the trace), in the graph's order.

    A state's self-loops off the trace are one loop labelled one line per transition: dot draws
    several loops of a state as nested ellipses whose lines run through the inner labels.
    """
    out: list[tuple[str, str, tuple[str, ...], bool]] = []
    loops: dict[str, int] = {}  # state id -> index of its merged self-loop in `out`
    for e in g.edges:
        label = f"{e.step}. {e.label}" if e.step else e.label
        trace = "trace" in e.roles
        if e.src == e.dst and not trace:
            if e.src in loops:
                k = loops[e.src]
                out[k] = (*out[k][:2], (*out[k][2], label), False)
                continue
            loops[e.src] = len(out)
        out.append((e.src, e.dst, (label,), trace))
    return out


def graph(g: Graph) -> str:
    """A state graph as a DOT digraph."""
    top = {"label": "\n".join((g.title, *g.notes)), "labelloc": "t", "fontname": "Helvetica"}
    # Edge labels make dot's layout slow on big graphs (each becomes a ranked virtual node):
    # beyond XLABEL_EDGES edges they are placed after the layout instead (xlabel).
    edge_label = "label" if len(g.edges) <= XLABEL_EDGES else "xlabel"
    if edge_label == "xlabel":
        top["forcelabels"] = "true"
    lines = [f"digraph {quote(g.name)} {{",
             f"  graph [{_attrs(top)}];",
             '  node [shape="box", style="rounded,filled", fillcolor="white", '
             'fontname="Helvetica", fontsize="11"];',
             '  edge [fontname="Helvetica", fontsize="9"];']
    for k, i in enumerate(g.initial):
        lines.append(f'  "__start{k}" [shape="point", width="0.15", label=""];')
        lines.append(f'  "__start{k}" -> {quote(i)};')
    for n in g.nodes:
        attrs = {"label": "\n".join((n.label, *n.notes))}
        for role, style in _NODE_STYLE.items():
            if role in n.roles:
                attrs.update(style)
        lines.append(f"  {quote(n.id)} [{_attrs(attrs)}];")
    for src, dst, labels, trace in drawn_edges(g):
        attrs = {edge_label: "\n".join(labels)}
        if trace:
            attrs.update({"color": "#b00000", "fontcolor": "#b00000", "penwidth": "2.5"})
        lines.append(f"  {quote(src)} -> {quote(dst)} [{_attrs(attrs)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def dot_program() -> str | None:
    """The Graphviz `dot` to run, or None when it is not installed."""
    name = os.environ.get("FSMSPEC_DOT", "dot")
    return shutil.which(name)


def run_dot(dot_text: str, fmt: str, timeout: float = 60.0) -> bytes:
    """Lay out DOT text with Graphviz into `fmt` ("svg", "png", …)."""
    program = dot_program()
    if program is None:
        raise GraphvizMissing()
    proc = subprocess.run([program, f"-T{fmt}"], input=dot_text.encode("utf-8"),
                          capture_output=True, timeout=timeout, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"Graphviz dot failed ({proc.returncode}): "
                           f"{proc.stderr.decode('utf-8', 'replace').strip()}")
    return proc.stdout
