"""The study's model section: how much each model of the world moves SCS against ACS.

The sweep ``scs-vs-acs-models`` runs both protocols over seeds in the real world and with one
model idealised at a time (scenario key ``ideal``), then all. For every world and protocol this
gives the mean of each metric with a 95 % confidence interval (Student's t over the seeds), the
ACS − SCS difference with its Welch interval, and, per model, how far idealising it moves that
difference: the share of the total shift that the three single idealisations add up to.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
from scipy import stats as st

from hybrid.sweeps.report import fmt, values

WORLDS = (("false", "real (all models on)"), ('["acoustic"]', "ideal acoustic channel"),
          ('["thrusters"]', "ideal thrusters"), ('["navigation"]', "ideal navigation"),
          ("true", "all ideal"))  # (the results table's vary.ideal, the row's name)
METRICS = (("along_path_error_m.rms", "formation error [m]"),
           ("messages", "messages"),
           ("total_search_time_s", "search time [s]"))


def mean_ci(x: np.ndarray) -> tuple[float, float, float]:
    """Mean and the half-width of its 95 % Student-t interval (nan with fewer than 2)."""
    x = x[np.isfinite(x)]
    if x.size < 2:
        return (float(x.mean()) if x.size else math.nan), math.nan, float(x.size)
    half = float(st.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return float(x.mean()), half, float(x.size)


def welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Mean of a − mean of b and the half-width of its 95 % Welch interval."""
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        return math.nan, math.nan
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    if se == 0.0:
        return float(a.mean() - b.mean()), 0.0
    dof = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    return float(a.mean() - b.mean()), float(st.t.ppf(0.975, dof) * se)


def _pm(m: float, h: float) -> str:
    return "n/a" if not math.isfinite(m) else f"{fmt(m)} ± {fmt(h)}" if math.isfinite(h) \
        else fmt(m)


def models_section(rows: list[dict[str, str]], level: int = 2) -> tuple[str, dict]:
    """The Markdown section and its figures: ``{(world, metric): (diff, half)}``."""
    ok = [r for r in rows if r["status"] == "ok"]
    by: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
    for r in ok:
        by[(r["vary.ideal"], r["strategy"])].append(r)
    h = "#" * level
    head = "| world | runs (ACS, SCS) | " + " | ".join(
        f"{t}: ACS | SCS | ACS − SCS" for _, t in METRICS) + " |"
    lines = [f"{h} What each model moves", "",
             "Means over the seeds with 95 % confidence intervals (Student's t; the difference "
             "with Welch's interval); a difference whose interval excludes 0 is marked *.", "",
             head, "|" + "---|" * (2 + 3 * len(METRICS))]
    diffs: dict = {}
    for key, name in WORLDS:
        a, s = by.get((key, "acs"), []), by.get((key, "scs"), [])
        if not a and not s:
            continue
        cells = [name, f"{len(a)}, {len(s)}"]
        for metric, _ in METRICS:
            xa, xs = values(a, metric), values(s, metric)
            ma, ha, _ = mean_ci(xa)
            ms, hs, _ = mean_ci(xs)
            d, hd = welch(xa, xs)
            diffs[(key, metric)] = (d, hd)
            star = "*" if math.isfinite(hd) and abs(d) > hd else ""
            cells += [_pm(ma, ha), _pm(ms, hs), _pm(d, hd) + star]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"{h}# How far each idealisation moves ACS − SCS", "",
              "The shift of the ACS − SCS difference when one model is idealised (ideal minus "
              "real), and its share of the three shifts' absolute sum:", "",
              "| metric | " + " | ".join(n for _, n in WORLDS[1:4]) + " | all ideal |",
              "|---|" + "---|" * 4]
    for metric, title in METRICS:
        real = diffs.get(("false", metric), (math.nan, math.nan))[0]
        shifts = [diffs.get((k, metric), (math.nan, math.nan))[0] - real
                  for k, _ in WORLDS[1:4]]
        total = sum(abs(x) for x in shifts if math.isfinite(x))
        cells = [title]
        for x in shifts:
            share = f" ({100 * abs(x) / total:.0f} %)" if total > 0 and math.isfinite(x) else ""
            cells.append(f"{fmt(x)}{share}" if math.isfinite(x) else "n/a")
        alli = diffs.get(("true", metric), (math.nan, math.nan))[0] - real
        cells.append(fmt(alli) if math.isfinite(alli) else "n/a")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n", diffs
