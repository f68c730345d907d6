"""Shared helpers for the hybrid tests: a single-vehicle closed loop built from package kernels,
and the same computation run as plain Python (HYBRID_NO_JIT=1) for the bit-for-bit comparisons."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from hybrid.vehicle.control import SurgeController, YawLQR, yaw_moment
from hybrid.vehicle.dynamics import ALLOC_YAW_PRIORITY, allocate, rk4_step
from hybrid.vehicle.presets import VehicleParams

ROOT = Path(__file__).resolve().parents[2]


def run_pure_python(module: str, function: str) -> np.ndarray:
    """`module.function()` (an array of floats) computed in a fresh interpreter with the JIT
    off (HYBRID_NO_JIT=1), every float carried exactly (hex)."""
    env = dict(os.environ, HYBRID_NO_JIT="1", PYTHONPATH=str(ROOT))
    code = (f"from {module} import {function} as r; "
            "print(' '.join(float(v).hex() for v in r()))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                         text=True, check=True, timeout=300)
    return np.array([float.fromhex(v) for v in out.stdout.split()])


def heading_step(params: VehicleParams, ctrl: YawLQR, step: float, u0: float = 0.5,
                 duration: float = 10.0, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Heading response to a step of ``step`` rad from steady surge ``u0`` (full model)."""
    surge = SurgeController.for_vehicle(params)
    X = np.zeros((1, 6))
    X[0, 3] = u0
    P = params.as_array()[None, :]
    thrust = np.zeros((1, 2))
    cur = np.zeros(2)
    n = int(round(duration / dt))
    psi = np.empty(n + 1)
    psi[0] = 0.0
    for k in range(n):
        _, _, h, u, v, r = X[0]
        tau_r = yaw_moment(ctrl.K[0], ctrl.K[1], ctrl.K[2], v, r, h, step)
        tau_u = surge.force(u, u0)
        thrust[0] = allocate(tau_u, tau_r, params.arm, params.f_max, ALLOC_YAW_PRIORITY)
        rk4_step(X, thrust, P, cur, dt)
        psi[k + 1] = X[0, 2]
    return np.arange(n + 1) * dt, psi


def settling_time(t: np.ndarray, y: np.ndarray, target: float, band: float = 0.02) -> float:
    """Last time the response is outside +-band*|target| of the target."""
    outside = np.flatnonzero(np.abs(y - target) > band * abs(target))
    return 0.0 if outside.size == 0 else float(t[outside[-1]])


def deg(x: float) -> float:
    return math.radians(x)
