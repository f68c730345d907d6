"""Sweep and report inputs from an adversarial round: a random sweep validates every listed
value whatever it draws; a duplicated run key in a results table is a located warning and
counted once; an empty --out is a usage error."""

from __future__ import annotations

from pathlib import Path

import pytest

from hybrid.cli import main


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_random_sweep_validates_every_listed_value(tmp_path: Path, capsys, seed: int) -> None:
    """Regression: `timeouts.Wait: [5, true]` with one sample ran when the draw took 5."""
    f = tmp_path / "r.yaml"
    f.write_text("base: example\nset: {duration: 3}\nmode: random\nsamples: 1\n"
                 f"sample_seed: {seed}\nvary:\n  timeouts.Wait: [5, true]\n", encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:7:22: error: expected a number, got bool True (at timeouts.Wait)" in err
    assert not (tmp_path / "o").exists()


def test_a_duplicated_row_is_a_located_warning_and_counted_once(tmp_path: Path,
                                                                capsys) -> None:
    """Regression: a copied row of an 8-run table made "9 runs" and moved a median."""
    from tests.hybrid.test_sweep_report import hand_table
    table, lines = hand_table(tmp_path)
    assert main(["report", str(table), "--out", str(tmp_path / "a.md")]) == 0
    once = (tmp_path / "a.md").read_text(encoding="utf-8")
    capsys.readouterr()
    table.write_text("\n".join([*lines, lines[2]]) + "\n", encoding="utf-8")
    assert main(["report", str(table), "--out", str(tmp_path / "b.md")]) == 0
    err = capsys.readouterr().err
    assert (f"{table}:6:3: warning: run '000000000001' is also on line 3: a row written twice "
            "(at key); the first is counted, this one is not") in err
    twice = (tmp_path / "b.md").read_text(encoding="utf-8")
    assert "4 runs (4 ok" in twice
    assert twice.replace("b.md", "a.md") == once


def test_a_resumed_sweep_warns_of_a_duplicated_row(tmp_path: Path, capsys) -> None:
    f = tmp_path / "two.yaml"
    f.write_text("base: example\nset: {duration: 2}\nvary: {seed: [1, 2]}\n", encoding="utf-8")
    out = tmp_path / "o"
    assert main(["sweep", str(f), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    table = out / "results.csv"
    lines = table.read_text(encoding="utf-8").splitlines()
    table.write_text("\n".join([*lines, lines[1]]) + "\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["sweep", str(f), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    std = capsys.readouterr()
    assert (f"{table}:4:3: warning: run '{lines[1].split(',')[1]}' is also on line 2: a row "
            "written twice (at key); the first is kept, this one is dropped") in std.err
    assert "2 runs, 2 already done, 0 run now" in std.out
    assert table.read_text(encoding="utf-8").splitlines() == lines


@pytest.mark.parametrize("args", [["simulate", "example", "--out", ""],
                                  ["sweep", "examples/sweeps/design.yaml", "--out", ""],
                                  ["report", "results.csv", "--out", ""],
                                  ["report", "results.csv", "--figures", ""]])
def test_an_empty_path_is_a_usage_error(capsys, args: list[str]) -> None:
    """Regression: `--out ''` wrote to the default folder."""
    with pytest.raises(SystemExit) as stop:
        main(args)
    assert stop.value.code == 2
    assert (f"error: argument {args[-2]}: an empty path; give a file or folder name, or leave "
            "the option out for the default") in capsys.readouterr().err


def test_a_protocol_that_is_a_device_says_so(tmp_path: Path, capsys) -> None:
    """Regression: `--protocol /dev/zero` said "protocol file not found"."""
    assert main(["simulate", "example", "--protocol", "/dev/zero", "--no-plots",
                 "--out", str(tmp_path / "o")]) == 2
    assert ("error: protocol file /dev/zero is not a regular file (a character device) "
            "(at --protocol)") in capsys.readouterr().err


def test_a_huge_th_reports_without_warnings(tmp_path: Path, capsys) -> None:
    """Regression: th 1e308 printed matplotlib's overflow RuntimeWarning four times."""
    from tests.hybrid.test_sweep_report import hand_table
    table, lines = hand_table(tmp_path)
    th = lines[0].split(",").index("th")
    rows = [",".join(c[:th] + ["1e308"] + c[th + 1:]) for c in
            (line.split(",") for line in lines[1:])]
    table.write_text("\n".join([lines[0], *rows]) + "\n", encoding="utf-8")
    assert main(["report", str(table)]) == 0
    err = capsys.readouterr().err
    assert err == "", err


def test_a_key_that_is_no_run_key_is_dropped_and_run_again(tmp_path: Path, capsys) -> None:
    """Regression: a NUL byte in a key made the sweep say it "no longer has" the run."""
    f = tmp_path / "one.yaml"
    f.write_text("base: example\nset: {duration: 2}\nvary: {seed: [1]}\n", encoding="utf-8")
    out = tmp_path / "o"
    assert main(["sweep", str(f), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    table = out / "results.csv"
    lines = table.read_text(encoding="utf-8").splitlines()
    key = lines[1].split(",")[1]
    table.write_text("\n".join([lines[0], lines[1].replace(key, key[:5] + "\0" + key[6:])])
                     + "\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["sweep", str(f), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    std = capsys.readouterr()
    assert (f"{table}:2:1: warning: '{key[:5]}\\x00{key[6:]}' is not a run key (12 hexadecimal "
            "digits) (at key); the row is dropped and its run runs again") in std.err, std.err
    assert "no longer has" not in std.err
    assert "1 runs, 0 already done, 1 run now" in std.out
