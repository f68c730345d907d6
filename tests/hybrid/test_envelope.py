"""The envelope monitor: every run says whether it stayed inside the timing that
`fsmspec check --time discrete` verified (docs/model.md §8.1), through the public API."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from hybrid.cli import main
from hybrid.run.outputs import event_records, metrics
from hybrid.run.simulate import simulate
from hybrid.scenario.loader import load_scenario

DATA = Path(__file__).resolve().parents[2] / "hybrid" / "data"


def scenario_file(tmp_path: Path, protocol: str = "acs", duration: int = 200,
                  rotation: float = 90) -> Path:
    """The example scenario with another protocol, duration or optical rotation rate."""
    text = (DATA / "example.scenario.yaml").read_text(encoding="utf-8")
    text = text.replace("protocol: acs\n", f"protocol: {protocol}\n")
    text = text.replace("duration: 600\n", f"duration: {duration}\n")
    text = text.replace("rotation_rate_deg: 90", f"rotation_rate_deg: {rotation}")
    path = tmp_path / "variant.scenario.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def acs_variant(tmp_path: Path, name: str, old: str, new: str) -> str:
    text = (DATA / "acs.yaml").read_text(encoding="utf-8")
    assert old in text
    (tmp_path / name).write_text(text.replace(old, new), encoding="utf-8")
    return name


def envelope_of(path: Path) -> tuple[dict, list[dict]]:
    res = simulate(load_scenario(path))
    env = metrics(res)["envelope"]
    return env, [r for r in event_records(res) if r["trigger"] == "envelope"]


def test_the_example_reports_its_envelope_consistently(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "example", "--no-plots", "--out", str(out)]) == 0
    env = json.loads((out / "metrics.json").read_text())["envelope"]
    records = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    outside = [r for r in records if r["trigger"] == "envelope"]
    assert env["tick_s"] == 5.0 and env["delays_s"] == {"aligned": [5.0, 15.0]}
    assert env["held"] is (not outside)
    assert dict(Counter(r["kind"] for r in outside)) == env["violations"]
    for r in outside:
        bound = r["bound_s"]
        assert r["observed_s"] < bound if r["kind"].endswith("early") else \
            r["observed_s"] > bound
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "envelope:" in ln)
    assert ("inside the verified timing" in line) is env["held"]


def test_a_slow_optical_search_breaks_the_declared_aligned_delay(tmp_path: Path) -> None:
    env, outside = envelope_of(scenario_file(tmp_path, rotation=5))
    assert env["held"] is False
    assert env["by_input"]["aligned"]["late"] >= 1
    late = [r for r in outside if r["kind"] == "input_late"]
    assert late and all(r["input"] == "aligned" and r["observed_s"] > 15.0 and
                        r["bound_s"] == 15.0 for r in late)


def test_a_generous_declared_timing_holds(tmp_path: Path) -> None:
    acs_variant(tmp_path, "acs_generous.yaml", "time: {tick: 5}\n"
                "inputs: [threshold, {name: aligned, delay: [5, 15]}]",
                "time: {tick: 10}\ninputs: [threshold, {name: aligned, delay: [0, 20]}]")
    env, outside = envelope_of(scenario_file(tmp_path, protocol="acs_generous.yaml"))
    assert (env["held"], env["violations"], outside) == (True, {}, [])


def test_an_untimed_protocol_has_nothing_to_compare(tmp_path: Path, capsys) -> None:
    acs_variant(tmp_path, "acs_untimed.yaml", "time: {tick: 5}\n"
                "inputs: [threshold, {name: aligned, delay: [5, 15]}]",
                "inputs: [threshold, aligned]")
    path = scenario_file(tmp_path, protocol="acs_untimed.yaml", duration=60)
    env, outside = envelope_of(path)
    assert env["held"] is None and env["reason"] and outside == []
    assert main(["simulate", str(path), "--no-plots", "--out", str(tmp_path / "run")]) == 0
    assert "envelope: not checked" in capsys.readouterr().out
