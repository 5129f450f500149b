"""Issue 14, real-software hardening: no silent failures, no lost data, clear errors."""

import numpy as np
import pytest

import crane_env
from crane_env import ConfigError, Scenario
from crane_env.cli import main


# ------------------------------------------------------------------ configuration files
def test_duplicate_yaml_keys_are_refused_with_key_and_line(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("name: dup\nmotor:\n  lag_rate: 400.0\n  lag_rate: 300.0\n")
    with pytest.raises(ConfigError, match=r"line 4: duplicate key 'lag_rate' .*line 3"):
        crane_env.load_config(f)
    f.write_text("motor:\n  lag_rate: 400.0\ndrum:\n  mass: 900.0\nmotor:\n  lag_rate: 300.0\n")
    with pytest.raises(ConfigError, match=r"line 5: duplicate key 'motor'"):
        crane_env.load_config(f)


def test_rated_power_was_removed_and_a_file_that_sets_it_is_refused(tmp_path, paper):
    assert not hasattr(paper.motor, "rated_power")
    for name in ("paper", "sts"):
        crane_env.load_config(name)  # the shipped profiles no longer set it
    f = tmp_path / "old.yaml"
    f.write_text("motor:\n  rated_power: 1000.0\n")
    with pytest.raises(ConfigError, match=r"motor.rated_power: was removed: it had no effect"):
        crane_env.load_config(f)


def test_scenario_accepts_numpy_scalars_and_refuses_bools():
    sc = Scenario(cargo_mass=np.float32(3e4), gap_x=np.float64(0.02), gap_y=np.int64(0) + 0.01,
                  com_offset=np.array([0.05, 0.0, 0.0], dtype=np.float64),
                  initial_slack=np.int32(0))
    assert sc.cargo_mass == 30000.0 and type(sc.cargo_mass) is float
    assert sc.com_offset == pytest.approx((0.05, 0.0, 0.0)) and type(sc.com_offset[0]) is float
    assert sc == Scenario(cargo_mass=30000.0, gap_x=0.02, gap_y=0.01, com_offset=(0.05, 0, 0))
    for bad in (np.bool_(True), True, "3e4", np.array([3e4])):
        with pytest.raises(ConfigError, match="scenario.cargo_mass: expected a number"):
            Scenario(cargo_mass=bad)


# ------------------------------------------------------------------ simulate
def test_simulate_early_stop_says_why_and_exits_nonzero(tmp_path, capsys):
    f = tmp_path / "fast_motor.yaml"
    f.write_text("motor:\n  synchronous_speed: 1000\n")
    rc = main(["simulate", "--config", str(f), "--t-end", "8"])
    out, err = capsys.readouterr()
    assert rc == 1
    assert "stopped at 4.6" in out and "of 8 s" in out
    assert "nan" not in out.lower()
    assert "lifting power" in out and "not computed" in out
    assert "stopped early at 4.6" in err and "energy-ledger failure" in err


def test_simulate_complete_run_exits_zero(capsys, tmp_path):
    f = tmp_path / "short.yaml"
    f.write_text("model:\n  sheaves: massless\n  drum_support: rigid\n")
    rc = main(["simulate", "--config", str(f), "--t-end", "1"])
    out, _ = capsys.readouterr()
    assert rc == 0 and "stopped" not in out and ", 1 s in" in out


# ------------------------------------------------------------------ training configs
@pytest.mark.parametrize("text, key, words", [
    ("normalize: {norm_obs: 'no'}", "normalize.norm_obs", "expected true or false, got str"),
    ("checkpoint: {freq: -1}", "checkpoint.freq", "outside the allowed range >= 1"),
    ("eval: {freq: 0}", "eval.freq", "outside the allowed range >= 1"),
    ("env: {num_envs: 0}", "env.num_envs", "outside the allowed range"),
    ("hyperparams: {gamma: 1.5}", "hyperparams.gamma", r"1.5 is outside the allowed range in \(0, 1\]"),
    ("hyperparams: {learning_rate: '3e-4'}", "hyperparams.learning_rate",
     "expected a number .* got str '3e-4'"),
    ("hyperparams: {learning_rate: {schedule: linear, initial: fast}}",
     "hyperparams.learning_rate.initial", "expected a number"),
    ("total_timesteps: 0", "total_timesteps", "outside the allowed range"),
    ("eval: {num_scenarios: 2.5}", "eval.num_scenarios", "expected an integer"),
    ("env: {reward_weights: {friction: high}}", "env.reward_weights.friction", "expected a number"),
    ("tensorboard: 'yes'", "tensorboard", "expected true or false"),
    ("eval: {frequency: 10}", "eval.frequency", "unknown key; allowed: num_scenarios, seed, freq"),
    ("hyperparams: {batch_size: 64}\nhyperparams: {batch_size: 32}", "train config",
     "line 3: duplicate key 'hyperparams'"),
])
def test_training_config_values_are_validated(tmp_path, text, key, words):
    from agents.train import load_train_config

    f = tmp_path / "bad.yaml"
    f.write_text("algo: ppo\n" + text + "\n")
    with pytest.raises(ConfigError, match=words) as exc:
        load_train_config(f, "ppo")
    assert exc.value.key == key
    assert str(f) in str(exc.value)


def test_training_config_integral_floats_become_ints(tmp_path):
    from agents.train import load_train_config

    f = tmp_path / "ok.yaml"
    f.write_text("algo: ppo\ntotal_timesteps: 1e5\nhyperparams: {n_steps: 128.0}\n")
    cfg = load_train_config(f, "ppo")
    assert cfg["total_timesteps"] == 100000 and type(cfg["total_timesteps"]) is int
    assert type(cfg["hyperparams"]["n_steps"]) is int


def test_train_cli_refuses_a_bad_config_with_exit_2(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("algo: ppo\nenv: {num_envs: 0}\n")
    rc = main(["train", "--algo", "ppo", "--config", str(f), "--out", str(tmp_path / "run")])
    assert rc == 2
    assert "env.num_envs" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
