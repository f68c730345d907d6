"""`hybrid report` on the cases an adversarial tester found: an --out or figure that is the
input table, protocols of one file name, a table without data, inf cells, a bare file name,
a byte-order mark."""

from __future__ import annotations

from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.sweeps.report import labels
from hybrid.sweeps.results import METRICS, cell, columns
from tests.hybrid.test_sweep_report import hand_table

ERRORS = ("along_path_error_m", "formation_spread_m", "cross_track_error_m",
          "estimator_error_m", "self_estimator_error_m")


def table_of(tmp_path: Path, rows: list[dict], keys: tuple[str, ...] = ("protocol", "seed"),
             name: str = "results.csv") -> Path:
    """A results table of ``rows`` (defaults: as :func:`hand_table` writes them)."""
    header = columns(keys)
    lines = [",".join(header)]
    for k, extra in enumerate(rows):
        row = {"run": k, "key": f"{k:012x}", "vary.seed": k, "status": "ok",
               "wall_time_s": 0.1, "scenario": "example", "protocol": "acs.yaml",
               "strategy": "acs", "n": 3, "th": 0.02, "th_m": 2.2, "seed": k,
               "duration_s": 20.0, **{m: 1.0 + k for m in METRICS}}
        row.update(extra)
        lines.append(",".join(cell(row.get(c)) for c in header))
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


# ---- 1. an output that is the input -----------------------------------------------------

@pytest.mark.parametrize("how", ["same", "spelled", "link", "figure", "intro"])
def test_an_output_that_is_the_input_is_refused_and_the_input_kept(tmp_path: Path, capsys,
                                                                   how: str) -> None:
    """Regression: `hybrid report m2/results.csv --out m2/results.csv` replaced the sweep's
    table by the report (exit 0)."""
    table, _ = hand_table(tmp_path)
    args = ["report", str(table)]
    option = "--out"
    if how == "same":
        args += ["--out", str(table)]
    elif how == "spelled":
        args += ["--out", str(tmp_path / ".." / tmp_path.name / "results.csv")]
    elif how == "link":
        (tmp_path / "link.md").symlink_to(table)
        args += ["--out", str(tmp_path / "link.md")]
    elif how == "figure":  # the figure, img/metrics_vs_th.png, would replace the table
        (tmp_path / "img").mkdir()
        table = table.rename(tmp_path / "img" / "metrics_vs_th.png")
        args = ["report", str(table), "--out", str(tmp_path / "r.md")]
        option = "--out (the figures go to its img/)"
    else:
        (tmp_path / "intro.md").write_text("The study.\n", encoding="utf-8")
        args += ["--intro", str(tmp_path / "intro.md"), "--out", str(tmp_path / "intro.md")]
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "writing it would overwrite the input" in err and f"(at {option})" in err, err
    assert err.endswith("\n1 error\n") and "Traceback" not in err
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


# ---- 2. protocols of one file name ------------------------------------------------------

def test_protocols_of_one_file_name_are_reported_apart(tmp_path: Path) -> None:
    """Regression: a sweep varying `protocol: [v1/acs.yaml, v2/acs.yaml]` had one `acs` row
    mixing both (its eta² table said protocol explains 0.873 of the variance)."""
    rows = [{"vary.protocol": f"v{1 + k % 2}/acs.yaml", "acoustic_messages": 10 * (1 + k % 2),
             "optical_messages": k} for k in range(6)]
    table = table_of(tmp_path, rows)
    assert main(["report", str(table)]) == 0
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "| acs |" not in md
    v1 = next(ln for ln in md.splitlines() if ln.startswith("| v1/acs | 0.02 | 3 |"))
    v2 = next(ln for ln in md.splitlines() if ln.startswith("| v2/acs | 0.02 | 3 |"))
    assert "| 12 [11, 13] |" in v1 and "| 23 [22, 24] |" in v2  # 10 + 0, 2, 4; 20 + 1, 3, 5


def test_a_real_sweep_of_two_protocol_files_of_one_name(tmp_path: Path) -> None:
    """The table's `vary.protocol` holds the value as the sweep file wrote it."""
    for v in ("v1", "v2"):
        (tmp_path / v).mkdir()
        text = (Path(__file__).resolve().parents[2] / "hybrid" / "data" / "acs.yaml") \
            .read_text(encoding="utf-8")
        (tmp_path / v / "acs.yaml").write_text(
            text if v == "v1" else text.replace("Wait: {timeout: 10,", "Wait: {timeout: 5,"),
            encoding="utf-8")
    (tmp_path / "m2.yaml").write_text("base: example\nset: {duration: 2}\nvary:\n  protocol: "
                                      "[v1/acs.yaml, v2/acs.yaml]\n", encoding="utf-8")
    out = tmp_path / "m2"
    assert main(["sweep", str(tmp_path / "m2.yaml"), "--out", str(out), "--jobs", "1",
                 "--no-progress"]) == 0
    assert main(["report", str(out / "results.csv")]) == 0
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "\n| v1/acs | 0.02 | 1 |" in md and "\n| v2/acs | 0.02 | 1 |" in md


@pytest.mark.parametrize(("written", "strategies", "expected"), [
    (["acs", "scs"], ["acs", "scs"], ["acs", "scs"]),
    (["v1/acs.yaml", "v2/acs.yaml"], ["acs", "acs"], ["v1/acs", "v2/acs"]),
    (["a/x/acs.yaml", "b/x/acs.yaml", "scs"], ["acs"] * 3, ["a/x/acs", "b/x/acs", "scs/acs"]),
    (["acs", "my/acs.yaml"], ["acs", "acs"], ["acs", "my/acs"]),
    (["v1/acs.yaml", "v2/acs.yaml"], ["scs", "acs"], ["v1/acs (scs)", "v2/acs"]),
    (["./v1/acs.yaml", "v1/acs.yaml"], ["acs", "acs"], ["./v1/acs.yaml", "v1/acs.yaml"]),
])
def test_protocol_labels_tell_files_of_one_name_apart(written: list[str],
                                                       strategies: list[str],
                                                       expected: list[str]) -> None:
    rows = [{"vary.protocol": w, "protocol": Path(w).name, "strategy": s}
            for w, s in zip(written, strategies, strict=True)]
    assert labels(rows) == expected


# ---- 3. no data ------------------------------------------------------------------------

def test_claims_without_data_are_not_checked_rather_than_disagreeing(tmp_path: Path) -> None:
    """Regression: with every error cell empty (output.converged_after past the duration)
    the seed's conclusions said **disagrees**."""
    empty = {f"{s}.{k}": None for s in ERRORS for k in ("rms", "max")}
    rows = [{"vary.protocol": p, "protocol": f"{p}.yaml", "strategy": p, **empty}
            for p in ("acs", "scs") for _ in range(2)]
    assert main(["report", str(table_of(tmp_path, rows))]) == 0
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    claims = md.split("## The seed's conclusions, checked")[1]
    for what in ("formation error [m]", "estimator error [m]"):
        line = next(ln for ln in claims.splitlines() if f"ACS lower {what}" in ln)
        assert line.endswith("**not checked: no data**."), line
    assert "ACS median estimator error below th K_sn: **not checked: no data**" in claims
    assert claims.count("with no more median") == 2
    assert "**not checked: no data** (no SCS median at th 0.02)" in claims
    assert "ACS lower messages than SCS at 1 of 1 th values" in claims  # messages: data


def test_a_metric_some_runs_leave_undefined_says_over_how_many(tmp_path: Path) -> None:
    rows = [{"along_path_error_m.rms": None if k == 0 else 2.0 * k} for k in range(3)]
    assert main(["report", str(table_of(tmp_path, rows))]) == 0
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "| acs | 0.02 | 3 | 3 [2.5, 3.5] (2 of 3 runs) | 2 [1.5, 2.5] |" in md


# ---- 4. inf ----------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["inf", "-inf", "nan", "Infinity", "1e999"])
def test_a_non_finite_cell_is_a_located_error(tmp_path: Path, capsys, text: str) -> None:
    """Regression: an `inf` cell was accepted, and the run left out of the medians while
    `runs 2` was printed. A sweep never writes one (non-finite values are empty cells)."""
    table, lines = hand_table(tmp_path)
    lines[2] = lines[2].replace(",1.5,", f",{text},", 1)
    table.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert main(["report", str(table)]) == 2
    err = capsys.readouterr().err
    column = lines[2].index(f",{text},") + 2
    assert err.startswith(f"{table}:3:{column}: error: expected a finite number, got "
                          f"'{text}' (at along_path_error_m.rms); `hybrid sweep` writes an "
                          "undefined or non-finite value as an empty cell"), err
    assert not (tmp_path / "report.md").exists()


def test_a_sweep_writes_non_finite_metrics_as_empty_cells() -> None:
    assert [cell(v) for v in (float("inf"), float("-inf"), float("nan"), None)] == [""] * 4


# ---- 7. a bare file name, a byte-order mark --------------------------------------------

def test_a_table_named_without_its_folder_is_titled_by_the_folder(tmp_path: Path,
                                                                 monkeypatch) -> None:
    """Regression: `cd m2 && hybrid report results.csv` was titled `# Sweep report: `."""
    (tmp_path / "m2").mkdir()
    hand_table(tmp_path / "m2")
    monkeypatch.chdir(tmp_path / "m2")
    assert main(["report", "results.csv"]) == 0
    assert (tmp_path / "m2" / "report.md").read_text(encoding="utf-8").startswith(
        "# Sweep report: m2\n")


def test_a_table_with_a_byte_order_mark_reports(tmp_path: Path) -> None:
    """Regression: a UTF-8 byte-order mark made the first column `\\ufeffrun`: `no column
    run`."""
    table, _ = hand_table(tmp_path)
    table.write_bytes(b"\xef\xbb\xbf" + table.read_bytes())
    assert main(["report", str(table)]) == 0
    assert "4 runs (4 ok" in (tmp_path / "report.md").read_text(encoding="utf-8")
