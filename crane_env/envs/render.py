"""``rgb_array`` frames of a lift: a side view (X-Z, the hold frame) and a strip of gauges.

:func:`render_frame` draws one env of a batched task (v1) with Pillow: the cell guides, rim
and floor, the container's outline with its tilt (the convex hull of its eight corners
projected on X-Z), the four falls, a red marker at each corner that touches a wall, and
gauges for motor power, the largest fall tension, the four wall margins (gaps of millimetres
are invisible at the hold's scale) and the time. Cheap enough for video
recording (BENCHMARKS.md gives ms per frame).
"""

from __future__ import annotations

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


def render_frame(task, i: int, width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """Frame of env ``i`` of ``task`` (a :class:`~crane_env.envs.lift_v1.LiftTaskV1`): a fresh
    ``(height, width, 3)`` uint8 array."""
    y, p, ax, m = task.ys[i], task.ps[i], task.aux[i], task.meas[i]
    img = Image.new("RGB", (width, height), (245, 245, 240))
    d = ImageDraw.Draw(img)
    depth = p[L.P_DEPTH]
    lx, lz = p[L.P_LX], p[L.P_LZ]
    wall_x = lx + p[L.P_GAPX]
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
    gx, gw = panel + 12, width - panel - 24
    pmax = max(abs(task.meas[i, S.M["peak_motor_power"]]), 1.0)
    _bar(d, gx, 30, gw, m[S.M["motor_power"]] / 3.0e5,
         f"motor {m[S.M['motor_power']] / 1e3:6.0f} kW", (200, 60, 60))
    share = task.rated_share
    tmax = max(m[S.M[f"fall_tension_{k}"]] for k in range(4))
    _bar(d, gx, 70, gw, tmax / (3.0 * share), f"fall T {tmax / share:4.2f} x share",
         (60, 120, 200))
    for j, name in enumerate(("margin_px", "margin_mx", "margin_py", "margin_my")):
        v = m[S.M[name]]
        _bar(d, gx, 110 + 32 * j, gw, v / 0.05, f"{name[7:]} {v * 1e3:6.1f} mm",
             (220, 20, 20) if v < 0 else (60, 160, 80))
    d.text((gx, 250), f"t {m[S.M['time']]:5.1f} s", fill=(20, 20, 20))
    d.text((gx, 264), f"ref {m[S.M['reference']]:+5.2f}", fill=(20, 20, 20))
    d.text((gx, 278), f"peak {pmax / 1e3:5.0f} kW", fill=(20, 20, 20))
    d.text((gx, 292), f"clear {m[S.M['clearance']]:+6.2f} m", fill=(20, 20, 20))
    return np.asarray(img, dtype=np.uint8).copy()


__all__ = ["HEIGHT", "WIDTH", "render_frame"]
