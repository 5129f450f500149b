"""The figures the commands write beside their tables (matplotlib's Agg backend, each file
written atomically with :func:`crane_env.io.atomic_path`):

* :func:`simulation_figure`: ``crane-env simulate --out DIR``, the lift's time series;
* :func:`pareto_figure`: ``crane-env evaluate``, each policy's mean wall energy against its
  mean lift time, the non-dominated policies joined;
* :func:`convergence_figure`: ``crane-env tune``, the best objective per CMA-ES generation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.io import atomic_path


def _save(fig, path: str | Path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=110)
    plt.close(fig)
    return path


def _finish(fig, axes, path: str | Path, title: str) -> Path:
    """Grid, title, layout, and the atomic write of a one-panel figure."""
    axes.grid(alpha=0.3)
    if title:
        axes.set_title(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _figure(rows: int, cols: int = 1, size=(7.0, 4.5)):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(rows, cols, figsize=size, squeeze=False)


def simulation_figure(traj, path: str | Path, title: str = "") -> Path:
    """Time series of a :class:`~crane_env.Trajectory`: hoist height, motor power, the fall
    tensions and the wall force / friction power."""
    fig, ax = _figure(4, 1, (7.0, 8.0))
    t = np.asarray(traj.t)
    panels = (
        ("container height (m)", [("height", lambda: traj.position[:, 2])]),
        ("motor power (kW)", [("motor", lambda: traj.motor_power / 1e3)]),
        ("fall tension (kN)", [(f"fall {k}", lambda k=k: traj.fall_tension[:, k] / 1e3)
                               for k in range(4)]),
        ("walls", [("normal force (kN)", lambda: traj.wall_force.sum(axis=1) / 1e3),
                   ("friction power (kW)", lambda: traj.wall_friction_power / 1e3)]),
    )
    for a, (label, series) in zip(ax[:, 0], panels, strict=True):
        for name, get in series:
            try:
                y = np.asarray(get(), dtype=float)
            except (AttributeError, IndexError, ValueError):
                continue  # a series this trajectory does not carry
            a.plot(t[:len(y)], y, lw=1.0, label=name)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        if len(series) > 1:
            a.legend(fontsize=7, loc="upper right")
    ax[-1, 0].set_xlabel("t (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the non-dominated points (both coordinates minimised), by the first."""
    idx = [i for i, (x, y) in enumerate(points) if math.isfinite(x) and math.isfinite(y)]
    front = [i for i in idx
             if not any(points[j][0] <= points[i][0] and points[j][1] <= points[i][1]
                        and points[j] != points[i] for j in idx)]
    return sorted(front, key=lambda i: points[i][0])


def pareto_figure(rows: Sequence[Mapping[str, Any]], path: str | Path,
                  title: str = "") -> Path:
    """``crane-env evaluate``'s summary rows: mean wall energy (friction + contact; v1: its
    ``fc_energy``) against the mean lift time, one point per policy, the Pareto front joined."""
    fig, ax = _figure(1)
    a = ax[0, 0]
    pts = []
    for r in rows:
        energy = (r["fc_energy"] if "fc_energy" in r
                  else r.get("friction_energy", math.nan) + r.get("contact_energy", math.nan))
        pts.append((float(r.get("lift_time", math.nan)), float(energy)))
    for r, (x, y) in zip(rows, pts, strict=True):
        if math.isfinite(x) and math.isfinite(y):
            a.scatter([x], [y], s=30)
            a.annotate(str(r["policy"]), (x, y), fontsize=7, xytext=(4, 3),
                       textcoords="offset points")
    front = pareto_front(pts)
    if len(front) > 1:
        a.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=0.8,
               label="Pareto front")
        a.legend(fontsize=8)
    a.set_xlabel("mean lift time (s, successful lifts)")
    a.set_ylabel("mean wall friction + contact energy (kJ)")
    return _finish(fig, a, path, title)


def convergence_figure(history: Sequence[float], path: str | Path, title: str = "") -> Path:
    """``crane-env tune``: the best train objective found after each generation."""
    fig, ax = _figure(1)
    a = ax[0, 0]
    a.plot(np.arange(1, len(history) + 1), history, "o-", ms=3)
    a.set_xlabel("CMA-ES generation")
    a.set_ylabel("best train objective (kJ)")
    return _finish(fig, a, path, title)


__all__ = ["convergence_figure", "pareto_figure", "pareto_front", "simulation_figure"]
