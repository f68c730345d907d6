"""Communication graphs: complete, ring, line, star and custom edge lists, built with networkx.

Vehicles are the nodes 0..N-1; a vehicle's neighbours are its graph neighbours. Custom graphs
come inline (`"0-1,1-2"`) or from a YAML file holding `edges: [[0, 1], [1, 2]]`.
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx

from textio.errors import Collector, Diagnostic, Location, SpecError, did_you_mean, quote
from textio.yamlload import read_yaml_file, unknown_keys

NAMED = ("complete", "ring", "line", "star")
MAX_VEHICLES = 1_000  # a larger team takes minutes and gigabytes to compile, let alone search
MAX_LINKS = 5_000    # (the complete graph of 100 vehicles)


def build_topology(spec: str, n: int | None, warnings: list[Diagnostic] | None = None
                   ) -> nx.Graph:
    """A graph over vehicles 0..n-1 from a name, an inline edge list or an edge-list file.
    Raises SpecError when the spec is invalid; its warnings (a graph that is not connected)
    are appended to `warnings` when given."""
    out = Collector("<topology>")
    graph = _build(spec, n, out)
    out.raise_if_errors()
    assert graph is not None
    if warnings is not None:
        warnings.extend(out.warnings)
    return graph


def split_topologies(spec: str) -> list[str]:
    """The topologies of a comma-separated --topology: names and files, each its own run
    ("ring,complete", "ring,links-a.yaml", "a.topo,b.topo"); a list that names none of them
    and has a '-' is one edge list ("0-1,1-2")."""
    parts = [p.strip() for p in spec.split(",")]
    if "-" not in spec or any(p in NAMED or _names_file(p) for p in parts):
        return parts
    return [spec]


def topology_files(spec: str | None) -> list[str]:
    """The existing files a --topology value names (an output must not replace them)."""
    return [t for t in split_topologies(spec or "") if Path(t).exists()]


def _names_file(p: str) -> bool:
    """Whether a --topology value is read as a file: a YAML name, or any path that exists (a
    pipe, `<(...)`; a folder or a device is refused when read, with the reason)."""
    return Path(p).suffix in (".yaml", ".yml") or Path(p).exists()


def _build(spec: str, n: int | None, out: Collector) -> nx.Graph | None:
    spec = spec.strip()
    where = Location("--topology", 1, 1)
    if not spec:  # `-t ''`, `-t ring,`: read as the folder '.' before
        out.error(where, "", "an empty topology name",
                  f"give {', '.join(NAMED)}, an edge list 0-1,1-2 or a YAML file; a comma "
                  "separates topologies")
        return None
    if spec in NAMED:
        if n is None or n < 1:
            out.error(Location("--vehicles", 1, 1), "",
                      f"topology '{spec}' needs --vehicles N with N >= 1"
                      + ("" if n is None else f", got {n}"))
            return None
        links = n * (n - 1) // 2 if spec == "complete" else n
        if n > MAX_VEHICLES or links > MAX_LINKS:
            what = {"complete": "the complete graph", "ring": "a ring", "line": "a line",
                    "star": "a star"}[spec]
            out.error(Location("--vehicles", 1, 1), "",
                      f"{what} of {n:,} vehicles has {links:,} links: at most "
                      f"{MAX_VEHICLES:,} vehicles and {MAX_LINKS:,} links can be compiled")
            return None
        if spec == "ring" and n < 3:
            # A ring of 2 is a single edge (networkx would make a multigraph-free line).
            return nx.path_graph(n)
        return {"complete": nx.complete_graph, "ring": nx.cycle_graph,
                "line": nx.path_graph, "star": nx.star_graph}[spec](n if spec != "star" else n - 1)
    if _names_file(spec):
        return _from_file(spec, n, out)
    if "-" in spec:
        return _from_pairs(spec, n, out, where)
    out.error(where, "", f"unknown topology '{spec}'",
              did_you_mean(spec, NAMED) or
              "expected complete, ring, line, star, an edge list like 0-1,1-2, or a YAML file")
    return None


def _from_pairs(spec: str, n: int | None, out: Collector, where: Location) -> nx.Graph | None:
    edges = []
    for k, part in enumerate(spec.split(",")):
        a, _, b = part.strip().partition("-")
        col = where.column + sum(len(p) + 1 for p in spec.split(",")[:k])
        if not (a.strip().isdecimal() and b.strip().isdecimal() and a.strip().isascii()
                and b.strip().isascii()):
            out.error(Location(where.file, 1, col), f"edges[{k}]",
                      f"expected an edge 'I-J' with vehicle ids, got '{part.strip()}'")
            continue
        edges.append(((int(a), int(b)), Location(where.file, 1, col), k))
    return _graph(edges, n, out)


def _from_file(path: str, n: int | None, out: Collector) -> nx.Graph | None:
    file_out = Collector(path)
    root = read_yaml_file(path, file_out, "a topology file")
    out.items.extend(file_out.items)
    if root is None:
        return None
    edges_node = root.get("edges") if root.is_map else None
    if edges_node is None or not edges_node.is_seq:
        out.error(root.loc, "edges", "expected a mapping with 'edges: [[I, J], ...]'")
        return None
    unknown_keys(root, ("edges", "vehicles"), "", out)  # a misspelt key is not ignored
    edges = []
    for k, e in enumerate(edges_node.value):
        pair = e.plain()
        if not (isinstance(pair, list) and len(pair) == 2
                and all(isinstance(x, int) and not isinstance(x, bool) for x in pair)):
            out.error(e.loc, f"edges[{k}]", "expected a pair of vehicle ids [I, J], got "
                      f"{quote(repr(pair), 60)}")
            continue
        edges.append(((pair[0], pair[1]), e.loc, k))
    g = _graph(edges, n, out)
    if g is not None and root.get("vehicles") is not None:
        _attributes(g, root.get("vehicles"), out)
    return g


def _attributes(g: nx.Graph, node, out: Collector) -> None:
    """`vehicles: {ID: {ATTRIBUTE: VALUE, ...}}`: the protocol's vehicle attributes, kept on
    the graph's nodes with where each was set (the network checks them against the protocol)."""
    if not node.is_map:
        out.error(node.loc, "vehicles", "expected a mapping of vehicle id → attributes, e.g. "
                  "vehicles: {0: {role: leader}}")
        return
    locs = g.graph.setdefault("attribute_locs", {})
    for key, vnode in node.value.items():
        kloc = node.key_locs[key]
        text = str(key)
        if not (text.isdecimal() and text.isascii()) or int(text) not in g.nodes:
            out.error(kloc, f"vehicles.{key}", f"expected a vehicle id from 0 to "
                      f"{g.number_of_nodes() - 1}, got {quote(text, 40)}")
            continue
        if not vnode.is_map:
            out.error(vnode.loc, f"vehicles.{key}", "expected a mapping of attribute → value")
            continue
        v = int(text)
        attrs = g.nodes[v].setdefault("attributes", {})
        for name, anode in vnode.value.items():
            attrs[name] = anode.value
            locs[(v, name)] = anode.loc


def set_attributes(g: nx.Graph, items: list[str] | None) -> None:
    """`--attr V.NAME=VALUE` options onto the graph's nodes (a usage error when malformed or
    naming a vehicle the graph lacks; the network checks names and values)."""
    for item in items or ():
        where, eq, value = item.partition("=")
        vehicle, dot, name = where.partition(".")
        if not eq or not dot or not vehicle.strip().isdecimal() or not name.strip():
            raise SpecError([Diagnostic("error", Location("--attr", 1, 1), "",
                                        f"expected V.NAME=VALUE, got '{item}'",
                                        "e.g. --attr 0.role=leader")])
        v = int(vehicle)
        if v not in g.nodes:
            raise SpecError([Diagnostic("error", Location("--attr", 1, 1), "",
                                        f"'{item}' names vehicle {v}, outside 0.."
                                        f"{g.number_of_nodes() - 1}")])
        text = value.strip()
        parsed: object = text
        if text in ("true", "false"):
            parsed = text == "true"
        elif text.lstrip("-").isdecimal():
            parsed = int(text)
        g.nodes[v].setdefault("attributes", {})[name.strip()] = parsed
        g.graph.setdefault("attribute_locs", {})[(v, name.strip())] = Location("--attr", 1, 1)


def _graph(edges: list[tuple[tuple[int, int], Location, int]], n: int | None,
           out: Collector) -> nx.Graph | None:
    ok = True
    if n is None:
        n = 1 + max((max(e) for e, _, _ in edges), default=-1)
    if n > MAX_VEHICLES or len(edges) > MAX_LINKS:
        big = max(edges, key=lambda e: max(e[0]))[1] if edges else None
        out.error(big, "edges", f"a graph of {n:,} vehicles and {len(edges):,} "
                  f"link{'s' if len(edges) != 1 else ''}: at most {MAX_VEHICLES:,} vehicles "
                  f"and {MAX_LINKS:,} links can be compiled")
        return None
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for (a, b), loc, k in edges:  # k: the edge's index in the input
        if a == b:
            out.error(loc, f"edges[{k}]", f"self-loop {a}-{b}: a vehicle is not its own neighbour")
            ok = False
        elif not (0 <= a < n and 0 <= b < n):
            out.error(loc, f"edges[{k}]", f"edge {a}-{b} names a vehicle outside 0..{n - 1}",
                      f"--vehicles is {n}")
            ok = False
        else:
            g.add_edge(a, b)
    if ok and not out.has_errors and n > 1 and not nx.is_connected(g):  # not for a bad spec
        parts = sorted(sorted(c) for c in nx.connected_components(g))
        names = "; ".join("vehicle" + ("s " if len(c) > 1 else " ") + ", ".join(map(str, c))
                          for c in parts)
        out.warning(None, "", f"the graph of {n} vehicles is not connected: {len(parts)} "
                    f"components ({names}), whose vehicles never hear each other")
    return g if ok else None


def topology_error(message: str) -> SpecError:
    """A usage error about the topology, in the same located form as file errors."""
    c = Collector("--topology")
    c.error(Location("--topology", 1, 1), "", message)
    return SpecError(c.items)
