"""External tools some tests need (SPIN, gcc, Graphviz's dot).

Where one is missing, its tests are skipped, so that `python -m pytest` runs on any machine;
with FSMSPEC_REQUIRE_TOOLS=1 (CI sets it, `.ci/run`) a missing tool is a collection error, so
a green CI run has cross-checked against SPIN (each random cross-check counts its own models)."""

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

