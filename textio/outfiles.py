"""Files the command lines write (a Promela model, a diagram, a counterexample chart).

One writer, so every output option keeps the same promises: an output is never an input nor
a folder path (`check_output`); a regular file is replaced whole or not at all (written
beside it, then renamed: a full disk leaves the old file as it was, and nothing half-written);
a device, pipe or socket (/dev/stdout, /dev/full, a FIFO) is written in place and never removed;
"-" is standard output.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

from textio.errors import Diagnostic, Location, SpecError


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether paths a and b name one file (through links and relative paths)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return os.path.realpath(a) == os.path.realpath(b)


def check_output(path: str | Path | None, option: str, inputs: Iterable[str | Path]) -> None:
    """Raise a located usage error, before any work, when the output `path` of `option` is
    one of `inputs` (`fsmspec export --promela acs.yaml acs.yaml` replaced the protocol by
    its model) or a folder path (`x.md/`)."""
    if path is None or str(path) == "-":
        return
    for i in inputs:
        if same_file(path, i):
            raise SpecError([Diagnostic(
                "error", Location(option, 1, 1), "",
                f"{str(path)!r} is the input file {str(i)!r}: writing it would destroy it",
                "name another output file")])
    if str(path).endswith(("/", os.sep)):
        raise SpecError([Diagnostic("error", Location(option, 1, 1), "",
                                    f"{str(path)!r} names a folder, not a file",
                                    "name the file to write" + (f", e.g. OUT{suffix}" if (
                                        suffix := Path(str(path)).suffix) else ""))])


def write_file(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` (see the module docstring); raises OSError (or ValueError for
    an empty or NUL-bearing path) with the file as it was before."""
    if str(path) == "-":  # as text when it is, so the command line's stdout guard sees it
        try:
            sys.stdout.write(data.decode("utf-8"))
        except UnicodeDecodeError:  # a PNG
            sys.stdout.flush()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        return
    target = Path(os.path.realpath(path))  # a link: replace the file it names, not the link
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        with open(target, "wb") as f:  # a device or pipe: in place (never unlinked)
            f.write(data)
        return
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                   suffix=".part")
    except OSError:
        if st is None:
            raise
        with open(target, "wb") as f:  # a folder we may not add to, a file we may write
            f.write(data)
        return
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        if st is not None:
            mode = stat.S_IMODE(st.st_mode)
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
