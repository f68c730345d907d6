"""Input files of `hybrid` (scenario, sweep and protocol files, results tables, Markdown texts):
fsmspec's reader (`textio.inputs`, the same rules as for protocol files) with hybrid's cap."""

from __future__ import annotations

from pathlib import Path

from textio.errors import Collector, SpecError
from textio.inputs import MAX_INPUT_BYTES, read_input
from textio.yamlload import Node, load_yaml

__all__ = ["MAX_INPUT_BYTES", "read_input", "read_yaml", "scenario_error"]


def scenario_error(message: str, where: str = "", hint: str = "") -> SpecError:
    """A usage error in the same located form as file errors (here, not in the loader: the
    command line's checks of its options load no numpy)."""
    c = Collector(where or "<command line>")
    c.error(None, where, message, hint)
    return SpecError(c.items)


def read_yaml(p: Path | str, out: Collector, what: str) -> tuple[Node | None, str]:
    """Read a YAML file with :func:`read_input` and parse it with positions: the root node
    (None when the file cannot be read or parsed, its errors in ``out``) and the text."""
    try:
        text = read_input(p, what)
    except SpecError as exc:
        out.items.extend(exc.diagnostics)
        return None, ""
    return load_yaml(text, str(p), out), text
