"""``rgb_array`` frames of a lift: a side view (X-Z, the hold frame) and a strip of gauges;
the ``"human"`` view that shows them live.

:func:`render_frame` draws one env of a batched task (``CraneLift-v1``'s
:class:`~crane_env.envs.lift_v1.LiftTaskV1`, or ``CraneLift-v0``'s
:class:`~crane_env.envs.lift.LiftTask`, whose gauges are computed from its state) with
Pillow: the cell guides, rim
and floor, the container's outline with its tilt (the convex hull of its eight corners
projected on X-Z), the four falls, a red marker at each corner that touches a wall, and
gauges for motor power, the largest fall tension, the four wall margins (gaps of millimetres
are invisible at the hold's scale) and the time. Cheap enough for video
recording (BENCHMARKS.md gives ms per frame). :class:`HumanView` shows the frames in a
matplotlib window; without a display it warns once and does nothing.
"""

from __future__ import annotations

import warnings

import numpy as np
from PIL import Image, ImageDraw

from crane_env.envs import spec as S
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L

WIDTH, HEIGHT = 480, 360
_PANEL = 330  # width of the side view (px)


def _rot(th1: float, th2: float, th3: float) -> np.ndarray:
    return G.rotation_matrices(np.array([[th1, th2, th3]], dtype=np.float64))[0]


def _hull(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Convex hull (Andrew's monotone chain) of 2-D points."""
    pts = sorted(set(pts))
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return lower[:-1] + upper[:-1]


def _bar(d: ImageDraw.ImageDraw, x: int, y: int, w: int, frac: float, label: str,
         colour: tuple[int, int, int]) -> None:
    frac = float(np.clip(frac, 0.0, 1.0)) if np.isfinite(frac) else 0.0
    d.rectangle((x, y, x + w, y + 10), outline=(90, 90, 90))
    d.rectangle((x, y, x + int(w * frac), y + 10), fill=colour)
    d.text((x, y - 12), label, fill=(20, 20, 20))


_FAR = 9.999  # m: a wall margin when no corner is below the rim (v1's MARGIN_FAR)


def _readings(task, i: int, corners: np.ndarray, wall: tuple[float, float], depth: float
              ) -> dict:
    """The gauges of env ``i``: from v1's measurements, or computed from v0's state."""
    meas = getattr(task, "meas", None)
    if meas is not None:
        m = meas[i]
        return {"motor_power": m[S.M["motor_power"]],
                "peak_power": task.meas[i, S.M["peak_motor_power"]],
                "tension": max(m[S.M[f"fall_tension_{k}"]] for k in range(4)),
                "margins": [m[S.M[f"margin_{w}"]] for w in ("px", "mx", "py", "my")],
                "time": m[S.M["time"]], "reference": m[S.M["reference"]],
                "clearance": m[S.M["clearance"]]}
    from crane_env.envs import task_kernel as TK0

    ax = task.aux[i]
    low = corners[corners[:, 2] < depth]  # corners still between the cell guides
    if len(low):
        margins = [wall[0] - low[:, 0].max(), low[:, 0].min() + wall[0],
                   wall[1] - low[:, 1].max(), low[:, 1].min() + wall[1]]
    else:
        margins = [_FAR] * 4
    return {"motor_power": ax[L.A_MOTOR_POWER], "peak_power": ax[L.A_PEAK_MOTOR_POWER],
            "tension": ax[L.A_FALL_T:L.A_FALL_T + 4].max(), "margins": margins,
            "time": task.t[i], "reference": task._fs[i, TK0.F_ACTION],
            "clearance": task._clearance[i]}


def render_frame(task, i: int, width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """Frame of env ``i`` of ``task`` (a :class:`~crane_env.envs.lift_v1.LiftTaskV1` or a
    :class:`~crane_env.envs.lift.LiftTask`): a fresh ``(height, width, 3)`` uint8 array."""
    y, p, ax = task.ys[i], task.ps[i], task.aux[i]
    img = Image.new("RGB", (width, height), (245, 245, 240))
    d = ImageDraw.Draw(img)
    depth = p[L.P_DEPTH]
    lx, ly, lz = p[L.P_LX], p[L.P_LY], p[L.P_LZ]
    wall_x = lx + p[L.P_GAPX]
    wall_y = ly + p[L.P_GAPY]
    ship = ax[L.A_SHIP_POS:L.A_SHIP_POS + 3]
    panel = int(_PANEL * width / WIDTH)
    x_half = wall_x + 1.5
    z_lo, z_hi = -0.4, depth + 2 * lz + 1.0
    scale = min((panel - 10) / (2 * x_half), (height - 10) / (z_hi - z_lo))

    def px(xw: float, zw: float) -> tuple[float, float]:
        return (panel / 2 + xw * scale, height - 5 - (zw - z_lo) * scale)

    # hold: floor, cell guides up to the rim, the rim
    d.line([px(-x_half, 0.0), px(x_half, 0.0)], fill=(60, 60, 60), width=2)
    for sgn in (-1.0, 1.0):
        d.line([px(sgn * wall_x, 0.0), px(sgn * wall_x, depth)], fill=(40, 70, 160), width=3)
        d.line([px(sgn * wall_x, depth), px(sgn * x_half, depth)], fill=(40, 70, 160), width=3)
    # container: corners relative to the hold
    a = _rot(*y[L.S_ANG:L.S_ANG + 3])
    local = G.corner_offsets(p)
    pos = y[L.S_POS:L.S_POS + 3] - ship
    corners = pos + local @ a.T
    outline = _hull([px(c[0], c[2]) for c in corners])
    d.polygon(outline, fill=(215, 120, 40), outline=(90, 45, 10))
    # falls: from the attachments to the top of the frame (the trolley is above it)
    ends = G.fall_attachments(p)
    for f in range(4):
        q = pos + ends[f, 0] @ a.T
        d.line([px(q[0], q[2]), px(ends[f, 1, 0], z_hi)], fill=(30, 30, 30), width=1)
    # contact markers
    for k in range(8):
        if ax[L.A_CORNER_FN + k] > 0.0:
            cx, cz = px(corners[k, 0], corners[k, 2])
            d.ellipse((cx - 4, cz - 4, cx + 4, cz + 4), fill=(220, 20, 20))
    # gauges
    r = _readings(task, i, corners, (wall_x, wall_y), depth)
    gx, gw = panel + 12, width - panel - 24
    pmax = max(abs(r["peak_power"]), 1.0)
    _bar(d, gx, 30, gw, r["motor_power"] / 3.0e5,
         f"motor {r['motor_power'] / 1e3:6.0f} kW", (200, 60, 60))
    share = task.rated_share
    tmax = r["tension"]
    _bar(d, gx, 70, gw, tmax / (3.0 * share), f"fall T {tmax / share:4.2f} x share",
         (60, 120, 200))
    for j, (name, v) in enumerate(zip(("px", "mx", "py", "my"), r["margins"], strict=True)):
        _bar(d, gx, 110 + 32 * j, gw, v / 0.05, f"{name} {v * 1e3:6.1f} mm",
             (220, 20, 20) if v < 0 else (60, 160, 80))
    d.text((gx, 250), f"t {r['time']:5.1f} s", fill=(20, 20, 20))
    d.text((gx, 264), f"ref {r['reference']:+5.2f}", fill=(20, 20, 20))
    d.text((gx, 278), f"peak {pmax / 1e3:5.0f} kW", fill=(20, 20, 20))
    d.text((gx, 292), f"clear {r['clearance']:+6.2f} m", fill=(20, 20, 20))
    return np.asarray(img, dtype=np.uint8).copy()


def _interactive_backend() -> str | None:
    """The name of matplotlib's backend if it can open a window, else None (headless)."""
    import matplotlib

    backend = matplotlib.get_backend().lower()  # resolves "auto" (Agg without a display)
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        live = {b.lower() for b in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        live = {b.lower() for b in rcsetup.interactive_bk}
    return backend if backend in live else None


class HumanView:
    """``render_mode="human"``: frames shown live in a matplotlib window. Without a display
    (matplotlib resolves a non-interactive backend such as Agg) it warns once and every
    :meth:`show` does nothing, so scripts that ask for ``"human"`` keep running."""

    def __init__(self, title: str = "crane_env"):
        self.title = title
        self._fig = None
        self._image = None
        self.disabled = False

    def _disable(self, why: str) -> None:
        self.disabled = True
        warnings.warn(f"render_mode='human': {why}; no window is shown (the environment "
                      "runs on; use render_mode='rgb_array' for frames)", UserWarning,
                      stacklevel=4)

    def show(self, frame: np.ndarray) -> None:
        if self.disabled:
            return
        if _interactive_backend() is None:
            self._disable("no display (matplotlib's backend is not interactive)")
            return
        failed = None
        try:
            import matplotlib.pyplot as plt

            if self._fig is None or not plt.fignum_exists(self._fig.number):
                plt.ion()
                self._fig, axes = plt.subplots(num=self.title)
                axes.set_axis_off()
                self._image = axes.imshow(frame)
                self._fig.tight_layout()
            else:
                self._image.set_data(frame)
            self._fig.canvas.draw_idle()
            plt.pause(0.001)
        except Exception as exc:  # a broken display must not stop the episode
            failed = f"the window failed ({type(exc).__name__}: {exc})"
        if failed is not None:
            self._disable(failed)

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None


def save_animation(frames, path, fps: float = 10.0):
    """Write ``rgb_array`` frames (e.g. from ``gymnasium.wrappers.RenderCollection``) as an
    animated GIF, atomically (:func:`crane_env.io.atomic_path`); returns the path. A video
    without moviepy or ffmpeg: ``gymnasium.wrappers.RecordVideo`` needs moviepy."""
    from pathlib import Path

    from crane_env.io import atomic_path

    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    if not images:
        raise ValueError("no frames to save")
    path = Path(path)
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(1, round(1000.0 / fps)), loop=0)
    return path


__all__ = ["HEIGHT", "WIDTH", "HumanView", "render_frame", "save_animation"]
