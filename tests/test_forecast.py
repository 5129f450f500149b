"""agents.forecast.ForecastMemory: the nominal model's forecast of the base profile's F+C as
policy input. Oracles: flown by the base profile itself, the forecast of the next 3 s is the
F+C the lift then dissipates (the model is the observing planner's, matched to the load
estimate); a batch of rows gives each row's features of a lift run alone."""

import numpy as np
import pytest

from agents.distill import DistilledPolicy, fit, inputs
from agents.forecast import ENERGY_SCALE, ForecastMemory
from baselines.scenario_sets import drawn
from baselines.tuning_v1 import load_tuned_v1, make_profile
from crane_env.envs import task_kernel_v1 as TK
from crane_env.envs.lift_v1 import LiftTaskV1

STEPS = 46  # control steps flown per lift (the forecast starts at 1.5 s and looks 3 s on)


def _memory(task, **kw):
    base = load_tuned_v1("friction")
    mem = ForecastMemory(task.ps[0], task.config.container.spreader_mass, base.NAME,
                         dict(base.params), **kw)
    mem.set_observation_spec(task.observation_spec(0))
    return mem


@pytest.fixture(scope="module")
def flown():
    """Three lifts flown by the base profile for STEPS steps: observations, actions, the
    episode F+C (J) after each step, and the features of one memory over the batch."""
    scen = drawn(3, 4242)
    task = LiftTaskV1(3, parallel=False)
    task.reset(range(3), scen)
    base = load_tuned_v1("friction")
    pol = make_profile(base.NAME, dict(base.params))
    pol.set_observation_spec(task.observation_spec(0))
    pol.reset(3)
    mem = _memory(task)
    mem.reset(3)
    obs, acts, fc, feats = [], [], [], []
    for _ in range(STEPS):
        o = task.obs.copy()
        feats.append(mem.features(o))
        a = pol.act(o)[:, 0]
        mem.record(a)
        obs.append(o)
        acts.append(a)
        assert not task.step(a.astype(np.float64)).any()
        fc.append(task._fs[:, TK.F_EP + TK.E_FC].copy())
    return task, np.array(obs), np.array(acts), np.array(fc), np.array(feats)


def test_the_forecast_is_what_the_base_profile_then_dissipates(flown):
    task, _, _, fc, feats = flown
    mem = _memory(task)
    h = 30  # the horizon's control steps (3 s)
    assert mem.DIM == feats.shape[2] == 4 + 2 + 30
    k = 15  # the first step with the load estimate (1.5 s)
    assert np.all(feats[:k, :, 4] == 0.0) and np.all(feats[k:, :, 4] == 1.0)
    assert np.all(feats[:k, :, 5:] == 0.0)
    for i in range(3):
        pred = np.expm1(feats[k, i, 6:]) * ENERGY_SCALE  # J per 0.1 s, steps k .. k + 29
        actual = np.diff(fc[k - 1:k + h, i])
        assert actual.sum() > 50.0  # (these lifts touch the walls)
        assert pred.sum() == pytest.approx(actual.sum(), rel=0.05), (i, pred, actual)
        # and when: the first second's share
        assert pred[:10].sum() == pytest.approx(actual[:10].sum(), rel=0.1, abs=5.0)


def test_a_batch_gives_each_row_its_own_lifts_features(flown):
    task, obs, acts, _, feats = flown
    for i in (0, 2):
        alone = inputs(obs[:, i], _memory(task), acts[:, i])
        assert alone.shape == (STEPS, 40 + 36)
        np.testing.assert_allclose(alone[:, 40:], feats[:, i], rtol=1e-9, atol=1e-9)


def test_inputs_must_be_told_the_actions(flown):
    task, obs, acts, _, _ = flown
    with pytest.raises(ValueError, match="told the 46 actions"):
        inputs(obs[:, 0], _memory(task))
    with pytest.raises(ValueError, match="told the 46 actions"):
        inputs(obs[:, 0], _memory(task), acts[:10, 0])


def test_settings_are_checked_and_travel_with_a_policy(flown, tmp_path):
    task, obs, acts, _, feats = flown
    with pytest.raises(ValueError, match="bins must be a positive integer"):
        _memory(task, bins=0)
    with pytest.raises(ValueError, match="horizon must be a time"):
        _memory(task, horizon=-1.0)
    with pytest.raises(ValueError, match="do not split into 7 equal bins"):
        _memory(task, bins=7).features(obs[0])
    # a student with this memory, saved and loaded, flies with a forecast of its own
    mem = _memory(task)
    x = inputs(obs[:, 1], mem, acts[:, 1])
    model = fit(x, np.zeros(len(x)), hidden=8, epochs=2)
    model["memory"] = mem.to_dict()
    base = load_tuned_v1("friction")
    DistilledPolicy(model, base.NAME, dict(base.params)).save(tmp_path / "s")
    pol = DistilledPolicy.load(tmp_path / "s")
    assert isinstance(pol.memory, ForecastMemory) and pol.memory.bins == 30
    pol.set_observation_spec(task.observation_spec(0))
    pol.reset(3)
    for k in range(STEPS):
        a = pol.act(obs[k])
        assert a.shape == (3, 1) and np.all(np.abs(a) <= 1.0)
        np.testing.assert_array_equal(pol.memory._pending, a[:, 0])  # (told its actions)
    # the memory's settings round-trip
    fresh = ForecastMemory.from_dict(mem.to_dict())
    fresh.set_observation_spec(task.observation_spec(0))
    np.testing.assert_allclose(inputs(obs[:, 1], fresh, acts[:, 1])[:, 40:], feats[:, 1],
                               rtol=1e-9, atol=1e-9)
