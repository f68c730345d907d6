"""`hybrid report`: comparisons drawn from a sweep's results table, and a Markdown summary.

Statistics use the runs with status ``ok``. For each protocol (as the sweep file wrote it,
:func:`labels`) and th: the median and the interquartile range over the other varied keys
(seeds, typically) of the formation error, the messages and the search time, over the runs
that define each (empty cells are undefined values; a table holds no inf or nan,
:func:`hybrid.sweeps.results.read_table`); a plot of each against th; the share of the variance of
each metric explained by each varied key (eta squared of a one-way split); and, when the table
has both ACS and SCS, the seed's claims checked one by one (``not checked: no data`` where no
run defines the metric).
"""

from __future__ import annotations

import os
import sys
import warnings
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hybrid.run.writes import check_not_input, writing  # noqa: E402
from hybrid.sweeps.results import number, read_table  # noqa: E402

SHOWN = (("along_path_error_m.rms", "formation error, along-path rms [m]"),
         ("estimator_error_m.rms", "estimator error, rms [m]"),
         ("messages", "messages (acoustic + optical)"),
         ("total_search_time_s", "search time, all vehicles [s]"))
MARGIN = 0.05  # an error lower by less than this share is not counted as lower
FIGURE = "metrics_vs_th.png"  # the figure of `hybrid report`, in its --figures folder
NO_DATA = "not checked: no data"


@dataclass(frozen=True)
class Cell:
    """Median and quartiles of one metric over the runs of one (protocol, th) group: over
    the ``n`` of its ``runs`` that define it (an empty cell is an undefined value)."""

    n: int
    median: float
    q1: float
    q3: float
    runs: int = 0

    def text(self) -> str:
        if self.n == 0:
            return "n/a"
        part = f" ({self.n} of {self.runs} runs)" if self.n < self.runs else ""
        return f"{fmt(self.median)} [{fmt(self.q1)}, {fmt(self.q3)}]{part}"


def fmt(v: float) -> str:
    """Numbers in the summary: three significant digits."""
    return "n/a" if not np.isfinite(v) else f"{v:.3g}"


def values(rows: list[dict[str, str]], metric: str) -> np.ndarray:
    """One metric per row (``messages`` = acoustic + optical)."""
    if metric == "messages":
        return np.array([number(r["acoustic_messages"]) + number(r["optical_messages"])
                         for r in rows])
    return np.array([number(r[metric]) for r in rows])


def stats(rows: list[dict[str, str]], metric: str) -> Cell:
    """Median and quartiles of ``metric`` over ``rows`` (undefined values left out)."""
    x = values(rows, metric)
    x = x[np.isfinite(x)]  # the table holds no inf or nan (read_table): undefined values
    if x.size == 0:
        return Cell(0, np.nan, np.nan, np.nan, len(rows))
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return Cell(int(x.size), float(med), float(q1), float(q3), len(rows))


def protocol(row: dict[str, str]) -> str:
    """The protocol of a run as the sweep file wrote it (``vary.protocol``, so that two files
    of one name stay apart), else the table's protocol file name."""
    return row.get("vary.protocol") or row["protocol"]


def labels(rows: list[dict[str, str]]) -> list[str]:
    """The protocol label of each row: the protocol's file stem, with the shortest end of its
    path that tells it apart from another protocol of the same stem (``v1/acs``, ``v2/acs``),
    and the estimator strategy when it differs from the stem (``acs/scs``, ``v1/acs (scs)``)."""
    by_stem: dict[str, set[str]] = defaultdict(set)
    for r in rows:
        by_stem[Path(protocol(r)).stem].add(protocol(r))
    name: dict[str, str] = {}
    for stem, written in by_stem.items():
        name.update(_apart(stem, sorted(written)))
    out = []
    for r in rows:
        n, stem = name[protocol(r)], Path(protocol(r)).stem
        out.append(n if stem == r["strategy"] else
                   f"{n}/{r['strategy']}" if n == stem else f"{n} ({r['strategy']})")
    return out


def _apart(stem: str, written: list[str]) -> dict[str, str]:
    """Names for protocols of one stem: the stem alone, else the shortest common number of
    trailing path parts (the stem last) that differ, else the values as written."""
    if len(written) == 1:
        return {written[0]: stem}
    parts = {w: [*(q.rstrip("/\\") for q in Path(w).parent.parts), stem] for w in written}
    for k in range(2, max(len(p) for p in parts.values()) + 1):
        names = {w: "/".join(p[-k:]) for w, p in parts.items()}
        if len(set(names.values())) == len(written):
            return names
    return {w: w for w in written}


def groups(rows: list[dict[str, str]]) -> dict[tuple[str, float], list[dict[str, str]]]:
    g: dict[tuple[str, float], list[dict[str, str]]] = defaultdict(list)
    for r, p in zip(rows, labels(rows), strict=True):
        g[(p, float(r["th"]))].append(r)
    return dict(sorted(g.items()))


def eta_squared(rows: list[dict[str, str]], column: str, metric: str) -> float:
    """Share of the variance of ``metric`` explained by the levels of ``column`` (nan when
    there are fewer than two runs per level on average, a sampled float being no split, or
    when the metric does not vary)."""
    y = values(rows, metric)
    keep = np.isfinite(y)
    y = y[keep]
    levels = np.array([r[column] for r in rows])[keep]
    if y.size < 2 or np.var(y) == 0.0 or 2 * len(np.unique(levels)) > y.size:
        return float("nan")
    between = sum(np.sum(levels == lv) * (y[levels == lv].mean() - y.mean()) ** 2
                  for lv in np.unique(levels))
    share = float(between / (np.var(y) * y.size))
    return 0.0 if share < 1e-12 else min(share, 1.0)  # rounding: 1.19e-30 is none


def varied(rows: list[dict[str, str]]) -> list[str]:
    """The ``vary.*`` columns that take more than one value."""
    cols = [c for c in rows[0] if c.startswith("vary.")] if rows else []
    return [c for c in cols if len({r[c] for r in rows}) > 1]


def plot(g: dict[tuple[str, float], list[dict[str, str]]], path: Path) -> None:
    """Each shown metric against th, one line per protocol: median and interquartile band.
    A th near the float's end (1e308) overflows matplotlib's log ticks: the figure is drawn
    all the same, without its RuntimeWarning printed four times."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        _draw(g, path)


def _draw(g: dict[tuple[str, float], list[dict[str, str]]], path: Path) -> None:
    fig, grid = plt.subplots(2, 2, figsize=(9.0, 6.6))
    axes = grid.ravel()
    protocols = sorted({p for p, _ in g})
    every = sorted({th for _, th in g})
    for ax, (metric, title) in zip(axes, SHOWN, strict=True):
        for p in protocols:
            ths = sorted(th for q, th in g if q == p)
            cells = [stats(g[(p, th)], metric) for th in ths]
            med = [c.median for c in cells]
            line, = ax.plot(ths, med, "o-", label=p)
            ax.fill_between(ths, [c.q1 for c in cells], [c.q3 for c in cells],
                            color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set_xscale("log")
        ax.set_xticks(every, [f"{t:g}" for t in every])
        ax.minorticks_off()
        ax.set_xlabel("th")
        ax.set_title(title, fontsize=9)
        ax.grid(True, alpha=0.3)
    if protocols:
        axes[0].legend(title="protocol")
    try:
        fig.tight_layout()
        with writing(path):
            path.parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)


def claims(g: dict[tuple[str, float], list[dict[str, str]]], rows: list[dict[str, str]],
           keys: list[str]) -> list[str]:
    """The seed's conclusions, each checked against the table (ACS against SCS at equal th)."""
    both = sorted({th for p, th in g if (("acs", th) in g and ("scs", th) in g)})
    silent = [th for th in both if all(stats(g[(p, th)], "messages").median == 0.0
                                       for p in ("acs", "scs"))]
    ths = [th for th in both if th not in silent]
    if not ths:
        return []
    out = []
    if silent:
        out.append(f"- At th {', '.join(f'{t:g}' for t in silent)} neither protocol sends a "
                   "message in most runs (the errors stay below th); those th values are left "
                   "out of the comparisons below.")

    def compare(metric: str) -> tuple[int, int, list[str]]:
        """ACS's wins, the th values where both medians are defined, the medians."""
        wins, known, parts = 0, 0, []
        for th in ths:
            a, s = stats(g[("acs", th)], metric).median, stats(g[("scs", th)], metric).median
            if np.isfinite(a) and np.isfinite(s):
                known += 1
                wins += bool(a < s)
            parts.append(f"th {th:g}: {fmt(a)} vs {fmt(s)}")
        return wins, known, parts

    for metric, what in (("messages", "messages"), ("total_search_time_s", "search time [s]"),
                         ("along_path_error_m.rms", "formation error [m]"),
                         ("estimator_error_m.rms", "estimator error [m]")):
        wins, known, parts = compare(metric)
        medians = f"(median ACS vs SCS: {'; '.join(parts)})"
        if not known:  # no run defines the metric (e.g. converged_after past the duration)
            out.append(f"- ACS lower {what} than SCS: no th value where both have a value "
                       f"{medians}: **{NO_DATA}**.")
            continue
        verdict = ("agrees" if wins == known else "disagrees" if wins == 0 else "mixed")
        out.append(f"- ACS lower {what} than SCS at {wins} of {known} th values"
                   f"{_without(len(ths) - known)} {medians}: **{verdict}**.")
    out += dominance(g, ths, both)
    out += below_threshold(g, ths)
    if keys:
        out += influence(rows, keys)
    return out


def dominance(g: dict[tuple[str, float], list[dict[str, str]]], ths: list[float],
              both: list[float]) -> list[str]:
    """Efficiency: SCS settings for which some ACS th gives less error (by more than
    ``MARGIN``) for no more cost."""
    out = []
    err = "along_path_error_m.rms"
    for cost, what in (("messages", "messages"), ("total_search_time_s", "search time")):
        beaten, n, blank = [], 0, 0
        for th in ths:
            e_s, c_s = stats(g[("scs", th)], err).median, stats(g[("scs", th)], cost).median
            if c_s == 0.0:
                continue
            if not (np.isfinite(e_s) and np.isfinite(c_s)):
                blank += 1
                continue
            better = [t for t in both if stats(g[("acs", t)], err).median < (1 - MARGIN) * e_s
                      and stats(g[("acs", t)], cost).median <= c_s]
            n += bool(better)
            by = "ACS th " + ", ".join(f"{t:g}" for t in better) if better else "none"
            beaten.append(f"th {th:g}: {by}")
        claim = (f"- SCS settings (with any {what}) for which an ACS th reaches a median "
                 f"formation error lower by more than {MARGIN:.0%} with no more median {what}")
        if beaten:
            out.append(f"{claim}: {n} of {len(beaten)}{_without(blank)} "
                       f"({'; '.join(beaten)}).")
        elif blank:
            out.append(f"{claim}: **{NO_DATA}** (no SCS median at th "
                       f"{', '.join(f'{t:g}' for t in ths)}).")
    return out


def _without(k: int) -> str:
    """What a count of th values leaves out: those where a median is undefined."""
    return f" ({k} more without data)" if k else ""


def below_threshold(g: dict[tuple[str, float], list[dict[str, str]]],
                    ths: list[float]) -> list[str]:
    """Whether the estimator error stays below the threshold th K_sn (errors under th are
    corrected only when a link exchange resets them, as ACS's bidirectional exchange does)."""
    out = []
    for p in ("acs", "scs"):
        parts, n, known = [], 0, 0
        for th in ths:
            rs = g[(p, th)]
            e, th_m = stats(rs, "estimator_error_m.rms").median, number(rs[0]["th_m"])
            known += bool(np.isfinite(e))
            n += bool(e < th_m)
            parts.append(f"th {th:g} ({fmt(th_m)} m): {fmt(e)}")
        shown = "; ".join(parts)
        out.append(f"- {p.upper()} median estimator error below th K_sn at {n} of {known} "
                   f"th values{_without(len(ths) - known)} ({shown})." if known else
                   f"- {p.upper()} median estimator error below th K_sn: **{NO_DATA}** "
                   f"({shown}).")
    return out


def influence(rows: list[dict[str, str]], keys: list[str]) -> list[str]:
    """Which varied key explains most of the formation error, overall and per protocol."""
    err = "along_path_error_m.rms"
    shares = {k: v for k in keys if not np.isnan(v := eta_squared(rows, k, err))}
    if not shares:
        return []
    top = max(shares, key=lambda k: shares[k])
    out = [f"- Over all runs the key that explains most of the formation error's variance is "
           f"`{top.removeprefix('vary.')}` (eta² {fmt(shares[top])}; the seed says th): "
           f"**{'agrees' if top == 'vary.th' else 'disagrees'}**."]
    inner = [k for k in keys if k != "vary.protocol"]
    names = labels(rows)
    for p in sorted(set(names)):
        rs = [r for r, q in zip(rows, names, strict=True) if q == p]
        sh = {k: eta_squared(rs, k, err) for k in inner}
        if sh:
            out.append(f"- Within {p}: " + ", ".join(
                f"`{k.removeprefix('vary.')}` {fmt(v)}" for k, v in sh.items()) + ".")
    return out


def summary(rows: list[dict[str, str]], table: Path, out: Path, figure: Path, title: str,
            intro: str, level: int = 1) -> str:
    """The Markdown summary of a results table, its title a heading of ``level`` (the figure
    is drawn by :func:`plot`)."""
    ok = [r for r in rows if r["status"] == "ok"]
    bad = [r for r in rows if r["status"] != "ok"]
    g = groups(ok)
    keys = varied(rows)
    h = "#" * level
    lines = [f"{h} {title}", ""]
    if intro:
        lines += [intro.strip(), ""]
    count = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "violation")}
    names = ", ".join(f"`{k.removeprefix('vary.')}`" for k in keys) or "nothing"
    lines += [f"Table `{table}`: {len(rows)} runs ({count['ok']} ok, {count['failed']} failed, "
              f"{count['violation']} stopped by the monitor); varied: {names}. Statistics over "
              "the ok runs: median [first quartile, third quartile].", ""]
    lines += [f"![metrics against th]({os.path.relpath(figure, out.parent)})", "",
              "| protocol | th | runs | " + " | ".join(t for _, t in SHOWN) + " |",
              "|---|---|---|" + "---|" * len(SHOWN)]
    for (p, th), rs in g.items():
        lines.append(f"| {p} | {th:g} | {len(rs)} | "
                     + " | ".join(stats(rs, m).text() for m, _ in SHOWN) + " |")
    if keys and ok:
        lines += ["", "Share of each metric's variance explained by each varied key (eta², one-"
                  "way split over all ok runs; n/a: fewer than two runs per value, or a metric "
                  "that does not vary):", "",
                  "| key | " + " | ".join(t for _, t in SHOWN) + " |",
                  "|---|" + "---|" * len(SHOWN)]
        for k in keys:
            lines.append(f"| `{k.removeprefix('vary.')}` | "
                         + " | ".join(fmt(eta_squared(ok, k, m)) for m, _ in SHOWN) + " |")
    checked = claims(g, ok, keys)
    if checked:
        lines += ["", f"{h}# The seed's conclusions, checked", ""] + checked
    if bad:
        lines += ["", f"{h}# Runs that did not complete", "", "| run | status | error |",
                  "|---|---|---|"]
        lines += [f"| {r['run']} | {r['status']} | {r['error'].replace('|', '/')} |"
                  for r in bad[:20]]
        if len(bad) > 20:
            lines.append(f"| … | | {len(bad) - 20} more in the table |")
    return "\n".join(lines) + "\n"


def write_report(table: Path, out: Path, figures: Path, title: str, intro: str = "") -> Path:
    """Write the Markdown summary and its figure (``figures/metrics_vs_th.png``); raises
    WriteError, and SpecError for an output that is the table (before anything is read)."""
    figure = figures / FIGURE
    check_not_input([(out, "--out"), (figure, "--figures")], [table])
    notes: list = []
    rows = read_table(table, notes)
    for note in notes:  # rows the report counts once: never silently
        print(note, file=sys.stderr)
    text = summary(rows, table, out, figure, title, intro)
    plot(groups([r for r in rows if r["status"] == "ok"]), figure)
    with writing(out):
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    return out
