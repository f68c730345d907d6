"""`hybrid` when stdout cannot be written: a full disk is one line on stderr and exit 3, a
closed pipe ends quietly (141); never a traceback, also not at Python's flush at exit."""

from __future__ import annotations

import errno
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hybrid.cli import main
from textio.stdout import EXIT_BROKEN_PIPE

FULL = "error: cannot write <stdout>: No space left on device\n"


class FailingStdout(io.StringIO):
    """A stdout whose write (or, with ``on_flush``, only its flush) raises ``exc``."""

    def __init__(self, exc: OSError, on_flush: bool = False) -> None:
        super().__init__()
        self.exc, self.on_flush = exc, on_flush

    def write(self, text: str) -> int:
        if not self.on_flush:
            raise self.exc
        return super().write(text)

    def flush(self) -> None:
        if self.on_flush:
            raise self.exc


def enospc() -> OSError:
    return OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("on_flush", [False, True])
def test_list_to_a_full_disk_is_one_line_and_exit_3(capsys, monkeypatch,
                                                     on_flush: bool) -> None:
    monkeypatch.setattr(sys, "stdout", FailingStdout(enospc(), on_flush))
    assert main(["list"]) == 3
    assert capsys.readouterr().err == FULL


def test_simulate_to_a_full_disk_writes_the_run_and_exits_3(tmp_path: Path, capsys,
                                                             monkeypatch) -> None:
    monkeypatch.setattr(sys, "stdout", FailingStdout(enospc()))
    out = tmp_path / "run"
    assert main(["simulate", "example", "--duration", "3", "--no-plots", "--out", str(out)]) == 3
    assert capsys.readouterr().err == FULL
    assert (out / "metrics.json").stat().st_size > 0


def test_a_closed_pipe_ends_quietly(capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys, "stdout", FailingStdout(BrokenPipeError(errno.EPIPE, "Broken pipe")))
    assert main(["list"]) == EXIT_BROKEN_PIPE
    assert capsys.readouterr().err == ""


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("unbuffered", [False, True])
def test_dev_full_gives_no_traceback_at_exit(unbuffered: bool) -> None:
    """The real stream: block-buffered, the write fails only at the flush, and Python
    flushes sys.stdout again at exit, which must not fail."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    with open("/dev/full", "w", encoding="utf-8") as full:
        proc = subprocess.run([sys.executable, "-m", "hybrid.cli", "list"], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120, check=False,
                              env=env)
    assert (proc.returncode, proc.stderr) == (3, FULL)
