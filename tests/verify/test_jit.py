"""verify.jit: each numba internal it wraps has a fallback that runs. Each fallback is forced
in a fresh interpreter (the internal made unimportable or removed first) with its own
NUMBA_CACHE_DIR, so the cache of the real kernels is not touched."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run(code: str, tmp_path: Path) -> str:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    return p.stdout.strip()


KERNEL = """
import numpy as np
from verify import jit
from verify.jit import prefetch_item  # numba reads a module's attributes, not its __getattr__

@jit.njit(_nrt=False)
def total(a):
    s = 0
    for i in range(a.shape[0]):
        prefetch_item(a, i)
        s += a[i]
    return s

print(total(np.arange(10, dtype=np.int64)), jit.nrt_option(), "_nrt" in total.targetoptions)
"""


def test_the_internals_are_used_where_numba_has_them(tmp_path: Path) -> None:
    assert run(KERNEL, tmp_path) == "45 True True"


def test_without_the_nrt_option_a_kernel_compiles_with_the_runtime(tmp_path: Path) -> None:
    out = run("import numba.core.options as o; del o.DefaultOptions._nrt\n" + KERNEL, tmp_path)
    assert out == "45 False False"


def test_without_the_intrinsic_s_modules_prefetch_is_a_no_op(tmp_path: Path) -> None:
    """The intrinsic's builder fails as it would without llvmlite's IR builder or cgutils
    (making those unimportable would stop numba itself)."""
    code = ("import verify.jit as j\n"
            "def missing():\n    raise ImportError('no numba.core.cgutils')\n"
            "j._prefetch_intrinsic = missing\n" + KERNEL
            + "print(prefetch_item.__doc__.split(':')[0])")
    assert run(code, tmp_path).splitlines() == ["45 True True", "No prefetch"]


def test_without_the_compiler_lock_ctrl_c_is_not_deferred(tmp_path: Path) -> None:
    code = """
import signal, sys
import numba.core.compiler_lock as cl
del cl.global_compiler_lock
from verify import jit, sigint
sigint.install()
assert not jit.compiler_lock_held() and not jit.on_compiler_release(lambda: None)
try:
    signal.raise_signal(signal.SIGINT)
except KeyboardInterrupt:
    print("stopped at once")
"""
    assert run(code, tmp_path) == "stopped at once"


def test_with_the_compiler_lock_ctrl_c_waits_for_its_release(tmp_path: Path) -> None:
    code = """
import signal
from numba.core.compiler_lock import global_compiler_lock
from verify import jit, sigint
sigint.install()
try:
    with global_compiler_lock:
        assert jit.compiler_lock_held()
        signal.raise_signal(signal.SIGINT)
        print("deferred")
    print("not raised")
except KeyboardInterrupt:
    print("raised on release")
"""
    assert run(code, tmp_path).splitlines() == ["deferred", "raised on release"]
