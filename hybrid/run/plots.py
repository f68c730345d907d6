"""PNG plots of a run (matplotlib, Agg backend): the seed's figures 9, 11-13 and more.

trajectories.png (paths and tracks), path_parameters.png (S and S_hat per vehicle, Fig. 11/13),
u_ref.png (Fig. 9), links.png (link activation timeline per vehicle pair, Fig. 12) and
modem_angles.png (optical modem angle in the body frame).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hybrid.run.outputs import PLOT_FILES  # noqa: E402
from hybrid.run.simulate import SimResult  # noqa: E402
from hybrid.run.writes import writing  # noqa: E402
from hybrid.team.formation import Z_SN, Z_UREF  # noqa: E402

IDLE_COLOR = None


def _intervals(res: SimResult) -> dict[int, list[tuple[float, float, str]]]:
    """Per machine: (start, end, control state) intervals away from the initial state."""
    net = res.net
    t_end = float(res.t[-1]) if res.t.size else 0.0
    current = {m.index: (0.0, m.template.initial.name) for m in net.machines}  # type: ignore
    out: dict[int, list[tuple[float, float, str]]] = {m: [] for m in current}
    for a in res.applied:
        for mv in a.step.moves:
            start, state = current[mv.machine]
            if mv.src != mv.dst:
                out[mv.machine].append((start, a.time, state))
                current[mv.machine] = (a.time, mv.dst)
    for m, (start, state) in current.items():
        out[m].append((start, t_end, state))
    return out


def plot_run(res: SimResult, out: Path) -> list[Path]:
    """Write the PNG plots into ``out``; returns their paths. Raises WriteError."""
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    sc = res.scenario
    n = sc.n
    names = [v.name for v in sc.vehicles]
    written = []

    def save(fig: plt.Figure, name: str) -> None:
        assert name in PLOT_FILES  # so that hybrid.run.outputs.clear_run knows every plot
        fig.tight_layout()
        p = out / name
        try:
            with writing(p):
                fig.savefig(p, dpi=100)
        finally:
            plt.close(fig)
        written.append(p)

    fig, ax = plt.subplots(figsize=(7, 6))
    for i, lane in enumerate(sc.lanes()):
        pts = lane.sample(400)
        ax.plot(pts[:, 1], pts[:, 0], "k--", lw=0.7)
        ax.plot(res.X[:, i, 1], res.X[:, i, 0], lw=1.2, label=names[i])
    ax.set_xlabel("y East [m]")
    ax.set_ylabel("x North [m]")
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title("Trajectories over the lanes")
    save(fig, "trajectories.png")

    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n), sharex=True, squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        ax.plot(res.t, res.Z[:, i, Z_SN], "k", lw=1.5, label=f"S_{i} (true)")
        for j in range(n):
            if not np.all(np.isnan(res.est[:, j, i])):
                ax.plot(res.t, res.est[:, j, i], lw=0.9, label=f"estimate by {j}")
        ax.set_ylabel(f"S of {names[i]}")
        ax.legend(fontsize=7, loc="upper left")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("Path parameters S and their estimates S_hat")
    save(fig, "path_parameters.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for i in range(n):
        ax.plot(res.t, res.Z[:, i, Z_UREF], lw=1.0, label=names[i])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u_ref [m/s]")
    ax.legend()
    ax.set_title("Surge references from the coordination law")
    save(fig, "u_ref.png")

    intervals = _intervals(res)
    fig, ax = plt.subplots(figsize=(10, 0.5 * len(res.net.machines) + 1.5))  # type: ignore
    colors: dict[str, str] = {}
    palette = plt.get_cmap("tab10")
    labels = []
    for row, m in enumerate(res.net.machines):  # type: ignore[attr-defined]
        labels.append(f"{names[m.vehicle]} {m.name}")
        for start, end, state in intervals[m.index]:
            if state == m.template.initial.name or end <= start:
                continue
            if state not in colors:
                colors[state] = palette(len(colors) % 10)
            ax.broken_barh([(start, max(end - start, 0.05))], (row - 0.4, 0.8),
                           color=colors[state])
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlabel("t [s]")
    ax.set_xlim(0.0, float(res.t[-1]) if res.t.size else 1.0)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colors.values()]
    if handles:
        ax.legend(handles, list(colors), fontsize=7, loc="upper right", ncol=len(colors))
    ax.set_title("Link activation timeline (states away from the initial one)")
    save(fig, "links.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for i in range(n):
        ax.plot(res.t, np.degrees(res.theta[:, i]), lw=0.8, label=names[i])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("modem angle [deg, body frame]")
    ax.legend()
    ax.set_title("Optical modem angles")
    save(fig, "modem_angles.png")
    return written
