"""Input files of `hybrid` (scenario, sweep and protocol files, results tables, Markdown texts),
read by one helper with a size cap.

A file that is not a regular file (a device such as /dev/zero, a pipe, a socket) or is larger
than ``MAX_INPUT_BYTES`` is a located error naming the path before anything is read, so an
input that never ends cannot fill the memory. A UTF-8 byte-order mark at the start is skipped.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from fsmspec.errors import Collector, Location, SpecError
from fsmspec.yamlload import Node, load_yaml

MAX_INPUT_BYTES = 256 * 1024 * 1024  # 256 MiB: far above any table or file a sweep writes
BOM = b"\xef\xbb\xbf"
KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
         (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket"))


def read_input(p: Path | str, what: str, hint: str = "", limit: int | None = None) -> str:
    """The UTF-8 text of ``what`` (e.g. "a results table") at ``p``; a missing, unreadable or
    non-regular file, a folder, a file over ``limit`` bytes (``MAX_INPUT_BYTES``) or bytes
    that are not UTF-8 are a located SpecError (``p:line:column``)."""
    p = Path(p)
    limit = MAX_INPUT_BYTES if limit is None else limit
    out = Collector(str(p))
    at = Location(str(p), 1, 1)
    try:
        mode = os.stat(p).st_mode  # never blocks, unlike opening a pipe
        if stat.S_ISDIR(mode):
            out.error(at, "", f"is a folder; expected {what}", hint)
        elif not stat.S_ISREG(mode):
            kind = next((k for test, k in KINDS if test(mode)), "not a file")
            out.error(at, "", f"is not a regular file ({kind}); expected {what}", hint)
        else:
            with open(p, "rb") as fh:
                data = fh.read(limit + 1)  # a file that grows while read stops here too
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
        column = exc.start - (before.rfind(b"\n") + 1) + 1
        out = Collector(str(p))
        out.error(Location(str(p), line, column), "",
                  f"not UTF-8 text (byte 0x{data[exc.start]:02x}); expected {what}", hint)
        raise SpecError(out.items) from None


def _size(n: int) -> str:
    return f"{n / 2**20:g} MiB" if n >= 2**20 else f"{n} bytes"


def read_yaml(p: Path | str, out: Collector, what: str) -> tuple[Node | None, str]:
    """Read a YAML file with :func:`read_input` and parse it with positions: the root node
    (None when the file cannot be read or parsed, its errors in ``out``) and the text."""
    try:
        text = read_input(p, what)
    except SpecError as exc:
        out.items.extend(exc.diagnostics)
        return None, ""
    return load_yaml(text, str(p), out), text
