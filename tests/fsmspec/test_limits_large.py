"""Limits on large teams: `--time-limit`, `--max-states` and `--max-memory` hold in every phase
(compiling, the probe, the compiled and the pure-Python searches, the livelock graph), and the
time limit counts from the start of the command. The teams are large enough that each phase
alone takes longer than the limit given (a state of 1,000 vehicles on a line takes a large
fraction of a second to expand; one of 120, ~1 ms), so a phase that ignored the limit would
have to finish first: minutes, where these tests take seconds. No assertion on a time."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fsmspec.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
NAIVE = str(ROOT / "examples/protocols/acs_naive.yaml")
MAIN = "import sys; from fsmspec.cli.main import main; sys.exit(main(sys.argv[1:]))"


def check_json(capsys, *args: str) -> tuple[int, list[dict]]:
    code = main(["check", NAIVE, "-t", "line", "-q", "--json", *args])
    return code, json.loads(capsys.readouterr().out)["runs"]


@pytest.mark.parametrize("args", [
    ("-n", "1000", "-p", "deadlock"),  # states of tuples: the pure-Python search
    ("-n", "1000", "-p", "livelock"),  # the pure-Python livelock graph
    ("-n", "120", "-p", "deadlock"),  # bytes: the compiled probe, then breadth-first
    ("-n", "120", "-p", "livelock"),  # compiled livelock search
])
def test_the_time_limit_counts_from_the_start_of_the_command(capsys, args) -> None:
    """A limit already spent by reading and compiling stops each search at once, before it
    expands the initial state: the compiled network alone takes longer than 0.001 s."""
    code, runs = check_json(capsys, *args, "--time-limit", "0.001")
    assert code == 3
    assert [(r["verdict"], r["limit"]) for r in runs] == [("inconclusive", "time limit 0.001 s")]
    assert runs[0]["statistics"]["states"] == 1


@pytest.mark.parametrize("args", [
    ("-n", "1000", "-p", "deadlock"),
    ("-n", "1000", "-p", "livelock"),
    ("-n", "1000", "-p", "livelock", "--max-states", "1000"),  # the stored states' steps
    ("-n", "120", "-p", "deadlock"),
])
def test_the_time_limit_stops_a_large_search(capsys, args) -> None:
    """Regression: N=200 with --time-limit 5 stopped after 26 s (1,024 states between two
    looks at the clock), N=1000 --max-states 1000 went on for minutes listing the steps of the
    states stored. Here the search starts, and stops at the limit with states explored."""
    code, runs = check_json(capsys, *args, "--time-limit", "3")
    assert code == 3
    assert [(r["verdict"], r["limit"]) for r in runs] == [("inconclusive", "time limit 3 s")]


def test_the_memory_limit_stops_the_pure_python_search() -> None:
    """Regression: N=500 with --max-memory 1G reached 4,972 MiB: the memory was looked at every
    1,024 states, each 20 KB with a thousand successors. A process of its own: its peak."""
    p = subprocess.run([sys.executable, "-c", MAIN, "check", NAIVE, "-t", "line", "-q",
                        "--json", "-n", "500", "-p", "deadlock", "--max-memory", "400"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    runs = json.loads(p.stdout)["runs"]
    assert p.returncode == 3, p.stderr
    assert [(r["verdict"], r["limit"]) for r in runs] == [("inconclusive", "memory limit 400 MiB")]
    assert runs[0]["statistics"]["peak_rss_bytes"] < 450 << 20


def test_a_sweep_past_its_time_limit_names_the_runs_not_checked(capsys) -> None:
    code = main(["check", NAIVE, "-t", "line", "-q", "--json", "-n", "100..103",
                 "-p", "deadlock", "--time-limit", "0.001"])
    std = capsys.readouterr()
    result = json.loads(std.out)
    assert code == 3
    assert [r["limit"] for r in result["runs"]] == ["time limit 0.001 s"]
    assert [r["vehicles"] for r in result["not_checked"]] == [101, 102, 103]
    assert ("stopped at the time limit: not checked: N=101 line, N=102 line, N=103 line"
            in std.err)
