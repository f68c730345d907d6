"""Ctrl-C: a long check stops with its partial statistics and exit 3 (README, "Exit codes")."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.interrupts import ctrl_c_while_importing

ROOT = Path(__file__).resolve().parents[2]
ACS = str(ROOT / "examples" / "protocols" / "acs_v2.yaml")
MAIN = "import sys; from fsmspec.cli.main import main; sys.exit(main(sys.argv[1:]))"


def interrupted(*args: str, until: Callable[[str], bool] = lambda line: True,
                file: str = ACS, env: dict[str, str] | None = None,
                watch: str = "progress") -> tuple[int, str, str]:
    """Run `fsmspec check FILE args --progress` and send it SIGINT once a report on stderr
    satisfies `until` (watch="progress": the progress lines, which the search prints from half
    a second in; watch="stdout": stdout's lines, unbuffered): no fixed delay, so a loaded
    machine only waits longer. Returns the exit code, stdout and stderr (progress removed)."""
    env = dict(os.environ if env is None else env, PYTHONUNBUFFERED="1")
    # SIGINT as a terminal delivers it: a pytest -n worker ignores SIGINT, and a child that
    # inherits that ignores Ctrl-C (Python then installs no handler), as it should under nohup
    p = subprocess.Popen([sys.executable, "-c", MAIN, "check", file, *args, "--progress"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                         env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        stream = p.stderr if watch == "progress" else p.stdout
        seen = _wait_for(stream, until, watch == "progress")
        assert seen is not None and p.poll() is None, \
            "the check ended before it could be interrupted"
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=300)
    finally:
        p.kill()  # never left running (a hung check ate a core for the rest of the run)
        p.wait()
    if watch == "stdout":
        out = seen + out
    return p.returncode, out, PROGRESS.sub("", err)


PROGRESS = re.compile(r"\r[^\r\n]*states, depth [^\r\n]*\n?")
DEADLINE = 600.0  # seconds: a check that never reports fails here, not in pytest's timeout


def _wait_for(stream, until: Callable[[str], bool], progress: bool) -> str | None:
    """Read `stream` a character at a time up to the first report that satisfies `until`: a
    progress line (complete when the next one starts, half a second later: each starts with
    a carriage return) or, not `progress`, a line of stdout. The text read, or None at the
    stream's end."""
    read: list[str] = []
    start = 0
    deadline = time.monotonic() + DEADLINE
    while time.monotonic() < deadline:
        ch = stream.read(1)
        if ch == "":
            return None
        if ch in "\r\n":
            report = "".join(read[start:])
            if (not progress or "states, depth" in report) and until(report):
                return "".join(read) + ch
            start = len(read) + 1
        read.append(ch)
    return None


def states(line: str) -> int:
    """The number of states a progress line reports ("N=4 ring: 12,345 states, ...")."""
    m = re.search(r": ([0-9,]+) states, depth", line)
    return int(m[1].replace(",", "")) if m else 0


def test_ctrl_c_while_numba_compiles_waits_for_it(tmp_path) -> None:
    """Regression: Ctrl-C while numba compiled a kernel (the first run after an install) was
    a traceback ("RuntimeError: no compiled object yet") and exit 1, or a check that ignored
    every later Ctrl-C; now it is kept until the kernel is compiled (verify.sigint), and, before
    any search, stops the check with exit 3. An empty NUMBA_CACHE_DIR makes numba compile; with
    NUMBA_DEBUG_CACHE numba says on stdout when it has saved a kernel: Ctrl-C is sent then,
    while it compiles the next ones (the first, then the third saved)."""
    for k in (1, 3):
        env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / f"cache{k}"), NUMBA_DEBUG_CACHE="1")

        def kth_saved(line: str, count: list[int] = [0], k: int = k) -> bool:  # noqa: B006
            count[0] += "data saved" in line
            return count[0] == k
        code, out, err = interrupted(
            "-n", "2..6", "-t", "ring,complete", "-q", "--json", "-p", "deadlock,invariants",
            env=env, watch="stdout", until=kth_saved)
        assert code == 3 and "Traceback" not in err, (k, code, err[-2000:])
        assert "stopped by Ctrl-C" in err, err


def test_ctrl_c_while_the_modules_load_is_one_line_and_exit_3() -> None:
    """Regression: Ctrl-C while `fsmspec check` imported its modules (numba, scipy) printed
    Python's traceback and exit -2. `python -X importtime` reports each import on stderr as it
    ends: Ctrl-C is sent when a numba module is reported, numba's import still under way."""
    code, out, said = ctrl_c_while_importing(["-c", MAIN, "check", ACS, "-n", "2"], "numba", ROOT)
    assert code == 3, (code, said)
    assert said == ["fsmspec check: stopped by Ctrl-C before a verdict"], said
    assert out == ""
    assert out == ""


@pytest.mark.parametrize("args, verdict", [
    (("-n", "4"), "no deadlock or invariant violation among the states explored"),
    (("-n", "4", "--time", "discrete", "-p", "livelock"), "the state graph is incomplete"),
])
def test_ctrl_c_stops_with_the_statistics_and_exit_3(args, verdict) -> None:
    code, out, err = interrupted(*args, until=lambda line: states(line) > 10_000)
    assert code == 3, (out, err)
    assert "Traceback" not in err, err
    line = next(x for x in out.splitlines() if x.startswith("verdict:"))
    assert line.startswith("verdict: INCONCLUSIVE — stopped by Ctrl-C"), out
    assert verdict in line, out
    stats = next(x for x in out.splitlines() if x.startswith("states: "))
    assert int(stats.split()[1].replace(",", "")) > 10_000, stats


def test_ctrl_c_stops_a_sweep_with_the_runs_done_and_names_the_rest() -> None:
    """Ctrl-C in a sweep stops it, not only the run in progress: the rows done so far are
    printed (the interrupted one inconclusive), the runs left are named, exit 3 (Ctrl-C is sent
    when the ring of 4, which alone takes over 10 s, reports progress, so some are left)."""
    code, out, err = interrupted("-n", "2..6", "-t", "ring,complete", "--json",
                                 "-p", "deadlock,invariants",
                                 until=lambda line: line.lstrip("\r\n").startswith("N=4 ring"))
    assert code == 3 and "Traceback" not in err, err
    result = json.loads(out)
    done = [(r["vehicles"], r["topology"]) for r in result["runs"]]
    assert result["runs"][-1]["limit"] == "interrupted"
    assert all(r["verdict"] == "holds" for r in result["runs"][:-1])
    left = [(r["vehicles"], r["topology"]) for r in result["not_checked"]]
    assert done + left == [(n, t) for t in ("ring", "complete") for n in range(2, 7)]
    assert "stopped by Ctrl-C: not checked: " in err and "N=6 complete" in err


def test_ctrl_c_keeps_the_violation_the_probe_found() -> None:
    """The naive ACS on the complete graph of 6: its deadlock is found by the depth-first probe
    in a fraction of a second; Ctrl-C during the breadth-first search that looks for a shortest
    one gives that deadlock (exit 1), not an inconclusive verdict. Ctrl-C is sent when the
    progress line says that the probe found it."""
    naive = str(ROOT / "examples" / "protocols" / "acs_naive.yaml")
    code, out, err = interrupted("-n", "6", "-t", "complete", "-p", "deadlock", file=naive,
                                 until=lambda line: "found depth-first" in line)
    assert code == 1, (out, err)
    assert "Traceback" not in err, err
    assert "verdict: DEADLOCK — no step is enabled; depth-first counterexample" in out
    assert "the breadth-first search, which stopped by Ctrl-C at depth" in out
