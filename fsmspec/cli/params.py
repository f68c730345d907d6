"""`--set NAME=VALUE` and `--set NAME=LO..HI[:STEP]`: the parameter values a command checks.

Several `--set` options combine: every combination of their values is one run of a sweep
(`fsmspec check` prints one verdict table, as for `--vehicles 2..6`).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Sequence

from fsmspec.cli.args import MAX_SIZES, usage_error

HINT = "e.g. --set T=15, --set T=5..20:5, --set K=1,2,4"
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _number(text: str, item: str) -> int | float:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        raise usage_error("--set", f"expected a number in '{item}', got '{text}'", HINT
                          ) from None
    if value != value or value in (float("inf"), -float("inf")):
        raise usage_error("--set", f"expected a finite number in '{item}', got '{text}'", HINT)
    return value


def set_values(item: str) -> tuple[str, list[int | float]]:
    """One `--set` option: the parameter's name and the values it takes, in order."""
    name, eq, text = item.partition("=")
    name, text = name.strip(), text.strip()
    if not eq or not _NAME.match(name) or not text:
        raise usage_error("--set", f"expected NAME=VALUE or NAME=LO..HI[:STEP], got '{item}'",
                          HINT)
    if ".." not in text:
        return name, list(dict.fromkeys(_number(x.strip(), item) for x in text.split(",")))
    span, _, step_text = text.partition(":")
    lo_text, _, hi_text = span.partition("..")
    lo, hi = _number(lo_text.strip(), item), _number(hi_text.strip(), item)
    step = _number(step_text.strip(), item) if step_text else 1
    if not step > 0:
        raise usage_error("--set", f"the step of '{item}' must be positive, got {step:g}")
    if lo > hi:
        raise usage_error("--set", f"the range '{item}' is empty: LO ({lo:g}) is greater "
                          f"than HI ({hi:g})")
    count = int((hi - lo) / step + 1e-9) + 1
    if count > MAX_SIZES:
        raise usage_error("--set", f"the range '{item}' holds {count:,} values; a sweep checks "
                          f"at most {MAX_SIZES:,}")
    exact = all(isinstance(v, int) for v in (lo, hi, step))
    return name, [lo + k * step if exact else round(lo + k * step, 12) for k in range(count)]


def set_combinations(items: Sequence[str] | None) -> list[dict[str, int | float]]:
    """Every combination of the values of the `--set` options (one empty one without them);
    a name given twice is a usage error."""
    names: list[str] = []
    values: list[list[int | float]] = []
    for item in items or ():
        name, vs = set_values(item)
        if name in names:
            raise usage_error("--set", f"parameter '{name}' is set twice",
                              "give its values in one --set, e.g. --set T=5,10,20")
        names.append(name)
        values.append(vs)
    combos = [dict(zip(names, c, strict=True)) for c in itertools.product(*values)]
    if len(combos) > MAX_SIZES:
        raise usage_error("--set", f"the --set options make {len(combos):,} combinations; a "
                          f"sweep checks at most {MAX_SIZES:,}")
    return combos


def one_value_each(items: Sequence[str] | None) -> dict[str, int | float]:
    """The `--set` options of a command that runs once (`hybrid simulate`): one value each."""
    combos = set_combinations(items)
    if len(combos) > 1:
        raise usage_error("--set", "a simulation runs one value of each parameter",
                          "sweep values with a sweep file (hybrid sweep)")
    return combos[0]


def params_label(values: dict[str, int | float]) -> str:
    """`T=15 K=2`: a run's parameter values as the tables show them."""
    return " ".join(f"{k}={v:g}" for k, v in values.items())
