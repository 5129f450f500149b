r"""The box's vertical edges against the cell guides' top edge, the rim (issue 13, item 3).

Once its top corners have passed the rim, a tilted box's vertical edges used to pass through
the walls' top edge: nothing was checked above the rim. With ``reeving: equalised`` at 28 t
the box pitched to 80 mrad and its edges went 104 mm through; at a centre-of-mass offset of
0.4 m the lift ended at 11.85 s with an energy-ledger failure. The edge's contact with the rim
is the corners' law (Hertz stiffness, the walls' damping and friction) along the two lines'
common normal (docs/model.md, "Hold").

Bound on the penetration. Jammed between the rim and the opposite wall while it is hoisted,
the box's weight and the ropes' pull are carried by the friction of the two contacts, so
``mu1 (N_rim + N_wall) <= W + P`` with ``N_rim ~ N_wall``; the hoist pulls at most
``P = 4 u_R M_max / (2 r10)`` (four falls, the drum at the drive's torque limit). The rim's
normal force is therefore at most ``(W + P) / (2 mu1)`` and the edge's penetration at most
``((W + P) / (2 mu1 K))^(1 / n)``: 15 mm at 28 t, against the 104 mm of the edges without
the law.
"""

import math

import pytest

from crane_env import Scenario, closure_error, simulate
from crane_env import kernel as K
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.params import GRAVITY


def penetration_bound(cfg, cargo):
    weight = (cargo + cfg.container.spreader_mass) * GRAVITY
    pull = 4.0 * cfg.gearbox.ratio * cfg.motor.torque_limit / (2.0 * cfg.drum.radius)
    n_max = (weight + pull) / (2.0 * cfg.hold.wall_friction_kinetic)
    return (n_max / cfg.hold.wall_stiffness) ** (1.0 / cfg.hold.wall_exponent)


@pytest.fixture(scope="module")
def equalised(paper):
    return paper.replace(model={"sheaves": "massless", "reeving": "equalised"})


@pytest.mark.parametrize("com", [0.09, 0.4])
def test_equalised_lift_with_a_centre_of_mass_offset_completes_on_the_rim(equalised, com):
    cfg = equalised
    tr = simulate(cfg, Scenario(cargo_mass=28000.0, com_offset=(com, 0.0, 0.0)), 1.0,
                  t_end=16.0)
    assert tr.status == K.STATUS_OK and tr.t[-1] == pytest.approx(16.0)
    assert tr.top_height()[-1] > 0.0 and tr.position[-1, 2] - 1.3 > cfg.hold.depth  # out
    assert closure_error(tr) < 1e-6
    pen = tr.aux[:, L.A_EDGE_PEN:L.A_EDGE_PEN + 8]
    assert pen.max() > 0.0  # the edges do bear on the rim
    bound = penetration_bound(cfg, 28000.0)
    assert bound == pytest.approx(0.0155, abs=5e-4)
    assert pen.max() < bound


def test_equalised_lift_at_a_large_offset_converges_in_its_step(equalised):
    """The 0.4 m lift that failed at 1 ms and at 0.25 ms: both steps finish, and agree."""
    sc = Scenario(cargo_mass=28000.0, com_offset=(0.4, 0.0, 0.0))
    a = simulate(equalised, sc, 1.0, t_end=13.0)
    b = simulate(equalised, sc, 1.0, t_end=13.0, dt=2.5e-4)
    assert a.status == b.status == K.STATUS_OK
    assert closure_error(b) < 1e-6
    ea, eb = a.energy["wall_friction"][-1], b.energy["wall_friction"][-1]
    assert ea == pytest.approx(eb, rel=0.01)


def test_edge_rim_geometry_against_hand_values():
    wall = 1.0
    # a vertical edge 3 mm beyond the +X rim: penetration 3 mm, pushed along -X
    pen, sgn, nu, nz, s = G.edge_rim(1.003, -0.5, 0.0, 2.0, wall)
    assert (pen, sgn, nu, nz) == pytest.approx((0.003, -1.0, -1.0, 0.0))
    assert s == pytest.approx(0.25)  # the rim's height, a quarter up the edge
    # leaning out by 0.1 rad: the common normal is perpendicular to the edge (into the cell,
    # and up), the distance is the horizontal overshoot at the rim's height times cos 0.1
    th = 0.1
    bx, bz, length = 0.95, -1.0, 2.0
    dx, dz = length * math.sin(th), length * math.cos(th)
    x_rim = bx + dx / dz  # the edge at the rim's height
    pen, sgn, nu, nz, s = G.edge_rim(bx, bz, dx, dz, wall)
    assert pen == pytest.approx((x_rim - wall) * math.cos(th), rel=1e-12)
    assert nu * dx + nz * dz == pytest.approx(0.0, abs=1e-15)
    assert (nu, nz) == pytest.approx((-math.cos(th), math.sin(th)))
    # the closest point lies on the edge, at the rim's point's projection
    qx, qz = bx + s * dx, bz + s * dz
    assert (qx - wall) * dx + qz * dz == pytest.approx(0.0, abs=1e-12)
    assert math.hypot(qx - wall, qz) == pytest.approx(abs(pen), rel=1e-12)
    # the -X rim mirrors it
    pen2, sgn2, nu2, _, _ = G.edge_rim(-1.003, -0.5, 0.0, 2.0, wall)
    assert (pen2, sgn2, nu2) == pytest.approx((0.003, 1.0, 1.0))
