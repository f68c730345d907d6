"""Mermaid text for the neutral diagrams: `stateDiagram-v2` graphs, `sequenceDiagram` charts.

Mermaid does not wrap a note: a note over one lifeline is as wide as Mermaid guesses its text,
one over several as wide as the lifelines it spans (at least 250 px for two, 200 px more for each
further one), and a longer line runs past the box and the image. Notes are therefore broken into
lines (`<br>`) of at most NOTE_CHARS characters, SPAN_CHARS over two lifelines and SPAN_MORE more
for each further one (about 7.5 px a character); tests/diagrams/test_browser.py measures the
rendered notes in a browser.

Ids are generated (s0, p3, v1), so no name from a protocol file ever lands in an id position.
Text is escaped with Mermaid entity codes (`#quot;`, `#59;`, …), which Mermaid decodes in every
diagram type: a label can hold quotes, colons, semicolons, `#`, `<` or `%` without ending the
statement, and unicode passes through unchanged.
"""

from __future__ import annotations

import textwrap

from fsmspec.output.diagram import Arrow, Graph, Note, SequenceChart

# Characters that end or change a Mermaid statement or label, and their entity codes.
_ENTITIES = (("#", "#35;"), ('"', "#quot;"), (";", "#59;"), (":", "#58;"), ("<", "#lt;"),
             ("&", "#amp;"), ("%", "#37;"), ("{", "#123;"), ("}", "#125;"), ("|", "#124;"),
             ("`", "#96;"))

#: Mermaid's default `maxTextSize`: a longer diagram is drawn as an error box, not the diagram.
TEXT_LIMIT = 50_000

#: Characters per line of a note over one lifeline, over two, and more per further lifeline.
NOTE_CHARS = 28
SPAN_CHARS = 30
SPAN_MORE = 26

_TABLE = {ord(ch): code for ch, code in _ENTITIES}
_TABLE_NO_COLON = {k: v for k, v in _TABLE.items() if k != ord(":")}

_NODE_CLASSES = {
    # role: (class name, style); later lines win where styles overlap
    "initial": ("fsm_initial", "font-weight:bold"),
    "end": ("fsm_end", "stroke-width:3px"),
    "progress": ("fsm_progress", "fill:#dff3df"),
    "timeout": ("fsm_timeout", "stroke-dasharray:5 3"),
    "deadlock": ("fsm_deadlock", "fill:#f8c4c4,stroke:#b00000,stroke-width:3px"),
    "violation": ("fsm_violation", "fill:#fbe3b5,stroke:#b06000"),
    "trace": ("fsm_trace", "stroke:#b00000,stroke-width:3px"),
}


def escape(text: str, colon: bool = True) -> str:
    """Text safe in a Mermaid label: entity codes for special characters, no line breaks.

    A state diagram's descriptions end at a colon, so `colon` escapes it too; a sequence
    diagram's message and note texts may hold colons after the first one.
    """
    table = _TABLE if colon else _TABLE_NO_COLON
    return " ".join(str(text).split()).translate(table)  # one pass: codes are not re-escaped


class TooLong(ValueError):
    """Mermaid text over TEXT_LIMIT characters: Mermaid would draw an error box instead."""

    def __init__(self, chars: int) -> None:
        self.chars = chars
        super().__init__(f"the Mermaid text has {chars:,} characters, more than Mermaid's "
                         f"limit of {TEXT_LIMIT:,}")


def _checked(text: str) -> str:
    if len(text) > TEXT_LIMIT:
        raise TooLong(len(text))
    return text


def note_text(text: str, span: int = 1) -> str:
    """A note's text, escaped and broken into lines (`<br>`) that fit a note over `span`
    lifelines; words are never cut, so the lines joined by spaces give the text back."""
    width = NOTE_CHARS if span <= 1 else SPAN_CHARS + SPAN_MORE * (span - 2)
    lines = textwrap.wrap(" ".join(str(text).split()), width, break_on_hyphens=False,
                          break_long_words=False) or [""]
    return "<br>".join(escape(line, colon=False) for line in lines)


def _comment(text: str) -> str:
    return "    %% " + " ".join(str(text).split())


def graph(g: Graph) -> str:
    """A state graph as `stateDiagram-v2` (raises TooLong over Mermaid's text limit)."""
    lines = ["stateDiagram-v2", _comment(g.title)]
    lines += [_comment(n) for n in g.notes]
    for n in g.nodes:
        lines.append(f'    state "{escape(n.label)}" as {n.id}')
        lines += [f"    {n.id} : {escape(note)}" for note in n.notes]
    lines += [f"    [*] --> {i}" for i in g.initial]
    for e in g.edges:
        label = f"step {e.step} · {e.label}" if e.step else e.label
        lines.append(f"    {e.src} --> {e.dst}" + (f" : {escape(label)}" if label else ""))
    for role, (cls, style) in _NODE_CLASSES.items():
        ids = [n.id for n in g.nodes if role in n.roles]
        if ids:
            lines.append(f"    classDef {cls} {style}")
            lines.append(f"    class {','.join(ids)} {cls}")
    return _checked("\n".join(lines) + "\n")


def sequence(chart: SequenceChart) -> str:
    """A sequence chart as `sequenceDiagram`: FIFO `-)`, rendezvous `->>`, lost when sent `-x`
    (raises TooLong over Mermaid's text limit)."""
    lines = ["sequenceDiagram", _comment(chart.title)]
    lines += [f"    participant {name} as vehicle {name[1:]}" for name in chart.lifelines]
    for e in chart.events:
        if isinstance(e, Arrow):
            arrow = {"rendezvous": "->>", "dropped": "-x"}.get(e.role, "-)")
            lines.append(f"    {chart.lifelines[e.src]}{arrow}{chart.lifelines[e.dst]}: "
                         f"{escape(e.label, colon=False)}")
        else:
            assert isinstance(e, Note)
            over = ",".join(chart.lifelines[v] for v in (min(e.over), max(e.over))) \
                if len(e.over) > 1 else chart.lifelines[e.over[0]]
            span = max(e.over) - min(e.over) + 1
            lines.append(f"    Note over {over}: {note_text(e.text, span)}")
    if chart.notes:
        span = f"{chart.lifelines[0]},{chart.lifelines[-1]}" if len(chart.lifelines) > 1 \
            else chart.lifelines[0]
        lines += [f"    Note over {span}: {note_text(n, len(chart.lifelines))}"
                  for n in chart.notes]
    return _checked("\n".join(lines) + "\n")


def fenced(text: str) -> str:
    """Mermaid text as a Markdown code block that GitHub and most viewers render."""
    return "```mermaid\n" + text + "```\n"
