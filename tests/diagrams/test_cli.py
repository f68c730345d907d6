"""`fsmspec diagram` and `fsmspec check --trace-out` through the command line."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import pytest

from fsmspec.output import mermaid as render_mermaid
from fsmspec.output.diagram import PRODUCT_READABLE

from .helpers import ACS, NAIVE, needs_dot, run_cli
from .mermaid_lint import lint_sequence, lint_state_diagram


def test_diagram_mermaid_to_stdout(capsys) -> None:
    code, out, _ = run_cli(capsys, "diagram", ACS)
    assert code == 0
    parsed = lint_state_diagram(out)
    assert set(parsed["states"].values()) == {"Idle", "Wait", "Poll", "Search", "Serve", "Comm"}
    assert any("timeout 10 s" in d for d in sum(parsed["descriptions"].values(), []))


def test_diagram_dot_and_template_selection(capsys, tmp_path) -> None:
    code, out, _ = run_cli(capsys, "diagram", ACS, "--template", "link", "--format", "dot")
    assert code == 0 and out.startswith('digraph "link" {')
    code, _, err = run_cli(capsys, "diagram", ACS, "--template", "lnk")
    assert code == 2 and "did you mean 'link'" in err
    out_file = tmp_path / "acs.gv"
    assert run_cli(capsys, "diagram", ACS, "-o", out_file)[0] == 0
    assert out_file.read_text().startswith("digraph")


def test_diagram_markdown_page(capsys, tmp_path) -> None:
    page = tmp_path / "d.md"
    assert run_cli(capsys, "diagram", NAIVE, "-o", page)[0] == 0
    text = page.read_text()
    assert text.count("```mermaid\nstateDiagram-v2\n") == 1


@needs_dot
def test_diagram_svg_and_png(capsys, tmp_path) -> None:
    svg, png = tmp_path / "a.svg", tmp_path / "a.png"
    assert run_cli(capsys, "diagram", NAIVE, "-o", svg)[0] == 0
    ET.fromstring(svg.read_bytes())
    assert run_cli(capsys, "diagram", NAIVE, "--format", "png", "-o", png)[0] == 0
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_svg_without_graphviz_says_how_to_install(capsys, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("FSMSPEC_DOT", str(tmp_path / "no-such-dot"))
    for fmt in ("svg", "png"):
        code, _, err = run_cli(capsys, "diagram", ACS, "-f", fmt, "-o", tmp_path / f"x.{fmt}")
        assert code == 2
        assert "Graphviz is not installed" in err and "apt-get install graphviz" in err
        assert "brew install graphviz" in err and "--format dot" in err
        assert not (tmp_path / f"x.{fmt}").exists()
    assert run_cli(capsys, "diagram", ACS, "-f", "dot")[0] == 0  # DOT still works


def test_product_diagram(capsys) -> None:
    code, out, _ = run_cli(capsys, "diagram", NAIVE, "--product", "--vehicles", "2", "--full")
    assert code == 0
    parsed = lint_state_diagram(out)
    assert len(parsed["states"]) == 22
    assert len(parsed["classes"]["fsm_deadlock"]) == 3
    assert sum(label.startswith("step ") for _, _, label in parsed["edges"]) == 3
    assert "verdict: deadlock, shortest counterexample of 3 steps highlighted" in out


def test_a_product_above_the_readable_size_is_summarised(capsys, tmp_path) -> None:
    """Regression: acs_naive's 22-state product drew 2008 x 2262 px, acs_v1's 111 states about
    26,000 px wide; above PRODUCT_READABLE states one box stands for each combination of
    control states, and the diagram says how to get every state."""
    code, out, _ = run_cli(capsys, "diagram", NAIVE, "--product", "--vehicles", "2")
    assert code == 0
    parsed = lint_state_diagram(out)
    assert len(parsed["states"]) == 13 < PRODUCT_READABLE < 22
    described = {sid: " / ".join(lines) for sid, lines in parsed["descriptions"].items()}
    counts = [int(re.search(r"(\d+) states?\b", d).group(1)) for d in described.values()]
    assert sum(counts) == 22
    assert len(set(described.values())) == 13  # each box a different combination
    assert parsed["classes"]["fsm_deadlock"]  # the deadlock states' boxes
    assert sum(label.startswith("step ") for _, _, label in parsed["edges"]) >= 1
    assert "--full' draws every state" in out
    page = tmp_path / "p.md"
    assert run_cli(capsys, "diagram", NAIVE, "--product", "-n", "2", "-o", page)[0] == 0
    assert "22 reachable states and 32 steps, drawn as 13 boxes" in page.read_text()
    code, _, err = run_cli(capsys, "diagram", NAIVE, "--full")
    assert code == 2 and "--full applies to the reachable product" in err


def test_a_mermaid_text_over_the_limit_is_refused(capsys, monkeypatch) -> None:
    """Forced past the state cap, acs's product was 74,302 characters of Mermaid, which Mermaid
    draws as an error box: it is refused, with the formats that can draw it."""
    monkeypatch.setattr(render_mermaid, "TEXT_LIMIT", 2_000)
    code, out, err = run_cli(capsys, "diagram", NAIVE, "--product", "-n", "2", "--full")
    assert code == 2 and out == ""
    assert "more than Mermaid's limit of 2,000" in err and "--format svg" in err


def test_product_too_large_is_refused_with_its_size(capsys) -> None:
    code, out, err = run_cli(capsys, "diagram", NAIVE, "--product", "-n", "2",
                             "--max-states", "10")
    assert code == 2 and out == ""
    assert "has 22 states" in err and "limited to 10 states" in err
    code, _, err = run_cli(capsys, "diagram", NAIVE, "--product", "-n", "3", "-t", "complete")
    assert code == 2 and "reachable product of 'acs_naive' on complete, N=3 has" in err


@pytest.mark.parametrize("argv", [["--vehicles", "2"], ["--product"],
                                  ["--product", "-n", "2", "--template", "link"],
                                  ["--format", "png"], ["--format", "pdf"]])
def test_diagram_usage_errors(capsys, argv) -> None:
    assert run_cli(capsys, "diagram", NAIVE, *argv)[0] == 2


def test_trace_out_markdown_keeps_the_check_exit_code(capsys, tmp_path) -> None:
    out = tmp_path / "trace.md"
    code, stdout, err = run_cli(capsys, "check", NAIVE, "-n", "2", "--trace-out", out)
    assert code == 1 and "DEADLOCK" in stdout and "wrote the counterexample chart" in err
    text = out.read_text()
    assert text.startswith("# acs_naive on ring, N=2: counterexample, 3 steps\n")
    body = text.split("```mermaid\n", 1)[1].split("```", 1)[0]
    parsed = lint_sequence(body)
    assert parsed["participants"] == ["v0", "v1"]
    assert [(a, b, t) for a, _, b, t in parsed["messages"]] == \
        [("v0", "v1", "req (acoustic)"), ("v1", "v0", "ack (acoustic)")]
    assert parsed["notes"][-1][0] == ("v0", "v1") and "DEADLOCK" in parsed["notes"][-1][1]


def test_trace_out_svg_and_json(capsys, tmp_path) -> None:
    svg, js = tmp_path / "t.svg", tmp_path / "t.json"
    assert run_cli(capsys, "check", NAIVE, "-n", "3", "--trace-out", svg)[0] == 1
    root = ET.fromstring(svg.read_bytes())
    assert root.tag.endswith("svg")
    assert run_cli(capsys, "check", NAIVE, "-n", "3", "-q", "--trace-out", js)[0] == 1
    data = json.loads(js.read_text())
    assert data["property"] == "deadlock" and data["vehicles"] == 3
    assert len(data["counterexample"]) == data["sequence"]["steps"] + 1
    assert data["sequence"]["lifelines"] == ["v0", "v1", "v2"]


def test_trace_out_when_the_property_holds(capsys, tmp_path) -> None:
    out = tmp_path / "t.md"
    code, _, err = run_cli(capsys, "check", ACS, "-n", "2", "--trace-out", out,
                             "-p", "deadlock,invariants")
    assert code == 0 and "no counterexample" in err and not out.exists()


def test_trace_out_usage_errors(capsys, tmp_path) -> None:
    code, _, err = run_cli(capsys, "check", NAIVE, "-n", "2", "--trace-out", tmp_path / "t.txt")
    assert code == 2 and ".md, .mmd, .svg or .json" in err
    code, _, err = run_cli(capsys, "check", NAIVE, "-n", "2..3", "--trace-out", tmp_path / "t.md")
    assert code == 2 and "one counterexample" in err


def test_product_diagram_under_discrete_time(capsys) -> None:
    # ranging deadlocks untimed and holds with clocks: the product shows which, with ticks
    ranging = ACS.with_name("ranging.yaml")
    code, out, _ = run_cli(capsys, "diagram", ranging, "--product", "-n", "2")
    assert code == 0 and "verdict: deadlock" in out
    code, out, _ = run_cli(capsys, "diagram", ranging, "--product", "-n", "2", "--time",
                           "discrete")
    assert code == 0
    parsed = lint_state_diagram(out)
    assert len(parsed["states"]) == 19  # as `fsmspec check --time discrete` counts them
    assert "discrete time, tick 1 s: reachable product" in out
    assert "verdict: holds" in out and "DEADLOCK" not in out
    assert any(label == "tick" for _, _, label in parsed["edges"])
    assert "link->1=Wait@" in out


def test_a_product_that_holds_says_what_its_verdict_covers(capsys) -> None:
    """hold.yaml livelocks untimed, and its product said "verdict: holds": the note names the
    safety search it reports, and the livelock check it is not."""
    from pathlib import Path

    hold = Path(__file__).parents[2] / "docs" / "examples" / "hold.yaml"
    code, out, _ = run_cli(capsys, "diagram", hold, "--product", "-n", "2")
    assert code == 0
    assert ("verdict: holds, no deadlock is reachable; livelocks not checked (fsmspec check "
            "-p livelock)") in out


@pytest.mark.parametrize("option", [["--time", "discrete"], ["--max-states", "10"]])
def test_product_options_without_product_are_refused(capsys, option) -> None:
    """They were silently ignored, as --vehicles and --topology are not."""
    code, out, err = run_cli(capsys, "diagram", ACS, *option)
    assert code == 2 and out == ""
    assert f"{option[0]}:1:1: error: {option[0]} applies to the reachable product" in err
    assert "add --product" in err


def test_an_output_name_whose_format_is_unknown_is_refused(capsys, tmp_path) -> None:
    """`-o out.pdf` wrote Mermaid text into out.pdf; `-o .png`, a name that is all suffix,
    wrote Mermaid too."""
    code, _, err = run_cli(capsys, "diagram", ACS, "-o", tmp_path / "out.pdf")
    assert code == 2 and "cannot tell the format of" in err and "or give --format" in err
    assert not (tmp_path / "out.pdf").exists()
    assert run_cli(capsys, "diagram", ACS, "-f", "mermaid", "-o", tmp_path / "out.txt")[0] == 0
    assert (tmp_path / "out.txt").read_text().startswith("stateDiagram-v2")
    assert run_cli(capsys, "diagram", ACS, "-f", "dot", "-o", tmp_path / ".gv")[0] == 0
    code, _, _ = run_cli(capsys, "diagram", ACS, "-o", tmp_path / ".gv")
    assert code == 0 and (tmp_path / ".gv").read_text().startswith("digraph")


def test_several_templates_on_stdout_are_one_block_each(capsys, tmp_path, monkeypatch) -> None:
    """Regression: zeno's two templates were printed as one diagram text joined by a comment,
    which Mermaid cannot parse when pasted as one block."""
    zeno = ACS.parents[2] / "docs" / "examples" / "zeno.yaml"
    code, out, _ = run_cli(capsys, "diagram", zeno)
    assert code == 0
    page = tmp_path / "z.md"
    assert run_cli(capsys, "diagram", zeno, "-o", page)[0] == 0
    assert out == page.read_text(encoding="utf-8")
    monkeypatch.chdir(tmp_path)  # `-o -` is stdout: it wrote files named '-.toggle', '-.waiter'
    assert run_cli(capsys, "diagram", zeno, "-o", "-")[:2] == (0, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["z.md"]
    blocks = re.findall(r"^```mermaid\n(.*?)^```$", out, re.S | re.M)
    assert len(blocks) == 2 and "%% ----" not in out
    names = [set(lint_state_diagram(b)["states"].values()) for b in blocks]
    assert names == [{"Up", "Down"}, {"Wait", "Done"}]
