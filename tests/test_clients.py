"""Third-party RL clients (issue 15): SB3 make_vec_env and PPO over the registered id, video
frames from rgb_array, Gymnasium's autoreset modes against SyncVectorEnv, numeric batch-shaped
infos the same from single, sync, async and native vector envs, SB3 episode records,
sb3-contrib RecurrentPPO, time_fraction from the truncation; rl_zoo3 and torchrl when they are
installed (optional, slow)."""

from __future__ import annotations

import time
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from crane_env.envs import ENV_ID, ENV_ID_V1, register_envs
from crane_env.envs.lift import FAILURES, OBS_NAMES, CraneLiftEnv
from crane_env.envs.lift_v1 import CraneLiftV1Env
from crane_env.envs.sb3 import CraneLiftSB3VecEnv, CraneLiftV1SB3VecEnv
from crane_env.envs.vector import CraneLiftV1VectorEnv, CraneLiftVectorEnv

register_envs()
T = OBS_NAMES.index("time_fraction")
IDS = (ENV_ID, ENV_ID_V1)
pytestmark = pytest.mark.filterwarnings("ignore:.*CraneLift-v0 is out of date")


def _assert_same(a, b, where="info"):
    """Two info dicts equal key for key, value for value and dtype for dtype (recursive)."""
    assert sorted(a) == sorted(b), (where, sorted(set(a) ^ set(b)))
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict):
            _assert_same(x, y, f"{where}[{k!r}]")
        elif k == "final_obs":
            assert x.dtype == y.dtype == object
            for u, v in zip(x, y, strict=True):
                assert (u is None and v is None) or np.array_equal(u, v), where
        else:
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype, (where, k, x.dtype, y)
            assert x.shape == y.shape and np.array_equal(x, y), (where, k, x, y)


def _numeric_leaves(info, where="info"):
    for k, v in info.items():
        if isinstance(v, dict):
            _numeric_leaves(v, f"{where}[{k!r}]")
        elif k != "final_obs":
            assert isinstance(v, np.ndarray) and v.dtype.kind in "biuf", (where, k, v)


# ---------------------------------------------------------------- SB3
@pytest.mark.parametrize("vec_cls", ["dummy", "subproc"])
def test_sb3_make_vec_env(vec_cls):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = DummyVecEnv if vec_cls == "dummy" else SubprocVecEnv
    # a fresh worker process has not imported crane_env: "module:id" makes gymnasium import
    # it (and so register the ids) first
    env_id = ENV_ID if cls is DummyVecEnv else f"crane_env:{ENV_ID}"
    venv = make_vec_env(env_id, n_envs=2, seed=0, vec_env_cls=cls)
    try:
        obs = venv.reset()
        assert obs.shape == (2, len(OBS_NAMES))
        for _ in range(5):
            obs, rew, done, infos = venv.step(np.full((2, 1), 0.5, np.float32))
        assert rew.shape == (2,) and isinstance(infos[0]["failure"], int)
        frames = venv.get_images()  # make_vec_env asks for render_mode="rgb_array"
        assert frames[0].shape == (360, 480, 3) and frames[0].dtype == np.uint8
    finally:
        venv.close()


def test_sb3_ppo_on_the_registered_id():
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", ENV_ID, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [8]}, device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256


def test_sb3_vecenv_episode_records_v0_and_v1():
    from stable_baselines3 import PPO

    for cls in (CraneLiftSB3VecEnv, CraneLiftV1SB3VecEnv):
        venv = cls(num_envs=2, seed=0, max_episode_steps=5)
        venv.reset()
        total = np.zeros(2)
        for k in range(5):
            _, rew, done, infos = venv.step(np.full((2, 1), 0.3, np.float32))
            # the float64 reward of each row: its terms (the infos are the step's, before reset)
            total += [sum(v for k, v in infos[i].items() if k.startswith("reward_"))
                      for i in range(2)]
            assert done.all() == (k == 4)
            assert ("episode" in infos[0]) == (k == 4)
        for i in range(2):
            ep = infos[i]["episode"]
            assert ep["l"] == 5 and ep["r"] == pytest.approx(total[i]) and ep["t"] >= 0.0
        # the next episode's record starts from zero
        for _ in range(5):
            _, _, done, infos = venv.step(np.zeros((2, 1), np.float32))
        assert infos[0]["episode"]["l"] == 5
    # SB3 logs ep_rew_mean from them without a VecMonitor
    model = PPO("MlpPolicy", CraneLiftSB3VecEnv(num_envs=2, seed=0, max_episode_steps=20),
                n_steps=32, batch_size=64, n_epochs=1, policy_kwargs={"net_arch": [8]},
                device="cpu", seed=0)
    model.learn(64)
    assert len(model.ep_info_buffer) >= 2 and all(e["l"] == 20 for e in model.ep_info_buffer)


def test_sb3_vecenv_rgb_array_frames():
    """The frames SB3's VecVideoRecorder records (it needs moviepy, not installed here)."""
    venv = CraneLiftSB3VecEnv(num_envs=2, seed=0, render_mode="rgb_array")
    venv.reset()
    frames = venv.get_images()
    assert len(frames) == 2 and frames[1].shape == (360, 480, 3)
    assert venv.render().ndim == 3  # SB3 tiles the sub-environments' frames
    with pytest.raises(ValueError, match="rgb_array"):
        CraneLiftSB3VecEnv(num_envs=1, render_mode="human")


def test_sb3_contrib_recurrent_ppo():
    sb3_contrib = pytest.importorskip("sb3_contrib")
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=2, seed=0)
    model = sb3_contrib.RecurrentPPO("MlpLstmPolicy", venv, n_steps=64, batch_size=64,
                                     n_epochs=1, seed=0, device="cpu",
                                     policy_kwargs={"net_arch": [8], "lstm_hidden_size": 8})
    model.learn(256)
    assert model.num_timesteps >= 256
    obs = venv.reset()
    action, state = model.predict(obs, state=None, episode_start=np.ones(2, bool))
    assert action.shape == (2, 1) and state is not None


# ---------------------------------------------------------------- render modes
@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_frames_and_metadata(env_id):
    env = gym.make(env_id, render_mode="rgb_array", control_period=0.05)
    assert env.metadata["render_fps"] == pytest.approx(20.0)
    assert env.metadata["render_modes"] == ["rgb_array", "human"]
    env.reset(seed=0)
    frames = []
    for _ in range(20):
        env.step(np.ones(1, np.float32))
        frames.append(env.render())
    start = time.perf_counter()
    for _ in range(10):
        env.render()
    ms = (time.perf_counter() - start) / 10 * 1e3
    print(f"{env_id}: {ms:.2f} ms per rgb_array frame")  # measured, not asserted
    f = frames[-1]
    assert f.shape == (360, 480, 3) and f.dtype == np.uint8 and f.std() > 10
    assert not np.array_equal(frames[0], frames[-1])  # the scene moves


def test_v0_frame_shows_the_container_and_its_contacts():
    from crane_env.envs.render import render_frame
    from crane_env.scenario import Scenario

    env = CraneLiftEnv(render_mode="rgb_array")
    env.reset(seed=0, options={"scenario": Scenario(cargo_mass=3000.0,
                                                    com_offset=(0.15, 0.05, 0.0),
                                                    ship_amplitude=(0.02, 0.02, 0.0))})
    red = 0
    for _ in range(60):
        env.step(np.ones(1, np.float32))
        f = env.render()
        red += int(((f[..., 0] > 200) & (f[..., 1] < 40) & (f[..., 2] < 40)).sum() > 0)
    assert red > 0  # a tilted light box touches the walls: red contact markers
    orange = (f[..., 0] > 200) & (abs(f[..., 1].astype(int) - 120) < 10) & (f[..., 2] < 60)
    assert orange.sum() > 500  # the container
    assert np.array_equal(render_frame(env.task, 0), f)


def test_record_frames_to_a_file(tmp_path):
    """gymnasium's RecordVideo needs moviepy (which would downgrade pillow here): the frames of
    RenderCollection are written as an animated GIF instead; RecordVideo runs when moviepy is
    installed."""
    from PIL import Image

    from crane_env.envs.render import save_animation

    env = gym.wrappers.RenderCollection(gym.make(ENV_ID, render_mode="rgb_array"))
    env.reset(seed=0)
    for _ in range(8):
        env.step(np.ones(1, np.float32))
    frames = env.render()
    assert len(frames) == 9
    out = save_animation(frames, tmp_path / "lift.gif", fps=env.metadata["render_fps"])
    with Image.open(out) as im:
        assert im.n_frames == 9 and im.size == (480, 360)
    assert [p.name for p in tmp_path.iterdir()] == ["lift.gif"]  # no temporary left


def test_record_video_with_moviepy(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(gym.make(ENV_ID, render_mode="rgb_array"), str(tmp_path),
                                   episode_trigger=lambda e: True)
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.ones(1, np.float32))
    env.close()
    assert list(tmp_path.glob("*.mp4"))


@pytest.mark.parametrize("make", [
    lambda: CraneLiftEnv(render_mode="human"),
    lambda: CraneLiftV1Env(render_mode="human"),
    lambda: CraneLiftVectorEnv(2, render_mode="human"),
])
def test_human_mode_warns_once_without_a_display(make, monkeypatch):
    import matplotlib

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    env = make()
    n = getattr(env, "num_envs", None)
    act = np.ones((n, 1), np.float32) if n else np.ones(1, np.float32)
    with pytest.warns(UserWarning, match="no display") as caught:
        env.reset(seed=0)
    assert len([w for w in caught if "render_mode='human'" in str(w.message)]) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            env.step(act)
        assert env.render() is None
    env.close()


@pytest.mark.parametrize("cls", [CraneLiftEnv, CraneLiftV1Env, CraneLiftVectorEnv,
                                 CraneLiftV1VectorEnv])
def test_unknown_render_mode_is_refused_with_the_list(cls):
    with pytest.raises(ValueError, match=r"modes: None, 'rgb_array', 'human'"):
        cls(render_mode="ansi")


def test_vector_env_renders_every_sub_env():
    envs = gym.make_vec(ENV_ID, 3, vectorization_mode="vector_entry_point",
                        render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 3 and all(f.shape == (360, 480, 3) for f in frames)
    assert envs.metadata["render_fps"] == 10.0


# ---------------------------------------------------------------- vector-env conventions
def _pair(env_id, mode, n=3, steps=8):
    kw = {"max_episode_steps": steps}
    sync = gym.make_vec(env_id, n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, **kw)
    native = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, **kw)
    return sync, native


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_autoreset_modes_match_sync_vector_env(env_id, mode):
    sync, native = _pair(env_id, mode)
    assert native.autoreset_mode is mode and native.metadata["autoreset_mode"] is mode
    assert sync.autoreset_mode is mode
    o1, i1 = sync.reset(seed=4)
    o2, i2 = native.reset(seed=4)
    assert np.array_equal(o1, o2)
    _assert_same(i1, i2, "reset")
    rng = np.random.default_rng(0)
    ends = 0
    for k in range(30):
        a = rng.uniform(-0.2, 1.0, size=(3, 1)).astype(np.float32)
        if k == 3:
            a[1] = -1.0
        r1, r2 = sync.step(a), native.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y), k
        _assert_same(r1[4], r2[4], f"step {k}")
        _numeric_leaves(r2[4])
        ends += int((r1[2] | r1[3]).sum())
        if mode is AutoresetMode.SAME_STEP and (r1[2] | r1[3]).any():
            assert "final_obs" in r2[4] and "final_info" in r2[4]
    assert ends >= 6  # the comparison covered autoresets
    sync.close()
    native.close()


def test_autoreset_mode_argument_and_disabled():
    envs = CraneLiftVectorEnv(2, max_episode_steps=2, autoreset_mode="SameStep")
    assert envs.autoreset_mode is AutoresetMode.SAME_STEP
    with pytest.raises(ValueError, match="AutoresetMode.NEXT_STEP"):
        CraneLiftVectorEnv(2, autoreset_mode="sometimes")
    envs = CraneLiftVectorEnv(2, max_episode_steps=2, autoreset_mode=AutoresetMode.DISABLED)
    envs.reset(seed=0)
    z = np.zeros((2, 1), np.float32)
    envs.step(z)
    _, _, _, trunc, _ = envs.step(z)
    assert trunc.all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        envs.step(z)
    obs, info = envs.reset(options={"reset_mask": np.array([True, True])})
    assert (info["time"] == 0.0).all()
    envs.step(z)


@pytest.mark.parametrize("env_id", IDS)
def test_infos_numeric_and_identical_single_sync_async_native(env_id):
    n, steps = 2, 6
    kw = {"max_episode_steps": 4}
    envs = {
        "sync": gym.make_vec(env_id, n, vectorization_mode="sync", **kw),
        "async": gym.make_vec(env_id, n, vectorization_mode="async", **kw),
        "native": gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **kw),
    }
    singles = [gym.make(env_id, **kw) for _ in range(n)]
    acts = np.linspace(0.2, 1.0, steps * n).reshape(steps, n, 1).astype(np.float32)
    out = {}
    try:
        for name, e in envs.items():
            trace = [e.reset(seed=7)[1]]
            for a in acts:
                trace.append(e.step(a)[4])
            out[name] = trace
    finally:
        for e in envs.values():
            e.close()
    for k in range(steps + 1):
        _assert_same(out["sync"][k], out["native"][k], f"sync/native {k}")
        _assert_same(out["async"][k], out["native"][k], f"async/native {k}")
        _numeric_leaves(out["native"][k])
    if env_id == ENV_ID:  # v1's infos have no scenario
        assert out["native"][1]["scenario_com_offset"].shape == (n, 3)
    assert out["native"][1]["failure"].dtype == np.int64
    # single envs (NEXT_STEP by hand): their scalars are the rows of the batch
    for i, env in enumerate(singles):
        info = env.reset(seed=7 + i)[1]
        trace = [info]
        done = False
        for a in acts:
            if done:
                _, info = env.reset()
                done = False
            else:
                _, _, te, tr, info = env.step(a[i])
                done = te or tr
            trace.append(info)
        for k, info in enumerate(trace):
            for key, v in info.items():
                batch = out["native"][k][key]
                if isinstance(v, np.ndarray):  # a scenario's vector field
                    assert v.dtype == batch.dtype and np.array_equal(batch[i], v), (k, key)
                else:
                    assert type(v) in (int, float, bool), (key, type(v))
                    assert batch[i] == v and batch.dtype == np.asarray(v).dtype, (k, key)
    assert FAILURES[0] == ""  # codes index the name table


@pytest.mark.parametrize("env_id", IDS)
def test_time_fraction_follows_the_truncation_everywhere(env_id):
    from crane_env.envs.spec import OBS_INDEX

    T = OBS_NAMES.index("time_fraction") if env_id == ENV_ID else OBS_INDEX["time_fraction"]
    steps = 50
    single = gym.make(env_id, max_episode_steps=steps)
    single.reset(seed=0)
    for _ in range(steps):
        obs, _, term, trunc, _ = single.step(np.zeros(1, np.float32))
    assert trunc and obs[T] == pytest.approx(1.0)
    native = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point",
                          max_episode_steps=steps)
    native.reset(seed=0)
    for _ in range(steps):
        vobs, _, _, vtrunc, _ = native.step(np.zeros((2, 1), np.float32))
    assert vtrunc.all() and vobs[:, T] == pytest.approx(1.0)
    sb3 = (CraneLiftSB3VecEnv if env_id == ENV_ID else CraneLiftV1SB3VecEnv)(
        num_envs=1, seed=0, max_episode_steps=steps)
    sb3.reset()
    for _ in range(steps):
        _, _, done, infos = sb3.step(np.zeros((1, 1), np.float32))
    assert done[0] and infos[0]["terminal_observation"][T] == pytest.approx(1.0)
    assert np.array_equal(obs, vobs[0])  # and the same observation
    # the registered 400 steps, and an explicit time_limit, as before
    default = gym.make(env_id)
    default.reset(seed=0)
    assert default.unwrapped.task.time_limit == pytest.approx(40.0)
    explicit = gym.make(env_id, max_episode_steps=steps, time_limit=10.0)
    explicit.reset(seed=0)
    assert explicit.unwrapped.task.time_limit == 10.0


# ---------------------------------------------------------------- optional clients
@pytest.mark.slow
def test_torchrl_gym_env_num_envs():
    """torchrl's GymEnv(num_envs=4) reads the batched infos (optional: torchrl installed)."""
    torchrl_envs = pytest.importorskip("torchrl.envs")
    # GymEnv(num_envs) steps gymnasium's AsyncVectorEnv: its workers import crane_env through
    # the "module:id" form
    env = torchrl_envs.GymEnv(f"crane_env:{ENV_ID}", num_envs=4)
    td = env.rollout(5)
    assert td.batch_size[0] == 4
    assert tuple(td["next", "scenario_com_offset"].shape) == (4, 5, 3)  # envs, steps, xyz
    assert td["next", "failure"].dtype.is_floating_point is False
    env.close()


@pytest.mark.slow
def test_rl_zoo3_train_a_few_steps(tmp_path):
    """``python -m rl_zoo3.train --algo ppo --env CraneLift-v0 --gym-packages crane_env`` with
    the shipped hyperparameters (optional: rl_zoo3 installed)."""
    pytest.importorskip("rl_zoo3")
    import subprocess
    import sys
    from pathlib import Path

    conf = Path(__file__).resolve().parents[1] / "crane_env" / "configs" / "zoo" / "ppo.yml"
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV_ID,
           "--gym-packages", "crane_env", "--conf-file", str(conf), "-n", "256",
           "--log-folder", str(tmp_path), "--eval-freq", "-1",
           "--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64"]
    subprocess.run(cmd, check=True)
    assert list(tmp_path.rglob("*.zip"))


# ---------------------------------------------------------------- crane-env train / enjoy
def test_train_config_entries_overrides_and_frequencies(monkeypatch, tmp_path):
    import agents.train as T
    from agents import CONFIG_DIR
    from crane_env.cli import build_parser
    from crane_env.errors import ConfigError

    assert T.parse_overrides(["n_steps=128", "learning_rate=3e-4",
                              "policy_kwargs.net_arch=[8, 8]"]) == {
        "n_steps": 128, "learning_rate": 3e-4, "policy_kwargs": {"net_arch": [8, 8]}}
    with pytest.raises(ConfigError, match="key=value"):
        T.parse_overrides(["n_steps"])
    path = CONFIG_DIR / "ppo.yaml"
    base = T.load_train_config(path, "ppo")
    large = T.load_train_config(path, "ppo", entry="CraneLift-v0-large-batch")
    assert base["hyperparams"]["n_steps"] == 256 and large["hyperparams"]["n_steps"] == 1024
    # the variant shares everything else through the anchors
    assert large["env"] == base["env"] and large["residual"] == base["residual"]
    assert large["hyperparams"]["policy_kwargs"] == base["hyperparams"]["policy_kwargs"]
    assert large["eval"]["seed"] == base["eval"]["seed"] and large["eval"]["num_scenarios"] == 64
    with pytest.raises(ConfigError, match="entries: CraneLift-v0, CraneLift-v0-large-batch"):
        T.load_train_config(path, "ppo", entry="CraneLift-v9")
    seen = {}

    def fake_train(cfg, **kw):
        seen["cfg"] = cfg
        return tmp_path

    monkeypatch.setattr(T, "train", fake_train)
    args = build_parser().parse_args(
        ["train", "--algo", "ppo", "--out", str(tmp_path / "run"), "--hyperparams",
         "n_steps=64", "policy_kwargs.net_arch=[8]", "--eval-freq", "1000", "--save-freq",
         "2000", "--quiet"])
    assert args.func(args) == 0
    cfg = seen["cfg"]
    assert cfg["hyperparams"]["n_steps"] == 64 and cfg["hyperparams"]["batch_size"] == 1024
    assert cfg["hyperparams"]["policy_kwargs"]["net_arch"] == [8]
    assert cfg["hyperparams"]["policy_kwargs"]["activation_fn"] == "tanh"
    assert cfg["eval"]["freq"] == 1000 and cfg["eval"]["num_scenarios"] == 32
    assert cfg["checkpoint"]["freq"] == 2000


def test_enjoy_replays_a_saved_agent(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from pathlib import Path

    from PIL import Image

    from crane_env.cli import build_parser

    run = Path(__file__).resolve().parents[1] / "agents" / "trained" / "ppo"
    out = tmp_path / "ppo.gif"
    args = build_parser().parse_args(["enjoy", str(run), "--render", "rgb_array", "--out",
                                      str(out)])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    assert "episode 0: return" in text and "success True" in text
    with Image.open(out) as im:
        assert im.n_frames > 50


# ---------------------------------------------------------------- figures beside the tables
def test_simulate_writes_its_table_and_time_series(tmp_path, capsys):
    from PIL import Image

    from crane_env.cli import main

    assert main(["simulate", "--t-end", "2", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["simulate.md", "simulate.png"]
    assert "lift-off" in (tmp_path / "simulate.md").read_text()
    with Image.open(tmp_path / "simulate.png") as im:
        assert im.size[0] > 300
    assert main(["simulate", "--t-end", "2"]) == 0  # without --out: nothing written


def test_pareto_front():
    from crane_env.figures import pareto_front

    pts = [(15.0, 3.5), (16.0, 3.0), (16.5, 3.2), (17.0, 2.8), (float("nan"), 1.0)]
    assert pareto_front(pts) == [0, 1, 3]
