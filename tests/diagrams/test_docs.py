"""docs/protocols/ is what `python -m tools.docgen` generates from examples/protocols/.

Every part of a page except its verdict rows is regenerated and compared byte for byte. The
verdict rows are a deterministic function of (protocol, N, topology, state limit) — breadth-first
search in the network's fixed successor order, stopped at MAX_STATES, no timings — so the
recorded rows are re-rendered, and every cheap row (at most CHEAP_STATES states) is recomputed
and compared. FSMSPEC_DOCS_FULL=1 recomputes every row (minutes; `python -m tools.docgen
--check` does the same from the command line).
"""

from __future__ import annotations

import os

import pytest

from tools import docgen, figures

from .helpers import EXAMPLES

CHEAP_STATES = 20_000
FULL = os.environ.get("FSMSPEC_DOCS_FULL") == "1"
REGEN = "regenerate with `python -m tools.docgen` and commit docs/protocols/"


def _recorded(path) -> tuple[str, list[docgen.Row]]:
    page = docgen.DOCS / f"{path.stem}.md"
    assert page.is_file(), f"no page for {path.name}: {REGEN}"
    text = page.read_text(encoding="utf-8")
    return text, docgen.parse_rows(text)


def test_one_page_per_example_and_an_index() -> None:
    pages = {p.name for p in docgen.DOCS.glob("*.md")}
    assert pages == {f"{p.stem}.md" for p in EXAMPLES} | {"README.md"}, REGEN
    index = (docgen.DOCS / "README.md").read_text(encoding="utf-8")
    assert index == docgen.render_index([(p, _recorded(p)[1]) for p in EXAMPLES],
                                        docgen.MAX_STATES), REGEN


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_page_is_generated(path) -> None:
    text, rows = _recorded(path)
    grid = [(n, t) for t in docgen.TOPOLOGIES for n in docgen.VEHICLES]
    assert [(r.n, r.topology) for r in rows] == grid, REGEN
    assert text == docgen.render_page(path, rows), REGEN
    for row in rows:
        if FULL or row.states <= CHEAP_STATES:
            assert docgen.check_row(str(path), row.n, row.topology) == row, REGEN


def test_rows_round_trip_through_the_table() -> None:
    rows = [docgen.Row(2, "ring", "deadlock", 16, 3, 3, "deadlock"),
            docgen.Row(5, "complete", "inconclusive", 750_004, 6, None, "—"),
            docgen.Row(3, "ring", "holds", 692_608, 34, None,
                       "untimed: holds, discrete: holds")]
    page = docgen._verdicts(rows, docgen.MAX_STATES)
    assert docgen.parse_rows(page) == rows
    header = next(line for line in page.splitlines() if line.startswith("| N |"))
    assert "inconclusive (max states 750,000)" in page and "time" not in header


def test_every_figure_of_the_docs_is_generated() -> None:
    """Regression: README.md showed as what `fsmspec diagram acs.yaml` draws a hand-copied
    figure of another protocol (acs_v2's five states; acs has six). A ```mermaid block sits in
    a page `python -m tools.docgen` writes (regenerated above) or under a marker naming the
    command that draws it (tools/figures.py), and is what that command draws now."""
    generated = set(docgen.DOCS.glob("*.md"))
    assert all(p.read_text(encoding="utf-8").startswith(docgen.HEADER) for p in generated)
    pages = [docgen.ROOT / "README.md", *sorted((docgen.ROOT / "docs").rglob("*.md"))]
    assert set(pages) - generated == set(figures.hand_pages())
    copied = [p.name for p in figures.hand_pages() if figures.unmarked(p.read_text("utf-8"))]
    assert not copied, f"copied diagrams in {copied}: mark them (tools/figures.py) or link"
    for page in figures.hand_pages():
        text = page.read_text(encoding="utf-8")
        assert figures.update(text) == text, f"{page.name}: {REGEN}"
    assert figures.MARKER.search((docgen.ROOT / "docs" / "replay.md").read_text("utf-8"))


def test_a_marked_figure_is_redrawn() -> None:
    stale = ("<!-- figure: fsmspec diagram docs/examples/zeno.yaml --template waiter -->\n"
             "```mermaid\nstateDiagram-v2\n    state \"Old\" as s0\n```\n")
    fresh = figures.update(stale)
    assert fresh != stale and '"Wait" as s0' in fresh and figures.update(fresh) == fresh
    assert figures.unmarked(fresh) == 0 and figures.unmarked("```mermaid\nx\n```\n") == 1
