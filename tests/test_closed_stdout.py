"""A command started with stdout closed (`>&-`): an output that cannot be written, so one
line on stderr and the documented code (`fsmspec`: 2 unless the verdict says otherwise;
`hybrid`: 3), never a traceback; the run folder is still written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLOSED = "error: cannot write <stdout>: stdout is closed\n"


def closed_stdout(module: str, *args: str) -> subprocess.CompletedProcess[str]:
    """`python -m MODULE ARGS >&-`."""
    return subprocess.run([sys.executable, "-c", f"import sys; from {module} import main; "
                           "sys.exit(main(sys.argv[1:]))", *args], cwd=ROOT, text=True,
                          stderr=subprocess.PIPE, preexec_fn=lambda: os.close(1),
                          timeout=300, check=False)


@pytest.mark.parametrize("args, code", [
    (["validate", "examples/protocols/acs.yaml"], 2),
    (["check", "examples/protocols/acs.yaml", "-n", "2", "-q", "-p", "deadlock"], 2),
])
def test_fsmspec_with_stdout_closed(args: list[str], code: int) -> None:
    p = closed_stdout("fsmspec.cli.main", *args)
    assert (p.returncode, p.stderr) == (code, CLOSED)


def test_simulate_with_stdout_closed_writes_the_run(tmp_path: Path) -> None:
    out = tmp_path / "s3"
    p = closed_stdout("hybrid.cli", "simulate", "example", "--duration", "3", "--no-plots",
                      "--out", str(out))
    assert (p.returncode, p.stderr) == (3, CLOSED)
    assert (out / "metrics.json").stat().st_size > 0
