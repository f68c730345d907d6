"""The scenario's `path` key: a race-track, line, circle, lawn-mower or list of pieces, read with
located errors (docs/scenarios.md); the loader's reader of the reference path."""

from __future__ import annotations

import math

from hybrid.scenario import limits as L
from hybrid.scenario.fields import Fields, get
from hybrid.scenario.limits import MAX_HEADING_DEG
from hybrid.vehicle import paths as P
from textio.errors import did_you_mean
from textio.yamlload import Node

PATH_KEYS = {"race_track": ("straight", "radius"), "line": ("length",), "circle": ("radius",),
             "lawn_mower": ("leg", "spacing", "legs"), "segments": ("pieces", "closed")}
PATH_TYPES = tuple(PATH_KEYS)
PATH_COMMON = ("type", "start", "heading_deg", "turn")
PIECES = ("line", "arc")
PIECE_FORMS = "each piece is {line: LENGTH} or {arc: {radius: R, angle_deg: A}}"


def read_path(f: Fields, node: Node | None) -> P.Path:
    """The scenario's `path`: its type's keys only, a located error for the others."""
    keys = PATH_COMMON + tuple(k for ks in PATH_KEYS.values() for k in ks)
    m = f.mapping(node, "path", keys, required=("type",) if node is not None else ())
    kind = f.choice(get(m, "type"), "path.type", PATH_TYPES, "race_track")
    if m is not None and get(m, "type") is not None and get(m, "type").value == kind:
        assert m.key_locs is not None
        for key, loc in m.key_locs.items():
            if key in keys and key not in PATH_COMMON + PATH_KEYS[kind]:
                f.err(loc, f"path.{key}", f"'{key}' does not apply to a {kind} path",
                      f"a {kind} path takes {', '.join(PATH_KEYS[kind])} (and "
                      f"{', '.join(PATH_COMMON[1:])})")
    start = L.path_start(f, get(m, "start"), f.pair(get(m, "start"), "path.start",
                                                    (0.0, 0.0)))
    heading = math.radians(f.number(get(m, "heading_deg"), "path.heading_deg", 0.0,
                                    lo=-MAX_HEADING_DEG, hi=MAX_HEADING_DEG))
    turn = 1 if f.choice(get(m, "turn"), "path.turn", ("starboard", "port"),
                         "starboard") == "starboard" else -1
    path = build_path(f, m, kind, start, heading, turn)
    if (long := L.path_too_long(path.length)):
        f.err(node, "path", *long)
        return P.race_track()
    return path

def build_path(f: Fields, m: Node | None, kind: str, start: tuple[float, float],
               heading: float, turn: int) -> P.Path:
    num = f.number
    try:
        if kind == "race_track":
            return P.race_track(num(get(m, "straight"), "path.straight", 30.0, positive=True),
                                num(get(m, "radius"), "path.radius", 12.0, positive=True),
                                start, heading, turn)
        if kind == "line":
            return P.line(start, heading,
                          num(get(m, "length"), "path.length", 1000.0, positive=True))
        if kind == "circle":
            return P.circle(start, heading,
                            num(get(m, "radius"), "path.radius", 20.0, positive=True), turn)
        if kind == "lawn_mower":
            return P.lawn_mower(num(get(m, "leg"), "path.leg", 50.0, positive=True),
                                num(get(m, "spacing"), "path.spacing", 20.0, positive=True),
                                L.legs(f, get(m, "legs")),
                                start, heading, turn)
        return pieces(f, get(m, "pieces"), start, heading,
                           f.boolean(get(m, "closed"), "path.closed", False))
    except ValueError as exc:
        f.err(m, "path", str(exc))
        return P.race_track()

def pieces(f: Fields, node: Node | None, start: tuple[float, float], heading: float,
           closed: bool) -> P.Path:
    if node is None:
        f.err(None, "path.pieces", "path type 'segments' needs 'pieces'")
    prims: list = []
    items = f.seq(node, "path.pieces")
    if node is not None and node.is_seq and not items:
        f.err(node, "path.pieces", "a segments path needs at least one piece", PIECE_FORMS)
    for k, item in enumerate(items):
        p = f"path.pieces[{k}]"
        if item.is_map and len(item.value) == 1 and next(iter(item.value)) not in PIECES:
            kind = next(iter(item.value))
            f.err(item.key_locs[kind], f"{p}.{kind}", f"unknown piece kind '{kind}'",
                  "; ".join(x for x in (did_you_mean(kind, PIECES), PIECE_FORMS) if x))
            continue
        m = f.mapping(item, p, PIECES)
        if m is None or len(m.value) != 1:
            f.err(item, p, PIECE_FORMS)
            continue
        if "line" in m.value:
            prims.append(("line", f.number(m.value["line"], f"{p}.line", 1.0,
                                           positive=True)))
        else:
            a = f.mapping(m.value["arc"], f"{p}.arc", ("radius", "angle_deg"),
                          required=("radius", "angle_deg"))
            prims.append(("arc", f.number(get(a, "radius"), f"{p}.arc.radius", 1.0,
                                          positive=True),
                          math.radians(f.number(get(a, "angle_deg"), f"{p}.arc.angle_deg",
                                                90.0))))
    return P.from_primitives(prims or [("line", 100.0)], start, heading, closed)

