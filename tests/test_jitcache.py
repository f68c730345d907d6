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


ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("fsmspec", "verify", "hybrid")


def _jitted(module: str) -> bool:
    """Whether `module` defines compiled code: kernels, an intrinsic (verify.jit's prefetch),
    a kernel compiled on first use (fsmspec.lang.invariants' `holds`)."""
    path = ROOT / (module.replace(".", "/") + ".py")
    return path.exists() and any(mark in path.read_text()
                                 for mark in ("@njit", "@intrinsic", "njit(cache=True)("))


def _imports(tree, package: str) -> dict[str, str]:
    """Local name -> module, for every import of a module of ours (from-imports included)."""
    import ast
    names: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = package + ("." + base if base else "")
            for a in node.names:
                sub = f"{base}.{a.name}"
                target = sub if (ROOT / (sub.replace(".", "/") + ".py")).exists() else base
                names[a.asname or a.name] = target
        elif isinstance(node, ast.Import):
            for a in node.names:
                names[a.asname or a.name] = a.name
    return {k: v for k, v in names.items() if v.split(".")[0] in PACKAGES}


def test_every_cached_module_refreshes_on_the_jitted_modules_it_imports() -> None:
    """A module with cached kernels that imports another module's kernels must name that
    module's file in its `refresh` call, or its cache outlives the callee's changes (the
    livelock check once ran a stale hash table this way: the search never ended)."""
    import ast
    missing = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).glob("*.py")):
            text = path.read_text()
            if "cache=True" not in text:
                continue
            module = f"{package}.{path.stem}"
            tree = ast.parse(text)
            names = _imports(tree, package)
            # verify.jit's `njit` decorates at import; it puts no code of its own in the cache
            needed = {m for local, m in names.items()
                      if m != module and _jitted(m) and local != "njit"}
            named = set()
            for node in ast.walk(tree):
                if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "refresh":
                    for arg in node.args[1:]:
                        if isinstance(arg, ast.Attribute) and isinstance(arg.value, ast.Name):
                            named.add(names.get(arg.value.id, arg.value.id))
            if needed - named:
                missing.append(f"{module}: {sorted(needed - named)}")
    assert not missing, missing
