"""animation.html of a run folder: what it embeds, --no-animation, and the page itself in
headless Chromium (no JavaScript error, the timeline stepped by `#t=`, two times drawn
differently). Chromium's tests skip where it is missing (CI requires it, `.ci/run`)."""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import hybrid.run.animation
from hybrid.cli import main
from hybrid.run.animation import MAX_NUMBERS, animation_data, frame_numbers
from hybrid.run.simulate import simulate
from hybrid.scenario.loader import load_scenario
from tests.tools import needs

SECONDS = 60


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example, 60 s, written by `hybrid simulate`."""
    out = tmp_path_factory.mktemp("anim") / "run"
    assert main(["simulate", "example", "--duration", str(SECONDS), "--no-plots",
                 "--out", str(out)]) == 0
    return out


def test_the_page_is_self_contained_and_within_its_budget(run: Path) -> None:
    text = (run / "animation.html").read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)  # nothing fetched
    assert "/*RUN_DATA*/" not in text  # the data is in it
    res = simulate(load_scenario("example").with_overrides(duration=SECONDS))
    data = animation_data(res)
    assert len(data["t"]) * frame_numbers(res) <= MAX_NUMBERS
    assert len(data["err"][0]) == 2 * len(data["edges"]) == len(data["pairs"])
    assert data["t"][-1] == SECONDS and len(data["events"]) == len(res.applied)
    assert data["links"] and data["holders"] and data["packets"]  # an exchange happened
    assert all(t0 <= t1 for t0, t1, _, _ in data["links"])


def test_no_animation_skips_it_and_removes_an_old_one(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    shutil.copytree(run, out)
    assert main(["simulate", "example", "--duration", "2", "--no-plots", "--no-animation",
                 "--out", str(out)]) == 0
    assert not (out / "animation.html").exists() and (out / "metrics.json").is_file()


def test_a_budget_decimates_a_long_run(monkeypatch: pytest.MonkeyPatch) -> None:
    res = simulate(load_scenario("example").with_overrides(duration=SECONDS))
    monkeypatch.setattr(hybrid.run.animation, "MAX_NUMBERS", 5_000)
    data = animation_data(res)
    assert len(data["t"]) < len(res.t) and len(data["t"]) * frame_numbers(res) <= 5_000
    assert data["t"][-1] == pytest.approx(float(res.t[-1]))  # the last sample is kept
    assert all(len(row) == len(data["names"]) for row in data["x"])


# ---- in a browser ---------------------------------------------------------------------------
browser = needs("chromium", reason="the animation's browser test needs Debian's chromium")


def chromium(tmp: Path, url: str, *args: str) -> str:
    """Run headless Chromium on ``url``; its stdout (the DOM with --dump-dom)."""
    done = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         f"--user-data-dir={tmp / 'profile'}", "--window-size=1100,900",
         "--virtual-time-budget=3000", *args, url],
        capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def status(dom: str) -> tuple[dict[str, str], str]:
    """The #status element's data attributes and text."""
    m = re.search(r'<div id="status"([^>]*)>([^<]*)</div>', dom)
    assert m, dom[-2000:]
    attrs = dict(re.findall(r'data-(\w+)="([^"]*)"', m.group(1)))
    return attrs, html.unescape(m.group(2))


def states_at(run: Path, t: float) -> dict[str, str]:
    """Every machine's control state at t, from events.jsonl (independently of the page)."""
    states = {}
    for line in (run / "events.jsonl").read_text(encoding="utf-8").splitlines():
        e = json.loads(line)
        if e.get("to") is not None and e["t"] <= t:  # a move (not a loss nor envelope)
            states[e["machine"]] = e["to"]
    return states


@browser
@pytest.mark.parametrize("t", [5.0, 40.0])
def test_the_page_runs_and_shows_the_time_asked(run: Path, tmp_path: Path, t: float) -> None:
    dom = chromium(tmp_path, f"{(run / 'animation.html').as_uri()}#t={t:g}", "--dump-dom")
    attrs, text = status(dom)
    assert attrs["errors"] == "0" and attrs["state"] == "ready", text
    assert float(attrs["t"]) == t
    events = [json.loads(ln) for ln in (run / "events.jsonl").read_text("utf-8").splitlines()]
    ticks = re.findall(r'<button class="tick', dom)  # one per protocol step
    assert len(ticks) == len({e["step"] for e in events if e["step"] is not None}) > 0
    shown = dict(part.split("=", 1) for part in text.split()[3:])
    for machine, state in states_at(run, t).items():
        assert shown[machine] == state


@browser
def test_two_times_are_drawn_differently(run: Path, tmp_path: Path) -> None:
    shots = []
    for t in (5, 40):
        png = tmp_path / f"t{t}.png"
        chromium(tmp_path, f"{(run / 'animation.html').as_uri()}#t={t}", f"--screenshot={png}")
        shots.append(imread(png)[40:600, 10:780, :3])  # the map
    changed = np.any(np.abs(shots[0] - shots[1]) > 0.1, axis=2).mean()
    assert changed > 0.002  # the vehicles moved (and their cones, trails, labels)


@browser
def test_a_script_error_is_reported_by_the_page(run: Path, tmp_path: Path) -> None:
    """The check above can fail: a page whose data lacks the vehicle names reports it."""
    page = tmp_path / "broken.html"
    page.write_text((run / "animation.html").read_text(encoding="utf-8").replace(
        '"names":', '"no_names":', 1), encoding="utf-8")
    attrs, text = status(chromium(tmp_path, page.as_uri() + "#t=5", "--dump-dom"))
    assert attrs["errors"] == "1" and text.startswith("error:")


@browser
def test_a_run_stopped_at_its_start_still_opens(tmp_path: Path) -> None:
    """Regression: a run the monitor stopped before its first sample wrote no page (numpy
    could not shape zero samples) and a page without frames would fail in the browser."""
    out = tmp_path / "run"
    protocol = Path(__file__).resolve().parents[2] / "docs" / "examples" / "counter.yaml"
    assert main(["simulate", "example", "--duration", "3", "--no-plots", "--protocol",
                 str(protocol), "--out", str(out)]) == 1
    attrs, text = status(chromium(tmp_path, (out / "animation.html").as_uri(), "--dump-dom"))
    assert attrs["errors"] == "0" and attrs["state"] == "ready", text


@browser
def test_clicking_an_event_tick_jumps_to_it(run: Path, tmp_path: Path) -> None:
    """A click on a protocol step's tick pauses and shows that step's time (a script added to
    a copy of the page clicks the fifth tick once the page has started)."""
    page = tmp_path / "click.html"
    text = (run / "animation.html").read_text(encoding="utf-8")
    click = ("<script>window.addEventListener('load', () => "
             "document.querySelectorAll('.tick')[4].click());</script>")
    page.write_text(text.replace("</body>", click + "</body>", 1), encoding="utf-8")
    dom = chromium(tmp_path, page.as_uri() + "#t=0&play=1", "--dump-dom")
    attrs, shown = status(dom)
    ticks = re.findall(r'<button class="tick[^"]*"[^>]*data-t="([^"]+)"', dom)
    assert attrs["errors"] == "0" and attrs["state"] == "ready", shown
    assert float(attrs["t"]) == pytest.approx(float(ticks[4]), abs=0.005) and float(ticks[4]) > 0


@browser
def test_play_advances_the_time(run: Path, tmp_path: Path) -> None:
    """`#play=1&speed=20`: the page plays; after the virtual time budget it has moved on."""
    dom = chromium(tmp_path, f"{(run / 'animation.html').as_uri()}#t=10&play=1&speed=20",
                   "--dump-dom")
    attrs, shown = status(dom)
    assert attrs["errors"] == "0" and attrs["state"] == "playing", shown
    assert float(attrs["t"]) > 10.0
