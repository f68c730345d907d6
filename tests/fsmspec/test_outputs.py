"""What the command lines write, and what they refuse to write (textio.outfiles, stdout).

Regressions of an adversarial review: an output option that named the input protocol replaced
it; the export accepted models SPIN cannot represent; a name with a trailing newline passed as
an identifier; an SVG with a control character was no XML; `diagram ... | head` exited 0; a
protocol read from /dev/zero filled the memory.
"""

from __future__ import annotations

import subprocess
import sys
import xml.dom.minidom
from pathlib import Path

import pytest

from fsmspec.cli.main import main
from tests.diagrams.helpers import needs_dot
from tests.fsmspec.test_errors import EXAMPLES

HELLO = str(EXAMPLES.parent.parent / "docs" / "examples" / "hello.yaml")


def _protocol(tmp_path: Path, text: str, name: str = "p.yaml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_no_output_option_replaces_the_input(tmp_path, capsys) -> None:
    path = _protocol(tmp_path, Path(HELLO).read_text(encoding="utf-8"))
    before = Path(path).read_text(encoding="utf-8")
    topo = _protocol(tmp_path, "edges: [[0, 1]]\n", "topo.yaml")
    runs = [["diagram", path, "-o", path],
            ["check", path, "-n", "2", "-t", "ring", "-p", "deadlock", "--trace-out", path],
            ["export", path, "-n", "2", "--promela", path],
            ["export", path, "-t", topo, "--promela", topo]]
    for argv in runs:
        assert main(argv) == 2, argv
        assert "is the input file" in capsys.readouterr().err, argv
    assert Path(path).read_text(encoding="utf-8") == before
    assert Path(topo).read_text(encoding="utf-8") == "edges: [[0, 1]]\n"
    assert main(["diagram", path, "-o", str(tmp_path / "out.md") + "/"]) == 2
    assert "names a folder, not a file" in capsys.readouterr().err


def test_the_export_refuses_what_spin_cannot_hold(tmp_path, capsys) -> None:
    """A 32-bit int passed (SPIN's int wrapped round silently), and SPIN's 255 processes
    and channels (spin or pan refused the model the export had called good)."""
    big = _protocol(tmp_path, "protocol: big\nsignals: []\ntemplates:\n  v:\n    variables:\n"
                    "      x: {type: int, min: 2147483646, max: 2147483649}\n"
                    "    states:\n      A: {initial: true, end: true}\n")
    out = tmp_path / "m.pml"
    assert main(["export", big, "-n", "1", "--promela", str(out)]) == 2
    err = capsys.readouterr().err
    assert ":6:7: error: the range 2147483646..2147483649 passes SPIN's 32-bit int" in err, err
    assert not out.exists()
    assert main(["export", HELLO, "-n", "129", "-t", "line", "--promela", str(out)]) == 2
    err = capsys.readouterr().err
    assert "the model of N=129 has 256 processes; SPIN runs at most 255" in err
    assert "the model of N=129 has 256 channels" in err and not out.exists()
    assert main(["export", HELLO, "-n", "128", "-t", "line", "--promela", str(out)]) == 0


def test_process_names_that_collide_are_told_apart(tmp_path) -> None:
    """Template `a` for peer 1 and template `a_1` were both `v0_a_1` (spin -a: syntax
    error); only the colliding names change."""
    path = _protocol(tmp_path, "protocol: coll\nsignals: []\ntemplates:\n  a:\n    per: link\n"
                     "    states:\n      Idle: {initial: true, end: true}\n  a_1:\n"
                     "    states:\n      Idle: {initial: true, end: true}\n")
    out = tmp_path / "m.pml"
    assert main(["export", path, "-n", "2", "--promela", str(out)]) == 0
    names = [line.split()[2].split("(")[0] for line in out.read_text().splitlines()
             if line.startswith("active proctype v")]
    assert names == ["v0_a_1_m0", "v0_a_1_m1", "v1_a_0", "v1_a_1"]


def test_a_name_with_a_trailing_newline_is_no_identifier(tmp_path, capsys) -> None:
    path = _protocol(tmp_path, 'protocol: nl\nsignals: ["ping\\n"]\ntemplates:\n  v:\n'
                     '    states:\n      Idle: {initial: true, end: true}\n')
    assert main(["validate", path]) == 2
    assert ":2:11: error: expected a signal name" in capsys.readouterr().err


@needs_dot
def test_a_control_character_in_a_name_still_draws_valid_svg(tmp_path) -> None:
    path = _protocol(tmp_path, 'protocol: cc\nsignals: []\ntemplates:\n  v:\n    states:\n'
                     '      A: {initial: true, end: true}\n      B: {end: true}\n'
                     '    transitions:\n      - {from: A, to: B, name: "x\\u0001y"}\n')
    svg = tmp_path / "cc.svg"
    assert main(["diagram", path, "-o", str(svg)]) == 0
    xml.dom.minidom.parse(str(svg))  # raises on a character XML forbids


def test_a_large_output_into_a_closed_pipe_exits_141() -> None:
    """3.6 MB into `head -c 10`: the kernel took 64 KiB, Python's text layer dropped the rest
    without an error, and the command exited 0."""
    fsmspec = f"{sys.executable} -m fsmspec.cli.main"
    cmd = (f"{fsmspec} diagram {EXAMPLES / 'acs_naive.yaml'} --product "
           "-n 3 -t complete --max-states 10000 --full -f dot | head -c 10 > /dev/null; "
           "echo ${PIPESTATUS[0]}")
    run = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120)
    assert run.stdout.strip() == "141", run.stderr


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_an_endless_input_is_refused(capsys) -> None:
    """A device is refused before it is read (it read 64 MiB of /dev/zero first)."""
    assert main(["validate", "/dev/zero"]) == 2
    assert capsys.readouterr().err.startswith("/dev/zero:1:1: error: is not a regular file (a "
                                              "character device); expected a protocol file")


def test_a_protocol_and_a_topology_are_read_through_pipes(tmp_path) -> None:
    """`fsmspec check <(...) --topology <(...)`: pipes are read, once for a sweep over N
    (the second N read an empty topology), and an endless one (`yes`) is refused at the 64 MiB
    cap with exit 2, as a file over the cap is; a folder is named as one."""
    edges = tmp_path / "line.yaml"
    edges.write_text("edges: [[0, 1], [1, 2]]\n", encoding="utf-8")
    fsmspec = f"{sys.executable} -m fsmspec.cli.main"
    cmd = (f"{fsmspec} check <(cat {HELLO}) -n 3..4 --topology <(cat {edges}) -q; echo $?; "
           f"{fsmspec} check {HELLO} -n 3 --topology {tmp_path} 2>&1; echo $?; "
           f"{fsmspec} validate <(yes) 2>&1; echo $?")
    run = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120)
    lines = run.stdout.splitlines()
    rows = [line.split()[:4] for line in lines if line.startswith("  ") and "holds" in line]
    assert [r[0] for r in rows] == ["3", "3", "4", "4"] and lines[7] == "0", run.stdout
    assert lines[8:11] == [f"{tmp_path}:1:1: error: is a folder; expected a topology file",
                           "1 error", "2"], run.stdout
    assert "error: is larger than 64 MiB, the most an input file may have; expected a " \
        "protocol file" in run.stdout and lines[-1] == "2", run.stdout


def test_the_spin_command_line_quotes_the_model_path(tmp_path, capsys) -> None:
    out = tmp_path / "a b.pml"
    assert main(["export", HELLO, "-n", "2", "--promela", str(out)]) == 0
    assert f"verify with: spin -o2 -a '{out}' && gcc" in capsys.readouterr().out


def test_dash_is_standard_output(tmp_path, capsys, monkeypatch) -> None:
    """`--promela -` and `diagram -o -` wrote a file named '-'; the model is stdout and the
    export's summary line goes to stderr, so the output pipes straight into a tool."""
    monkeypatch.chdir(tmp_path)
    assert main(["export", HELLO, "-n", "2", "--promela", "-"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("/* Promela model of protocol 'hello'") and "verify with" not in out
    assert err.startswith("<stdout>: Promela model of 'hello'")
    assert main(["diagram", HELLO, "-o", "-"]) == 0
    assert capsys.readouterr().out.startswith("stateDiagram-v2")
    assert not (tmp_path / "-").exists()
