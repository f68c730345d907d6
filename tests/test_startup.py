"""Fast start (GitHub issue 23): `fsmspec --help`, `fsmspec validate` and `hybrid --help` import
no numba, scipy, networkx (nor numpy): each command imports what it needs when it runs, and the
packages' names load on first use (PEP 562). Behaviour tests, not timings
(benchmarks/bench_startup.py times them)."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.interrupts import ctrl_c_while_importing

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("numba", "scipy", "networkx", "numpy")
ACS = str(ROOT / "examples" / "protocols" / "acs.yaml")


def loaded_after(code: str) -> list[str]:
    """The heavy modules in sys.modules after `code` runs in a fresh interpreter."""
    script = (f"import sys, json\ntry:\n    {code}\nexcept SystemExit:\n    pass\n"
              f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]), file=sys.stderr)")
    run = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    return json.loads(run.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("code", [
    "from fsmspec.cli.main import main; main(['--help'])",
    "from fsmspec.cli.main import main; main(['check', '--help'])",
    f"from fsmspec.cli.main import main; sys.exit(main(['validate', {ACS!r}]))",
    "from hybrid.cli import main; main(['--help'])",
    "import fsmspec, verify, hybrid, textio",
])
def test_the_start_imports_no_heavy_module(code: str) -> None:
    assert loaded_after(code) == []


def test_validate_still_validates() -> None:
    run = subprocess.run([sys.executable, "-m", "fsmspec.cli.main", "validate", ACS], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "valid protocol 'acs'" in run.stdout, run


@pytest.mark.parametrize("package", ["fsmspec", "verify", "hybrid"])
def test_every_name_in_all_resolves(package: str) -> None:
    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, name
        assert name in dir(module)
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018
    exec(f"from {package} import {', '.join(module.__all__)}", {})


def test_from_fsmspec_import_check_checks() -> None:
    from fsmspec import build_topology, check, load_protocol
    report = check(load_protocol(str(ROOT / "examples" / "protocols" / "acs_naive.yaml")),
                   build_topology("ring", 2))
    assert (report.verdict, report.kind) == ("violated", "deadlock")


def test_hybrid_cli_exit_codes_are_the_shared_ones() -> None:
    """hybrid.cli names its exit codes without importing their modules (Ctrl-C while they
    load is handled): they must stay the same numbers."""
    import hybrid.cli as cli
    from hybrid.run.writes import EXIT_WRITE
    from textio.errors import EXIT_INVALID, EXIT_VIOLATED
    assert (cli.EXIT_WRITE, cli.EXIT_INVALID, cli.EXIT_VIOLATED) == (
        EXIT_WRITE, EXIT_INVALID, EXIT_VIOLATED)


def test_hybrid_ctrl_c_while_the_modules_load_is_one_line_and_exit_130(tmp_path: Path) -> None:
    """`python -X importtime` reports each import on stderr as it ends: Ctrl-C is sent when a
    numpy module is reported (the simulator's modules loading)."""
    code, _, said = ctrl_c_while_importing(["-m", "hybrid.cli", "simulate", "example", "--out",
                                             str(tmp_path / "run"), "--no-plots"], "numpy", ROOT)
    assert code == 130, (code, said)
    assert said == ["hybrid simulate: interrupted"], said
