"""The packages' imports form layers: no import circle between modules (imports inside
functions included; `if TYPE_CHECKING:` blocks, which never run, excluded), no module reads
another module's underscore names, and each layer imports only the layers below it."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("fsmspec", "verify", "hybrid", "textio")
# Who may import whom, by package prefix: each layer, the ones before it in its list.
LAYERS = {
    "fsmspec": ["textio", "verify", "fsmspec.lang", "fsmspec.semantics", "fsmspec.checks",
                "fsmspec.output", "fsmspec.cli", "fsmspec"],
    "hybrid": ["textio", "verify", "fsmspec", "hybrid.numerics", "hybrid.vehicle", "hybrid.team",
               "hybrid.comms", "hybrid.scenario", "hybrid.run", "hybrid.sweeps", "hybrid.cli",
               "hybrid"],
}


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


MODULES = modules()


def _runtime_nodes(tree: ast.AST):
    """Every node but those under `if TYPE_CHECKING:`."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING",
                                                                     "typing.TYPE_CHECKING"):
            stack.extend(node.orelse)
            continue
        yield node
        stack.extend(ast.iter_child_nodes(node))


def _from(node: ast.ImportFrom, package: str) -> str:
    """The module a `from ... import` names, relative imports resolved against `package`."""
    base = node.module or ""
    if node.level:
        up = package.split(".")[:len(package.split(".")) - node.level + 1]
        base = ".".join(up + ([base] if base else []))
    return base


def imports(name: str) -> set[tuple[str, str]]:
    """(module imported, name taken from it or '') for each import of one of ours in `name`."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = _from(node, package)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add((sub, "") if sub in MODULES else (base, alias.name))
        elif isinstance(node, ast.Import):
            found.update((alias.name, "") for alias in node.names)
    return {(m, n) for m, n in found if m.split(".")[0] in PACKAGES}


def graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for name in MODULES:
        g.add_node(name)
        for target, _ in imports(name):
            while target not in MODULES and "." in target:
                target = target.rpartition(".")[0]
            if target != name:
                g.add_edge(name, target)
    return g


def test_no_import_circle() -> None:
    """A package's __init__ re-exporting its modules is no circle: its modules import their
    siblings directly, never the package."""
    g = graph()
    inits = [n for n in MODULES if MODULES[n].name == "__init__.py"]
    g.remove_edges_from([(a, b) for a, b in list(g.edges) if a in inits])
    cycles = list(nx.simple_cycles(g))
    assert cycles == [], "import circles: " + "; ".join(" -> ".join(c + [c[0]]) for c in cycles)


def test_no_module_imports_another_modules_underscore_names() -> None:
    bad = [f"{name} imports {target}.{n}" for name in MODULES for target, n in imports(name)
           if n.startswith("_") and n != "__version__"]
    assert bad == []


def module_aliases(name: str) -> dict[str, str]:
    """Local name -> module of ours, for the modules `name` imports as a whole."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    aliases = {}
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = _from(node, package)
            for alias in node.names:
                if f"{base}.{alias.name}" in MODULES:
                    aliases[alias.asname or alias.name] = f"{base}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.asname and alias.name in MODULES:
                    aliases[alias.asname] = alias.name
    return aliases


def test_no_module_reads_another_modules_underscore_attributes() -> None:
    """`module._name` through an imported module is the same reach as importing `_name`."""
    bad = []
    for name, path in MODULES.items():
        aliases = module_aliases(name)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                bad.append(f"{name}:{node.lineno} reads {aliases[node.value.id]}.{node.attr}")
    assert bad == []


def _layer(name: str, order: list[str]) -> int | None:
    best = None
    for i, prefix in enumerate(order):
        if name == prefix or name.startswith(prefix + "."):
            if best is None or len(prefix) > len(order[best]):
                best = i
    return best


@pytest.mark.parametrize("top", sorted(LAYERS))
def test_each_layer_imports_only_the_layers_below_it(top: str) -> None:
    order = LAYERS[top]
    bad = []
    for name in MODULES:
        if not (name == top or name.startswith(top + ".")) or MODULES[name].name == "__init__.py":
            continue
        mine = _layer(name, order)
        for target, _ in imports(name):
            theirs = _layer(target, order)
            if theirs is not None and mine is not None and theirs > mine:
                bad.append(f"{name} ({order[mine]}) imports {target} ({order[theirs]})")
    assert bad == []


def test_verify_and_textio_know_nothing_of_the_others() -> None:
    bad = [f"{name} imports {target}" for name in MODULES
           if name.split(".")[0] in ("verify", "textio") for target, _ in imports(name)
           if target.split(".")[0] in ("fsmspec", "hybrid")
           or (name.startswith("verify") and target.startswith("textio"))]
    assert bad == []
