"""`hybrid sweep` and `hybrid report` on bad options, unreadable tables, a full disk, unsafe
names and absurd sizes: clean located errors with their exit codes, tables left intact."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest

import hybrid.sweeps.results
from hybrid.cli import main
from hybrid.scenario.loader import DATA
from hybrid.sweeps.results import columns, read_table
from hybrid.sweeps.spec import load_sweep
from textio.errors import SpecError

SWEEP = "sweep: tiny\nbase: example\nset: {duration: 2}\nvary: {seed: [1, 2, 3]}\n"
GARBAGE = b"hello,world\n\x00\x01\xff garbage\n"


def write(tmp_path: Path, text: str, name: str = "sw.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def sweep(tmp_path: Path, *args: str, text: str = SWEEP) -> int:
    return main(["sweep", str(write(tmp_path, text)), "--no-progress", "--jobs", "1", *args])


def test_bad_scheduler_address_is_a_usage_error(tmp_path: Path, capsys) -> None:
    assert main(["sweep", str(write(tmp_path, SWEEP)), "--out", str(tmp_path / "out"),
                 "--scheduler", "foo"]) == 2
    err = capsys.readouterr().err
    assert "not a scheduler address: 'foo'" in err and "(at --scheduler)" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kind", ["file", "proc"])
def test_unusable_out_is_reported_before_any_run(tmp_path: Path, capsys, kind: str) -> None:
    out = tmp_path / "taken"
    out.write_text("x\n", encoding="utf-8")
    assert sweep(tmp_path, "--out", str(out if kind == "file" else "/proc/hybrid-sweep")) == 2
    err = capsys.readouterr().err
    assert "(at --out)" in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["bytes", "folder"])
def test_unreadable_results_table_is_located_and_left_alone(tmp_path: Path, capsys,
                                                            kind: str) -> None:
    out = tmp_path / "out"
    table = out / "results.csv"
    if kind == "bytes":
        out.mkdir()
        table.write_bytes(GARBAGE)
    else:
        table.mkdir(parents=True)
    assert sweep(tmp_path, "--out", str(out)) == 2
    err = capsys.readouterr().err
    if kind == "bytes":
        assert err.startswith(f"{table}:2:3: error: not UTF-8 text (byte 0xff)")
        assert table.read_bytes() == GARBAGE
    else:
        assert err.startswith(f"{table}:1:1: error: is a folder; expected a results table")
    assert sorted(p.name for p in out.iterdir()) == ["results.csv"]


def test_full_disk_stops_the_sweep_cleanly_and_a_rerun_continues(tmp_path: Path, capsys,
                                                                 monkeypatch) -> None:
    real, calls = hybrid.sweeps.results.os.fsync, [0]

    def fsync(fd: int) -> None:
        calls[0] += 1  # 1: the new table's header, 2: the first run, 3: the second run
        if calls[0] == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)
    monkeypatch.setattr(hybrid.sweeps.results.os, "fsync", fsync)
    out = tmp_path / "out"
    assert sweep(tmp_path, "--out", str(out)) == 3
    err = capsys.readouterr().err
    table = out / "results.csv"
    assert (f"error: cannot write {table}: No space left on device; the finished runs are in "
            f"{table}; rerun to continue") in err
    assert "Traceback" not in err and sorted(p.name for p in out.iterdir()) == ["results.csv"]
    monkeypatch.setattr(hybrid.sweeps.results.os, "fsync", real)
    assert sweep(tmp_path, "--out", str(out)) == 0
    assert "3 runs, 2 already done, 1 run now" in capsys.readouterr().out


def test_a_failed_rewrite_removes_its_temporary_file(tmp_path: Path, capsys,
                                                     monkeypatch) -> None:
    def full(_fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(hybrid.sweeps.results.os, "fsync", full)
    out = tmp_path / "out"
    assert sweep(tmp_path, "--out", str(out)) == 3
    assert "results.csv.tmp: No space left on device" in capsys.readouterr().err
    assert list(out.iterdir()) == []


@pytest.mark.parametrize(("line", "where"), [
    ("sweep: /tmp/x", "sweep"), ("sweep: ../../etc/x", "sweep"), ("sweep: '..'", "sweep"),
    ("set: {duration: 2, scenario: /abs}", "scenario"),
])
def test_names_that_are_not_simple_are_located_errors(tmp_path: Path, capsys, line: str,
                                                      where: str) -> None:
    text = SWEEP.replace("sweep: tiny", line) if line.startswith("sweep") else \
        SWEEP.replace("set: {duration: 2}", line)
    assert main(["sweep", str(write(tmp_path, text))]) == 2
    err = capsys.readouterr().err
    assert "is not a simple name" in err and f"(at {where})" in err


def test_random_integer_ranges_are_drawn_without_being_built(tmp_path: Path) -> None:
    for hi in (100_000_000, 99999999999999999999999):
        sw = load_sweep(write(tmp_path, "base: example\nmode: random\nsamples: 3\nvary:\n"
                              f"  seed: {{from: 1, to: {hi}}}\n"))
        seeds = [dict(r.params)["seed"] for r in sw.runs]
        assert len(set(seeds)) == 3 and all(1 <= s <= hi for s in seeds)


@pytest.mark.parametrize(("text", "where", "message"), [
    ("vary:\n  seed: {from: 1, to: 100000000}\n  th: [0.01]\n", "3:3",
     "the grid has 100,000,000 runs, more than 1,000,000"),
    ("mode: random\nsamples: 2000000\nvary: {seed: {from: 1, to: 9999999}}\n", "3:10",
     "2,000,000 samples, more than 1,000,000 runs"),
    # regression: said without file:line:column
    ("mode: random\nsamples: 5\nvary: {protocol: [acs, scs]}\n", "3:10",
     "5 samples of 2 distinct combinations"),
    ("vary:\n  N: [100000]\n", "3:7", "a team of 100000 vehicles: at most 1000"),
    ("set: {duration: 2}\nvary: {duration: [2, 3]}\n", "3:8",
     "'duration' is both in set: and in vary: (at vary.duration)"),
])
def test_absurd_sizes_and_keys_set_twice_are_located(tmp_path: Path, capsys, text: str,
                                                     where: str, message: str) -> None:
    p = write(tmp_path, "base: example\n" + text)
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.startswith(f"{p}:{where}: error: {message}")
    assert not (tmp_path / "out").exists()


@pytest.fixture
def table(tmp_path: Path) -> Path:
    """A one-row results table, as `hybrid sweep` writes it."""
    head = columns(("seed",))
    row = {"run": "0", "key": "0123456789ab", "vary.seed": "1", "status": "ok",
           "scenario": "example", "protocol": "acs.yaml", "strategy": "acs", "n": "3",
           "th": "0.02", "seed": "1"}
    p = tmp_path / "runs" / "results.csv"
    p.parent.mkdir()
    p.write_text(",".join(head) + "\n" + ",".join(row.get(c, "") for c in head) + "\n",
                 encoding="utf-8")
    return p


@pytest.mark.parametrize(("extra", "message"), [
    (["--intro", "{BAD}"], "{BAD}:2:3: error: not UTF-8 text (byte 0xff); expected the --intro"),
    (["--out", "/proc/r.md"], "error: cannot write /proc/img/metrics_vs_th.png"),
    (["--out", "/proc/r.md", "--figures", "{FIG}"], "error: cannot write /proc/r.md"),
    (["--figures", "{FILE}"], "{FILE} exists and is not a folder (at --figures)"),
    (["--out", "{DIR}"], "{DIR} is a folder (at --out)"),
])
def test_report_on_bad_options_is_a_clean_error(tmp_path: Path, capsys, table: Path,
                                                extra: list[str], message: str) -> None:
    names = {"BAD": tmp_path / "bad.md", "FILE": tmp_path / "file", "DIR": tmp_path,
             "FIG": tmp_path / "fig"}
    names["BAD"].write_bytes(GARBAGE)
    names["FILE"].write_text("x\n", encoding="utf-8")
    assert main(["report", str(table), *(a.format(**names) for a in extra)]) == 2
    err = capsys.readouterr().err
    assert message.format(**names) in err and "Traceback" not in err


def test_report_on_a_table_that_is_not_utf8_is_located(tmp_path: Path, capsys) -> None:
    p = tmp_path / "results.csv"
    p.write_bytes(GARBAGE)
    assert main(["report", str(p)]) == 2
    assert capsys.readouterr().err.startswith(f"{p}:2:3: error: not UTF-8 text (byte 0xff)")
    assert main(["report", str(tmp_path)]) == 2
    assert "is a folder; expected a results table" in capsys.readouterr().err


def test_a_varied_duration_of_part_of_a_step_is_located_in_the_sweep_file(
        tmp_path: Path, capsys) -> None:
    """Regression: a run of duration 2.005 at step 0.01 simulated 2 s."""
    p = write(tmp_path, "base: example\nvary: {duration: [2, 2.005]}\n")
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.startswith(
        f"{p}:2:22: error: expected a duration that is a multiple of the step 0.01 s, got "
        "2.005 s (200.5 steps) (at duration); the run is a whole number of steps")
    assert not (tmp_path / "out").exists()


def test_rows_a_rerun_drops_are_located_warnings_and_run_again(tmp_path: Path,
                                                               capsys) -> None:
    """Regression: a resumed sweep ran rows cut short or malformed again without a word, and
    kept a row with a cell `hybrid report` refuses (the two read rows alike now)."""
    text = SWEEP.replace("[1, 2, 3]", "[1, 2, 3, 4, 5]")
    out = tmp_path / "out"
    assert sweep(tmp_path, "--out", str(out), text=text) == 0
    table = out / "results.csv"
    lines = table.read_text(encoding="utf-8").split("\n")  # header, 5 rows, ""
    header = columns(("seed",))
    lines[1] = ",".join(lines[1].split(",")[:3])  # line 2: cut short
    lines[2] = ",".join(lines[2].split(",")[:5])  # line 3: cut short too
    lines[3] = lines[3].replace(",ok,", ",okk,", 1)  # line 4: an unknown status
    cells = lines[4].split(",")  # line 5: a th_m that is no number
    cells[header.index("th_m")] = "x"
    lines[4] = ",".join(cells)
    table.write_text("\n".join(lines[:6]) + "\n5,0123456789ab,6", encoding="utf-8")
    with pytest.raises(SpecError) as exc:  # the report refuses the rows the sweep redoes
        read_table(table)
    assert [d.location.line for d in exc.value.errors if d.location] == [2, 3, 4, 5]
    capsys.readouterr()
    assert sweep(tmp_path, "--out", str(out), text=text) == 0
    cap = capsys.readouterr()
    again = "the row is dropped and its run runs again"
    assert [ln for ln in cap.err.splitlines() if ": warning: " in ln] == [
        f"{table}:2:{len(lines[1]) + 1}: warning: expected {len(header)} cells (the header's "
        f"columns), got 3; {again}; so is one more row like it (line 3)",
        f"{table}:4:{lines[3].index(',okk,') + 2}: warning: unknown status 'okk'; expected one "
        f"of ok, failed, violation (at status); {again}",
        f"{table}:5:{lines[4].index(',x,') + 2}: warning: expected a number, got 'x' (at th_m)"
        f"; {again}",
        f"{table}:7:1: warning: the last row is cut short (no end of line, 3 of {len(header)} "
        f"cells: the sweep was stopped while it wrote the row); {again}"]
    assert "5 runs, 1 already done, 4 run now" in cap.out
    assert [r["seed"] for r in read_table(table)] == ["1", "2", "3", "4", "5"]


def test_varied_values_a_run_cannot_use_are_located_in_the_sweep_file(tmp_path: Path,
                                                                      capsys) -> None:
    """Regression: path.start [1e300, 0] and K_sn 1e300 ran ("rms 0.000 m"); u_f 5 on
    vehicles with f_max 1000 and arm 0.0054 (top speed 8.5 m/s) was a yaw LQR traceback."""
    write(tmp_path, (DATA / "example.scenario.yaml").read_text(encoding="utf-8").replace(
        "preset: farol,", "preset: farol, params: {f_max: 1000, arm: 0.0054},").replace(
        "u_max: 1.0", "u_max: 5"), "base.yaml")
    p = write(tmp_path, "base: base.yaml\nset: {duration: 2}\nvary:\n"
                        "  path.start: [[0, 0], [1e300, 0]]\n"
                        "  coordination.K_sn: [110, 1e300]\n"
                        "  coordination.u_f: [0.5, 5]\n")
    assert main(["sweep", str(p), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert (f"{p}:4:25: error: path start 1e+300 m is out of range [-1e+09, 1e+09] (at "
            "path.start[0])") in err
    assert f"{p}:5:28: error: K_sn 1e+300 m is out of range [0.001, 1e+09] m" in err
    assert (f"{p}:6:27: error: u_f 5 m/s is too fast for the yaw LQR of vehicles[0] (farol*), "
            "designed at u_f") in err
    assert err.endswith("\n3 errors\n") and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()
