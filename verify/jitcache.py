"""Keep numba's on-disk cache honest across modules.

Numba invalidates a cached function when its own source file changes, but not when a compiled
function it calls, defined in another file, changes (numba docs, "Cache invalidation"): the
caller's cached machine code would go on running the old callee, silently. `refresh` is called
by a module before it defines its cached functions; it fingerprints the module and the modules
its compiled code calls into, and removes the module's cache entries when the fingerprint moved.
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def refresh(module_file: str, *callees: str) -> None:
    """Drop `module_file`'s numba cache when it or one of `callees` (files) has changed."""
    here = Path(module_file)
    cache = here.parent / "__pycache__"
    digest = hashlib.sha256()
    for f in (here, *map(Path, callees)):
        digest.update(f.read_bytes())
    stamp = cache / f"{here.stem}.jitdeps"
    try:
        if stamp.read_text(encoding="ascii") == digest.hexdigest():
            return
    except OSError:
        pass
    for f in cache.glob(f"{here.stem}.*.nb[ic]"):
        f.unlink(missing_ok=True)
    try:
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest(), encoding="ascii")
    except OSError:
        pass  # a read-only install: numba then compiles in memory
