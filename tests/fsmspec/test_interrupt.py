"""Ctrl-C: a long check stops with its partial statistics and exit 3 (README, "Exit codes")."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ACS = str(ROOT / "examples" / "protocols" / "acs_v2.yaml")
MAIN = "import sys; from fsmspec.cli.main import main; sys.exit(main(sys.argv[1:]))"


def interrupted(*args: str, after: float = 3.0, file: str = ACS,
                env: dict[str, str] | None = None) -> tuple[int, str, str]:
    """Run `fsmspec check FILE args` and send it SIGINT after `after` seconds. The same check
    on two vehicles runs first, so that `after` is spent searching, not compiling kernels (a
    fresh checkout compiles them; under pytest -n a test here may be the first to need them)."""
    if env is None:
        warm = [a if args[k - 1:k] != ("-n",) else "2" for k, a in enumerate(args)]
        subprocess.run([sys.executable, "-c", MAIN, "check", file, *warm], cwd=ROOT,
                       capture_output=True, timeout=600)
    # SIGINT as a terminal delivers it: a pytest -n worker ignores SIGINT, and a child that
    # inherits that ignores Ctrl-C (Python then installs no handler), as it should under nohup
    p = subprocess.Popen([sys.executable, "-c", MAIN, "check", file, *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                         env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        time.sleep(after)
        assert p.poll() is None, "the check ended before it could be interrupted"
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()  # never left running (a hung check ate a core for the rest of the run)
        p.wait()
    return p.returncode, out, err


def test_ctrl_c_while_numba_compiles_waits_for_it(tmp_path) -> None:
    """Regression: Ctrl-C while numba compiled a kernel (the first run after an install) was
    a traceback ("RuntimeError: no compiled object yet") and exit 1, or a check that ignored
    every later Ctrl-C; now it is kept until the kernel is compiled (fsmspec.sigint), or, before
    any search, stops the check with exit 3. An empty NUMBA_CACHE_DIR makes numba compile."""
    import os
    for after in (2.5, 4.0):  # after the imports (a Ctrl-C there is Python's own traceback)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / f"cache{after}"))
        code, out, err = interrupted("-n", "2..6", "-t", "ring,complete", "-q", "--json",
                                     "-p", "deadlock,invariants", after=after, env=env)
        assert code == 3 and "Traceback" not in err, (after, code, err[-2000:])
        assert "stopped by Ctrl-C" in err, err


@pytest.mark.parametrize("args, verdict", [
    (("-n", "4", "-q"), "no deadlock or invariant violation among the states explored"),
    (("-n", "4", "--time", "discrete", "-p", "livelock", "-q"), "the state graph is incomplete"),
])
def test_ctrl_c_stops_with_the_statistics_and_exit_3(args, verdict) -> None:
    code, out, err = interrupted(*args)
    assert code == 3, (out, err)
    assert "Traceback" not in err, err
    line = next(x for x in out.splitlines() if x.startswith("verdict:"))
    assert line.startswith("verdict: INCONCLUSIVE — stopped by Ctrl-C"), out
    assert verdict in line, out
    stats = next(x for x in out.splitlines() if x.startswith("states: "))
    assert int(stats.split()[1].replace(",", "")) > 10_000, stats


def test_ctrl_c_stops_a_sweep_with_the_runs_done_and_names_the_rest() -> None:
    """Ctrl-C in a sweep stops it, not only the run in progress: the rows done so far are
    printed (the interrupted one inconclusive), the runs left are named, exit 3 (the ring of 4
    alone takes over 10 s, so some are left)."""
    code, out, err = interrupted("-n", "2..6", "-t", "ring,complete", "-q", "--json",
                                 "-p", "deadlock,invariants", after=4.0)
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
    one gives that deadlock (exit 1), not an inconclusive verdict."""
    naive = str(ROOT / "examples" / "protocols" / "acs_naive.yaml")
    code, out, err = interrupted("-n", "6", "-t", "complete", "-p", "deadlock", "-q",
                                 file=naive)
    assert code == 1, (out, err)
    assert "Traceback" not in err, err
    assert "verdict: DEADLOCK — no step is enabled; depth-first counterexample" in out
    assert "the breadth-first search, which stopped by Ctrl-C at depth" in out
