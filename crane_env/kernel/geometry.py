r"""Geometry and contact laws of the model: the one place they are written.

Every scalar function here is an allocation-free numba function, inlined into the kernel's right-hand
side (:mod:`crane_env.kernel.physics`), the integrator's contact-aware refinement
(:mod:`crane_env.kernel.integrator`), the task kernels (:mod:`crane_env.envs`), and called
from Python by the mirrors that post-process a lift (packing, simulation, baselines, render)
through the array helpers at the end (:func:`rotation_matrices`, :func:`corner_offsets`,
:func:`fall_attachments`). Changing a formula here changes all of them together. The numpy
mirrors keep their own matrix products (``@``, ``einsum``): numpy's BLAS rounds a 3x3 product
differently from the kernel's left-to-right sums (by an ulp), and the unstretched fall lengths
of every lift, hence every trajectory, were computed with numpy's.

Conventions (docs/design.md, "Scope and conventions"): Cardan angles
``A = Rx(th1) Ry(th2) Rz(th3)`` (body -> world), body angular velocity ``w = G2(th) th_dot``
(eqs. 34-35, 39), a body point ``R = q + A r`` with velocity ``V = q_dot + A (w x r)``
(eqs. 40-41), ``r`` measured from the centre of mass in the body frame.

The Cardan angles are singular at ``|th2| = 90 deg`` (``G2`` loses rank: ``th_ddot`` divides
by ``cos th2``); :data:`PITCH_LIMIT` is the range a run may use (docs/model.md, "Container").

Contact laws (docs/design.md, "Contact and friction"): the Hunt-Crossley normal force
``F = K d^n (1 + chi d_dot) >= 0`` (:func:`normal_force`), whose damping on the walls is
scaled by each contact's impact speed so that it honours the configured restitution
(:func:`impact_damping`, :func:`restitution_zeta`), and the vector-regularised
Stribeck friction ``F_t = -mu(|v|) F_N v / sqrt(|v|^2 + eps^2)`` (:func:`stribeck_ratio`);
the box's vertical edges against the walls' top edge (:func:`edge_rim`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from crane_env.kernel.layout import (
    CORNER_SIGNS,
    P_AX_L,
    P_AX_R,
    P_AY,
    P_AZ,
    P_COM,
    P_FALL_DX,
    P_FALL_DY,
    P_LX,
    P_LY,
    P_LZ,
    P_ZTOP,
)

#: the largest |pitch| th2 (rad) of the Cardan angles a run may reach: 80 degrees. At 90
#: degrees ``G2`` is singular (eq. 34): near it the angle accelerations grow as 1 / cos th2,
#: and a box tipping through it ended as a non-finite state or a broken energy ledger that did
#: not say why (a 1.2 rad pitch at 20 rad/s: non-finite within 0.1 s); a run that passes this
#: limit ends with a named failure instead (the kernel's STATUS_CARDAN), its state finite.
PITCH_LIMIT = 80.0 * math.pi / 180.0


# ---------------------------------------------------------------- rotation and kinematics
@njit(cache=True, inline="always")
def rot_matrix(th1, th2, th3):
    """Rows of A = Rx(th1) Ry(th2) Rz(th3) as a 9-tuple (body -> world)."""
    c1, s1 = math.cos(th1), math.sin(th1)
    c2, s2 = math.cos(th2), math.sin(th2)
    c3, s3 = math.cos(th3), math.sin(th3)
    return (c2 * c3, -c2 * s3, s2,
            c1 * s3 + s1 * s2 * c3, c1 * c3 - s1 * s2 * s3, -s1 * c2,
            s1 * s3 - c1 * s2 * c3, s1 * c3 + c1 * s2 * s3, c1 * c2)


@njit(cache=True, inline="always")
def angular_velocity(c2, s2, c3, s3, td1, td2, td3):
    """Body angular velocity ``w = G2(th) th_dot`` (eq. 35) from ``cos``/``sin`` of th2, th3."""
    return c2 * c3 * td1 + s3 * td2, -c2 * s3 * td1 + c3 * td2, s2 * td1 + td3


@njit(cache=True, inline="always")
def body_offset(a, rx, ry, rz):
    """``A r``: the world offset of the body point ``r`` from the centre of mass."""
    return (a[0] * rx + a[1] * ry + a[2] * rz, a[3] * rx + a[4] * ry + a[5] * rz,
            a[6] * rx + a[7] * ry + a[8] * rz)


@njit(cache=True, inline="always")
def body_point(a, px, py, pz, vx, vy, vz, w1, w2, w3, rx, ry, rz):
    """World position and velocity of the body point at ``r`` from the centre of mass (body)
    (eqs. 40-41)."""
    ox, oy, oz = body_offset(a, rx, ry, rz)
    cx = w2 * rz - w3 * ry
    cy = w3 * rx - w1 * rz
    cz = w1 * ry - w2 * rx
    return (px + ox, py + oy, pz + oz,
            vx + a[0] * cx + a[1] * cy + a[2] * cz,
            vy + a[3] * cx + a[4] * cy + a[5] * cz,
            vz + a[6] * cx + a[7] * cy + a[8] * cz)


@njit(cache=True, inline="always")
def body_moment(a, rx, ry, rz, fx, fy, fz):
    """Moment (body frame) of the world force ``f`` applied at body point ``r``."""
    bx = a[0] * fx + a[3] * fy + a[6] * fz
    by = a[1] * fx + a[4] * fy + a[7] * fz
    bz = a[2] * fx + a[5] * fy + a[8] * fz
    return ry * bz - rz * by, rz * bx - rx * bz, rx * by - ry * bx


@njit(cache=True, inline="always")
def corner_at(k, lx, ly, lz, cx, cy, cz):
    """Corner ``k`` (layout.CORNER_SIGNS; 0-3 the bottom) of a box of half-sizes ``l`` from
    the centre of mass at ``c`` from the geometric centre, body frame (m)."""
    sg = CORNER_SIGNS[k]
    return sg[0] * lx - cx, sg[1] * ly - cy, sg[2] * lz - cz


@njit(cache=True, inline="always")
def corner_offset(p, k):
    """Corner ``k`` (layout.CORNER_SIGNS; 0-3 the bottom) from the centre of mass, body frame."""
    return corner_at(k, p[P_LX], p[P_LY], p[P_LZ], p[P_COM], p[P_COM + 1], p[P_COM + 2])


# ---------------------------------------------------------------- falls
@njit(cache=True, inline="always")
def fall_pattern(p):
    """The parameters of the falls' geometry, read once per evaluation: ``(x_left, x_right,
    b, shift_x, shift_y, com_x, com_y, h - com_z, z_top)`` (see :func:`fall_ends`)."""
    return (p[P_AX_L], p[P_AX_R], p[P_AY], p[P_FALL_DX], p[P_FALL_DY], p[P_COM], p[P_COM + 1],
            p[P_AZ] - p[P_COM + 2], p[P_ZTOP])


@njit(cache=True, inline="always")
def fall_ends_of(pat, r, j):
    """:func:`fall_ends` from the :func:`fall_pattern` ``pat``."""
    xl, xr, b, shx, shy, cx, cy, hz, ztop = pat
    xw = (xl if r == 0 else xr) + shx
    yw = (-b if j == 0 else b) + shy
    return xw - cx, yw - cy, hz, xw, yw, ztop


@njit(cache=True, inline="always")
def fall_ends(p, r, j):
    """Fall ``j`` (0: A, to the drum; 1: B, to the trolley anchor) of rope ``r``: its spreader
    end in the body frame from the centre of mass and its upper end in the world with the drum
    centre at rest, ``(rx, ry, rz, tx, ty, tz)`` (m). Fall A's upper end moves with the drum
    centre (add its displacement).

    The falls attach at ``x = -a1`` (rope 0) or ``+a2`` (rope 1), ``y = -b`` (A) or ``+b`` (B),
    ``h`` above the container's geometric centre, the pattern shifted by the fall layout
    (``P_FALL_DX``, ``P_FALL_DY``): 0 (``model.fall_layout: geometric_centre``, the default)
    or the centre-of-mass offset (``mass_centre``: the spreader centred over the centre of
    mass). The upper ends (drum, trolley anchors) stand above the shifted pattern.
    """
    return fall_ends_of(fall_pattern(p), r, j)


@njit(cache=True, inline="always")
def fall_geometry(a, px, py, pz, vx, vy, vz, w1, w2, w3, rx, ry, rz, tx, ty, tz, tvx, tvz):
    """A fall from body point ``r`` (from the CoM, body frame) to its upper end ``T`` (world),
    which moves with velocity (tvx, 0, tvz): returns (T - R, its length, length rate)."""
    qx, qy, qz, ux, uy, uz = body_point(a, px, py, pz, vx, vy, vz, w1, w2, w3, rx, ry, rz)
    dx = tx - qx
    dy = ty - qy
    dz = tz - qz
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    return dx, dy, dz, length, (dx * (tvx - ux) - dy * uy + dz * (tvz - uz)) / length


# ---------------------------------------------------------------- contact laws
@njit(cache=True, inline="always")
def hertz_power(d, n):
    """``d**n`` for a penetration ``d > 0``, fast for the Hertz exponent 1.5."""
    if n == 1.5:
        return d * math.sqrt(d)
    return d**n


@njit(cache=True, inline="always")
def normal_force(k, n, chi, pen, pend):
    """Memoryless Hunt-Crossley contact at penetration ``pen > 0`` (m) and its rate ``pend``
    (m/s): ``(f_el, F)`` with the elastic part ``f_el = k pen^n`` and
    ``F = f_el (1 + chi pend)`` clipped at 0 (N)."""
    f_el = k * hertz_power(pen, n)
    fn = f_el * (1.0 + chi * pend)
    if fn < 0.0:
        fn = 0.0
    return f_el, fn


@njit(cache=True, inline="always")
def impact_damping(zeta, v_impact, v_min):
    """Damping factor ``chi = zeta / max(v_impact, v_min)`` (s/m) of the wall contact law: the
    Hunt-Crossley form with the Lankarani-Nikravesh scaling by each contact's impact speed
    ``v_impact`` (m/s, latched at its onset), ``zeta`` from :func:`restitution_zeta`."""
    return zeta / (v_impact if v_impact > v_min else v_min)


@njit(cache=True)
def _restitution_residual(zeta, e):
    """``zeta (1 + e) - ln((1 + zeta) / (1 - zeta e))``: zero where the Hunt-Crossley law
    with ``zeta = chi v0`` rebounds at ``e v0`` (:func:`hunt_crossley_restitution`)."""
    return zeta * (1.0 + e) - math.log((1.0 + zeta) / (1.0 - zeta * e))


@njit(cache=True)
def hunt_crossley_restitution(zeta):
    r"""Coefficient of restitution of a body striking a Hunt-Crossley contact
    ``F = k d^n (1 + chi d_dot) >= 0`` at speed ``v0``, with ``zeta = chi v0``.

    With an effective mass ``m``, ``m v dv/dd = -k d^n (1 + chi v)`` separates:
    ``int v / (1 + chi v) dv = -k d^(n+1) / ((n + 1) m)``, and from ``v0`` to the rebound
    speed ``-e v0`` at ``d = 0`` the right side vanishes, so
    ``zeta (1 + e) = ln((1 + zeta) / (1 - zeta e))`` (the force stays positive throughout:
    ``zeta e < 1``). ``e`` depends on ``zeta`` only: not on ``m``, ``k``, ``n`` or ``v0``
    separately (docs/model.md, "Contact laws"). Solved by bisection to 1e-13.
    """
    if zeta <= 0.0:
        return 1.0
    lo = 0.0
    hi = 1.0 / zeta if zeta > 1.0 else 1.0
    hi = hi * (1.0 - 1e-15)
    # the residual falls monotonically in e: positive below the root, negative above it
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _restitution_residual(zeta, mid) > 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-13:
            break
    return 0.5 * (lo + hi)


@njit(cache=True)
def restitution_zeta(e):
    """The ``zeta = chi v0`` at which the Hunt-Crossley law rebounds with restitution ``e``
    (:func:`hunt_crossley_restitution` inverted by bisection on ``(0, 1 / e)``, to 1e-12):
    the exact form of Lankarani and Nikravesh's ``3 (1 - e^2) / 4``, which holds for ``e``
    near 1 only (0.5625 gives 0.725, not 0.5; the exact value for 0.5 is 1.4328)."""
    if e >= 1.0:
        return 0.0
    lo = 0.0
    hi = 1.0 / e
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if hunt_crossley_restitution(mid) > e:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return 0.5 * (lo + hi)


@njit(cache=True, inline="always")
def stribeck_ratio(speed, mu0, mu1, vs, eps):
    """``mu(|v|) / sqrt(|v|^2 + eps^2)``: times ``F_N v`` gives the friction force (N)."""
    return (mu1 + (mu0 - mu1) * math.exp(-speed / vs)) / math.sqrt(speed * speed + eps * eps)


@njit(cache=True, inline="always")
def wall_penetration(rel, wall):
    """Penetration (m, > 0 in contact) of a corner at ``rel`` from the cell centre into the
    nearer of the two walls at ``+-wall``, and the sign of that wall's inward normal."""
    if rel > 0.0:
        return rel - wall, -1.0
    return -rel - wall, 1.0


@njit(cache=True, inline="always")
def edge_rim(bx, bz, dx, dz, wall):
    r"""A vertical edge of the box against the top edge (the rim) of the nearer of the two walls
    at ``+-wall`` along one horizontal axis ``u`` (X or Y), in the plane of ``u`` and Z.

    The box's edge runs from its bottom corner ``B`` (``bx`` along ``u`` from the cell centre,
    ``bz`` above the rim: negative) along ``(dx, dz)`` to its top corner (``dz > 0``, the top
    above the rim); the rim is the line along the other horizontal axis at ``u = -sgn wall``,
    Z = 0. The two lines' distance is measured along their common normal, which is
    perpendicular to both: ``n = sgn (dz, -dx) / |(dx, dz)|`` in (u, Z), the direction of the
    rim's push on the box (into the cell, and up where the edge leans out over the rim).

    Returns ``(pen, sgn, nu, nz, s)``: the penetration (m, > 0 when the edge passes beyond the
    rim), the sign of the wall's inward normal (:func:`wall_penetration`), the normal's
    components and the closest point's parameter ``s`` on the edge (``B + s (dx, dz)``).
    With the closest points, the rate of ``pen`` is the relative velocity of the two
    material points along ``-n`` exactly (the normal's rotation is perpendicular to the
    offset between them), so ``F d_pen`` is the power of the pair of forces.
    """
    s_rim = -bz / dz  # where the edge crosses the rim's height
    pen0, sgn = wall_penetration(bx + s_rim * dx, wall)
    inv = 1.0 / math.sqrt(dx * dx + dz * dz)
    nu = sgn * dz * inv
    nz = -sgn * dx * inv
    wu = -sgn * wall  # the rim's coordinate along u
    s = ((wu - bx) * dx - bz * dz) * inv * inv
    return pen0 * dz * inv, sgn, nu, nz, s


# ---------------------------------------------------------------- Python mirrors (arrays)
@njit(cache=True)
def rotation_matrices(ang):
    """A for each row of Cardan angles ``ang`` (n, 3) -> (n, 3, 3)."""
    n = ang.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        a = rot_matrix(ang[i, 0], ang[i, 1], ang[i, 2])
        for k in range(9):
            out[i, k // 3, k % 3] = a[k]
    return out


@njit(cache=True)
def corner_offsets(p):
    """(8, 3): every corner (:func:`corner_offset`) from the centre of mass, body frame (m)."""
    out = np.empty((8, 3))
    for k in range(8):
        out[k, 0], out[k, 1], out[k, 2] = corner_offset(p, k)
    return out


@njit(cache=True)
def fall_attachments(p):
    """(4, 2, 3): for each fall (0: rope 0 A, 1: rope 0 B, 2: rope 1 A, 3: rope 1 B) its
    spreader end in the body frame from the centre of mass and its upper end in the world with
    the drum centre at rest (:func:`fall_ends`, m)."""
    out = np.empty((4, 2, 3))
    for r in range(2):
        for j in range(2):
            f = 2 * r + j
            (out[f, 0, 0], out[f, 0, 1], out[f, 0, 2],
             out[f, 1, 0], out[f, 1, 1], out[f, 1, 2]) = fall_ends(p, r, j)
    return out
