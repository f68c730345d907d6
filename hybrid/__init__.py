"""Hybrid simulator of a formation of MEDUSA-class marine vehicles: the continuous layer.

Modules: ``presets`` (vehicle parameters), ``dynamics`` (3-DOF model, allocation, RK4),
``control`` (LQR yaw, surge), ``paths`` (lines/arcs, projection, offsets), ``guidance``
(LOS/ILOS), ``consensus`` (coordination law), ``estimators`` (SCS/ACS event-triggered),
``channels`` (acoustic and optical links) and ``formation`` (the compiled per-step kernel);
the simulator: ``scenario`` (YAML files), ``runtime`` (protocol steps in simulated time),
``monitor``, ``simulate``, ``outputs``, ``plots`` and ``cli`` (`hybrid simulate`).

The names below load their module on first use (PEP 562): `hybrid --help` and the modules
that need none of them do not import numpy or numba for them.
"""

from __future__ import annotations

import importlib

_MODULES = {"wrap_angle": "hybrid.numerics", "wrap_angles": "hybrid.numerics",
            "DEFAULT_PRESET": "hybrid.vehicle.presets", "PRESETS": "hybrid.vehicle.presets",
            "VehicleParams": "hybrid.vehicle.presets", "get_preset": "hybrid.vehicle.presets"}

__all__ = sorted(_MODULES)


def __getattr__(name: str) -> object:
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once: later reads are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
