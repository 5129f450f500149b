"""sb3-contrib's RecurrentPPO as a training algorithm: its memory in training and in the
harness is the same (one LSTM state per env, restarted at each lift)."""


import numpy as np
import pytest

from baselines.scenario_sets import get_scenario_set
from crane_env.errors import ConfigError


@pytest.fixture(scope="module")
def recurrent_run(tmp_path_factory):
    from conftest import tiny_v1_ppo

    from agents.train import load_train_config, train

    cfg = tiny_v1_ppo(policy="MlpLstmPolicy")
    cfg["hyperparams"]["policy_kwargs"]["lstm_hidden_size"] = 8
    return train(load_train_config(None, "recurrent_ppo", cfg), seed=1,
                 out=tmp_path_factory.mktemp("rppo") / "run", verbose=0)


def test_recurrent_agent_acts_with_the_memory_it_was_trained_with(recurrent_run):
    """SB3Policy feeds the LSTM as SB3 does over a VecNormalize'd residual env (state carried
    from step to step, restarted at a new lift), and its memory matters."""
    from conftest import normalised_as_in_training

    from agents.envs import make_fixed_vec_env, wrap_residual
    from agents.policy import SB3Policy
    from baselines.evaluate import evaluate

    pol = SB3Policy(recurrent_run)
    assert pol.recurrent and type(pol.model).__name__ == "RecurrentPPO"
    scen = get_scenario_set("heldout", 2)
    venv = wrap_residual(make_fixed_vec_env(scen, id="CraneLift-v1", reward_preset="friction",
                                            max_episode_steps=200),
                         pol.record["config"]["residual"])
    vn = normalised_as_in_training(recurrent_run, venv, pol, 2)
    state, starts = None, np.ones(2, dtype=bool)
    for _ in range(30):
        raw = vn.get_original_obs()
        ref, state = pol.model.predict(vn.normalize_obs(raw), state=state,
                                       episode_start=starts, deterministic=True)
        ours = pol._recurrent_predict(raw, pol.normalize(raw))
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-6)
        _, _, dones, _ = vn.step(ref)
        starts = dones
    # memory: the same observation after 30 steps is answered otherwise than at a lift's start
    raw = vn.get_original_obs()
    fresh, _ = pol.model.predict(vn.normalize_obs(raw), state=None,
                                 episode_start=np.ones(2, dtype=bool), deterministic=True)
    assert not np.allclose(pol._recurrent_predict(raw, pol.normalize(raw)), fresh, atol=1e-7)
    # a row whose time goes back starts a new lift: its memory restarts
    back = raw.copy()
    back[:, pol._time_index] = 0.0
    again = pol._recurrent_predict(back, pol.normalize(back))
    first, _ = pol.model.predict(pol.normalize(back), state=None,
                                 episode_start=np.ones(2, dtype=bool), deterministic=True)
    np.testing.assert_allclose(again, first, rtol=0, atol=1e-6)
    res = evaluate(str(recurrent_run), scen, env_id="CraneLift-v1", progress=False, name="r")
    assert len(res) == 2 and all(np.isfinite(r["fc_energy"]) for r in res)


def test_recurrent_configs_are_checked():
    from agents.train import build_hyperparams, load_train_config
    from crane_env.config import CONFIG_DIR

    cfg = load_train_config(CONFIG_DIR / "agents" / "recurrent_ppo_v1_friction.yaml",
                            "recurrent_ppo")
    assert cfg["policy"] == "MlpLstmPolicy" and cfg["env"]["reward_preset"] == "friction"
    assert cfg["residual"]["baseline"] == "tuned_v1_friction"
    hp = build_hyperparams("recurrent_ppo", cfg["hyperparams"])
    assert hp["policy_kwargs"]["lstm_hidden_size"] == 64
    with pytest.raises(ConfigError, match="MlpLstmPolicy"):
        load_train_config(None, "recurrent_ppo")  # the default MlpPolicy has no memory
    with pytest.raises(ConfigError, match="MlpPolicy"):
        load_train_config(None, "ppo", {"policy": "MlpLstmPolicy"})


def test_train_command_asks_for_a_recurrent_config(capsys, tmp_path):
    from crane_env.cli import main

    assert main(["train", "--algo", "recurrent_ppo", "--out", str(tmp_path / "r")]) == 2
    assert "pass --config" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
