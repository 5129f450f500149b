r"""The walls' contact law honours the configured restitution at every impact speed (issue 13).

A box hanging at rest from its ropes is thrown flat against the +X wall: its four corners of
the +X face strike together, each carrying a quarter of the mass. The coefficient of
restitution is the ratio of the face's normal speed after separation to the one before. The
law (docs/model.md, "Contact laws") is Hunt-Crossley, ``F = k d^n (1 + chi d_dot)``, with
``chi = zeta(e) / v_impact`` and each contact's impact speed latched at its onset; ``zeta``
solves the exact relation ``zeta (1 + e) = ln((1 + zeta) / (1 - zeta e))``, so the rebound
is ``e`` whatever the mass, the stiffness, the exponent and the speed. The former law
(``chi = 3 (1 - e^2) / (4 x 0.05 m/s)``, fixed) gave 0.93, 0.88, 0.73, 0.56 and 0.28 at 1,
1.9, 5, 10 and 30 cm/s for e = 0.5 (measured with this test).
"""

import math

import numpy as np
import pytest

import crane_env
from crane_env import Scenario
from crane_env import kernel as K
from crane_env.errors import ConfigError
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.params import GRAVITY


def _frictionless(cfg, **hold):
    return cfg.replace(hold={"wall_friction_static": 0.0, "wall_friction_kinetic": 0.0, **hold})


def _corner_vx(p, y, k):
    """X velocity (m/s) of corner ``k`` (geometry's kinematics, numpy mirror)."""
    a = G.rotation_matrices(y[None, L.S_ANG:L.S_ANG + 3])[0]
    th, td = y[L.S_ANG:L.S_ANG + 3], y[L.S_ANGD:L.S_ANGD + 3]
    w = np.array(G.angular_velocity(math.cos(th[1]), math.sin(th[1]), math.cos(th[2]),
                                    math.sin(th[2]), *td))
    return float((y[L.S_VEL:L.S_VEL + 3] + a @ np.cross(w, np.array(G.corner_offset(p, k))))[0])


def throw_at_wall(cfg, v0, mass=20000.0, yaw=0.0, dt=1e-4, t_max=1.0):
    """Throw the hanging box at ``v0`` (m/s) onto the +X wall from 0.2 mm away; return the
    restitution measured at the leading corner (the flat face's four corners when
    ``yaw = 0``, one vertical edge's two when ``yaw > 0``) and the latched impact speeds."""
    gap = 0.005
    ext = 3.029 * (math.cos(yaw) - 1.0) + 1.219 * math.sin(abs(yaw))  # corner beyond lx (m)
    # the cell sits so that the wall is 0.2 mm ahead of the box hanging at rest (the ship's
    # "oscillation" is a constant offset), so the pendulum does not push it back
    sc = Scenario(cargo_mass=mass, gap_x=gap, com_offset=(0.0, 0.0, 0.0),
                  ship_amplitude=(gap - 2e-4 - ext, 0.0, 0.0), ship_frequency=(1e-9, 0.0, 0.0),
                  ship_phase=(-math.pi / 2, 0.0, 0.0))
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    lift = 2.0  # m, hanging clear of the floor, ropes statically stretched
    fall = p[L.P_L0] - lift
    p[L.P_L0:L.P_L0 + 4] -= lift + p[L.P_MASS] * GRAVITY / 4.0 / (p[L.P_EA] / fall)
    y[L.S_POS + 2] += lift
    y[L.S_POS] = 0.0  # under the trolley: the pendulum's rest position
    y[L.S_ANG:L.S_ANG + 3] = (0.0, 0.0, yaw)
    y[L.S_VEL] = v0
    a = G.rotation_matrices(y[None, L.S_ANG:L.S_ANG + 3])[0]
    k0 = int(np.argmax([(a @ np.array(G.corner_offset(p, k)))[0] for k in range(8)]))
    work, aux = K.new_work(), np.zeros(L.N_AUX)
    t, touched = 0.0, False
    while t < t_max:
        assert K.advance(t, y, p, 0.0, dt, 1, work, aux) == K.STATUS_OK
        t += dt
        if aux[L.A_CORNER_FN:L.A_CORNER_FN + 8].sum() > 0.0:
            touched = True
            latched = y[L.S_WALL_VIMP:L.S_WALL_VIMP + 16:2].copy()
        elif touched:
            return -_corner_vx(p, y, k0) / v0, latched
    raise AssertionError("no separation")


@pytest.fixture(scope="module")
def frictionless(fast):
    return _frictionless(fast)


@pytest.mark.parametrize("v0", [0.01, 0.019, 0.05, 0.10, 0.20, 0.30])
def test_flat_face_rebounds_at_the_configured_restitution(frictionless, v0):
    e, latched = throw_at_wall(frictionless, v0)
    assert e == pytest.approx(0.5, abs=0.01)  # the issue asks +-0.1 over 1-30 cm/s
    # the four corners of the +X face (1, 2, 5, 6) latched the throw's speed at the onset
    np.testing.assert_allclose(latched[[1, 2, 5, 6]], v0, rtol=0.02)


@pytest.mark.parametrize("e_cfg", [0.3, 0.8])
@pytest.mark.parametrize("mass", [4000.0, 28000.0])
def test_restitution_follows_the_config_for_any_mass(frictionless, e_cfg, mass):
    cfg = frictionless.replace(hold={"wall_restitution": e_cfg})
    for v0 in (0.02, 0.2):
        assert throw_at_wall(cfg, v0, mass=mass)[0] == pytest.approx(e_cfg, abs=0.02)


@pytest.mark.parametrize("v0", [0.01, 0.03])
def test_one_edge_striking_rebounds_at_the_configured_restitution(frictionless, v0):
    """A slightly yawed box strikes with one vertical edge (2 corners): the edge's normal
    speed after separation is e times the one before (the effective mass drops out)."""
    e, _ = throw_at_wall(frictionless, v0, yaw=1e-3)
    assert e == pytest.approx(0.5, abs=0.02)


def test_with_friction_and_default_step_the_restitution_stays_within_the_issues_band(fast):
    for v0 in (0.01, 0.05, 0.3):
        assert throw_at_wall(fast, v0, dt=1e-3)[0] == pytest.approx(0.5, abs=0.1)


def test_slower_than_the_minimum_speed_the_damping_saturates(frictionless):
    """Below ``hold.restitution_min_speed`` the damping is that of the minimum speed:
    zeta v / v_min is smaller, so the rebound is livelier, as the exact relation says."""
    v_min = 0.02
    cfg = frictionless.replace(hold={"restitution_min_speed": v_min})
    v0 = 0.005
    zeta = G.restitution_zeta(0.5)
    expected = G.hunt_crossley_restitution(zeta * v0 / v_min)
    assert expected > 0.7
    assert throw_at_wall(cfg, v0)[0] == pytest.approx(expected, abs=0.01)


def test_exact_restitution_relation_against_its_small_damping_limit():
    """``zeta(e)`` is the exact inverse; near e = 1 it tends to Lankarani-Nikravesh's
    ``3 (1 - e^2) / 4`` (their first-order expansion), and the forward map inverts it."""
    for e in (0.05, 0.3, 0.5, 0.8, 0.95, 0.999):
        z = G.restitution_zeta(e)
        assert G.hunt_crossley_restitution(z) == pytest.approx(e, abs=1e-9)
        assert z * (1 + e) == pytest.approx(math.log((1 + z) / (1 - z * e)), rel=1e-5)
    assert G.restitution_zeta(0.999) == pytest.approx(3 * (1 - 0.999**2) / 4, rel=2e-3)
    assert G.restitution_zeta(0.5) == pytest.approx(1.43275, abs=1e-5)
    assert G.restitution_zeta(1.0) == 0.0


def test_removed_restitution_speed_key_is_refused_with_its_replacement(paper):
    data = crane_env.params.to_dict(paper)
    data["hold"]["restitution_speed"] = 0.05
    with pytest.raises(ConfigError, match="hold.restitution_speed.*removed.*restitution_min_speed"):
        crane_env.params.config_from_dict(data)
    data = crane_env.params.to_dict(paper)
    data["drum"]["bearing_restitution"] = 0.5
    with pytest.raises(ConfigError, match="drum.bearing_restitution.*removed.*bearing_damping"):
        crane_env.params.config_from_dict(data)
