"""Fixed-step RK4 over the model's right-hand side, single and batched, allocation-free.

With sheave inertia the step is RK4's exponential form (ETDRK4) on the stiff inter-sheave
damping and classical RK4 on everything else (see ``_etd_after_k1``); without, classical RK4.

Work buffers are passed in: ``work`` has shape (5, N_STATE) per system (k1..k4 and the stage
state). ``aux`` receives the outputs at the final state of each call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from crane_env.kernel.geometry import (
    PITCH_LIMIT,
    angular_velocity,
    body_offset,
    body_point,
    corner_offset,
    edge_rim,
    impact_damping,
    normal_force,
    rot_matrix,
    stribeck_ratio,
    wall_penetration,
)
from crane_env.kernel.layout import (
    A_CORNER_FN,
    A_EDGE_APPROACH,
    A_FALL_T,
    A_FLOOR_FN,
    A_KINETIC,
    A_MOTOR_POWER,
    A_PEAK_ACC_Z,
    A_PEAK_CORNER_FN,
    A_PEAK_FALL_T,
    A_PEAK_MOTOR_POWER,
    A_POTENTIAL,
    A_SEG_T,
    A_U_CONTACT,
    A_U_ROPE,
    A_U_SHAFT,
    A_WALL_APPROACH,
    N_DYN,
    N_MEMORY_START,
    N_STATE,
    P_BRAKE_CAP,
    P_BRAKE_DEAD,
    P_BRAKE_K,
    P_BRAKE_ON,
    P_BRAKE_WSET,
    P_C12,
    P_CHAMFER,
    P_CHIF,
    P_COM,
    P_CS,
    P_DEPTH,
    P_EA,
    P_EPS,
    P_EPSF,
    P_EQUALISED,
    P_GAPX,
    P_GAPY,
    P_IS,
    P_K12,
    P_KF,
    P_KW,
    P_LSEG,
    P_LX,
    P_LY,
    P_LZ,
    P_MASS,
    P_MASSLESS,
    P_MUF,
    P_MUW0,
    P_MUW1,
    P_NW,
    P_RS,
    P_TAU_ROPE,
    P_U,
    P_VIMP_MIN,
    P_VS,
    P_ZETAW,
    S_ANG,
    S_ANGD,
    S_BRAKE_SET,
    S_BRAKE_Z,
    S_D_BRAKE,
    S_D_ROPE,
    S_D_SHAFT,
    S_E_MOTOR,
    S_E_ROPE_PAID,
    S_E_WALL,
    S_EDGE_VIMP,
    S_M,
    S_PHI1,
    S_PHI2,
    S_POS,
    S_SHEAVE_PHI,
    S_SHEAVE_W,
    S_VEL,
    S_W1,
    S_W2,
    S_WALL_VIMP,
    S_WREF,
)
from crane_env.kernel.physics import rhs, rhs_ship, ship_motion

STATUS_OK = 0
STATUS_NONFINITE = 1
#: the energy ledger stopped closing over one advance() call (the state is finite)
STATUS_LEDGER = 2
#: the container's pitch passed geometry.PITCH_LIMIT (80 degrees): the Cardan angles are
#: singular at 90 degrees (eq. 34), so the run ends here, at the end of the step that passed it
STATUS_CARDAN = 3
#: advance() reports STATUS_LEDGER when the call's ledger residual exceeds
#: LEDGER_REL_TOL x (the call's gross energy flow) + LEDGER_ABS_TOL. A healthy integration
#: stays orders of magnitude below: ~1e-4 of the flow in a full-speed drop on the floor
#: (tests/test_refinement.py), < 1e-8 in a lift.
LEDGER_REL_TOL = 1.0e-2
LEDGER_ABS_TOL = 1.0  # J

#: contact-aware refinement (see :func:`refinement`): the most a corner may travel towards the
#: floor or a wall in one RK4 step (m). A Hertz impact (k = 1.5e9 N/m^1.5, n = 1.5) of a
#: 500 kg box at 0.7 m/s lasts ~8 ms; with this and REFINE_RATE the energy ledger of such a
#: drop closes to 3e-7 (2e-5 at the plain 1 ms step; tests/test_refinement.py).
REFINE_TRAVEL = 1.0e-4
#: a corner within this distance (m) of the floor or a wall, plus its travel in the step,
#: counts as approaching it
REFINE_ZONE = 5.0e-3
#: the largest product of a contact's rate (Hertz stiffness, its damping, the friction's
#: slope; 1/s) and the sub-step (RK4's stability limit on the negative real axis is 2.79)
REFINE_RATE = 0.5
#: the largest subdivision of one step (the step of a very fast impact is h / REFINE_MAX)
REFINE_MAX = 64
#: the sub-step (s) of a step with sheave inertia in which a segment or a fall changes between
#: slack and taut (the ropes' take-up, a slack rope snatching): classical RK4, a ninth of its
#: stability limit of 9.4e-5 s on the segments' damping
SHEAVE_TRANSITION_STEP = 1.0e-5
#: the largest kinetic energy (J) of the sheaves' free transient in the stiff modes at a step's
#: start (:func:`_sheave_transient`). The split integrates that transient exactly, but it decays
#: in ~0.1 ms, far inside the step, and RK4's quadrature of the damping's dissipation rate then
#: misses up to ~h |lambda| / 3 times its energy (about 10x at 1 ms); above this the step is
#: redone as classical sub-steps of SHEAVE_TRANSITION_STEP
SHEAVE_TRANSIENT_ENERGY = 1.0e-4


@njit(cache=True, inline="always")
def latch_memory(y, aux):
    """Update the contact memory of ``y`` (layout.MEMORY_FIELDS) from the right-hand side just
    evaluated at ``y`` (its ``aux``), before a step's stages: a corner off a wall records its
    approach speed towards it, a corner in contact keeps the one it had at the onset. A
    contact that begins within the step therefore takes the approach speed at the step's
    start (the free flight's, to within the step's gravity-free drift), and no stage of a step
    sees the memory change. The right-hand side gives the memory a zero derivative."""
    for i in range(16):
        v = aux[A_WALL_APPROACH + i]
        if v >= 0.0:
            y[S_WALL_VIMP + i] = v
    for i in range(8):
        v = aux[A_EDGE_APPROACH + i]
        if v >= 0.0:
            y[S_EDGE_VIMP + i] = v


#: the brake releases once the motor torque carries the load's torque on the motor shaft to
#: within this fraction of the brake's capacity (the drive's torque proving); the presliding
#: spring then holds at most 2 % of the capacity, whose energy (<= 0.03 J at the paper
#: profile) is dissipated at release
BRAKE_PROVING_TOLERANCE = 0.02


@njit(cache=True, _nrt=False)
def switch_brake(y, p, w_cmd):
    """Set or release the holding brake between steps (``S_BRAKE_SET``); returns whether it
    changed (the caller then re-evaluates the step's ``k1``).

    It sets when the speed command and the ramped reference are within the dead band
    (``P_BRAKE_DEAD``, "the reference is zero") and the motor turns slower than
    ``P_BRAKE_WSET``; it releases when the command leaves the dead band and the motor torque
    carries the load's torque on the motor shaft (``T12 = k12 D12 + c12 D12_dot``) to within
    :data:`BRAKE_PROVING_TOLERANCE` of the capacity (:func:`~crane_env.kernel.physics._drive`
    builds it). At release the presliding spring's energy ``k_b z^2 / 2`` goes to the brake's
    dissipation and ``z`` to 0, so the energy ledger stays closed."""
    if p[P_BRAKE_ON] < 0.5:
        return False
    dead = p[P_BRAKE_DEAD]
    if y[S_BRAKE_SET] > 0.5:
        if abs(w_cmd) <= dead:
            return False
        u = p[P_U]
        t12 = p[P_K12] * (y[S_PHI1] - u * y[S_PHI2]) + p[P_C12] * (y[S_W1] - u * y[S_W2])
        if y[S_M] < t12 - BRAKE_PROVING_TOLERANCE * p[P_BRAKE_CAP]:
            return False
        z = y[S_BRAKE_Z]
        y[S_D_BRAKE] += 0.5 * p[P_BRAKE_K] * z * z
        y[S_BRAKE_Z] = 0.0
        y[S_BRAKE_SET] = 0.0
        return True
    if abs(w_cmd) <= dead and abs(y[S_WREF]) <= dead and abs(y[S_W1]) <= p[P_BRAKE_WSET]:
        y[S_BRAKE_Z] = 0.0
        y[S_BRAKE_SET] = 1.0
        return True
    return False


@njit(cache=True, _nrt=False)
def rk4_step(t, y, p, w_cmd, h, work, aux):
    """One step of size ``h`` (s), in place on ``y``: classical RK4, or with sheave inertia its
    exponential form (:func:`_etd_after_k1`, redone as classical sub-steps where needed)."""
    _rk4_step_ramp(t, y, p, w_cmd, 0.0, h, work, aux)


@njit(cache=True, _nrt=False)
def _rk4_step_ramp(t, y, p, w_cmd, w_rate, h, work, aux):
    """:func:`rk4_step` with the command ``w_cmd + w_rate (tau - t)`` at each stage time."""
    rhs(t, y, p, w_cmd, work[0], aux)
    latch_memory(y, aux)
    _rk4_after_k1(t, y, p, w_cmd, w_rate, h, work, aux)


@njit(cache=True, _nrt=False)
def _rk4_after_k1(t, y, p, w_cmd, w_rate, h, work, aux):
    """Stages 2-4 and the update of a step whose ``k1 = rhs(t, y)`` is in ``work[0]``: classical
    RK4, or its exponential form (:func:`_etd_after_k1`) when the sheaves have inertia.
    ``work[0]`` is overwritten. The motor speed command at stage time ``tau`` is
    ``w_cmd + w_rate (tau - t)`` (rad/s; ``w_rate = 0``: held, bit for bit the constant
    command)."""
    if p[P_MASSLESS] > 0.5 or p[P_EQUALISED] > 0.5:
        _classic_after_k1(t, y, p, w_cmd, w_rate, h, work, aux)
    elif not _etd_after_k1(t, y, p, w_cmd, w_rate, h, work, aux):
        # a segment or a fall changed between slack and taut within the step (a segment's
        # stiff damping was outside the split for part of it, or a fall kinked the sheaves'
        # forcing), or the sheaves started in a strong free transient. Redo the step (y is
        # untouched) as classical RK4 sub-steps, which are stable on that damping, resolve
        # the kink and integrate the transient's dissipation.
        m = int(math.ceil(h / SHEAVE_TRANSITION_STEP - 1e-9))
        hm = h / m
        for j in range(m):
            wj = w_cmd + w_rate * (j * hm)
            rhs(t + j * hm, y, p, wj, work[0], aux)
            latch_memory(y, aux)
            _classic_after_k1(t + j * hm, y, p, wj, w_rate, hm, work, aux)


@njit(cache=True, _nrt=False)
def _classic_after_k1(t, y, p, w_cmd, w_rate, h, work, aux):
    """Classical RK4: stages 2-4 and the update (command ``w_cmd + w_rate (tau - t)``)."""
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    yt = work[4]
    n = N_MEMORY_START  # the memory after it has a zero derivative: copied, not integrated
    for i in range(n, N_STATE):
        yt[i] = y[i]
    hh = 0.5 * h
    w_mid = w_cmd + w_rate * hh
    w_end = w_cmd + w_rate * h
    for i in range(n):
        yt[i] = y[i] + hh * k1[i]
    # stages 2 and 3 share their time: the hold's motion is evaluated once for both
    sx, sy, sz, svx, svy, svz = ship_motion(t + hh, p)
    rhs_ship(yt, p, w_mid, k2, aux, sx, sy, sz, svx, svy, svz)
    for i in range(n):
        yt[i] = y[i] + hh * k2[i]
    rhs_ship(yt, p, w_mid, k3, aux, sx, sy, sz, svx, svy, svz)
    for i in range(n):
        yt[i] = y[i] + h * k3[i]
    rhs(t + h, yt, p, w_end, k4, aux)
    h6 = h / 6.0
    for i in range(n):
        y[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


# ---------------------------------------------------------------- exponential RK4 (sheaves)
#
# With sheave inertia, the damping of the short rope segments between neighbouring sheaves
# (c = EA tau / l_seg ~ 8e5 N s/m on an effective mass I_s / r_s^2 ~ 84 kg) gives two
# overdamped modes per rope at about -1e4 and -3e4 1/s, which cap classical RK4 at ~9e-5 s
# while every other mode of the model allows ~3e-3 s. That damping is linear in the sheave
# speeds: d(w_s)/dt = L w_s + (the rest), with L = -(c_L Lap(k1, k2) + c_s / I_s) per rope,
# Lap the weighted Laplacian of the sheave chain, c_L = r_s^2 tau / I_s and k_j = EA / l_j of
# each taut inter-sheave segment. The step integrates that part exactly (Cox & Matthews' ETDRK4,
# J. Comput. Phys. 176 (2002) 430), with L frozen at the step's start and the rest, N = f - L w,
# as in RK4. Where L = 0 (every state but the six sheave speeds) the scheme is classical RK4,
# so it is fourth-order and reduces to the classical step for the other states.


@njit(cache=True, inline="always")
def _phi123(z, ez):
    """phi_1, phi_2, phi_3 of a real ``z`` (``ez = exp(z)``): phi_k = sum_j z^j / (j + k)!."""
    if abs(z) < 0.5:
        p1 = 0.0
        p2 = 0.0
        p3 = 0.0
        t1 = 1.0
        t2 = 0.5
        t3 = 1.0 / 6.0
        for j in range(15):
            p1 += t1
            p2 += t2
            p3 += t3
            t1 *= z / (j + 2)
            t2 *= z / (j + 3)
            t3 *= z / (j + 4)
        return p1, p2, p3
    p1 = (ez - 1.0) / z
    p2 = (p1 - 1.0) / z
    p3 = (p2 - 0.5) / z
    return p1, p2, p3


@njit(cache=True, _nrt=False)
def _etd_weights(mu, h):
    """ETDRK4 weights of one eigenvalue ``mu`` (1/s) of L for the step ``h`` (s):
    ``(E2, Q2, E, C, F1, F2, F3)`` with E2 = e^(z/2), Q2 = h/2 phi_1(z/2), E = e^z,
    C = (E2 - 1) Q2, F1 = h (phi_1 - 3 phi_2 + 4 phi_3), F2 = 2 h (phi_2 - 2 phi_3),
    F3 = h (4 phi_3 - phi_2), z = h mu."""
    if mu == 0.0:
        return 1.0, 0.5 * h, 1.0, 0.0, h / 6.0, h / 3.0, h / 6.0
    z = h * mu
    e2 = math.exp(0.5 * z)
    q1, _, _ = _phi123(0.5 * z, e2)
    q2 = 0.5 * h * q1
    e = e2 * e2
    p1, p2, p3 = _phi123(z, e)
    return (e2, q2, e, (e2 - 1.0) * q2, h * (p1 - 3.0 * p2 + 4.0 * p3),
            2.0 * h * (p2 - 2.0 * p3), h * (4.0 * p3 - p2))


@njit(cache=True, _nrt=False)
def sheave_damping(y, p, r):
    """The linear stiff part L of rope ``r``'s sheave speeds at state ``y``:
    ``(mu0, w1, w2)`` with ``L = mu0 I - Lap(w1, w2)`` (1/s), ``w_j = c_L k_j`` for a taut
    segment ``j`` (as :func:`crane_env.kernel.physics.rope_segment` decides it), else 0."""
    rs = p[P_RS]
    tau = p[P_TAU_ROPE]
    lseg = p[P_LSEG]
    c = rs * rs * tau * p[P_EA] / p[P_IS]
    base = S_SHEAVE_PHI + 3 * r
    wbase = S_SHEAVE_W + 3 * r
    w1 = 0.0
    w2 = 0.0
    for j in range(2):
        l_j = lseg - rs * y[base + j] + rs * y[base + j + 1]
        e = lseg - l_j
        if e > 0.0 and e + tau * rs * (y[wbase + j] - y[wbase + j + 1]) > 0.0:
            if j == 0:
                w1 = c / l_j
            else:
                w2 = c / l_j
    return -p[P_CS] / p[P_IS], w1, w2


@njit(cache=True, inline="always")
def _spectral(g0, g1, g2, w1, w2):
    """The weights ``(a0, alpha, beta)`` of ``g(L) v = a0 P0 v + alpha Lap v + beta (v - P0 v)``
    from ``g`` at L's eigenvalues: mu0 on ``P0`` = the mean over the three sheaves (Lap's null
    space), and mu0 - sigma_1,2 on its complement, sigma_1,2 = w1 + w2 +- d."""
    if w1 + w2 == 0.0:
        return g0, 0.0, g0
    d = math.sqrt(w1 * w1 + w2 * w2 - w1 * w2)
    s1 = w1 + w2 + d
    s2 = w1 + w2 - d
    return g0, (g1 - g2) / (2.0 * d), (g2 * s1 - g1 * s2) / (2.0 * d)


@njit(cache=True, inline="always")
def _split_eigenvalues(mu0, w1, w2):
    """L's eigenvalues (1/s) off its mean mode: ``mu0 - sigma_1,2``, ``sigma_1,2 = w1 + w2 +- d``,
    ``d = sqrt(w1^2 + w2^2 - w1 w2)`` (the nonzero eigenvalues of the chain's Laplacian)."""
    d = math.sqrt(w1 * w1 + w2 * w2 - w1 * w2)
    return mu0 - (w1 + w2 + d), mu0 - (w1 + w2 - d)


@njit(cache=True, inline="always")
def _apply(c, w1, w2, v0, v1, v2):
    """``g(L) v`` for the weights ``c = (a0, alpha, beta)`` of :func:`_spectral`."""
    m = (v0 + v1 + v2) / 3.0
    l0 = w1 * (v0 - v1)
    l1 = w1 * (v1 - v0) + w2 * (v1 - v2)
    l2 = w2 * (v2 - v1)
    a0, al, be = c
    return (a0 * m + al * l0 + be * (v0 - m), a0 * m + al * l1 + be * (v1 - m),
            a0 * m + al * l2 + be * (v2 - m))


@njit(cache=True, _nrt=False)
def _rope_weights(mu0, w1, w2, h):
    """The seven spectral weight triples of one rope's L for the step ``h``."""
    g0 = _etd_weights(mu0, h)
    if w1 + w2 == 0.0:
        g1 = g0
        g2 = g0
    else:
        mu1, mu2 = _split_eigenvalues(mu0, w1, w2)
        g1 = _etd_weights(mu1, h)
        g2 = _etd_weights(mu2, h)
    return (_spectral(g0[0], g1[0], g2[0], w1, w2), _spectral(g0[1], g1[1], g2[1], w1, w2),
            _spectral(g0[2], g1[2], g2[2], w1, w2), _spectral(g0[3], g1[3], g2[3], w1, w2),
            _spectral(g0[4], g1[4], g2[4], w1, w2), _spectral(g0[5], g1[5], g2[5], w1, w2),
            _spectral(g0[6], g1[6], g2[6], w1, w2))


@njit(cache=True, _nrt=False)
def _remove_linear(k, x, r, mu0, w1, w2):
    """``k <- k - L x`` on rope ``r``'s sheave speeds: the derivative becomes the rest N."""
    b = S_SHEAVE_W + 3 * r
    v0, v1, v2 = x[b], x[b + 1], x[b + 2]
    k[b] -= mu0 * v0 - w1 * (v0 - v1)
    k[b + 1] -= mu0 * v1 - w1 * (v1 - v0) - w2 * (v1 - v2)
    k[b + 2] -= mu0 * v2 - w2 * (v2 - v1)


@njit(cache=True, _nrt=False)
def _combine(out, r, w1, w2, ca, u, cb, n1, cc, n2, cd, n3, f2):
    """``out <- g_a(L) u + g_b(L) n1 + g_c(L) n2 + g_d(L) n3`` on rope ``r``'s sheave speeds
    (``n3`` is added ``f2``-weighted; the weight triples come from :func:`_rope_weights`)."""
    b = S_SHEAVE_W + 3 * r
    a0, a1, a2 = _apply(ca, w1, w2, u[b], u[b + 1], u[b + 2])
    b0, b1, b2 = _apply(cb, w1, w2, n1[b], n1[b + 1], n1[b + 2])
    c0, c1, c2 = _apply(cc, w1, w2, n2[b], n2[b + 1], n2[b + 2])
    d0, d1, d2 = _apply(cd, w1, w2, n3[b], n3[b + 1], n3[b + 2])
    out[b] = a0 + b0 + c0 + f2 * d0
    out[b + 1] = a1 + b1 + c1 + f2 * d1
    out[b + 2] = a2 + b2 + c2 + f2 * d2


@njit(cache=True, inline="always")
def _falls_taut(aux):
    """Bit mask of the falls that carry tension in the last right-hand side (``aux``)."""
    m = 0
    for k in range(4):
        if aux[A_FALL_T + k] > 0.0:
            m |= 1 << k
    return m


@njit(cache=True, _nrt=False)
def _split_changed(aux, a1, a2, b1, b2, falls):
    """Whether, in the last right-hand side (``aux``), an inter-sheave segment is taut where the
    split's weights are zero or slack where they are not, or a fall's slack or taut state
    differs from the mask ``falls`` of the step's start (a fall that snatches taut or goes
    slack kicks the sheaves, ~84 kg of effective mass each, within the step)."""
    return ((aux[A_SEG_T] > 0.0) != (a1 != 0.0) or (aux[A_SEG_T + 1] > 0.0) != (a2 != 0.0)
            or (aux[A_SEG_T + 2] > 0.0) != (b1 != 0.0)
            or (aux[A_SEG_T + 3] > 0.0) != (b2 != 0.0) or _falls_taut(aux) != falls)


@njit(cache=True, _nrt=False)
def _sheave_transient(y, k, p, r, mu0, w1, w2, h):
    """Kinetic energy (J) of rope ``r``'s sheaves in the free transient of L's stiff modes
    (``h mu < -1``): ``w + L^-1 N`` projected on them (``k`` holds N), the part of the sheave
    speeds that is not the modes' quasi-static response to the rest of the forcing."""
    if w1 + w2 == 0.0:
        return 0.0
    mu1, mu2 = _split_eigenvalues(mu0, w1, w2)
    s1 = 1.0 if h * mu1 < -1.0 else 0.0
    s2 = 1.0 if h * mu2 < -1.0 else 0.0
    if s1 + s2 == 0.0:
        return 0.0
    proj = _spectral(0.0, s1, s2, w1, w2)
    inv = _spectral(0.0, 1.0 / mu1 if s1 > 0.0 else 0.0, 1.0 / mu2 if s2 > 0.0 else 0.0, w1, w2)
    b = S_SHEAVE_W + 3 * r
    t0, t1, t2 = _apply(proj, w1, w2, y[b], y[b + 1], y[b + 2])
    q0, q1, q2 = _apply(inv, w1, w2, k[b], k[b + 1], k[b + 2])
    t0 += q0
    t1 += q1
    t2 += q2
    return 0.5 * p[P_IS] * (t0 * t0 + t1 * t1 + t2 * t2)


@njit(cache=True, _nrt=False)
def _etd_after_k1(t, y, p, w_cmd, w_rate, h, work, aux):
    """ETDRK4 on the sheave speeds, RK4 elsewhere: stages 2-4 and the update. ``aux`` holds the
    outputs of k1's evaluation. Returns False, with ``y`` unchanged, if the slack or taut state
    of a segment or a fall at a stage differs from the step's start (:func:`_split_changed`),
    or if the sheaves start in a strong free transient (:func:`_sheave_transient`); True once
    ``y`` is advanced.

    Stages (u the state at the step's start, N the rest of the derivative at each stage):
    ``a = E2 u + Q2 N_u``, ``b = E2 u + Q2 N_a``, ``c = E u + C N_u + 2 Q2 N_b`` and
    ``u+ = E u + F1 N_u + F2 (N_a + N_b) + F3 N_c`` (:func:`_etd_weights`).
    """
    # rope indices typed int64, not as literals: one compiled overload per helper
    r0 = np.int64(0)
    r1 = np.int64(1)
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    yt = work[4]
    n = N_MEMORY_START  # the memory after it has a zero derivative: copied, not integrated
    for i in range(n, N_STATE):
        yt[i] = y[i]
    hh = 0.5 * h
    w_mid = w_cmd + w_rate * hh
    w_end = w_cmd + w_rate * h
    falls = _falls_taut(aux)  # aux holds the outputs of k1's evaluation
    m0, a1, a2 = sheave_damping(y, p, r0)
    n0, b1, b2 = sheave_damping(y, p, r1)
    wa = _rope_weights(m0, a1, a2, h)
    wb = _rope_weights(n0, b1, b2, h)
    zero = (0.0, 0.0, 0.0)
    _remove_linear(k1, y, r0, m0, a1, a2)
    _remove_linear(k1, y, r1, n0, b1, b2)
    if (_sheave_transient(y, k1, p, r0, m0, a1, a2, h)
            + _sheave_transient(y, k1, p, r1, n0, b1, b2, h) > SHEAVE_TRANSIENT_ENERGY):
        return False
    # stage a
    for i in range(n):
        yt[i] = y[i] + hh * k1[i]
    _combine(yt, r0, a1, a2, wa[0], y, wa[1], k1, zero, k1, zero, k1, 0.0)
    _combine(yt, r1, b1, b2, wb[0], y, wb[1], k1, zero, k1, zero, k1, 0.0)
    sx, sy, sz, svx, svy, svz = ship_motion(t + hh, p)
    rhs_ship(yt, p, w_mid, k2, aux, sx, sy, sz, svx, svy, svz)
    if _split_changed(aux, a1, a2, b1, b2, falls):
        return False
    _remove_linear(k2, yt, r0, m0, a1, a2)
    _remove_linear(k2, yt, r1, n0, b1, b2)
    # stage b
    for i in range(n):
        yt[i] = y[i] + hh * k2[i]
    _combine(yt, r0, a1, a2, wa[0], y, wa[1], k2, zero, k1, zero, k1, 0.0)
    _combine(yt, r1, b1, b2, wb[0], y, wb[1], k2, zero, k1, zero, k1, 0.0)
    rhs_ship(yt, p, w_mid, k3, aux, sx, sy, sz, svx, svy, svz)
    if _split_changed(aux, a1, a2, b1, b2, falls):
        return False
    _remove_linear(k3, yt, r0, m0, a1, a2)
    _remove_linear(k3, yt, r1, n0, b1, b2)
    # stage c
    for i in range(n):
        yt[i] = y[i] + h * k3[i]
    _combine(yt, r0, a1, a2, wa[2], y, wa[3], k1, zero, k1, wa[1], k3, 2.0)  # E u + C N_u + 2 Q2 N_b
    _combine(yt, r1, b1, b2, wb[2], y, wb[3], k1, zero, k1, wb[1], k3, 2.0)
    rhs(t + h, yt, p, w_end, k4, aux)
    if _split_changed(aux, a1, a2, b1, b2, falls):
        return False
    _remove_linear(k4, yt, r0, m0, a1, a2)
    _remove_linear(k4, yt, r1, n0, b1, b2)
    # the update: the sheave speeds first (they read u), into yt
    for i in range(n):
        k2[i] += k3[i]  # N_a + N_b
    _combine(yt, r0, a1, a2, wa[2], y, wa[4], k1, wa[5], k2, wa[6], k4, 1.0)
    _combine(yt, r1, b1, b2, wb[2], y, wb[4], k1, wb[5], k2, wb[6], k4, 1.0)
    h6 = h / 6.0
    for i in range(n):
        y[i] += h6 * (k1[i] + 2.0 * k2[i] + k4[i])
    for i in range(6):
        y[S_SHEAVE_W + i] = yt[S_SHEAVE_W + i]
    return True


@njit(cache=True, inline="always")
def _ledger_terms(y, aux):
    """The energy ledger at one state (J): (motor work, hold work, stored, dissipated); stored
    is kinetic + potential + every spring + the strain energy paid onto the drum."""
    stored = (aux[A_KINETIC] + aux[A_POTENTIAL] + aux[A_U_ROPE] + aux[A_U_CONTACT]
              + aux[A_U_SHAFT] + y[S_E_ROPE_PAID])
    diss = y[S_D_ROPE]
    for i in range(S_D_SHAFT, S_D_BRAKE + 1):
        diss += y[i]
    return y[S_E_MOTOR], y[S_E_WALL], stored, diss


@njit(cache=True, _nrt=False)
def _peaks(aux, dy, peak_fn, peak_t, peak_p, peak_a):
    """The running peaks updated with the outputs ``aux`` and derivative ``dy`` of one
    evaluation: corner wall force, fall tension, motor shaft power, |CoM vertical
    acceleration|."""
    for k in range(8):
        if aux[A_CORNER_FN + k] > peak_fn:
            peak_fn = aux[A_CORNER_FN + k]
    for k in range(4):
        if aux[A_FALL_T + k] > peak_t:
            peak_t = aux[A_FALL_T + k]
    if aux[A_MOTOR_POWER] > peak_p:
        peak_p = aux[A_MOTOR_POWER]
    az = abs(dy[S_VEL + 2])
    if az > peak_a:
        peak_a = az
    return peak_fn, peak_t, peak_p, peak_a


@njit(cache=True, inline="always")
def _contact_rate(pen, vn, k, n, chi, mu_ratio, m_c, h):
    """The fastest rate (1/s) of one corner's contact with one surface, in units of the step's
    allowance: its normal travel (``|vn| / REFINE_TRAVEL``, counted when it is in contact or
    approaches within the zone plus one step's travel), and, in contact, the Hertz stiffness
    ``omega = sqrt(n F / (pen m_c))``, the Hunt-Crossley damping ``chi F / m_c`` and the
    regularised friction's slope ``mu(vt) F_N / (sqrt(vt^2 + eps^2) m_c)`` (``mu_ratio`` times
    ``F_N``), each divided by :data:`REFINE_RATE`. ``pen`` (m) is the penetration, positive
    in contact (the contact law is the kernel's, :func:`~crane_env.kernel.geometry.normal_force`),
    ``vn`` (m/s) positive towards the surface."""
    if pen <= 0.0:
        if vn > 0.0 and -pen < REFINE_ZONE + vn * h:
            return vn / REFINE_TRAVEL
        return 0.0
    f_el, fn = normal_force(k, n, chi, pen, vn)
    r = abs(vn) / REFINE_TRAVEL
    w = math.sqrt(n * f_el / (pen * m_c)) / REFINE_RATE
    if w > r:
        r = w
    w = chi * f_el / m_c / REFINE_RATE
    if w > r:
        r = w
    w = mu_ratio * fn / m_c / REFINE_RATE
    if w > r:
        r = w
    return r


@njit(cache=True, _nrt=False)
def corner_radius(p):
    """Largest distance (m) of a container corner from its centre of mass."""
    return math.sqrt((p[P_LX] + abs(p[P_COM])) ** 2 + (p[P_LY] + abs(p[P_COM + 1])) ** 2
                     + (p[P_LZ] + abs(p[P_COM + 2])) ** 2)


@njit(cache=True, _nrt=False)
def _touching(aux):
    """Whether the last right-hand side saw any wall or floor contact force."""
    for k in range(8):
        if aux[A_CORNER_FN + k] > 0.0:
            return True
    for k in range(4):
        if aux[A_FLOOR_FN + k] > 0.0:
            return True
    return False


@njit(cache=True, _nrt=False)
def refinement(t, y, p, h, radius=-1.0, in_contact=True):
    """Number of equal RK4 sub-steps for the step of size ``h`` from state ``y`` (>= 1).

    A fast impact on the floor or a wall is a stiff event of a few milliseconds: the Hertz
    spring, its damping and the regularised friction under the impact's force have rates far
    above the default step's, which then under-resolves the impact (or, for the friction,
    turns unstable) and the energy ledger stops closing. The step is divided so that no corner
    that is in contact, or within :data:`REFINE_ZONE` (plus the step's travel) of the floor
    or of a wall of the cell, travels more than :data:`REFINE_TRAVEL` along the surface's normal
    per sub-step, and so that every contact rate (see :func:`_contact_rate`) times the sub-step
    is at most :data:`REFINE_RATE`, with a corner's effective mass taken as a quarter of the
    container's (a long box's corner: ``1/m_eff = 1/m + r^2/I ~ 4/m``). On the floor at rest,
    in free flight and in the wall contacts of the reference lifts this returns 1, so the
    default step (chosen by the step-convergence test) is unchanged there.

    ``radius`` (:func:`corner_radius`) and ``in_contact=False`` (no contact force in the last
    right-hand side, :func:`_touching`) enable a cheap exit when no corner can be near a stiff
    event; :func:`advance` passes them. The defaults always run the full check.
    """
    sx, sy, sz, svx, svy, svz = ship_motion(t, p)
    if not in_contact:
        # cheap exit: no contact force in the last evaluation, and no corner can travel more
        # than REFINE_TRAVEL towards a wall, or towards the floor while near it, in this step
        # (a corner's speed is at most the centre's plus |omega| radius, and
        # |omega| <= sqrt(3) sum |theta_dot| since the entries of G2 are at most 1)
        spin = 1.7320508075688772 * radius * (abs(y[S_ANGD]) + abs(y[S_ANGD + 1])
                                              + abs(y[S_ANGD + 2]))
        lateral = max(abs(y[S_VEL] - svx), abs(y[S_VEL + 1] - svy)) + spin
        down = svz - y[S_VEL + 2] + spin
        far = y[S_POS + 2] - sz - radius > REFINE_ZONE + max(down, 0.0) * h
        if lateral * h <= REFINE_TRAVEL and (far or down * h <= REFINE_TRAVEL):
            return 1
    a = rot_matrix(y[S_ANG], y[S_ANG + 1], y[S_ANG + 2])
    c2, s2 = math.cos(y[S_ANG + 1]), math.sin(y[S_ANG + 1])
    c3, s3 = math.cos(y[S_ANG + 2]), math.sin(y[S_ANG + 2])
    om1, om2, om3 = angular_velocity(c2, s2, c3, s3, y[S_ANGD], y[S_ANGD + 1], y[S_ANGD + 2])
    lx, ly = p[P_LX], p[P_LY]
    wall_x = lx + p[P_GAPX]
    wall_y = ly + p[P_GAPY]
    rim = sz + p[P_DEPTH]
    m_c = 0.25 * p[P_MASS]
    kw, nw, chif = p[P_KW], p[P_NW], p[P_CHIF]
    zetaw, vmin = p[P_ZETAW], p[P_VIMP_MIN]
    muw0, muw1, vs, eps = p[P_MUW0], p[P_MUW1], p[P_VS], p[P_EPS]
    kf, muf, epsf = p[P_KF], p[P_MUF], p[P_EPSF]
    rate = 0.0
    for k in range(8):
        rx, ry, rz = corner_offset(p, k)
        qx, qy, qz, ux, uy, uz = body_point(a, y[S_POS], y[S_POS + 1], y[S_POS + 2],
                                            y[S_VEL], y[S_VEL + 1], y[S_VEL + 2],
                                            om1, om2, om3, rx, ry, rz)
        rvx = ux - svx
        rvy = uy - svy
        rvz = uz - svz
        if k < 4:  # the floor, under the bottom corners
            vt = math.sqrt(rvx * rvx + rvy * rvy)
            r = _contact_rate(sz - qz, -rvz, kf, nw, chif,
                              muf / math.sqrt(vt * vt + epsf * epsf), m_c, h)
            if r > rate:
                rate = r
        if qz < rim:  # the walls of the cell
            pen, sgn = wall_penetration(qx - sx, wall_x)
            vt = math.sqrt(rvy * rvy + rvz * rvz)
            r = _contact_rate(pen, -sgn * rvx, kw, nw,
                              impact_damping(zetaw, y[S_WALL_VIMP + 2 * k], vmin),
                              stribeck_ratio(vt, muw0, muw1, vs, eps), m_c, h)
            if r > rate:
                rate = r
            pen, sgn = wall_penetration(qy - sy, wall_y)
            vt = math.sqrt(rvx * rvx + rvz * rvz)
            r = _contact_rate(pen, -sgn * rvy, kw, nw,
                              impact_damping(zetaw, y[S_WALL_VIMP + 2 * k + 1], vmin),
                              stribeck_ratio(vt, muw0, muw1, vs, eps), m_c, h)
            if r > rate:
                rate = r
    # the vertical edges on the walls' top edge (the rim), while they straddle it: the same
    # rates at the closest point, with the chamfer's fade on the stiffness
    lz = p[P_LZ]
    chamfer = p[P_CHAMFER]
    ex = 2.0 * lz * a[2]
    ey = 2.0 * lz * a[5]
    ez = 2.0 * lz * a[8]
    for e in range(4):
        rbx, rby, rbz = corner_offset(p, e)
        obx, oby, obz = body_offset(a, rbx, rby, rbz)
        zb = y[S_POS + 2] + obz - rim
        zt = zb + ez
        if zt <= 0.0 or zb >= 0.0:
            continue
        fade = 1.0
        if zt < chamfer and zt <= -zb:
            fade = zt / chamfer
        elif -zb < chamfer:
            fade = -zb / chamfer
        for j in range(2):
            if j == 0:
                pen, sgn, nu, nz, sp = edge_rim(y[S_POS] + obx - sx, zb, ex, ez, wall_x)
                nx_ = nu
                ny_ = 0.0
            else:
                pen, sgn, nu, nz, sp = edge_rim(y[S_POS + 1] + oby - sy, zb, ey, ez, wall_y)
                nx_ = 0.0
                ny_ = nu
            if pen < -REFINE_ZONE:
                continue
            _, _, _, ux, uy, uz = body_point(a, y[S_POS], y[S_POS + 1], y[S_POS + 2],
                                             y[S_VEL], y[S_VEL + 1], y[S_VEL + 2], om1, om2,
                                             om3, rbx, rby, rbz + sp * 2.0 * lz)
            rvx = ux - svx
            rvy = uy - svy
            rvz = uz - svz
            vn = rvx * nx_ + rvy * ny_ + rvz * nz
            tvx = rvx - vn * nx_
            tvy = rvy - vn * ny_
            tvz = rvz - vn * nz
            vt = math.sqrt(tvx * tvx + tvy * tvy + tvz * tvz)
            r = _contact_rate(pen, -vn, fade * kw, nw,
                              impact_damping(zetaw, y[S_EDGE_VIMP + 2 * e + j], vmin),
                              stribeck_ratio(vt, muw0, muw1, vs, eps), m_c, h)
            if r > rate:
                rate = r
    if rate * h <= 1.0:
        return 1
    m = int(math.ceil(rate * h))
    return m if m < REFINE_MAX else REFINE_MAX


@njit(cache=True, _nrt=False)
def advance(t, y, p, w_cmd, h, nsub, work, aux):
    """``nsub`` steps of size ``h`` from ``t`` with the motor speed command ``w_cmd`` (rad/s)
    held; refreshes ``aux`` at the end. Returns a status code (:func:`advance_ramp` with
    ``w_rate = 0``, which is bit for bit the held command)."""
    return advance_ramp(t, y, p, w_cmd, 0.0, h, nsub, work, aux)


@njit(cache=True, _nrt=False)
def advance_ramp(t, y, p, w_cmd, w_rate, h, nsub, work, aux):
    """``nsub`` steps of size ``h`` from ``t``; refreshes ``aux`` at the end. Returns a status
    code.

    The motor speed command at time ``tau`` is ``w_cmd + w_rate (tau - t)`` (rad/s; rad/s^2),
    evaluated at every RK4 stage: a reference interpolated linearly across the call.

    Each step is one RK4 step, or several equal ones during a fast impact (:func:`refinement`).
    Status: :data:`STATUS_CARDAN` as soon as a step ends with ``|th2|`` beyond
    :data:`~crane_env.kernel.geometry.PITCH_LIMIT` (the call stops there: the state is that
    step's, ``aux`` is not refreshed), :data:`STATUS_NONFINITE` when the state or outputs are
    not finite at the end,
    :data:`STATUS_LEDGER` when the energy ledger's residual over the call exceeds
    :data:`LEDGER_REL_TOL` of the call's gross energy flow plus :data:`LEDGER_ABS_TOL` (an
    integration that went wrong while staying finite), else :data:`STATUS_OK`.
    ``aux[A_PEAK_CORNER_FN]``, ``aux[A_PEAK_FALL_T]``, ``aux[A_PEAK_MOTOR_POWER]`` and
    ``aux[A_PEAK_ACC_Z]`` receive the largest corner wall force, fall tension, motor shaft
    power and |vertical acceleration of the container's centre of mass| seen at any step of
    the call (each step's last stage is evaluated at ``t + h``; the final state is included),
    so impacts and torque pulses shorter than the call are not missed.
    """
    peak_fn = 0.0
    peak_t = 0.0
    peak_p = -math.inf
    peak_a = 0.0
    rhs(t, y, p, w_cmd, work[0], aux)  # k1 of the first step, and the ledger at the start
    latch_memory(y, aux)
    m0, e0, s0, d0 = _ledger_terms(y, aux)
    if switch_brake(y, p, w_cmd):
        rhs(t, y, p, w_cmd, work[0], aux)
    radius = corner_radius(p)
    for s in range(nsub):
        ts = t + s * h
        ws = w_cmd + w_rate * (s * h)
        if s > 0:
            rhs(ts, y, p, ws, work[0], aux)
            latch_memory(y, aux)
            if switch_brake(y, p, ws):
                rhs(ts, y, p, ws, work[0], aux)
        m = refinement(ts, y, p, h, radius, _touching(aux))
        if m == 1:
            _rk4_after_k1(ts, y, p, ws, w_rate, h, work, aux)
            peak_fn, peak_t, peak_p, peak_a = _peaks(aux, work[3], peak_fn, peak_t, peak_p,
                                                     peak_a)
        else:
            hm = h / m
            _rk4_after_k1(ts, y, p, ws, w_rate, hm, work, aux)  # k1 does not depend on h
            peak_fn, peak_t, peak_p, peak_a = _peaks(aux, work[3], peak_fn, peak_t, peak_p,
                                                     peak_a)
            for j in range(1, m):
                _rk4_step_ramp(ts + j * hm, y, p, ws + w_rate * (j * hm), w_rate, hm, work,
                               aux)
                peak_fn, peak_t, peak_p, peak_a = _peaks(aux, work[3], peak_fn, peak_t,
                                                         peak_p, peak_a)
        if abs(y[S_ANG + 1]) > PITCH_LIMIT:
            return STATUS_CARDAN
    for i in range(N_STATE):
        if not math.isfinite(y[i]):
            return STATUS_NONFINITE
    rhs(t + nsub * h, y, p, w_cmd + w_rate * (nsub * h), work[0], aux)
    peak_fn, peak_t, peak_p, peak_a = _peaks(aux, work[0], peak_fn, peak_t, peak_p, peak_a)
    aux[A_PEAK_CORNER_FN] = peak_fn
    aux[A_PEAK_FALL_T] = peak_t
    aux[A_PEAK_MOTOR_POWER] = peak_p
    aux[A_PEAK_ACC_Z] = peak_a
    for i in range(aux.shape[0]):
        if not math.isfinite(aux[i]):
            return STATUS_NONFINITE
    m1, e1, s1, d1 = _ledger_terms(y, aux)
    dm = m1 - m0
    de = e1 - e0
    ds = s1 - s0
    dd = d1 - d0
    flow = abs(dm) + abs(de) + abs(ds) + abs(dd)
    if abs(dm + de - ds - dd) > LEDGER_REL_TOL * flow + LEDGER_ABS_TOL:
        return STATUS_LEDGER
    return STATUS_OK


@njit(cache=True, _nrt=False)
def evaluate(t, y, p, w_cmd, dy, aux):
    """Derivatives and outputs at one state (no integration)."""
    rhs(t, y, p, w_cmd, dy, aux)


@njit(cache=True, _nrt=False)
def batch_advance(t, ys, ps, w_cmd, h, nsub, work, aux, status):
    """Advance ``n`` independent systems (rows of ``ys``) serially; fastest below ~64."""
    for e in range(ys.shape[0]):
        status[e] = advance(t[e], ys[e], ps[e], w_cmd[e], h, nsub, work[e], aux[e])


@njit(cache=True, parallel=True)
def batch_advance_parallel(t, ys, ps, w_cmd, h, nsub, work, aux, status):
    """As :func:`batch_advance`, one thread per block of systems."""
    for e in prange(ys.shape[0]):
        status[e] = advance(t[e], ys[e], ps[e], w_cmd[e], h, nsub, work[e], aux[e])


@njit(cache=True)
def record(t0, y, p, w_cmds, h, nsub, work, aux, ys_out, aux_out, dys_out):
    """Integrate a whole lift with a piecewise-constant command; store every control period.

    ``w_cmds[i]`` (rad/s) is held over control period ``i`` (``nsub`` steps of ``h``). Row 0 of
    the outputs is the initial state. Returns ``(rows written, status)``; it stops at the
    first period whose :func:`advance` status is not :data:`STATUS_OK` (that period's row is
    not written).
    """
    n = w_cmds.shape[0]
    rhs(t0, y, p, w_cmds[0] if n > 0 else 0.0, dys_out[0], aux_out[0])
    ys_out[0, :] = y
    for i in range(n):
        st = advance(t0 + i * nsub * h, y, p, w_cmds[i], h, nsub, work, aux)
        if st != STATUS_OK:
            return i + 1, st
        ys_out[i + 1, :] = y
        aux_out[i + 1, :] = aux
        dys_out[i + 1, :] = work[0]
    return n + 1, STATUS_OK


def new_work(n: int | None = None) -> np.ndarray:
    """Work buffer for one system (5, N_STATE) or ``n`` systems (n, 5, N_STATE)."""
    shape = (5, N_STATE) if n is None else (n, 5, N_STATE)
    return np.zeros(shape)


__all__ = ["BRAKE_PROVING_TOLERANCE", "LEDGER_ABS_TOL", "LEDGER_REL_TOL", "N_DYN", "REFINE_MAX", "REFINE_RATE", "REFINE_TRAVEL", "REFINE_ZONE", "SHEAVE_TRANSIENT_ENERGY", "SHEAVE_TRANSITION_STEP",
           "STATUS_CARDAN", "STATUS_LEDGER", "STATUS_NONFINITE",
           "STATUS_OK", "advance", "advance_ramp", "refinement", "batch_advance",
           "batch_advance_parallel", "evaluate", "latch_memory", "switch_brake", "new_work", "record", "rk4_step",
           "sheave_damping"]
