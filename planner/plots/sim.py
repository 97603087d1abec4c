"""Figures of a closed-loop run (:class:`planner.sim.result.SimulationResult`).

Uses :class:`matplotlib.figure.Figure` directly (no pyplot), so it works under any backend. The
wheel count comes from the result's histories (any N).
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def path_figure(result) -> Figure:
    """Commanded vs actual path in the world plane (Figures 5-6 style)."""
    fig = Figure(figsize=(6, 6))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(result.reference_pose[:, 0], result.reference_pose[:, 1], "k--", lw=1.2, label="commanded")
    ax.plot(result.pose[:, 0], result.pose[:, 1], "C0-", lw=1.2, label="simulated")
    slip = result.slipping.any(axis=1)
    if slip.any():
        ax.plot(result.pose[slip, 0], result.pose[slip, 1], "r.", ms=2, label="a wheel slips")
    ax.set_xlabel("x_w [m]")
    ax.set_ylabel("y_w [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(result.label or "closed loop")
    return fig


def history_figure(result) -> Figure:
    """Per-axis commanded and actual pose vs time, the N voltages and tractions (Figure 18 style)."""
    fig = Figure(figsize=(8, 9))
    t = result.t_s
    names = ("x_w [m]", "y_w [m]", "phi [rad]")
    for i in range(len(names)):
        ax = fig.add_subplot(5, 1, i + 1)
        ax.plot(t, result.reference_pose[:, i], "k--", lw=1.0, label="desired")
        ax.plot(t, result.pose[:, i], "C0-", lw=1.0, label="actual")
        ax.set_ylabel(names[i])
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.legend(loc="best")
            ax.set_title(result.label or "closed loop")
    n_wheels = result.voltages_V.shape[1]
    ncol = min(n_wheels, 4)
    ax = fig.add_subplot(5, 1, 4)
    for i in range(n_wheels):
        ax.plot(t, result.voltages_V[:, i], lw=1.0, label=f"E{i + 1}")
    ax.axhline(result.voltage_max_V, color="r", lw=0.8, ls=":")
    ax.axhline(-result.voltage_max_V, color="r", lw=0.8, ls=":")
    ax.set_ylabel("voltage [V]")
    ax.legend(loc="best", ncol=ncol)
    ax.grid(True, alpha=0.3)
    ax = fig.add_subplot(5, 1, 5)
    for i in range(n_wheels):
        ax.plot(t, result.traction_N[:, i] / result.traction_limit_N, lw=1.0, label=f"T{i + 1}")
    ax.axhline(1.0, color="r", lw=0.8, ls=":")
    ax.axhline(-1.0, color="r", lw=0.8, ls=":")
    ax.set_ylabel(f"T / (mu m g/{n_wheels})")
    ax.set_xlabel("t [s]")
    ax.legend(loc="best", ncol=ncol)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def write_simulation_plots(result, directory, stem: str = "simulation") -> list:
    """Write ``<stem>_path.png`` and ``<stem>_history.png`` into ``directory`` (created).

    Returns
    -------
    list of pathlib.Path
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)
    paths = []
    for name, fig in (("path", path_figure(result)), ("history", history_figure(result))):
        p = out / f"{safe}_{name}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths
