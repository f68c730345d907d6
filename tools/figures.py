"""The Mermaid figures of the hand-written pages, regenerated from the commands that draw them.

A figure in README.md or docs/*.md is a ```mermaid block right under a marker naming the
`fsmspec` command that draws it:

    <!-- figure: fsmspec check examples/protocols/acs_naive.yaml -n 3 -p deadlock -->

`python -m tools.docgen` runs the command (`check` with `--trace-out FILE.mmd`, `diagram` with
`-o FILE.mmd`, from the repository root) and puts what it wrote in the block; `--check` and
tests/diagrams/test_docs.py fail when a block differs, so no copied figure goes stale.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import tempfile
from pathlib import Path

from fsmspec.cli.main import main as fsmspec_main

ROOT = Path(__file__).resolve().parent.parent
MARKER = re.compile(r"^<!-- figure: fsmspec (.+?) -->\n\n?```mermaid\n(.*?)^```$", re.S | re.M)
FENCE = re.compile(r"^```mermaid$", re.M)


def hand_pages() -> list[Path]:
    """README.md and docs/*.md: the pages written by hand (docs/protocols/ is generated)."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def draw(command: str) -> str:
    """The Mermaid text `fsmspec COMMAND` writes (exit 0 or 1: a counterexample is drawn)."""
    args = shlex.split(command)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "figure.mmd"
        extra = ["--trace-out", str(out)] if args[0] == "check" else ["-o", str(out)]
        with contextlib.chdir(ROOT), contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()) as err:
            code = fsmspec_main([*args, *extra])
        if code not in (0, 1) or not out.is_file():
            raise RuntimeError(f"fsmspec {command} (exit {code}) drew nothing: {err.getvalue()}")
        return out.read_text(encoding="utf-8")


def update(text: str) -> str:
    """A page with every marked figure redrawn."""
    return MARKER.sub(lambda m: f"<!-- figure: fsmspec {m.group(1)} -->\n```mermaid\n"
                                f"{draw(m.group(1))}```", text)


def unmarked(text: str) -> int:
    """How many ```mermaid blocks of a page have no marker (copied figures)."""
    return len(FENCE.findall(text)) - len(MARKER.findall(text))


def generate() -> dict[Path, str]:
    """Every hand-written page holding a marked figure, and its text with the figures redrawn."""
    pages = {}
    for page in hand_pages():
        text = page.read_text(encoding="utf-8")
        if MARKER.search(text):
            pages[page] = update(text)
    return pages
