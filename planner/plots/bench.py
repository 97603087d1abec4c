"""The benchmark figure: optimal against cubic durations of a set of problems.

:func:`plot_bench` returns a :class:`matplotlib.figure.Figure` (object-oriented API, no
``pyplot``); :func:`write_bench_plot` saves it (``bench.png`` of ``omniplan bench --out DIR``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.plots.common import save


def _num(row: dict, key: str) -> float:
    v = row.get(key)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def plot_bench(rows: list) -> Figure:
    """Optimal against cubic durations of a set of problems (one point per problem and planner).

    The main comparison is with the cubic at the cones' own limits (the same limits the
    planner's cone constraints use); the problem's own cubic (e.g. Table III's, at 0.8 m/s and
    1.2 m/s^2) is added in grey.

    Parameters
    ----------
    rows : list of dict
        Keys ``problem``, ``cubic_duration_s`` (the problem's own cubic), ``cubic_cone_duration_s``
        (the cubic at the cones' own limits), ``cones_duration_s`` and ``full_duration_s`` (the
        optimal motion under the cone constraints and under the full dynamics) and ``verified``
        (of the full solve; ``cones_verified``, when present, for the cone solve). Missing or
        non-finite durations are skipped; unverified optimal motions are drawn hollow.

    Returns
    -------
    Figure
        One axes with the scatter collections (gids ``"full:verified"``, ``"full:unverified"``,
        ``"cones:verified"``, ``"cones:unverified"``, ``"own:verified"``, ``"own:unverified"``)
        and the diagonal (gid ``"diagonal"``).
    """
    fig = Figure(figsize=(7.5, 7), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    series = (("full", "cubic_cone_duration_s", "full_duration_s", "verified", "o", "tab:blue", 55,
               "optimal (full dynamics) vs cubic at the cones' limits"),
              ("cones", "cubic_cone_duration_s", "cones_duration_s", "cones_verified", "s", "tab:orange", 45,
               "optimal (cone constraints) vs cubic at the cones' limits"),
              ("own", "cubic_duration_s", "full_duration_s", "verified", "D", "0.55", 25,
               "optimal (full dynamics) vs the problem's own cubic"))
    hi = 0.0
    for name, xk, yk, vk, marker, color, size, label in series:
        for ok in (True, False):
            pts = [(_num(r, xk), _num(r, yk), r.get("problem", "")) for r in rows
                   if bool(r.get(vk, r.get("verified"))) == ok]
            pts = [p for p in pts if not (math.isnan(p[0]) or math.isnan(p[1]))]
            if not pts:
                continue
            x = np.array([p[0] for p in pts])
            y = np.array([p[1] for p in pts])
            hi = max(hi, x.max(), y.max())
            sc = ax.scatter(x, y, marker=marker, s=size, zorder=3,
                            facecolors=color if ok else "none", edgecolors=color, linewidths=1.5,
                            label=label + ("" if ok else " (NOT verified)"))
            sc.set_gid(f"{name}:{'verified' if ok else 'unverified'}")
            if name == "full":  # label the named problems; random ones would only clutter
                for xi, yi, txt in pts:
                    if not str(txt).startswith("random_"):
                        ax.annotate(str(txt), (xi, yi), xytext=(5, 4), textcoords="offset points", fontsize=7)
    hi = 1.05 * hi if hi > 0 else 1.0
    (d,) = ax.plot([0, hi], [0, hi], color="k", lw=1, label="equal duration")
    d.set_gid("diagonal")
    ax.plot([0, hi], [0, hi / 2], color="0.5", lw=0.8, ls="--", label="twice as fast")
    ax.set_xlim(0, hi)
    ax.set_ylim(0, hi)
    ax.set_aspect("equal")
    ax.set_xlabel("cubic duration $\\Delta t$ [s]")
    ax.set_ylabel("optimal duration $T$ [s]")
    ax.set_title("Time-optimal against cubic durations (below the diagonal: optimal is faster)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def write_bench_plot(rows: list, path) -> Path:
    """Write :func:`plot_bench` of the rows as a PNG file and return its path."""
    return save(plot_bench(rows), Path(path))
