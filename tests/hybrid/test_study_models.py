"""The study's model section (tools.study_models): intervals, differences and shifts computed
from a results table's rows, checked against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from tools.study_models import mean_ci, models_section, welch


def _rows(world: str, strategy: str, errors: list[float]) -> list[dict[str, str]]:
    return [{"status": "ok", "vary.ideal": world, "strategy": strategy,
             "along_path_error_m.rms": repr(e), "acoustic_messages": "10",
             "optical_messages": "2", "total_search_time_s": "50.0"} for e in errors]


def test_mean_interval_is_students_t() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0])
    m, h, n = mean_ci(x)
    assert (m, n) == (2.5, 4.0)
    assert h == pytest.approx(stats.t.ppf(0.975, 3) * x.std(ddof=1) / 2.0)
    assert math.isnan(mean_ci(np.array([1.0]))[1])


def test_welch_interval_matches_scipy() -> None:
    a, b = np.array([1.0, 1.5, 2.0, 2.5]), np.array([3.0, 3.2, 2.9, 4.1, 3.3])
    d, h = welch(a, b)
    res = stats.ttest_ind(a, b, equal_var=False)
    lo, hi = res.confidence_interval(0.95)
    assert d == pytest.approx(a.mean() - b.mean())
    assert (d - h, d + h) == (pytest.approx(lo), pytest.approx(hi))


def test_shifts_and_shares_from_the_worlds() -> None:
    """ACS − SCS is −1 in the real world, −0.5 with an ideal channel, −1 with ideal thrusters
    and −2 with ideal navigation: shifts +0.5, 0, −1, shares 33 %, 0 %, 67 %."""
    rows = []
    for world, gap in (("false", 1.0), ('["acoustic"]', 0.5), ('["thrusters"]', 1.0),
                       ('["navigation"]', 2.0), ("true", 0.0)):
        rows += _rows(world, "acs", [1.0, 1.2, 0.8]) + \
            _rows(world, "scs", [1.0 + gap, 1.2 + gap, 0.8 + gap])
    text, diffs = models_section(rows)
    assert diffs[("false", "along_path_error_m.rms")][0] == pytest.approx(-1.0)
    assert diffs[('["navigation"]', "along_path_error_m.rms")][0] == pytest.approx(-2.0)
    assert "| formation error [m] | 0.5 (33 %) | 0 (0 %) | -1 (67 %) | 1 |" in text
    assert "| real (all models on) | 3, 3 |" in text
    assert "-1 ± " in text and "*" in text  # significant: the interval excludes 0
