"""Every Mermaid diagram the docs and the examples produce, rendered by the real Mermaid.

The npm `mermaid` package (pinned in browser/package.json) renders in headless Chromium
(tests/diagrams/browser.py): the ```mermaid blocks of README.md and docs/, and what `fsmspec
diagram` (templates, N = 2 products; a full product, a counterexample's neighbourhood) and
`fsmspec check --trace-out` (N = 2 counterexamples) write for every example. A diagram fails on
a parse error, on text over Mermaid's limit, on drawing that sticks out of its image, and on a
note whose text is wider than its box. A few screenshots are kept in pytest's temporary folder
(their paths are printed).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from fsmspec.cli.main import main
from fsmspec.output.mermaid import TEXT_LIMIT, note_text
from tests.tools import REQUIRED, needs

from .browser import INSTALL, MERMAID_JS, Browser
from .helpers import ROOT

SAMPLES = ROOT / "docs" / "examples"
PROTOCOLS = sorted((ROOT / "examples" / "protocols").glob("*.yaml")) + sorted(
    p for p in SAMPLES.glob("*.yaml") if p.stem not in ("broken", "tee"))  # those two are invalid
FENCE = re.compile(r"^```mermaid\n(.*?)^```$", re.S | re.M)
TOLERANCE = 1.0  # px: rounding of the browser's text boxes
SCREENSHOTS = ("docs/protocols/acs.md#1", "docs/protocols/acs_naive.md#2", "trace acs_v1")

if not MERMAID_JS.is_file() and REQUIRED:
    raise RuntimeError(f"FSMSPEC_REQUIRE_TOOLS=1 but {MERMAID_JS} is missing: run {INSTALL}")
pytestmark = [needs("chromium", reason="Debian's chromium renders the Mermaid diagrams"),
              pytest.mark.skipif(not MERMAID_JS.is_file(),
                                 reason=f"the npm mermaid package is not installed ({INSTALL})")]


_LONG = "LIVELOCK: " + "a note of one long line that Mermaid does not wrap " * 4
_PROBE_SEQ = ("sequenceDiagram\n    participant v0 as vehicle 0\n"
              "    participant v1 as vehicle 1\n    Note over v0,v1: {}\n")
PROBES = [("probe parse error", "stateDiagram-v2\n    s0 -- > s1\n"),
          ("probe over the limit", "stateDiagram-v2\n" + "    s0 --> s1\n" * 5000),
          ("probe wide note", _PROBE_SEQ.format(_LONG)),
          ("probe wrapped note", _PROBE_SEQ.format(note_text(_LONG, 2)))]


def blocks(text: str) -> list[str]:
    return [m.group(1) for m in FENCE.finditer(text)]


def doc_diagrams() -> list[tuple[str, str]]:
    """The ```mermaid blocks of README.md and every page under docs/."""
    out = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        rel = page.relative_to(ROOT).as_posix()
        out += [(f"{rel}#{k}", b) for k, b in enumerate(blocks(page.read_text("utf-8")), 1)]
    return out


def cli_diagrams(folder: Path) -> list[tuple[str, str]]:
    """What the command line draws for every example: templates, N = 2 products, traces."""
    out = []
    for path in PROTOCOLS:
        page = folder / f"{path.stem}.md"
        assert main(["diagram", str(path), "-o", str(page)]) == 0
        out += [(f"template {path.stem}#{k}", b)
                for k, b in enumerate(blocks(page.read_text("utf-8")), 1)]
        product = folder / f"{path.stem}.product.mmd"
        if main(["diagram", str(path), "--product", "-n", "2", "-o", str(product)]) == 0:
            out.append((f"product {path.stem}", product.read_text("utf-8")))
        trace = folder / f"{path.stem}.trace.mmd"
        main(["check", str(path), "-n", "2", "--trace-out", str(trace)])
        if trace.is_file():
            out.append((f"trace {path.stem}", trace.read_text("utf-8")))
    naive = ROOT / "examples" / "protocols" / "acs_naive.yaml"
    for name, extra in (("product acs_naive --full", ["-n", "2", "--full"]),
                        ("product acs_naive N=3 (neighbourhood)",
                         ["-n", "3", "-t", "complete", "--max-states", "10000"])):
        product = folder / "extra.mmd"
        assert main(["diagram", str(naive), "--product", *extra, "-o", str(product)]) == 0
        out.append((name, product.read_text("utf-8")))
    return out


def unique(diagrams: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """Each drawing once: a docs page and the command line draw the same template or product,
    differing only in comments (their titles); rendering it twice only costs time."""
    seen: dict[str, str] = {}
    for name, text in diagrams:
        body = "\n".join(line for line in text.splitlines() if not line.strip().startswith("%%"))
        seen.setdefault(body, name)
    names = set(seen.values())
    return [(name, text) for name, text in diagrams if name in names]


def render(folder: Path) -> tuple[list[dict], dict[str, dict]]:
    """Every diagram and the probes rendered in one browser; screenshots of a few."""
    diagrams = unique(doc_diagrams() + cli_diagrams(folder))
    with Browser() as browser:
        results = browser.render(diagrams + PROBES)
        shots = folder / "screenshots"
        shots.mkdir()
        for r in results[:len(diagrams)]:
            if r["name"] in SCREENSHOTS and "clip" in r:
                path = shots / (re.sub(r"\W+", "_", r["name"]) + ".png")
                browser.screenshot(r["clip"], path)
                print(f"screenshot: {path}")
    return results[:len(diagrams)], {r["name"]: r for r in results[len(diagrams):]}


def problems(r: dict) -> list[str]:
    """What a reader would see wrong in one rendered diagram."""
    if r["error"]:
        return [f"{r['name']}: {r['error']}"]
    out = []
    if r["chars"] > TEXT_LIMIT:
        out.append(f"{r['name']}: {r['chars']:,} characters, over Mermaid's limit")
    if max(r["clipped"].values()) > TOLERANCE:
        out.append(f"{r['name']}: cut at the image edge by {r['clipped']} px")
    out += [f"{r['name']}: {n['text_width']:.0f} px of text in a {n['box']:.0f} px box: "
            f"{n['text'][:60]!r}" for n in r["notes"] if n["overflow"] > TOLERANCE]
    return out


def test_every_diagram_renders_as_a_reader_sees_it(tmp_path) -> None:
    """One test, so that one browser renders everything once (pytest-xdist would render a
    module fixture again in each worker that runs one of its tests)."""
    results, probes = render(tmp_path)
    # the checks see what they look for: diagrams known to be broken are reported
    assert "Parse error" in probes["probe parse error"]["error"]
    assert "Maximum text size" in probes["probe over the limit"]["error"]
    (note,) = probes["probe wide note"]["notes"]
    assert note["overflow"] > 100 and note["text_width"] > note["box"]
    assert max(probes["probe wide note"]["clipped"].values()) > TOLERANCE
    assert len(problems(probes["probe wide note"])) == 2
    assert problems(probes["probe wrapped note"]) == []
    # every kind of diagram is there, each once
    names = [r["name"] for r in results]
    assert len(names) == len(set(names)) > 45
    for kind in ("docs/protocols/", "docs/replay.md", "template ", "product ", "trace "):
        assert any(n.startswith(kind) for n in names), kind
    found = [p for r in results for p in problems(r)]
    assert not found, f"{len(found)} problems:\n" + "\n".join(found)
