"""Running sweeps: local pool against a real local Dask cluster, kill and rerun, failing runs."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.sweeps.results import TIMING
from hybrid.sweeps.runner import Progress, run_sweep
from hybrid.sweeps.spec import load_sweep
from textio.errors import SpecError

ROOT = Path(__file__).resolve().parents[2]

SMALL = """\
sweep: small
base: example
set: {duration: 20, output.converged_after: 5}
vary:
  protocol: [acs, scs]
  th: [0.005, 0.01]
  seed: [1, 2]
"""


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def without_timing(table: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in table]


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The small sweep run once on the local pool: (sweep file, results table)."""
    d = tmp_path_factory.mktemp("small")
    f = d / "small.yaml"
    f.write_text(SMALL, encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(d / "pool"), "--jobs", "2", "--no-progress"]) == 0
    return f, d / "pool" / "results.csv"


def test_pool_table_has_a_row_per_run_in_run_order(small: tuple[Path, Path]) -> None:
    f, table = small
    got = rows(table)
    sweep = load_sweep(f)
    assert [r["run"] for r in got] == [str(i) for i in range(8)]
    assert [r["key"] for r in got] == [r.key for r in sweep.runs]
    assert {r["status"] for r in got} == {"ok"}
    assert [(r["vary.protocol"], r["strategy"]) for r in got[:5:4]] == [("acs", "acs"),
                                                                        ("scs", "scs")]
    assert all(float(r["along_path_error_m.rms"]) > 0.0 for r in got)
    assert all(float(r["duration_s"]) == 20.0 for r in got)


def test_local_dask_cluster_gives_the_same_table(small: tuple[Path, Path],
                                                 tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    f, table = small
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert main(["sweep", str(f), "--out", str(tmp_path), "--scheduler",
                     cluster.scheduler_address, "--no-progress"]) == 0
    assert without_timing(rows(tmp_path / "results.csv")) == without_timing(rows(table))


def test_unreachable_scheduler_is_a_usage_error(small: tuple[Path, Path], tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    with pytest.raises(SpecError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_sweep(load_sweep(small[0]), tmp_path, scheduler="tcp://127.0.0.1:9", progress=False,
                  connect_timeout=1.0)
    assert rows(tmp_path / "results.csv") == []  # the table is there, empty


def test_killed_sweep_rerun_loses_nothing_and_repeats_nothing(tmp_path: Path) -> None:
    f = tmp_path / "long.yaml"
    f.write_text("sweep: long\nbase: example\nset: {duration: 30, th: 0.08}\n"
                 "vary: {seed: {from: 1, to: 40}}\n", encoding="utf-8")
    out = tmp_path / "out"
    table = out / "results.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "hybrid.cli", "sweep", str(f), "--out",
                             str(out), "--jobs", "2", "--no-progress"], cwd=ROOT, env=env,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and proc.poll() is None:
            if table.exists() and table.read_text(encoding="utf-8").count("\n") >= 4:
                break
            time.sleep(0.01)
        assert proc.poll() is None, "the sweep ended before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = {r["key"]: r for r in rows(table)}
    assert 3 <= len(before) < 40
    with open(table, "a", encoding="utf-8") as fh:  # a row cut short by the kill
        fh.write("39,0123456789ab,40,ok,,0.1,exam")
    assert main(["sweep", str(f), "--out", str(out), "--no-progress"]) == 0
    after = rows(table)
    keys = [r["key"] for r in after]
    assert len(keys) == 40 and len(set(keys)) == 40
    assert sorted(keys) == sorted(r.key for r in load_sweep(f).runs)
    again = {r["key"]: r for r in after}
    assert all(again[k] == r for k, r in before.items())  # rows kept, not redone
    assert main(["sweep", str(f), "--out", str(out), "--no-progress"]) == 0
    assert rows(table) == after


def test_a_run_that_raises_is_recorded_failed_and_the_others_complete(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    f = tmp_path / "radius.yaml"  # lanes 5 m off the centre line collapse on a 3 m arc
    f.write_text("sweep: radius\nbase: example\nset: {duration: 20}\n"
                 "vary: {path.radius: [12, 3, 20], seed: [1, 2]}\n", encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "6 runs" in captured.out
    assert "6/6 done (0 before), 2 failed, 0 remaining" in captured.err.splitlines()[-1]
    got = rows(tmp_path / "results.csv")
    status = {(r["vary.path.radius"], r["vary.seed"]): r["status"] for r in got}
    assert status == {(r, s): "failed" if r == "3" else "ok" for r in ("12", "3", "20")
                      for s in ("1", "2")}
    failed = [r for r in got if r["status"] == "failed"]
    assert all(r["error"] == "ValueError: offset 5.0 m collapses an arc of radius 3.0 m"
               for r in failed)
    assert all(r["along_path_error_m.rms"] == "" for r in failed)


def test_changed_sweep_does_not_mix_into_an_old_table(small: tuple[Path, Path], tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    f, table = small
    out = tmp_path / "copy"
    out.mkdir()
    (out / "results.csv").write_text(table.read_text(encoding="utf-8"), encoding="utf-8")
    g = tmp_path / "changed.yaml"
    g.write_text(SMALL.replace("seed: [1, 2]", "seed: [1, 3]"), encoding="utf-8")
    assert main(["sweep", str(g), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'results.csv'}:1:1: error: 4 rows of this table are runs that the sweep " \
        "no longer has" in err
    assert run_sweep(load_sweep(f), out, jobs=1, progress=False).ran == 0


def test_progress_line_counts_done_failed_remaining() -> None:
    out = io.StringIO()
    bar = Progress(total=5, skipped=2, stream=out)
    bar.update()
    for status in ("ok", "failed", "ok"):
        bar.update(status)
    first, *_, last = out.getvalue().splitlines()
    assert first.endswith("2/5 done (2 before), 0 failed, 3 remaining, ETA --:--")
    assert last.startswith("[" + "#" * 24 + "] 5/5 done (2 before), 1 failed, 0 remaining, ETA ")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_redraws_one_line_on_a_terminal() -> None:
    out = _Terminal()
    bar = Progress(total=2, skipped=0, stream=out)
    bar.update("ok")
    bar.update("violation")
    text = out.getvalue()
    assert text.count("\r") == 2 and text.endswith("0 remaining, ETA 0:00\x1b[K\n")
    assert "2/2 done (0 before), 1 failed" in text
