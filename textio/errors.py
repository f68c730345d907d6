"""Located diagnostics: every problem in a protocol file names file:line:column and a YAML path."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass, field

EXIT_HOLDS = 0
EXIT_VIOLATED = 1
EXIT_INVALID = 2
EXIT_INCONCLUSIVE = 3


@dataclass(frozen=True, slots=True)
class Location:
    """A position in a source file (1-based line and column)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Diagnostic:
    """One error or warning: where, the YAML path, what is wrong and what was expected."""

    severity: str  # "error" | "warning"
    location: Location | None
    path: str
    message: str
    hint: str = ""
    count: int = 1  # the errors it stands for ("and 79,263 more errors": that many)

    def __str__(self) -> str:
        where = f"{self.location}: " if self.location else ""
        at = f" (at {quote(self.path, 120)})" if self.path else ""
        hint = f"; {self.hint}" if self.hint else ""
        return f"{where}{self.severity}: {self.message}{at}{hint}"


class SpecError(Exception):
    """Raised when a protocol or scenario file is invalid; carries every error found."""

    def __init__(self, diagnostics: Iterable[Diagnostic]) -> None:
        self.diagnostics = tuple(dict.fromkeys(diagnostics))  # the same one twice: once
        super().__init__("\n".join(str(d) for d in self.diagnostics))

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "error")


def quote(text: object, limit: int = 80) -> str:
    """`text` for a message, cut to `limit` characters (a generated guard can be huge)."""
    s = str(text)
    if "\n" in s or "\r" in s:  # a message is one line
        s = " ".join(s.split())
    return s if len(s) <= limit else s[:limit - 3] + "..."


def article(word: str) -> str:
    """'a word' or 'an word', for messages."""
    return f"an {word}" if word[0] in "aeiou" else f"a {word}"


MAX_CANDIDATES = 200  # names a 'did you mean' compares with (difflib is slow on thousands)


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """A 'did you mean …' hint when a known name is close to the unknown one."""
    name = str(name)
    if len(name) > 200:
        return ""
    # A ratio of at least 0.6 (2 * matches / total length) needs similar lengths; of those
    # names, the ones sharing most letters with `name` are compared.
    n = len(name)
    pool = [k for k in dict.fromkeys(known)
            if isinstance(k, str) and 2 * min(n, len(k)) >= 0.6 * (n + len(k))]
    if len(pool) > MAX_CANDIDATES:
        letters = set(name)
        pool = sorted(pool, key=lambda k: -len(letters & set(k)))[:MAX_CANDIDATES]
    close = difflib.get_close_matches(name, pool, n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


@dataclass
class Collector:
    """Gathers diagnostics so that all errors of a file are reported, not only the first."""

    file: str
    items: list[Diagnostic] = field(default_factory=list)

    def error(self, loc: Location | None, path: str, message: str, hint: str = "") -> None:
        self.items.append(Diagnostic("error", loc, path, message, hint))

    def warning(self, loc: Location | None, path: str, message: str, hint: str = "") -> None:
        self.items.append(Diagnostic("warning", loc, path, message, hint))

    @property
    def has_errors(self) -> bool:
        return any(d.severity == "error" for d in self.items)

    def raise_if_errors(self) -> None:
        if self.has_errors:
            raise SpecError(_capped(sorted(self.items, key=_order)))

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.items if d.severity == "warning")


MAX_REPORTED = 100  # errors a SpecError lists (a generated file can have a hundred thousand)


def _capped(items: list[Diagnostic]) -> list[Diagnostic]:
    """The first MAX_REPORTED errors (and the warnings among them), then how many more."""
    kept: list[Diagnostic] = []
    errors = 0
    for d in items:
        if d.severity == "error":
            errors += 1
            if errors > MAX_REPORTED:
                continue
        elif errors >= MAX_REPORTED:
            continue
        kept.append(d)
    if errors > MAX_REPORTED:
        kept.append(Diagnostic("error", None, "", f"and {errors - MAX_REPORTED:,} more errors "
                               f"(only the first {MAX_REPORTED} are shown)",
                               count=errors - MAX_REPORTED))
    return kept


def _order(d: Diagnostic) -> tuple[int, int, int]:
    if d.location is None:
        return (0, 0, 0)
    return (1, d.location.line, d.location.column)
