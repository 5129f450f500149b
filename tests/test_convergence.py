"""Step convergence of the fixed-step RK4 at each fidelity's default step.

The contact dynamics of a box rattling in an oscillating cell is chaotic: two integrations
that differ by 1e-10 m separate to 1e-4 m after about 3 s (see docs/reproduction.md), whatever
the step. Trajectory-wise convergence is therefore checked over the first 2.5 s of the lift,
which contain lift-off and the first wall contacts (from 0.6 s); later figures are compared as
averages over the ship's phase (slow test).
"""

import numpy as np
import pytest

from crane_env import Scenario, simulate
from crane_env.packing import default_dt

MODELS = {
    "fast": {"sheaves": "massless", "drum_support": "rigid"},
    "bearing": {"sheaves": "massless", "drum_support": "bearing"},
    "full": {},
}


def figures(cfg, sc, dt, t_end=2.5, reference=False):
    tr = simulate(cfg, sc, 1.0, t_end=t_end, dt=dt, reference=reference)
    return np.array([tr.lifting_power(window=(1.0, t_end)), tr.energy["wall_friction"][-1],
                     tr.peak_corner_force.max()])


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("mass", [4000, 28000])
def test_default_step_within_one_percent_of_ten_times_finer(paper, model, mass):
    cfg = paper.replace(model=MODELS[model])
    sc = Scenario(cargo_mass=mass)
    h = default_dt(cfg)
    coarse, fine = figures(cfg, sc, h), figures(cfg, sc, None, reference=True)
    assert fine[1] > 0 and fine[2] > 0  # there is wall contact in the window
    np.testing.assert_allclose(coarse, fine, rtol=0.01)


@pytest.mark.parametrize("mass", [4000, 28000])
def test_sts_profile_default_step_within_one_percent_of_ten_times_finer(mass):
    """The second profile (~10 t spreader, full model) at its default step."""
    from crane_env import load_config

    cfg = load_config("sts")
    assert cfg.model.sheaves == "inertial" and cfg.model.drum_support == "bearing"
    sc = Scenario(cargo_mass=mass)
    coarse, fine = figures(cfg, sc, default_dt(cfg)), figures(cfg, sc, None, reference=True)
    assert fine[1] > 0 and fine[2] > 0
    np.testing.assert_allclose(coarse, fine, rtol=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_phase_averaged_friction_power_converges(paper, model):
    """Over 8 ship phases, the mean wall friction power in the hold agrees within 5 %."""
    cfg = paper.replace(model=MODELS[model])
    h = default_dt(cfg)
    out = []
    for dt in (h, h / 10):
        vals = [simulate(cfg, Scenario(cargo_mass=28000, ship_phase=(ph, ph, 0)), 1.0,
                         t_end=16.0, dt=dt).mean_wall_friction_power()
                for ph in np.linspace(0, 2 * np.pi, 8, endpoint=False)]
        out.append(np.mean(vals))
    assert out[0] == pytest.approx(out[1], rel=0.05)
