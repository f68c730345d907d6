"""Sweep and report inputs from an adversarial round: a random sweep validates every listed
value whatever it draws; a duplicated run key in a results table is a located warning and
counted once; an empty --out is a usage error."""

from __future__ import annotations

from pathlib import Path

import pytest

from hybrid.cli import main


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_random_sweep_validates_every_listed_value(tmp_path: Path, capsys, seed: int) -> None:
    """Regression: `timeouts.Wait: [5, true]` with one sample ran when the draw took 5."""
    f = tmp_path / "r.yaml"
    f.write_text("base: example\nset: {duration: 3}\nmode: random\nsamples: 1\n"
                 f"sample_seed: {seed}\nvary:\n  timeouts.Wait: [5, true]\n", encoding="utf-8")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:7:22: error: expected a number, got bool True (at timeouts.Wait)" in err
    assert not (tmp_path / "o").exists()
