"""`fsmspec check --json` prints one shape whatever runs, `{"verdict": ..., "runs": [...]}`,
and every document validates against the schema shipped in the package."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import jsonschema
import pytest

from fsmspec.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "protocols"
SCHEMA = json.loads(resources.files("fsmspec.cli").joinpath("check_output.schema.json")
                    .read_text(encoding="utf-8"))


@pytest.mark.parametrize("args,runs,verdict", [
    ([EXAMPLES / "acs_naive.yaml", "-n", "2", "-p", "deadlock"], 1, "violated"),
    ([EXAMPLES / "acs.yaml", "-n", "2", "-p", "deadlock,invariants"], 1, "holds"),
    ([EXAMPLES / "acs_naive.yaml", "-n", "3"], 2, "violated"),
    ([EXAMPLES / "acs_naive.yaml", "-n", "2..3", "-t", "ring,line", "-p", "deadlock"], 4,
     "violated"),
    ([ROOT / "docs" / "examples" / "hold.yaml", "-n", "2", "-p", "livelock"], 1, "violated"),
    ([EXAMPLES / "acs_symmetric.yaml", "-n", "3", "--symmetry", "-p", "deadlock"], 1, None),
    ([EXAMPLES / "acs.yaml", "-n", "4", "--compositional", "--time", "discrete"], 2, "holds"),
    ([EXAMPLES / "acs.yaml", "-n", "2", "-p", "deadlock", "--coverage"], 1, "holds"),
    ([EXAMPLES / "acs_v2.yaml", "-n", "4", "--max-states", "1000", "-p", "deadlock"], 1,
     "inconclusive"),
    ([EXAMPLES / "acs.yaml", "-n", "2", "--time", "discrete", "--envelope",
      ROOT / "examples" / "scenarios" / "tight.envelope.yaml"], 2, "holds"),
    ([EXAMPLES / "acs.yaml", "-n", "2", "--time", "discrete", "-p", "livelock", "--envelope",
      ROOT / "examples" / "scenarios" / "slow_modem.envelope.yaml"], 1, "violated"),
])
def test_every_check_prints_one_document_of_runs(capsys, args, runs, verdict) -> None:
    code = main(["check", *map(str, args), "--json", "-q"])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, SCHEMA)
    assert len(doc["runs"]) == runs
    if verdict is not None:
        assert doc["verdict"] == verdict
    assert code == {"holds": 0, "violated": 1, "inconclusive": 3}[doc["verdict"]]
    for run in doc["runs"]:
        assert ("counterexample" in run) == ("counterexample_length" in run)


def test_an_invalid_input_is_a_document_too(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("protocol: x\ntemplates: {}\n", encoding="utf-8")
    assert main(["check", str(bad), "-n", "2", "--json"]) == 2
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, SCHEMA)
    assert doc["verdict"] == "invalid" and doc["runs"] == [] and doc["errors"]
    assert doc["errors"][0]["file"] == str(bad)


def test_a_bad_envelope_file_is_an_invalid_document(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "env.yaml"
    bad.write_text("format: fsmspec-envelope\nversion: 1\nprotocol: acs\ninputs: {x: [0, 1]}\n",
                   encoding="utf-8")
    assert main(["check", str(EXAMPLES / "acs.yaml"), "-n", "2", "--time", "discrete",
                 "--json", "--envelope", str(bad)]) == 2
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, SCHEMA)
    assert doc["verdict"] == "invalid" and doc["errors"][0]["line"] == 4


def test_the_example_in_the_cli_reference_has_the_shape_it_describes() -> None:
    import re

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    examples = [json.loads(m) for m in re.findall(r"```json\n(.*?)```", text, re.S)]
    assert examples
    for doc in examples:
        jsonschema.validate(doc, SCHEMA)
