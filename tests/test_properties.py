"""Property-based tests over the documented scenario ranges and random hoist commands.

For any scenario in the ranges of the default distribution (cargo from 2 t, the lightest the
distribution draws, to 60 t; gaps beyond its 10-50 mm, to the model's validity limits) and any
piecewise-constant speed reference: no NaN anywhere,
rope tension >= 0, the energy ledger closes, and no corner passes through a wall by more than
the contact law's penetration at the force it carries.
"""

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from crane_env import Scenario, closure_error, simulate
from crane_env.kernel import layout as L

scenarios = st.builds(
    Scenario,
    cargo_mass=st.floats(2000.0, 60000.0),
    gap_x=st.floats(0.001, 0.1),
    gap_y=st.floats(0.001, 0.1),
    com_offset=st.tuples(st.floats(-0.15, 0.15), st.floats(-0.05, 0.05), st.floats(-0.3, 0.3)),
    ship_amplitude=st.tuples(st.floats(0.0, 0.03), st.floats(0.0, 0.03), st.floats(0.0, 0.01)),
    ship_frequency=st.tuples(st.floats(0.05, 1.0), st.floats(0.05, 1.0), st.floats(0.05, 1.0)),
    ship_phase=st.tuples(st.floats(-3.2, 3.2), st.floats(-3.2, 3.2), st.floats(-3.2, 3.2)),
    initial_slack=st.floats(0.0, 0.3),
)
commands = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=12)


def piecewise(levels, period=1.0):
    def ref(t):
        return levels[min(int(t / period), len(levels) - 1)]
    return ref


def wall_penetration(tr):
    """Largest penetration (m) of each sample's corners into the X and Y walls, for corners
    below the entry chamfer (where the wall has its full stiffness)."""
    p = tr.params
    c = tr.corner_positions()
    rel = c - tr.ship_position[:, None, :]
    px = np.abs(rel[..., 0]) - (p[L.P_LX] + p[L.P_GAPX])
    py = np.abs(rel[..., 1]) - (p[L.P_LY] + p[L.P_GAPY])
    below = rel[..., 2] < p[L.P_DEPTH] - p[L.P_CHAMFER]
    return np.where(below, np.maximum(px, py), -np.inf).max(axis=1)


# 300 examples take ~3 s; a one-off run of 5000 examples (2026-12-15) found no failure
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios, levels=commands)
@example(sc=Scenario(cargo_mass=2000.0, gap_x=0.047884709325629035, gap_y=0.0625,
                     com_offset=(0.0, 0.0, 0.0), ship_amplitude=(0.024165948355605402, 0.0, 0.0),
                     ship_frequency=(1.0, 1.0, 1.0), ship_phase=(0.0, 0.0, 0.0),
                     initial_slack=0.0), levels=[0.0, 0.5625, 0.0])
def test_random_lifts_stay_physical(fast, sc, levels):
    check_lift(fast, sc, levels)


# the full model: sheave inertia (its stiff damping integrated exponentially; slack-taut
# changes and strong transients redone as classical sub-steps) and the drum in its bearing;
# 150 examples take ~3 s, a one-off run of 1000 (2026-12-16) found no failure (worst closure
# of 600 random lifts: 1.9e-5)
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios, levels=commands)
def test_random_lifts_of_the_full_model_stay_physical(paper, sc, levels):
    check_lift(paper, sc, levels)


def check_lift(cfg, sc, levels):
    tr = simulate(cfg, sc, piecewise(levels), t_end=float(len(levels)))
    assert tr.status == 0
    assert np.isfinite(tr.states).all() and np.isfinite(tr.aux).all()
    assert tr.fall_tension.min() >= 0.0
    assert tr.peak_fall_tension.min() >= 0.0
    # 1e-6 holds for the reference lifts (test_physics) and a full-speed drop onto the floor
    # (test_refinement). The worst random cases found are light boxes shaken hard by the
    # hold: a 2 t box on a floor that heaves 7.8 mm at 1 Hz, 1.2e-5 at the default step; a
    # 2 t box in a hold swaying 24 mm at 1 Hz (the explicit example below), 6.0e-5, then
    # 1.8e-5 at half the step and 3.1e-7 at a quarter: RK4 truncation, not the ledger. 5e-5
    # catches any gross failure of the ledger or the integration; a lift above it must be
    # truncation, its error falling below 5e-5 and by at least 4x at a quarter of the step
    err = closure_error(tr)
    if err >= 5e-5:
        fine = simulate(cfg, sc, piecewise(levels), t_end=float(len(levels)), dt=tr.dt / 4)
        assert closure_error(fine) < min(5e-5, err / 4), (err, closure_error(fine))
    pen = wall_penetration(tr)
    # the contact law's static penetration at the largest corner force of the lift, with
    # margin for the damping term and sampling
    k = cfg.hold.wall_stiffness
    allowed = (max(tr.peak_corner_force.max(), 1.0) / k) ** (1 / cfg.hold.wall_exponent)
    assert pen.max() <= 2.0 * allowed + 1e-5
    assert pen.max() < 0.01  # never anywhere near passing through (m)
