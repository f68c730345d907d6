"""`fsmspec validate FILE`: parse and check a protocol file without exploring it."""

from __future__ import annotations

import argparse

from fsmspec.cli.args import print_diagnostics
from fsmspec.lang.parse import load_protocol_with_warnings
from textio.errors import (
    EXIT_HOLDS,
)


def cmd_validate(args: argparse.Namespace) -> int:
    protocol, warnings = load_protocol_with_warnings(args.file)
    print_diagnostics(warnings)
    counts = ", ".join(f"{t.name} ({t.per}): {len(t.states)} states, "
                       f"{len(t.transitions)} transitions" for t in protocol.templates)
    print(f"{args.file}: valid protocol '{protocol.name}' — {counts}")
    return EXIT_HOLDS
