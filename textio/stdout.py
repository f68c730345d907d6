"""Standard output that may fail: a full disk (`> /dev/full`) or a reader gone (`| head`).

Both command lines (`fsmspec`, `hybrid`) run their command with `sys.stdout` wrapped in
`GuardedStdout`: a failed write is recorded instead of raised (the command finishes, its
files are written), later writes are dropped, and the stream's file is pointed at /dev/null so
that Python's flush at exit cannot fail again. `run_guarded` then turns the failure into one
line on stderr and an exit code; never a traceback.
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
from collections.abc import Callable
from typing import Any, TextIO

EXIT_BROKEN_PIPE = 128 + 13  # the reader of stdout went away (as a tool killed by SIGPIPE)
LARGE = 1 << 16  # a write past a pipe's buffer may be cut short without an error (below)


class GuardedStdout:
    """`sys.stdout` while a command runs: its first failed write or flush is kept in
    `error`, and nothing is written after it."""

    def __init__(self, stream: TextIO | None) -> None:
        self.error: OSError | None = None
        if stream is None:  # started with stdout closed (`>&-`): an output that cannot be written
            self.error = OSError(errno.EBADF, "stdout is closed")
            # /dev/null takes the free descriptor 1, so no file opened later becomes stdout
            stream = open(os.devnull, "w")  # noqa: SIM115 - it is the process's stdout now
        self.stream = stream

    def write(self, text: str) -> int:
        if self.error is None:
            try:
                if len(text) > LARGE and hasattr(self.stream, "buffer"):
                    self._write_all(text)
                else:
                    return self.stream.write(text)
            except OSError as exc:
                self._failed(exc)
        return len(text)

    def _write_all(self, text: str) -> None:
        """A large text, to its end: when the reader of a pipe leaves during a write, the
        kernel reports the bytes it took, and Python's text layer drops the rest without an
        error (`diagram ... | head` exited 0); writing the rest again gets the EPIPE."""
        self.stream.flush()
        view = memoryview(text.encode(self.stream.encoding, self.stream.errors or "strict"))
        while view:
            n = self.stream.buffer.write(view)
            if not n:
                raise OSError(errno.EIO, "stdout took no bytes")
            view = view[n:]
        self.stream.buffer.flush()

    def flush(self) -> None:
        if self.error is None:
            try:
                self.stream.flush()
            except OSError as exc:
                self._failed(exc)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)

    def _failed(self, exc: OSError) -> None:
        self.error = exc
        with contextlib.suppress(OSError, ValueError, AttributeError):  # no file: nothing left
            fd = self.stream.fileno()
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)


def run_guarded(command: Callable[[], int], write_failed: int, invalid: int) -> int:
    """`command()`'s exit code, with stdout guarded. A failed write to stdout is one line on
    stderr and `write_failed` (unless the command failed otherwise: its code is kept); a
    closed pipe ends quietly with 141. argparse's exits (--help, usage errors) pass through,
    `invalid` standing for a code that is not a number."""
    guard = GuardedStdout(sys.stdout)  # None when the process started with stdout closed
    sys.stdout = guard  # type: ignore[assignment]
    stop: SystemExit | None = None
    try:
        code = command()
    except SystemExit as exc:  # argparse: --help, a usage error
        stop, code = exc, exc.code if isinstance(exc.code, int) else invalid
    finally:
        sys.stdout = guard.stream
    guard.flush()
    if guard.error is None:
        if stop is not None:
            raise stop
        return code
    if guard.error.errno == errno.EPIPE:
        return EXIT_BROKEN_PIPE
    print(f"error: cannot write <stdout>: {guard.error.strerror or guard.error}",
          file=sys.stderr)
    return code or write_failed
