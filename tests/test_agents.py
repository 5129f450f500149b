"""Stable-Baselines3 agents: training, reloading, determinism, resume, and a regression guard on
the committed agents."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from conftest import TINY_PPO  # noqa: E402

from agents import TRAINED_DIR  # noqa: E402
from agents.envs import heldout_scenarios  # noqa: E402
from agents.evaluate import FullSpeed, run_episodes, summarize  # noqa: E402
from agents.policy import SB3Policy  # noqa: E402
from agents.train import build_hyperparams, load_train_config, train  # noqa: E402
from crane_env.errors import ConfigError  # noqa: E402

TINY = TINY_PPO


def tiny_config():
    return load_train_config(None, "ppo", TINY)


def evaluate_run(path, n=3):
    pol = SB3Policy(path)
    eps = run_episodes(pol, heldout_scenarios(n), {"max_episode_steps": 200})
    return pol, [(e["time"], e["wall_friction_energy"], e["is_success"], e["return"])
                 for e in eps]


def test_config_is_plain_yaml():
    import torch.nn as nn

    hp = build_hyperparams("ppo", {"policy_kwargs": {"activation_fn": "relu", "net_arch": [4]},
                                   "learning_rate": {"schedule": "linear", "initial": 1e-3,
                                                     "final": 0.0}})
    assert hp["policy_kwargs"]["activation_fn"] is nn.ReLU
    assert hp["learning_rate"](1.0) == pytest.approx(1e-3)
    assert hp["learning_rate"](0.0) == 0.0
    with pytest.raises(ConfigError, match="activation_fn"):
        build_hyperparams("ppo", {"policy_kwargs": {"activation_fn": "nn.ReLU"}})
    with pytest.raises(ConfigError, match="not an argument"):
        build_hyperparams("ppo", {"buffer_size": 10})
    with pytest.raises(ConfigError, match="unknown env argument"):
        load_train_config(None, "ppo", {"env": {"num_env": 3}})
    for algo in ("ppo", "sac", "td3"):  # the shipped configs are valid
        cfg = load_train_config(TRAINED_DIR.parent.parent / "configs" / "agents" / f"{algo}.yaml",
                                algo)
        build_hyperparams(algo, cfg["hyperparams"])


def test_train_save_load_deterministic(tmp_path):
    a = train(tiny_config(), seed=3, out=tmp_path / "a", verbose=0)
    b = train(tiny_config(), seed=3, out=tmp_path / "b", verbose=0)
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "learning_curve.png"):
        assert (a / name).exists(), name
    import yaml

    rec = yaml.safe_load((a / "config.yaml").read_text())
    assert rec["seed"] == 3 and rec["algo"] == "ppo" and rec["git_revision"]
    assert rec["config"]["env"]["max_episode_steps"] == 200 and rec["num_timesteps"] == 1024
    from agents.train import run_title

    # the learning curve is titled with the run's env (a v1 run once read "CraneLift-v0")
    assert run_title(rec) == "PPO on CraneLift-v0 (seed 3)"
    v1 = {**rec, "config": {**rec["config"], "env": {**rec["config"]["env"],
                                                     "id": "CraneLift-v1"}}}
    assert run_title(v1) == "PPO on CraneLift-v1 (seed 3)"
    pa, ra = evaluate_run(a)
    pa2, ra2 = evaluate_run(a)
    pb, rb = evaluate_run(b)
    assert pa.model.num_timesteps == 1024
    assert ra == ra2  # a saved model evaluates the same every time
    assert ra == rb  # identical seeds train identical agents
    # the policy normalises with the saved statistics: same as VecNormalize.normalize_obs
    with open(a / "vecnormalize.pkl", "rb") as fh:
        vn = pickle.load(fh)
    obs = np.random.default_rng(0).uniform(-1, 1, (5, 25)).astype(np.float32)
    np.testing.assert_allclose(pa.normalize(obs), vn.normalize_obs(obs), rtol=1e-5, atol=1e-5)
    act = pa.act(obs)
    assert act.shape == (5, 1) and act.dtype == np.float32 and np.abs(act).max() <= 1.0


def test_resume_continues_steps_and_normaliser(tmp_path):
    run = train(tiny_config(), seed=1, out=tmp_path / "run", verbose=0)
    ck = run / "checkpoints" / "rl_model_512_steps.zip"
    vn_ck = run / "checkpoints" / "rl_model_vecnormalize_512_steps.pkl"
    assert ck.exists() and vn_ck.exists()
    with open(vn_ck, "rb") as fh:
        count_ck = pickle.load(fh).obs_rms.count
    resumed = train(tiny_config(), seed=1, out=tmp_path / "resumed", total_timesteps=1536,
                    resume=ck, verbose=0)
    pol = SB3Policy(resumed)
    assert pol.model.num_timesteps == 1536  # continued from 512, not restarted at 0
    assert pol.obs_count > count_ck + 1000  # the normaliser kept its statistics and grew
    assert "resumed_from" in (resumed / "config.yaml").read_text()
    assert list(resumed.glob("monitor_from_512*.csv"))


def test_cli_registers_train_without_importing_torch():
    code = ("import sys, argparse, agents.cli as c; p = argparse.ArgumentParser(); "
            "s = p.add_subparsers(); c.add_parser(s); "
            "a = p.parse_args(['train', '--algo', 'sac', '--seed', '2']); "
            "assert a.func and a.seed == 2; "
            "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_committed_agent_reaches_documented_figures(algo):
    run = TRAINED_DIR / algo
    expected_path = run / "expected.json"
    if not (run / "model.zip").exists() or not expected_path.exists():
        pytest.skip(f"no committed {algo} agent in {run} (train it: see docs/agents.md)")
    expected = json.loads(expected_path.read_text())
    n = int(expected["n_scenarios"])
    got = summarize(run_episodes(SB3Policy(run), heldout_scenarios(n)))
    ref = summarize(run_episodes(FullSpeed(), heldout_scenarios(n)))
    exp = expected["agent"]
    assert got["success_rate"] >= exp["success_rate"] - 1.0 / n
    assert got["lift_time"] == pytest.approx(exp["lift_time"], rel=0.03)
    assert got["friction_plus_contact"] == pytest.approx(exp["friction_plus_contact"], rel=0.10)
    # the relation to the full-speed baseline stated in the docs still holds
    assert ref["lift_time"] == pytest.approx(expected["full_speed"]["lift_time"], rel=0.03)
    ratio = got["friction_plus_contact"] / ref["friction_plus_contact"]
    assert ratio == pytest.approx(expected["ratio_friction_plus_contact"], abs=0.05)


def test_demo_section_shows_the_committed_agents_and_records_them(tmp_path, capsys):
    from agents.demo import committed_agents, demo_section

    if not committed_agents():
        pytest.skip("no committed agents")
    demo_section(tmp_path)
    out = capsys.readouterr().out
    assert "tuned" in out and "sac agent" in out and "ppo agent" in out
    assert (tmp_path / "agents.md").read_text().count("\n") >= 4
    rrd = tmp_path / "agents.rrd"
    assert rrd.is_file() and rrd.stat().st_size > 10_000
