"""docs/language.md, docs/cli.md and docs/results.md are executable: every YAML example parses
(or fails as the page says) and every console session prints what the page shows
(doc_blocks.PAGES)."""

from __future__ import annotations

import pytest

from fsmspec import SpecError, build_topology, parse_protocol_text

from .doc_blocks import ROOT, all_blocks, commands, normalize, run_session

BLOCKS = all_blocks()
YAML = [b for b in BLOCKS if b.lang == "yaml"]
CONSOLE = [b for b in BLOCKS if b.lang == "console"]
KNOWN_MARKERS = {"invalid", "warning", "file", "topology"}


def test_the_page_has_examples_of_every_kind():
    assert len(YAML) >= 30
    assert len(CONSOLE) >= 5
    assert any("invalid" in b.markers for b in YAML)
    assert any("warning" in b.markers for b in YAML)
    assert {b.lang for b in BLOCKS} <= {"yaml", "console", "text", "json"}, \
        "unexpected fence language"


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.id)
def test_markers_are_known(block):
    assert set(block.markers) <= KNOWN_MARKERS, block.markers


@pytest.mark.parametrize("block", YAML, ids=lambda b: b.id)
def test_yaml_example(block):
    # Outside files, pad the text so that diagnostics name the page's own lines.
    name, text = block.page, "\n" * block.line + block.text
    if "file" in block.markers:
        path = ROOT / block.markers["file"]
        assert path.read_text(encoding="utf-8") == block.text, \
            f"the block differs from {block.markers['file']}"
        name, text = block.markers["file"], block.text
    if "topology" in block.markers:
        assert "file" in block.markers, "a topology example must be a file the page runs"
        build_topology(block.markers["file"], None)
        return
    if "invalid" in block.markers:
        with pytest.raises(SpecError) as info:
            parse_protocol_text(text, name)
        assert block.markers["invalid"] in str(info.value)
        return
    _, warnings = parse_protocol_text(text, name)
    if "warning" in block.markers:
        assert any(block.markers["warning"] in str(w) for w in warnings), warnings
    else:
        assert not warnings, f"unexpected warnings: {[str(w) for w in warnings]}"


@pytest.mark.parametrize("block", CONSOLE, ids=lambda b: b.id)
def test_console_session(block):
    cmds = commands(block)
    assert cmds, "a console block without commands"
    for cmd, output in zip(cmds, run_session(block), strict=True):
        assert normalize(output) == normalize(cmd.expected), f"$ {cmd.line}"


def test_every_file_under_docs_examples_is_shown_on_a_page():
    shown = {b.markers["file"] for b in BLOCKS if "file" in b.markers}
    files = {str(p.relative_to(ROOT)) for p in (ROOT / "docs" / "examples").glob("*.yaml")}
    assert files <= shown, f"not shown on any page: {sorted(files - shown)}"


def test_normalize_hides_only_timings():
    a = "states: 16  transitions: 19  depth: 3  time: 0.000 s  131,600 states/s  peak memory: 7 MiB"
    b = "states: 16  transitions: 19  depth: 3  time: 1.250 s  12 states/s  peak memory: 9 MiB"
    c = "states: 16  transitions: 19  depth: 3  time: 0.000 s  peak memory: 9 MiB"
    assert normalize(a) == normalize(b) == normalize(c)
    assert normalize(a) != normalize(a.replace("16", "17"))
    assert normalize("  2  ring       holds              9      2    0.00s") == \
        normalize("  2  ring       holds              9      2   13.25s")
