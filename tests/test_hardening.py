"""Issue 14, real-software hardening: no silent failures, no lost data, clear errors."""

import numpy as np
import pytest
from conftest import V0_OUT_OF_DATE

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


def _period_config(tmp_path, period):
    f = tmp_path / f"period_{period:g}.yaml"
    f.write_text(f"numerics:\n  control_period: {period}\n")
    return crane_env.load_config(f)


@pytest.mark.filterwarnings(f"ignore:{V0_OUT_OF_DATE}")  # v1 exists (Gymnasium says so)
@pytest.mark.parametrize("env_id", ["CraneLift-v0", "CraneLift-v1"])
def test_envs_use_the_configs_control_period(tmp_path, env_id):
    import gymnasium as gym

    from crane_env.envs.sb3 import CraneLiftSB3VecEnv, CraneLiftV1SB3VecEnv

    cfg = _period_config(tmp_path, 0.2)
    env = gym.make(env_id, config=cfg).unwrapped
    assert env.task.control_period == 0.2 and env.metadata["render_fps"] == 5.0
    env.reset(seed=0)
    env.step(np.array([0.3], dtype=np.float32))
    assert env.task.t[0] == pytest.approx(0.2)
    venv = gym.make_vec(env_id, num_envs=2, config=cfg)
    assert venv.task.control_period == 0.2
    assert venv.task.time_limit == pytest.approx(400 * 0.2)  # max_episode_steps x period
    sb3_class = CraneLiftSB3VecEnv if env_id.endswith("v0") else CraneLiftV1SB3VecEnv
    sb3 = sb3_class(num_envs=2, config=cfg)
    assert sb3.task.control_period == 0.2 and sb3.task.time_limit == pytest.approx(80.0)
    # the shipped profiles leave it at 0: the environments' own default, 0.1 s
    assert gym.make(env_id).unwrapped.task.control_period == 0.1
    assert gym.make(env_id, control_period=0.05).unwrapped.task.control_period == 0.05
    # the same value twice is fine; a contradiction names both and is refused
    assert gym.make(env_id, config=cfg, control_period=0.2).unwrapped.task.control_period == 0.2
    with pytest.raises(ValueError, match=r"control_period=0.1 s contradicts the config's "
                                         r"numerics.control_period 0.2 s"):
        gym.make(env_id, config=cfg, control_period=0.1)
    with pytest.raises(ValueError, match="contradicts"):
        gym.make_vec(env_id, num_envs=2, config=cfg, control_period=0.1)
    with pytest.raises(ValueError, match="contradicts"):
        sb3_class(num_envs=2, config=cfg, control_period=0.1)
    # a config for the next reset may not change a task's period
    with pytest.raises(ValueError, match="contradicts"):
        gym.make(env_id).unwrapped.task.set_config(cfg)


def test_simulate_samples_its_controller_at_the_configs_period(tmp_path):
    from crane_env.simulation import SIMULATE_CONTROL_PERIOD, simulate_control_period

    calls = []

    def reference(t):
        calls.append(t)
        return 0.3

    assert crane_env.load_config("paper").numerics.control_period == 0.0
    assert simulate_control_period(crane_env.load_config("paper")) == SIMULATE_CONTROL_PERIOD
    for period, expected in ((0.0, 0.05), (0.2, 0.2)):
        calls.clear()
        cfg = _period_config(tmp_path, period)
        crane_env.simulate(cfg, speed_reference=reference, t_end=1.0)
        assert np.diff(calls) == pytest.approx(np.full(len(calls) - 1, expected))
    with pytest.raises(ConfigError, match=r"numerics.control_period: 5e-05 s: must be 0"):
        _period_config(tmp_path, 5e-5)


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


# ------------------------------------------------------------------ atomic outputs
def test_atomic_path_keeps_the_old_file_when_the_writer_fails(tmp_path):
    from crane_env.io import atomic_path, atomic_write_text

    f = tmp_path / "out.csv"
    atomic_write_text(f, "old\n")
    with pytest.raises(RuntimeError), atomic_path(f) as tmp:
        tmp.write_text("half a fi")
        raise RuntimeError("the writer died")
    assert f.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # no temporary left


def test_concurrent_atomic_writers_leave_one_whole_file(tmp_path):
    import threading

    from crane_env.io import atomic_write_bytes

    f = tmp_path / "same.bin"
    payloads = [bytes([i]) * (200_000 + 1000 * i) for i in range(8)]
    threads = [threading.Thread(target=atomic_write_bytes, args=(f, b)) for b in payloads]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert f.read_bytes() in payloads
    assert [p.name for p in tmp_path.iterdir()] == ["same.bin"]


def test_check_writable_names_the_option(tmp_path):
    from crane_env.io import check_writable

    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ConfigError, match="--out: .*file/sub"):
        check_writable(blocker / "sub")
    with pytest.raises(ConfigError, match="exists and is not a directory"):
        check_writable(blocker)


# ------------------------------------------------------------------ evaluate and tune
@pytest.mark.parametrize("n", ["0", "-1"])
def test_evaluate_refuses_an_empty_evaluation_and_keeps_earlier_results(tmp_path, capsys, n):
    (tmp_path / "evaluation.csv").write_text("earlier results\n")
    rc = main(["evaluate", "--policy", "full_speed", "--n", n, "--out", str(tmp_path),
               "--no-progress"])
    assert rc == 2
    assert "--n" in capsys.readouterr().err
    assert (tmp_path / "evaluation.csv").read_text() == "earlier results\n"


def test_evaluate_checks_the_output_directory_first(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc = main(["evaluate", "--policy", "full_speed", "--n", "1", "--out", str(blocker / "o"),
               "--no-progress"])
    assert rc == 2 and "cannot write" in capsys.readouterr().err


def test_evaluate_writes_complete_tables(tmp_path, capsys):
    rc = main(["evaluate", "--policy", "full_speed", "--scenarios", "table3", "--n", "1",
               "--out", str(tmp_path), "--episodes", "--no-progress"])
    assert rc == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["episodes.csv", "episodes.md", "evaluation.csv", "evaluation.md",
                     "evaluation.png"]  # the table and its Pareto plot
    assert (tmp_path / "evaluation.csv").read_text().count("\n") == 2


def test_evaluate_refuses_an_agent_without_its_normaliser(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    import shutil

    from agents import TRAINED_DIR

    agent = tmp_path / "ppo_copy"
    shutil.copytree(TRAINED_DIR / "ppo", agent)
    (agent / "vecnormalize.pkl").unlink()
    args = ["evaluate", "--policy", str(agent), "--scenarios", "table3", "--n", "1",
            "--out", str(tmp_path / "o"), "--no-progress"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "vecnormalize.pkl are missing" in err and "--no-normalize" in err
    assert not (tmp_path / "o" / "evaluation.csv").exists()
    assert main(args + ["--no-normalize"]) == 0
    assert (tmp_path / "o" / "evaluation.csv").is_file()


def test_evaluate_gives_a_corrupt_agent_a_clear_error(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    import shutil

    from agents import TRAINED_DIR

    agent = tmp_path / "broken"
    shutil.copytree(TRAINED_DIR / "ppo", agent)
    (agent / "model.zip").write_bytes(b"PK\x03\x04 truncated")
    rc = main(["evaluate", "--policy", str(agent), "--n", "1", "--out", str(tmp_path / "o"),
               "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot load" in err and "corrupt" in err


TINY_TUNE = ["--n-train", "2", "--popsize", "2", "--generations", "1", "--n-heldout", "0"]


def test_tune_never_touches_the_shipped_file_by_default(tmp_path, monkeypatch, capsys):
    from baselines.profiles import TUNED_PATH

    shipped = TUNED_PATH.read_bytes()
    monkeypatch.chdir(tmp_path)
    assert main(["tune", *TINY_TUNE]) == 0
    assert main(["tune", *TINY_TUNE]) == 0
    assert TUNED_PATH.read_bytes() == shipped
    import json

    for d in ("seed0", "seed0_2"):
        data = json.loads((tmp_path / "runs" / "tune" / d / "tuned.json").read_text())
        assert data["settings"]["generations"] == 1 and data["objective"]["heldout"] is None
        assert sorted(p.name for p in (tmp_path / "runs" / "tune" / d).iterdir()) == [
            "timing.json", "tune.png", "tuned.json"]  # the result, its plot, the wall time
    assert main(["tune", *TINY_TUNE, "--out", "runs/tune/seed0"]) == 2
    assert "exists" in capsys.readouterr().err


def test_tune_update_shipped_keeps_a_backup(tmp_path, monkeypatch):
    import baselines.profiles as bp

    fake = tmp_path / "pkg" / "tuned.json"
    fake.parent.mkdir()
    fake.write_text('{"params": {}, "old": true}\n')
    monkeypatch.setattr(bp, "TUNED_PATH", fake)
    monkeypatch.chdir(tmp_path)
    assert main(["tune", *TINY_TUNE, "--update-shipped"]) == 0
    assert (fake.with_name("tuned.json.bak-1")).read_text() == '{"params": {}, "old": true}\n'
    assert fake.read_text() == (tmp_path / "runs" / "tune" / "seed0" / "tuned.json").read_text()


# ------------------------------------------------------------------ recordings
def _roots(path):
    from rerun.chunk import RrdReader

    return {ch.entity_path.split("/")[1] for ch in RrdReader(path).stream().to_chunks()
            if not ch.is_static}


def test_record_accepts_the_policy_specs_of_evaluate(tmp_path, capsys):
    pytest.importorskip("rerun")
    pytest.importorskip("stable_baselines3")
    from agents import TRAINED_DIR

    out = tmp_path / "specs.rrd"
    rc = main(["record", "--policy", "tuned", "--policy", "ppo", "--policy",
               f"mine={TRAINED_DIR / 'sac'}", "--fast", "--t-end", "1", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert _roots(out) == {"tuned", "ppo", "mine"}
    out_env = tmp_path / "env.rrd"
    rc = main(["record", "--env", "--policy", "tuned", "--policy", "ppo", "--max-steps", "5",
               "--out", str(out_env)])
    assert rc == 0 and _roots(out_env) == {"tuned", "ppo"}
    out_all = tmp_path / "all.rrd"
    assert main(["record", "--policy", "full_speed,tuned", "--fast", "--t-end", "0.5",
                 "--out", str(out_all)]) == 0
    assert _roots(out_all) == {"full_speed", "tuned"}
    assert main(["record", "--policy", "no_such_policy", "--out", str(tmp_path / "x.rrd")]) == 2
    err = capsys.readouterr().err
    assert "no_such_policy" in err and "baseline" in err and "Traceback" not in err


def test_two_concurrent_recordings_to_one_path_leave_one_whole_recording(tmp_path):
    pytest.importorskip("rerun")
    import subprocess
    import sys
    import threading

    import crane_env.recording as R

    cfg = crane_env.load_config("paper").replace(
        model={"sheaves": "massless", "drum_support": "rigid"})
    trajs = {name: crane_env.simulate(cfg, Scenario(), speed, t_end=t)
             for name, speed, t in (("long", 1.0, 2.0), ("short", 0.5, 0.5))}
    path = tmp_path / "same.rrd"
    threads = [threading.Thread(target=R.record_trajectory, args=(tr, path), kwargs={"name": n})
               for n, tr in trajs.items()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert _roots(path) in ({"long"}, {"short"})  # one recording, not one plus trailing bytes
    res = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["same.rrd"]


def test_a_failed_recording_never_replaces_an_earlier_one(tmp_path, monkeypatch):
    pytest.importorskip("rerun")
    import crane_env.recording as R

    cfg = crane_env.load_config("paper").replace(
        model={"sheaves": "massless", "drum_support": "rigid"})
    tr = crane_env.simulate(cfg, Scenario(), 1.0, t_end=0.5)
    path = R.record_trajectory(tr, tmp_path / "lift.rrd")
    good = path.read_bytes()

    def boom(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(R, "_log_temporal_scene", boom)
    with pytest.raises(RuntimeError):
        R.record_trajectory(tr, path)
    assert path.read_bytes() == good
    assert (tmp_path / "lift.partial.rrd").is_file()


@pytest.mark.parametrize("damage", ["text", "truncated", "missing"])
def test_view_refuses_a_corrupt_or_foreign_file_clearly(tmp_path, capsys, damage):
    pytest.importorskip("rerun")
    import crane_env.recording as R

    cfg = crane_env.load_config("paper").replace(
        model={"sheaves": "massless", "drum_support": "rigid"})
    good = R.record_trajectory(crane_env.simulate(cfg, Scenario(), 1.0, t_end=0.5),
                               tmp_path / "good.rrd")
    bad = tmp_path / "bad.rrd"
    if damage == "text":
        bad.write_text("name: not a recording\n")
    elif damage == "truncated":
        data = good.read_bytes()
        bad.write_bytes(data[: len(data) // 2])
    rc = main(["view", str(bad)])
    err = capsys.readouterr().err
    assert rc == 1 and "Traceback" not in err
    words = {"text": "is not a rerun recording", "truncated": "is incomplete",
             "missing": "no recording at"}[damage]
    assert words in err
    assert R.check_recording(good) == good


@pytest.mark.parametrize("command", [
    ["tune", "--n-train", "2", "--popsize", "2", "--generations", "1", "--out", "{blocked}"],
    ["record", "--fast", "--t-end", "0.5", "--out", "{blocked}/x.rrd"],
    ["reproduce", "--quick", "--out", "{blocked}"],
    ["demo", "--out", "{blocked}"],
])
def test_unwritable_output_is_refused_before_the_work(tmp_path, capsys, command):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    args = [a.replace("{blocked}", str(blocker / "sub")) for a in command]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and str(blocker) in err


@pytest.mark.parametrize("command, words", [
    (["evaluate", "--policy", "full_speed", "--seed", "-1", "--out", "{tmp}"], "--seed"),
    (["tune", "--seed", "-3", "--out", "{tmp}/t"], "--seed"),
    (["train", "--algo", "ppo", "--seed", "-1", "--out", "{tmp}/r"], "--seed"),
    (["train", "--algo", "ppo", "--total-timesteps", "0", "--out", "{tmp}/r"],
     "--total-timesteps"),
    (["record", "--t-end", "-1", "--out", "{tmp}/x.rrd"], "--t-end"),
    (["record", "--env", "--max-steps", "0", "--out", "{tmp}/x.rrd"], "--max-steps"),
    (["record", "--scenario", "{cargo_mass: 3e4", "--out", "{tmp}/x.rrd"],
     "--scenario: .* neither a file nor JSON"),
    (["record", "--scenario", "[1, 2]", "--out", "{tmp}/x.rrd"], "expected a mapping"),
    (["simulate", "--t-end", "0"], "--t-end"),
])
def test_bad_command_line_values_are_named(tmp_path, capsys, command, words):
    import re

    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert re.search(words, err) and "Traceback" not in err


def test_a_scenario_file_with_a_duplicate_key_is_refused(tmp_path, capsys):
    f = tmp_path / "sc.yaml"
    f.write_text("cargo_mass: 30000\ncargo_mass: 20000\n")
    assert main(["record", "--scenario", str(f), "--out", str(tmp_path / "x.rrd")]) == 2
    assert "duplicate key 'cargo_mass'" in capsys.readouterr().err


def test_package_code_writes_files_only_through_temporary_paths():
    """A guard on the principle: every direct write in the packages goes to a temporary path
    (crane_env.io) that is renamed over the target. baselines/evaluate.py's write_table is the
    one exception; its callers write into crane_env.io.atomic_dir."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    writes = re.compile(r"\.(write_text|write_bytes)\(|savefig\(|np\.save|\.save\(|"
                        r"\.save_replay_buffer\(|open\([^)]*['\"][wa]")
    skip = {"crane_env/io.py", "baselines/evaluate.py"}
    bad = []
    for pkg in ("crane_env", "baselines", "agents"):
        for f in (root / pkg).rglob("*.py"):
            rel = f.relative_to(root).as_posix()
            if rel in skip or rel.startswith(("crane_env/envs/", "crane_env/kernel/")):
                continue
            for i, line in enumerate(f.read_text().splitlines(), 1):
                if writes.search(line) and "tmp" not in line:
                    bad.append(f"{rel}:{i}: {line.strip()}")
    assert not bad, "\n".join(bad)


def test_every_physics_parameter_is_read_by_the_model(tmp_path):
    """A parameter that has no effect is a defect: each field of each parameter group is read
    somewhere outside crane_env/params.py (packing, simulation, the kernel's inputs...)."""
    import dataclasses
    import re
    from pathlib import Path

    from crane_env.params import GROUPS, REMOVED_KEYS

    root = Path(__file__).resolve().parent.parent / "crane_env"
    src = "\n".join(p.read_text() for p in root.rglob("*.py") if p.name != "params.py")
    unused = [f"{sec}.{f.name}" for sec, cls in GROUPS.items() for f in dataclasses.fields(cls)
              if not re.search(rf"\.{f.name}\b|['\"]{f.name}['\"]", src)]
    assert not unused, unused
    for key in REMOVED_KEYS:  # removed keys are refused with the reason
        sec, name = key.split(".")
        f = tmp_path / f"{name}.yaml"
        f.write_text(f"{sec}:\n  {name}: 1.0\n")
        with pytest.raises(ConfigError, match=rf"{key}: was removed: "):
            crane_env.load_config(f)


def test_cli_reports_os_errors_and_interrupts_without_a_traceback(monkeypatch, capsys):
    import crane_env.cli as cli

    def full_disk(args):
        raise OSError(28, "No space left on device")

    def interrupted(args):
        raise KeyboardInterrupt

    for fn, rc, words in ((full_disk, 1, "No space left"), (interrupted, 130, "interrupted")):
        monkeypatch.setattr(cli, "_simulate", fn)
        assert cli.main(["simulate"]) == rc
        assert words in capsys.readouterr().err


def test_reproduce_never_replaces_a_report_by_default(tmp_path, capsys):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "reproduction.md").write_text("an earlier report\n")
    assert main(["reproduce", "--out", str(out), "--quick"]) == 2
    assert "already holds a report" in capsys.readouterr().err
    assert (out / "reproduction.md").read_text() == "an earlier report\n"
    assert main(["reproduce", "--out", str(out), "--quick", "--force"]) == 0
    assert (out / "reproduction.md").read_text().startswith("# Reproduction")
