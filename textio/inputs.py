"""Input files, read by one helper with a size cap: fsmspec's protocol and topology files and
hybrid's scenario, sweep and protocol files, results tables and Markdown texts.

A folder, a device (/dev/zero, /dev/full, a terminal) or a socket is a located error naming the
path before anything is read. A regular file or a pipe (``<(...)``, ``/dev/stdin`` fed by one) is
read up to the caller's cap and refused past it, so an input that never ends cannot fill the
memory. A pipe can be read only once, so its text is kept for the process: a sweep that builds
a topology from ``<(...)`` for each N reads the same edges each time. A UTF-8 byte-order mark
at the start is skipped; bytes that are not UTF-8 are located at the first of them.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from textio.errors import Collector, Location, SpecError

MAX_INPUT_BYTES = 256 * 1024 * 1024  # 256 MiB: far above any table or file a sweep writes
BOM = b"\xef\xbb\xbf"
KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
         (stat.S_ISSOCK, "a socket"))
_PIPES: dict[tuple[int, int], bytes] = {}  # (device, inode) of a pipe read -> what it held


def file_kind(p: Path | str) -> str:
    """What `read_input` would refuse `p` as, before reading it: "" for a regular file or a
    pipe, else "missing", "a folder" or the kind of file ("a character device", ...)."""
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return "missing"
    if stat.S_ISREG(mode) or stat.S_ISFIFO(mode):
        return ""
    if stat.S_ISDIR(mode):
        return "a folder"
    return next((k for test, k in KINDS if test(mode)), "not a file")


def read_input(p: Path | str, what: str, hint: str = "", limit: int | None = None) -> str:
    """The UTF-8 text of ``what`` (e.g. "a results table") at ``p``; a missing or unreadable
    file, a folder, a device or socket, more than ``limit`` bytes (``MAX_INPUT_BYTES``) or bytes
    that are not UTF-8 are a located SpecError (``p:line:column``)."""
    p = Path(p)
    limit = MAX_INPUT_BYTES if limit is None else limit
    out = Collector(str(p))
    at = Location(str(p), 1, 1)
    try:
        st = os.stat(p)  # before opening: a device is refused unread
        mode, key = st.st_mode, (st.st_dev, st.st_ino)
        if stat.S_ISDIR(mode):
            out.error(at, "", f"is a folder; expected {what}", hint)
        elif not (stat.S_ISREG(mode) or stat.S_ISFIFO(mode)):
            kind = next((k for test, k in KINDS if test(mode)), "not a file")
            out.error(at, "", f"is not a regular file ({kind}); expected {what}", hint)
        else:
            if key in _PIPES:
                data = _PIPES[key]
            else:
                with open(p, "rb") as fh:
                    data = fh.read(limit + 1)  # a pipe, or a file that grows, stops here too
                if stat.S_ISFIFO(mode):
                    _PIPES[key] = data
            if len(data) > limit:
                out.error(at, "", f"is larger than {_size(limit)}, the most an input file "
                          f"may have; expected {what}", hint)
            else:
                return _decode(p, data[len(BOM):] if data.startswith(BOM) else data, what,
                               hint)
    except OSError as exc:
        out.error(at, "", f"cannot read {what}: {exc.strerror or exc}", hint)
    raise SpecError(out.items)


def _decode(p: Path, data: bytes, what: str, hint: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[:exc.start]
        line = before.count(b"\n") + 1
        column = len(before[before.rfind(b"\n") + 1:].decode("utf-8", "replace")) + 1
        out = Collector(str(p))
        out.error(Location(str(p), line, column), "",
                  f"not UTF-8 text (byte 0x{data[exc.start]:02x}); expected {what}", hint)
        raise SpecError(out.items) from None


def _size(n: int) -> str:
    return f"{n / 2**20:g} MiB" if n >= 2**20 else f"{n} bytes"

