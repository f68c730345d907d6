"""Every number of a scenario, a sweep and the command line is bounded before any arithmetic
(`hybrid.scenario.fields.out_of_bounds`): 1e308, -1e308, nan and inf in any numeric field are
located errors and exit 2, never an OverflowError; 2**64 is exit 2 too. The fields are those
the readers read as numbers (`numeric_keys`), so a field added later is covered too."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml

from hybrid.cli import main
from hybrid.scenario.loader import DATA, numeric_keys
from hybrid.sweeps.spec import numeric_keys as sweep_numeric_keys

ROOT = Path(__file__).resolve().parents[2]
HOSTILE = [1e308, -1e308, math.nan, math.inf, 2**64]
INDEX = re.compile(r"\[(\d+)\]")


def put(doc: Any, key: str, value: Any) -> None:
    """Set dotted ``key`` (``a.b[0].c``) in the plain YAML document ``doc``."""
    parts = [int(p) if p.isdigit() else p for p in INDEX.sub(r".\1", key).split(".")]
    for p in parts[:-1]:
        doc = doc[p] if isinstance(p, int) else doc.setdefault(p, {})
    if isinstance(parts[-1], str) and not isinstance(doc, dict):
        raise AssertionError(f"{key}: not a mapping in the file")
    doc[parts[-1]] = value


@pytest.mark.parametrize("name", ["example", "line10"])
@pytest.mark.parametrize("value", HOSTILE, ids=str)
def test_every_scenario_number_is_bounded(tmp_path: Path, capsys, name: str,
                                          value: float) -> None:
    keys = numeric_keys(name)
    assert {"duration", "acoustic.backoff", "output.sample_every", "seed"} <= set(keys)
    doc = yaml.safe_load((DATA / f"{name}.scenario.yaml").read_text(encoding="utf-8"))
    doc["protocol"] = str(DATA / f"{doc['protocol']}.yaml")
    doc.setdefault("output", {})
    for key in keys:
        put(doc, key, value)
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and not out.exists()
    if value != 2**64:  # a large integer, a seed or a size; the float fields report their ranges
        missing = [k for k in keys if f"(at {k})" not in err]
        assert not missing, err


@pytest.mark.parametrize("value", HOSTILE, ids=str)
def test_every_sweep_number_is_bounded(tmp_path: Path, capsys, value: float) -> None:
    design = ROOT / "examples/sweeps/design.yaml"
    keys = sweep_numeric_keys(design)
    assert {"samples", "sample_seed", "vary.seed.from", "timeouts.Wait"} <= set(keys)
    doc = yaml.safe_load(design.read_text(encoding="utf-8"))
    doc["base"] = "example"
    for key in keys:
        if key.startswith("timeouts."):
            doc["vary"][key] = [value]
        else:
            put(doc, key, value)
    doc["set"]["duration"] = value  # a scenario number reached through the sweep
    f = tmp_path / "design.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if value != 2**64:
        missing = [k for k in keys if f"(at {k})" not in err and not k.startswith("timeouts.")]
        assert not missing, err


@pytest.mark.parametrize("value", [1e308, -1e308, math.inf])
def test_sweep_vary_duration_is_bounded(tmp_path: Path, capsys, value: float) -> None:
    f = tmp_path / "d.yaml"
    f.write_text(f"base: example\nvary: {{duration: [3, {value!r}]}}\n".replace("inf", ".inf"),
                 encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "(at duration)" in err and "Traceback" not in err


@pytest.mark.parametrize("args", [["--duration", "1e308"], ["--duration=-1e308"],
                                  ["--duration", "nan"], ["--duration", "inf"]])
def test_command_line_numbers_are_bounded(tmp_path: Path, capsys, args: list[str]) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "example", "--no-plots", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert f"(at {args[0].split('=')[0]})" in err and "Traceback" not in err and not out.exists()


def test_a_step_too_small_to_count_is_located(tmp_path: Path, capsys) -> None:
    """Regression: step 1e-308 made 600 s an infinite number of steps (OverflowError)."""
    f = tmp_path / "s.yaml"
    f.write_text((DATA / "example.scenario.yaml").read_text(encoding="utf-8").replace(
        "step: 0.01", "step: 1e-308").replace("protocol: acs", f"protocol: {DATA / 'acs.yaml'}"),
        encoding="utf-8")
    assert main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "o")]) == 2
    assert "error: 1e-308 is out of range [1e-06, 1] (at step)" in capsys.readouterr().err
