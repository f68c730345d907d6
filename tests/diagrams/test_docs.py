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

from tools import docgen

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
    figure of another protocol (acs_v2's five states; acs has six). A ```mermaid block may only
    sit in a page `python -m tools.docgen` writes, which the tests above regenerate."""
    generated = set(docgen.DOCS.glob("*.md"))
    pages = [docgen.ROOT / "README.md", *sorted((docgen.ROOT / "docs").rglob("*.md"))]
    copied = [p.relative_to(docgen.ROOT).as_posix() for p in pages if p not in generated
              and "```mermaid" in p.read_text(encoding="utf-8")]
    assert not copied, f"hand-copied diagrams in {copied}: link to docs/protocols/ instead"
    assert all(p.read_text(encoding="utf-8").startswith(docgen.HEADER) for p in generated)
