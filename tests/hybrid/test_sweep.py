"""Sweep files: grid and random expansion, overrides of any scenario key, located errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from hybrid.cli import main
from hybrid.sweeps.runner import _protocol
from hybrid.sweeps.spec import apply_timeouts, load_sweep
from textio.errors import SpecError

ROOT = Path(__file__).resolve().parents[2]


def write(tmp: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp / name
    p.write_text(text, encoding="utf-8")
    return p


def test_grid_expands_in_file_order_with_aliases(tmp_path: Path) -> None:
    sw = load_sweep(write(tmp_path, """\
sweep: g
base: example
set: {duration: 30, current: [0.1, 0.0]}
vary:
  protocol: [acs, scs]
  th: [0.01, 0.04]
  seed: {from: 3, to: 5}
"""))
    assert sw.name == "g" and sw.keys == ("protocol", "th", "seed") and len(sw.runs) == 12
    assert [r.index for r in sw.runs] == list(range(12))
    last = sw.runs[-1]
    assert dict(last.params) == {"protocol": "scs", "th": 0.04, "seed": 5}
    sc = last.scenario
    assert (sc.strategy, sc.th, sc.seed, sc.duration, sc.current) == ("scs", 0.04, 5, 30.0,
                                                                       (0.1, 0.0))
    assert sw.runs[0].scenario.strategy == "acs"  # protocol acs/scs also selects the strategy
    # the example's error metrics start at a third of the duration set here (docs/sweeps.md's
    # format example, duration 120, left them empty while the example fixed 200 s)
    assert sc.converged_after == 10.0
    assert len({r.key for r in sw.runs}) == 12


def test_team_size_aperture_topology_and_timeouts(tmp_path: Path) -> None:
    sw = load_sweep(write(tmp_path, """\
base: example
vary:
  N: [2, 5]
  aperture: [30]
  topology: [ring]
  timeouts.Wait: [4.5]
"""))
    small, big = (r.scenario for r in sw.runs)
    assert small.n == 2 and [v.offset for v in big.vehicles] == [0.0, -5.0, 5.0, -10.0, 10.0]
    assert big.graph.number_of_edges() == 5  # a ring of five
    assert abs(big.optical.aperture - 30 * 3.141592653589793 / 180) < 1e-12
    proto = _protocol(sw.runs[1].protocol_text, big.protocol_file, sw.runs[1].timeouts)
    assert proto.template("link").state("Wait").timeout == 4.5
    assert proto.template("link").state("Search").timeout == 20  # untouched
    assert apply_timeouts(proto, ()) is proto


def test_random_sample_is_fixed_by_its_seed_and_distinct(tmp_path: Path) -> None:
    text = """\
base: example
mode: random
samples: 6
sample_seed: 7
vary:
  th: {uniform: [0.005, 0.05]}
  seed: {from: 1, to: 100}
"""
    a = load_sweep(write(tmp_path, text, "a.yaml"))
    b = load_sweep(write(tmp_path, text, "b.yaml"))
    assert [r.params for r in a.runs] == [r.params for r in b.runs]
    assert len({r.params for r in a.runs}) == 6
    assert all(0.005 <= dict(r.params)["th"] <= 0.05 for r in a.runs)
    c = load_sweep(write(tmp_path, text.replace("sample_seed: 7", "sample_seed: 8"), "c.yaml"))
    assert [r.params for r in c.runs] != [r.params for r in a.runs]


def test_rerun_key_depends_on_values_not_on_order_of_runs(tmp_path: Path) -> None:
    a = load_sweep(write(tmp_path, "base: example\nvary: {seed: [1, 2]}\n", "a.yaml"))
    b = load_sweep(write(tmp_path, "base: example\nvary: {seed: [2, 1, 3]}\n", "b.yaml"))
    assert a.runs[0].key == b.runs[1].key and a.runs[1].key == b.runs[0].key


def test_rerun_key_changes_with_the_protocol_file(tmp_path: Path) -> None:
    (tmp_path / "p").mkdir()
    proto = tmp_path / "p" / "acs.yaml"
    proto.write_text((ROOT / "hybrid" / "data" / "acs.yaml").read_text(encoding="utf-8"),
                     encoding="utf-8")
    f = write(tmp_path, "base: example\nset: {protocol: p/acs.yaml}\nvary: {seed: [1]}\n")
    before = load_sweep(f).runs[0]
    assert before.scenario.protocol_file == str(proto) and before.scenario.strategy == "acs"
    proto.write_text(proto.read_text(encoding="utf-8").replace("timeout: 10", "timeout: 15"),
                     encoding="utf-8")
    assert load_sweep(f).runs[0].key != before.key


BAD = [
    ("base: example\nvray: {th: [0.01]}\n", "2:1", "unknown key 'vray'", "did you mean 'vary'"),
    ("base: example\nvary: {thh: [0.01]}\n", "2:8", "'thh' is not a scenario key",
     "did you mean 'th'"),
    ("base: example\nvary:\n  estimators.thx: [0.01]\n", "3:3", "unknown key 'thx'",
     "did you mean 'th'"),
    ("base: example\nvary:\n  th: []\n", "3:7", "empty list of values", ""),
    ("base: example\nvary:\n  th: [0.01, -2]\n", "3:14", "-2 is out of range", ""),
    ("base: example\nvary:\n  seed: [1, two]\n", "3:13", "expected an integer", ""),
    ("base: example\nvary:\n  th: 0.01\n", "3:7", "expected a list of values", ""),
    ("base: example\nvary: {seed: [1]}\nmode: random\n", "1:1", "needs 'samples'", ""),
    ("base: example\nvary: {th: {uniform: [0.01, 0.1]}}\n", "2:12",
     "a uniform range can only be sampled", "use mode: random"),
    ("base: example\nvary:\n  timeouts.Wiat: [3]\n", "3:19", "no state 'Wiat'",
     "did you mean 'Wait'"),
    ("base: example\nvary:\n  N: [0]\n", "3:7", "expected a team size", ""),
    ("base: nowhere.yaml\nvary: {seed: [1]}\n", "1:7", "base scenario not found",
     "a built-in name"),
    ("base: example\nvary: {seed: [1]}\nsamples: many\n", "3:10", "expected an integer", ""),
    ("base: example\nset: {th: 0.01}\nvary:\n  estimators.th: [0.02]\n", "4:3",
     "'estimators.th' is the same scenario key as 'th'", "set or vary each key once"),
]


@pytest.mark.parametrize("text,where,message,hint", BAD)
def test_bad_sweep_files_give_located_errors_and_exit_2(tmp_path: Path, capsys, text: str,
                                                        where: str, message: str,
                                                        hint: str) -> None:
    p = write(tmp_path, text)
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    line = next(ln for ln in err.splitlines() if message in ln)
    assert line.startswith(f"{p}:{where}: error: ") and hint in line
    assert not (tmp_path / "out").exists()


def test_all_errors_of_a_file_at_once(tmp_path: Path) -> None:
    p = write(tmp_path, "base: example\nvary:\n  th: [-1, 0.02, x]\n  sede: [1]\n")
    with pytest.raises(SpecError) as exc:
        load_sweep(p)
    got = [(d.location.line, d.location.column) for d in exc.value.errors if d.location]
    assert got == [(3, 8), (3, 18), (4, 3)]


@pytest.mark.parametrize("name,size", [("scs-vs-acs", 200), ("scs-vs-acs-gentle", 160),
                                       ("scs-vs-acs-models", 200),
                                       ("design", 40)])
def test_example_sweeps_load(name: str, size: int) -> None:
    sw = load_sweep(ROOT / "examples" / "sweeps" / f"{name}.yaml")
    assert sw.name == name and len(sw.runs) == size and len({r.key for r in sw.runs}) == size


def test_a_grown_team_keeps_vehicle_names_unique(tmp_path: Path) -> None:
    """Regression: the copies were named v{k}, which clashed with a base list named v1, v2, v3
    once duplicate names became an error."""
    base = (ROOT / "hybrid" / "data" / "example.scenario.yaml").read_text()
    for old, new in (("leader", "v1"), ("port", "v2"), ("starboard", "v3")):
        base = base.replace(f"name: {old}", f"name: {new}")
    base = base.replace("protocol: acs", f"protocol: {ROOT / 'examples/protocols/acs.yaml'}")
    write(tmp_path, base, "named.scenario.yaml")
    sw = load_sweep(write(tmp_path, """\
sweep: grown
base: named.scenario.yaml
set: {duration: 5}
vary: {N: [3, 5]}
"""))
    names = [v.name for v in sw.runs[1].scenario.vehicles]
    assert len(names) == 5 and len(set(names)) == 5 and names[:3] == ["v1", "v2", "v3"]
