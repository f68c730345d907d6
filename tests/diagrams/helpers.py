"""Shared fixtures of the diagram tests: the example protocols and a Graphviz check."""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

from fsmspec.cli.main import main
from tests.tools import needs

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "protocols").glob("*.yaml"))
ACS = ROOT / "examples" / "protocols" / "acs.yaml"
NAIVE = ROOT / "examples" / "protocols" / "acs_naive.yaml"

needs_dot = needs("dot", reason="Graphviz 'dot' is not installed (apt-get install graphviz)")


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse usage errors exit 2 through the parser
        code = int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


def dot_to_svg(dot_text: str) -> ET.Element:
    """Lay DOT out with the real Graphviz; fail on any error or warning."""
    proc = subprocess.run(["dot", "-Tsvg"], input=dot_text.encode("utf-8"), capture_output=True,
                          timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stderr == b"", proc.stderr.decode()
    return ET.fromstring(proc.stdout)


def svg_texts(root: ET.Element) -> list[str]:
    return ["".join(t.itertext()) for t in root.iter() if t.tag.endswith("}text")]
