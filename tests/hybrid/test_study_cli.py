"""`python -m tools.study`: options and outputs checked before the first run; a failed write
is one error line and its exit code, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

import tools.study
from hybrid.run.writes import WriteError
from hybrid.sweeps.runner import SweepOutcome
from hybrid.sweeps.spec import Sweep
from tests.hybrid.test_sweep_report import hand_table
from tools.study import ROOT, TEXT, main


@pytest.fixture
def no_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any sweep fail the test: the error must come before the first run."""
    def refuse(*_a: object, **_k: object) -> None:
        raise AssertionError("ran a sweep before checking the options")
    monkeypatch.setattr(tools.study, "run_sweep", refuse)


def outputs(tmp_path: Path) -> list[str]:
    return ["--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "doc" / "study.md"),
            "--figures", str(tmp_path / "img")]


@pytest.mark.parametrize("jobs", ["0", "-1"])
def test_jobs_below_one_are_refused_as_by_hybrid_sweep(tmp_path: Path, capsys, no_runs,
                                                       jobs: str) -> None:
    """Regression: the study accepted --jobs 0 and --jobs -1, which `hybrid sweep` refuses."""
    assert main([*outputs(tmp_path), "--jobs", jobs]) == 2
    assert capsys.readouterr().err == (f"error: expected a positive number of jobs, got {jobs} "
                                       "(at --jobs)\n1 error\n")
    assert main([*outputs(tmp_path), "--jobs", "2", "--scheduler", "tcp://h:1"]) == 2
    assert "give either --jobs (local pool) or --scheduler (Dask)" in capsys.readouterr().err


@pytest.mark.parametrize(("where", "option"), [
    (["--out", "/proc/nope/o.md", "--figures", "/proc/nope/img"], "--out"),
    (["--figures", "{FILE}/img"], "--figures"),
    (["--runs", "{FILE}"], "--runs"),
    (["--out", "{TMP}"], "--out"),
])
def test_unwritable_outputs_are_refused_before_any_run(tmp_path: Path, capsys, no_runs,
                                                       where: list[str], option: str) -> None:
    """Regression: `--out /proc/nope/o.md --figures /proc/nope/img` ran the first sweep
    (~2 min), then died with a WriteError traceback, exit 1."""
    (tmp_path / "file").write_text("x\n", encoding="utf-8")
    names = {"FILE": tmp_path / "file", "TMP": tmp_path}
    assert main([*outputs(tmp_path), *(w.format(**names) for w in where)]) == 2
    err = capsys.readouterr().err
    assert f"(at {option})" in err and err.endswith("\n1 error\n"), err
    assert "Traceback" not in err


def test_the_study_never_writes_over_its_own_text(tmp_path: Path, capsys, no_runs) -> None:
    before = (ROOT / TEXT).read_bytes()
    assert main([*outputs(tmp_path), "--out", str(ROOT / TEXT)]) == 2
    assert "writing it would overwrite the input (at --out)" in capsys.readouterr().err
    assert (ROOT / TEXT).read_bytes() == before


def test_a_results_table_that_cannot_be_written_is_exit_3_in_one_line(
        tmp_path: Path, capsys, monkeypatch) -> None:
    table = tmp_path / "runs" / "scs-vs-acs" / "results.csv"

    def full(*_a: object, **_k: object) -> None:
        raise WriteError(table, "No space left on device")
    monkeypatch.setattr(tools.study, "run_sweep", full)
    assert main(outputs(tmp_path)) == 3
    err = capsys.readouterr().err
    assert err == (f"error: cannot write {table}: No space left on device; the finished runs "
                   f"are in {tmp_path / 'runs'}; rerun to continue\n")
    assert not (tmp_path / "doc" / "study.md").exists()


@pytest.mark.parametrize("fail", [None, "figure", "document"])
def test_the_document_from_tables_and_a_failed_figure_or_document(tmp_path: Path, capsys,
                                                                  monkeypatch,
                                                                  fail: str | None) -> None:
    """With the sweeps' tables at hand (no simulation): the document is written; a figure or
    the document that cannot be written is a usage error naming its option (exit 2, as
    `hybrid report`: the runs are kept, a rerun loses nothing)."""
    (tmp_path / "t").mkdir()
    table, _ = hand_table(tmp_path / "t")

    def done(sweep: Sweep, *_a: object, **_k: object) -> SweepOutcome:
        return SweepOutcome(table, len(sweep.runs), len(sweep.runs), 0, 0, 0)
    monkeypatch.setattr(tools.study, "run_sweep", done)
    if fail == "figure":
        def full(_g: object, path: Path) -> None:
            raise WriteError(path, "No space left on device")
        monkeypatch.setattr(tools.study, "plot", full)
    out = tmp_path / "doc" / "study.md"
    if fail == "document":
        def no_space(*_a: object, **_k: object) -> None:
            raise OSError(28, "No space left on device")
        monkeypatch.setattr(Path, "write_text", no_space)
    code = main(outputs(tmp_path))
    err = capsys.readouterr().err
    if fail is None:
        assert code == 0 and err == ""
        md = out.read_text(encoding="utf-8")
        assert md.startswith("# Study: SCS against ACS over th and seeds\n")
        assert md.count("4 runs (4 ok, 0 failed, 0 stopped by the monitor)") == 2
    else:
        option = "--figures" if fail == "figure" else "--out"
        assert code == 2 and f"No space left on device (at {option})\n1 error\n" in err, err
        assert "Traceback" not in err
