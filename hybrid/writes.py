"""Output files and folders: a failed write becomes an error that names the file.

``hybrid simulate``, ``sweep`` and ``report`` catch :class:`WriteError` and exit with
``EXIT_WRITE`` (disk full, no permission, a folder in the way), never with a traceback.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from hybrid.scenario import scenario_error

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
