"""The test run's memory watchdog (tests/conftest.py) names the test that outgrew the limit and
ends the run with its own exit code, instead of the system killing the run silently."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import EXIT_CODE

ROOT = Path(__file__).parents[1]

GROWING = """
import time
def test_grows():
    blocks = []
    for _ in range(60):
        blocks.append(bytearray(8 << 20))
        time.sleep(0.01)
"""


def run(tmp_path: Path, limit_mib: int) -> subprocess.CompletedProcess:
    (tmp_path / "test_grows.py").write_text(GROWING, encoding="utf-8")
    env = dict(os.environ, FSMSPEC_TEST_RSS_LIMIT_MIB=str(limit_mib))
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-p",
                           "tests.conftest", "-o", "addopts=", "-q", "--rootdir", str(tmp_path),
                           str(tmp_path)],  # node ids relative to tmp_path, wherever the repo is
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def test_a_test_past_the_limit_is_named_and_ends_the_run(tmp_path: Path) -> None:
    done = run(tmp_path, 256)
    assert done.returncode == EXIT_CODE, done.stdout + done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("memory watchdog: test_grows.py::test_grows grew to "), last
    assert 'test_grows.py", line' in done.stderr  # the test's own frame in the stacks


def test_under_the_limit_nothing_happens(tmp_path: Path) -> None:
    done = run(tmp_path, 8192)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "memory watchdog" not in done.stderr
