"""Run directories are never reused silently; --resume RUN_DIR finds the latest checkpoint;
SIGTERM/SIGINT leave a resumable run; corrupt checkpoints get a clear error."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from conftest import TINY_PPO  # noqa: E402

from agents.train import (  # noqa: E402
    checkpoint_files,
    latest_checkpoint,
    load_train_config,
    train,
)
from crane_env.cli import main  # noqa: E402
from crane_env.errors import ConfigError  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

TINY = TINY_PPO


def tiny(**over):
    return load_train_config(None, "ppo", {**TINY, **over})


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines())


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    return train(tiny(), seed=1, out=tmp_path_factory.mktemp("runs") / "run", verbose=0)


def test_training_into_an_existing_run_is_refused_and_force_moves_it_aside(tmp_path):
    run = train(tiny(total_timesteps=256), seed=0, out=tmp_path / "run", verbose=0)
    monitor = run / "monitor.monitor.csv"
    n = _lines(monitor)
    before = {p.name: p.stat().st_mtime_ns for p in run.iterdir()}
    with pytest.raises(ConfigError, match="never reused silently"):
        train(tiny(total_timesteps=256), seed=0, out=run, verbose=0)
    assert _lines(monitor) == n
    assert {p.name: p.stat().st_mtime_ns for p in run.iterdir()} == before
    train(tiny(total_timesteps=256), seed=0, out=run, verbose=0, force=True)
    aside = tmp_path / "run.replaced-1"
    assert _lines(aside / "monitor.monitor.csv") == n  # the old run is intact beside
    assert not (run / "checkpoints").exists() or not list((run / "checkpoints").glob("*512*"))


def test_train_cli_numbers_default_run_directories(tmp_path, monkeypatch, capsys):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({"algo": "ppo", **TINY, "total_timesteps": 128}))
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        assert main(["train", "--algo", "ppo", "--config", str(cfg), "--quiet"]) == 0
    assert (tmp_path / "runs" / "ppo_seed0" / "model.zip").is_file()
    assert (tmp_path / "runs" / "ppo_seed0_2" / "model.zip").is_file()
    assert main(["train", "--algo", "ppo", "--config", str(cfg), "--quiet", "--out",
                 "runs/ppo_seed0"]) == 2
    assert "--force" in capsys.readouterr().err


def test_resume_run_dir_picks_the_latest_checkpoint_after_kill_9(finished_run, tmp_path):
    import shutil

    run = tmp_path / "killed"
    shutil.copytree(finished_run, run)
    # the final model is the latest state (a tie with the 1024-step checkpoint: model.zip)
    assert latest_checkpoint(run) == run / "model.zip"
    # kill -9 before the final save: no model.zip, the last checkpoint is the state
    (run / "model.zip").unlink()
    (run / "vecnormalize.pkl").unlink()
    (run / "checkpoints" / "rl_model_1024_steps.zip").unlink()
    assert latest_checkpoint(run) == run / "checkpoints" / "rl_model_512_steps.zip"
    monitor = run / "monitor.monitor.csv"
    n = _lines(monitor)
    out = train(tiny(), seed=1, out=run, total_timesteps=1024, resume=run, verbose=0)
    assert out == run
    rec = yaml.safe_load((run / "config.yaml").read_text())
    assert rec["resumed_at_timesteps"] == 512 and rec["num_timesteps"] == 1024
    assert _lines(monitor) == n  # the first part's log is kept
    assert list(run.glob("monitor_from_512*.csv"))


def test_resume_from_the_cli_with_a_run_directory(finished_run, tmp_path, capsys):
    import shutil

    run = tmp_path / "cli"
    shutil.copytree(finished_run, run)
    rc = main(["train", "--algo", "ppo", "--resume", str(run), "--total-timesteps", "1280",
               "--quiet"])
    assert rc == 0, capsys.readouterr().err
    rec = yaml.safe_load((run / "config.yaml").read_text())
    assert rec["resumed_at_timesteps"] == 1024 and rec["num_timesteps"] == 1280


@pytest.mark.parametrize("damage", ["garbage", "truncated"])
def test_a_corrupt_checkpoint_gets_a_clear_error(finished_run, tmp_path, damage, capsys):
    import shutil

    run = tmp_path / "bad"
    shutil.copytree(finished_run, run)
    ck = run / "checkpoints" / "rl_model_512_steps.zip"
    data = ck.read_bytes()
    ck.write_bytes(b"not a zip at all" if damage == "garbage" else data[: len(data) // 2])
    with pytest.raises(ConfigError, match="not a readable SB3 model.*corrupt"):
        checkpoint_files(ck)
    rc = main(["train", "--algo", "ppo", "--resume", str(ck), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "corrupt" in err and "Traceback" not in err


def test_sac_checkpoint_resumes_with_its_replay_buffer(tmp_path):
    cfg = load_train_config(None, "sac", {
        "total_timesteps": 256, "env": {"num_envs": 4, "max_episode_steps": 100},
        "eval": {"num_scenarios": 2, "freq": 100_000},
        "checkpoint": {"freq": 128, "save_replay_buffer": True},
        "hyperparams": {"buffer_size": 2000, "learning_starts": 64, "batch_size": 32,
                        "policy_kwargs": {"net_arch": [8, 8]}},
        "tensorboard": False, "progress_bar": False})
    run = train(cfg, seed=0, out=tmp_path / "sac", verbose=0)
    buffers = sorted((run / "checkpoints").glob("rl_model_replay_buffer_*_steps.pkl"))
    assert [b.name for b in buffers] == ["rl_model_replay_buffer_256_steps.pkl"]  # latest only
    (run / "model.zip").unlink()
    model, vn, rb = checkpoint_files(run)
    assert model.name == "rl_model_256_steps.zip" and vn.exists() and rb == buffers[0]
    train(cfg, seed=0, out=run, total_timesteps=320, resume=run, verbose=0)
    from stable_baselines3 import SAC

    resumed = SAC.load(run / "model.zip")
    resumed.load_replay_buffer(run / "replay_buffer.pkl")
    assert resumed.num_timesteps == 320
    # the 16 new vector steps plus the checkpoint's buffer (63 of the first 64: SB3 calls the
    # callbacks before it stores the step's transition)
    assert resumed.replay_buffer.size() == 63 + 16


def _start_long_run(tmp_path):
    cfg = tmp_path / "long.yaml"
    cfg.write_text(yaml.safe_dump({"algo": "ppo", **TINY, "total_timesteps": 10_000_000,
                                   "checkpoint": {"freq": 256}}))
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "crane_env.cli", "train", "--algo", "ppo",
                             "--config", str(cfg), "--out", str(run), "--quiet"],
                            cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True)
    first = run / "checkpoints" / "rl_model_256_steps.zip"
    while proc.poll() is None and not first.exists():  # ends on its own if training fails
        time.sleep(0.1)
    assert proc.poll() is None, proc.stderr.read()
    return proc, run


@pytest.mark.parametrize("sig", [signal.SIGTERM, pytest.param(signal.SIGINT,
                                                              marks=pytest.mark.slow)])
def test_a_signal_saves_a_resumable_run(tmp_path, sig):
    proc, run = _start_long_run(tmp_path)
    proc.send_signal(sig)
    _, err = proc.communicate()
    assert proc.returncode == 128 + int(sig), err
    assert f"interrupted by {sig.name}" in err and "--resume" in err
    rec = yaml.safe_load((run / "config.yaml").read_text())
    assert rec["interrupted"] is True and rec["num_timesteps"] >= 256
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert checkpoint_files(run)[0] == run / "model.zip"
    assert not list(run.rglob(".*.tmp*"))  # no temporary files left behind


@pytest.mark.slow
def test_after_kill_9_the_last_checkpoint_resumes(tmp_path):
    proc, run = _start_long_run(tmp_path)
    time.sleep(1.0)  # let it write a few more checkpoints
    proc.kill()
    proc.communicate()
    assert not (run / "model.zip").exists()
    model, vn, _ = checkpoint_files(run)
    steps = max(int(p.stem.split("_")[2]) for p in (run / "checkpoints").glob("rl_model_*_steps.zip"))
    assert model == run / "checkpoints" / f"rl_model_{steps}_steps.zip" and vn.exists()
    rc = main(["train", "--algo", "ppo", "--resume", str(run), "--total-timesteps",
               str(steps + 256), "--quiet"])
    assert rc == 0
    rec = yaml.safe_load((run / "config.yaml").read_text())
    assert rec["resumed_at_timesteps"] == steps and rec["num_timesteps"] == steps + 256
