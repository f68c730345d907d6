"""Input files read with one capped helper (`textio.inputs`, hybrid's cap): devices and files
over the cap are located errors before anything is read or run, a pipe is read up to the cap;
no command writes over its inputs."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import hybrid.run.simulate
import hybrid.scenario.inputs
import textio.inputs
from hybrid.cli import main
from hybrid.scenario.inputs import read_input
from hybrid.scenario.loader import DATA
from tests.hybrid.test_sweep_report import hand_table
from textio.errors import SpecError

SWEEP = "sweep: tiny\nbase: example\nset: {duration: 2}\nvary: {seed: [1, 2]}\n"
DEVICE = f"{os.devnull}:1:1: error: is not a regular file (a character device); expected "


def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_a: object, **_k: object) -> None:
        raise AssertionError("simulated before checking the inputs")
    monkeypatch.setattr(hybrid.run.simulate, "simulate", refuse)


@pytest.mark.parametrize(("command", "what"), [
    (["report", os.devnull], "a results table"),
    (["simulate", os.devnull], "a scenario file"),
    (["sweep", os.devnull], "a sweep file"),
])
def test_a_device_is_no_input_file(tmp_path: Path, capsys, command: list[str],
                                   what: str) -> None:
    """Regression: `hybrid report /dev/zero` read until a MemoryError traceback (a device is
    refused before it is read; /dev/null here, which ends, said 'no column run' or 'the file
    is empty')."""
    assert main([*command, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(DEVICE + what), err
    assert err.endswith("\n1 error\n")
    assert not (tmp_path / "out").exists()


def test_a_results_table_that_is_a_device_is_refused_before_any_run(tmp_path: Path, capsys,
                                                                    monkeypatch) -> None:
    """Regression: `ln -s /dev/full OUT/results.csv; hybrid sweep ... --out OUT` read the
    table whole (24 GB, OOM-killed); a link to /dev/null was replaced by a new table."""
    (tmp_path / "sw.yaml").write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").symlink_to(os.devnull)
    no_simulation(monkeypatch)
    assert main(["sweep", str(tmp_path / "sw.yaml"), "--out", str(out), "--jobs", "1",
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{out / 'results.csv'}:1:1: error: is not a regular file (a "
                          "character device); expected a results table; use another --out"), err
    assert (out / "results.csv").is_symlink() and os.listdir(out) == ["results.csv"]


def test_a_file_over_the_cap_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    table, _ = hand_table(tmp_path)
    monkeypatch.setattr(textio.inputs, "MAX_INPUT_BYTES", 500)
    assert table.stat().st_size > 500
    assert main(["report", str(table)]) == 2
    assert capsys.readouterr().err.startswith(
        f"{table}:1:1: error: is larger than 500 bytes, the most an input file may have; "
        "expected a results table")
    scenario = tmp_path / "big.yaml"
    scenario.write_text("# padding\n" * 200 + (DATA / "example.scenario.yaml").read_text(
        encoding="utf-8"), encoding="utf-8")
    assert main(["simulate", str(scenario)]) == 2
    assert "big.yaml:1:1: error: is larger than 500 bytes" in capsys.readouterr().err


def test_the_default_cap_is_256_mib_and_a_sparse_giant_is_not_read(tmp_path: Path) -> None:
    assert hybrid.scenario.inputs.MAX_INPUT_BYTES == 256 * 2**20
    p = tmp_path / "results.csv"
    with open(p, "wb") as fh:
        fh.truncate(257 * 2**20)  # sparse: no disk, and never read
    with pytest.raises(SpecError, match="is larger than 256 MiB"):
        read_input(p, "a results table")


def test_a_pipe_is_read_and_an_endless_one_stops_at_the_cap(tmp_path: Path) -> None:
    """A pipe (`hybrid report <(zcat results.csv.gz)`) is read as a file is, the same rule as
    fsmspec's protocol files; one that never ends is refused at the cap, not read whole."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    writer = threading.Thread(target=fifo.write_text, args=("run,key\n",))
    writer.start()
    assert read_input(fifo, "a results table") == "run,key\n"
    writer.join()
    endless = subprocess.Popen([sys.executable, "-c", "import sys\nwhile True: "
                                "sys.stdout.write('x' * 4096)"], stdout=subprocess.PIPE)
    assert endless.stdout is not None
    with pytest.raises(SpecError, match="is larger than 1000 bytes"):
        read_input(f"/dev/fd/{endless.stdout.fileno()}", "a results table", limit=1000)
    endless.kill()
    endless.wait()
    assert hybrid.scenario.inputs.read_input is textio.inputs.read_input


def test_a_byte_order_mark_is_skipped_and_bad_bytes_located_after_it(tmp_path: Path) -> None:
    p = tmp_path / "t.txt"
    p.write_bytes(b"\xef\xbb\xbfab\ncd\xff\n")
    with pytest.raises(SpecError) as exc:
        read_input(p, "a text")
    assert str(exc.value.diagnostics[0]).startswith(f"{p}:2:3: error: not UTF-8 text (byte "
                                                    "0xff)")
    p.write_bytes(b"\xef\xbb\xbfrun,key\n")
    assert read_input(p, "a text") == "run,key\n"


def test_a_sweep_never_writes_its_table_over_its_sweep_file(tmp_path: Path, capsys,
                                                            monkeypatch) -> None:
    """Regression: a sweep file named OUT/results.csv of one line (no newline: no row to
    keep) was replaced by the table."""
    out = tmp_path / "out"
    out.mkdir()
    sweep = out / "results.csv"
    sweep.write_text("{base: example, set: {duration: 2}, vary: {seed: [1]}}",
                     encoding="utf-8")
    no_simulation(monkeypatch)
    assert main(["sweep", str(sweep), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{sweep} is an input of this command: writing it would overwrite the input " \
        "(at --out)" in err, err
    assert sweep.read_text(encoding="utf-8").startswith("{base: example")


def test_a_run_never_writes_over_its_scenario_file(tmp_path: Path, capsys,
                                                   monkeypatch) -> None:
    out = tmp_path / "run"
    out.mkdir()
    scenario = out / "metrics.json"
    text = (DATA / "example.scenario.yaml").read_text(encoding="utf-8")
    scenario.write_text(text, encoding="utf-8")
    no_simulation(monkeypatch)
    assert main(["simulate", str(scenario), "--out", str(out), "--duration", "1"]) == 2
    assert "writing it would overwrite the input (at --out)" in capsys.readouterr().err
    assert scenario.read_text(encoding="utf-8") == text
