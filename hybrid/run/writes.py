"""Output files and folders: a failed write becomes an error that names the file.

``hybrid simulate``, ``sweep`` and ``report`` catch :class:`WriteError` and exit with
``EXIT_WRITE`` (disk full, no permission, a folder in the way), never with a traceback.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from hybrid.scenario.inputs import scenario_error
from textio.outfiles import same_file  # one test of sameness for both tools

EXIT_WRITE = 3


class WriteError(Exception):
    """Writing ``path`` failed; ``reason`` is the system's message (e.g. No space left)."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path, self.reason = Path(path), reason
        super().__init__(f"cannot write {path}: {reason}")


@contextmanager
def writing(path: Path | str) -> Iterator[None]:
    """Turn an OSError raised inside the block into a WriteError naming ``path``."""
    try:
        yield
    except OSError as exc:
        raise WriteError(path, exc.strerror or str(exc)) from None


def make_folder(path: Path, option: str) -> None:
    """Create the output folder ``path`` (given by ``option``) before any work, or raise a
    usage error naming the option."""
    if path.exists() and not path.is_dir():
        raise scenario_error(f"{path} exists and is not a folder", option,
                             "give a folder (new or existing) for the outputs")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise scenario_error(f"cannot create the folder {path}: {exc.strerror or exc}",
                             option) from None


def check_not_input(outputs: Iterable[tuple[Path, str]], inputs: Iterable[Path]) -> None:
    """Refuse, before any work, an output file (given by its option) that is one of the
    ``inputs``: writing it would destroy the input (a report over its own results table)."""
    ins = list(inputs)
    for path, option in outputs:
        for inp in ins:
            if same_file(path, inp):
                same = ("an input of this command" if str(path) == str(inp)
                        else f"the same file as the input {inp}")
                raise scenario_error(f"{path} is {same}: writing it would overwrite the input",
                                     option, "give another file or folder for the output")


def check_writable(path: Path, option: str) -> None:
    """Create the output folder ``path`` and write (and remove) a file in it, before any
    work, or raise a usage error naming the option."""
    make_folder(path, option)
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-check-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise scenario_error(f"cannot write in the folder {path}: {exc.strerror or exc}",
                             option) from None
