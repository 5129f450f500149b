"""Train a Stable-Baselines3 agent (PPO, SAC or TD3; sb3-contrib's RecurrentPPO as
``recurrent_ppo``, with ``policy: MlpLstmPolicy``) on the native SB3 VecEnv of ``CraneLift-v0``
or ``CraneLift-v1``.

A run directory holds::

    config.yaml            the exact config, env arguments, seeds, git revision, versions
    model.zip              the final model
    vecnormalize.pkl       its VecNormalize statistics (observation and reward)
    replay_buffer.pkl      an off-policy model's replay buffer (checkpoint.save_replay_buffer)
    best/                  best_model.zip + vecnormalize.pkl (best mean evaluation reward)
    checkpoints/           rl_model_<N>_steps.zip + rl_model_vecnormalize_<N>_steps.pkl
                           (+ the latest rl_model_replay_buffer_<N>_steps.pkl, off-policy)
    monitor*.csv           training episodes (VecMonitor, with energies and success)
    eval/energies.npz      mean reward + energy figures of every evaluation
    tb/                    TensorBoard logs (when tensorboard is installed)
    learning_curve.png     training and evaluation curves

Configs are plain YAML (see ``configs/agents/*.yaml``): no strings are evaluated; the
activation function is a name looked up in :data:`ACTIVATIONS`, a linear learning-rate
schedule is ``{schedule: linear, initial: 3e-4, final: 0.0}``, action noise is
``{type: normal, sigma: 0.1}``.
"""

from __future__ import annotations

import copy
import datetime as _dt
import importlib.util
import inspect
import os
import subprocess
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.envs import (
    EVAL_SEED,
    TRAIN_SEED,
    env_kwargs,
    episode_metrics,
    load_estimator,
    make_base_policy,
    make_fixed_vec_env,
    make_vec_env,
    scenario_set,
    student_path,
    wrap_agent_inputs,
)
from crane_env.errors import ConfigError
from crane_env.io import atomic_path, atomic_write_text, check_writable, file_sha256

ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU",
               "gelu": "GELU", "silu": "SiLU"}
ALGO_CLASSES = {"ppo": "PPO", "sac": "SAC", "td3": "TD3", "a2c": "A2C", "ddpg": "DDPG",
                "recurrent_ppo": "RecurrentPPO"}
#: the algorithms that sb3-contrib provides (the others are Stable-Baselines3's)
CONTRIB_ALGOS = ("recurrent_ppo",)
#: algorithms whose policy keeps a memory (an LSTM state per env)
RECURRENT_ALGOS = ("recurrent_ppo",)
MONITOR_KEYS = ("is_success", "time", "wall_friction_energy", "wall_contact_energy",
                "motor_energy")

DEFAULTS: dict[str, Any] = {
    "algo": None,
    "policy": "MlpPolicy",
    "total_timesteps": 100_000,
    "torch_threads": 1,
    "env": {"num_envs": 16},
    "normalize": {"norm_obs": True, "norm_reward": True, "clip_obs": 10.0, "clip_reward": 10.0},
    "eval": {"num_scenarios": 32, "seed": EVAL_SEED, "freq": 50_000},
    "checkpoint": {"freq": 100_000, "save_replay_buffer": False},
    "hyperparams": {},
    "initial_action": None,
    "prefill": None,
    "residual": None,
    "frame_stack": None,
    "load_estimate": None,
    "load_estimate_symmetric": False,
    "tensorboard": True,
    "progress_bar": True,
}


# ------------------------------------------------------------------ config
class LinearSchedule:
    """Learning rate falling linearly from ``initial`` to ``final`` (picklable)."""

    def __init__(self, initial: float, final: float = 0.0):
        self.initial = float(initial)
        self.final = float(final)

    def __call__(self, progress_remaining: float) -> float:
        return self.final + (self.initial - self.final) * progress_remaining

    def __repr__(self) -> str:
        return f"LinearSchedule({self.initial}, {self.final})"


def _merge(base: dict, over: Mapping) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict) and k != "hyperparams":
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


#: the entry of a keyed training file that ``crane-env train`` uses unless ``--entry`` says
DEFAULT_ENTRY = "CraneLift-v0"


def config_entries(data: Mapping) -> list[str] | None:
    """The entry names of a keyed training file (rl-zoo style: one config per env id or
    variant, sharing values through YAML anchors), None for a plain config."""
    if data and all(k not in DEFAULTS and isinstance(v, Mapping) for k, v in data.items()):
        return list(data)
    return None


def parse_overrides(items: list[str] | None, what: str = "--hyperparams") -> dict:
    """``key=value`` pairs (dotted keys nest; values are YAML: ``n_steps=128``,
    ``policy_kwargs.net_arch=[64,64]``, ``learning_rate=3e-4``) as a nested dict."""
    import yaml

    out: dict = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(what, f"{item!r}: expected key=value")
        value = yaml.safe_load(text) if text else None
        if isinstance(value, str):  # YAML 1.1 reads 3e-4 as a string: numbers stay numbers
            try:
                value = float(value)
            except ValueError:
                pass
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(what, f"{item!r}: {part} is set to a value and a mapping")
        node[leaf] = value
    return out


def deep_update(base: dict, over: Mapping) -> dict:
    """``base`` updated in place by ``over``, nested mappings merged key by key."""
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            deep_update(base[k], v)
        else:
            base[k] = copy.deepcopy(v)
    return base


def load_train_config(path: str | Path | None = None, algo: str | None = None,
                      overrides: Mapping | None = None, *, entry: str | None = None,
                      hyperparams: Mapping | None = None) -> dict:
    """The training config: :data:`DEFAULTS`, updated by the YAML file at ``path`` (a plain
    config, or a keyed file whose ``entry``, default :data:`DEFAULT_ENTRY`, is used), then by
    ``overrides``, then key by key by ``hyperparams`` (``--hyperparams``, merged into the
    file's); ``algo`` (if given) must agree with the file's."""
    from agents.schema import validate
    from crane_env.config import load_yaml

    cfg = copy.deepcopy(DEFAULTS)
    if path is not None:
        data = load_yaml(path, key="train config") or {}
        if not isinstance(data, Mapping):
            raise ConfigError(str(path), "a training config must be a YAML mapping")
        entries = config_entries(data)
        if entries is not None:
            name = entry or DEFAULT_ENTRY
            if name not in entries:
                raise ConfigError("--entry", f"{name!r} is not an entry of {path}; entries: "
                                             + ", ".join(entries))
            data = data[name]
        elif entry is not None and entry != DEFAULT_ENTRY:
            raise ConfigError("--entry", f"{path} is a plain config without entries")
        unknown = set(data) - set(DEFAULTS)
        if unknown:
            raise ConfigError(sorted(unknown)[0], f"unknown key; allowed: {', '.join(DEFAULTS)} "
                                                  f"(in {path})")
        cfg = _merge(cfg, data)
    if overrides:
        cfg = _merge(cfg, overrides)
    if hyperparams:
        cfg["hyperparams"] = deep_update(dict(cfg.get("hyperparams") or {}), hyperparams)
    cfg = validate(cfg, where=str(path) if path is not None else "")
    if algo is not None:
        if cfg.get("algo") not in (None, algo):
            raise ConfigError("algo", f"--algo {algo} but the config is for {cfg['algo']}")
        cfg["algo"] = algo
    if cfg.get("algo") not in ALGO_CLASSES:
        raise ConfigError("algo", f"expected one of {', '.join(ALGO_CLASSES)}, got "
                                  f"{cfg.get('algo')!r}")
    recurrent = cfg["algo"] in RECURRENT_ALGOS
    if recurrent != ("Lstm" in str(cfg.get("policy"))):
        raise ConfigError("policy", f"{cfg.get('policy')!r} with algo {cfg['algo']}: a "
                                    "recurrent algorithm (recurrent_ppo) takes MlpLstmPolicy, "
                                    "the others a policy without memory (MlpPolicy)")
    if cfg.get("load_estimate_symmetric") and not cfg.get("load_estimate"):
        raise ConfigError("load_estimate_symmetric", "true needs load_estimate (the "
                                                     "estimator whose reading it averages over "
                                                     "the lift's mirror images): set "
                                                     "load_estimate: default, or drop it")
    env_kwargs(cfg["env"])  # validates
    return cfg


def algo_class(algo: str):
    if algo in CONTRIB_ALGOS:
        import sb3_contrib

        return getattr(sb3_contrib, ALGO_CLASSES[algo])
    import stable_baselines3

    return getattr(stable_baselines3, ALGO_CLASSES[algo])


def build_hyperparams(algo: str, hp: Mapping[str, Any], n_actions: int = 1) -> dict[str, Any]:
    """SB3 keyword arguments from the plain-YAML ``hyperparams`` section."""
    import torch.nn as nn

    cls = algo_class(algo)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env",
                                                                   "seed", "tensorboard_log"}
    out: dict[str, Any] = {}
    for key, value in (hp or {}).items():
        if key not in allowed:
            raise ConfigError(f"hyperparams.{key}", f"not an argument of {cls.__name__}; "
                                                    f"allowed: {', '.join(sorted(allowed))}")
        value = copy.deepcopy(value)
        if key == "policy_kwargs":
            value = dict(value or {})
            act = value.get("activation_fn")
            if act is not None:
                if act not in ACTIVATIONS:
                    raise ConfigError("hyperparams.policy_kwargs.activation_fn",
                                      f"expected one of {', '.join(ACTIVATIONS)}, got {act!r}")
                value["activation_fn"] = getattr(nn, ACTIVATIONS[act])
        elif key in ("learning_rate", "clip_range") and isinstance(value, Mapping):
            if value.get("schedule") != "linear":
                raise ConfigError(f"hyperparams.{key}", "a schedule must be "
                                  "{schedule: linear, initial: X, final: Y}")
            value = LinearSchedule(value["initial"], value.get("final", 0.0))
        elif key == "action_noise" and value is not None:
            from stable_baselines3.common.noise import (
                NormalActionNoise,
                OrnsteinUhlenbeckActionNoise,
            )

            kind = value.get("type", "normal")
            sigma = float(value.get("sigma", 0.1)) * np.ones(n_actions)
            mean = np.zeros(n_actions)
            if kind == "normal":
                value = NormalActionNoise(mean, sigma)
            elif kind == "ou":
                value = OrnsteinUhlenbeckActionNoise(mean, sigma)
            else:
                raise ConfigError("hyperparams.action_noise.type",
                                  f"expected 'normal' or 'ou', got {kind!r}")
        elif key == "train_freq" and isinstance(value, list):
            value = (int(value[0]), str(value[1]))
        out[key] = value
    return out


def git_revision(cwd: Path | None = None) -> str:
    """``git rev-parse HEAD`` of the source tree, or ``"unknown"``."""
    try:
        res = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).parent,
                             capture_output=True, text=True, timeout=10, check=True)
        return res.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    return {"stable_baselines3": str(stable_baselines3.__version__),
            "torch": str(torch.__version__),
            "gymnasium": str(gymnasium.__version__), "numpy": str(np.__version__)}


def set_initial_action(model, action: float) -> None:
    """Bias the fresh policy's output layer so that its deterministic action is ``action``
    (in (-1, 1)) for every observation that the first layers map near zero: PPO's Gaussian
    mean directly, SAC's and TD3's pre-tanh output through atanh. A prior for exploration (a
    lift needs a sustained positive speed reference before the box leaves the floor)."""
    import torch

    a = float(np.clip(action, -0.999, 0.999))
    algo = type(model).__name__
    with torch.no_grad():
        if algo in ("PPO", "A2C", "RecurrentPPO"):
            model.policy.action_net.bias.fill_(a)
        elif algo == "SAC":
            model.policy.actor.mu.bias.fill_(float(np.arctanh(a)))
        elif algo in ("TD3", "DDPG"):
            for actor in (model.policy.actor, model.policy.actor_target):
                linears = [m for m in actor.mu if isinstance(m, torch.nn.Linear)]
                linears[-1].bias.fill_(float(np.arctanh(a)))
        else:
            raise ConfigError("initial_action", f"not supported for {algo}")


def prefill_replay_buffer(model, env, steps: int, action: float = 0.9, sigma: float = 0.3,
                          seed: int = 0) -> int:
    """Fill an off-policy model's replay buffer with ``steps`` transitions of a noisy prior
    policy (``clip(action + sigma N(0, 1), -1, 1)``) before learning, instead of SB3's uniform
    random warm-up: uniformly random speed references almost never lift the box off the floor,
    and a critic that has only seen stalled lifts drives the actor to lowering. The transitions
    are stored as SB3 stores its own (original observations and rewards; the VecNormalize
    statistics update); they do not count in ``num_timesteps``. Returns the number stored."""
    rng = np.random.default_rng(seed)
    n = env.num_envs
    env.reset()
    obs = env.get_original_obs().copy()
    stored = 0
    while stored < steps:
        a = np.clip(action + sigma * rng.standard_normal((n, 1)), -1.0, 1.0).astype(np.float32)
        _, _, dones, infos = env.step(a)
        new_obs = env.get_original_obs().copy()
        rewards = env.get_original_reward().copy()
        next_obs = new_obs.copy()
        for i in np.flatnonzero(dones):
            term = infos[i].get("terminal_observation")
            if term is not None:
                next_obs[i] = env.unnormalize_obs(term) if env.norm_obs else term
        model.replay_buffer.add(obs, next_obs, a, rewards, dones, infos)
        obs = new_obs
        stored += n
    return stored


# ------------------------------------------------------------------ saving (atomic)
def save_model(model, path: Path) -> Path:
    """``model.save`` to a temporary file beside ``path``, then renamed over it."""
    with atomic_path(path) as tmp:
        model.save(str(tmp))
    return Path(path)


def save_vecnormalize(venv, path: Path) -> Path:
    """``VecNormalize.save`` atomically."""
    with atomic_path(path) as tmp:
        venv.save(str(tmp))
    return Path(path)


def save_replay_buffer(model, path: Path) -> Path | None:
    """An off-policy model's replay buffer, atomically; None for an on-policy model."""
    if getattr(model, "replay_buffer", None) is None:
        return None
    with atomic_path(path) as tmp:
        model.save_replay_buffer(str(tmp))
    return Path(path)


def save_run_state(model, venv, out: Path, replay_buffer: bool) -> None:
    """The run's resumable state: normaliser (and replay buffer) first, the model last, so
    that a model file always has its companions."""
    if venv is not None:
        save_vecnormalize(venv, out / "vecnormalize.pkl")
    if replay_buffer:
        save_replay_buffer(model, out / "replay_buffer.pkl")
    save_model(model, out / "model.zip")


# ------------------------------------------------------------------ callbacks
def _callbacks_module():
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class SaveBestCallback(BaseCallback):
        """Saves the model and the training VecNormalize as ``best/`` (called on a new best
        evaluation), each file atomically."""

        def __init__(self, directory: Path):
            super().__init__()
            self.directory = Path(directory)

        def _on_step(self) -> bool:
            venv = self.model.get_vec_normalize_env()
            if venv is not None:
                save_vecnormalize(venv, self.directory / "vecnormalize.pkl")
            save_model(self.model, self.directory / "best_model.zip")
            return True

    class CheckpointEvery(BaseCallback):
        """Every ``save_freq`` calls, ``rl_model_<N>_steps.zip`` with its
        ``rl_model_vecnormalize_<N>_steps.pkl`` (and, for an off-policy model with
        ``replay_buffer``, ``rl_model_replay_buffer_<N>_steps.pkl``; only the latest buffer is
        kept, buffers are large). Companions are written before the model, each atomically."""

        def __init__(self, save_freq: int, directory: Path, replay_buffer: bool):
            super().__init__()
            self.save_freq = int(save_freq)
            self.directory = Path(directory)
            self.replay_buffer = bool(replay_buffer)

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                n = self.num_timesteps
                venv = self.model.get_vec_normalize_env()
                if venv is not None:
                    save_vecnormalize(venv, self.directory / f"rl_model_vecnormalize_{n}_steps.pkl")
                if self.replay_buffer:
                    rb = save_replay_buffer(
                        self.model, self.directory / f"rl_model_replay_buffer_{n}_steps.pkl")
                    if rb is not None:
                        for old in self.directory.glob("rl_model_replay_buffer_*_steps.pkl"):
                            if old != rb:
                                old.unlink(missing_ok=True)
                save_model(self.model, self.directory / f"rl_model_{n}_steps.zip")
            return True

    class StopOnSignal(BaseCallback):
        """Ends ``learn`` at the next step once SIGINT or SIGTERM has arrived."""

        def __init__(self, flag: dict):
            super().__init__()
            self.flag = flag

        def _on_step(self) -> bool:
            return self.flag.get("signal") is None

    class EnergyEvalCallback(EvalCallback):
        """EvalCallback that also records the final energies, lift time and success of each
        evaluation episode (logged as ``eval/...`` and saved to ``eval/energies.npz``)."""

        def __init__(self, *args, energy_path: Path | None = None, on_evaluation=None,
                     **kwargs):
            super().__init__(*args, **kwargs)
            self.energy_path = energy_path
            self.on_evaluation = on_evaluation
            self._final_infos: list[dict] = []
            self.history: dict[str, list] = {"timesteps": []}

        def _log_success_callback(self, locals_, globals_) -> None:
            super()._log_success_callback(locals_, globals_)
            if locals_["done"]:
                self._final_infos.append(dict(locals_["info"]))

        def _on_step(self) -> bool:
            evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            if evaluating:
                self._final_infos = []
            cont = super()._on_step()
            if evaluating and self._final_infos:
                m = episode_metrics(self._final_infos)
                self.history["timesteps"].append(self.num_timesteps)
                for k, v in m.items():
                    self.history.setdefault(k, []).append(v)
                    self.logger.record(f"eval/{k}", v)
                self.history.setdefault("mean_reward", []).append(self.last_mean_reward)
                if self.energy_path is not None:
                    with atomic_path(self.energy_path) as tmp:
                        np.savez(tmp, **{k: np.asarray(v) for k, v in self.history.items()})
                if self.verbose >= 1:
                    print(f"  eval: success {m['success_rate']:.2f}, lift {m['lift_time']:.2f} s, "
                          f"friction {m['friction_energy']:.0f} J, contact "
                          f"{m['contact_energy']:.0f} J")
                if self.on_evaluation is not None:
                    self.on_evaluation(int(self.num_timesteps),
                                       {**m, "mean_reward": float(self.last_mean_reward)})
            return cont

    return SaveBestCallback, EnergyEvalCallback, CheckpointEvery, StopOnSignal


# ------------------------------------------------------------------ checkpoints
def _zip_timesteps(path: Path) -> int:
    """``num_timesteps`` stored in an SB3 model zip; ConfigError for a file that is not one."""
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        return int(data["num_timesteps"])
    except Exception as exc:
        raise ConfigError("--resume", f"{path} is not a readable SB3 model ({type(exc).__name__}"
                                      f": {exc}): a corrupt or incomplete file? Give an "
                                      "earlier checkpoint explicitly (--resume "
                                      "RUN/checkpoints/rl_model_<N>_steps.zip)") from None


def _companions(p: Path) -> tuple[Path, Path]:
    stem = p.stem
    if stem.endswith("_steps"):
        prefix, steps, _ = stem.rsplit("_", 2)
        return (p.with_name(f"{prefix}_vecnormalize_{steps}_steps.pkl"),
                p.with_name(f"{prefix}_replay_buffer_{steps}_steps.pkl"))
    if p.name == "best_model.zip":
        return p.with_name("vecnormalize.pkl"), p.with_name("replay_buffer.pkl")
    return p.with_name("vecnormalize.pkl"), p.with_name("replay_buffer.pkl")


def latest_checkpoint(run_dir: str | Path) -> Path:
    """The model to resume a run directory from: of the run's ``model.zip`` (its final or
    interrupted save) and the ``checkpoints/rl_model_<N>_steps.zip`` that have their
    normaliser, the one with the most steps (``model.zip`` on a tie)."""
    run_dir = Path(run_dir)
    cands: list[tuple[int, int, Path]] = []
    for ck in (run_dir / "checkpoints").glob("rl_model_*_steps.zip"):
        try:
            steps = int(ck.stem.rsplit("_", 2)[1])
        except ValueError:
            continue
        if _companions(ck)[0].exists():
            cands.append((steps, 0, ck))
    final = run_dir / "model.zip"
    if final.exists() and _companions(final)[0].exists():
        cands.append((_zip_timesteps(final), 1, final))
    if not cands:
        what = "no model.zip with its vecnormalize.pkl and no checkpoints/rl_model_<N>_steps.zip"
        raise ConfigError("--resume", f"nothing to resume in {run_dir}: {what} with its "
                                      "rl_model_vecnormalize_<N>_steps.pkl")
    return max(cands)[2]


def checkpoint_files(checkpoint: str | Path) -> tuple[Path, Path, Path | None]:
    """(model zip, VecNormalize pkl, replay buffer pkl or None) of a checkpoint: a
    ``<prefix>_<N>_steps.zip`` file of the checkpoint callback, a run's ``model.zip`` or a run
    directory (its latest checkpoint, :func:`latest_checkpoint`)."""
    p = Path(checkpoint)
    if p.is_dir():
        p = latest_checkpoint(p)
    if not p.exists() and p.with_suffix(".zip").exists():
        p = p.with_suffix(".zip")
    if not p.exists():
        raise ConfigError("--resume", f"no checkpoint at {checkpoint} (expected a run directory "
                                      "or a checkpoint .zip)")
    _zip_timesteps(p)  # readable?
    vn, rb = _companions(p)
    if not vn.exists():
        raise ConfigError("--resume", f"the checkpoint's VecNormalize statistics {vn} are "
                                      "missing")
    return p, vn, (rb if rb.exists() else None)


def run_dir_of(checkpoint: Path) -> Path:
    """The run directory a checkpoint belongs to."""
    p = Path(checkpoint).resolve()
    if p.is_dir():
        return p
    return p.parent.parent if p.parent.name in ("checkpoints", "best") else p.parent


def prepare_run_dir(out: str | Path, *, continuing: bool = False, force: bool = False) -> Path:
    """Check a run directory before training: a new or empty directory is used; an existing
    run is never reused silently (only ``continuing`` a resumed run writes into its own
    directory). ``force``: move an existing directory aside to ``<out>.replaced-<k>`` (nothing
    is deleted). Raises ConfigError otherwise, or when the directory is not writable."""
    out = Path(out)
    if not continuing and out.exists() and (not out.is_dir() or any(out.iterdir())):
        if not force:
            raise ConfigError("--out", f"{out} already holds files (a run?); it is never "
                                       "reused silently: choose a new directory (without --out "
                                       "one is numbered for you), continue that run with "
                                       f"--resume {out}, or pass --force to move it aside")
        k = 1
        while (aside := out.with_name(f"{out.name}.replaced-{k}")).exists():
            k += 1
        out.rename(aside)
        print(f"moved the existing {out} aside to {aside}")
    return check_writable(out)


def _monitor_name(out: Path, start_steps: int) -> str:
    """The monitor file of a part of a run starting at ``start_steps``; the logs of an earlier
    part that this one supersedes (started at or after ``start_steps``) are renamed aside, so
    that no episode is lost or counted twice."""
    if start_steps == 0:
        return "monitor"
    for f in out.glob("monitor_from_*.monitor.csv"):
        try:
            k = int(f.name.split("_from_")[1].split(".")[0])
        except ValueError:
            continue
        if k >= start_steps:
            n = 1
            while (aside := f.with_name(f"{f.name}.superseded-{n}")).exists():
                n += 1
            f.rename(aside)
    return f"monitor_from_{start_steps}"


class _SignalCatcher:
    """SIGINT and SIGTERM set ``flag["signal"]`` (the training loop then stops and saves); the
    previous handlers come back after the first signal, so a second one interrupts at once."""

    def __init__(self):
        self.flag: dict = {"signal": None}
        self._old: dict = {}

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        self.flag["signal"] = int(signum)
        self._restore()

    def _restore(self):
        import signal

        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}

    def __exit__(self, *exc):
        self._restore()
        return False


class TrainingInterrupted(Exception):
    """Training stopped on SIGINT or SIGTERM after saving a resumable run."""

    def __init__(self, run_dir: Path, signum: int, num_timesteps: int):
        import signal

        self.run_dir, self.signum, self.num_timesteps = run_dir, signum, num_timesteps
        super().__init__(f"interrupted by {signal.Signals(signum).name} at {num_timesteps} "
                         f"steps; saved the model and normaliser in {run_dir}")


# ------------------------------------------------------------------ training
def train(config: Mapping[str, Any], seed: int = 0, out: str | Path = "runs/agent",
          total_timesteps: int | None = None, resume: str | Path | None = None,
          config_path: str | Path | None = None, verbose: int = 1,
          force: bool = False, on_evaluation=None) -> Path:
    """Train (or resume) one run; returns the run directory.

    ``out`` must be new or empty (see :func:`prepare_run_dir`; ``force`` moves an existing
    one aside), except when resuming a run into its own directory. ``resume``: a checkpoint
    or a run directory (see :func:`checkpoint_files`); the step count continues
    (``reset_num_timesteps=False``) up to ``total_timesteps`` in all, the saved VecNormalize
    statistics (and an off-policy model's replay buffer) are loaded and keep updating.

    SIGINT and SIGTERM end training at the next step: the model, its normaliser (and replay
    buffer) are saved and :class:`TrainingInterrupted` is raised; the run resumes with
    ``resume=out``. Every file of the run is written atomically (the monitor and TensorBoard
    logs, written as training goes, excepted).

    ``on_evaluation(num_timesteps, figures)``, if given, is called after each evaluation on the
    evaluation set with its figures (:func:`~agents.envs.episode_metrics` and ``mean_reward``);
    ``crane-env sweep`` reports them to Ray Tune.
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    cfg = copy.deepcopy(dict(config))
    algo = cfg["algo"]
    out = Path(out)
    resume_files = checkpoint_files(resume) if resume is not None else None
    continuing = resume is not None and run_dir_of(resume_files[0]) == out.resolve()
    prepare_run_dir(out, continuing=continuing, force=force)
    total = int(total_timesteps if total_timesteps is not None else cfg["total_timesteps"])
    cfg["total_timesteps"] = total
    torch.set_num_threads(int(cfg.get("torch_threads") or 1))

    env_cfg = dict(cfg["env"])
    kwargs = env_kwargs(env_cfg)
    num_envs = int(kwargs.pop("num_envs", 16))
    train_seed = TRAIN_SEED + 1000 * int(seed)
    cls = algo_class(algo)
    hp = build_hyperparams(algo, cfg.get("hyperparams") or {})
    norm = dict(cfg["normalize"])
    gamma = float(hp.get("gamma", inspect.signature(cls.__init__).parameters["gamma"].default))
    ck = dict(cfg["checkpoint"])
    keep_buffer = bool(ck.get("save_replay_buffer", False))

    if cfg.get("residual"):
        # record the base's parameters in the run (a later retuning does not change the agent)
        base, params = make_base_policy(cfg["residual"])
        student = student_path(cfg["residual"]["baseline"])
        if student is not None:  # a distilled student: its file's digest ties the agent to it
            cfg["residual"] = {**dict(cfg["residual"]), "family": "distilled", "params": {},
                               "student_sha256": file_sha256(student / "distilled.pt")}
        else:
            cfg["residual"] = {**dict(cfg["residual"]), "family": base.NAME, "params": params}
    start_steps = 0
    venv = wrap_agent_inputs(make_vec_env(num_envs, **kwargs), cfg)
    if resume_files is not None:
        model_path, vn_path, rb_path = resume_files
        try:
            model = cls.load(str(model_path), device="cpu")
        except Exception as exc:
            raise ConfigError("--resume", f"cannot load {model_path} as a {cls.__name__} model "
                                          f"({type(exc).__name__}: {exc}): a corrupt file, or "
                                          "another algorithm's?") from None
        start_steps = int(model.num_timesteps)
        # the monitor file name carries the step count the resumed part starts at
        venv_m = VecMonitor(venv, str(out / _monitor_name(out, start_steps)),
                            info_keywords=MONITOR_KEYS)
        try:
            train_env = VecNormalize.load(str(vn_path), venv_m)
        except Exception as exc:
            raise ConfigError("--resume", f"cannot load the normaliser {vn_path} "
                                          f"({type(exc).__name__}: {exc})") from None
        train_env.training = True
        model.set_env(train_env)
        if getattr(model, "replay_buffer", None) is not None:
            if rb_path is not None:
                try:
                    model.load_replay_buffer(str(rb_path))
                except Exception as exc:
                    raise ConfigError("--resume", f"cannot load the replay buffer {rb_path} "
                                                  f"({type(exc).__name__}: {exc})") from None
            elif verbose:
                print(f"no replay buffer saved with {model_path.name} (checkpoint."
                      "save_replay_buffer: false): resuming with an empty buffer")
    else:
        venv_m = VecMonitor(venv, str(out / "monitor"), info_keywords=MONITOR_KEYS)
        train_env = VecNormalize(venv_m, norm_obs=bool(norm.get("norm_obs", True)),
                                 norm_reward=bool(norm.get("norm_reward", True)),
                                 clip_obs=float(norm.get("clip_obs", 10.0)),
                                 clip_reward=float(norm.get("clip_reward", 10.0)), gamma=gamma)
        tb = None
        if cfg.get("tensorboard", True) and importlib.util.find_spec("tensorboard") is not None:
            tb = str(out / "tb")
        elif cfg.get("tensorboard", True) and verbose:
            print("tensorboard is not installed: no TensorBoard logs (pip install tensorboard)")
        model = cls(cfg.get("policy", "MlpPolicy"), train_env, seed=int(seed),
                    tensorboard_log=tb, verbose=0, device="cpu", **hp)
        if cfg.get("initial_action") is not None:
            set_initial_action(model, float(cfg["initial_action"]))
        pre = cfg.get("prefill")
        if pre and getattr(model, "replay_buffer", None) is not None:
            train_env.seed(train_seed - 500)
            prefill_replay_buffer(model, train_env, int(pre.get("steps", 10_000)),
                                  float(pre.get("action", 0.9)), float(pre.get("sigma", 0.3)),
                                  seed=int(seed))
    # SB3 seeds the env with the model seed; the training scenarios come from their own seeds
    train_env.seed(train_seed + start_steps)

    ev = dict(cfg["eval"])
    eval_scen = scenario_set(int(ev.get("num_scenarios", 32)), int(ev.get("seed", EVAL_SEED)),
                             kwargs.get("distribution"))
    eval_venv = VecMonitor(wrap_agent_inputs(make_fixed_vec_env(eval_scen, **kwargs), cfg))
    eval_env = VecNormalize(eval_venv, training=False, norm_obs=train_env.norm_obs,
                            norm_reward=False, clip_obs=train_env.clip_obs, gamma=gamma)
    SaveBest, EnergyEval, CheckpointEvery, StopOnSignal = _callbacks_module()
    (out / "eval").mkdir(exist_ok=True)
    eval_cb = EnergyEval(eval_env, n_eval_episodes=len(eval_scen),
                         eval_freq=max(1, int(ev.get("freq", 50_000)) // num_envs),
                         log_path=None, best_model_save_path=None,
                         deterministic=True, verbose=verbose,
                         callback_on_new_best=SaveBest(out / "best"),
                         energy_path=out / "eval" / "energies.npz",
                         on_evaluation=on_evaluation)
    if resume is not None:
        prev = out / "eval" / "energies.npz"
        if prev.exists():
            with np.load(prev) as d:
                eval_cb.history = {k: list(d[k]) for k in d.files}
            if "mean_reward" in eval_cb.history and eval_cb.history["mean_reward"]:
                eval_cb.best_mean_reward = float(max(eval_cb.history["mean_reward"]))
    ckpt_cb = CheckpointEvery(max(1, int(ck.get("freq", 100_000)) // num_envs),
                              out / "checkpoints", replay_buffer=keep_buffer)

    record = {
        "algo": algo, "seed": int(seed), "train_env_seed": train_seed,
        "config_path": None if config_path is None else str(config_path),
        "config": cfg, "env_kwargs": {"num_envs": num_envs, **dict(env_cfg)},
        "eval_scenarios": {"num": len(eval_scen), "seed": int(ev.get("seed", EVAL_SEED))},
        "git_revision": git_revision(), "versions": _versions(),
        "started": _dt.datetime.now().isoformat(timespec="seconds"),
        "resumed_from": None if resume is None else str(resume_files[0]),
        "resumed_at_timesteps": start_steps if resume is not None else None,
    }
    if cfg.get("load_estimate"):  # the estimator file the agent's inputs came from
        record["load_estimate_sha256"] = load_estimator(cfg["load_estimate"]).sha256
    if resume is not None and (out / "config.yaml").exists():
        prev = yaml.safe_load((out / "config.yaml").read_text()) or {}
        record["started"] = prev.get("started", record["started"])
    atomic_write_text(out / "config.yaml", yaml.safe_dump(record, sort_keys=False))

    remaining = max(0, total - start_steps)
    t0 = time.time()
    with _SignalCatcher() as catcher:
        model.learn(total_timesteps=remaining,
                    callback=CallbackList([ckpt_cb, eval_cb, StopOnSignal(catcher.flag)]),
                    progress_bar=bool(cfg.get("progress_bar", True)) and _has_progress_deps(),
                    reset_num_timesteps=resume is None, tb_log_name=algo)
        wall = time.time() - t0
        done = int(model.num_timesteps) - start_steps
        save_run_state(model, train_env, out, replay_buffer=keep_buffer)
        record.update({"num_timesteps": int(model.num_timesteps), "wall_time_s": round(wall, 1),
                       "finished": _dt.datetime.now().isoformat(timespec="seconds"),
                       "steps_per_s": round(done / wall, 1) if wall > 0 else None,
                       "interrupted": catcher.flag["signal"] is not None})
        atomic_write_text(out / "config.yaml", yaml.safe_dump(record, sort_keys=False))
    try:
        plot_learning_curve(out)
    except Exception as exc:  # a plot is not worth failing a finished run for
        print(f"learning curve not written: {exc}")
    train_env.close()
    eval_env.close()
    if catcher.flag["signal"] is not None:
        raise TrainingInterrupted(out, catcher.flag["signal"], int(model.num_timesteps))
    return out


def _has_progress_deps() -> bool:
    return all(importlib.util.find_spec(m) is not None for m in ("tqdm", "rich"))


# ------------------------------------------------------------------ learning curve
def read_monitor(run_dir: str | Path) -> dict[str, np.ndarray]:
    """Training episodes of a run (all monitor files, in step order): ``timesteps`` (the
    cumulative episode length at each episode's end, offset by a resume's starting step),
    ``r``, ``l`` and the :data:`MONITOR_KEYS` columns."""
    import csv

    run_dir = Path(run_dir)
    files = sorted(run_dir.glob("monitor*.monitor.csv"),
                   key=lambda f: int(f.name.split("_from_")[1].split(".")[0])
                   if "_from_" in f.name else 0)
    cols: dict[str, list] = {}
    for f in files:
        start = int(f.name.split("_from_")[1].split(".")[0]) if "_from_" in f.name else 0
        with open(f, encoding="utf-8") as fh:
            fh.readline()  # JSON header
            rows = list(csv.DictReader(fh))
        if not rows:
            continue
        lengths = np.array([float(r["l"]) for r in rows])
        ts = start + np.cumsum(lengths)
        cols.setdefault("timesteps", []).extend(ts.tolist())
        for key in ("r", "l", *MONITOR_KEYS):
            vals = []
            for r in rows:
                v = r.get(key, "nan")
                vals.append(1.0 if v == "True" else 0.0 if v == "False" else float(v or "nan"))
            cols.setdefault(key, []).extend(vals)
    return {k: np.asarray(v) for k, v in cols.items()}


def run_title(record: Mapping) -> str:
    """``"PPO on CraneLift-v1 (seed 1)"``: a run record's (``config.yaml``) algorithm, env and
    seed; the env of a record without one is ``CraneLift-v0``, the default."""
    env = ((record.get("config") or {}).get("env") or {}).get("id") or "CraneLift-v0"
    return f"{str(record.get('algo', '')).upper()} on {env} (seed {record.get('seed')})"


def plot_learning_curve(run_dir: str | Path, path: str | Path | None = None) -> Path:
    """``learning_curve.png``: training return, evaluation return, friction + contact energy
    and lift time against the step count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    path = Path(path) if path is not None else run_dir / "learning_curve.png"
    mon = read_monitor(run_dir)
    ev = {}
    if (run_dir / "eval" / "energies.npz").exists():
        with np.load(run_dir / "eval" / "energies.npz") as d:
            ev = {k: d[k] for k in d.files}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))

    def smooth(y, w=200):
        if len(y) < 2:
            return y
        w = max(1, min(w, len(y) // 5 or 1))
        c = np.cumsum(np.insert(np.nan_to_num(y), 0, 0.0))
        out = (c[w:] - c[:-w]) / w
        return np.concatenate([np.full(w - 1, np.nan), out])

    ax = axes[0]
    if mon.get("timesteps") is not None and len(mon["timesteps"]):
        ax.plot(mon["timesteps"], smooth(mon["r"]), label="training (moving mean)", lw=1)
    if ev.get("timesteps") is not None and len(ev["timesteps"]):
        ax.plot(ev["timesteps"], ev["mean_reward"], "o-", ms=3, label="evaluation")
    ax.set(xlabel="steps", ylabel="episode return", title="return")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax = axes[1]
    if mon.get("timesteps") is not None and len(mon["timesteps"]):
        ax.plot(mon["timesteps"], smooth(mon["wall_friction_energy"] + mon["wall_contact_energy"]),
                lw=1, label="training")
    if ev.get("timesteps") is not None and len(ev["timesteps"]):
        ax.plot(ev["timesteps"], ev["friction_plus_contact"], "o-", ms=3, label="evaluation")
    ax.set(xlabel="steps", ylabel="J", title="wall friction + contact energy per lift")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax = axes[2]
    if mon.get("timesteps") is not None and len(mon["timesteps"]):
        ax.plot(mon["timesteps"], smooth(mon["time"]), lw=1, label="training lift time")
        ax.plot(mon["timesteps"], 40 * smooth(mon["is_success"]), lw=1,
                label="training success x 40")
    if ev.get("timesteps") is not None and len(ev["timesteps"]):
        ax.plot(ev["timesteps"], ev["lift_time"], "o-", ms=3, label="evaluation lift time")
    ax.set(xlabel="steps", ylabel="s", title="episode time")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    cfg = {}
    if (run_dir / "config.yaml").exists():
        cfg = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
    fig.suptitle(run_title(cfg))
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
    return path


def export_run(run_dir: str | Path, dest: str | Path, which: str = "best") -> Path:
    """Copy the small files of a run (the chosen model as ``model.zip`` with its
    ``vecnormalize.pkl``, ``config.yaml``, ``learning_curve.png``) to ``dest``."""
    import shutil

    run_dir, dest = Path(run_dir), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    def copy(src: Path, name: str) -> None:
        with atomic_path(dest / name) as tmp:
            shutil.copy2(src, tmp)

    if which == "best" and (run_dir / "best" / "best_model.zip").exists():
        copy(run_dir / "best" / "vecnormalize.pkl", "vecnormalize.pkl")
        copy(run_dir / "best" / "best_model.zip", "model.zip")
    else:
        copy(run_dir / "vecnormalize.pkl", "vecnormalize.pkl")
        copy(run_dir / "model.zip", "model.zip")
    rec = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
    rec["exported"] = which
    atomic_write_text(dest / "config.yaml", yaml.safe_dump(rec, sort_keys=False))
    if (run_dir / "learning_curve.png").exists():
        copy(run_dir / "learning_curve.png", "learning_curve.png")
    return dest


__all__ = ["ACTIVATIONS", "DEFAULTS", "LinearSchedule", "TrainingInterrupted",
           "build_hyperparams", "checkpoint_files", "export_run", "git_revision",
           "latest_checkpoint", "load_train_config", "plot_learning_curve", "prepare_run_dir",
           "read_monitor", "save_model", "save_replay_buffer", "save_run_state",
           "save_vecnormalize", "train"]

os.environ.setdefault("KMP_WARNINGS", "0")
