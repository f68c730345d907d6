"""The Python examples of the README and of docs/ run as written: every ```python block with
`>>>` prompts is a doctest, run from the repository root (as a reader pastes it)."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def blocks() -> list[tuple[str, int, str]]:
    found = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in FENCE.finditer(text):
            if ">>> " in m.group(1):
                line = text.count("\n", 0, m.start()) + 1
                found.append((page.relative_to(ROOT).as_posix(), line, m.group(1)))
    return found


BLOCKS = blocks()


def test_the_readme_shows_the_library_in_python() -> None:
    assert sum(page == "README.md" for page, _, _ in BLOCKS) >= 2


@pytest.mark.parametrize("page,line,code", BLOCKS, ids=[f"{p}:{n}" for p, n, _ in BLOCKS])
def test_the_python_example_runs_as_written(page: str, line: int, code: str,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    test = doctest.DocTestParser().get_doctest(code, {}, f"{page}:{line}", page, line)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)


def test_the_package_docstrings_run_as_written(monkeypatch: pytest.MonkeyPatch) -> None:
    import fsmspec
    import fsmspec.checks.api
    import hybrid

    monkeypatch.chdir(ROOT)
    for module in (fsmspec, fsmspec.checks.api, hybrid):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0 and result.attempted > 0, module.__name__
