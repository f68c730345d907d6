"""A sequence chart as a standalone SVG, drawn directly (no Graphviz, no browser).

Layout: one column per lifeline; each event takes one row, top to bottom, in chart order. FIFO
messages are dashed arrows with an open head, rendezvous messages solid with a filled head, a
message lost because its lossy queue was full a red dashed arrow ending in a cross;
notes are boxes over their lifelines (losses red, the verdict spanning all lifelines).
"""

from __future__ import annotations

from xml.sax.saxutils import escape

from fsmspec.output.diagram import Arrow, Note, SequenceChart
from fsmspec.output.dot import CONTROL
from fsmspec.output.tracetext import wrap_words

COL = 230          # distance between lifelines
MARGIN = 30
HEAD_H = 30
LINE_H = 15        # one text line
CHAR_W = 6.6       # rough width of one character at font-size 12 (monospace-ish estimate)
FONT = "font-family=\"Helvetica, Arial, sans-serif\" font-size=\"12\""

_NOTE_FILL = {"move": ("#fff8d6", "#a08a2a"), "loss": ("#fde0e0", "#b00000"),
              "final": ("#eeeeee", "#777777"), "verdict": ("#f8c4c4", "#b00000")}


def _xml(text: str) -> str:
    """Text for an SVG element: escaped, and without the control characters XML forbids."""
    return escape(CONTROL.sub("\ufffd", text))


def _wrap(text: str, width_px: float) -> list[str]:
    return wrap_words(text, max(8, int(width_px / CHAR_W)))


def _text(x: float, y: float, lines: list[str], anchor: str = "middle", extra: str = "") -> str:
    spans = "".join(f'<tspan x="{x:.1f}" dy="{0 if k == 0 else LINE_H}">{_xml(t)}</tspan>'
                    for k, t in enumerate(lines))
    return f'<text x="{x:.1f}" y="{y:.1f}" text-anchor="{anchor}" {FONT}{extra}>{spans}</text>'


def sequence(chart: SequenceChart) -> str:
    """The chart as SVG text (UTF-8, well-formed XML)."""
    n = len(chart.lifelines)
    xs = [MARGIN + COL / 2 + k * COL for k in range(n)]
    width = MARGIN * 2 + COL * n
    body: list[str] = []
    y = MARGIN + LINE_H  # title baseline
    body.append(_text(width / 2, y, [chart.title], extra=' font-weight="bold"'))
    y += LINE_H
    top = y
    for x, name in zip(xs, chart.lifelines, strict=True):
        body.append(f'<rect x="{x - 50:.1f}" y="{top:.1f}" width="100" height="{HEAD_H}" rx="4" '
                    f'fill="#e8eefc" stroke="#3a5bbf"/>')
        body.append(_text(x, top + HEAD_H / 2 + 4, [f"vehicle {name[1:]}"]))
    y = top + HEAD_H + 20
    rows: list[str] = []
    for e in chart.events:
        if isinstance(e, Arrow):
            x1, x2 = xs[e.src], xs[e.dst]
            lines = _wrap(e.label, max(abs(x2 - x1) - 20, COL - 40))
            y += LINE_H * len(lines)
            rows.append(_text((x1 + x2) / 2, y - LINE_H * len(lines) + 4, lines))
            dash = ' stroke-dasharray="6 4"' if e.role != "rendezvous" else ""
            marker = {"fifo": "open", "dropped": "cross"}.get(e.role, "filled")
            color = "#b00000" if e.role == "dropped" else "#222"
            rows.append(f'<line x1="{x1:.1f}" y1="{y + 6:.1f}" x2="{x2:.1f}" y2="{y + 6:.1f}" '
                        f'stroke="{color}" stroke-width="1.4"{dash} '
                        f'marker-end="url(#{marker})"/>')
            y += 22
        else:
            assert isinstance(e, Note)
            lo, hi = xs[min(e.over)], xs[max(e.over)]
            w = (hi - lo) + COL - 20
            lines = _wrap(e.text, w - 12)
            h = LINE_H * len(lines) + 10
            fill, stroke = _NOTE_FILL.get(e.role, _NOTE_FILL["move"])
            rows.append(f'<rect x="{(lo + hi) / 2 - w / 2:.1f}" y="{y:.1f}" width="{w:.1f}" '
                        f'height="{h:.1f}" rx="3" fill="{fill}" stroke="{stroke}"/>')
            rows.append(_text((lo + hi) / 2, y + LINE_H, lines))
            y += h + 10
    for note in chart.notes:
        rows.append(_text(MARGIN, y + LINE_H, [note], anchor="start"))
        y += LINE_H + 6
    height = y + MARGIN
    lifelines = [f'<line x1="{x:.1f}" y1="{top + HEAD_H:.1f}" x2="{x:.1f}" '
                 f'y2="{height - MARGIN:.1f}" stroke="#8899cc" stroke-width="1" '
                 f'stroke-dasharray="2 3"/>' for x in xs]
    defs = ('<defs>'
            '<marker id="filled" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" '
            'markerHeight="8" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#222"/></marker>'
            '<marker id="open" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" '
            'markerHeight="8" orient="auto"><path d="M0,0 L10,5 L0,10" fill="none" '
            'stroke="#222" stroke-width="1.5"/></marker>'
            '<marker id="cross" viewBox="0 0 10 10" refX="5" refY="5" markerWidth="9" '
            'markerHeight="9" orient="auto"><path d="M0,0 L10,10 M0,10 L10,0" '
            'stroke="#b00000" stroke-width="2"/></marker></defs>')
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
            f'viewBox="0 0 {width:.0f} {height:.0f}">\n'
            f"<title>{_xml(chart.title)}</title>\n{defs}\n"
            f'<rect width="100%" height="100%" fill="white"/>\n'
            + "\n".join(body + lifelines + rows) + "\n</svg>\n")
