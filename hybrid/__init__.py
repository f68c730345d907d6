"""Hybrid simulator of a formation of MEDUSA-class marine vehicles: the continuous layer.

Modules: ``presets`` (vehicle parameters), ``dynamics`` (3-DOF model, allocation, RK4),
``control`` (LQR yaw, surge), ``paths`` (lines/arcs, projection, offsets), ``guidance``
(LOS/ILOS), ``consensus`` (coordination law), ``estimators`` (SCS/ACS event-triggered),
``channels`` (acoustic and optical links) and ``formation`` (the compiled per-step kernel);
the simulator: ``scenario`` (YAML files), ``runtime`` (protocol steps in simulated time),
``monitor``, ``simulate``, ``outputs``, ``plots`` and ``cli`` (`hybrid simulate`).
"""

from hybrid.numerics import wrap_angle, wrap_angles
from hybrid.vehicle.presets import DEFAULT_PRESET, PRESETS, VehicleParams, get_preset

__all__ = ["DEFAULT_PRESET", "PRESETS", "VehicleParams", "get_preset", "wrap_angle", "wrap_angles"]
