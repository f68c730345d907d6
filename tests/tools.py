"""External tools some tests need (SPIN, gcc, Graphviz's dot).

Where one is missing, its tests are skipped, so that `python -m pytest` runs on any machine;
with FSMSPEC_REQUIRE_TOOLS=1 (CI sets it, `.ci/run`) a missing tool is a collection error and a
cross-check that did not run fails, so a green CI run has cross-checked against SPIN."""

from __future__ import annotations

import os
import shutil

import pytest

REQUIRED = os.environ.get("FSMSPEC_REQUIRE_TOOLS") == "1"


def needs(*tools: str, reason: str) -> pytest.MarkDecorator:
    """A skip mark for when one of `tools` is not on PATH (an error when they are required)."""
    missing = [t for t in tools if shutil.which(t) is None]
    if missing and REQUIRED:
        raise RuntimeError(f"FSMSPEC_REQUIRE_TOOLS=1 but {', '.join(missing)} not found: "
                           f"{reason}")
    return pytest.mark.skipif(bool(missing), reason=reason)


def did_not_run(what: str) -> None:
    """A test that counts what an earlier test checked, when that test did not run."""
    if REQUIRED:
        pytest.fail(f"{what} did not run in this session (FSMSPEC_REQUIRE_TOOLS=1)")
    pytest.skip(f"{what} did not run in this session")
