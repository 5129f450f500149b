"""The v1 tuner (cma), the mass-scheduled profile and agents on CraneLift-v1."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from baselines.evaluate import evaluate
from baselines.profiles import MassScheduled
from baselines.scenario_sets import get_scenario_set
from baselines.tuning_v1 import (
    FAMILIES,
    defaults,
    from_unit,
    full_speed_times,
    load_tuned_v1,
    to_unit,
    tune_family,
    tune_v1,
)
from crane_env.errors import ConfigError
from crane_env.scenario import Scenario


def test_unit_mapping_round_trips_every_family():
    for fam in FAMILIES:
        d = defaults(fam)
        back = from_unit(fam, to_unit(fam, d))
        assert back == pytest.approx(d, rel=1e-12)
        assert set(d) == set(FAMILIES[fam])


def test_tune_family_is_seeded_and_elitist():
    train = get_scenario_set("train", 2)
    t_full = full_speed_times(train, "friction")
    a = tune_family("s_curve", "friction", train, t_full, popsize=3, generations=2, seed=4,
                    log=lambda s: None)
    b = tune_family("s_curve", "friction", train, t_full, popsize=3, generations=2, seed=4,
                    log=lambda s: None)
    assert a["params"] == b["params"] and a["objective"] == b["objective"]
    assert a["objective"] <= min(a["history"]) + 1e-12
    assert a["objective"] <= a["history"][0]  # generation 1 holds the default profile


def test_tune_v1_writes_what_load_reads(tmp_path):
    data = tune_v1(presets=["smooth"], families=["full_speed", "linear_ramp"], n_train=2,
                   popsize=2, generations=1, n_heldout=0, log=lambda s: None)
    best = data["presets"]["smooth"]["best"]
    fams = data["presets"]["smooth"]["families"]
    assert fams[best]["objective"] == min(f["objective"] for f in fams.values())
    path = tmp_path / "tuned_v1.json"
    path.write_text(json.dumps(data))
    pol = load_tuned_v1("smooth", path=path)
    assert pol.NAME == best and pol.name == "tuned_v1_smooth"
    assert pol.params == pytest.approx(fams[best]["params"])
    with pytest.raises(ValueError, match="preset"):
        load_tuned_v1("friction", path=path)
    with pytest.raises(ValueError, match="family"):
        tune_v1(families=["zigzag"])


def test_mass_scheduled_reads_the_load_from_the_tensions():
    heavy = Scenario(cargo_mass=30000.0)
    light = Scenario(cargo_mass=3000.0)
    pol = MassScheduled(v_fast_light=1.0, v_fast_heavy=0.6, v_slow_light=1.0,
                        v_slow_heavy=0.6, h_switch_light=0.0, h_switch_heavy=0.0)
    # one lift at a time: the policy's state after the lift is that lift's estimate
    # (suspended weight / rated weight: (30 t + 0.3 t) / 40.3 t and (3 + 0.3) / 40.3)
    res = []
    for sc, expect in ((heavy, 30300 / 40300), (light, 3300 / 40300)):
        res += evaluate(pol, [sc], env_id="CraneLift-v1", progress=False)
        assert pol._load[0] == pytest.approx(expect, abs=0.05)
    assert res[0]["lift_time"] > res[1]["lift_time"] + 3.0  # the heavy lift ran slower
    with pytest.raises(ValueError, match="CraneLift-v1"):
        evaluate(MassScheduled(), [light], progress=False)


def test_agent_trains_and_evaluates_on_v1(tmp_path):
    from conftest import tiny_v1_ppo

    from agents.train import load_train_config, train
    from baselines.evaluate import paired

    cfg = tiny_v1_ppo()
    run = train(load_train_config(None, "ppo", cfg), seed=1, out=tmp_path / "run", verbose=0)
    scen = get_scenario_set("heldout", 3)
    res = (evaluate("two_phase", scen, env_id="CraneLift-v1", progress=False)
           + evaluate(str(run), scen, env_id="CraneLift-v1", progress=False, name="agent"))
    assert all(np.isfinite(r["fc_energy"]) for r in res)
    rows = paired(res, "two_phase", ("fc_energy",))
    assert rows[0]["policy"] == "agent" and rows[0]["lifts"] == 3
    with pytest.raises(ValueError, match="expects observations"):
        evaluate(str(run), scen, progress=False)  # a v1 agent on v0 observations


def test_frame_stacking_agent_acts_as_in_training(tmp_path):
    """An agent trained on stacked observations (frame_stack: 3): SB3Policy rebuilds the stack
    frame by frame exactly as VecFrameStack + VecNormalize fed the model in training, and the
    harness evaluates it on the env's own observation shape."""
    from conftest import TINY_PPO, normalised_as_in_training

    from agents.envs import make_fixed_vec_env, wrap_memory, wrap_residual
    from agents.policy import SB3Policy
    from agents.train import load_train_config, train

    cfg = copy.deepcopy(TINY_PPO)
    cfg["env"] = {"id": "CraneLift-v1", "num_envs": 4, "max_episode_steps": 200,
                  "reward_preset": "friction"}
    cfg["residual"] = {"baseline": "two_phase", "scale": 0.3}
    cfg["frame_stack"] = 3
    cfg["initial_action"] = 0.0
    run = train(load_train_config(None, "ppo", cfg), seed=2, out=tmp_path / "run", verbose=0)
    pol = SB3Policy(run)
    dim = pol.observation_space.shape[0]
    assert pol.frame_stack == 3 and pol.model.observation_space.shape == (3 * dim,)
    scen = get_scenario_set("heldout", 2)
    env_kw = {"reward_preset": "friction", "max_episode_steps": 200}
    venv = wrap_memory(wrap_residual(make_fixed_vec_env(scen, id="CraneLift-v1", **env_kw),
                                     pol.record["config"]["residual"]), 3)
    vn = normalised_as_in_training(run, venv, pol, 2)
    for k in range(40):
        stacked = vn.get_original_obs()
        if k == 0:  # zeros before the reset's frame
            assert not stacked[:, :2 * dim].any()
        model_in = vn.normalize_obs(stacked)
        np.testing.assert_allclose(pol.normalize(pol._stacked(stacked[:, -dim:].copy())),
                                   model_in, rtol=0, atol=1e-6)
        a, _ = pol.model.predict(model_in, deterministic=True)
        vn.step(a)
    res = evaluate(str(run), scen, env_id="CraneLift-v1", progress=False, name="stacked")
    assert len(res) == 2 and all(np.isfinite(r["fc_energy"]) for r in res)


def test_presets_tuned_in_separate_runs_are_merged():
    from baselines.tuning_v1 import merge_presets

    old = {"env": "CraneLift-v1", "presets": {"friction": {"best": "a"}, "smooth": {"best": "b"}}}
    new = {"env": "CraneLift-v1", "presets": {"smooth": {"best": "c"}}}
    out = merge_presets(old, new)
    assert out["presets"] == {"friction": {"best": "a"}, "smooth": {"best": "c"}}
    assert merge_presets(None, new) == new


def test_shipped_v1_training_configs_are_valid():
    from agents.train import build_hyperparams, load_train_config
    from crane_env.config import CONFIG_DIR

    for name in ("friction", "smooth", "friction_memory"):
        preset = name.split("_")[0]
        cfg = load_train_config(CONFIG_DIR / "agents" / f"ppo_v1_{name}.yaml", "ppo")
        assert cfg["env"]["id"] == "CraneLift-v1" and cfg["env"]["reward_preset"] == preset
        assert cfg["residual"]["baseline"] == f"tuned_v1_{preset}"
        assert cfg["frame_stack"] == (8 if name.endswith("memory") else None)
        build_hyperparams("ppo", cfg["hyperparams"])
    with pytest.raises(ConfigError, match="frame_stack"):
        load_train_config(None, "ppo", {"frame_stack": 0})


@pytest.mark.slow
def test_v1_demo_section_records_the_comparison(tmp_path):
    pytest.importorskip("rerun")
    from agents.demo_v1 import comparison

    rows, path = comparison(tmp_path)
    names = [r[0] for r in rows]
    assert names == ["tuned_v1_friction", "ppo_v1_friction", "dagger_v1_friction",
                     "advantage_v1_friction", "planner_oracle"]
    assert all(ok for _, ok, *_ in rows)
    assert path is not None and path.stat().st_size > 10_000
