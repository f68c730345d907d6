"""Benchmark of the continuous layer: microseconds per vehicle step.

Measures, on the same machine and in the same run:
  1. the compiled formation step (guidance + consensus + LQR/surge + allocation + RK4) for
     ``--vehicles`` vehicles on IST-trial lanes, ``--duration`` s at ``--dt``: one call for the
     whole run, and one call per step (how a simulator interleaving a protocol calls it);
  2. the same with SCS estimators, stopping at every trigger to broadcast (instant comms);
  3. the pure-Python reference of the same kernel (NUMBA_DISABLE_JIT=1, in a subprocess, on a
     shorter run), and
  4. a straightforward scipy ``solve_ivp`` (RK45) baseline of the same closed loop: 3-DOF model,
     LQR yaw, surge controller and LOS on straight lanes, vectorised in numpy, dense output at dt.

Run:  python benchmarks/bench_dynamics.py [--duration 600] [--dt 0.01] [--vehicles 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path as FsPath

import numpy as np
from scipy.integrate import solve_ivp

ROOT = FsPath(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid.numerics import machine_description, wrap_angles  # noqa: E402
from hybrid.team.consensus import ConsensusParams  # noqa: E402
from hybrid.team.estimators import EstimatorConfig  # noqa: E402
from hybrid.team.formation import Formation, FormationConfig  # noqa: E402
from hybrid.vehicle import paths as P  # noqa: E402
from hybrid.vehicle.control import SurgeController, design_yaw_lqr  # noqa: E402
from hybrid.vehicle.dynamics import rhs_numpy  # noqa: E402
from hybrid.vehicle.presets import FAROL  # noqa: E402


def build(n: int, strategy: str = "exact", dt: float = 0.01) -> Formation:
    offsets = [5.0 * ((k + 1) // 2) * (-1) ** k for k in range(n)]  # 0, -5, +5, -10, ...
    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0 + 5.0 * (n // 2)), offsets))
    return Formation.build(FormationConfig(
        paths=lanes, dt=dt, consensus=ConsensusParams(K_u=0.2),
        estimators=EstimatorConfig(strategy, rate=0.5 / 110.0, th=0.01)))


def bench_compiled(n: int, duration: float, dt: float) -> dict[str, float]:
    steps = int(round(duration / dt))
    f = build(n, dt=dt)
    warm = f.initial_state()
    f.advance(warm, 10)  # compile (or load the cache) outside the timing
    st = f.initial_state(s0=np.linspace(0.0, 4.0, n))
    t0 = time.perf_counter()
    f.advance(st, steps)
    one_call = time.perf_counter() - t0
    st = f.initial_state(s0=np.linspace(0.0, 4.0, n))
    t0 = time.perf_counter()
    for _ in range(steps):
        f.advance(st, 1)
    per_step = time.perf_counter() - t0
    fs = build(n, "scs", dt)
    st = fs.initial_state(s0=np.linspace(0.0, 4.0, n))
    fs.advance(fs.initial_state(), 10, stop_on_trigger=True)
    events = 0
    t0 = time.perf_counter()
    while st.k < steps:
        fs.advance(st, steps - st.k, stop_on_trigger=True)
        for i in np.flatnonzero(st.bank.trig[:, 0]):
            st.bank.scs_broadcast_instant(int(i), float(st.S[i]), st.t)
            events += 1
    scs = time.perf_counter() - t0
    vs = n * steps
    return {"one_call_us": 1e6 * one_call / vs, "per_step_us": 1e6 * per_step / vs,
            "scs_us": 1e6 * scs / vs, "scs_events": events, "one_call_s": one_call,
            "per_step_s": per_step}


def time_one_call(n: int, duration: float, dt: float) -> float:
    """Wall seconds of one ``advance`` over the whole run (compiled or pure, as imported)."""
    f = build(n, dt=dt)
    st = f.initial_state(s0=np.linspace(0.0, 4.0, n))
    t0 = time.perf_counter()
    f.advance(st, int(round(duration / dt)))
    return time.perf_counter() - t0


def bench_pure(n: int, duration: float, dt: float) -> float:
    """Same kernel as plain Python: this script re-run with NUMBA_DISABLE_JIT=1."""
    args = [sys.executable, __file__, "--child-pure", "--vehicles", str(n), "--dt", str(dt),
            "--pure-duration", str(duration)]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    return 1e6 * float(out.stdout.strip()) / (n * int(round(duration / dt)))


def bench_solve_ivp(n: int, duration: float, dt: float,
                    max_step: float = np.inf) -> tuple[float, int]:
    """Closed loop in one numpy RHS; lanes are parallel lines y = offset, heading North."""
    yaw = design_yaw_lqr(FAROL)
    surge = SurgeController.for_vehicle(FAROL)
    lanes = np.array([5.0 * ((k + 1) // 2) * (-1) ** k for k in range(n)])
    u_d, delta, p = 0.5, 5.0, FAROL
    k_v, k_r, k_psi = yaw.K

    def fun(_t: float, y: np.ndarray) -> np.ndarray:
        X = y.reshape(n, 6)
        y_e = X[:, 1] - lanes  # path direction 0: starboard is +y
        psi_ref = -np.arctan(y_e / delta)
        tau_r = -(k_v * X[:, 4] + k_r * X[:, 5] + k_psi * wrap_angles(X[:, 2] - psi_ref))
        u = X[:, 3]
        tau_u = surge.beta * u * np.abs(u) + surge.d_lin * u - surge.m_u * surge.k * (u - u_d)
        half = 0.5 * tau_u
        diff = np.clip(0.5 * tau_r / p.arm, -p.f_max, p.f_max)
        room = p.f_max - np.abs(diff)
        half = np.clip(half, -room, room)
        tau = np.column_stack([2.0 * half, 2.0 * p.arm * diff])
        return rhs_numpy(X, tau, p).ravel()

    X0 = np.zeros((n, 6))
    X0[:, 1] = lanes + 3.0
    X0[:, 3] = 0.3
    t_eval = np.arange(0.0, duration + 0.5 * dt, dt)
    t0 = time.perf_counter()
    sol = solve_ivp(fun, (0.0, duration), X0.ravel(), method="RK45", t_eval=t_eval,
                    rtol=1e-6, atol=1e-8, max_step=max_step)
    wall = time.perf_counter() - t0
    return 1e6 * wall / (n * (len(t_eval) - 1)), int(sol.nfev)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--vehicles", type=int, default=3)
    ap.add_argument("--pure-duration", type=float, default=20.0)
    ap.add_argument("--ivp-duration", type=float, default=600.0)
    ap.add_argument("--child-pure", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child_pure:
        print(time_one_call(a.vehicles, a.pure_duration, a.dt))
        return
    print(f"machine: {machine_description()}")
    print(f"run: {a.vehicles} vehicles, {a.duration:g} s simulated at dt = {a.dt:g} s")
    c = bench_compiled(a.vehicles, a.duration, a.dt)
    print(f"compiled, one call      : {c['one_call_us']:8.3f} us/vehicle-step"
          f"  ({c['one_call_s']:.3f} s wall for the run)")
    print(f"compiled, call per step : {c['per_step_us']:8.3f} us/vehicle-step"
          f"  ({c['per_step_s']:.3f} s wall)")
    print(f"compiled, SCS + events  : {c['scs_us']:8.3f} us/vehicle-step"
          f"  ({c['scs_events']} broadcasts)")
    pure = bench_pure(a.vehicles, a.pure_duration, a.dt)
    print(f"pure Python reference   : {pure:8.3f} us/vehicle-step  ({a.pure_duration:g} s run)")
    ivp, nfev = bench_solve_ivp(a.vehicles, a.ivp_duration, a.dt)
    print(f"scipy solve_ivp RK45    : {ivp:8.3f} us/vehicle-step  ({a.ivp_duration:g} s run, "
          f"{nfev} RHS evaluations, dense output every dt)")
    short = min(a.ivp_duration, 60.0)
    ivp, nfev = bench_solve_ivp(a.vehicles, short, a.dt, max_step=a.dt)
    print(f"solve_ivp, max_step = dt: {ivp:8.3f} us/vehicle-step  ({short:g} s run, "
          f"{nfev} RHS evaluations)")


if __name__ == "__main__":
    main()
