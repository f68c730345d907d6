"""Envelope files (`fsmspec check --time discrete --envelope FILE`, docs/language.md "Envelope
files"): reading with located errors, the outward rounding, and checks under the bounds through
the CLI and `fsmspec.check(..., envelope=)`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fsmspec import SpecError, apply_envelope, check, declared_envelope, load_protocol
from fsmspec.cli.main import main
from fsmspec.lang.envelope import TimingEnvelope, envelope_text, parse_envelope_text

ROOT = Path(__file__).resolve().parents[2]
ACS = ROOT / "examples" / "protocols" / "acs.yaml"

GOOD = """\
format: fsmspec-envelope
version: 1
protocol: acs
tick_s: 5
latency_s: 2.5
inputs:
  aligned: [0, 24.3]
"""


def write(tmp_path: Path, text: str, name: str = "env.yaml") -> str:
    (tmp_path / name).write_text(text, encoding="utf-8")
    return str(tmp_path / name)


def test_declared_envelope_is_what_the_timed_model_assumes():
    p = load_protocol(ACS)
    env = declared_envelope(p)
    assert env is not None
    assert (env.tick, env.latency, env.delays) == (5.0, 5.0, (("aligned", 5.0, 15.0),))


def test_a_good_file_is_read_and_applied_rounded_outward(tmp_path):
    p = load_protocol(ACS)
    env = parse_envelope_text(GOOD, p, "env.yaml")
    assert env.delay("aligned") == (0.0, 24.3) and env.latency == 2.5
    q = apply_envelope(p, env)
    assert [(d.name, d.lo, d.hi) for d in q.delays] == [("aligned", 0.0, 25.0)]
    assert q.delays[0].loc == p.delays[0].loc  # errors still point at the protocol file


@given(st.floats(0, 200), st.floats(0, 200))
def test_rounding_only_widens_and_lands_on_whole_ticks(a, b):
    p = load_protocol(ACS)
    lo, hi = min(a, b), max(a, b)
    q = apply_envelope(p, TimingEnvelope("acs", 5.0, (("aligned", lo, hi),)))
    d = q.delays[0]
    assert d.lo <= lo + 1e-9 and d.hi >= hi - 1e-9
    assert d.lo % 5 == 0 and d.hi % 5 == 0 and d.hi - hi < 5 and lo - d.lo < 5


def test_an_unbounded_input_loses_its_delay():
    p = load_protocol(ACS)
    q = apply_envelope(p, TimingEnvelope("acs", 5.0, (("aligned", 0.0, None),)))
    assert q.delays == ()
    far = apply_envelope(p, TimingEnvelope("acs", 5.0, (("aligned", 0.0, 1e300),)))
    assert far.delays == ()  # beyond the clocks: unbounded, never a delay of 0 ticks


def test_the_written_document_reads_back():
    p = load_protocol(ACS)
    text = envelope_text(p, {"aligned": (0.0, 12.5)}, 3.25, {"scenario": "x"}, "a comment")
    env = parse_envelope_text(text, p)
    assert text.startswith("# a comment\n")
    assert env.delay("aligned") == (0.0, 12.5) and env.latency == 3.25


def test_check_api_under_an_envelope_gives_the_verdict_of_those_bounds(tmp_path):
    assert check(ACS, "ring", vehicles=2, time="discrete").verdict == "holds"
    late = check(ACS, "ring", vehicles=2, time="discrete", envelope=write(tmp_path, GOOD))
    assert late.verdict == "violated" and late.kind == "livelock"  # Serve's 20 s runs out
    quick = GOOD.replace("[0, 24.3]", "[0, 4.6]")
    assert check(ACS, "ring", vehicles=2, time="discrete",
                 envelope=write(tmp_path, quick)).verdict == "holds"


def test_a_latency_beyond_the_tick_makes_a_proof_inconclusive(tmp_path):
    slow = GOOD.replace("[0, 24.3]", "[0, 4.6]").replace("latency_s: 2.5", "latency_s: 8.8")
    res = check(ACS, "ring", vehicles=2, time="discrete", envelope=write(tmp_path, slow),
                properties="deadlock")
    assert res.reports[0].verdict == "holds"
    assert res.verdict == "inconclusive" and res.exit_code == 3
    assert "latency 8.8 s is longer than the tick 5 s" in res.envelope_breach


def test_cli_envelope_checks_under_the_file(tmp_path, capsys):
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q"]) == 0
    capsys.readouterr()
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q",
                 "--envelope", write(tmp_path, GOOD)]) == 1
    said = capsys.readouterr()
    assert "LIVELOCK" in said.out and "aligned 0-25 s" in said.err
    slow = GOOD.replace("[0, 24.3]", "[0, 4.6]").replace("latency_s: 2.5", "latency_s: 8.8")
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "-q", "-p", "deadlock",
                 "--envelope", write(tmp_path, slow)]) == 3
    said = capsys.readouterr()
    assert "HOLDS" in said.out and "verdict under the envelope: INCONCLUSIVE" in said.out
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "-p", "deadlock",
                 "--json", "--envelope", write(tmp_path, slow)]) == 3
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "inconclusive" and "latency" in doc["envelope"]["breach"]


def test_cli_envelope_needs_discrete_time(tmp_path, capsys):
    assert main(["check", str(ACS), "-n", "2", "--envelope", write(tmp_path, GOOD)]) == 2
    err = capsys.readouterr().err
    assert "--envelope bounds the discrete-time model" in err and "--time discrete" in err


BAD = [
    ("version: 1\n", "version: 2\n", "env.yaml:2:10: error: expected version: 1, got 2"),
    ("aligned: [0, 24.3]", "alinged: [0, 24.3]",
     "env.yaml:7:3: error: protocol 'acs' has no input 'alinged' (at inputs.alinged); "
     "did you mean 'aligned'?"),
    ("aligned: [0, 24.3]", "aligned: [-1, 24.3]", "env.yaml:7:13: error: expected [MIN, MAX]"),
    ("aligned: [0, 24.3]", "aligned: [10, 2]", "env.yaml:7:17: error: expected MAX >= MIN"),
    ("aligned: [0, 24.3]", "aligned: 7", "env.yaml:7:12: error: expected [MIN, MAX]"),
    ("protocol: acs\n", "protocol: scs\n", "env.yaml:3:11: error: expected protocol: acs"),
    ("format: fsmspec-envelope\n", "", "env.yaml:1:1: error: missing key 'format'"),
    ("tick_s: 5\n", "tick_s: 1\n", "env.yaml:4:9: error: expected the protocol's tick 5"),
    ("latency_s: 2.5\n", "latency_s: -2\n", "env.yaml:5:12: error: expected a number"),
    ("tick_s: 5\n", "tick_s: 5\nbounds: 3\n", "env.yaml:5:1: error: unknown key 'bounds'"),
    ("inputs:\n", "inputs: [\n", "env.yaml:8:1: error: YAML syntax error"),
    # a bound beyond the clocks was taken as 0 ticks: aligned urgent at once, a false proof
    ("aligned: [0, 24.3]", "aligned: [0, 1e300]",
     "env.yaml:7:16: error: 1e+300 s is more than 2,147,483,648 ticks"),
]


@pytest.mark.parametrize(("old", "new", "said"), BAD)
def test_bad_envelope_files_are_located_errors(tmp_path, capsys, old, new, said):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "--envelope", path]) == 2
    err = capsys.readouterr().err
    assert said in err.replace(str(tmp_path) + "/", ""), err
    assert "Traceback" not in err
    with pytest.raises(SpecError):
        check(ACS, "ring", vehicles=2, time="discrete", envelope=path)


def test_a_missing_envelope_file_is_an_error(tmp_path, capsys):
    assert main(["check", str(ACS), "-n", "2", "--time", "discrete", "--envelope",
                 str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml" in capsys.readouterr().err
