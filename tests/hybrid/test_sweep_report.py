"""`hybrid report`: the summary's numbers are the table's, the figure is drawn."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from hybrid.cli import main
from hybrid.sweeps.report import eta_squared, fmt
from hybrid.sweeps.results import METRICS, cell, columns

SWEEP = """\
sweep: tiny
base: example
set: {duration: 20, output.converged_after: 5}
vary:
  protocol: [acs, scs]
  th: [0.005, 0.02]
  seed: [1, 2, 3]
  path.radius: [12]
"""


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict[str, str]], str, Path]:
    d = tmp_path_factory.mktemp("report")
    (d / "tiny.yaml").write_text(SWEEP, encoding="utf-8")
    assert main(["sweep", str(d / "tiny.yaml"), "--out", str(d / "runs"), "--no-progress"]) == 0
    table = d / "runs" / "results.csv"
    with open(table, "a", encoding="utf-8") as fh:  # a failed run, as a sweep records one
        fh.write("12,feedfacecafe,acs,0.005,9,12,failed,ValueError: boom,0.1,example,acs.yaml,"
                 "acs,3,0.005,0.55,9,20.0" + "," * 16 + "\n")
    (d / "intro.md").write_text("What this study is.\n", encoding="utf-8")
    assert main(["report", str(table), "--out", str(d / "doc" / "study.md"), "--figures",
                 str(d / "doc" / "img"), "--title", "Tiny study", "--intro",
                 str(d / "intro.md")]) == 0
    with open(table, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return rows, (d / "doc" / "study.md").read_text(encoding="utf-8"), d / "doc"


def test_medians_and_quartiles_are_those_of_the_table(report) -> None:
    rows, md, _ = report
    for proto in ("acs", "scs"):
        for th in ("0.005", "0.02"):
            grp = [r for r in rows if r["vary.protocol"] == proto and r["vary.th"] == th
                   and r["status"] == "ok"]
            assert len(grp) == 3
            err = np.array([float(r["along_path_error_m.rms"]) for r in grp])
            msgs = np.array([float(r["acoustic_messages"]) + float(r["optical_messages"])
                             for r in grp])
            q1, med, q3 = np.percentile(err, [25, 50, 75])
            line = next(ln for ln in md.splitlines() if ln.startswith(f"| {proto} | {th} |"))
            assert f"| 3 | {fmt(med)} [{fmt(q1)}, {fmt(q3)}] |" in line
            assert f"{fmt(float(np.median(msgs)))} [" in line


def test_summary_counts_failures_checks_claims_and_links_the_figure(report) -> None:
    rows, md, doc = report
    assert md.startswith("# Tiny study\n\nWhat this study is.\n")
    assert "13 runs (12 ok, 1 failed, 0 stopped by the monitor)" in md
    assert "varied: `protocol`, `th`, `seed`." in md  # path.radius has one value
    assert "| 12 | failed | ValueError: boom |" in md
    assert "![metrics against th](img/metrics_vs_th.png)" in md
    assert (doc / "img" / "metrics_vs_th.png").stat().st_size > 10_000
    ok = [r for r in rows if r["status"] == "ok"]
    share = eta_squared(ok, "vary.th", "along_path_error_m.rms")
    assert f"| `th` | {fmt(share)} |" in md
    assert "## The seed's conclusions, checked" in md
    assert "- ACS lower messages than SCS at " in md


def test_eta_squared_is_the_explained_share() -> None:
    rows = [{"k": k, "m": str(v)} for k, v in (("a", 1.0), ("a", 3.0), ("b", 5.0), ("b", 7.0))]
    # group means 2 and 6 around 4: between 4 * 4 = 16; total 9 + 1 + 1 + 9 = 20
    assert eta_squared(rows, "k", "m") == pytest.approx(0.8)
    unique = [{"k": str(v), "m": str(v)} for v in (1.0, 2.0, 4.0, 8.0)]
    assert np.isnan(eta_squared(unique, "k", "m"))  # one run per value: not a split
    # regression: equal group means gave 1.19e-30 (rounding), printed as such
    same = [{"k": k, "m": str(v)} for k, v in (("a", 0.1), ("a", 0.7), ("b", 0.7), ("b", 0.1))]
    assert eta_squared(same, "k", "m") == 0.0
    assert np.isnan(eta_squared([{"k": k, "m": "2.5"} for k in "aabb"], "k", "m"))  # flat


def test_report_of_something_else_is_a_located_error(tmp_path: Path, capsys) -> None:
    p = tmp_path / "x.csv"
    p.write_text("a,b\n1,2\n", encoding="utf-8")
    assert main(["report", str(p)]) == 2
    assert capsys.readouterr().err.startswith(f"{p}:1:1: error: not a sweep results table")
    assert main(["report", str(tmp_path / "missing.csv")]) == 2


def hand_table(tmp_path: Path, runs: int = 4) -> tuple[Path, list[str]]:
    """A small results table written as `hybrid sweep` writes one (no simulation)."""
    header = columns(("protocol", "seed"))
    lines = [",".join(header) + "\n"]
    for k in range(runs):
        proto = ("acs", "scs")[k % 2]
        row = {"run": k, "key": f"{k:012x}", "vary.protocol": proto, "vary.seed": k // 2 + 1,
               "status": "ok", "wall_time_s": 0.1, "scenario": "example",
               "protocol": f"{proto}.yaml", "strategy": proto, "n": 3, "th": 0.02,
               "th_m": 2.2, "seed": k // 2 + 1, "duration_s": 20.0}
        row.update({m: 1.0 + 0.5 * k for m in METRICS})
        lines.append(",".join(cell(row.get(c)) for c in header) + "\n")
    table = tmp_path / "results.csv"
    table.write_text("".join(lines), encoding="utf-8")
    return table, [ln.rstrip("\n") for ln in lines]


def test_a_hand_made_table_reports(tmp_path: Path, capsys) -> None:
    table, _ = hand_table(tmp_path)
    assert main(["report", str(table)]) == 0
    assert "4 runs (4 ok, 0 failed, 0 stopped by the monitor)" in \
        (tmp_path / "report.md").read_text(encoding="utf-8")


@pytest.mark.parametrize(("row", "edit", "message"), [
    (1, (",1.0,", ",abc,"), "expected a number, got 'abc' (at along_path_error_m.rms)"),
    (2, (",ok,", ",weird,"), "unknown status 'weird'; expected one of ok, failed, violation "
                             "(at status)"),
    (3, None, "expected 31 cells (the header's columns), got 3; a row cut short"),
    (4, ("", ",extra"), "expected 31 cells (the header's columns), got 32"),
])
def test_a_bad_row_is_a_located_error_exit_2(tmp_path: Path, capsys, row: int,
                                              edit: tuple[str, str] | None,
                                              message: str) -> None:
    """Regression: a non-numeric metric was a traceback, an unknown status counted nowhere
    (exit 0), a short row silently dropped."""
    table, lines = hand_table(tmp_path)
    if edit is None:  # cut to 3 cells: located where the missing ones should start
        lines[row] = ",".join(lines[row].split(",")[:3])
        column = len(lines[row]) + 1
    elif not edit[0]:  # a cell too many: located at it
        column = len(lines[row]) + 2
        lines[row] += edit[1]
    else:
        assert edit[0] in lines[row]
        lines[row] = lines[row].replace(*edit, 1)
        column = lines[row].index(edit[1]) + 2
    table.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert main(["report", str(table)]) == 2
    err = capsys.readouterr().err
    assert f"{table}:{row + 1}:{column}: error: {message}" in err, err
    assert err.endswith("\n1 error\n") and "Traceback" not in err
    assert not (tmp_path / "report.md").exists()


def test_a_table_broken_on_every_row_lists_the_first_rows(tmp_path: Path, capsys) -> None:
    table, lines = hand_table(tmp_path, runs=25)
    table.write_text("\n".join([lines[0]] + [ln.replace(",ok,", ",done,") for ln in lines[1:]])
                     + "\n", encoding="utf-8")
    assert main(["report", str(table)]) == 2
    err = capsys.readouterr().err
    assert err.count("unknown status 'done'") == 20 and f"{table}:21:" in err
    assert f"error: 5 more rows of {table} have errors (not shown)" in err
