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

from verify import jit

_pending = threading.Event()
_listening = threading.Event()  # the release listener is registered (once numba compiles)


def _release() -> None:
    if _pending.is_set() and not jit.compiler_lock_held():
        _pending.clear()
        signal.raise_signal(signal.SIGINT)  # handled at the next bytecode


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    if jit.compiler_lock_held():
        if not _listening.is_set() and jit.on_compiler_release(_release):
            _listening.set()  # registered now, while numba compiles: it is not imported before
        if _listening.is_set():
            _pending.set()
            if jit.compiler_lock_held():
                return
            # released while registering: no release event will come for this Ctrl-C
    _pending.clear()
    raise KeyboardInterrupt


def install() -> None:
    """Defer Ctrl-C past numba's compiling, for this process (the main thread's handler).
    Imports nothing: a command that compiles nothing loads no numba for it."""
    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
        signal.signal(signal.SIGINT, _on_sigint)
