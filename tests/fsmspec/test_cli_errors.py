"""Command-line usage errors: topologies, team sizes, limits and output paths, each refused
with a located message and exit 2 (README, "Exit codes")."""

from __future__ import annotations

import errno
import io
import json
import os
import subprocess
import sys

import pytest

from fsmspec.cli.main import main
from tests.fsmspec.test_errors import BASE, EXAMPLES, at, edit, errors, run
from verify.bfs import Limits


@pytest.mark.parametrize("spec,n,expected", [
    ("rign", "3", ["--topology:1:1: error: unknown topology 'rign'; did you mean 'ring'?"]),
    ("0-1,1-x", "3", ["--topology:1:5: error: expected an edge 'I-J' with vehicle ids, "
                      "got '1-x'"]),
    ("0-1,1-1", "3", ["--topology:1:5: error: self-loop 1-1: a vehicle is not its own "
                      "neighbour"]),
    ("0-1,1-2,2-5", "3", ["--topology:1:9: error: edge 2-5 names a vehicle outside 0..2"]),
    ("0-3,2-2", "3", ["--topology:1:1: error: edge 0-3 names a vehicle outside 0..2",
                      "--topology:1:5: error: self-loop 2-2"]),
    ("0-1,x-1,2-2", "3", ["--topology:1:5: error: expected an edge 'I-J' with vehicle ids, "
                          "got 'x-1' (at edges[1])",
                          "--topology:1:9: error: self-loop 2-2: a vehicle is not its own "
                          "neighbour (at edges[2])"]),
    ("ring", "0", ["--vehicles:1:1: error: topology 'ring' needs --vehicles N with N >= 1"]),
])
def test_bad_topology(capsys, tmp_path, spec, n, expected):
    code, out, err, _ = run(capsys, tmp_path, BASE, "-n", n, "-t", spec, command="check")
    assert code == 2, err
    assert out == ""
    errs = errors(err)
    assert len(errs) == len(expected), err
    for e, want in zip(errs, expected, strict=True):
        assert e.startswith(want), (e, want)


def test_bad_topology_file(capsys, tmp_path):
    topo = tmp_path / "topo.yaml"
    text = "edges: [[0, 1], [1, 7], [2], [1, 1]]\n"
    topo.write_text(text)
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "3", "-t", str(topo), command="check")
    assert code == 2
    errs = errors(err)
    assert errs == [
        f"{topo}:{at(text, '[1, 7]')}: error: edge 1-7 names a vehicle outside 0..2 "
        "(at edges[1]); --vehicles is 3",
        f"{topo}:{at(text, '[2]')}: error: expected a pair of vehicle ids [I, J], got [2] "
        "(at edges[2])",
        f"{topo}:{at(text, '[1, 1]')}: error: self-loop 1-1: a vehicle is not its own "
        "neighbour (at edges[3])",
    ]


def test_a_graph_that_is_not_connected_is_a_warning(capsys, tmp_path):
    """Regression: the warning was collected and then dropped; check, export and diagram
    printed nothing for vehicles that can never hear each other."""
    want = ("warning: the graph of 4 vehicles is not connected: 2 components (vehicles 0, 1; "
            "vehicles 2, 3), whose vehicles never hear each other")
    code, out, err, path = run(capsys, tmp_path, BASE, "-t", "0-1,2-3", command="check")
    assert code == 0 and want in err.splitlines(), err
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "3", "-t", "0-1", command="check")
    assert "3 vehicles is not connected: 2 components (vehicles 0, 1; vehicle 2)" in err
    pml = tmp_path / "x.pml"
    assert main(["export", path, "-t", "0-1,2-3", "--promela", str(pml)]) == 0
    assert want in capsys.readouterr().err.splitlines()
    hello = str(EXAMPLES.parents[1] / "docs" / "examples" / "hello.yaml")
    assert main(["diagram", hello, "--product", "-n", "3", "-t", "0-1", "-o",
                 str(tmp_path / "p.mmd")]) == 0
    assert "3 vehicles is not connected" in capsys.readouterr().err
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "3", "-t", "ring", command="check")
    assert "not connected" not in err


def test_topology_file_without_edges(capsys, tmp_path):
    topo = tmp_path / "topo.yaml"
    topo.write_text("nodes: 3\n")
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "3", "-t", str(topo), command="check")
    assert code == 2
    assert errors(err) == [f"{topo}:1:1: error: expected a mapping with 'edges: [[I, J], ...]' "
                           "(at edges)"]


@pytest.mark.parametrize("n, message", [
    ("abc", "expected N, N1,N2 or LO..HI, got 'abc'"),
    ("2..x", "expected N, N1,N2 or LO..HI, got '2..x'"),
    ("3,", "expected N, N1,N2 or LO..HI, got '3,'"),
    ("5..2", "the range 5..2 is empty: LO (5) is greater than HI (2)"),
    # regression: the range was listed before anything was checked (memory without bound)
    ("2..99999999999", "the range 2..99999999999 holds 99,999,999,998 sizes; a sweep checks "
                       "at most 1,000"),
    ("0", "topology 'ring' needs --vehicles N with N >= 1, got 0"),
    # regression: the graph was built first (a MemoryError or OverflowError traceback)
    ("100000000", "a ring of 100,000,000 vehicles has 100,000,000 links: at most 1,000 "
                  "vehicles and 5,000 links can be compiled"),
    ("99999999999999999999", "a ring of 99,999,999,999,999,999,999 vehicles"),
])
def test_bad_vehicle_count(capsys, tmp_path, n, message):
    code, out, err, _ = run(capsys, tmp_path, BASE, "-n", n, command="check")
    assert code == 2
    assert out == ""
    errs = [line for line in err.splitlines() if "error:" in line]
    assert len(errs) == 1 and errs[0].startswith(f"--vehicles:1:1: error: {message}"), errs


def test_graphs_too_large_to_compile_are_refused_before_they_are_built(capsys, tmp_path):
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "20000", "-t", "complete",
                          command="check")
    assert code == 2 and "the complete graph of 20,000 vehicles has 199,990,000 links" in err
    code, _, err, _ = run(capsys, tmp_path, BASE, "-t", "0-99999999999", command="check")
    assert code == 2 and ("--topology:1:1: error: a graph of 100,000,000,000 vehicles and 1 "
                          "link: at most 1,000 vehicles") in err
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "2", "-t", "0-\u00b2".encode().decode(
        "unicode_escape"), command="check")  # a superscript two passed str.isdigit()
    assert code == 2 and "expected an edge 'I-J' with vehicle ids" in err, err


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["check"])
    assert info.value.code == 2
    with pytest.raises(SystemExit) as info:
        main(["frobnicate", "x.yaml"])
    assert info.value.code == 2
    capsys.readouterr()


@pytest.mark.parametrize("flag,value,message", [
    ("--max-states", "-1", "expected a finite number of at least 0, got '-1'"),
    ("--max-states", "many", "expected a whole number, got 'many'"),
    ("--max-states", "1e3", "expected a whole number, got '1e3'"),
    # regression: a numba typing error (exit 1) and an OverflowError traceback
    ("--max-states", "99999999999999999999999", "expected at most 4,611,686,018,427,387,904 "
                                               "(2^62), got '99999999999999999999999'"),
    ("--max-memory", "1e30", "expected a size of at most 4E (2^62 bytes), got '1e30'"),
    ("--time-limit", "-0.5", "expected a finite number of at least 0, got '-0.5'"),
    ("--time-limit", "nan", "expected a finite number of at least 0, got 'nan'"),  # no limit
    ("--time-limit", "inf", "expected a finite number of at least 0, got 'inf'"),
    ("--max-memory", "lots", "expected a size such as 512M or 8G, got 'lots'"),
    ("--max-memory", "0", "expected a size of at least one byte, got '0'"),
    ("--max-memory", "1e-9", "expected a size of at least one byte, got '1e-9'"),
    ("--max-memory", "-2", "expected a size such as 512M or 8G, got '-2'"),
    ("--max-memory", "1e400G", "expected a finite size, got '1e400G'"),
])
def test_limits_must_be_numbers_of_at_least_zero(capsys, flag, value, message):
    """Regression: --max-states -1 meant 'no limit' to the compiled checker (and 'stop at
    once' to the explicit one); now it is refused, as a negative Limits is."""
    with pytest.raises(SystemExit) as info:
        main(["check", str(EXAMPLES / "acs.yaml"), "-n", "2", flag, value])
    assert info.value.code == 2
    assert f"argument {flag}: {message}" in capsys.readouterr().err
    with pytest.raises(ValueError, match="max_states must be at least 0"):
        Limits(max_states=-1)
    with pytest.raises(ValueError, match="max_memory must be a positive number of bytes"):
        Limits(max_memory=0)


def test_export_to_a_path_it_cannot_write_is_a_located_error(capsys, tmp_path):
    """Regression: FileNotFoundError / IsADirectoryError tracebacks (exit 1)."""
    path = tmp_path / "p.yaml"
    path.write_text(BASE)
    for target in (tmp_path / "nodir" / "x.pml", tmp_path, ""):
        assert main(["export", str(path), "-n", "2", "--promela", str(target)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("--promela:1:1: error: cannot write") and "Traceback" not in err
    timed = EXAMPLES / "ranging.yaml"
    assert main(["export", str(timed), "-n", "2", "--promela", str(tmp_path / "r.pml")]) == 0
    assert "note: the Promela model is untimed" in capsys.readouterr().err


def test_trace_out_that_cannot_be_written_is_refused_before_the_search(capsys, tmp_path):
    """Regression: the target was tried only after the search (hours, for a large one)."""
    code, out, err, _ = run(capsys, tmp_path, BASE, "-n", "2", "--trace-out",
                            str(tmp_path / "nodir" / "t.md"), command="check")
    assert code == 2 and out == ""
    assert "cannot write" in err and "no folder" in err and "before the search" in err


def test_usage_that_would_be_ignored_is_refused_or_noted(capsys, tmp_path):
    """Regression (found in review): options and keys that were silently without effect."""
    text = edit("- {from: Wait, to: Wait, on: {receive: answer, via: radio}}",
                "- {from: [], to: Wait, on: {receive: answer, via: radio}}")
    code, _, err, _ = run(capsys, tmp_path, text)
    assert code == 2 and "an empty list of states" in err
    code, _, err, path = run(capsys, tmp_path, BASE, "-t", "star", command="diagram")
    assert code == 2 and "--topology draws the reachable product" in err
    code, _, err, _ = run(capsys, tmp_path, BASE, "--product", "-n", "2", "--max-states", "-1",
                          command="diagram")
    assert code == 2 and "expected at least 1 state, got -1" in err
    code, _, err, _ = run(capsys, tmp_path, BASE, "-n", "2", "--compositional", "--search",
                          "dfs", command="check")
    assert code == 2 and "searches each link network breadth-first" in err
    sym = str(EXAMPLES / "acs_symmetric.yaml")
    assert main(["check", sym, "-n", "3", "--symmetry", "-p", "livelock"]) == 1
    out, err = capsys.readouterr()
    # --symmetry checks livelock too: here the unreduced probe before the reduced search has it
    assert "not run with --symmetry" not in err and "which runs before the reduced one" in out


def test_coverage_says_when_it_cannot_report(capsys):
    assert main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "2", "--coverage"]) == 1
    assert "note: --coverage reports after a search that holds; this one is violated" \
        in capsys.readouterr().err


def test_a_sweep_names_what_each_run_never_reaches(capsys):
    relay = str(EXAMPLES.parents[1] / "docs" / "examples" / "relay.yaml")
    assert main(["check", relay, "-n", "3..4", "-t", "ring,star", "--coverage"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert "N=4 ring: warning: no reachable state has a 'link' machine in Relay: the verdict " \
           "says nothing of it (guards, timing, the topology or N may exclude it)" in err
    assert not any(line.startswith("N=4 star: warning: no reachable state") for line in err)
    assert any(line.startswith("N=4 star: ") and "Relay->Idle" in line for line in err), err


def test_an_export_that_fails_leaves_every_file_as_it_was(capsys, tmp_path, monkeypatch):
    """A write that fails (a full disk) leaves the earlier model whole and no part file; a
    device (here a link to /dev/full) is written in place and never removed (the export
    unlinked its path on any write error: as root it deleted /dev/full itself); the input
    protocol is never the output."""
    import textio.outfiles as outfiles

    path = tmp_path / "p.yaml"
    path.write_text(BASE)
    old = tmp_path / "old.pml"
    old.write_text("an earlier model\n")

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outfiles.os, "replace", full)
    assert main(["export", str(path), "-n", "2", "--promela", str(old)]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert old.read_text() == "an earlier model\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.pml", "p.yaml"]
    monkeypatch.undo()
    device = tmp_path / "full.pml"
    device.symlink_to("/dev/full")
    assert main(["export", str(path), "-n", "2", "--promela", str(device)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert device.is_symlink() and os.path.exists("/dev/full")
    assert main(["export", str(path), "-n", "2", "--promela", str(path)]) == 2
    assert "is the input file" in capsys.readouterr().err and path.read_text() == BASE
    assert main(["export", str(path), "-n", "2", "--promela", str(old)]) == 0
    assert old.read_text().startswith("/* Promela model")
    old.chmod(0o640)  # replaced, the file keeps its mode
    assert main(["export", str(path), "-n", "2", "--promela", str(old)]) == 0
    assert oct(old.stat().st_mode)[-3:] == "640"


HELLO = str(EXAMPLES.parent.parent / "docs" / "examples" / "hello.yaml")


@pytest.mark.parametrize("args", [
    ["check", HELLO, "-n", "1", "-p", "deadlock"],
    ["check", HELLO, "-n", "1", "--json"],
    ["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "1", "--symmetry"],
    ["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "1", "-p", "livelock"],
    ["check", HELLO, "-n", "1", "--compositional"],
    ["diagram", HELLO, "--product", "-n", "1"],
])
def test_a_network_without_machines_is_refused(capsys, args):
    """Per-link templates on one vehicle: no machine, nothing to check or draw. It was a
    traceback (a state of no slots), or for acs.yaml a verdict about nothing."""
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    if "--json" in args:  # the reader of stdout gets the errors too
        doc = json.loads(out)
        assert doc["verdict"] == "invalid" and len(doc["errors"]) == 1
        assert (doc["errors"][0]["line"], doc["errors"][0]["column"]) == (8, 3)
        assert doc["errors"][0]["hint"] == "use at least 2 vehicles"
    else:
        assert out == ""
    assert ":8:3: error: " in err or ":29:3: error: " in err  # the template's `per: link`
    assert ("the network has no machine: every template is per link, and the graph of 1 "
            "vehicle has no link (at templates.link.per); use at least 2 vehicles") in err


def test_a_sweep_without_machines_somewhere_is_refused_before_it_runs(capsys, tmp_path):
    edgeless = tmp_path / "edgeless.yaml"
    edgeless.write_text("edges: []\n")
    assert main(["check", HELLO, "-n", "2..3", "-t", f"ring,{edgeless}", "-p", "deadlock"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "the graph of 2 vehicles has no link" in err
    assert "use a topology with an edge" in err
    spin = tmp_path / "hello.pml"
    assert main(["export", HELLO, "--promela", str(spin), "-n", "1"]) == 2
    assert not spin.exists() and "the network has no machine" in capsys.readouterr().err


def test_a_sweep_with_an_invariant_too_large_at_some_n_is_refused_before_it_runs(
        capsys, monkeypatch):
    """acs_v2.yaml's modem-serves-one-link reads a vehicle's 10 link machines on the complete
    graph of 11, past what can be tabled: the sweep 10..11 is refused before N=10 runs (it
    ran N=10, then stopped at N=11 and lost its row), and the error names the run."""
    import fsmspec.cli.check as cli

    ran = []
    monkeypatch.setattr(cli, "run_checks", lambda *a, **k: ran.append(a) or 1 / 0)
    assert main(["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "10..11", "-t", "complete",
                 "-p", "deadlock,invariants", "--max-states", "1000"]) == 2
    out, err = capsys.readouterr()
    assert ran == [] and out == ""
    assert ":66:12: error: N=11 complete, on this topology: one instance reads 10 state " \
           "slots" in err, err
    assert "check without the invariants (-p deadlock,livelock)" in err


def test_a_sweep_runs_each_size_and_topology_once(capsys, tmp_path):
    """A topology file whose path has a '-' is one of the list (it was taken for an edge
    list), and a size or topology named twice is checked once."""
    two = tmp_path / "two-vehicles.yaml"
    two.write_text("edges: [[0, 1]]\n")
    assert main(["check", HELLO, "-n", "2,2", "-t", f"ring,ring,{two}", "-p", "deadlock",
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["runs"]
    assert [(r["vehicles"], r["topology"]) for r in rows] == [(2, "ring"), (2, str(two))]
    plain = tmp_path / "a.topo"  # files named otherwise than .yaml are runs of a list too
    plain.write_text("edges: [[0, 1]]\n")
    assert main(["check", HELLO, "-t", f"{plain},{two}", "-p", "deadlock", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["runs"]
    assert [r["topology"] for r in rows] == [str(plain), str(two)]


class _FailingStdout(io.StringIO):
    def __init__(self, exc: OSError) -> None:
        super().__init__()
        self.exc = exc

    def write(self, text: str) -> int:
        raise self.exc


@pytest.mark.parametrize("exc,code,said", [
    (OSError(errno.ENOSPC, "No space left on device"), 2,
     "error: cannot write <stdout>: No space left on device\n"),
    (BrokenPipeError(errno.EPIPE, "Broken pipe"), 141, ""),
])
def test_stdout_that_cannot_be_written(capsys, monkeypatch, exc, code, said):
    """`fsmspec diagram ... > /dev/full` was a traceback; a full disk is one line and exit 2
    (fsmspec's code for an output it cannot write), a closed pipe ends quietly (141)."""
    monkeypatch.setattr(sys, "stdout", _FailingStdout(exc))
    assert main(["diagram", HELLO]) == code
    assert capsys.readouterr().err == said


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_verdict_to_dev_full_keeps_its_exit_code_without_a_traceback():
    with open("/dev/full", "w", encoding="utf-8") as full:
        proc = subprocess.run([sys.executable, "-m", "fsmspec.cli.main", "check",
                               str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock"],
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=300,
                              check=False)
    assert (proc.returncode, proc.stderr) == \
        (1, "error: cannot write <stdout>: No space left on device\n")


@pytest.mark.parametrize("n,topology", [("1000", "star"), ("100", "complete"),
                                        ("200", "complete")])
def test_a_team_past_the_compiler_is_refused(capsys, monkeypatch, n, topology):
    """acs.yaml on a star of 2,000 vehicles was a MemoryError traceback (1.16 TiB of step
    buffers), on the complete graph of 200 the kernel's OOM kill. The graph's size is capped
    first; step buffers the system refuses (here every time, whatever the host's overcommit
    policy: their reservation raises) are a located error."""
    from fsmspec.semantics import kernel

    def refused(self):
        raise MemoryError(f"{self.bound} steps")

    monkeypatch.setattr(kernel.Flat, "buffers", refused)
    code = main(["check", str(EXAMPLES / "acs.yaml"), "-n", n, "-t", topology,
                 "-p", "deadlock", "--max-states", "10"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert err.startswith("--vehicles:1:1: error: ")
    assert ("is too large to compile: a state may have up to " in err) \
        if n != "200" else ("links can be compiled" in err), err


def test_an_invariant_too_large_to_table_stops_only_the_checks_that_read_it(capsys):
    """acs_v2.yaml on the complete graph of 12: `modem-serves-one-link` sums 11 machines of one
    vehicle (48,828,125 combinations). The deadlock check runs without it; asking for the
    invariants (the default) is a located error that says so; N = 45 (whose count overflowed
    numpy's product) gives the same error, not a 9 GiB allocation."""
    acs = str(EXAMPLES / "acs_v2.yaml")
    assert main(["check", acs, "-n", "12", "-t", "complete", "-p", "deadlock",
                 "--max-states", "1000"]) == 3
    assert "no deadlock among the states explored" in capsys.readouterr().out
    for n, combos in (("12", "48,828,125"), ("45", "about 10^30")):
        assert main(["check", acs, "-n", n, "-t", "complete", "--max-states", "10"]) == 2
        out, err = capsys.readouterr()
        assert out == "" and "acs_v2.yaml:66:12: error: on this topology: one instance " in err
        assert f"state slots ({combos} combinations, at most 4,194,304 can be tabled) (at " \
               "invariants.modem-serves-one-link); check without the invariants " \
               "(-p deadlock,livelock)" in err, err


def test_a_bad_edge_list_gives_its_error_without_a_connectivity_warning(capsys, tmp_path):
    """`-t a-b` warned that the graph of 3 vehicles was not connected (the edges it could not
    read were left out) before it said why; a topology file's misspelt key was ignored."""
    assert main(["check", HELLO, "-n", "3", "-t", "a-b"]) == 2
    err = capsys.readouterr().err
    assert "not connected" not in err and "expected an edge 'I-J'" in err
    topo = tmp_path / "t.yaml"
    topo.write_text("edges: [[0, 1], [1, 2]]\nedgse: []\n")
    assert main(["check", HELLO, "-t", str(topo)]) == 2
    assert "t.yaml:2:1: error: unknown key 'edgse' (at edgse); did you mean 'edges'?" in \
        capsys.readouterr().err


def test_json_says_what_the_text_says(capsys):
    """--json lacked the machines a deadlock leaves outside a valid end state and the hints
    of an inconclusive check, which the text prints."""
    main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock"])
    text = capsys.readouterr().out
    main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock", "--json"])
    doc = json.loads(capsys.readouterr().out)["runs"][0]
    assert f"not in a valid end state: {', '.join(doc['not_at_end'])}" in text
    assert len(doc["not_at_end"]) == 6
    assert main(["check", str(EXAMPLES / "acs.yaml"), "-n", "3", "--max-states", "100",
                 "-p", "deadlock", "--json"]) == 3
    doc = json.loads(capsys.readouterr().out)["runs"][0]
    assert doc["to_go_further"][0].startswith("--search dfs reaches a deep deadlock")
    # compositional: no limit was hit, and --search dfs cannot go with it
    main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "--compositional", "-p",
          "deadlock", "--json"])
    assert "to_go_further" not in json.loads(capsys.readouterr().out)["runs"][0]
