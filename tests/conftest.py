"""Shared fixtures: the paper profile and its fast variant; the tiny PPO training config."""

import pytest

import crane_env


@pytest.fixture(scope="session")
def paper():
    return crane_env.load_config("paper")


@pytest.fixture(scope="session")
def fast(paper):
    """Massless sheaves, rigid drum support: docs/design.md, "Fidelities"."""
    return paper.replace(model={"sheaves": "massless", "drum_support": "rigid"})


#: a PPO run of 1024 steps in a few seconds (tests/test_agents.py, tests/test_train_runs.py)
TINY_PPO = {
    "total_timesteps": 1024,
    "env": {"num_envs": 4, "max_episode_steps": 200},
    "eval": {"num_scenarios": 2, "freq": 100_000},
    "checkpoint": {"freq": 512},
    "hyperparams": {"n_steps": 64, "batch_size": 128, "n_epochs": 2,
                    "policy_kwargs": {"net_arch": [8, 8], "activation_fn": "tanh"}},
    "initial_action": 0.8,
    "tensorboard": False,
    "progress_bar": False,
}


def tiny_v1_ppo(**changes):
    """:data:`TINY_PPO` on ``CraneLift-v1`` (friction preset, 4 envs of 200 steps), a
    residual of scale 0.3 on ``two_phase`` starting at no correction; ``changes`` replace
    top-level keys."""
    import copy

    cfg = copy.deepcopy(TINY_PPO)
    cfg["env"] = {"id": "CraneLift-v1", "num_envs": 4, "max_episode_steps": 200,
                  "reward_preset": "friction"}
    cfg["residual"] = {"baseline": "two_phase", "scale": 0.3}
    cfg["initial_action"] = 0.0
    cfg.update(changes)
    return cfg


#: the DeprecationWarning Gymnasium gives ``make("CraneLift-v0")`` now that v1 is registered
V0_OUT_OF_DATE = r".*CraneLift-v0 is out of date"


def normalised_as_in_training(run, venv, pol, n):
    """``venv`` wrapped in the run's saved VecNormalize statistics, frozen (no updates, raw
    rewards) and reset, and ``pol`` (the run's SB3Policy) reset for its ``n`` envs with the
    env's observation spec: the pair that checks the policy feeds the model as training did."""
    from stable_baselines3.common.vec_env import VecNormalize

    vn = VecNormalize.load(str(run / "vecnormalize.pkl"), venv)
    vn.training = False
    vn.norm_reward = False
    vn.reset()
    pol.reset(n)
    pol.set_observation_spec(venv.unwrapped.task.observation_spec(0))
    return vn
