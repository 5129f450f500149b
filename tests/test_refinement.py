"""Contact-aware step refinement (crane_env.kernel.integrator.refinement).

A box lowered at full speed onto the floor hits it at ~0.7 m/s: a Hertz impact of a few
milliseconds whose damping and friction rates are far above the default step's. The step is
subdivided there, and only there.
"""

import numpy as np

from crane_env import Scenario, closure_error, simulate
from crane_env.kernel import layout as L
from crane_env.kernel.integrator import REFINE_MAX, refinement

DROP = Scenario(cargo_mass=500.0, gap_x=0.0625, gap_y=0.0625)
LEVELS = (0.5, 0.0, -1.0)  # lift 1 s, hold, lower at full speed onto the floor


def _drop(cfg, dt=None):
    return simulate(cfg, DROP, lambda t: LEVELS[min(int(t), 2)], t_end=3.0, dt=dt)


def test_impact_on_the_floor_closes_the_ledger_at_the_default_step(fast):
    tr = _drop(fast)
    impact = -tr.states[:, L.S_VEL + 2].min()
    assert impact > 0.5  # it is an impact (m/s)
    assert closure_error(tr) < 1e-6


def test_refined_step_agrees_with_a_fine_step_through_the_impact(fast):
    tr = _drop(fast)
    ref = _drop(fast, dt=2e-5)
    # the energy the impact dissipates in the floor contact, within 1 %
    e, e_ref = tr.energy["floor_contact"][-1], ref.energy["floor_contact"][-1]
    assert e_ref > 50.0
    assert abs(e - e_ref) < 0.01 * e_ref
    assert np.abs(tr.position[-1] - ref.position[-1]).max() < 1e-4


def test_refinement_is_one_where_nothing_is_stiff(fast):
    """At rest on the floor, in a full-speed lift with wall contact, in free flight. Where a
    vertical edge takes over from its top corner on the rim (issue 13), the contact begins
    without an impact, so it is damped as at hold.restitution_min_speed (zeta / v_min =
    143 s/m); its damping rate chi F / m_c under ~26 kN then asks for 2 sub-steps (40 steps
    of this lift, 11.10-11.13 s)."""
    sc = Scenario(cargo_mass=28000.0, gap_x=0.01, gap_y=0.01, ship_amplitude=(0.0, 0.01, 0.0),
                  ship_frequency=(0.3, 0.3, 0.3))
    tr = simulate(fast, sc, 1.0, t_end=16.0)
    assert tr.aux[:, L.A_N_WALL_CONTACTS].max() > 0  # the lift touches the walls
    m = np.array([refinement(t, y, tr.params, tr.dt)
                  for t, y in zip(tr.t, tr.states, strict=True)])
    on_rim = tr.aux[:, L.A_EDGE_PEN:L.A_EDGE_PEN + 8].max(axis=1) > 0.0
    assert m[~on_rim].max() == 1
    assert m.max() <= 2


def test_refinement_grows_with_the_impact_speed_and_is_bounded(fast):
    tr = _drop(fast)
    p = tr.params
    # a state just above the floor, descending at v: more sub-steps for faster impacts
    i = int(np.argmax(tr.floor_force.sum(axis=1) > 0)) - 1
    y = tr.states[i].copy()
    counts = []
    for v in (0.2, 1.0, 5.0, 100.0):
        y[L.S_VEL + 2] = -v
        y[L.S_POS + 2] = tr.states[i, L.S_POS + 2] - (tr.corner_positions()[i, :4, 2].min()
                                                       - tr.ship_position[i, 2]) + 1e-3
        counts.append(refinement(tr.t[i], y, p, tr.dt))
    assert counts == sorted(counts) and counts[0] >= 1 and counts[-1] == REFINE_MAX
    assert counts[1] > 1
