"""Exact integers over numpy arrays, for the invariants' truth tables (`fsmspec.lang.invariants`).

The tables are computed with numpy over whole arrays of states; int64 would wrap round where
Python's integers (the guards' semantics) do not. `exact` turns the operands of an operation
into arrays of Python ints (numpy's object dtype) where the result could pass int64, so an
invariant means what it says whatever its constants.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from textio.lazy import LazyModule

np = LazyModule("numpy", globals(), "np")  # imported when an invariant is tabled, not parsed

SAFE = 1 << 62  # magnitudes up to which int64 arithmetic cannot overflow


def magnitude(x: object) -> int:
    """An upper bound of |x| over an int array or number (SAFE for Python-int arrays)."""
    if isinstance(x, np.ndarray):
        kind = x.dtype.kind
        if kind == "O":
            return SAFE
        if kind not in "iu" or x.size == 0:
            return 1 if kind == "b" else 0
        return max(abs(int(x.max())), abs(int(x.min())))
    if isinstance(x, int | np.integer):  # bool too
        return abs(int(x))
    return 0  # an enum value (text)


def exact(*values: object, bound: Callable[[int, int], int]) -> tuple:
    """`values`, as arrays of Python ints (numpy's object dtype) when `bound` of their
    magnitudes (the sum, the product or the largest) could pass int64."""
    mags = [magnitude(v) for v in values]
    if max(mags) < SAFE and functools.reduce(bound, mags) < SAFE:
        return values
    return tuple(python_ints(v) for v in values)


def python_ints(x: object) -> object:
    if isinstance(x, np.ndarray):
        return x.astype(object) if x.dtype.kind in "iub" else x
    if isinstance(x, np.integer | np.bool_):
        return int(x)
    return x
