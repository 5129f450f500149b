r"""Rerun recordings of lifts: a 3-D scene and the time series that explain what a lift cost.

This is the only module of :mod:`crane_env` that uses `rerun <https://rerun.io>`_ (the
optional ``viz`` extra: ``pip install 'crane_env[viz]'``, i.e. ``rerun-sdk>=0.41``); rerun is
imported lazily, inside the functions, so ``import crane_env.recording`` works without it.

A recording holds one or several *episodes*, each under its own entity tree ``/<name>/``
(``<name>`` is the policy's name), so that e.g. the best baseline and the agent on the same
scenario can be compared in one viewer. Each episode is a :class:`~crane_env.Trajectory` (from
:func:`crane_env.simulate`) or an :class:`EnvEpisode` (a trajectory rebuilt from a
``CraneLift-v0`` episode, with its reward terms). The timeline is the simulation time ``t``
(a duration). See ``docs/recording.md`` for the entity paths and the default layout.

>>> import crane_env
>>> from crane_env import recording
>>> traj = crane_env.simulate("paper", crane_env.Scenario(), 1.0, t_end=20.0)   # doctest: +SKIP
>>> recording.record_trajectory(traj, "lift.rrd", name="full_speed")            # doctest: +SKIP
>>> recording.view("lift.rrd")                                                  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.io import temp_path
from crane_env.kernel import layout as L
from crane_env.scenario import Scenario
from crane_env.simulation import Controller, Trajectory, simulate

INSTALL_HINT = ("rerun recordings need the optional 'viz' extra: pip install 'crane_env[viz]' "
                "(or pip install 'rerun-sdk>=0.41')")
MIN_RERUN = (0, 41)
APPLICATION_ID = "crane_env"
TIMELINE = "t"
#: default arrow scale of the contact forces: newtons per metre of arrow (1 m per 50 kN)
FORCE_SCALE = 50.0e3

#: time-series entities below ``/<name>/series/``: (entity, series names, unit)
SERIES: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("hoist_speed", ("reference", "actual"), "m/s"),
    ("motor/torque", ("torque",), "kN m"),
    ("motor/power", ("motor",), "kW"),
    ("friction_power", ("wall", "bearing", "floor", "wall + bearing"), "kW"),
    ("fall_tension", ("fall 0", "fall 1", "fall 2", "fall 3"), "kN"),
    ("wall_force", ("+X wall", "-X wall", "+Y wall", "-Y wall"), "kN"),
    ("floor_force", ("floor",), "kN"),
    ("displacement/xy", ("x", "y"), "mm"),
    ("displacement/z", ("z", "bottom above rim"), "m"),
    ("tilt", ("th1 (about X)", "th2 (about Y)", "th3 (about Z)"), "mrad"),
    ("velocity", ("vx", "vy", "vz"), "m/s"),
    ("acceleration", ("ax", "ay", "az"), "m/s^2"),
    ("energy", ("motor work", "potential", "kinetic", "wall friction", "wall contact",
                "floor friction", "bearing friction", "all dissipation"), "kJ"),
)
#: extra entities of an :class:`EnvEpisode` (the reward terms are its ``reward_terms`` keys)
ENV_SERIES: tuple[tuple[str, str], ...] = (
    ("reward/terms", "-"), ("reward/total", "-"), ("reward/return", "-"))

#: 3-D scene entities below ``/<name>/scene/``
SCENE: tuple[str, ...] = (
    "hold", "hold/walls", "hold/floor", "hold/rim", "container", "container/box",
    "container/spreader", "falls", "drum", "drum/body", "drum/marks", "trolley",
    "contacts/walls")

_PALETTE = np.array([
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
], dtype=np.float64)


class ViewerUnavailable(RuntimeError):
    """The rerun viewer cannot be opened here (no display, no executable, or it failed)."""


# ------------------------------------------------------------------ rerun import
def _status_text(status: int) -> str:
    """The summary's status line for ``Trajectory.status``."""
    from crane_env.kernel import STATUS_CARDAN, STATUS_OK

    if status == STATUS_OK:
        return "ok"
    if status == STATUS_CARDAN:
        return "integration stopped (Cardan singularity: pitch past 80 degrees)"
    return "integration stopped (non-finite)"


def _rerun():
    """``(rerun, rerun.blueprint)``, or an ImportError with the install hint."""
    try:
        import rerun as rr
        import rerun.blueprint as rrb
    except ImportError as exc:
        raise ImportError(INSTALL_HINT) from exc
    version = tuple(int(x) for x in re.findall(r"\d+", getattr(rr, "__version__", "0.0"))[:2])
    if version < MIN_RERUN:
        raise ImportError(f"rerun-sdk {rr.__version__} is too old; {INSTALL_HINT}")
    return rr, rrb


# ------------------------------------------------------------------ episodes
@dataclass
class EnvEpisode:
    """One ``CraneLift-v0`` episode: the lift as a :class:`~crane_env.Trajectory` (one sample
    at the reset and one after every step) and what the environment returned.

    ``reward`` (n,) and ``reward_terms`` (term -> (n,)) are those of the step that ends at each
    sample (0 at the reset sample); ``infos`` the ``info`` dicts (n); ``actions`` (n,) the
    unclipped actions applied from each sample on (the last one repeated).
    """
    trajectory: Trajectory
    reward: np.ndarray
    reward_terms: dict[str, np.ndarray]
    infos: list[dict] = field(default_factory=list)
    actions: np.ndarray | None = None
    terminated: bool = False
    truncated: bool = False
    interrupted: bool = False


Recordable = Trajectory | EnvEpisode


def _as_episode(item: Recordable) -> tuple[Trajectory, EnvEpisode | None]:
    if isinstance(item, EnvEpisode):
        return item.trajectory, item
    if isinstance(item, Trajectory):
        return item, None
    raise TypeError(f"expected a crane_env.Trajectory or an EnvEpisode, got "
                    f"{type(item).__name__}")


def entity_name(name: str) -> str:
    """A policy name as one entity-path part: letters, digits, ``_`` and ``-`` only."""
    s = re.sub(r"[^A-Za-z0-9_\-]+", "_", str(name)).strip("_") or "lift"
    if s.startswith("__"):  # rerun reserves /__properties etc.
        s = "p" + s
    return s


def policy_name(policy: Any) -> str:
    """A short name for a speed reference: ``constant_1``, a function's or a class's name."""
    if isinstance(policy, bool):
        raise TypeError("a policy is a number, a function of t or a Controller, not a bool")
    if isinstance(policy, (int, float, np.floating, np.integer)):
        return entity_name(f"constant_{float(policy):g}")
    name = getattr(policy, "name", None)
    if isinstance(name, str) and name:
        return entity_name(name)
    name = getattr(policy, "__name__", None) or type(policy).__name__
    return entity_name("policy" if name == "<lambda>" else name)


def entity_paths(name: str = "lift", env: bool = False) -> dict[str, list[str]]:
    """The entity paths of episode ``name`` in a recording: ``{"scene": [...], "series":
    [...], "summary": [...]}`` (``env``: with the reward entities of an :class:`EnvEpisode`)."""
    root = "/" + entity_name(name)
    series = [f"{root}/series/{e}" for e, _, _ in SERIES]
    if env:
        series += [f"{root}/series/{e}" for e, _ in ENV_SERIES]
    return {"scene": [f"{root}/scene/{e}" for e in SCENE], "series": series,
            "summary": [f"{root}/summary"]}


# ------------------------------------------------------------------ geometry helpers
def quaternions_xyzw(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)`` of rotation matrices ``rot`` (n, 3, 3) -> (n, 4),
    with ``w >= 0`` (Shepperd's method: the largest of the four candidates is the pivot)."""
    r = np.asarray(rot, dtype=np.float64).reshape(-1, 3, 3)
    m00, m11, m22 = r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]
    tr = m00 + m11 + m22
    cand = np.stack([tr, m00, m11, m22], axis=1)
    k = np.argmax(cand, axis=1)
    q = np.empty((len(r), 4))
    # w pivot
    s = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2.0
    qw = np.stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                   (r[:, 1, 0] - r[:, 0, 1]) / s, 0.25 * s], axis=1)
    # x pivot
    s = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 1e-300)) * 2.0
    qx = np.stack([0.25 * s, (r[:, 0, 1] + r[:, 1, 0]) / s, (r[:, 0, 2] + r[:, 2, 0]) / s,
                   (r[:, 2, 1] - r[:, 1, 2]) / s], axis=1)
    # y pivot
    s = np.sqrt(np.maximum(1.0 - m00 + m11 - m22, 1e-300)) * 2.0
    qy = np.stack([(r[:, 0, 1] + r[:, 1, 0]) / s, 0.25 * s, (r[:, 1, 2] + r[:, 2, 1]) / s,
                   (r[:, 0, 2] - r[:, 2, 0]) / s], axis=1)
    # z pivot
    s = np.sqrt(np.maximum(1.0 - m00 - m11 + m22, 1e-300)) * 2.0
    qz = np.stack([(r[:, 0, 2] + r[:, 2, 0]) / s, (r[:, 1, 2] + r[:, 2, 1]) / s, 0.25 * s,
                   (r[:, 1, 0] - r[:, 0, 1]) / s], axis=1)
    for i, qi in enumerate((qw, qx, qy, qz)):
        sel = k == i
        q[sel] = qi[sel]
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def tension_colors(tension: np.ndarray, reference: float) -> np.ndarray:
    """RGB (uint8) for fall tensions: blue (slack) - green (``reference``, the static share) -
    yellow - red (2 x ``reference`` and above)."""
    x = np.clip(np.asarray(tension, dtype=np.float64) / (2.0 * reference), 0.0, 1.0)
    stops = np.array([0.0, 0.5, 0.75, 1.0])
    rgb = np.array([(40, 90, 230), (40, 190, 70), (240, 200, 30), (230, 30, 30)], float)
    out = np.stack([np.interp(x, stops, rgb[:, c]) for c in range(3)], axis=-1)
    return out.round().astype(np.uint8)


def contact_arrows(traj: Trajectory, force_scale: float = FORCE_SCALE):
    """Wall-contact arrows of every sample: ``(counts (n,), origins (m, 3), vectors (m, 3),
    forces (m,))`` for the corners whose wall normal force is > 0.

    The arrow starts at the corner and points into the cell, ``force / force_scale`` metres
    long. The trajectory gives one normal force per corner (X and Y walls added); it is split
    between the X and Y walls the corner penetrates in proportion to ``depth ** n`` (Hertz law,
    ``n`` the wall exponent), or pointed at the cell's axis when no penetration is found.
    """
    p = traj.params
    corners = traj.corner_positions()  # (n, 8, 3)
    fn = traj.corner_normal_force  # (n, 8)
    ship = traj.ship_position[:, None, :]
    wx = p[L.P_LX] + p[L.P_GAPX]
    wy = p[L.P_LY] + p[L.P_GAPY]
    rel = corners - ship
    pen = np.stack([np.maximum(rel[..., 0] - wx, 0.0), np.maximum(-wx - rel[..., 0], 0.0),
                    np.maximum(rel[..., 1] - wy, 0.0), np.maximum(-wy - rel[..., 1], 0.0)], -1)
    nw = p[L.P_NW] if p[L.P_NW] > 0 else 1.5
    dx = pen[..., 1] - pen[..., 0]  # the +X wall pushes towards -X
    dy = pen[..., 3] - pen[..., 2]
    w_x = np.abs(dx) ** nw
    w_y = np.abs(dy) ** nw
    tot = w_x + w_y
    direction = np.zeros(corners.shape)
    has = tot > 0.0
    direction[..., 0] = np.where(has, np.sign(dx) * w_x / np.where(has, tot, 1.0), 0.0)
    direction[..., 1] = np.where(has, np.sign(dy) * w_y / np.where(has, tot, 1.0), 0.0)
    # fallback: towards the cell's axis
    inward = -rel[..., :2]
    norm = np.linalg.norm(inward, axis=-1, keepdims=True)
    inward = inward / np.where(norm > 0.0, norm, 1.0)
    direction[..., :2] = np.where(has[..., None], direction[..., :2], inward)
    touching = fn > 0.0
    counts = touching.sum(axis=1)
    forces = fn[touching]
    origins = corners[touching]
    vectors = direction[touching] * (forces / force_scale)[:, None]
    return counts, origins, vectors, forces


def _drum(traj: Trajectory) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Drum centre (n, 3), angle (n,), length and radius: a schematic drum with its axis along
    X at the upper ends of falls 0 and 2 (the falls leave it tangentially at ``y = -b``)."""
    p = traj.params
    ends = traj.fall_endpoints()[:, :, 1, :]  # (n, 4, 3) upper ends
    r10 = float(p[L.P_R10])
    centre = 0.5 * (ends[:, 0] + ends[:, 2])
    centre[:, 1] -= r10
    length = float(abs(p[L.P_AX_R] - p[L.P_AX_L]) + 0.6)
    return centre, traj.states[:, L.S_PHI10].copy(), length, r10


# ------------------------------------------------------------------ series data
def _hook_speed_scale(p: np.ndarray) -> float:
    """Hook speed (m/s) at the synchronous motor speed: ``w0 r10 / (2 u)``."""
    return float(p[L.P_W0] * p[L.P_R10] / (2.0 * p[L.P_U]))


def series_values(traj: Trajectory) -> dict[str, np.ndarray]:
    """The values (n, k) of every :data:`SERIES` entity, in its unit."""
    p = traj.params
    e = traj.energy
    rel = traj.relative_position
    rim = traj.ship_position[:, 2] + p[L.P_DEPTH]
    bottom = traj.corner_positions()[:, :4, 2].min(axis=1) - rim
    kj = 1e-3
    out = {
        "hoist_speed": np.column_stack([traj.speed_reference * _hook_speed_scale(p),
                                        traj.hoist_speed]),
        "motor/torque": traj.motor_torque[:, None] * 1e-3,
        "motor/power": traj.motor_power[:, None] * 1e-3,
        "friction_power": np.column_stack([
            traj.wall_friction_power, traj.bearing_friction_power, traj.floor_friction_power,
            traj.friction_power]) * 1e-3,
        "fall_tension": traj.fall_tension * 1e-3,
        "wall_force": traj.wall_force * 1e-3,
        "floor_force": traj.floor_force.sum(axis=1)[:, None] * 1e-3,
        "displacement/xy": rel[:, :2] * 1e3,
        "displacement/z": np.column_stack([rel[:, 2], bottom]),
        "tilt": traj.orientation * 1e3,
        "velocity": traj.velocity,
        "acceleration": traj.acceleration,
        "energy": np.column_stack([
            e["motor_work"], e["potential"], e["kinetic"], e["wall_friction"],
            e["wall_contact"], e["floor_friction"], e["bearing_friction"],
            e["dissipation"]]) * kj,
    }
    for ent, names, _ in SERIES:
        assert out[ent].shape == (len(traj.t), len(names)), ent
    return out


def _series_colors(k: int, policy_index: int) -> np.ndarray:
    """Colours of ``k`` series of the ``policy_index``-th episode: the same hues for every
    episode, lighter / darker per episode so that two episodes can be told apart."""
    base = _PALETTE[np.arange(k) % len(_PALETTE)]
    shade = policy_index % 3
    if shade == 1:
        base = base + 0.5 * (255.0 - base)
    elif shade == 2:
        base = 0.55 * base
    return base.round().astype(np.uint8)


def _failure_text(code) -> str:
    """``info["failure"]`` (an integer code of v0 and v1; a name in older records) as text."""
    from crane_env.envs.spec import FAILURES

    if isinstance(code, str):
        return code or "none"
    return FAILURES[int(code)] or "none"


def _summary(name: str, traj: Trajectory, ep: EnvEpisode | None) -> str:
    def f(x, unit, scale=1.0, fmt=".3g"):
        return "n/a" if x is None or not math.isfinite(x) else f"{x * scale:{fmt}} {unit}"

    e = traj.energy
    lines = [f"# {name}", "", f"* samples: {len(traj.t)}, duration {traj.t[-1]:.2f} s, "
             f"control period {traj.control_period:g} s, RK4 step {traj.dt:g} s",
             f"* status: {_status_text(traj.status)}"]
    if len(traj.t) > 1:
        rows = [
            ("lift-off", f(traj.lift_off_time(), "s")),
            ("rim clear (top)", f(traj.rim_clear_time(), "s")),
            ("hold exit (bottom)", f(traj.hold_exit_time(), "s")),
            ("lifting power", f(_safe(traj.lifting_power), "kW", 1e-3)),
            ("mean wall-friction power in the hold", f(_safe(traj.mean_wall_friction_power),
                                                       "kW", 1e-3)),
            ("motor work", f(float(e["motor_work"][-1]), "kJ", 1e-3)),
            ("wall friction energy", f(float(e["wall_friction"][-1]), "kJ", 1e-3)),
            ("wall contact energy", f(float(e["wall_contact"][-1]), "kJ", 1e-3)),
            ("peak fall tension (samples)", f(float(traj.fall_tension.max()), "kN", 1e-3)),
            ("peak wall force (samples)", f(float(traj.wall_force.max()), "kN", 1e-3)),
        ]
        for label, attr in (("peak fall tension (every RK4 step)", "peak_fall_tension"),
                            ("peak corner force (every RK4 step)", "peak_corner_force")):
            if hasattr(type(traj), attr):  # the kernel's per-period peaks, where it has them
                rows.append((label, f(_safe(lambda a=attr: np.max(getattr(traj, a))), "kN",
                                      1e-3)))
        lines += ["", "| quantity | value |", "|---|---|"]
        lines += [f"| {k} | {v} |" for k, v in rows]
    if ep is not None:
        last = ep.infos[-1] if ep.infos else {}
        lines += ["", "## environment", "", f"* return: {float(ep.reward.sum()):.4g}",
                  f"* terminated: {ep.terminated}, truncated: {ep.truncated}"
                  + (", interrupted" if ep.interrupted else ""),
                  f"* success: {last.get('is_success', 'n/a')}, failure: "
                  f"{_failure_text(last.get('failure', 0))}", "",
                  "| reward term | sum |", "|---|---|"]
        lines += [f"| {k} | {float(v.sum()):.4g} |" for k, v in ep.reward_terms.items()]
    lines += ["", "## scenario", "", "| field | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in traj.scenario.to_dict().items()]
    return "\n".join(lines) + "\n"


def _safe(fn: Callable[[], float]) -> float:
    """``fn()``, or NaN where it is undefined (e.g. a lift that never left the hold)."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return float(fn())
    except (ValueError, IndexError, ZeroDivisionError, FloatingPointError):
        return math.nan


# ------------------------------------------------------------------ logging
def _log_static_scene(rec, rr, root: str, traj: Trajectory) -> None:
    p = traj.params
    lx, ly, lz = (float(p[i]) for i in (L.P_LX, L.P_LY, L.P_LZ))
    wx, wy = lx + float(p[L.P_GAPX]), ly + float(p[L.P_GAPY])
    depth = float(p[L.P_DEPTH])
    th = 0.05  # wall thickness (m), outside the inner faces
    rec.log(f"{root}/scene", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(f"{root}/scene/hold/walls", rr.Boxes3D(
        centers=[(wx + th, 0, depth / 2), (-wx - th, 0, depth / 2),
                 (0, wy + th, depth / 2), (0, -wy - th, depth / 2)],
        half_sizes=[(th, wy + 2 * th, depth / 2), (th, wy + 2 * th, depth / 2),
                    (wx + 2 * th, th, depth / 2), (wx + 2 * th, th, depth / 2)],
        colors=[(150, 160, 175)] * 4, labels=["+X wall", "-X wall", "+Y wall", "-Y wall"],
        show_labels=False), static=True)
    rec.log(f"{root}/scene/hold/floor", rr.Boxes3D(
        centers=[(0, 0, -0.05)], half_sizes=[(wx + 2 * th, wy + 2 * th, 0.05)],
        colors=[(90, 95, 105)], fill_mode="solid", labels=["floor (container below)"],
        show_labels=False), static=True)
    rim = [(wx, wy, depth), (-wx, wy, depth), (-wx, -wy, depth), (wx, -wy, depth),
           (wx, wy, depth)]
    rec.log(f"{root}/scene/hold/rim", rr.LineStrips3D([rim], colors=[(230, 230, 60)],
                                                      radii=0.03, labels=["rim"]),
            static=True)
    mass = float(traj.scenario.cargo_mass)
    rec.log(f"{root}/scene/container/box", rr.Boxes3D(
        half_sizes=[(lx, ly, lz)], colors=[(200, 90, 40)], fill_mode="solid",
        labels=[f"container {mass / 1e3:g} t"], show_labels=False), static=True)
    az = float(p[L.P_AZ])
    hh = max(0.5 * (az - lz), 0.1)
    rec.log(f"{root}/scene/container/spreader", rr.Boxes3D(
        centers=[(0, 0, lz + hh)], half_sizes=[(lx, 0.9 * ly, hh)], colors=[(240, 200, 30)],
        fill_mode="solid", labels=["spreader"], show_labels=False), static=True)
    _, _, length, r10 = _drum(traj)
    s45 = math.sqrt(0.5)
    rec.log(f"{root}/scene/drum/body", rr.Cylinders3D(
        lengths=[length], radii=[r10], quaternions=[(0.0, s45, 0.0, s45)],
        colors=[(120, 120, 130)], fill_mode="solid", labels=["drum"], show_labels=False),
        static=True)
    half = 0.5 * length + 0.01
    marks = [[(x, 0.0, 0.0), (x, 0.0, r10 * 1.05)] for x in (-half, half)]
    marks += [[(x, 0.0, 0.0), (x, r10 * 1.05, 0.0)] for x in (-half, half)]
    marks.append([(-half, 0.0, r10 * 1.02), (half, 0.0, r10 * 1.02)])
    rec.log(f"{root}/scene/drum/marks", rr.LineStrips3D(
        marks, colors=[(230, 30, 30)] * 2 + [(240, 240, 240)] * 2 + [(230, 30, 30)],
        radii=0.025), static=True)
    upper = traj.fall_endpoints()[0, :, 1, :]
    rec.log(f"{root}/scene/trolley", rr.Points3D(
        upper[[1, 3]], radii=0.2, colors=[(80, 80, 90)],
        labels=["trolley end, fall 1", "trolley end, fall 3"], show_labels=False),
        static=True)


def _log_temporal_scene(rec, rr, root: str, traj: Trajectory, force_scale: float,
                        fall_radius: float) -> None:
    t = traj.t
    n = len(t)
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    p = traj.params
    rec.send_columns(f"{root}/scene/hold", indexes=times,
                     columns=rr.Transform3D.columns(translation=traj.ship_position))
    rot = traj.rotation()
    centre = traj.position - np.einsum("nij,j->ni", rot, p[L.P_COM:L.P_COM + 3])
    rec.send_columns(f"{root}/scene/container", indexes=times,
                     columns=rr.Transform3D.columns(translation=centre,
                                                    quaternion=quaternions_xyzw(rot)))
    ends = traj.fall_endpoints()  # (n, 4, 2, 3)
    ref = float(p[L.P_MASS] * p[L.P_G] / 4.0) or 1.0
    colors = tension_colors(traj.fall_tension, ref).reshape(n * 4, 3)
    labels = [f"fall {j}: {traj.fall_tension[i, j] / 1e3:.0f} kN"
              for i in range(n) for j in range(4)]
    rec.send_columns(f"{root}/scene/falls", indexes=times,
                     columns=rr.LineStrips3D.columns(
                         strips=ends[:, :, ::-1, :].reshape(n * 4, 2, 3), colors=colors,
                         labels=labels, radii=np.full(n * 4, fall_radius, np.float32),
                     ).partition([4] * n))
    centre_d, phi, _, _ = _drum(traj)
    quat = np.column_stack([np.sin(0.5 * phi), np.zeros(n), np.zeros(n), np.cos(0.5 * phi)])
    rec.send_columns(f"{root}/scene/drum", indexes=times,
                     columns=rr.Transform3D.columns(translation=centre_d, quaternion=quat))
    counts, origins, vectors, forces = contact_arrows(traj, force_scale)
    if counts.sum() == 0:
        origins = np.zeros((0, 3))
        vectors = np.zeros((0, 3))
    rec.send_columns(f"{root}/scene/contacts/walls", indexes=times,
                     columns=rr.Arrows3D.columns(
                         origins=origins, vectors=vectors,
                         labels=[f"{f / 1e3:.0f} kN" for f in forces],
                         colors=np.tile(np.array([[230, 40, 200]], np.uint8),
                                        (len(forces), 1)),
                         radii=np.full(len(forces), 0.04, np.float32),
                     ).partition(counts.tolist()))


def _log_series(rec, rr, root: str, traj: Trajectory, ep: EnvEpisode | None, label: str,
                index: int) -> None:
    times = [rr.TimeColumn(TIMELINE, duration=traj.t)]
    values = series_values(traj)
    items = [(ent, names, values[ent]) for ent, names, _ in SERIES]
    if ep is not None:
        terms = list(ep.reward_terms)
        if terms:
            items.append(("reward/terms", tuple(terms),
                          np.column_stack([ep.reward_terms[k] for k in terms])))
        items.append(("reward/total", ("reward",), ep.reward[:, None]))
        items.append(("reward/return", ("return",), np.cumsum(ep.reward)[:, None]))
    for ent, names, vals in items:
        path = f"{root}/series/{ent}"
        shown = [f"{label}: {s}" if label else s for s in names]
        rec.log(path, rr.SeriesLines(names=shown, colors=_series_colors(len(names), index)),
                static=True)
        rec.send_columns(path, indexes=times,
                         columns=rr.Scalars.columns(scalars=np.asarray(vals, np.float64)))


def _blueprint(rrb, roots: Sequence[str], env_roots: Sequence[str]):
    def ts(title: str, ent: str, roots_: Sequence[str] = roots):
        return rrb.TimeSeriesView(name=title, origin="/",
                                  contents=[f"{r}/series/{ent}/**" for r in roots_])

    units = {ent: unit for ent, _, unit in SERIES}

    def v(ent: str, title: str):
        return ts(f"{title} ({units[ent]})", ent)

    tabs = [
        rrb.Vertical(v("hoist_speed", "Hoist speed: reference vs actual"),
                     v("motor/power", "Motor power"), v("friction_power", "Friction power"),
                     v("wall_force", "Wall contact force per wall"), name="overview"),
        rrb.Vertical(v("hoist_speed", "Hoist speed"), v("motor/torque", "Motor torque"),
                     v("motor/power", "Motor power"), v("friction_power", "Friction power"),
                     name="drive"),
        rrb.Vertical(v("fall_tension", "Fall tension"), v("wall_force", "Wall contact force"),
                     v("floor_force", "Floor force"), name="loads"),
        rrb.Vertical(v("displacement/xy", "Container offset in the cell"),
                     v("displacement/z", "Container height"), v("tilt", "Tilt"),
                     v("velocity", "Velocity"), v("acceleration", "Acceleration"),
                     name="motion"),
    ]
    cost = [v("energy", "Cumulative energy"), v("friction_power", "Friction power")]
    if env_roots:
        cost += [ts("Reward terms (per step)", "reward/terms", env_roots),
                 ts("Reward (per step)", "reward/total", env_roots),
                 ts("Return (cumulative)", "reward/return", env_roots)]
    tabs.append(rrb.Vertical(*cost, name="cost"))
    tabs.append(rrb.Vertical(*[rrb.TextDocumentView(name=r.strip("/"), origin=f"{r}/summary")
                               for r in roots], name="summary"))
    scenes = [rrb.Spatial3DView(name=f"{r.strip('/')}: 3-D", origin=f"{r}/scene")
              for r in roots]
    left = scenes[0] if len(scenes) == 1 else rrb.Grid(*scenes, name="scenes")
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Tabs(*tabs, name="plots"),
                                        column_shares=[2, 3]), collapse_panels=True)


def record_trajectories(episodes: Mapping[str, Recordable], path: str | Path, *,
                        force_scale: float = FORCE_SCALE, fall_radius: float = 0.03,
                        blueprint: bool = True) -> Path:
    """Write episodes to one ``.rrd`` file, each under ``/<name>/``; returns the path.

    ``episodes`` maps a name (the policy's; made an entity-path part by :func:`entity_name`)
    to a :class:`~crane_env.Trajectory` or an :class:`EnvEpisode`. ``force_scale``: newtons per
    metre of contact-force arrow; ``fall_radius``: drawn radius of the falls (m).
    ``blueprint``: send the default layout (3-D views beside tabs of plots).

    The file is written while logging and flushed after every episode; it is closed (and
    complete) even when logging fails part-way.
    """
    rr, rrb = _rerun()
    if not isinstance(episodes, Mapping) or not episodes:
        raise ValueError("episodes must be a non-empty mapping name -> Trajectory/EnvEpisode")
    if not (isinstance(force_scale, (int, float)) and force_scale > 0):
        raise ValueError(f"force_scale must be a positive number of N per m, got "
                         f"{force_scale!r}")
    items: list[tuple[str, Trajectory, EnvEpisode | None]] = []
    seen: set[str] = set()
    for name, item in episodes.items():
        traj, ep = _as_episode(item)
        if len(traj.t) == 0:
            raise ValueError(f"episode {name!r} has no samples")
        root = "/" + entity_name(name)
        base, k = root, 2
        while root in seen:
            root = f"{base}_{k}"
            k += 1
        seen.add(root)
        items.append((root, traj, ep))
    roots = [r for r, _, _ in items]
    env_roots = [r for r, _, ep in items if ep is not None]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    rec = rr.RecordingStream(APPLICATION_ID)
    bp = _blueprint(rrb, roots, env_roots) if blueprint else None
    rec.save(tmp, default_blueprint=bp)
    ok = False
    try:
        several = len(items) > 1
        for index, (root, traj, ep) in enumerate(items):
            rec.log(f"{root}/summary", rr.TextDocument(_summary(root.strip("/"), traj, ep),
                                                       media_type="text/markdown"),
                    static=True)
            _log_series(rec, rr, root, traj, ep, root.strip("/") if several else "", index)
            _log_static_scene(rec, rr, root, traj)
            _log_temporal_scene(rec, rr, root, traj, float(force_scale), fall_radius)
            rec.flush()
        ok = True
    finally:
        rec.disconnect()
        if tmp.exists():
            # a complete recording replaces the file; a partial one (logging failed) never
            # replaces an earlier recording: it goes to <stem>.partial.rrd beside it
            dest = path if ok or not path.exists() else path.with_name(f"{path.stem}.partial"
                                                                       f"{path.suffix}")
            os.replace(tmp, dest)
    return path


def record_trajectory(traj: Recordable, path: str | Path, name: str = "lift",
                      **kwargs: Any) -> Path:
    """Write one episode (a Trajectory or an :class:`EnvEpisode`) under ``/<name>/``; see
    :func:`record_trajectories` for the keyword arguments."""
    return record_trajectories({name: traj}, path, **kwargs)


# ------------------------------------------------------------------ simulate and record
def _scenario(scenario: Scenario | Mapping | None) -> Scenario:
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        return Scenario.from_dict(dict(scenario))
    raise TypeError(f"scenario must be a Scenario, a dict of its fields or None, got "
                    f"{type(scenario).__name__}")


def record_policies(policies: Mapping[str, Any], scenario: Scenario | Mapping | None = None,
                    out: str | Path = "lift.rrd", config: Any = "paper", t_end: float = 20.0,
                    dt: float | None = None, **kwargs: Any) -> Path:
    """Simulate each policy (name -> speed reference: a number, ``f(t)`` or a
    :class:`~crane_env.Controller`) on the same scenario and record them in one file."""
    sc = _scenario(scenario)
    trajs = {name: simulate(config, sc, pol, t_end=t_end, dt=dt)
             for name, pol in policies.items()}
    return record_trajectories(trajs, out, **kwargs)


def record_policy(policy: float | Callable[[float], float] | Controller,
                  scenario: Scenario | Mapping | None = None, out: str | Path = "lift.rrd",
                  config: Any = "paper", t_end: float = 20.0, name: str | None = None,
                  dt: float | None = None, **kwargs: Any) -> Path:
    """Simulate one lift under ``policy`` and record it; the CLI's ``crane-env record``.

    ``policy``: constant speed reference in [-1, 1], a function of time, or a
    :class:`~crane_env.Controller`; ``scenario``: a :class:`~crane_env.Scenario`, a dict of its
    fields or None (the reference case); ``config``: a CraneConfig or a profile name / YAML
    path; ``name``: the entity tree (default :func:`policy_name`). Returns the file's path.
    """
    name = policy_name(policy) if name is None else name
    return record_policies({name: policy}, scenario, out, config, t_end, dt=dt, **kwargs)


# ------------------------------------------------------------------ environment episodes
def _policy_fn(policy: Any) -> Callable[[np.ndarray], Any]:
    if isinstance(policy, (int, float, np.floating, np.integer)) and not isinstance(policy,
                                                                                     bool):
        value = np.array([float(policy)], dtype=np.float32)
        return lambda obs: value
    predict = getattr(policy, "predict", None)
    if callable(predict):  # Stable-Baselines3 model
        return lambda obs: predict(obs, deterministic=True)[0]
    if callable(policy):
        return policy
    raise TypeError("policy must be a number, a callable obs -> action or an object with "
                    f"predict(obs, deterministic=True), got {type(policy).__name__}")


def _lift_task(env: Any):
    task = getattr(getattr(env, "unwrapped", env), "task", None)
    need = ("ys", "ps", "aux", "t", "config", "scenarios", "control_period", "dt")
    if task is None or not all(hasattr(task, a) for a in need):
        raise TypeError("record_env_episode needs a CraneLift-v0 environment (CraneLiftEnv, "
                        "whose .unwrapped.task is the LiftTask with ys, ps, aux, t, config, "
                        f"scenarios, control_period, dt); got {type(env).__name__}")
    return task


def run_env_episode(env: Any, policy: Any, seed: int | None = None,
                    options: dict | None = None, max_steps: int | None = None) -> EnvEpisode:
    """Run one episode of a ``CraneLift-v0`` env under ``policy`` and rebuild its lift.

    ``env``: a CraneLift-v0 env (``gymnasium.make("CraneLift-v0", ...)``) or the id / kwargs
    are given by :func:`record_env_episode`; ``policy``: a number (constant action), a
    callable ``obs -> action`` or an SB3 model (``predict(obs, deterministic=True)``).
    Stops at termination, truncation or after ``max_steps`` steps. On an exception (or
    Ctrl-C) part-way, the episode so far is returned in the exception's ``episode``
    attribute.
    """
    from crane_env.kernel import evaluate

    act = _policy_fn(policy)
    obs, info = env.reset(seed=seed, options=options)
    task = _lift_task(env)
    ys, auxs, ts, actions = [task.ys[0].copy()], [task.aux[0].copy()], [float(task.t[0])], []
    infos = [dict(info)]
    terms_names = [k[len("reward_"):] for k in info if k.startswith("reward_")]
    rewards = [0.0]
    terminated = truncated = False
    interrupted = False
    try:
        steps = 0
        while not (terminated or truncated) and (max_steps is None or steps < max_steps):
            a = act(obs)
            actions.append(float(np.asarray(a, dtype=np.float64).reshape(-1)[0]))
            obs, r, terminated, truncated, info = env.step(a)
            steps += 1
            ys.append(task.ys[0].copy())
            auxs.append(task.aux[0].copy())
            ts.append(float(task.t[0]))
            rewards.append(float(r))
            infos.append(dict(info))
    except BaseException as exc:
        interrupted = True
        ep = _env_episode(task, ys, auxs, ts, actions, rewards, infos, terms_names, evaluate,
                          terminated, truncated, interrupted)
        try:
            exc.episode = ep  # type: ignore[attr-defined]
        except AttributeError:
            pass
        raise
    return _env_episode(task, ys, auxs, ts, actions, rewards, infos, terms_names, evaluate,
                        terminated, truncated, interrupted)


def _env_episode(task, ys, auxs, ts, actions, rewards, infos, terms_names, evaluate,
                 terminated, truncated, interrupted) -> EnvEpisode:
    n = len(ys)
    ys_a = np.array(ys)
    aux_a = np.array(auxs)
    p = task.ps[0].copy()
    acts = np.array(actions[:n - 1] + [actions[-1] if actions else 0.0])
    refs = np.clip(acts, -1.0, 1.0)
    dys = np.zeros_like(ys_a)
    scratch = np.zeros(L.N_AUX)
    w0 = p[L.P_W0]
    for i in range(n):  # derivatives at each sample, under the command held before it
        cmd = refs[max(i - 1, 0)] * w0  # as simulate(): row 0 under the first command
        evaluate(ts[i], ys_a[i].copy(), p, cmd, dys[i], scratch)
    traj = Trajectory(config=task.config, scenario=task.scenarios[0], dt=float(task.dt),
                      control_period=float(task.control_period), t=np.array(ts),
                      states=ys_a, aux=aux_a, derivatives=dys, speed_reference=refs,
                      params=p)
    terms = {k: np.array([float(inf.get(f"reward_{k}", 0.0)) for inf in infos[:n]])
             for k in terms_names}
    return EnvEpisode(trajectory=traj, reward=np.array(rewards[:n]), reward_terms=terms,
                      infos=list(infos[:n]), actions=acts, terminated=bool(terminated),
                      truncated=bool(truncated), interrupted=interrupted)


def make_env(env_id: str = "CraneLift-v0", **kwargs: Any):
    """``gymnasium.make(env_id, **kwargs)``, registering crane_env's environments first."""
    import gymnasium

    from crane_env.envs import register_envs

    register_envs()
    return gymnasium.make(env_id, **kwargs)


def record_env_episode(env: Any, policy: Any, seed: int | None = None,
                       path: str | Path = "episode.rrd", name: str = "agent",
                       options: dict | None = None, max_steps: int | None = None,
                       env_kwargs: Mapping[str, Any] | None = None,
                       **kwargs: Any) -> Path:
    """Run one environment episode under ``policy`` and record it (with its reward terms)
    under ``/<name>/``; returns the path.

    ``env``: a ``CraneLift-v0`` env, or its id (then made with ``env_kwargs``). See
    :func:`run_env_episode` for ``policy``, ``seed``, ``options`` and ``max_steps``. If the
    episode is interrupted (an exception or Ctrl-C), the part that ran is recorded before the
    exception propagates.
    """
    own = isinstance(env, str)
    if own:
        env = make_env(env, **dict(env_kwargs or {}))
    try:
        try:
            ep = run_env_episode(env, policy, seed=seed, options=options, max_steps=max_steps)
        except BaseException as exc:
            partial = getattr(exc, "episode", None)
            if partial is not None:
                record_trajectories({name: partial}, path, **kwargs)
            raise
        return record_trajectories({name: ep}, path, **kwargs)
    finally:
        if own:
            env.close()


# ------------------------------------------------------------------ viewer
def rerun_executable() -> str | None:
    """The ``rerun`` command next to this Python (a virtual environment's) or on PATH."""
    exe = "rerun.exe" if os.name == "nt" else "rerun"
    local = Path(sys.executable).parent / exe
    if local.is_file() and os.access(local, os.X_OK):
        return str(local)
    return shutil.which("rerun")


def has_display() -> bool:
    """Whether a native window can open: always on Windows and macOS; on other systems only
    with ``DISPLAY`` or ``WAYLAND_DISPLAY`` set."""
    if sys.platform.startswith(("win", "darwin")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class RecordingError(ValueError):
    """A file that is not a complete rerun recording."""


def check_recording(path: str | Path) -> Path:
    """``path`` if it is a readable, complete ``.rrd`` file; otherwise
    ``FileNotFoundError`` (no file) or :class:`RecordingError` saying what is wrong."""
    import warnings

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no recording at {path}")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if not head.startswith(b"RRF"):
        raise RecordingError(f"{path} is not a rerun recording: an .rrd file starts with the "
                             f"bytes 'RRF2', this one with {head!r}")
    try:
        from rerun.chunk import RrdReader
    except ImportError:  # an older rerun-sdk: the viewer reports what it finds
        return path
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            RrdReader(path)
        except Exception as exc:
            raise RecordingError(f"{path} cannot be read as a rerun recording: {exc}") from None
    if any("footer" in str(w.message) for w in caught):
        raise RecordingError(f"{path} is incomplete (no footer: truncated, or still being "
                             "written); `rerun rrd verify` checks a file, `rerun "
                             f"{path.name}` shows whatever part of it can be read")
    return path


def view(path: str | Path, *, web: bool = False, wait: bool = False,
         port: int = 9090) -> subprocess.Popen:
    """Open a recording in the rerun viewer; returns the viewer process.

    ``web=True`` serves it to a browser instead (``rerun --web-viewer``; open
    ``http://localhost:<port>``), which works on a headless machine. ``wait``: block until the
    viewer exits. Raises :class:`ViewerUnavailable` with what to do instead where no viewer can
    open (no display, no ``rerun`` executable, or the viewer exits at once), and
    ``FileNotFoundError`` for a missing file and :class:`RecordingError` for a file that is
    not a complete recording.
    """
    path = check_recording(path)
    exe = rerun_executable()
    if exe is None:
        raise ViewerUnavailable(f"the 'rerun' viewer executable was not found; {INSTALL_HINT}")
    if not web and not has_display():
        raise ViewerUnavailable(
            f"no display here (DISPLAY / WAYLAND_DISPLAY unset): cannot open the native rerun "
            f"viewer. Copy {path} to a machine with a display and run `rerun {path.name}`, or "
            f"serve it to a browser from here: `rerun --web-viewer {path}` (view(path, "
            f"web=True) / `crane-env view --web`) and open http://localhost:{port} (over ssh: "
            f"ssh -L {port}:localhost:{port} -L 9876:localhost:9876 <this host>).")
    cmd = [exe, str(path)]
    if web:
        cmd += ["--web-viewer", "--web-viewer-port", str(int(port))]
    log = tempfile.TemporaryFile(mode="w+")  # not a pipe: a full pipe would stall the viewer
    proc = subprocess.Popen(cmd, stderr=log)
    deadline = time.monotonic() + 1.5
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    if proc.poll() is not None and proc.returncode != 0:
        log.seek(0)
        err = log.read().strip()
        raise ViewerUnavailable(f"the rerun viewer exited at once (code {proc.returncode}): "
                                f"{err[-2000:]}\nTry view(path, web=True) or `rerun {path}` on "
                                "a machine with a display.")
    if web:
        print(f"rerun web viewer: http://localhost:{port} (serving {path}; Ctrl-C to stop)")
    if wait:
        proc.wait()
    return proc


# ------------------------------------------------------------------ command line and demo
def resolve_policy(spec: str, **options: Any) -> tuple[str | None, Any]:
    """A ``--policy`` argument: ``[NAME=]VALUE`` where VALUE is a number (constant speed
    reference / action), ``module:attribute`` (a Controller, a function, an SB3 model...; a
    class is instantiated without arguments) or, as in ``crane-env evaluate``, a baseline name
    (``tuned``), a saved agent's run directory or a committed agent's name (``ppo``), which
    ``baselines.base.as_policy`` resolves (``options``, e.g. ``normalize=False``, go to it).
    Returns ``(NAME or None, policy)``."""
    name, sep, value = spec.partition("=")
    if not sep:
        name, value = None, spec
    value = value.strip()
    try:
        return name, float(value)
    except ValueError:
        pass
    module, sep, attr = value.partition(":")
    if sep and module and attr and not Path(value).exists():
        import importlib

        obj: Any = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
        if isinstance(obj, type):
            obj = obj()
        return name or attr.split(".")[-1], obj
    return name or entity_name(Path(value).name or value), _hoist_policy(spec, value, options)


def _hoist_policy(spec: str, value: str, options: dict) -> Any:
    """A baseline or a saved agent through ``baselines.base.as_policy`` (the same policy specs
    as ``crane-env evaluate``)."""
    import importlib.util

    if importlib.util.find_spec("baselines") is None:
        raise ValueError(f"--policy {spec!r}: expected a number or module:attribute (baseline "
                         "names and saved agents need the baselines package)")
    from baselines.base import as_policy

    try:
        return as_policy(value, **options)
    except (ValueError, RuntimeError, FileNotFoundError) as exc:
        raise ValueError(f"--policy {spec!r}: expected a number, module:attribute, a baseline "
                         f"name or a saved agent; {exc}") from None


def _expand_specs(specs: Sequence[str]) -> list[str]:
    """``--policy`` values as ``crane-env evaluate`` reads them: ``all`` is every baseline and
    a comma-separated list is several policies (a ``NAME=`` spec is taken as it is)."""
    import importlib.util

    out: list[str] = []
    for spec in specs:
        if "=" in spec or ("," not in spec and spec.strip() != "all"):
            out.append(spec)
        elif importlib.util.find_spec("baselines") is not None:
            from baselines.cli import policy_list

            out.extend(policy_list(spec))
        else:
            out.extend(s.strip() for s in spec.split(",") if s.strip())
    return out


class HoistPolicyFn:
    """A batched hoist policy (``reset(n)``, ``act(obs (n, 25)) -> (n, 1)``) as the callable
    ``obs -> action`` of one env episode; reset for a new episode by :func:`run_env_episode`'s
    callers (it resets itself at construction)."""

    def __init__(self, policy: Any):
        self.policy = policy
        self.name = getattr(policy, "name", type(policy).__name__)
        policy.reset(1)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        a = self.policy.act(np.asarray(obs, dtype=np.float32)[None, :])
        return np.asarray(a, dtype=np.float32).reshape(1)


def _is_hoist_policy(obj: Any) -> bool:
    return callable(getattr(obj, "act", None)) and callable(getattr(obj, "reset", None)) \
        and getattr(obj, "predict", None) is None


def _scenario_arg(args) -> Scenario:
    from crane_env.errors import ConfigError

    fields: dict[str, Any] = {}
    if getattr(args, "scenario", None):
        text = args.scenario
        if Path(text).is_file():
            from crane_env.config import load_yaml

            data = load_yaml(text, key="--scenario") or {}
        else:
            import json

            try:
                data = json.loads(text)
            except json.JSONDecodeError as exc:
                raise ConfigError("--scenario", f"{text!r} is neither a file nor JSON ({exc}); "
                                                "e.g. '{\"cargo_mass\": 32000}'") from None
        if not isinstance(data, dict):
            raise ConfigError("--scenario", f"expected a mapping of scenario fields, got "
                                            f"{type(data).__name__}")
        fields.update(data)
    for key, attr in (("cargo_mass", "mass"), ("gap_x", "gap"), ("gap_y", "gap")):
        if getattr(args, attr, None) is not None:
            fields[key] = getattr(args, attr)
    return Scenario.from_dict(fields) if fields else Scenario()


def add_parser(sub) -> None:
    """Register ``crane-env record`` and ``crane-env view`` (the CLI plugin interface)."""
    p = sub.add_parser("record", help="simulate lifts (or run a CraneLift-v0 episode) and "
                       "write a rerun recording (.rrd)")
    p.add_argument("--policy", action="append", default=None, metavar="[NAME=]SPEC",
                   help="speed reference: a number in [-1, 1], module:attribute (a "
                   "Controller, f(t), or with --env an obs -> action callable / SB3 model), "
                   "or as in `crane-env evaluate` a baseline name (tuned, full_speed...), a "
                   "saved agent's run directory or a committed agent (ppo, sac); repeat to "
                   "compare several policies in one file (default: 1.0)")
    p.add_argument("--no-normalize", action="store_true",
                   help="run saved agents whose vecnormalize.pkl is missing on raw "
                        "observations (refused otherwise)")
    p.add_argument("--scenario", default=None,
                   help="scenario fields as JSON ('{\"cargo_mass\": 32000}') or a YAML file")
    p.add_argument("--mass", type=float, default=None, help="cargo mass (kg)")
    p.add_argument("--gap", type=float, default=None, help="gap per side (m)")
    p.add_argument("--config", default="paper", help="profile name or YAML path")
    p.add_argument("--fast", action="store_true",
                   help="massless sheaves and a rigid drum support (quicker)")
    p.add_argument("--t-end", type=float, default=20.0, help="duration (s)")
    p.add_argument("--env", action="store_true",
                   help="run CraneLift-v0 episodes instead of simulate() (records rewards)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (with --env)")
    p.add_argument("--max-steps", type=int, default=None, help="step limit (with --env)")
    p.add_argument("--force-scale", type=float, default=FORCE_SCALE,
                   help="contact-force arrows: N per m (default 50 kN per m)")
    p.add_argument("--out", type=Path, default=Path("lift.rrd"), help="output .rrd file")
    p.add_argument("--view", action="store_true", help="open the viewer afterwards")
    p.set_defaults(func=record_main)
    v = sub.add_parser("view", help="open a rerun recording in the viewer")
    v.add_argument("file", type=Path)
    v.add_argument("--web", action="store_true",
                   help="serve the web viewer (works on a headless machine)")
    v.add_argument("--port", type=int, default=9090, help="web viewer port")
    v.set_defaults(func=view_main)


def record_main(args) -> int:
    """``crane-env record``: thin wrapper over :func:`record_policies` /
    :func:`record_env_episode`."""
    from crane_env.config import load_config

    specs = _expand_specs(args.policy or ["1.0"])
    options = {"normalize": False} if getattr(args, "no_normalize", False) else {}
    policies: dict[str, Any] = {}
    for spec in specs:
        try:
            name, pol = resolve_policy(spec, **options)
        except ValueError as exc:
            print(f"crane-env record: error: {exc}", file=sys.stderr)
            return 2
        policies[name or policy_name(pol)] = pol
    from crane_env.errors import ConfigError
    from crane_env.io import check_writable

    if not (math.isfinite(args.t_end) and args.t_end > 0):
        raise ConfigError("--t-end", f"{args.t_end:g} s: a positive duration is required")
    if args.max_steps is not None and args.max_steps < 1:
        raise ConfigError("--max-steps", f"{args.max_steps}: at least 1 is required")
    check_writable(Path(args.out).parent, "--out")  # before the simulation, not after it
    sc = _scenario_arg(args)
    cfg = load_config(args.config)
    if args.fast:
        cfg = cfg.replace(model={"sheaves": "massless", "drum_support": "rigid"})
    if args.env:
        episodes: dict[str, Recordable] = {}
        for name, pol in policies.items():
            if _is_hoist_policy(pol):
                pol = HoistPolicyFn(pol)
            env = make_env("CraneLift-v0", config=cfg)
            try:
                episodes[name] = run_env_episode(env, pol, seed=args.seed,
                                                 options={"scenario": sc},
                                                 max_steps=args.max_steps)
            finally:
                env.close()
        path = record_trajectories(episodes, args.out, force_scale=args.force_scale)
    else:
        if any(_is_hoist_policy(p) for p in policies.values()):
            from baselines.base import as_controller  # a hoist policy came from baselines

            policies = {n: as_controller(p) if _is_hoist_policy(p) else p
                        for n, p in policies.items()}
        path = record_policies(policies, sc, args.out, cfg, args.t_end,
                               force_scale=args.force_scale)
    print(f"wrote {path} ({', '.join(policies)}); open it with: crane-env view {path}")
    if args.view:
        return view_main(argparse.Namespace(file=path, web=False, port=9090))
    return 0


def view_main(args) -> int:
    """``crane-env view FILE [--web]``; exit code 1 with the reason where no viewer opens."""
    try:
        proc = view(args.file, web=args.web, port=args.port)
    except (ViewerUnavailable, FileNotFoundError, ImportError, RecordingError) as exc:
        print(f"crane-env view: error: {exc}", file=sys.stderr)
        return 1
    try:
        proc.wait()
    except KeyboardInterrupt:
        proc.terminate()
    return 0


def soft_start(t: float) -> float:
    """A demo speed profile: 25 % of full speed at first, full speed after 3 s."""
    return min(1.0, 0.25 + t / 4.0)


def demo_section(out: Path) -> Path | None:
    """``crane-env demo``'s recording: full speed vs a soft start on the reference lift."""
    try:
        _rerun()
    except ImportError as exc:
        print(f"  recording skipped: {exc}")
        return None
    t0 = time.time()
    path = record_policies({"full_speed": 1.0, "soft_start": soft_start}, Scenario(),
                           Path(out) / "lift.rrd", "paper", 20.0)
    print(f"  rerun recording of a full-speed lift and a soft start (3-D scene, drive, loads, "
          f"energy): {path} ({time.time() - t0:.1f} s)")
    print(f"  open it with: crane-env view {path}   (headless: crane-env view --web {path})\n")
    return path


__all__ = ["ENV_SERIES", "FORCE_SCALE", "INSTALL_HINT", "SCENE", "SERIES", "EnvEpisode",
           "HoistPolicyFn", "RecordingError", "ViewerUnavailable", "check_recording",
           "contact_arrows", "entity_name", "entity_paths", "has_display",
           "make_env", "policy_name", "quaternions_xyzw", "record_env_episode",
           "record_policies", "record_policy", "record_trajectories", "record_trajectory",
           "rerun_executable", "run_env_episode", "series_values", "tension_colors", "view",
           "add_parser", "demo_section", "record_main", "resolve_policy", "view_main"]
