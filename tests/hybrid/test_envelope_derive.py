"""`hybrid envelope` and `derive_envelope` (docs/scenarios.md, docs/model.md §8.2): the bounds a
scenario's physics gives its protocol, written as an envelope file that `fsmspec check
--envelope` proves the protocol under."""

from __future__ import annotations

import math
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from fsmspec import check, load_envelope
from fsmspec.cli.main import main as fsmspec_main
from hybrid import derive_envelope, load_scenario
from hybrid.cli import main

ROOT = Path(__file__).resolve().parents[2]
ACS = ROOT / "hybrid" / "data" / "acs.yaml"
TIGHT = ROOT / "examples" / "scenarios" / "tight.scenario.yaml"
SLOW = ROOT / "examples" / "scenarios" / "slow_modem.scenario.yaml"


def test_the_example_envelope_is_derived_written_and_read_back(tmp_path, capsys):
    out = tmp_path / "example.env.yaml"
    assert main(["envelope", "example", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    assert "input aligned" in said and "acoustic latency" in said and "timeout link.Search" in said
    assert "verdict: OUTSIDE" in said and f"envelope file: {out}" in said
    sc = load_scenario("example")
    env = load_envelope(out, sc.protocol())
    # latency: back-off cap 8 s + packet 512 bit / 640 bit/s + largest spread / c
    spread = 10 + max(0.02 * 110, 4 - -3) * 17 / 12  # offsets -5..5, starts -3..4, arc ratio
    assert math.isclose(env.latency, 8 + 0.8 + spread / 1500, rel_tol=1e-5)
    # aligned: half a turn at 90 deg/s + (9 beam positions + 1) dwells of 400/90 s
    lo, hi = env.delay("aligned")
    assert lo == 0 and math.isclose(hi, 2 + 10 * 400 / 90, rel_tol=1e-5)


def test_the_example_under_its_envelope_is_not_proved(tmp_path, capsys):
    out = tmp_path / "example.env.yaml"
    assert main(["envelope", "example", "-o", str(out)]) == 0
    capsys.readouterr()
    code = fsmspec_main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q", "-p",
                         "deadlock", "--envelope", str(out)])
    said = capsys.readouterr()
    assert code == 3 and "latency 8.81" in said.out  # a message may outlast the 5 s tick


def test_physics_inside_the_tick_is_proved_under_its_envelope(tmp_path, capsys):
    derived = derive_envelope(load_scenario(TIGHT))
    rows = {r.what: r for r in derived.rows}
    assert rows["acoustic latency"].ok and rows["timeout link.Search"].ok
    assert not rows["input aligned"].ok  # a search may align at once: earlier than 5 s
    assert derived.delays["aligned"][1] < 15
    res = check(ACS, "ring", vehicles=2, time="discrete", envelope=derived.envelope())
    assert res.verdict == "holds" and res.envelope_breach == ""


def test_a_slow_modem_breaks_the_declared_delay_and_the_check_says_so(tmp_path, capsys):
    out = tmp_path / "slow.env.yaml"
    assert main(["envelope", str(SLOW), "-o", str(out)]) == 0
    said = capsys.readouterr().out
    line = next(x for x in said.splitlines() if "input aligned" in x)
    assert "OUT" in line and "timeout link.Search" in said.split("verdict:")[1]
    assert fsmspec_main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q"]) == 0
    capsys.readouterr()
    assert fsmspec_main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q",
                         "--envelope", str(out)]) == 1
    assert "LIVELOCK" in capsys.readouterr().out  # Serve's timer runs out before the search


def test_the_search_bound_grows_as_the_modem_turns_slower(tmp_path):
    his = []
    for rate in (180, 90, 45, 30):
        path = tmp_path / f"r{rate}.scenario.yaml"
        path.write_text(TIGHT.read_text(encoding="utf-8").replace(
            "rotation_rate_deg: 180", f"rotation_rate_deg: {rate}"), encoding="utf-8")
        his.append(derive_envelope(load_scenario(path)).delays["aligned"][1])
    assert his == sorted(his) and his[0] < his[-1]
    assert math.isclose(his[0], 1 + 4 * 160 / 180)  # half a turn + (3 positions + 1) dwells


def test_a_pointing_error_beyond_the_sweep_is_unbounded(tmp_path, capsys):
    text = TIGHT.read_text(encoding="utf-8").replace("th: 0.005", "th: 0.2")
    path = tmp_path / "loose.scenario.yaml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "loose.env.yaml"
    assert main(["envelope", str(path), "-o", str(out)]) == 0
    assert "0.0–∞ s" in capsys.readouterr().out
    sc = load_scenario(path)
    assert load_envelope(out, sc.protocol()).delay("aligned") == (0.0, None)


def test_an_untimed_protocol_has_no_envelope(tmp_path, capsys):
    text = ACS.read_text(encoding="utf-8").replace("time: {tick: 5}\n", "").replace(
        "{name: aligned, delay: [5, 15]}", "aligned")
    (tmp_path / "acs_untimed.yaml").write_text(text, encoding="utf-8")
    code = main(["envelope", "example", "--protocol", str(tmp_path / "acs_untimed.yaml")])
    assert code == 2 and "declares no 'time:' section" in capsys.readouterr().err


def test_the_output_must_not_be_an_input(capsys):
    assert main(["envelope", "example", "-o", str(ACS)]) == 2
    assert "input file" in capsys.readouterr().err


def test_an_unwritable_envelope_file_is_exit_3(tmp_path, capsys):
    assert main(["envelope", "example", "-o", str(tmp_path / "no" / "such" / "e.yaml")]) == 3
    assert "cannot write" in capsys.readouterr().err
    assert main(["envelope", "example", "-o", str(tmp_path) + "/"]) == 2


def test_the_shipped_envelope_files_are_what_hybrid_envelope_writes(tmp_path, capsys):
    for name in ("tight", "slow_modem"):
        out = tmp_path / f"{name}.envelope.yaml"
        assert main(["envelope", str(ROOT / "examples" / "scenarios" /
                                     f"{name}.scenario.yaml"), "-o", str(out)]) == 0
        shipped = ROOT / "examples" / "scenarios" / f"{name}.envelope.yaml"
        assert out.read_text(encoding="utf-8") == shipped.read_text(encoding="utf-8"), name


def test_the_scenarios_page_shows_what_hybrid_envelope_prints(tmp_path, capsys, monkeypatch):
    page = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    shown = page.split("$ hybrid envelope example -o example.envelope.yaml\n")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    assert main(["envelope", "example", "-o", "example.envelope.yaml"]) == 0
    assert capsys.readouterr().out == shown


@settings(max_examples=15, deadline=None)
@given(th=st.floats(0.001, 0.05), rate=st.floats(20, 360), factor=st.floats(1.0, 3.0))
def test_a_slower_modem_or_a_looser_threshold_never_shortens_the_search(tmp_path_factory, th,
                                                                        rate, factor):
    """Worse physics never derives a shorter worst-case search (None: unbounded)."""
    folder = tmp_path_factory.mktemp("mono")

    def hi(th: float, rate: float) -> float:
        path = folder / "s.scenario.yaml"
        path.write_text(TIGHT.read_text(encoding="utf-8").replace("th: 0.005", f"th: {th}")
                        .replace("rotation_rate_deg: 180", f"rotation_rate_deg: {rate}"),
                        encoding="utf-8")
        bound = derive_envelope(load_scenario(path)).delays["aligned"][1]
        return math.inf if bound is None else bound

    base = hi(th, rate)
    assert hi(th * factor, rate) >= base - 1e-9
    assert hi(th, rate / factor) >= base - 1e-9
