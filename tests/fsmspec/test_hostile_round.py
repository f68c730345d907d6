"""`fsmspec` inputs from an adversarial round: located errors with the documented exit code,
never a traceback and never a silently wrong verdict."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsmspec.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
ACS = ROOT / "examples/protocols/acs.yaml"


@pytest.mark.parametrize("tick", ["1e308", "1e11", "1e13"])
def test_a_tick_longer_than_every_timeout_is_an_error(tmp_path: Path, capsys, tick: str) -> None:
    """Regression: `tick: 1e308` made every timeout 0 ticks and the file was valid."""
    text = ACS.read_text(encoding="utf-8")
    assert "tick: 5" in text
    f = tmp_path / "t.yaml"
    f.write_text(text.replace("tick: 5", f"tick: {tick}"), encoding="utf-8")
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    shown = f"{float(tick):g}"
    assert (f"error: timeout 20 s is not a whole number of ticks (time.tick is {shown} s) "
            "(at templates.link.states.Search.timeout)") in err
    assert err.endswith("6 errors\n"), err


@pytest.mark.parametrize("topology", ["", ",,", "ring,"])
def test_an_empty_topology_name_is_a_usage_error(capsys, topology: str) -> None:
    """Regression: `-t ''` said `.:1:1: error: is a folder; expected a topology file`."""
    assert main(["check", str(ACS), "-n", "2", "-t", topology, "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--topology:1:1: error: an empty topology name; give complete, ring, "
                          "line, star, an edge list 0-1,1-2 or a YAML file"), err
