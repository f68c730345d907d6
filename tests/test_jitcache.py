"""verify.jitcache: a module's numba cache goes when a module its compiled code calls changes."""

from __future__ import annotations

from pathlib import Path

from verify.jitcache import refresh


def test_cache_entries_go_when_a_callee_changes(tmp_path: Path) -> None:
    mod, callee = tmp_path / "caller.py", tmp_path / "callee.py"
    mod.write_text("x = 1\n")
    callee.write_text("y = 1\n")
    cache = tmp_path / "__pycache__"
    refresh(str(mod), str(callee))
    entry = cache / "caller.f-12.py311.nbi"
    entry.write_text("cached")
    other = cache / "callee.g-3.py311.nbc"
    other.write_text("cached")
    refresh(str(mod), str(callee))
    assert entry.exists(), "nothing changed: the cache stays"
    callee.write_text("y = 2\n")
    refresh(str(mod), str(callee))
    assert not entry.exists() and other.exists(), "only the caller's entries go"
    entry.write_text("recompiled")
    refresh(str(mod), str(callee))
    assert entry.exists()
