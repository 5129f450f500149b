r"""Right-hand side of the crane-cargo-ship model: allocation-free, over flat float64 arrays.

Units are SI throughout (m, kg, s, N, N m, rad). The indices of ``y`` (state), ``p``
(parameters) and ``aux`` (outputs) are defined in :mod:`crane_env.kernel.layout`.

Model (the paper's section 3 with the errata of docs/design.md, "Errata"):

* drive: ramp ``dw_ref/dt = clip(K_r (w_cmd - w_ref), +-alpha)``; torque lag
  ``dM/dt = d_v (clip(beta (w_ref - w1), +-M_max) - M)`` (eq. 4);
* shafts: twist ``D12 = phi1 - u_R phi2`` in both equations (eqs. 5-6), ``D910 = phi2 - phi10``;
* drum: rotation plus a centre that moves in the journal clearance, Hunt-Crossley contact
  ``F = K d^n (1 + chi d_dot) >= 0`` and regularised Stribeck friction (eqs. 7-27);
* ropes: tension-only falls ``F = max(0, k (e + tau e_dot))``, ``k = EA/l`` at the current
  unstretched length ``l`` (eqs. 42-57); three spreader sheaves per rope with inertia coupled by
  short segments (eqs. 58-63), or one tension per rope (massless sheaves), or one tension for
  both ropes (massless sheaves with a left-right equaliser);
* container + spreader: rigid body about its centre of mass, Cardan angles,
  ``I w_dot + w x I w = M_body``, ``th_ddot = G2^-1 (w_dot - G2_dot th_dot)`` (eqs. 28-41);
* hold: walls at ``+-(L/2 + gap)`` about the oscillating cell centre (eq. 66), all 8 corners
  against the X and Y walls while below the rim (the wall stiffness fades out linearly over
  the cell guides' entry chamfer just below the rim, so a contact ends continuously), vector-regularised Stribeck friction
  ``F_t = -mu(|v_t|) F_N v_t / sqrt(|v_t|^2 + eps^2)`` (eqs. 64-77); the 4 bottom corners on the
  floor (the container below).

The energy ledger (``S_E_*``, ``S_D_*``) is integrated with the state, so
``motor work + wall work = dKE + dPE + dU + sum(dissipation)`` closes to the integrator's error.
"""

from __future__ import annotations

import math

from numba import njit

from crane_env.kernel.geometry import (
    angular_velocity,
    body_moment,
    body_offset,
    body_point,
    corner_at,
    edge_rim,
    fall_ends_of,
    fall_geometry,
    fall_pattern,
    impact_damping,
    normal_force,
    rot_matrix,
    stribeck_ratio,
    wall_penetration,
)
from crane_env.kernel.layout import (
    A_BEARING_FN,
    A_BEARING_FRICTION_POWER,
    A_CORNER_FN,
    A_EDGE_APPROACH,
    A_EDGE_PEN,
    A_FALL_T,
    A_FLOOR_FN,
    A_FLOOR_FRICTION_POWER,
    A_KINETIC,
    A_MOTOR_POWER,
    A_MOTOR_TORQUE,
    A_N_WALL_CONTACTS,
    A_POTENTIAL,
    A_SEG_T,
    A_SHIP_POS,
    A_SHIP_VEL,
    A_U_CONTACT,
    A_U_ROPE,
    A_U_SHAFT,
    A_WALL_APPROACH,
    A_WALL_FN,
    A_WALL_FORCE,
    A_WALL_FRICTION_POWER,
    P_BETA,
    P_BRAKE_CAP,
    P_BRAKE_DEAD,
    P_BRAKE_K,
    P_C2,
    P_C10,
    P_C12,
    P_C910,
    P_CHAMFER,
    P_CHIB,
    P_CHIF,
    P_CLEAR,
    P_COM,
    P_CS,
    P_DEPTH,
    P_DV,
    P_EA,
    P_EPS,
    P_EPSF,
    P_EQUALISED,
    P_G,
    P_GAPX,
    P_GAPY,
    P_I1,
    P_I2,
    P_I10,
    P_IS,
    P_IXX,
    P_IYY,
    P_IZZ,
    P_K12,
    P_K910,
    P_KB,
    P_KF,
    P_KW,
    P_L0,
    P_LSEG,
    P_LX,
    P_LY,
    P_LZ,
    P_M10,
    P_MASS,
    P_MASSLESS,
    P_MMAX,
    P_MUB0,
    P_MUB1,
    P_MUF,
    P_MUW0,
    P_MUW1,
    P_NB,
    P_NW,
    P_R10,
    P_RAMP,
    P_RAMP_GAIN,
    P_RIGID_DRUM,
    P_RS,
    P_RSHAFT,
    P_SHIP_A,
    P_SHIP_PH,
    P_SHIP_W,
    P_TAU_ROPE,
    P_U,
    P_VIMP_MIN,
    P_VS,
    P_ZETAW,
    S_ANG,
    S_ANGD,
    S_BRAKE_SET,
    S_BRAKE_Z,
    S_D_BEARING_CONTACT,
    S_D_BEARING_FRICTION,
    S_D_BRAKE,
    S_D_FLOOR_CONTACT,
    S_D_FLOOR_FRICTION,
    S_D_RIM,
    S_D_ROPE,
    S_D_SHAFT,
    S_D_WALL_CONTACT,
    S_D_WALL_FRICTION,
    S_DVX,
    S_DVZ,
    S_DX,
    S_DZ,
    S_E_MOTOR,
    S_E_ROPE_PAID,
    S_E_WALL,
    S_EDGE_VIMP,
    S_M,
    S_PHI1,
    S_PHI2,
    S_PHI10,
    S_POS,
    S_SHEAVE_PHI,
    S_SHEAVE_W,
    S_VEL,
    S_W1,
    S_W2,
    S_W10,
    S_WALL_VIMP,
    S_WREF,
)


@njit(cache=True, inline="always")
def rope_segment(ea, tau, l, ldot, e, edot):
    """Tension-only spring-damper of unstretched length ``l`` (m) and stretch ``e`` (m).

    Returns ``(F, dissipation rate, paid-energy rate, strain energy)`` in (N, W, W, J).
    With ``U = EA e^2 / (2 l)``: ``F e_dot = dU/dt + D + S``, ``D = (F - k e) e_dot >= 0``,
    ``S = k e^2 l_dot / (2 l)``.
    """
    if e <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    k = ea / l
    f = k * (e + tau * edot)
    if f < 0.0:
        f = 0.0
    return f, (f - k * e) * edot, 0.5 * k * e * e * ldot / l, 0.5 * k * e * e


@njit(cache=True, inline="always")
def ship_motion(t, p):
    """Hold offset and velocity (eq. 66) at time ``t``: ``(sx, sy, sz, svx, svy, svz)``.

    An axis of zero amplitude is skipped (no sin/cos); it gives 0 exactly as before, up to
    the sign of a zero.
    """
    ax_ = p[P_SHIP_A]
    ay_ = p[P_SHIP_A + 1]
    az_ = p[P_SHIP_A + 2]
    sx = 0.0
    sy = 0.0
    sz = 0.0
    svx = 0.0
    svy = 0.0
    svz = 0.0
    if ax_ != 0.0:
        wx_ = p[P_SHIP_W]
        argx = wx_ * t + p[P_SHIP_PH]
        sx = ax_ * math.sin(argx)
        svx = ax_ * wx_ * math.cos(argx)
    if ay_ != 0.0:
        wy_ = p[P_SHIP_W + 1]
        argy = wy_ * t + p[P_SHIP_PH + 1]
        sy = ay_ * math.sin(argy)
        svy = ay_ * wy_ * math.cos(argy)
    if az_ != 0.0:
        wz_ = p[P_SHIP_W + 2]
        argz = wz_ * t + p[P_SHIP_PH + 2]
        sz = az_ * math.sin(argz)
        svz = az_ * wz_ * math.cos(argz)
    return sx, sy, sz, svx, svy, svz


#: the vertical edges' contact with the rim is evaluated (and its approach speed tracked for the
#: latch) only within this distance (m) of the rim's line: 5 mm, the refinement's zone
EDGE_ZONE = 5.0e-3


# The kernel's functions allocate nothing, so they are compiled without numba's reference
# counting (_nrt=False): with it, every call paid atomic increments and decrements of its
# array arguments (~30 ns per right-hand side).
@njit(cache=True, _nrt=False)
def rhs(t, y, p, w_cmd, dy, aux):
    """Time derivative ``dy`` of the state ``y`` at time ``t`` (s); fills ``aux``.

    Parameters
    ----------
    t : float
        Time (s); the ship's motion is a function of it.
    y : float64[N_STATE]
        State (layout.S_*).
    p : float64[N_PARAM]
        Parameters (layout.P_*).
    w_cmd : float
        Motor speed command (rad/s) before the drive's ramp.
    dy : float64[N_STATE]
        Output: derivatives. The entries of the memory (layout.MEMORY_FIELDS), whose
        derivative is zero, are not written: pass a buffer that holds zeros there (the
        integrator's work buffers, :func:`~crane_env.kernel.integrator.new_work`, do).
    aux : float64[N_AUX]
        Output: forces, powers and energies at this state (layout.A_*).
    """
    sx, sy, sz, svx, svy, svz = ship_motion(t, p)
    rhs_ship(y, p, w_cmd, dy, aux, sx, sy, sz, svx, svy, svz)


# ---------------------------------------------------------------- components of rhs_ship
#
# Each component computes one subsystem's forces and derivatives. They are inlined into
# rhs_ship (numba's inline="always", at the IR level), so the split costs no calls; the
# accumulators of forces, moments, torques and energy rates are passed through them in the
# order in which the single function summed them, so the results are bit for bit those of the
# monolithic right-hand side.


@njit(cache=True, inline="always")
def _drive(y, p, w_cmd, dy):
    """The drive (eq. 4, errata): the speed reference's ramp
    ``dw_ref/dt = clip(K_r (w_tgt - w_ref), +-alpha)`` and the torque lag
    ``dM/dt = d_v (clip(beta (w_ref - w1), +-M_max) - M)``. The ramp's target ``w_tgt`` is
    the command ``w_cmd``, except while the holding brake is set (``S_BRAKE_SET``): then it is
    0 for a command within the dead band (the drive lets the brake carry the load) and, for a
    command, at least ``w_hold = T12 / beta``, the slip at which the motor carries the load's
    torque ``T12`` on the motor shaft (torque proving: the brake releases once it does,
    :func:`crane_env.kernel.integrator.switch_brake`). Returns the motor torque (N m)."""
    w_ref = y[S_WREF]
    ramp = p[P_RAMP]
    w_tgt = w_cmd
    if y[S_BRAKE_SET] > 0.5:
        if abs(w_cmd) <= p[P_BRAKE_DEAD]:
            w_tgt = 0.0
        else:
            w_hold = (p[P_K12] * (y[S_PHI1] - p[P_U] * y[S_PHI2])
                      + p[P_C12] * (y[S_W1] - p[P_U] * y[S_W2])) / p[P_BETA]
            if w_tgt < w_hold:
                w_tgt = w_hold
    dw = p[P_RAMP_GAIN] * (w_tgt - w_ref)
    if dw > ramp:
        dw = ramp
    elif dw < -ramp:
        dw = -ramp
    dy[S_WREF] = dw
    m_mot = y[S_M]
    mmax = p[P_MMAX]
    m_target = p[P_BETA] * (w_ref - y[S_W1])
    if m_target > mmax:
        m_target = mmax
    elif m_target < -mmax:
        m_target = -mmax
    dy[S_M] = p[P_DV] * (m_target - m_mot)
    return m_mot


@njit(cache=True, inline="always")
def _shafts(y, p, m_mot, dy):
    """Rotor, gearbox and the two elastic shafts (eqs. 1-3, 5-6, errata: one twist
    ``D12 = phi1 - u_R phi2`` in both equations, ``D910 = phi2 - phi10``). Returns the shaft's
    torque on the drum less its viscous loss (N m), the viscous dissipation rate of shafts,
    gearbox and drum (W), the elastic energy of the shafts and the set brake (J) and the
    brake's friction dissipation rate (W)."""
    w1 = y[S_W1]
    w2 = y[S_W2]
    w10 = y[S_W10]
    u = p[P_U]
    d12 = y[S_PHI1] - u * y[S_PHI2]
    d12d = w1 - u * w2
    t12 = p[P_K12] * d12 + p[P_C12] * d12d
    d910 = y[S_PHI2] - y[S_PHI10]
    d910d = w2 - w10
    t910 = p[P_K910] * d910 + p[P_C910] * d910d
    # the holding brake on the motor shaft, while set: a Dahl friction element of capacity C
    # and presliding stiffness k_b, T_b = -k_b z, dz/dt = w1 - |w1| z / z_max, z_max = C / k_b:
    # it holds a torque below C at rest without creep, and slides at C. Power into it
    # k_b z w1 = d(k_b z^2 / 2)/dt + k_b z^2 |w1| / z_max (the second part dissipated)
    t_brake = 0.0
    d_brake = 0.0
    u_brake = 0.0
    if y[S_BRAKE_SET] > 0.5:
        kb = p[P_BRAKE_K]
        z = y[S_BRAKE_Z]
        inv_zmax = kb / p[P_BRAKE_CAP]
        t_brake = -kb * z
        dy[S_BRAKE_Z] = w1 - abs(w1) * z * inv_zmax
        d_brake = kb * z * z * abs(w1) * inv_zmax
        u_brake = 0.5 * kb * z * z
    else:
        dy[S_BRAKE_Z] = 0.0
    dy[S_PHI1] = w1
    dy[S_W1] = (m_mot - t12 + t_brake) / p[P_I1]
    dy[S_PHI2] = w2
    dy[S_W2] = (u * t12 - t910 - p[P_C2] * w2) / p[P_I2]
    drum_torque = t910 - p[P_C10] * w10
    d_shaft = (p[P_C12] * d12d * d12d + p[P_C910] * d910d * d910d + p[P_C2] * w2 * w2
               + p[P_C10] * w10 * w10)
    u_shaft = 0.5 * p[P_K12] * d12 * d12 + 0.5 * p[P_K910] * d910 * d910 + u_brake
    return drum_torque, d_shaft, u_shaft, d_brake


@njit(cache=True, inline="always")
def _rope(y, p, r, pat, equalised, massless, a, px, py, pz, vx, vy, vz, om1, om2, om3, ddx, ddz,
          ddvx, ddvz, f_eq, d_rope, s_rope, u_rope, d_shaft, ke_sheaves, dy, aux):
    """Rope ``r``'s two falls and its sheaves (eqs. 42-63, errata): fall A from the spreader to
    the drum (moving with the drum centre), three spreader sheaves with inertia coupled by
    short segments, fall B to the trolley anchor; or one tension for the rope (massless
    sheaves), or the equaliser's tension ``f_eq``. Writes the sheave derivatives and the
    segment and fall tensions. Returns the falls' spreader ends (body frame, from the CoM),
    vectors to their upper ends, lengths and tensions
    ``(rxa, rya, rza, dax, day, daz, la, fa, rxb, ryb, rzb, dbx, dby, dbz, lb, fb)`` and the
    accumulators updated:
    the ropes' dissipation, paid-energy and strain-energy rates, the viscous losses (the
    sheaves' added; W) and the sheaves' kinetic energy (J)."""
    r10 = p[P_R10]
    rs = p[P_RS]
    ea = p[P_EA]
    tau = p[P_TAU_ROPE]
    lseg = p[P_LSEG]
    phi10 = y[S_PHI10]
    w10 = y[S_W10]
    rxa, rya, rza, txa, tya, tza = fall_ends_of(pat, r, 0)
    rxb, ryb, rzb, txb, tyb, tzb = fall_ends_of(pat, r, 1)
    # fall A: spreader (xs, -b) -> drum (moves with the drum centre)
    dax, day, daz, la, lda = fall_geometry(a, px, py, pz, vx, vy, vz, om1, om2, om3,
                                           rxa, rya, rza, txa + ddx, tya, tza + ddz,
                                           ddvx, ddvz)
    # fall B: spreader (xs, +b) -> trolley anchor (fixed)
    dbx, dby, dbz, lb, ldb = fall_geometry(a, px, py, pz, vx, vy, vz, om1, om2, om3,
                                           rxb, ryb, rzb, txb, tyb, tzb, 0.0, 0.0)
    base = S_SHEAVE_PHI + 3 * r
    wbase = S_SHEAVE_W + 3 * r
    if equalised:
        fa = f_eq
        fb = f_eq
        aux[A_SEG_T + 2 * r] = fa
        aux[A_SEG_T + 2 * r + 1] = fa
        for j in range(3):
            dy[base + j] = 0.0
            dy[wbase + j] = 0.0
    elif massless:
        l_tot = p[P_L0 + 2 * r] + p[P_L0 + 2 * r + 1] + 2.0 * lseg - r10 * phi10
        ld_tot = -r10 * w10
        e = la + lb + 2.0 * lseg - l_tot
        ed = lda + ldb - ld_tot
        fa, dr, sr, ur = rope_segment(ea, tau, l_tot, ld_tot, e, ed)
        fb = fa
        d_rope += dr
        s_rope += sr
        u_rope += ur
        aux[A_SEG_T + 2 * r] = fa
        aux[A_SEG_T + 2 * r + 1] = fa
        for j in range(3):
            dy[base + j] = 0.0
            dy[wbase + j] = 0.0
    else:
        ph0, ph1, ph2 = y[base], y[base + 1], y[base + 2]
        ws0, ws1, ws2 = y[wbase], y[wbase + 1], y[wbase + 2]
        l_a = p[P_L0 + 2 * r] - r10 * phi10 + rs * ph0
        ld_a = -r10 * w10 + rs * ws0
        fa, dr, sr, ur = rope_segment(ea, tau, l_a, ld_a, la - l_a, lda - ld_a)
        d_rope += dr
        s_rope += sr
        u_rope += ur
        l_1 = lseg - rs * ph0 + rs * ph1
        ld_1 = -rs * ws0 + rs * ws1
        f1, dr, sr, ur = rope_segment(ea, tau, l_1, ld_1, lseg - l_1, -ld_1)
        d_rope += dr
        s_rope += sr
        u_rope += ur
        l_2 = lseg - rs * ph1 + rs * ph2
        ld_2 = -rs * ws1 + rs * ws2
        f2, dr, sr, ur = rope_segment(ea, tau, l_2, ld_2, lseg - l_2, -ld_2)
        d_rope += dr
        s_rope += sr
        u_rope += ur
        l_b = p[P_L0 + 2 * r + 1] - rs * ph2
        ld_b = -rs * ws2
        fb, dr, sr, ur = rope_segment(ea, tau, l_b, ld_b, lb - l_b, ldb - ld_b)
        d_rope += dr
        s_rope += sr
        u_rope += ur
        inv_is = 1.0 / p[P_IS]
        cs = p[P_CS]
        dy[base] = ws0
        dy[base + 1] = ws1
        dy[base + 2] = ws2
        dy[wbase] = (rs * (fa - f1) - cs * ws0) * inv_is
        dy[wbase + 1] = (rs * (f1 - f2) - cs * ws1) * inv_is
        dy[wbase + 2] = (rs * (f2 - fb) - cs * ws2) * inv_is
        d_shaft += cs * (ws0 * ws0 + ws1 * ws1 + ws2 * ws2)
        ke_sheaves += 0.5 * p[P_IS] * (ws0 * ws0 + ws1 * ws1 + ws2 * ws2)
        aux[A_SEG_T + 2 * r] = f1
        aux[A_SEG_T + 2 * r + 1] = f2
    aux[A_FALL_T + 2 * r] = fa
    aux[A_FALL_T + 2 * r + 1] = fb
    return (rxa, rya, rza, dax, day, daz, la, fa, rxb, ryb, rzb, dbx, dby, dbz, lb, fb, d_rope,
            s_rope, u_rope, d_shaft, ke_sheaves)


@njit(cache=True, inline="always")
def _equaliser(y, p, pat, a, px, py, pz, vx, vy, vz, om1, om2, om3, ddx, ddz, ddvx, ddvz):
    """The left-right equaliser (``model.reeving: equalised``): one rope over all four falls,
    one tension (eqs. 42-57 for the whole rope). Returns ``(F, dissipation, paid, strain)``."""
    lseg = p[P_LSEG]
    r10 = p[P_R10]
    sum_l = 0.0
    sum_ld = 0.0
    for r in range(2):
        rxa, rya, rza, txa, tya, tza = fall_ends_of(pat, r, 0)
        rxb, ryb, rzb, txb, tyb, tzb = fall_ends_of(pat, r, 1)
        _, _, _, la, lda = fall_geometry(a, px, py, pz, vx, vy, vz, om1, om2, om3,
                                         rxa, rya, rza, txa + ddx, tya, tza + ddz, ddvx, ddvz)
        _, _, _, lb, ldb = fall_geometry(a, px, py, pz, vx, vy, vz, om1, om2, om3,
                                         rxb, ryb, rzb, txb, tyb, tzb, 0.0, 0.0)
        sum_l += la + lb + 2.0 * lseg
        sum_ld += lda + ldb
    l_tot = 0.0
    for i in range(4):
        l_tot += p[P_L0 + i]
    l_tot += 4.0 * lseg - 2.0 * r10 * y[S_PHI10]
    ld_tot = -2.0 * r10 * y[S_W10]
    return rope_segment(p[P_EA], p[P_TAU_ROPE], l_tot, ld_tot, sum_l - l_tot, sum_ld - ld_tot)


@njit(cache=True, inline="always")
def _bearing(y, p, f_drum_x, f_drum_z, drum_torque, u_contact, dy):
    """The drum in its journal bearing (eqs. 7-27, errata): the centre's translation under
    gravity, the ropes' reactions ``f_drum`` and the Hunt-Crossley journal contact with
    Stribeck friction, and the drum's rotation under ``drum_torque``. Writes the drum's
    derivatives. Returns the updated ``u_contact`` (J), the journal's normal force (N), its
    friction power (W) and its contact hysteresis rate (W)."""
    fn_b = 0.0
    p_bf = 0.0
    d_bc = 0.0
    w10 = y[S_W10]
    if p[P_RIGID_DRUM] > 0.5:
        dy[S_DX] = 0.0
        dy[S_DZ] = 0.0
        dy[S_DVX] = 0.0
        dy[S_DVZ] = 0.0
    else:
        ddx, ddz, ddvx, ddvz = y[S_DX], y[S_DZ], y[S_DVX], y[S_DVZ]
        ecc = math.sqrt(ddx * ddx + ddz * ddz)
        pen = ecc - p[P_CLEAR]
        if pen > 0.0 and ecc > 0.0:
            nx = ddx / ecc
            nz = ddz / ecc
            pend = nx * ddvx + nz * ddvz
            nb = p[P_NB]
            f_el, fn_b = normal_force(p[P_KB], nb, p[P_CHIB], pen, pend)
            d_bc = (fn_b - f_el) * pend
            u_contact += f_el * pen / (nb + 1.0)
            tx = -nz
            tz = nx
            vrel = ddvx * tx + ddvz * tz + p[P_RSHAFT] * w10
            ff = stribeck_ratio(abs(vrel), p[P_MUB0], p[P_MUB1], p[P_VS], p[P_EPS]) * fn_b * vrel
            f_drum_x += -fn_b * nx - ff * tx
            f_drum_z += -fn_b * nz - ff * tz
            drum_torque -= ff * p[P_RSHAFT]
            p_bf = ff * vrel
        inv_m10 = 1.0 / p[P_M10]
        dy[S_DX] = ddvx
        dy[S_DZ] = ddvz
        dy[S_DVX] = f_drum_x * inv_m10
        dy[S_DVZ] = f_drum_z * inv_m10 - p[P_G]
    dy[S_PHI10] = w10
    dy[S_W10] = drum_torque / p[P_I10]
    return u_contact, fn_b, p_bf, d_bc


@njit(cache=True, inline="always")
def _wall(pen, sgn, rvn, fade, kw, nw, chiw, mu_ratio):
    """One corner in contact with a wall (eqs. 64-73, errata): penetration ``pen > 0`` and
    inward normal sign ``sgn`` (:func:`wall_penetration`), ``rvn`` the corner's velocity
    relative to the hold along the normal axis, ``fade`` the chamfer's factor on the
    stiffness, ``mu_ratio`` the friction's :func:`stribeck_ratio` at the sliding speed.
    Returns ``(pend, f_el, F_N, mu_ratio F_N)``."""
    pend = -sgn * rvn
    f_el, fn = normal_force(fade * kw, nw, chiw, pen, pend)
    return pend, f_el, fn, mu_ratio * fn


@njit(cache=True, inline="always")
def _hold_contact(y, p, a, px, py, pz, vx, vy, vz, om1, om2, om3, sx, sy, sz, svx, svy, svz,
                  fx, fy, fz, mb1, mb2, mb3, u_contact, aux):
    """The 8 corners against the hold's moving walls (eqs. 64-77, errata) and the 4 bottom
    corners on the floor (not in the paper): Hunt-Crossley normal forces, vector-regularised
    Stribeck friction, the walls fading out over the entry chamfer below the rim. The walls'
    damping is scaled by each contact's impact speed, latched in the state (``S_WALL_VIMP``;
    :func:`~crane_env.kernel.geometry.impact_damping`); each corner's approach speed towards
    its nearer X and Y wall (or -1 in contact) goes to ``aux[A_WALL_APPROACH]``. Adds the
    contact forces and moments to the container's ``f`` and ``mb`` and the contacts' elastic
    energy to ``u_contact``; writes the corner, floor and wall forces. Returns the updated
    accumulators and the rates (W) of wall hysteresis, wall friction, rim release, floor
    hysteresis and floor friction, the power of the moving hold on the container (W), the
    number of wall contacts and the total contact force (N)."""
    lx, ly, lz = p[P_LX], p[P_LY], p[P_LZ]
    cx, cy, cz = p[P_COM], p[P_COM + 1], p[P_COM + 2]
    wall_x = lx + p[P_GAPX]
    wall_y = ly + p[P_GAPY]
    rim = sz + p[P_DEPTH]
    kw = p[P_KW]
    nw = p[P_NW]
    zetaw = p[P_ZETAW]
    vmin = p[P_VIMP_MIN]
    chif = p[P_CHIF]
    muw0, muw1, vs, eps = p[P_MUW0], p[P_MUW1], p[P_VS], p[P_EPS]
    kf, muf, epsf = p[P_KF], p[P_MUF], p[P_EPSF]
    chamfer = p[P_CHAMFER]
    d_wc = 0.0
    d_wf = 0.0
    d_rim = 0.0
    d_fc = 0.0
    d_ff = 0.0
    e_wall = 0.0
    n_contacts = 0.0
    fcx = 0.0
    fcy = 0.0
    fcz = 0.0
    for i in range(4):
        aux[A_WALL_FN + i] = 0.0
    z_bot_min = math.inf
    z_top_max = -math.inf
    for k in range(8):
        rx, ry, rz = corner_at(k, lx, ly, lz, cx, cy, cz)
        qx, qy, qz, ux, uy, uz = body_point(a, px, py, pz, vx, vy, vz, om1, om2, om3, rx, ry, rz)
        rvx = ux - svx
        rvy = uy - svy
        rvz = uz - svz
        kfx = 0.0
        kfy = 0.0
        kfz = 0.0
        corner_fn = 0.0
        slot = S_WALL_VIMP + 2 * k
        out = A_WALL_APPROACH + 2 * k
        if k < 4:
            if qz < z_bot_min:
                z_bot_min = qz
        elif qz > z_top_max:
            z_top_max = qz
        if qz >= rim:
            aux[out] = 0.0
            aux[out + 1] = 0.0
        else:
            # the walls fade out linearly over the entry chamfer below the rim: factor fade,
            # d(fade)/dt = -rvz / chamfer inside the band
            below = rim - qz
            fade = 1.0
            dfade = 0.0
            if below < chamfer:
                fade = below / chamfer
                dfade = -rvz / chamfer
            # X walls: normal along X, friction in the Y-Z plane
            pen, sgn = wall_penetration(qx - sx, wall_x)
            if pen <= 0.0:
                vn = -sgn * rvx
                aux[out] = vn if vn > 0.0 else 0.0
            else:
                aux[out] = -1.0
                vt = math.sqrt(rvy * rvy + rvz * rvz)
                pend, f_el, fn, mr = _wall(pen, sgn, rvx, fade, kw, nw,
                                           impact_damping(zetaw, y[slot], vmin),
                                           stribeck_ratio(vt, muw0, muw1, vs, eps))
                kfx += sgn * fn
                kfy -= mr * rvy
                kfz -= mr * rvz
                d_wc += (fn - f_el) * pend
                d_wf += mr * vt * vt
                u_contact += f_el * pen / (nw + 1.0)
                if dfade != 0.0:
                    d_rim -= dfade * f_el * pen / ((nw + 1.0) * fade)
                corner_fn += fn
                n_contacts += 1.0
                aux[A_WALL_FN + (0 if sgn < 0.0 else 1)] += fn
            # Y walls: normal along Y, friction in the X-Z plane
            pen, sgn = wall_penetration(qy - sy, wall_y)
            if pen <= 0.0:
                vn = -sgn * rvy
                aux[out + 1] = vn if vn > 0.0 else 0.0
            else:
                aux[out + 1] = -1.0
                vt = math.sqrt(rvx * rvx + rvz * rvz)
                pend, f_el, fn, mr = _wall(pen, sgn, rvy, fade, kw, nw,
                                           impact_damping(zetaw, y[slot + 1], vmin),
                                           stribeck_ratio(vt, muw0, muw1, vs, eps))
                kfy += sgn * fn
                kfx -= mr * rvx
                kfz -= mr * rvz
                d_wc += (fn - f_el) * pend
                d_wf += mr * vt * vt
                u_contact += f_el * pen / (nw + 1.0)
                if dfade != 0.0:
                    d_rim -= dfade * f_el * pen / ((nw + 1.0) * fade)
                corner_fn += fn
                n_contacts += 1.0
                aux[A_WALL_FN + (2 if sgn < 0.0 else 3)] += fn
        aux[A_CORNER_FN + k] = corner_fn
        if k < 4:
            # floor (the container below): normal +Z, friction in the X-Y plane
            pen = sz - qz
            fn = 0.0
            if pen > 0.0:
                pend = -rvz
                f_el, fn = normal_force(kf, nw, chif, pen, pend)
                vt2 = rvx * rvx + rvy * rvy
                mr = muf * fn / math.sqrt(vt2 + epsf * epsf)
                kfz += fn
                kfx -= mr * rvx
                kfy -= mr * rvy
                d_fc += (fn - f_el) * pend
                d_ff += mr * vt2
                u_contact += f_el * pen / (nw + 1.0)
            aux[A_FLOOR_FN + k] = fn
        if kfx != 0.0 or kfy != 0.0 or kfz != 0.0:
            fx += kfx
            fy += kfy
            fz += kfz
            fcx += kfx
            fcy += kfy
            fcz += kfz
            e_wall += kfx * svx + kfy * svy + kfz * svz
            m1, m2, m3 = body_moment(a, rx, ry, rz, kfx, kfy, kfz)
            mb1 += m1
            mb2 += m2
            mb3 += m3
    # the 4 vertical edges (bottom corner e, top corner e + 4) against the walls' top edge,
    # while they straddle the rim (the top corner above it, the bottom corner below): the
    # same contact law as the corners, with friction; it fades in over the chamfer's height
    # as the top corner rises above the rim (as the top corner's own wall contact faded out
    # below it) and out as the bottom corner reaches the rim, and the energy of both fades is
    # the rim term
    for i in range(8):
        aux[A_EDGE_APPROACH + i] = 0.0
        aux[A_EDGE_PEN + i] = 0.0
    straddle = z_top_max > rim and z_bot_min < rim  # some edge may cross the rim
    for e in range(4 if straddle else 0):
        eo = A_EDGE_APPROACH + 2 * e
        rbx, rby, rbz = corner_at(e, lx, ly, lz, cx, cy, cz)
        rtz = rbz + 2.0 * lz  # the top corner e + 4 is straight above it (body frame)
        zb = pz + a[6] * rbx + a[7] * rby + a[8] * rbz - rim
        zt = zb + 2.0 * lz * a[8]
        if zt <= 0.0 or zb >= 0.0:
            continue
        obx, oby, _ = body_offset(a, rbx, rby, rbz)
        bx = px + obx
        by = py + oby
        # the edge, bottom to top, in the world: A (0, 0, 2 lz)
        ex = 2.0 * lz * a[2]
        ey = 2.0 * lz * a[5]
        ez = 2.0 * lz * a[8]
        # the fade's factor and its rate (the top or bottom corner's vertical speed)
        fade = 1.0
        fade_corner = 0
        if zt < chamfer and zt <= -zb:
            fade = zt / chamfer
            fade_corner = 1
        elif -zb < chamfer:
            fade = -zb / chamfer
            fade_corner = -1
        for j in range(2):
            if j == 0:  # the X walls' top edge (along Y)
                pen, sgn, nu, nz, sp = edge_rim(bx - sx, zb, ex, ez, wall_x)
                nx_ = nu
                ny_ = 0.0
            else:  # the Y walls' top edge (along X)
                pen, sgn, nu, nz, sp = edge_rim(by - sy, zb, ey, ez, wall_y)
                nx_ = 0.0
                ny_ = nu
            if pen < -EDGE_ZONE:  # far from the rim: no contact, no approach to track
                continue
            # the closest point on the box's edge (body frame) and its velocity
            rqx = rbx
            rqy = rby
            rqz = rbz + sp * (rtz - rbz)
            _, _, _, uqx, uqy, uqz = body_point(a, px, py, pz, vx, vy, vz, om1, om2, om3,
                                                rqx, rqy, rqz)
            rvx = uqx - svx
            rvy = uqy - svy
            rvz = uqz - svz
            vn = rvx * nx_ + rvy * ny_ + rvz * nz
            pend = -vn
            if pen <= 0.0:
                aux[eo + j] = pend if pend > 0.0 else 0.0
                continue
            aux[eo + j] = -1.0
            tvx = rvx - vn * nx_
            tvy = rvy - vn * ny_
            tvz = rvz - vn * nz
            vt = math.sqrt(tvx * tvx + tvy * tvy + tvz * tvz)
            f_el, fn = normal_force(fade * kw, nw,
                                    impact_damping(zetaw, y[S_EDGE_VIMP + 2 * e + j], vmin),
                                    pen, pend)
            mr = stribeck_ratio(vt, muw0, muw1, vs, eps) * fn
            kfx = fn * nx_ - mr * tvx
            kfy = fn * ny_ - mr * tvy
            kfz = fn * nz - mr * tvz
            d_wc += (fn - f_el) * pend
            d_wf += mr * vt * vt
            u_contact += f_el * pen / (nw + 1.0)
            if fade_corner != 0 and fade > 0.0:
                # d(fade)/dt from the vertical speed of the corner that sets it
                _, _, _, _, _, ucz = body_point(a, px, py, pz, vx, vy, vz, om1, om2, om3, rbx,
                                                rby, rtz if fade_corner > 0 else rbz)
                dfade = fade_corner * (ucz - svz) / chamfer
                d_rim -= dfade * f_el * pen / ((nw + 1.0) * fade)
            n_contacts += 1.0
            aux[A_EDGE_PEN + 2 * e + j] = pen
            aux[A_CORNER_FN + e + 4] += fn
            aux[A_WALL_FN + (2 * j if sgn < 0.0 else 2 * j + 1)] += fn
            fx += kfx
            fy += kfy
            fz += kfz
            fcx += kfx
            fcy += kfy
            fcz += kfz
            e_wall += kfx * svx + kfy * svy + kfz * svz
            m1, m2, m3 = body_moment(a, rqx, rqy, rqz, kfx, kfy, kfz)
            mb1 += m1
            mb2 += m2
            mb3 += m3
    return (fx, fy, fz, mb1, mb2, mb3, u_contact, d_wc, d_wf, d_rim, d_fc, d_ff, e_wall,
            n_contacts, fcx, fcy, fcz)


@njit(cache=True, inline="always")
def _container(p, fx, fy, fz, mb1, mb2, mb3, om1, om2, om3, c2, s2, c3, s3, td1, td2, td3,
               dy):
    """The container and spreader as one rigid body about its centre of mass (eqs. 28-41,
    errata): ``m a = F``, Euler's ``I w_dot = M - w x I w`` and
    ``th_ddot = G2^-1 (w_dot - G2_dot th_dot)``. Writes the body's derivatives."""
    inv_m = 1.0 / p[P_MASS]
    dy[S_VEL] = fx * inv_m
    dy[S_VEL + 1] = fy * inv_m
    dy[S_VEL + 2] = fz * inv_m
    i1, i2, i3 = p[P_IXX], p[P_IYY], p[P_IZZ]
    wd1 = (mb1 - (i3 - i2) * om2 * om3) / i1  # Euler: I w_dot = M - w x I w
    wd2 = (mb2 - (i1 - i3) * om3 * om1) / i2
    wd3 = (mb3 - (i2 - i1) * om1 * om2) / i3
    # G2_dot th_dot
    gd1 = (-s2 * c3 * td2 - c2 * s3 * td3) * td1 + c3 * td3 * td2
    gd2 = (s2 * s3 * td2 - c2 * c3 * td3) * td1 - s3 * td3 * td2
    gd3 = c2 * td2 * td1
    b1 = wd1 - gd1
    b2 = wd2 - gd2
    b3 = wd3 - gd3
    tdd1 = (c3 * b1 - s3 * b2) / c2
    dy[S_ANG] = td1
    dy[S_ANG + 1] = td2
    dy[S_ANG + 2] = td3
    dy[S_ANGD] = tdd1
    dy[S_ANGD + 1] = s3 * b1 + c3 * b2
    dy[S_ANGD + 2] = b3 - s2 * tdd1


@njit(cache=True, _nrt=False)
def rhs_ship(y, p, w_cmd, dy, aux, sx, sy, sz, svx, svy, svz):
    """:func:`rhs` with the hold's motion given (:func:`ship_motion` at the time of ``y``):
    the integrator evaluates it once per distinct stage time. The subsystems are the inlined
    components above: drive, shafts, ropes (and equaliser), drum bearing, hold contact,
    container."""
    g = p[P_G]
    m_mot = _drive(y, p, w_cmd, dy)
    drum_torque, d_shaft, u_shaft, d_brake = _shafts(y, p, m_mot, dy)
    w1 = y[S_W1]
    w2 = y[S_W2]
    w10 = y[S_W10]

    # ------------------------------------------------------------ container kinematics
    px, py, pz = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    vx, vy, vz = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    th2, th3 = y[S_ANG + 1], y[S_ANG + 2]
    td1, td2, td3 = y[S_ANGD], y[S_ANGD + 1], y[S_ANGD + 2]
    a = rot_matrix(y[S_ANG], th2, th3)
    c2, s2 = math.cos(th2), math.sin(th2)
    c3, s3 = math.cos(th3), math.sin(th3)
    om1, om2, om3 = angular_velocity(c2, s2, c3, s3, td1, td2, td3)
    mass = p[P_MASS]
    fx = 0.0
    fy = 0.0
    fz = -mass * g
    mb1 = 0.0
    mb2 = 0.0
    mb3 = 0.0

    # ------------------------------------------------------------ ropes and sheaves
    if p[P_RIGID_DRUM] > 0.5:
        ddx = 0.0
        ddz = 0.0
        ddvx = 0.0
        ddvz = 0.0
    else:
        ddx, ddz, ddvx, ddvz = y[S_DX], y[S_DZ], y[S_DVX], y[S_DVZ]
    r10 = p[P_R10]
    f_drum_x = 0.0
    f_drum_z = 0.0
    d_rope = 0.0
    s_rope = 0.0
    u_rope = 0.0
    ke_sheaves = 0.0
    f_eq = 0.0
    equalised = p[P_EQUALISED] > 0.5
    massless = p[P_MASSLESS] > 0.5
    pat = fall_pattern(p)
    if equalised:
        f_eq, dr, sr, ur = _equaliser(y, p, pat, a, px, py, pz, vx, vy, vz, om1, om2, om3, ddx, ddz,
                                      ddvx, ddvz)
        d_rope += dr
        s_rope += sr
        u_rope += ur
    for r in range(2):
        (rxa, rya, rza, dax, day, daz, la, fa, rxb, ryb, rzb, dbx, dby, dbz, lb, fb, d_rope,
         s_rope, u_rope, d_shaft, ke_sheaves) = _rope(
            y, p, r, pat, equalised, massless, a, px, py, pz, vx, vy, vz, om1, om2, om3, ddx, ddz,
            ddvx, ddvz, f_eq, d_rope, s_rope, u_rope, d_shaft, ke_sheaves, dy, aux)
        # forces on the spreader pull towards the upper ends; fall A pulls the drum down
        ka = fa / la
        kb = fb / lb
        fx += ka * dax + kb * dbx
        fy += ka * day + kb * dby
        fz += ka * daz + kb * dbz
        m1, m2, m3 = body_moment(a, rxa, rya, rza, ka * dax, ka * day, ka * daz)
        mb1 += m1
        mb2 += m2
        mb3 += m3
        m1, m2, m3 = body_moment(a, rxb, ryb, rzb, kb * dbx, kb * dby, kb * dbz)
        mb1 += m1
        mb2 += m2
        mb3 += m3
        f_drum_x -= ka * dax
        f_drum_z -= ka * daz
        drum_torque -= r10 * fa

    # ------------------------------------------------------------ drum, hold, container
    u_contact, fn_b, p_bf, d_bc = _bearing(y, p, f_drum_x, f_drum_z, drum_torque, 0.0, dy)
    (fx, fy, fz, mb1, mb2, mb3, u_contact, d_wc, d_wf, d_rim, d_fc, d_ff, e_wall, n_contacts,
     fcx, fcy, fcz) = _hold_contact(y, p, a, px, py, pz, vx, vy, vz, om1, om2, om3, sx, sy, sz,
                                    svx, svy, svz, fx, fy, fz, mb1, mb2, mb3, u_contact, aux)
    dy[S_POS] = vx
    dy[S_POS + 1] = vy
    dy[S_POS + 2] = vz
    _container(p, fx, fy, fz, mb1, mb2, mb3, om1, om2, om3, c2, s2, c3, s3, td1, td2, td3, dy)

    # ------------------------------------------------------------ ledger and outputs
    dy[S_E_MOTOR] = m_mot * w1
    dy[S_E_WALL] = e_wall
    dy[S_D_ROPE] = d_rope
    dy[S_E_ROPE_PAID] = s_rope
    dy[S_D_SHAFT] = d_shaft
    dy[S_D_BEARING_CONTACT] = d_bc
    dy[S_D_BEARING_FRICTION] = p_bf
    dy[S_D_WALL_CONTACT] = d_wc
    dy[S_D_WALL_FRICTION] = d_wf
    dy[S_D_FLOOR_CONTACT] = d_fc
    dy[S_D_FLOOR_FRICTION] = d_ff
    dy[S_D_RIM] = d_rim
    dy[S_D_BRAKE] = d_brake

    i1, i2, i3 = p[P_IXX], p[P_IYY], p[P_IZZ]
    aux[A_MOTOR_TORQUE] = m_mot
    aux[A_MOTOR_POWER] = m_mot * w1
    aux[A_WALL_FRICTION_POWER] = d_wf
    aux[A_FLOOR_FRICTION_POWER] = d_ff
    aux[A_BEARING_FRICTION_POWER] = p_bf
    aux[A_BEARING_FN] = fn_b
    aux[A_SHIP_POS] = sx
    aux[A_SHIP_POS + 1] = sy
    aux[A_SHIP_POS + 2] = sz
    aux[A_SHIP_VEL] = svx
    aux[A_SHIP_VEL + 1] = svy
    aux[A_SHIP_VEL + 2] = svz
    aux[A_U_ROPE] = u_rope
    aux[A_U_CONTACT] = u_contact
    aux[A_U_SHAFT] = u_shaft
    aux[A_KINETIC] = (0.5 * mass * (vx * vx + vy * vy + vz * vz)
                      + 0.5 * (i1 * om1 * om1 + i2 * om2 * om2 + i3 * om3 * om3)
                      + 0.5 * p[P_I1] * w1 * w1 + 0.5 * p[P_I2] * w2 * w2
                      + 0.5 * p[P_I10] * w10 * w10
                      + 0.5 * p[P_M10] * (ddvx * ddvx + ddvz * ddvz) + ke_sheaves)
    aux[A_POTENTIAL] = mass * g * pz + p[P_M10] * g * ddz
    aux[A_N_WALL_CONTACTS] = n_contacts
    aux[A_WALL_FORCE] = fcx
    aux[A_WALL_FORCE + 1] = fcy
    aux[A_WALL_FORCE + 2] = fcz
