"""Ctrl-C that waits for numba to finish compiling.

A KeyboardInterrupt raised while numba compiles a kernel (the first run after an install or an
edit compiles for seconds) leaves numba's state half-written: the next call of that kernel
fails with "RuntimeError: no compiled object yet", a traceback and exit 1 (which reads as
"violated"), or the process hangs and ignores every later Ctrl-C. `install()` replaces the
SIGINT handler by one that raises KeyboardInterrupt as Python's does, except while numba's
compiler lock is held: then the interrupt is kept and raised again the moment the lock is
released, so a search stops, with its statistics and exit 3, as soon as compiling ends.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

_pending = threading.Event()


def _compiling() -> bool:
    from numba.core.compiler_lock import global_compiler_lock
    return global_compiler_lock.is_locked()


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    if _compiling():
        _pending.set()
        return
    _pending.clear()
    raise KeyboardInterrupt


def install() -> None:
    """Defer Ctrl-C past numba's compiling, for this process (the main thread's handler)."""
    from numba.core import event

    class _Release(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            pass

        def on_end(self, ev: event.Event) -> None:  # the compiler lock was released
            if _pending.is_set() and not _compiling():
                _pending.clear()
                signal.raise_signal(signal.SIGINT)  # handled at the next bytecode

    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
        event.register("numba:compiler_lock", _Release())
        signal.signal(signal.SIGINT, _on_sigint)
