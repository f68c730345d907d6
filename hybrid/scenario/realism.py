"""The scenario keys that choose how real the world is: ``navigation`` and ``ideal``.

``navigation`` sets the sensors and the filter (hybrid.vehicle.navigation, docs/model.md §2.1);
``ideal`` turns models off, for comparison with the idealised world: ``thrusters`` (force
commanded = applied, docs/model.md §2), ``navigation`` (the vehicles read their true state) and
``acoustic`` (every packet in range decoded: no noise floor, SNR, collision or half-duplex loss;
propagation, packet time and channel access kept). ``ideal: true`` is all three.
"""

from __future__ import annotations

import dataclasses
import math

from hybrid.comms.channels import AcousticConfig
from hybrid.scenario.fields import Fields, get
from hybrid.vehicle.navigation import Navigation
from textio.yamlload import Node

IDEAL_PARTS = ("thrusters", "navigation", "acoustic")
NAV_SECTIONS = {"gnss": ("sigma", "rate"), "ahrs": ("heading_sigma_deg", "rate_sigma", "rate"),
                "dvl": ("sigma", "rate"), "filter": ("position_walk", "heading_walk")}
MAX_SENSOR_RATE = 1000.0  # Hz; a sensor is sampled at most once a step anyway
IDEAL_FORMS = ("expected true, false or a list of: " + ", ".join(IDEAL_PARTS))


def read_ideal(f: Fields, node: Node | None) -> frozenset[str]:
    """``ideal``: true (every part), false (none, the default) or a list of parts."""
    if node is None or node.value is False:
        return frozenset()
    if node.value is True:
        return frozenset(IDEAL_PARTS)
    if not node.is_seq:
        f.err(node, "ideal", f"expected true, false or a list, got {node.kind()}", IDEAL_FORMS)
        return frozenset()
    parts = set()
    for k, item in enumerate(node.value):
        parts.add(f.choice(item, f"ideal[{k}]", IDEAL_PARTS, IDEAL_PARTS[0]))
    return frozenset(parts)


def read_navigation(f: Fields, node: Node | None, ideal: frozenset[str]) -> Navigation | None:
    """``navigation: {gnss: {sigma, rate}, ahrs: {heading_sigma_deg, rate_sigma, rate},
    dvl: {sigma, rate}, filter: {position_walk, heading_walk}}``, every key optional;
    None when ``ideal`` names navigation (the section is still checked)."""
    d = Navigation()
    m = f.mapping(node, "navigation", tuple(NAV_SECTIONS))
    sec = {name: f.mapping(get(m, name), f"navigation.{name}", keys)
           for name, keys in NAV_SECTIONS.items()}

    def num(part: str, key: str, default: float, rate: bool = False) -> float:
        path = f"navigation.{part}.{key}"
        if rate:
            return f.number(get(sec[part], key), path, default, positive=True,
                            hi=MAX_SENSOR_RATE)
        return f.number(get(sec[part], key), path, default, lo=0.0, hi=1e3)

    nav = Navigation(
        gnss_sigma=num("gnss", "sigma", d.gnss_sigma),
        gnss_rate=num("gnss", "rate", d.gnss_rate, rate=True),
        heading_sigma=math.radians(num("ahrs", "heading_sigma_deg",
                                       math.degrees(d.heading_sigma))),
        rate_sigma=num("ahrs", "rate_sigma", d.rate_sigma),
        ahrs_rate=num("ahrs", "rate", d.ahrs_rate, rate=True),
        dvl_sigma=num("dvl", "sigma", d.dvl_sigma),
        dvl_rate=num("dvl", "rate", d.dvl_rate, rate=True),
        position_walk=f.number(get(sec["filter"], "position_walk"),
                               "navigation.filter.position_walk", d.position_walk,
                               positive=True, hi=1e3),
        heading_walk=f.number(get(sec["filter"], "heading_walk"),
                              "navigation.filter.heading_walk", d.heading_walk, positive=True,
                              hi=1e3))
    return None if "navigation" in ideal else nav


def ideal_acoustic(cfg: AcousticConfig) -> AcousticConfig:
    """The same modems on a channel that decodes every packet in range."""
    return dataclasses.replace(cfg, p_loss=0.0, loss_model="fixed", collisions=False,
                               half_duplex=False)
