"""Conversion of a validated config + scenario into the kernel's flat arrays, once per lift.

This is the only place that knows both the parameter dataclasses and the kernel layout.
"""

from __future__ import annotations

import functools

import numpy as np

from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.params import GRAVITY, CraneConfig
from crane_env.scenario import Scenario

# Default step of every fidelity (s). Stability limits measured from the linearised model
# (crane_env.numerics, docs/model.md "Numerics"): 3.3e-3 s with the drum bearing, 7.1e-3 s without;
# with sheave inertia the stiff inter-sheave damping (overdamped modes at -1e4 and -2.97e4 1/s,
# which cap classical RK4 at 9.4e-5 s) is integrated exponentially, which leaves the limit at
# the bearing's 3.3e-3 s. Within those, one step serves all fidelities: lift power, friction
# energy and the peak contact force of a short impact (~25 ms for a 4 t box) agree within 1 %
# with a 10x finer step (tests/test_convergence.py; docs/design.md, "Numerics").
DEFAULT_DT = 1.0e-3

# Tracking gain of the drive's ramp inside its rate limit (1/s): the reference follows the
# command with a 20 ms time constant once within 3 % of it.
RAMP_GAIN = 50.0


@functools.lru_cache(maxsize=64)
def restitution_zeta(restitution: float) -> float:
    """``zeta = chi v_impact`` (-) of the walls' contact law that gives ``restitution``
    (:func:`crane_env.kernel.geometry.restitution_zeta`; independent of the Hertz exponent)."""
    return float(G.restitution_zeta(float(restitution)))


def default_dt(cfg: CraneConfig) -> float:
    """The RK4 step (s) of the config: its own ``numerics.dt``, or :data:`DEFAULT_DT`."""
    if cfg.numerics.dt > 0.0:
        return cfg.numerics.dt
    return DEFAULT_DT


def suspended_mass(cfg: CraneConfig, sc: Scenario) -> float:
    """Cargo + spreader (kg)."""
    return sc.cargo_mass + cfg.container.spreader_mass


def attachment_height(cfg: CraneConfig) -> float:
    """Height of the fall attachments above the container's geometric centre (m)."""
    return cfg.container.height / 2.0 + cfg.container.spreader_height


def trolley_height(cfg: CraneConfig) -> float:
    """Height of the upper ends of the falls above the cell floor (m)."""
    return cfg.container.height + cfg.container.spreader_height + cfg.rope.initial_fall_length


def pack_params(cfg: CraneConfig, sc: Scenario, t0: float = 0.0) -> np.ndarray:
    """The flat parameter vector (layout.P_*) for one lift that starts at time ``t0`` (s).

    The falls' unstretched lengths (``P_L0``) are set so that the ropes are just taut (or slack
    by ``sc.initial_slack``) at the rest state that :func:`initial_state` returns for ``t0``.
    """
    p = np.zeros(L.N_PARAM)
    m, gb, d, r, s, c, h = (cfg.motor, cfg.gearbox, cfg.drum, cfg.rope, cfg.sheaves,
                            cfg.container, cfg.hold)
    p[L.P_G] = GRAVITY
    p[L.P_W0] = m.synchronous_speed
    p[L.P_DV] = m.lag_rate
    p[L.P_BETA] = m.slip_gain
    p[L.P_I1] = m.rotor_inertia
    p[L.P_MMAX] = m.torque_limit
    p[L.P_RAMP] = m.synchronous_speed / m.ramp_time
    p[L.P_RAMP_GAIN] = RAMP_GAIN
    p[L.P_U] = gb.ratio
    p[L.P_I2] = gb.output_inertia
    p[L.P_K12] = gb.motor_shaft_stiffness
    p[L.P_C12] = gb.motor_shaft_damping
    p[L.P_K910] = gb.drum_shaft_stiffness
    p[L.P_C910] = gb.drum_shaft_damping
    p[L.P_C2] = gb.viscous_loss
    p[L.P_R10] = d.radius
    p[L.P_M10] = d.mass
    p[L.P_I10] = d.inertia
    p[L.P_C10] = d.viscous_loss
    p[L.P_RSHAFT] = d.shaft_radius
    p[L.P_CLEAR] = d.clearance
    p[L.P_KB] = d.bearing_stiffness
    p[L.P_NB] = d.bearing_exponent
    p[L.P_CHIB] = d.bearing_damping
    p[L.P_MUB0] = d.friction_static
    p[L.P_MUB1] = d.friction_kinetic
    p[L.P_RIGID_DRUM] = 1.0 if cfg.model.drum_support == "rigid" else 0.0
    ea = r.youngs_modulus * r.metallic_area
    p[L.P_EA] = ea
    p[L.P_TAU_ROPE] = r.damping * r.initial_fall_length / ea
    p[L.P_RS] = s.radius
    p[L.P_IS] = s.inertia
    p[L.P_CS] = s.viscous_loss
    p[L.P_LSEG] = s.segment_length
    p[L.P_MASSLESS] = 1.0 if cfg.model.sheaves == "massless" else 0.0
    p[L.P_ZTOP] = trolley_height(cfg)
    mass = suspended_mass(cfg, sc)
    p[L.P_MASS] = mass
    # uniform box about the centre of mass (estimate; the parallel-axis shift of a 9 cm offset
    # changes it by < 0.1 %)
    lx, ly, lz = c.length, c.width, c.height
    p[L.P_IXX] = mass * (ly**2 + lz**2) / 12.0
    p[L.P_IYY] = mass * (lx**2 + lz**2) / 12.0
    p[L.P_IZZ] = mass * (lx**2 + ly**2) / 12.0
    p[L.P_LX], p[L.P_LY], p[L.P_LZ] = lx / 2.0, ly / 2.0, lz / 2.0
    p[L.P_COM:L.P_COM + 3] = sc.com_offset
    p[L.P_AX_L] = -c.attach_x_left
    p[L.P_AX_R] = c.attach_x_right
    p[L.P_AY] = c.attach_y
    p[L.P_AZ] = attachment_height(cfg)
    p[L.P_DEPTH] = h.depth
    p[L.P_GAPX] = sc.gap_x
    p[L.P_GAPY] = sc.gap_y
    p[L.P_KW] = h.wall_stiffness
    p[L.P_NW] = h.wall_exponent
    p[L.P_ZETAW] = restitution_zeta(h.wall_restitution)
    p[L.P_VIMP_MIN] = h.restitution_min_speed
    p[L.P_MUW0] = h.wall_friction_static
    p[L.P_MUW1] = h.wall_friction_kinetic
    p[L.P_VS] = h.stribeck_speed
    p[L.P_EPS] = h.friction_regularisation
    p[L.P_KF] = h.floor_stiffness
    p[L.P_CHIF] = h.floor_damping
    p[L.P_MUF] = h.floor_friction
    p[L.P_EPSF] = h.floor_regularisation
    p[L.P_SHIP_A:L.P_SHIP_A + 3] = sc.ship_amplitude
    p[L.P_SHIP_W:L.P_SHIP_W + 3] = sc.ship_omega
    p[L.P_SHIP_PH:L.P_SHIP_PH + 3] = sc.ship_phase
    p[L.P_CHAMFER] = h.entry_chamfer
    p[L.P_EQUALISED] = 1.0 if cfg.model.reeving == "equalised" else 0.0
    if cfg.model.fall_layout == "mass_centre":  # the falls' pattern centred on the CoM
        p[L.P_FALL_DX] = sc.com_offset[0]
        p[L.P_FALL_DY] = sc.com_offset[1]
    b = cfg.brake
    p[L.P_BRAKE_ON] = 1.0 if b.enabled else 0.0
    p[L.P_BRAKE_CAP] = b.torque_capacity
    p[L.P_BRAKE_K] = b.stiffness
    p[L.P_BRAKE_WSET] = b.set_speed
    p[L.P_BRAKE_DEAD] = b.reference_deadband
    # the falls' unstretched lengths equal their geometric length at rest (+ slack); the rest
    # state does not depend on them
    y_geom = fall_lengths(p, _rest_state(sc, p, t0))
    for i in range(4):
        p[L.P_L0 + i] = y_geom[i] + sc.initial_slack
    return p


def ship_state(p: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Hold offset (m) and velocity (m/s) at time ``t`` (eq. 66)."""
    a = p[L.P_SHIP_A:L.P_SHIP_A + 3]
    w = p[L.P_SHIP_W:L.P_SHIP_W + 3]
    ph = p[L.P_SHIP_PH:L.P_SHIP_PH + 3]
    return a * np.sin(w * t + ph), a * w * np.cos(w * t + ph)


def initial_state(cfg: CraneConfig, sc: Scenario, p: np.ndarray, t0: float = 0.0) -> np.ndarray:
    """The container at rest on the floor of the cell, moving with the ship; ropes just taut
    (or slack by ``initial_slack``); motor at standstill; drum resting in its bearing.

    ``p`` is the vector of ``pack_params(cfg, sc, t0)``, which already holds the fall lengths
    that make the ropes just taut at this state; ``p`` is not modified.
    """
    return _rest_state(sc, p, t0)


def _rest_state(sc: Scenario, p: np.ndarray, t0: float) -> np.ndarray:
    """The state of :func:`initial_state` (reads ``p``, never writes it; ignores ``P_L0``)."""
    y = np.zeros(L.N_STATE)
    g = GRAVITY
    mass = p[L.P_MASS]
    lx, ly, lz = p[L.P_LX], p[L.P_LY], p[L.P_LZ]
    cx, cy, cz = sc.com_offset
    # static corner loads on four equal supports (lever rule) -> Hertz penetration per corner
    n = p[L.P_NW]
    loads = []
    for sx_, sy_ in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        f = mass * g / 4.0 * (1.0 + sx_ * cx / lx + sy_ * cy / ly)
        loads.append(max(f, 0.0))
    pen = [(f / p[L.P_KF]) ** (1.0 / n) for f in loads]
    pen_mean = sum(pen) / 4.0
    pen_px = (pen[1] + pen[2]) / 2.0
    pen_mx = (pen[0] + pen[3]) / 2.0
    pen_py = (pen[2] + pen[3]) / 2.0
    pen_my = (pen[0] + pen[1]) / 2.0
    th2 = (pen_px - pen_mx) / (2.0 * lx)
    th1 = -(pen_py - pen_my) / (2.0 * ly)
    s0, v0 = ship_state(p, t0)
    y[L.S_POS] = s0[0] + sc.initial_offset[0] + cx
    y[L.S_POS + 1] = s0[1] + sc.initial_offset[1] + cy
    y[L.S_POS + 2] = s0[2] + lz + cz - pen_mean
    y[L.S_ANG] = th1
    y[L.S_ANG + 1] = th2
    y[L.S_VEL:L.S_VEL + 3] = v0
    if p[L.P_RIGID_DRUM] < 0.5:
        delta = (p[L.P_M10] * g / p[L.P_KB]) ** (1.0 / p[L.P_NB])
        y[L.S_DZ] = -(p[L.P_CLEAR] + delta)
    y[L.S_BRAKE_SET] = p[L.P_BRAKE_ON]  # a crane at rest has its brake set
    return y


def fall_lengths(p: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Geometric lengths (m) of the four falls at state ``y`` (python mirror of the kernel).

    The rotation and the fall ends are the kernel's (:mod:`crane_env.kernel.geometry`); the
    product ``A r`` is numpy's, which rounds differently from the kernel's sums by an ulp: the
    unstretched lengths of every lift were computed this way, so it stays.
    """
    a = G.rotation_matrices(y[None, L.S_ANG:L.S_ANG + 3])[0]
    ends = G.fall_attachments(p)
    pos = y[L.S_POS:L.S_POS + 3]
    drum = np.array([y[L.S_DX], 0.0, y[L.S_DZ]]) if p[L.P_RIGID_DRUM] < 0.5 else np.zeros(3)
    out = np.zeros(4)
    for f in range(4):
        q = pos + a @ ends[f, 0]
        top = ends[f, 1] + (drum if f % 2 == 0 else 0.0)
        out[f] = float(np.linalg.norm(top - q))
    return out
