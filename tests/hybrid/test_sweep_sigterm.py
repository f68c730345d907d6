"""`hybrid sweep` stopped by SIGTERM, or its process killed by any signal: no worker process
survives it (a worker re-parented to init stayed for minutes, holding the results table and
the stdout pipe), and SIGTERM keeps the finished runs, as Ctrl-C does (exit 143). The tests
wait for conditions (rows in the table, processes gone), never for a fixed time."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DEADLINE = 120.0  # seconds: a condition that never comes fails here


def session(sid: int) -> list[int]:
    """The live (not zombie) processes of session `sid` (Linux /proc)."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                pids.append(int(d.name))
    return pids


def wait_for(condition, what: str) -> None:
    deadline = time.monotonic() + DEADLINE
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.01)


def rows(table: Path) -> list[dict[str, str]]:
    if not table.exists():
        return []
    with open(table, encoding="utf-8", newline="") as fh:
        return [r for r in csv.DictReader(fh) if r.get("wall_time_s")]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_no_worker_survives_the_sweep(tmp_path: Path, sig: signal.Signals) -> None:
    f = tmp_path / "long.yaml"
    f.write_text("sweep: long\nbase: example\nset: {duration: 5}\n"
                 "vary: {seed: {from: 1, to: 60}}\n", encoding="utf-8")
    out = tmp_path / "out"
    table = out / "results.csv"
    proc = subprocess.Popen([sys.executable, "-m", "hybrid.cli", "sweep", str(f), "--out",
                             str(out), "--jobs", "1", "--no-progress"], cwd=ROOT,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: len(rows(table)) >= 2 or proc.poll() is not None, "no rows came")
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        assert len(session(proc.pid)) >= 2  # the sweep and its worker
        proc.send_signal(sig)
        err = proc.communicate(timeout=DEADLINE)[1]
        wait_for(lambda: not session(proc.pid), "a worker survived the sweep")
    finally:
        for pid in session(proc.pid):
            os.kill(pid, signal.SIGKILL)
        proc.kill()
        proc.wait()
    if sig == signal.SIGTERM:
        assert proc.returncode == 143, err
        assert f"interrupted: finished runs are in {table}; rerun to continue" in err
        assert "Traceback" not in err
        assert len(rows(table)) >= 2  # the finished runs are kept


def test_sigterm_stops_a_simulation_as_ctrl_c_does(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "hybrid.cli", "simulate", "example",
                             "--no-plots", "--out", str(out)], cwd=ROOT,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: out.is_dir() or proc.poll() is not None, "no run folder came")
        assert proc.poll() is None, "the run ended before it could be stopped"
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=DEADLINE)[1]
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "interrupted" in err, err
