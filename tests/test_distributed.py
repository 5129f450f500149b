"""Scale-out on Ray (crane_env/distributed.py, issue 16): ``evaluate``, ``tune`` and ``plan``
with ``--ray`` write the same files, byte for byte, as the local commands; a fresh worker
loads the kernels from the numba cache that the warm-up filled; ``crane-env sweep`` runs its
trials as real SB3 runs with their own run directories; without Ray, ``--ray`` exits 2 with
the install hint.

One local cluster (2 CPUs, a 200 MB object store) for the module: ``ray.init`` costs seconds.
The only run-specific figures (wall times) are kept out of the compared files: ``tune`` and
``plan`` write them to ``OUT/timing.json``, the one file not compared.
"""

from __future__ import annotations

import csv
import sys
import uuid
from pathlib import Path

import pytest
import yaml
from conftest import TINY_PPO

from crane_env import distributed
from crane_env.cli import main
from crane_env.errors import ConfigError


def _files(d: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in sorted(d.iterdir()) if f.is_file()}


# ------------------------------------------------------------------ without Ray (no cluster)
@pytest.mark.parametrize("argv", [
    ["evaluate", "--policy", "full_speed", "--n", "1", "--ray"],
    ["tune", "--n-train", "1", "--popsize", "2", "--generations", "1", "--ray"],
    ["tune-v1", "--n-train", "1", "--popsize", "2", "--generations", "1", "--ray"],
    ["plan", "--n", "1", "--ray"],
    ["evaluate", "--policy", "full_speed", "--n", "1", "--address", "127.0.0.1:6379"],
    ["sweep", "--algo", "ppo", "--param", "hyperparams.gamma=uniform:0.9:0.99"],
])
def test_without_ray_the_ray_commands_exit_2_with_the_install_hint(argv, tmp_path,
                                                                   monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "Ray is not installed" in err and "pip install 'crane_env[dist]'" in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_bad_ray_arguments_are_refused_before_any_work(tmp_path, capsys):
    assert main(["evaluate", "--policy", "full_speed", "--n", "1", "--ray", "--chunk", "65",
                 "--out", str(tmp_path)]) == 2
    assert "--chunk: 65: 1 to 64 lifts per Ray task" in capsys.readouterr().err
    assert main(["evaluate", "--policy", "full_speed", "--n", "1", "--ray", "--num-cpus", "0",
                 "--out", str(tmp_path)]) == 2
    assert "--num-cpus: 0: at least 1 CPU" in capsys.readouterr().err


def test_plan_refuses_bad_settings_and_a_used_directory(tmp_path, capsys):
    for argv, words in ((["--candidates", "0"], "--candidates: Planner.candidates must be a "
                                                "positive integer"),
                        (["--replan", "5"], "--replan: Planner.replan (5.0) must not exceed"),
                        (["--base", "nope"], "--base: "), (["--n", "0"], "--n: 0")):
        assert main(["plan", *argv, "--out", str(tmp_path / "p")]) == 2
        assert words in capsys.readouterr().err
    (tmp_path / "p").mkdir(exist_ok=True)
    (tmp_path / "p" / "episodes.csv").write_text("earlier\n")
    assert main(["plan", "--n", "1", "--out", str(tmp_path / "p")]) == 2
    assert "exists; choose a new directory" in capsys.readouterr().err
    assert (tmp_path / "p" / "episodes.csv").read_text() == "earlier\n"


def test_an_address_where_nothing_answers_is_refused_at_once():
    import socket

    with socket.socket() as s:  # a free loopback port, closed again: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ConfigError, match=f"--address: nothing answers at 127.0.0.1:{port}"):
        distributed._check_reachable(f"127.0.0.1:{port}")  # connect() does this before ray.init
    with pytest.raises(ConfigError, match="expected HOST:PORT"):
        distributed._check_reachable("headnode")
    distributed._check_reachable("auto")  # left to Ray


def test_sweep_parameters_are_parsed_and_checked():
    from agents.sweep import parse_param, parse_params

    assert parse_param("hyperparams.learning_rate=loguniform:1e-4:1e-3") == (
        "hyperparams.learning_rate", ("loguniform", 1e-4, 1e-3))
    assert parse_param("hyperparams.n_epochs=int:2:10") == ("hyperparams.n_epochs",
                                                            ("int", 2, 10))
    assert parse_param("hyperparams.policy_kwargs.net_arch=choice:[64,64],[8,8]")[1] == (
        "choice", [[64, 64], [8, 8]])
    for bad, words in (("lr", "expected KEY=DIST"), ("a=normal:0:1", "allowed: uniform"),
                       ("a=uniform:1:1", "LOW < HIGH"), ("a=loguniform:0:1", "LOW > 0"),
                       ("a=int:1.5:3", "integers"), ("a=choice:1", "at least two")):
        with pytest.raises(ConfigError, match=words):
            parse_param(bad)
    with pytest.raises(ConfigError, match="given twice"):
        parse_params(["a=uniform:0:1", "a=uniform:0:2"])


def test_the_runtime_env_gives_one_thread_and_the_cache_dir(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    env = distributed.runtime_env()["env_vars"]
    assert env["NUMBA_NUM_THREADS"] == "1" and "NUMBA_CACHE_DIR" not in env
    assert distributed.runtime_env("/tmp/x")["env_vars"]["NUMBA_CACHE_DIR"] == "/tmp/x"
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/tmp/y")
    assert distributed.runtime_env()["env_vars"]["NUMBA_CACHE_DIR"] == "/tmp/y"


# ------------------------------------------------------------------ on a local cluster
@pytest.fixture(scope="module")
def cluster():
    ray = pytest.importorskip("ray")
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, object_store_memory=int(2e8),
                 runtime_env=distributed.runtime_env(), logging_level="WARNING")
    yield distributed.connect(log=None)  # the warm-up fills the numba cache of the node
    if started:
        ray.shutdown()


def test_a_fresh_worker_loads_the_kernels_from_the_cache(cluster):
    import ray

    assert cluster.cpus == 2 and cluster.nodes == 1 and len(cluster.warm_up) == 1
    warm = cluster.warm_up[0]
    assert warm["numba_threads"] == 1
    # a runtime env of its own: Ray starts a new worker process for it
    env = {"env_vars": {**cluster.runtime_env["env_vars"], "CRANE_ENV_TEST": uuid.uuid4().hex}}
    fresh = ray.get(ray.remote(distributed.compile_kernels).options(
        num_cpus=1, runtime_env=env).remote())
    assert fresh["pid"] != warm["pid"]
    assert fresh["cache_misses"] == 0 and fresh["cache_hits"] == 4  # 4 task kernels, no compile
    assert fresh["cache_dir"] == warm["cache_dir"] and fresh["numba_threads"] == 1


@pytest.mark.parametrize("env, chunk", [("CraneLift-v0", 2), ("CraneLift-v1", 64)])
def test_evaluate_with_ray_writes_the_same_files(cluster, tmp_path, env, chunk):
    base = ["evaluate", "--policy", "full_speed,s_curve", "--n", "5", "--episodes",
            "--no-progress", "--env", env]
    assert main([*base, "--out", str(tmp_path / "local")]) == 0
    assert main([*base, "--out", str(tmp_path / "ray"), "--ray", "--chunk", str(chunk)]) == 0
    local, remote = _files(tmp_path / "local"), _files(tmp_path / "ray")
    assert set(local) == {"evaluation.csv", "evaluation.md", "evaluation.png", "episodes.csv",
                          "episodes.md", "paired.csv", "paired.md"}
    assert remote == local  # every file, byte for byte (the Pareto plot too)
    with open(tmp_path / "ray" / "episodes.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["policy"], r["episode"]) for r in rows] == [
        (p, str(i)) for p in ("full_speed", "s_curve") for i in range(5)]


def test_tune_with_ray_writes_the_same_tuned_json(cluster, tmp_path):
    base = ["tune", "--n-train", "3", "--popsize", "4", "--generations", "2",
            "--n-heldout", "2"]
    assert main([*base, "--out", str(tmp_path / "local")]) == 0
    assert main([*base, "--out", str(tmp_path / "ray"), "--ray"]) == 0
    local, remote = _files(tmp_path / "local"), _files(tmp_path / "ray")
    assert set(local) == {"tuned.json", "tune.png", "timing.json"}
    assert remote["tuned.json"] == local["tuned.json"] and remote["tune.png"] == local["tune.png"]
    data = yaml.safe_load(remote["timing.json"])
    assert data["ray"] is True and data["cluster_cpus"] == 2
    assert "wall_time_s" not in yaml.safe_load(local["tuned.json"])["settings"]


def test_tune_v1_with_ray_writes_the_same_tuned_v1_json(cluster, tmp_path):
    base = ["tune-v1", "--presets", "friction", "--families", "linear_ramp,s_curve",
            "--n-train", "2", "--popsize", "3", "--generations", "2", "--n-heldout", "2"]
    assert main([*base, "--out", str(tmp_path / "local")]) == 0
    assert main([*base, "--out", str(tmp_path / "ray"), "--ray"]) == 0
    local, remote = _files(tmp_path / "local"), _files(tmp_path / "ray")
    assert set(local) == {"tuned_v1.json", "timing.json"}
    assert remote["tuned_v1.json"] == local["tuned_v1.json"]
    assert yaml.safe_load(remote["timing.json"])["ray"] is True
    data = yaml.safe_load(local["tuned_v1.json"])
    assert "wall_time_s" not in data
    assert set(data["presets"]["friction"]["families"]) == {"linear_ramp", "s_curve"}


def test_plan_with_ray_writes_the_same_rows(cluster, tmp_path):
    base = ["plan", "--n", "2", "--candidates", "4", "--iterations", "1", "--horizon", "1",
            "--replan", "1", "--no-progress"]
    assert main([*base, "--out", str(tmp_path / "local")]) == 0
    assert main([*base, "--out", str(tmp_path / "ray"), "--ray"]) == 0
    local, remote = _files(tmp_path / "local"), _files(tmp_path / "ray")
    timing = [yaml.safe_load(d.pop("timing.json")) for d in (local, remote)]
    assert set(local) == {"episodes.csv", "episodes.md", "evaluation.csv", "evaluation.md"}
    assert remote == local
    assert [t["ray"] for t in timing] == [False, True]
    assert [x["episode"] for x in timing[1]["lifts"]] == [0, 1]


def test_a_sweep_of_two_trials_writes_their_run_directories(cluster, tmp_path):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("optuna")
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({"algo": "ppo", **TINY_PPO, "total_timesteps": 512,
                                   "eval": {"num_scenarios": 2, "freq": 256},
                                   "checkpoint": {"freq": 256}}))
    out = tmp_path / "sweep"
    assert main(["sweep", "--algo", "ppo", "--config", str(cfg), "--num-samples", "2",
                 "--param", "hyperparams.learning_rate=loguniform:1e-4:1e-3",
                 "env.reward_weights.friction=uniform:1:10", "--metric",
                 "friction_plus_contact", "--out", str(out), "--quiet", "--ray"]) == 0
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and len({r["trial"] for r in rows}) == 2
    values = [float(r["friction_plus_contact"]) for r in rows]
    assert values == sorted(values)  # the best (lowest) first
    for r in rows:
        assert r["status"] == "completed" and int(r["evaluations"]) == 2
        run = out / r["run_dir"]
        assert run.parent == out / "trials"
        assert (run / "model.zip").is_file() and (run / "best" / "best_model.zip").is_file()
        assert sorted(p.name for p in (run / "checkpoints").glob("rl_model_*_steps.zip")) == [
            "rl_model_256_steps.zip", "rl_model_512_steps.zip"]
        record = yaml.safe_load((run / "config.yaml").read_text())
        assert record["num_timesteps"] == 512
        sampled = record["config"]
        assert float(r["env.reward_weights.friction"]) == pytest.approx(
            sampled["env"]["reward_weights"]["friction"], rel=1e-5)
        assert float(r["hyperparams.learning_rate"]) == pytest.approx(
            sampled["hyperparams"]["learning_rate"], rel=1e-5)
        assert sampled["hyperparams"]["n_steps"] == 64  # the file's own values are kept
    # a sweep never writes into a used directory
    assert main(["sweep", "--algo", "ppo", "--config", str(cfg), "--param",
                 "hyperparams.gamma=uniform:0.9:0.99", "--out", str(out), "--ray"]) == 2


@pytest.mark.slow
def test_every_baseline_on_128_lifts_in_many_tasks_gives_the_same_files(cluster, tmp_path):
    """The issue's check at full size: 7 baselines x 128 lifts, here in 91 tasks of <= 10."""
    base = ["evaluate", "--policy", "all", "--n", "128", "--episodes", "--no-progress"]
    assert main([*base, "--out", str(tmp_path / "local")]) == 0
    assert main([*base, "--out", str(tmp_path / "ray"), "--ray", "--chunk", "10"]) == 0
    assert _files(tmp_path / "ray") == _files(tmp_path / "local")
