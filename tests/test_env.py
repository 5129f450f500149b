"""CraneLift-v0: registration, checkers, spaces, reward, episode end, options, bad input."""

from __future__ import annotations

import math
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import V0_OUT_OF_DATE
from gymnasium.utils.env_checker import check_env

import crane_env
import crane_env.envs
from crane_env.envs import DEFAULT_MAX_EPISODE_STEPS, ENV_ID, register_envs
from crane_env.envs.distribution import DEFAULT_DISTRIBUTION, ScenarioDistribution
from crane_env.envs.lift import (
    FAILURES,
    INFO_KEYS,
    OBS_DIM,
    OBS_NAMES,
    REWARD_TERMS,
    CraneLiftEnv,
    LiftTask,
    failure_name,
    scenario_from_info,
)
from crane_env.errors import ConfigError
from crane_env.kernel import layout as L
from crane_env.packing import default_dt
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario

register_envs()

FULL = np.ones(1, dtype=np.float32)
ZERO = np.zeros(1, dtype=np.float32)


def run(env, seed, actions=None, n=None, options=None):
    """Roll out; returns lists of obs, rewards, terminated, truncated, infos."""
    obs, info = env.reset(seed=seed, options=options)
    out = {"obs": [obs], "rew": [], "term": [], "trunc": [], "info": [info]}
    rng = np.random.default_rng(1234)
    k = 0
    while n is None or k < n:
        a = (rng.uniform(-1, 1, 1).astype(np.float32) if actions is None
             else actions(k) if callable(actions) else actions)
        obs, r, term, trunc, info = env.step(a)
        for key, v in zip(("obs", "rew", "term", "trunc", "info"), (obs, r, term, trunc, info),
                          strict=True):
            out[key].append(v)
        k += 1
        if term or trunc:
            break
    return out


def test_registered_with_entry_points():
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "crane_env.envs.lift:CraneLiftEnv"
    assert spec.vector_entry_point == "crane_env.envs.vector:CraneLiftVectorEnv"
    assert spec.max_episode_steps == DEFAULT_MAX_EPISODE_STEPS
    register_envs()  # idempotent
    assert gym.spec(ENV_ID) is spec


def test_gymnasium_check_env_strict():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=V0_OUT_OF_DATE)  # v1 exists (Gymnasium says so)
        # check_env renders every mode; "human" on this headless machine warns (by design)
        warnings.filterwarnings("ignore", message="render_mode='human': no display")
        env = gym.make(ENV_ID).unwrapped
        check_env(env)
        check_env(gym.make(ENV_ID, fidelity="full", control_period=0.02).unwrapped)


def test_passive_checker_silent():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.filterwarnings("ignore", message=V0_OUT_OF_DATE)  # v1 exists (Gymnasium says so)
        env = gym.make(ENV_ID)
        assert any(isinstance(w, gym.wrappers.PassiveEnvChecker)
                   for w in _wrappers(env))
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
        env.close()
    assert [str(w.message) for w in caught] == []


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


def test_default_config_is_fast_paper_profile():
    env = CraneLiftEnv()
    assert env.config.model.sheaves == "massless"
    assert env.config.model.drum_support == "rigid"
    fast_dt = default_dt(env.config)
    assert env.task.substeps == math.ceil(0.1 / fast_dt - 1e-9)
    assert env.task.dt <= fast_dt and env.task.dt * env.task.substeps == pytest.approx(0.1)
    full = CraneLiftEnv(fidelity="full")
    assert full.config.model.sheaves == "inertial"
    assert full.config.model.drum_support == "bearing"
    assert full.task.dt <= default_dt(full.config)
    assert full.task.substeps == math.ceil(0.1 / default_dt(full.config) - 1e-9)
    env2 = CraneLiftEnv(control_period=0.05, substeps=10)
    assert env2.task.dt == pytest.approx(5e-3)


def test_determinism_and_seed_dependence():
    a = run(gym.make(ENV_ID), seed=3, n=40)
    b = run(gym.make(ENV_ID), seed=3, n=40)
    c = run(gym.make(ENV_ID), seed=4, n=40)
    assert np.array_equal(np.array(a["obs"]), np.array(b["obs"]))
    assert a["rew"] == b["rew"]
    assert scenario_from_info(a["info"][0]) == scenario_from_info(b["info"][0])
    assert scenario_from_info(a["info"][0]) != scenario_from_info(c["info"][0])
    assert not np.array_equal(np.array(a["obs"]), np.array(c["obs"]))


def test_observations_in_space_finite_fresh_and_never_constant():
    env = gym.make(ENV_ID)
    out = run(env, seed=11, n=150)
    obs = np.array(out["obs"])
    assert obs.dtype == np.float32 and obs.shape[1] == OBS_DIM == len(OBS_NAMES)
    assert np.isfinite(obs).all()
    for o in out["obs"]:
        assert env.observation_space.contains(o)
    for o1, o2 in zip(out["obs"][:-1], out["obs"][1:], strict=True):
        assert not np.shares_memory(o1, o2)
    spread = obs.max(axis=0) - obs.min(axis=0)
    constant = [name for name, s in zip(OBS_NAMES, spread, strict=True) if s == 0.0]
    assert constant == []
    # the same under full-speed hoisting (a different regime: off the floor, out of the hold)
    full = np.array(run(gym.make(ENV_ID), seed=12, actions=FULL)["obs"])
    constant = [name for name, s in zip(OBS_NAMES, full.max(0) - full.min(0), strict=True)
                if s == 0.0]
    assert constant == []


def test_reward_is_exact_sum_of_terms_and_info_keys():
    out = run(gym.make(ENV_ID), seed=5, actions=lambda k: FULL if k % 7 else -FULL)
    for r, info in zip(out["rew"], out["info"][1:], strict=True):
        assert isinstance(r, float)
        assert r == sum(info[f"reward_{k}"] for k in REWARD_TERMS)
        assert set(INFO_KEYS) <= set(info)
        assert type(info["failure"]) is int and 0 <= info["failure"] < len(FAILURES)
    reset_info = out["info"][0]
    assert all(reset_info[f"reward_{k}"] == 0.0 for k in REWARD_TERMS)
    assert reset_info["is_success"] is False and reset_info["failure"] == 0
    last = out["info"][-1]
    assert last["motor_energy"] > 0.0 and last["motor_power"] != 0.0
    assert scenario_from_info(last) == scenario_from_info(reset_info)
    assert last["scenario_com_offset"].shape == (3,) and type(last["scenario_cargo_mass"]) is float
    assert not np.shares_memory(last["scenario_com_offset"], reset_info["scenario_com_offset"])


def test_reward_weights_are_arguments():
    w = {k: 0.0 for k in REWARD_TERMS}
    w["time"] = 2.0
    env = gym.make(ENV_ID, reward_weights=w)
    out = run(env, seed=0, n=5, actions=FULL)
    assert out["rew"] == [-2.0] * 5
    with pytest.raises(ValueError, match="unknown reward term"):
        CraneLiftEnv(reward_weights={"speed": 1.0})


def test_reward_kwargs_read_a_command_lines_weights():
    from crane_env.envs.spec import reward_kwargs

    assert reward_kwargs("smooth") == {"reward_preset": "smooth"}
    kw = reward_kwargs("friction", '{"progress": 2}')
    assert kw == {"reward_preset": "friction", "reward_weights": {"progress": 2.0}}
    gym.make("CraneLift-v1", **kw).close()  # what the v1 env takes
    for bad, word in (('{"speed": 1}', "unknown reward term 'speed'"), ("[2]", "JSON object"),
                      ('{"time": null}', "finite number"), ("{x", "not JSON")):
        with pytest.raises(ValueError, match=re.escape(word)):
            reward_kwargs("friction", bad)
    with pytest.raises(ValueError, match="reward_preset must be one of"):
        reward_kwargs("fast", '{"time": 1}')


@pytest.mark.parametrize("scenario", [
    Scenario(cargo_mass=2000.0, gap_x=0.01, gap_y=0.01),
    Scenario(cargo_mass=32000.0, gap_x=0.01, gap_y=0.01, com_offset=(0.15, 0.05, 0.0),
             ship_amplitude=(0.02, 0.02, 0.0), ship_frequency=(0.4, 0.4, 0.3)),
    None,  # drawn from the default distribution
])
def test_full_speed_hoisting_succeeds_within_time_limit(scenario):
    env = gym.make(ENV_ID)
    opts = None if scenario is None else {"scenario": scenario}
    out = run(env, seed=21, actions=FULL, options=opts)
    info = out["info"][-1]
    assert out["term"][-1] and not out["trunc"][-1]
    assert info["is_success"] is True and info["failure"] == 0
    assert info["clearance"] > 0.1
    assert 100 < len(out["rew"]) < DEFAULT_MAX_EPISODE_STEPS
    assert out["info"][-1]["reward_success"] == 10.0
    assert not any(out["term"][:-1])


def test_action_zero_truncates_at_time_limit():
    out = run(gym.make(ENV_ID), seed=2, actions=ZERO)
    assert len(out["rew"]) == DEFAULT_MAX_EPISODE_STEPS
    assert out["trunc"][-1] and not any(out["term"])
    assert out["info"][-1]["failure"] == 0 and not out["info"][-1]["is_success"]
    assert out["obs"][-1][OBS_NAMES.index("time_fraction")] == pytest.approx(1.0)


def test_rope_overload_failure():
    env = gym.make(ENV_ID, overload_factor=0.3)  # 0.3 x rated share < a 28 t container's share
    out = run(env, seed=0, actions=FULL, options={"scenario": Scenario(cargo_mass=28000.0)})
    info = out["info"][-1]
    assert out["term"][-1] and failure_name(info["failure"]) == "rope_overload"
    assert not info["is_success"]
    assert info["reward_failure"] == -10.0
    assert info["fall_tension_max"] > 0.3 * (40000 + 300) * 9.81 / 4


def test_contact_force_failure():
    env = gym.make(ENV_ID, max_contact_force=1.0)
    sc = Scenario(cargo_mass=3000.0, com_offset=(0.15, 0.05, 0.0), ship_amplitude=(0.02, 0.02, 0))
    out = run(env, seed=0, actions=FULL, options={"scenario": sc})
    info = out["info"][-1]
    assert out["term"][-1] and failure_name(info["failure"]) == "contact_force"
    assert info["contact_force_max"] > 1.0


def test_numerical_failure_keeps_a_finite_observation():
    # substeps above the stability limit are refused ...
    with pytest.raises(ConfigError, match="substeps"):
        gym.make(ENV_ID, substeps=1)
    # ... so an RK4 step of 0.1 s is injected: it diverges on the stiff contacts, caught by
    # the energy ledger (or as a non-finite state) before anything non-finite leaves the env
    env = gym.make(ENV_ID)
    task = env.unwrapped.task
    task.substeps, task.dt = 1, task.control_period
    task._sync_constants()
    out = run(env, seed=0, actions=FULL)
    assert out["term"][-1] and failure_name(out["info"][-1]["failure"]) in ("numerical",
                                                                             "energy_ledger")
    assert np.isfinite(out["obs"][-1]).all() and np.isfinite(out["rew"][-1])
    # a non-finite state from the kernel (NaN parameter injected)
    env = CraneLiftEnv()
    env.reset(seed=0)
    env.task.ps[0, L.P_MASS] = np.nan
    obs, r, term, trunc, info = env.step(FULL)
    assert term and failure_name(info["failure"]) == "numerical" and np.isfinite(obs).all()
    assert env.observation_space.contains(obs)


def test_bad_actions():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"not finite.*\(1,\).*\[-1, 1\]"):
        env.step(np.array([np.nan], dtype=np.float32))
    with pytest.raises(ValueError, match=r"shape \(2,\).*expected shape \(1,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="not numeric"):
        env.step("up")
    # out of range: clipped (same trajectory as 1.0) and counted
    a = gym.make(ENV_ID).unwrapped
    b = gym.make(ENV_ID).unwrapped
    a.reset(seed=9)
    b.reset(seed=9)
    for k in range(3):
        oa, ra, *_, ia = a.step(np.array([3.0]))
        ob, rb, *_, ib = b.step(np.array([1.0]))
        assert np.array_equal(oa, ob) and ra == rb
        assert ia["action_clipped"] == k + 1 and ib["action_clipped"] == 0
    a.step(np.float32(0.5))  # a scalar is accepted too
    with pytest.raises(RuntimeError, match="reset"):
        CraneLiftEnv().step(FULL)


def test_reset_options_scenario_and_config(tmp_path):
    sc = Scenario(cargo_mass=12000.0, gap_x=0.02)
    env = CraneLiftEnv()
    o1, i1 = env.reset(seed=0, options={"scenario": sc})
    o2, i2 = env.reset(seed=1, options={"scenario": sc.to_dict()})
    assert np.array_equal(o1, o2)
    assert scenario_from_info(i1) == scenario_from_info(i2) == sc
    assert i1["scenario_cargo_mass"] == 12000.0 and env.scenario == sc
    env.reset(options={"config": "sts"})
    assert env.config.name == "sts"
    cfg = CraneConfig().replace(model={"sheaves": "massless", "drum_support": "rigid"},
                                motor={"ramp_time": 1.0})
    env.reset(options={"config": cfg})
    assert env.config == cfg
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"mass": 1.0})
    with pytest.raises(ConfigError, match="cargo_mass"):
        env.reset(options={"scenario": {"cargo_mass": -1.0}})
    with pytest.raises(ConfigError):
        env.reset(options={"config": str(tmp_path / "missing.yaml")})


def test_distribution_follows_measured_masses():
    rng = np.random.default_rng(0)
    scs = [DEFAULT_DISTRIBUTION.sample(rng) for _ in range(3000)]
    m = np.array([s.cargo_mass for s in scs])
    assert abs(np.mean((m >= 25000) & (m <= 32000)) - 0.67) < 0.03
    assert abs(np.mean(m < 4000) - 0.15) < 0.02
    assert m.min() >= 2000 and m.max() <= 32000
    gaps = np.array([(s.gap_x, s.gap_y) for s in scs])
    assert gaps.min() >= 0.01 and gaps.max() <= 0.05
    f = np.array([s.ship_frequency[:2] for s in scs])
    assert f.min() >= 0.2 and f.max() <= 0.4
    assert all(s.ship_amplitude[2] == 0.0 and abs(s.com_offset[0]) <= 0.15 for s in scs)
    with pytest.raises(ValueError):
        ScenarioDistribution(heavy_fraction=0.9, light_fraction=0.2)
    # a custom distribution is used by the env
    env = CraneLiftEnv(distribution=ScenarioDistribution(heavy_fraction=1.0, light_fraction=0.0))
    _, info = env.reset(seed=0)
    assert info["scenario_cargo_mass"] >= 25000


def test_docstring_sections_and_tables():
    doc = CraneLiftEnv.__doc__
    sections = ["Description", "Action Space", "Observation Space", "Rewards", "Starting State",
                "Episode End", "Arguments", "Version History"]
    positions = [doc.index(f"\n    {s}\n    ---") for s in sections]
    assert positions == sorted(positions)
    for name in OBS_NAMES[6:]:
        assert name in doc
    assert "fall_tension_i" in doc
    for term in REWARD_TERMS:
        assert f"\n    {term} " in doc
    for failure in FAILURES[1:]:
        assert f'"{failure}"' in doc


def test_full_fidelity_runs():
    env = gym.make(ENV_ID, fidelity="full")
    out = run(env, seed=0, actions=FULL, n=10)
    assert np.isfinite(np.array(out["obs"])).all()
    assert out["info"][-1]["hoist_height"] > 0.0


def test_task_batch_is_row_independent():
    task = LiftTask(3)
    scs = [Scenario(cargo_mass=m) for m in (3000.0, 15000.0, 30000.0)]
    task.reset(np.arange(3), scs)
    for _ in range(5):
        task.step(np.array([1.0, 0.5, -0.2]))
    single = LiftTask(1)
    single.reset([0], [scs[1]])
    for _ in range(5):
        single.step(np.array([0.5]))
    assert np.array_equal(task.obs[1], single.obs[0])
    assert task.reward[1] == single.reward[0]


def test_package_import_registers():
    # the lead registers the env in crane_env/__init__.py; until then register_envs() does it
    assert ENV_ID in gym.registry
    assert crane_env.envs.CraneLiftEnv is CraneLiftEnv
