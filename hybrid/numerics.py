"""Numerical helpers shared by the continuous layer: optional JIT, angle wrapping, saturation.

The hot kernels of `hybrid` are written as scalar ``math`` code over explicit arrays so that
the same source runs either as plain Python (the reference) or compiled by numba (the fast
path used by the simulator).  Setting the environment variable ``NUMBA_DISABLE_JIT=1``
(numba's own switch) or ``HYBRID_NO_JIT=1`` before import runs everything as plain Python;
the test suite compares both bit for bit.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from verify.jitcache import refresh

F = TypeVar("F", bound=Callable[..., Any])

TWO_PI: float = 2.0 * math.pi

_WANT_JIT = os.environ.get("HYBRID_NO_JIT", "") in ("", "0")

try:  # numba is a declared dependency; the fallback keeps the package importable without it.
    if not _WANT_JIT:
        raise ImportError("JIT disabled by HYBRID_NO_JIT")
    import numba as _numba

    JIT_ENABLED: bool = os.environ.get("NUMBA_DISABLE_JIT", "") in ("", "0")
except ImportError:  # pragma: no cover - exercised only without numba
    _numba = None
    JIT_ENABLED = False


# The modules whose compiled functions call each other (and whose constants they freeze): a
# cached kernel is dropped when any of them changes (verify.jitcache explains why).
KERNEL_MODULES = ("numerics", "vehicle/presets", "vehicle/dynamics", "vehicle/control",
                  "vehicle/guidance", "vehicle/paths", "team/estimators", "team/consensus",
                  "comms/channels", "team/formation", "vehicle/navigation", "vehicle/current")
_refreshed: set[str] = set()


def jit(func: F) -> F:
    """Compile ``func`` with ``numba.njit`` (no fastmath, cached) when available.

    No fastmath: IEEE semantics are kept so compiled and pure-Python results are identical.
    """
    if _numba is None:
        return func
    module = sys.modules[func.__module__].__file__
    if module and module not in _refreshed:
        _refreshed.add(module)
        here = Path(__file__).parent
        refresh(module, *(str(here / f"{m}.py") for m in KERNEL_MODULES))
    return _numba.njit(cache=True, fastmath=False, nogil=True)(func)  # type: ignore[no-any-return]


@jit
def wrap_angle(a: float) -> float:
    """Wrap an angle (rad) to the half-open interval (-pi, pi]."""
    w = a - TWO_PI * math.floor((a + math.pi) / TWO_PI)
    if w <= -math.pi:
        w += TWO_PI
    elif w > math.pi:
        w -= TWO_PI
    return w


def wrap_angles(a: np.ndarray | float) -> np.ndarray:
    """Vectorised :func:`wrap_angle` for numpy arrays (same formula); result in (-pi, pi]."""
    x = np.asarray(a, dtype=float)
    w = x - TWO_PI * np.floor((x + math.pi) / TWO_PI)
    w = np.where(w <= -math.pi, w + TWO_PI, w)
    return np.where(w > math.pi, w - TWO_PI, w)


@jit
def clip(x: float, lo: float, hi: float) -> float:
    """Saturate ``x`` to [lo, hi] (lo <= hi)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@jit
def wrap_0_2pi(a: float) -> float:
    """Wrap an angle (rad) to [0, 2 pi)."""
    w = a - TWO_PI * math.floor(a / TWO_PI)
    if w >= TWO_PI or w < 0.0:  # rounding at the boundary
        w = 0.0
    return w


def machine_description() -> str:
    """One line describing this machine and the numeric stack (for benchmarks)."""
    import platform

    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    numba_v = _numba.__version__ if _numba is not None else "absent"
    return (
        f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}, numba {numba_v}, "
        f"jit={'on' if JIT_ENABLED else 'off'}"
    )
