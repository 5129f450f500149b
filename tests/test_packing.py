"""Packing a config and a scenario into the kernel's arrays: the default step and the rest state."""

from __future__ import annotations

import numpy as np
import pytest

import crane_env
from crane_env.kernel import layout as L
from crane_env.packing import DEFAULT_DT, default_dt, fall_lengths, initial_state, pack_params
from crane_env.scenario import Scenario

FIDELITIES = [(d, s) for d in ("bearing", "rigid") for s in ("inertial", "massless")]


@pytest.mark.parametrize("drum_support,sheaves", FIDELITIES)
def test_default_dt_is_the_one_default_step_for_every_fidelity(drum_support, sheaves):
    cfg = crane_env.load_config("paper").replace(
        model={"drum_support": drum_support, "sheaves": sheaves})
    assert default_dt(cfg) == DEFAULT_DT == 1.0e-3
    assert default_dt(cfg.replace(numerics={"dt": 5e-4})) == 5e-4


@pytest.mark.parametrize("name", ["paper", "sts"])
def test_initial_state_leaves_the_parameter_array_unchanged(name):
    cfg = crane_env.load_config(name)
    sc = Scenario(cargo_mass=24000, com_offset=(0.09, -0.03, 0.1), initial_slack=0.05)
    p = pack_params(cfg, sc)
    before = p.copy()
    y = initial_state(cfg, sc, p)
    assert np.array_equal(p, before)
    # and a second call gives the same state: nothing depends on an earlier call
    assert np.array_equal(initial_state(cfg, sc, p), y)


@pytest.mark.parametrize("slack", [0.0, 0.2])
def test_packed_falls_are_just_taut_at_the_rest_state(slack):
    """The unstretched fall lengths that pack_params sets are the rest state's geometric
    lengths plus the scenario's slack, so the lift starts with no rope strain."""
    cfg = crane_env.load_config("paper")
    sc = Scenario(cargo_mass=8000, com_offset=(0.09, 0.0, 0.0), initial_slack=slack)
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    np.testing.assert_allclose(p[L.P_L0:L.P_L0 + 4], fall_lengths(p, y) + slack, rtol=0,
                               atol=1e-12)
