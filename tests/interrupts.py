"""Ctrl-C sent to a command line at a moment it reports, never after a fixed delay."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest


def ctrl_c_while_importing(args: list[str], module: str, cwd: Path) -> tuple[int, str, list[str]]:
    """Run `python -X importtime ARGS` and send SIGINT when the import of a `module.*` is
    reported on stderr (that package's import still under way): (exit code, stdout, the stderr
    lines that are not import times)."""
    p = subprocess.Popen([sys.executable, "-X", "importtime", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=cwd,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert p.stderr is not None
        for line in p.stderr:
            if re.search(rf"\|\s+{re.escape(module)}\.", line):
                p.send_signal(signal.SIGINT)
                break
        else:
            pytest.fail(f"{module} was never imported")
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()
        p.wait()
    return p.returncode, out, [x for x in err.splitlines() if not x.startswith("import time:")]
