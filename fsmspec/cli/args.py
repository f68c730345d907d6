"""What every `fsmspec` subcommand shares: the parser that exits 2, the argument types of the
limits, the exit-code epilogues and the printing of located diagnostics."""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Sequence

from textio.errors import (
    EXIT_INVALID,
    Diagnostic,
    Location,
    SpecError,
)

EXIT_CODES = """exit codes:
  0  the property holds
  1  a property is violated (the counterexample is printed)
  2  invalid input or usage (errors name file:line:column)
  3  inconclusive: a limit was hit (--max-states, --time-limit, --max-memory, Ctrl-C)"""


OTHER_EXIT_CODES = """exit codes:
  0  done (validate: the file is valid)
  2  invalid input or usage (errors name file:line:column)"""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")


MOST = 1 << 62  # a limit past this is none: the searches count in 64-bit integers


def at_least(kind: type, low: float):
    """An argparse type: a number of `kind` from `low` to MOST (exit 2 otherwise)."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"expected {what}, got '{text}'") from None
        if not value >= low or value == math.inf:  # nan and inf are no limits
            raise argparse.ArgumentTypeError(f"expected a finite number of at least {low:g}, "
                                             f"got '{text}'")
        if value > MOST:
            raise argparse.ArgumentTypeError(f"expected at most {MOST:,} (2^62), got '{text}'; "
                                             "leave the option out for no limit")
        return value
    return parse


UNITS = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


SIZE = re.compile(r"\s*([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*(?:([kmgt])i?b?|(b))?\s*", re.I)


def memory_size(text: str) -> int:
    """An argparse type: a memory size in bytes, from 512M, 8G, 1.5GiB, 4096B or a plain
    number of MiB (as SPIN's -DMEMLIM); exit 2 otherwise."""
    m = SIZE.fullmatch(text)
    if m is None:
        raise argparse.ArgumentTypeError(f"expected a size such as 512M or 8G, got '{text}'")
    unit = 1 if m[3] else UNITS[m[2].lower()] if m[2] else 1 << 20
    number = float(m[1]) * unit
    if number == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite size, got '{text}'")
    if number > MOST:
        raise argparse.ArgumentTypeError(f"expected a size of at most 4E (2^62 bytes), got "
                                         f"'{text}'; leave the option out for the default")
    value = int(number)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a size of at least one byte, got '{text}'")
    return value


def diagnostic_dict(d: Diagnostic) -> dict:
    loc = d.location
    return {"file": loc.file if loc else None, "line": loc.line if loc else None,
            "column": loc.column if loc else None, "path": d.path or None,
            "message": d.message, "hint": d.hint or None}


def print_diagnostics(diags: Sequence[Diagnostic]) -> None:
    for d in diags:
        print(d, file=sys.stderr)
    n = sum(d.count for d in diags if d.severity == "error")
    if n:
        print(f"{n} error{'s' if n != 1 else ''}", file=sys.stderr)


MAX_SIZES = 1_000  # team sizes in one --vehicles range


def vehicle_counts(text: str | None, parser_hint: str) -> list[int | None]:
    if text is None:
        return [None]

    def bad(message: str) -> SpecError:
        return SpecError([Diagnostic("error", Location("--vehicles", 1, 1), "", message,
                                     parser_hint)])
    try:
        if ".." not in text:
            return list(dict.fromkeys(int(x) for x in text.split(",")))  # each size once
        lo, hi = (int(x) for x in text.split("..", 1))
    except ValueError:
        raise bad(f"expected N, N1,N2 or LO..HI, got {text!r}") from None
    if lo > hi:
        raise bad(f"the range {text} is empty: LO ({lo}) is greater than HI ({hi})")
    if hi - lo >= MAX_SIZES:
        raise bad(f"the range {text} holds {hi - lo + 1:,} sizes; a sweep checks at most "
                  f"{MAX_SIZES:,}")
    return list(range(lo, hi + 1))


def usage_error(option: str, message: str, hint: str = "") -> SpecError:
    """A usage error located at its option, as the other command-line errors are."""
    return SpecError([Diagnostic("error", Location(option, 1, 1), "", message, hint)])
