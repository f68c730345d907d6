"""Scenario keys set by dotted path on parsed YAML, for sweeps that vary any scenario key.

An override replaces one value in the located YAML tree of the base scenario and carries the
location of the value in the sweep file, so the scenario loader's checks (types, ranges,
unknown keys) report bad sweep values at the sweep file's line and column. ``vehicles.n``
(alias ``N``) resizes the team; ``timeouts.STATE`` is applied to the protocol, not the YAML.
"""

from __future__ import annotations

import math
from typing import Any

from hybrid.scenario.loader import MAX_VEHICLES, TOP_KEYS
from textio.errors import Collector, Location, did_you_mean
from textio.yamlload import Node

ALIASES = {"th": "estimators.th", "strategy": "estimators.strategy",
           "aperture": "optical.aperture_deg", "topology": "graph", "N": "vehicles.n"}
TEAM_SIZE = "vehicles.n"
TIMEOUTS = "timeouts"


def canonical(key: str) -> str:
    """The dotted scenario path of a sweep key (aliases expanded)."""
    return ALIASES.get(key, key)


def check_key(key: str, loc: Location, out: Collector, where: str) -> bool:
    """Whether ``key`` names a scenario key (its first part is checked here, the rest by the
    scenario loader when the override is applied)."""
    parts = canonical(key).split(".")
    head = parts[0]
    if head == TIMEOUTS:
        if len(parts) != 2 or not parts[1]:
            out.error(loc, where, f"'{key}' is not a timeout key",
                      "write timeouts.STATE, e.g. timeouts.Wait (a state of the protocol)")
            return False
        return True
    if head not in TOP_KEYS or not all(parts):
        known = tuple(TOP_KEYS) + tuple(ALIASES) + (TIMEOUTS,)
        hint = did_you_mean(head, known) or \
            f"expected a scenario key (docs/scenarios.md) or one of: {', '.join(ALIASES)}"
        out.error(loc, where, f"'{key}' is not a scenario key", hint)
        return False
    return True


def to_node(value: Any, loc: Location) -> Node:
    """A plain value as a located YAML node (every part at ``loc``)."""
    if isinstance(value, dict):
        return Node({str(k): to_node(v, loc) for k, v in value.items()}, loc,
                    {str(k): loc for k in value})
    if isinstance(value, list | tuple):
        return Node([to_node(v, loc) for v in value], loc)
    return Node(value, loc)


def set_key(root: Node, key: str, value: Node, out: Collector, where: str,
            key_loc: Location | None = None) -> Node:
    """A copy of ``root`` with the value at dotted ``key`` replaced (mappings are created on
    the way; a number part indexes a list); keys it adds are located at ``key_loc``."""
    path = canonical(key)
    if path == TEAM_SIZE:
        return _team_size(root, value, out, where)
    return _set(root, path.split("."), value, out, where, "", key_loc or value.loc)


def _set(node: Node, parts: list[str], value: Node, out: Collector, where: str,
         done: str, key_loc: Location) -> Node:
    if not parts:
        return value
    head, rest = parts[0], parts[1:]
    here = f"{done}.{head}" if done else head
    if node.is_seq:
        if not head.isdigit() or int(head) >= len(node.value):
            out.error(value.loc, where, f"'{here}': the base scenario's {done or 'value'} is a "
                      f"list of {len(node.value)}", f"index it with 0..{len(node.value) - 1}")
            return node
        items = list(node.value)
        items[int(head)] = _set(items[int(head)], rest, value, out, where, here, key_loc)
        return Node(items, node.loc)
    if node.is_map or node.value is None:
        d = dict(node.value or {})
        locs = dict(node.key_locs or {})
        child = d.get(head) or Node({} if rest else None, key_loc, {} if rest else None)
        d[head] = _set(child, rest, value, out, where, here, key_loc)
        locs.setdefault(head, key_loc)
        return Node(d, node.loc, locs)
    out.error(value.loc, where, f"cannot set '{here}': '{done}' is {node.kind()} in the base "
              "scenario", f"vary '{done}' as a whole")
    return node


def _team_size(root: Node, value: Node, out: Collector, where: str) -> Node:
    """The first N vehicles of the base list; more are copies of the last one on lanes
    alternating port and starboard at the base's smallest lane spacing (5 m if none)."""
    n = value.value
    veh = root.get("vehicles")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        out.error(value.loc, where, f"expected a team size (an integer >= 1), got {value.kind()}")
        return root
    if n > MAX_VEHICLES:
        out.error(value.loc, where, f"a team of {n} vehicles: at most {MAX_VEHICLES}")
        return root
    if veh is None or not veh.is_seq or not veh.value:
        out.error(value.loc, where, "the base scenario has no vehicle list to resize")
        return root
    items = list(veh.value[:n])
    last = veh.value[-1].plain()
    offsets = [abs(float(v.plain().get("offset", 0.0))) for v in veh.value
               if isinstance(v.plain(), dict)]
    spacing = min((o for o in offsets if o > 0.0), default=5.0)
    taken = {str(v.plain().get("name")) for v in veh.value if isinstance(v.plain(), dict)}
    for k in range(len(items), n):
        extra = dict(last) if isinstance(last, dict) else {}
        side = -1.0 if k % 2 else 1.0
        name = f"v{k}"
        while name in taken:  # a base list named v1, v2, ... keeps its names
            name += "'"
        taken.add(name)
        extra.update(name=name, offset=side * spacing * math.ceil(k / 2), start={"s": 0.0})
        items.append(to_node(extra, value.loc))
    d = dict(root.value)
    d["vehicles"] = Node(items, veh.loc)
    return Node(d, root.loc, root.key_locs)
