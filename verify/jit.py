"""numba's internals, in one module, each with a fallback for a numba that lacks it.

numba's public API (`njit`, `prange`, `types`) is used directly; what it does not promise to
keep is used here only, so that a numba release that drops or renames one costs speed or a
nicety, never a failed import:

- `njit(..., _nrt=False)`: compiled without numba's reference-counting runtime (kernels that
  allocate no array, `fsmspec.checks.safety`): the option is dropped where numba has it not,
  and the kernel runs with the runtime, as a plain `@njit`.
- `prefetch_item(arr, i)`: asks the CPU to fetch `arr[i]` into the cache (an `@intrinsic` in
  LLVM IR, `verify.fastbfs`); without llvmlite's IR builder or numba's `cgutils`, a compiled
  no-op.
- `compiler_lock_held()` and `on_compiler_release(callback)`: numba's compiler lock and its
  event, with which `verify.sigint` holds Ctrl-C back while numba compiles; without them,
  nothing is deferred (Ctrl-C then stops at once, as Python's).

This module imports numba only where a function here is called (or `prefetch_item` read), so
`verify.sigint` can use it in a command that never compiles (`fsmspec validate`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any


def nrt_option() -> bool:
    """Whether numba takes the `_nrt` target option."""
    try:
        from numba.core.options import DefaultOptions
    except ImportError:
        return False
    return hasattr(DefaultOptions, "_nrt")


def njit(*args: Any, **options: Any) -> Any:
    """numba's `njit`, `_nrt=False` passed on where numba has the option, else dropped."""
    import numba

    if "_nrt" in options and not nrt_option():
        options.pop("_nrt")
    return numba.njit(*args, **options)


def _prefetch_intrinsic() -> Callable:
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def prefetch_item(typingctx, arr, idx):
        """Ask the CPU to fetch arr[idx] into the cache (no effect on the program's values)."""
        def codegen(context, builder, signature, args):
            aryty = signature.args[0]
            ary = context.make_array(aryty)(context, builder, args[0])
            ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]],
                                           wraparound=False)
            i32 = ir.IntType(32)
            fnty = ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
            builder.call(fn, [ptr, i32(0), i32(3), i32(1)])
            return context.get_dummy_value()
        return types.void(arr, types.intp), codegen
    return prefetch_item


def _prefetch_noop() -> Callable:
    import numba

    @numba.njit(inline="always")
    def prefetch_item(arr, idx) -> None:
        """No prefetch: this numba lacks what the intrinsic is built with."""
    return prefetch_item


def _make_prefetch() -> Callable:
    try:
        return _prefetch_intrinsic()
    except (ImportError, AttributeError):
        return _prefetch_noop()


def __getattr__(name: str) -> object:
    if name == "prefetch_item":  # built on first use: importing this module loads no numba
        value = _make_prefetch()
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _compiler_lock() -> Any:
    """numba's global compiler lock, if numba is loaded and has one; never imports (this runs
    in a signal handler, possibly in the middle of importing numba)."""
    module = sys.modules.get("numba.core.compiler_lock")
    lock = getattr(module, "global_compiler_lock", None)
    return lock if callable(getattr(lock, "is_locked", None)) else None


def compiler_lock_held() -> bool:
    """Whether numba is compiling in this thread (False where numba is not loaded)."""
    lock = _compiler_lock()
    try:
        return bool(lock is not None and lock.is_locked())
    except Exception:  # an internal that changed: nothing is deferred
        return False


def on_compiler_release(callback: Callable[[], None]) -> bool:
    """Call `callback()` each time numba releases its compiler lock, from now on; False (and
    nothing registered) where numba is not loaded or has no such event."""
    event = sys.modules.get("numba.core.event")
    listener = getattr(event, "Listener", None)
    register = getattr(event, "register", None)
    if listener is None or register is None or _compiler_lock() is None:
        return False

    class Release(listener):  # type: ignore[misc, valid-type]
        def on_start(self, ev: Any) -> None:
            pass

        def on_end(self, ev: Any) -> None:  # the compiler lock was released
            callback()
    try:
        register("numba:compiler_lock", Release())
    except Exception:  # an internal that changed
        return False
    return True
