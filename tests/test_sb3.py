"""Stable-Baselines3: the env passes SB3's checker; the native SB3 VecEnv matches single envs
and trains with PPO."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from conftest import V0_OUT_OF_DATE
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize  # noqa: E402

from crane_env.envs import ENV_ID, register_envs  # noqa: E402
from crane_env.envs.lift import REWARD_TERMS, CraneLiftEnv  # noqa: E402
from crane_env.envs.sb3 import CraneLiftSB3VecEnv  # noqa: E402
from crane_env.scenario import Scenario  # noqa: E402

register_envs()


def test_sb3_check_env():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=V0_OUT_OF_DATE)  # v1 exists (Gymnasium says so)
        check_env(gym.make(ENV_ID).unwrapped, warn=True)


def test_vecenv_api():
    venv = CraneLiftSB3VecEnv(num_envs=3, seed=0)
    assert isinstance(venv, VecEnv) and venv.render_mode is None
    obs = venv.reset()
    assert obs.shape == (3, 25) and obs.dtype == np.float32
    assert len(venv.reset_infos) == 3 and "scenario_cargo_mass" in venv.reset_infos[0]
    obs, rew, done, infos = venv.step(np.ones((3, 1), dtype=np.float32))
    assert rew.dtype == np.float32 and done.dtype == np.bool_ and len(infos) == 3
    assert all(info["TimeLimit.truncated"] is False for info in infos)
    for info, r in zip(infos, rew, strict=True):
        assert np.float32(sum(info[f"reward_{k}"] for k in REWARD_TERMS)) == r
    assert venv.get_attr("render_mode") == [None] * 3
    masses = venv.get_attr("scenario")
    assert len({s.cargo_mass for s in masses}) == 3
    assert venv.get_attr("scenario", indices=1) == [masses[1]]
    assert venv.env_method("get_scenario_dict", indices=[2])[0]["cargo_mass"] == \
        masses[2].cargo_mass
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 3
    venv.set_attr("max_episode_steps", 50)
    assert venv.get_attr("max_episode_steps") == [50] * 3
    with pytest.raises(AttributeError):
        venv.set_attr("scenario", None)
    venv.set_options({"scenario": Scenario(cargo_mass=7000.0)})
    venv.reset()
    assert [s.cargo_mass for s in venv.get_attr("scenario")] == [7000.0] * 3
    with pytest.raises(ValueError, match="not finite"):
        venv.step(np.full((3, 1), np.nan))
    # SB3 wrappers work on top
    wrapped = VecNormalize(VecMonitor(CraneLiftSB3VecEnv(num_envs=2, seed=1)))
    wrapped.reset()
    for _ in range(3):
        wrapped.step(np.zeros((2, 1), dtype=np.float32))
    venv.close()


def test_sb3_vecenv_identical_to_single_envs_with_same_step_autoreset():
    n, seed, max_steps, n_steps = 3, 4, 160, 330
    actions = np.ones((n_steps, n, 1), dtype=np.float32)
    actions[:, 2] = 0.0
    venv = CraneLiftSB3VecEnv(num_envs=n, max_episode_steps=max_steps)
    venv.seed(seed)
    vobs = venv.reset()
    envs = [gym.make(ENV_ID, max_episode_steps=max_steps, time_limit=max_steps * 0.1)
            for _ in range(n)]
    sobs = [env.reset(seed=seed + i)[0] for i, env in enumerate(envs)]
    assert np.array_equal(vobs, np.array(sobs))
    n_done = np.zeros(n, dtype=int)
    n_trunc = np.zeros(n, dtype=int)
    for k in range(n_steps):
        vobs, vrew, vdone, vinfos = venv.step(actions[k])
        for i, env in enumerate(envs):
            o, r, te, tr, _ = env.step(actions[k, i])
            assert np.float32(r) == vrew[i]
            assert vdone[i] == (te or tr)
            if te or tr:
                assert np.array_equal(vinfos[i]["terminal_observation"], o)
                assert vinfos[i]["TimeLimit.truncated"] == (tr and not te)
                n_done[i] += 1
                n_trunc[i] += vinfos[i]["TimeLimit.truncated"]
                o, _ = env.reset()
            assert np.array_equal(vobs[i], o), (k, i)
    assert list(n_done) == [2, 2, 2] and list(n_trunc) == [0, 0, 2]


def test_ppo_learn_smoke():
    from stable_baselines3 import PPO

    venv = CraneLiftSB3VecEnv(num_envs=2, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, device="cpu", seed=0,
                verbose=0)
    model.learn(total_timesteps=256)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (2, 1)


def test_single_env_is_n1_case():
    assert CraneLiftEnv().task.n == 1
