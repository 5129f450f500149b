"""The natively batched Gymnasium VectorEnv: make_vec, spaces, autoreset, identity to single envs."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import V0_OUT_OF_DATE
from gymnasium.vector import AutoresetMode

from crane_env.envs import ENV_ID, register_envs
from crane_env.envs.lift import INFO_KEYS, OBS_NAMES, REWARD_TERMS
from crane_env.envs.vector import CraneLiftVectorEnv
from crane_env.kernel import batch_advance, batch_advance_parallel
from crane_env.scenario import Scenario

register_envs()
T = OBS_NAMES.index("time_fraction")


def test_make_vec_64():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=V0_OUT_OF_DATE)  # v1 exists (Gymnasium says so)
        envs = gym.make_vec(ENV_ID, num_envs=64)
    u = envs.unwrapped
    assert isinstance(u, CraneLiftVectorEnv)
    assert u.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert u.max_episode_steps == gym.spec(ENV_ID).max_episode_steps
    assert u.task._kernel is batch_advance_parallel  # threads from PARALLEL_THRESHOLD (4) on
    assert CraneLiftVectorEnv(num_envs=3).task._kernel is batch_advance
    assert envs.single_observation_space.shape == (25,)
    assert envs.single_action_space.shape == (1,)
    assert envs.observation_space.shape == (64, 25)
    assert envs.action_space.shape == (64, 1)
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (64, 25) and obs.dtype == np.float32
    assert envs.observation_space.contains(obs)
    for _ in range(3):
        obs2, rew, term, trunc, infos = envs.step(envs.action_space.sample())
        assert not np.shares_memory(obs, obs2)
        obs = obs2
    assert rew.shape == (64,) and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert envs.observation_space.contains(obs)
    for k in INFO_KEYS:
        vector = k in ("scenario_com_offset", "scenario_ship_amplitude",
                       "scenario_ship_frequency", "scenario_ship_phase")
        shape = (64, 3) if vector else (64, 2) if k == "scenario_initial_offset" else (64,)
        assert infos[k].shape == shape and infos[f"_{k}"].all(), k
    total = sum(infos[f"reward_{k}"] for k in REWARD_TERMS)
    assert np.array_equal(total, rew)
    # distinct per-env scenarios
    assert len({s.cargo_mass for s in u.scenarios}) == 64
    assert CraneLiftVectorEnv(num_envs=65).task._kernel is batch_advance_parallel
    envs.close()


def test_autoreset_next_step():
    envs = CraneLiftVectorEnv(num_envs=2, max_episode_steps=5)
    obs, _ = envs.reset(seed=1)
    zero = np.zeros((2, 1), dtype=np.float32)
    for k in range(1, 5):
        obs, rew, term, trunc, info = envs.step(zero)
        assert not term.any() and not trunc.any()
        assert obs[:, T] == pytest.approx(k * 0.1 / 0.5)
    obs, rew, term, trunc, info = envs.step(zero)  # step 5: truncated, final observation
    assert trunc.all() and not term.any()
    assert obs[:, T] == pytest.approx(1.0)
    first = envs.scenarios
    obs, rew, term, trunc, info = envs.step(np.ones((2, 1)))  # the reset step: action ignored
    assert not term.any() and not trunc.any()
    assert np.array_equal(rew, np.zeros(2))
    assert (obs[:, T] == 0.0).all() and (info["time"] == 0.0).all()
    assert envs.scenarios != first
    assert (info["hoist_height"] == 0.0).all()
    obs, rew, term, trunc, info = envs.step(np.ones((2, 1)))
    assert obs[:, T] == pytest.approx(0.2) and (info["hoist_height"] > 0).all()


def test_partial_reset_options_and_bad_actions():
    envs = CraneLiftVectorEnv(num_envs=3)
    sc = Scenario(cargo_mass=5000.0)
    obs, info = envs.reset(seed=0, options={"scenario": [sc, None, sc.to_dict()]})
    mass = info["scenario_cargo_mass"]
    assert mass[0] == mass[2] == 5000.0 and mass[1] != 5000.0
    for _ in range(3):
        envs.step(np.ones((3, 1)))
    obs, info = envs.reset(options={"reset_mask": np.array([False, True, False])})
    assert list(info["time"]) == pytest.approx([0.3, 0.0, 0.3])
    with pytest.raises(ValueError, match="not finite"):
        envs.step(np.array([[0.0], [np.inf], [0.0]]))
    with pytest.raises(ValueError, match=r"expected shape \(3, 1\)"):
        envs.step(np.zeros((2, 1)))
    obs, rew, term, trunc, info = envs.step(np.array([[2.0], [0.0], [-5.0]]))
    assert list(info["action_clipped"]) == [1, 0, 1]
    with pytest.raises(ValueError, match="entries"):
        envs.reset(options={"scenario": [sc]})


def _single_rollout(seeds, actions, max_steps):
    """Sub-env i as a single env (gymnasium.make + TimeLimit) with NEXT_STEP resets."""
    n_steps = actions.shape[0]
    outs = []
    for i, s in enumerate(seeds):
        env = gym.make(ENV_ID, max_episode_steps=max_steps, time_limit=max_steps * 0.1)
        obs, _ = env.reset(seed=s)
        rec = {"obs": [obs], "rew": [], "term": [], "trunc": []}
        done = False
        for k in range(n_steps):
            if done:
                obs, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                obs, r, te, tr, _ = env.step(actions[k, i])
            done = te or tr
            for key, v in zip(("obs", "rew", "term", "trunc"), (obs, r, te, tr), strict=True):
                rec[key].append(v)
        outs.append({k: np.array(v) for k, v in rec.items()})
    return outs


def _actions(n_steps, n):
    rng = np.random.default_rng(5)
    a = np.ones((n_steps, n, 1), dtype=np.float32)
    a[:, 1] = rng.uniform(0.8, 1.0, (n_steps, 1))
    a[:, 2] = 0.0  # truncates
    return a


def test_vector_env_identical_to_single_envs():
    n, seed, max_steps, n_steps = 3, 17, 200, 405
    actions = _actions(n_steps, n)
    singles = _single_rollout([seed + i for i in range(n)], actions, max_steps)
    envs = gym.make_vec(ENV_ID, num_envs=n, max_episode_steps=max_steps)
    obs, _ = envs.reset(seed=seed)
    rec = {"obs": [obs], "rew": [], "term": [], "trunc": []}
    for k in range(n_steps):
        obs, r, te, tr, _ = envs.step(actions[k])
        for key, v in zip(("obs", "rew", "term", "trunc"), (obs, r, te, tr), strict=True):
            rec[key].append(v)
    for i in range(n):
        for key in rec:
            got = np.array([x[i] for x in rec[key]])
            assert np.array_equal(got, singles[i][key]), (i, key)
    # the episodes ended for the documented reasons: success twice (envs 0, 1), truncation (2)
    term = np.array(rec["term"])
    trunc = np.array(rec["trunc"])
    assert term[:, 0].sum() == 2 and term[:, 1].sum() >= 1 and not trunc[:, :2].any()
    assert trunc[:, 2].sum() == 2 and not term[:, 2].any()


def test_parallel_kernel_matches_serial():
    a = CraneLiftVectorEnv(num_envs=4, parallel=False)
    b = CraneLiftVectorEnv(num_envs=4, parallel=True)
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    act = np.linspace(-1, 1, 4).reshape(4, 1)
    for _ in range(5):
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
    assert np.array_equal(oa, ob) and np.array_equal(ra, rb)


def test_gymnasium_vector_wrappers():
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    envs = RecordEpisodeStatistics(gym.make_vec(ENV_ID, num_envs=2, max_episode_steps=4))
    envs.reset(seed=0)
    for _ in range(4):
        *_, infos = envs.step(np.zeros((2, 1), dtype=np.float32))
    assert list(infos["episode"]["l"]) == [4, 4]
    total = infos["episode"]["r"]
    assert total == pytest.approx([-0.04, -0.04], abs=0.05)


def test_full_fidelity_vector_env_lifts_every_box():
    """The full model (inertial sheaves: the exponential step, its classical redo steps) in the
    threaded batch kernel: eight full-speed lifts from the default distribution all succeed,
    none fails, every observation is finite, and the threaded and serial kernels agree bit for
    bit."""
    def episode(parallel):
        envs = CraneLiftVectorEnv(num_envs=8, fidelity="full")
        envs.task._kernel = batch_advance_parallel if parallel else batch_advance
        obs, _ = envs.reset(seed=3)
        done = np.zeros(8, bool)
        success = np.zeros(8, bool)
        trace = [obs]
        for _ in range(300):
            obs, _, term, trunc, infos = envs.step(np.ones((8, 1), np.float32))
            assert np.isfinite(obs).all()
            new = (term | trunc) & ~done
            success |= new & infos["is_success"]
            assert not (new & (infos["failure"] != 0)).any(), infos["failure"][new]
            done |= new
            trace.append(obs)
            if done.all():
                break
        envs.close()
        return done, success, np.array(trace)

    done, success, par = episode(True)
    assert done.all() and success.all()
    _, _, ser = episode(False)
    assert np.array_equal(par, ser)
