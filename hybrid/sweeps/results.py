"""The results table of a sweep: one CSV row per run, appended and fsynced as runs finish.

Columns: ``run`` (index in the sweep), ``key`` (hash of the run's settings), ``vary.KEY`` for
each varied key, ``status`` (ok, failed, violation), ``error``, ``wall_time_s``, the run's
resolved ``scenario``, ``protocol``, ``strategy``, ``n``, ``th``, ``th_m`` (th K_sn, metres),
``seed``, ``duration_s`` (simulated), and the metrics of :func:`hybrid.run.outputs.metrics`
flattened with dots (``METRICS``). Every row is one line (errors are kept on one line), so a
row cut short by a kill is recognised: `hybrid report` leaves it out, a resumed sweep drops
it with a located warning and runs it again (:func:`parse_table` reads rows for both).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from hybrid.run.writes import WriteError, writing
from hybrid.scenario.inputs import read_input
from textio.errors import Collector, Diagnostic, Location, SpecError, did_you_mean, quote

STATS = ("along_path_error_m", "formation_spread_m", "cross_track_error_m", "estimator_error_m",
         "self_estimator_error_m")
METRICS = tuple(f"{s}.{k}" for s in STATS for k in ("rms", "max")) + (
    "acoustic_messages", "optical_messages", "total_search_time_s", "total_communicating_time_s",
    "protocol_steps", "blocked_machines_at_end")
RUN_COLUMNS = ("scenario", "protocol", "strategy", "n", "th", "th_m", "seed", "duration_s")
STATUSES = ("ok", "failed", "violation")
TIMING = ("wall_time_s",)


def columns(keys: tuple[str, ...]) -> list[str]:
    """The header of a sweep's table."""
    return (["run", "key"] + [f"vary.{k}" for k in keys] + ["status", "error", "wall_time_s"]
            + list(RUN_COLUMNS) + list(METRICS))


def metric_cells(m: dict) -> dict[str, Any]:
    """The table's metric cells from a metrics dict (None where a statistic is undefined)."""
    cells: dict[str, Any] = {}
    for s in STATS:
        for k in ("rms", "max"):
            cells[f"{s}.{k}"] = m[s][k]
    for k in METRICS[2 * len(STATS):]:
        v = m[k]
        cells[k] = len(v) if isinstance(v, dict) else v
    return cells


def cell(v: Any) -> str:
    """One value as CSV text: floats exact (repr), None empty, values JSON otherwise."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    if isinstance(v, int | str):
        return str(v).replace("\r", " ").replace("\n", " | ")
    return json.dumps(v, sort_keys=True)


def _line(header: list[str], row: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([cell(row.get(c)) for c in header])
    return buf.getvalue()


RUN_KEY = re.compile(r"[0-9a-f]{12}")  # as `hybrid.sweeps.spec` writes them


class ResultsTable:
    """Open (or resume) a results file: complete rows are kept, a cut-off last row is dropped."""

    def __init__(self, path: Path, keys: tuple[str, ...], valid_keys: set[str]) -> None:
        self.path = path
        self.header = columns(keys)
        self.rows: dict[str, dict[str, str]] = {}
        self.notes: tuple[Diagnostic, ...] = ()  # rows of a resumed table that run again
        self.closed = False
        if path.exists() or path.is_symlink():
            self._resume(valid_keys)
        with writing(path.parent):
            path.parent.mkdir(parents=True, exist_ok=True)
        self._rewrite(sorted(self.rows.values(), key=lambda r: int(r["run"])))
        with writing(path):
            self.fh = open(path, "a", encoding="utf-8", newline="")

    def _resume(self, valid_keys: set[str]) -> None:
        """Keep the valid rows of an existing table (:func:`parse_table`, the report's parser
        too); every other row is dropped, its run runs again, and ``notes`` says so (one
        located warning for each kind of bad row, with the lines of the others)."""
        text = read_input(self.path, "a results table", "use another --out folder, or move "
                         "the file away to start over (it is left as it is)")
        if "\n" not in text:  # no complete line, not even the header: nothing to keep
            return
        table = parse_table(self.path, text)
        out = Collector(str(self.path))
        if table.header != self.header:
            out.error(Location(str(self.path), 1, 1), "",
                      "this results table was written by a different sweep (its columns differ)",
                      "use another --out folder, or delete the table to start over")
            out.raise_if_errors()
        stale = 0
        for line_no, row in table.rows:
            if not RUN_KEY.fullmatch(row["key"]):  # a NUL byte, an edit: no key a sweep writes
                out.warning(Location(str(self.path), line_no, 1), "key",
                            f"{quote(row['key'])!r} is not a run key (12 hexadecimal digits)",
                            "the row is dropped and its run runs again")
            elif row["key"] not in valid_keys:
                stale += 1
            else:
                self.rows[row["key"]] = row
        _dropped_rows(table, out)
        out.items.extend(_duplicate_notes(table, str(self.path), "the first is kept, this "
                                          "one is dropped"))
        if stale:
            out.error(Location(str(self.path), 1, 1), "",
                      f"{stale} rows of this table are runs that the sweep no longer has "
                      "(its values, its base scenario or a protocol file changed)",
                      "use another --out folder, or delete the table to start over")
        out.raise_if_errors()
        self.notes = out.warnings

    def _rewrite(self, rows: list[dict]) -> None:
        """Replace the table atomically by ``rows`` (on a failed write the table is kept and
        the temporary file removed)."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with writing(tmp), open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(_line(self.header, {c: c for c in self.header}))
                for r in rows:
                    fh.write(_line(self.header, r))
                fh.flush()
                os.fsync(fh.fileno())
            with writing(self.path):
                os.replace(tmp, self.path)
        except WriteError:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
            raise

    def append(self, row: dict) -> None:
        """Write one finished run and force it to disk; raises WriteError."""
        with writing(self.path):
            self.fh.write(_line(self.header, row))
            self.fh.flush()
            os.fsync(self.fh.fileno())
        self.rows[str(row["key"])] = {c: cell(row.get(c)) for c in self.header}

    def finish(self) -> None:
        """Close the file, rewritten in run order (a deterministic table)."""
        self.closed = True
        with writing(self.path):
            self.fh.close()
        self._rewrite(sorted(self.rows.values(), key=lambda r: int(r["run"])))

    def abort(self) -> None:
        """Close the file after a failed write, as it is (a rerun drops a row cut short)."""
        self.closed = True
        with contextlib.suppress(OSError):
            self.fh.close()


NUMBERS = ("th", "th_m", "duration_s", "wall_time_s", *METRICS)  # cells the report reads
MAX_ROW_ERRORS = 20  # a table broken on every row: the first few say enough


def read_table(path: str | Path,
               notes: list[Diagnostic] | None = None) -> list[dict[str, str]]:
    """The rows of a results table (complete lines only; blank lines skipped). A bad file is
    a located error: not a table, a row with too few or too many cells, an unknown status,
    a cell of a numeric column that is not a number (the rows :func:`parse_table` finds bad:
    a resumed sweep runs them again instead). A row of a run key already read is counted
    once: a located warning, added to ``notes``."""
    p = Path(path)
    out = Collector(str(p))
    text = read_input(p, "a results table", "give the results.csv that `hybrid sweep` writes")
    table = parse_table(p, text)
    missing = [c for c in ("run", "status", "error", *RUN_COLUMNS, *METRICS)
               if c not in table.header]
    if missing:
        out.error(Location(str(p), 1, 1), "", "not a sweep results table (no column "
                  f"{', '.join(missing[:4])}{', ...' if len(missing) > 4 else ''})",
                  "expected the results.csv that `hybrid sweep` writes")
        raise SpecError(out.items)
    for _line_no, problems in table.bad[:MAX_ROW_ERRORS]:
        for pr in problems:
            out.error(pr.loc, pr.column, pr.message, pr.hint)
    if len(table.bad) > MAX_ROW_ERRORS:
        out.error(None, "", f"{len(table.bad) - MAX_ROW_ERRORS} more rows of {p} have errors "
                  "(not shown)")
    out.raise_if_errors()
    if notes is not None:
        notes.extend(_duplicate_notes(table, str(p), "the first is counted, this one is not"))
    return [row for _line_no, row in table.rows]


class Problem(NamedTuple):
    """One thing wrong with a row: where, the column, what, a hint, and its kind (``cells``,
    ``status`` or ``number``)."""

    loc: Location
    column: str
    message: str
    hint: str
    kind: str


@dataclass(frozen=True)
class ParsedTable:
    """A results table read line by line: the header's cells, the valid rows and the bad
    ones by line number, and a last line without its newline (line, cells) if any."""

    header: list[str]
    rows: list[tuple[int, dict[str, str]]]
    bad: list[tuple[int, list[Problem]]]
    cut: tuple[int, int] | None
    duplicates: tuple[tuple[int, int, int, str], ...] = ()  # line, column, first line, key


def parse_table(p: Path, text: str) -> ParsedTable:
    """The one row parser of results tables (`hybrid report` and a resumed `hybrid sweep`
    agree on what a valid row is; the report refuses a bad row, the sweep runs it again).
    Blank lines are no rows; the part after the last newline is a row cut short."""
    lines = text.split("\n")
    header = next(csv.reader(lines[:1]), []) if len(lines) > 1 else []
    rows, bad, dupes = [], [], []
    first: dict[str, int] = {}  # run key -> the line of its first row
    for line_no, line in enumerate(lines[1:-1], start=2):
        vals = next(csv.reader([line]), [])
        if not vals:
            continue
        problems = _row_problems(p, line_no, line, header, vals)
        if problems:
            bad.append((line_no, problems))
            continue
        row = dict(zip(header, vals, strict=True))
        key = row.get("key")
        if key is not None and key in first:  # a row copied: one run, counted once
            dupes.append((line_no, _cell_columns(line)[header.index("key")], first[key], key))
            continue
        if key is not None:
            first[key] = line_no
        rows.append((line_no, row))
    cut = None
    if len(lines) > 1 and lines[-1]:
        cut = (len(lines), len(next(csv.reader([lines[-1]]), [])))
    return ParsedTable(header, rows, bad, cut, tuple(dupes))


def _duplicate_notes(table: ParsedTable, file: str, what: str) -> list[Diagnostic]:
    """One located warning for each row whose run key an earlier row has."""
    out = Collector(file)
    for line_no, column, first, key in table.duplicates[:MAX_ROW_ERRORS]:
        out.warning(Location(file, line_no, column), "key",
                    f"run {quote(key)!r} is also on line {first}: a row written twice", what)
    if len(table.duplicates) > MAX_ROW_ERRORS:
        out.warning(None, "", f"{len(table.duplicates) - MAX_ROW_ERRORS} more rows of {file} "
                    "repeat a run key (not shown)", what)
    return list(out.warnings)


def _dropped_rows(table: ParsedTable, out: Collector) -> None:
    """Warn of the rows a resumed sweep drops and runs again: one located warning for each
    kind of bad row (the first such row, then the lines of the others)."""
    by_kind: dict[str, list[tuple[int, Problem]]] = {}
    for line_no, problems in table.bad:
        by_kind.setdefault(problems[0].kind, []).append((line_no, problems[0]))
    for hits in by_kind.values():
        first, more = hits[0][1], [line_no for line_no, _ in hits[1:]]
        hint = "the row is dropped and its run runs again"
        if more:
            shown = ", ".join(map(str, more[:8])) + (", ..." if len(more) > 8 else "")
            hint += (f"; so are {len(more)} more rows like it (lines {shown})" if len(more) > 1
                     else f"; so is one more row like it (line {shown})")
        out.warning(first.loc, first.column, first.message, hint)
    if table.cut is not None:
        line_no, got = table.cut
        out.warning(Location(out.file, line_no, 1), "",
                    f"the last row is cut short (no end of line, {got} of {len(table.header)} "
                    "cells: the sweep was stopped while it wrote the row)",
                    "the row is dropped and its run runs again")


def _row_problems(p: Path, line_no: int, line: str, header: list[str],
                  vals: list[str]) -> list[Problem]:
    """What is wrong with one row of a results table."""
    starts = _cell_columns(line)
    if len(vals) != len(header):
        column = starts[len(header)] if len(vals) > len(header) else len(line) + 1
        return [Problem(Location(str(p), line_no, column), "",
                        f"expected {len(header)} cells (the header's columns), got {len(vals)}",
                        "a row cut short or edited by hand: rerun the sweep with the same "
                        "--out to redo it, or delete the row", "cells")]
    problems = []
    row = dict(zip(header, vals, strict=True))
    where = {c: Location(str(p), line_no, starts[i]) for i, c in enumerate(header)}
    if "status" in row and row["status"] not in STATUSES:
        problems.append(Problem(where["status"], "status",
                                f"unknown status {quote(row['status'])!r}"
                                f"; expected one of {', '.join(STATUSES)}",
                                did_you_mean(row["status"], STATUSES), "status"))
    for c in NUMBERS:
        if c in row and not _is_number(row[c], empty=c != "th"):
            got = repr(quote(row[c])) if row[c] else "an empty cell"
            finite = row[c] and _is_number(row[c], empty=False, finite=False)
            problems.append(Problem(where[c], c, f"expected a {'finite ' if finite else ''}"
                                    f"number, got {got}", NOT_FINITE if finite else "",
                                    "number"))
    return problems


NOT_FINITE = ("`hybrid sweep` writes an undefined or non-finite value as an empty cell, never "
              "inf or nan: a cell edited by hand or another program's table")


def _is_number(v: str, empty: bool, finite: bool = True) -> bool:
    """Whether `number`, which the report reads cells with, reads this one (an empty cell
    only when ``empty`` allows it; inf and nan only without ``finite``: a sweep writes no
    such cell, :func:`cell`)."""
    if v == "":
        return empty
    try:
        x = number(v)
    except ValueError:
        return False
    return math.isfinite(x) or not finite


def _cell_columns(line: str) -> list[int]:
    """The 1-based column where each CSV cell of ``line`` starts (quotes respected)."""
    starts, quoted = [1], False
    for i, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "," and not quoted:
            starts.append(i + 2)
    return starts


def number(v: str) -> float:
    """A table cell as a float (nan when empty)."""
    return float(v) if v not in ("", None) else math.nan
