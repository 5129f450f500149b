"""A saved SB3 agent as a hoist policy: :class:`SB3Policy` implements the
:class:`baselines.base.HoistPolicy` interface (``reset(num_envs)``, ``act(obs) -> actions``).

The dependency runs one way: agents use baselines, baselines never import agents. A saved agent
given by path to ``baselines.base.as_policy`` (``crane-env evaluate --policy runs/ppo``) is
read by :func:`load_saved_agent`, which ``agents`` registers with
:func:`baselines.base.register_policy_loader` (and offers as the ``crane_env.policy_loaders``
entry point of an installed package).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.train import ALGO_CLASSES
from baselines.base import HoistPolicy, lift_starts
from baselines.load_estimator import LoadFeatures, LoadReader
from crane_env.envs.lift import O_TIME
from crane_env.errors import ConfigError


def resolve_run(path: str | Path) -> tuple[Path, Path, dict]:
    """(model zip, VecNormalize pkl, run record) of a run directory, a model zip or an
    algorithm name of a committed agent (``"ppo"``: ``agents/trained/ppo``)."""
    from agents import TRAINED_DIR

    p = Path(path)
    if not p.exists() and str(path).lower() in ALGO_CLASSES and (TRAINED_DIR / str(path).lower()).is_dir():
        p = TRAINED_DIR / str(path).lower()
    if p.is_dir():
        model = p / "model.zip"
        for cand in (p / "best_model.zip", p / "best" / "best_model.zip"):
            if not model.exists() and cand.exists():
                model = cand
    else:
        model = p if p.suffix == ".zip" or not p.with_suffix(".zip").exists() else p.with_suffix(".zip")
    if not model.exists():
        raise FileNotFoundError(f"no SB3 model at {path} (expected a run directory with "
                                "model.zip or a .zip file)")
    stem = model.stem
    if stem.endswith("_steps"):
        prefix, steps, _ = stem.rsplit("_", 2)
        vn = model.with_name(f"{prefix}_vecnormalize_{steps}_steps.pkl")
    else:
        vn = model.with_name("vecnormalize.pkl")
    record: dict = {}
    for cand in (model.parent / "config.yaml", model.parent.parent / "config.yaml"):
        if cand.exists():
            record = yaml.safe_load(cand.read_text()) or {}
            break
    return model, vn, record


class SB3Policy(HoistPolicy):
    """A trained agent: observations are normalised with the run's saved VecNormalize
    statistics, actions are the model's deterministic prediction, clipped to [-1, 1].

    Parameters
    ----------
    path : str or Path
        A run directory (``model.zip`` + ``vecnormalize.pkl`` + ``config.yaml``), a model zip
        (its VecNormalize pkl beside it, as CheckpointCallback names it) or the name of a
        committed agent (``"ppo"``, ``"sac"``, ``"td3"``).
    algo : str, optional
        ``"ppo"``, ``"sac"``, ``"td3"``...; default: from the run's ``config.yaml``.
    deterministic : bool
        Use the policy's mean action (default) rather than a sample.
    normalize : bool
        Normalise observations with the run's ``vecnormalize.pkl`` (default). An agent trained
        on normalised observations whose statistics are missing is refused
        (:class:`~crane_env.ConfigError`): run without them only on purpose, with
        ``normalize=False`` (``--no-normalize``).

    Raises
    ------
    FileNotFoundError
        No model at ``path``.
    ConfigError
        A corrupt or unreadable model or normaliser, or missing normaliser statistics.
    """

    name = "sb3"

    def __init__(self, path: str | Path, algo: str | None = None, deterministic: bool = True,
                 normalize: bool = True):
        import torch

        from agents.train import algo_class

        torch.set_num_threads(1)
        self.model_path, self.vecnormalize_path, self.record = resolve_run(path)
        algo = algo or self.record.get("algo")
        if algo is None:
            raise ValueError(f"cannot tell the algorithm of {path}: no config.yaml beside it; "
                             "pass algo=")
        self.algo = str(algo).lower()
        if self.algo not in ALGO_CLASSES:
            raise ConfigError("algo", f"{path}: expected one of {', '.join(ALGO_CLASSES)}, got "
                                      f"{algo!r}")
        try:
            self.model = algo_class(self.algo).load(str(self.model_path), device="cpu")
        except Exception as exc:  # a truncated or foreign zip fails in many ways inside SB3
            raise ConfigError("policy", f"cannot load the {self.algo.upper()} model "
                                        f"{self.model_path}: {type(exc).__name__}: {exc} (a "
                                        "corrupt or incomplete file?)") from None
        self.deterministic = bool(deterministic)
        self.obs_mean: np.ndarray | None = None
        self.obs_var: np.ndarray | None = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        trained_normalised = bool(((self.record.get("config") or {}).get("normalize") or {})
                                  .get("norm_obs", True))
        if normalize and not self.vecnormalize_path.exists() and trained_normalised:
            raise ConfigError("policy", f"{self.model_path}: its normaliser statistics "
                                        f"{self.vecnormalize_path} are missing; the agent was "
                                        "trained on normalised observations and would act on "
                                        "raw ones. Restore the file, or run it unnormalised on "
                                        "purpose with --no-normalize (normalize=False)")
        if normalize and self.vecnormalize_path.exists():
            vn = load_vecnormalize(self.vecnormalize_path)
            if getattr(vn, "norm_obs", True):
                self.obs_mean = np.asarray(vn.obs_rms.mean, dtype=np.float64)
                self.obs_var = np.asarray(vn.obs_rms.var, dtype=np.float64)
                self.obs_count = float(vn.obs_rms.count)
            self.clip_obs = float(vn.clip_obs)
            self.epsilon = float(getattr(vn, "epsilon", 1e-8))
        # a residual agent: its action corrects the baseline it was trained on
        self.base = None
        self.residual_scale = 0.0
        spec = (self.record.get("config") or {}).get("residual")
        if spec:
            from agents.envs import make_base_policy

            self.base, _ = make_base_policy(spec)
            self.residual_scale = float(spec.get("scale", 0.5))
        # an agent trained on stacked observations (config frame_stack: k) keeps its last k
        # observations per env, as SB3's VecFrameStack did in training
        self.frame_stack = int((self.record.get("config") or {}).get("frame_stack") or 1)
        self._stack: np.ndarray | None = None
        # an agent trained with the lift-off load estimator's reading appended to its
        # observation (config load_estimate) computes it the same way, per env
        from agents.envs import load_estimator

        self.load_estimator = load_estimator((self.record.get("config") or {})
                                             .get("load_estimate"),
                                             self.record.get("load_estimate_sha256"))
        symmetric = bool((self.record.get("config") or {}).get("load_estimate_symmetric"))
        self._load = (None if self.load_estimator is None
                      else LoadReader(self.load_estimator, symmetric))
        # a recurrent agent keeps its LSTM state per env, restarted where a row's time goes
        # back (a new lift), as SB3 restarted it at each episode start in training
        from agents.train import RECURRENT_ALGOS

        self.recurrent = self.algo in RECURRENT_ALGOS
        self._memory: Any = None
        self._last_time: np.ndarray | None = None
        self._time_index = O_TIME  # CraneLift-v0's; a v1 spec gives its own
        name = Path(self.model_path).parent.name
        self.name = f"{self.algo}" if name in ("", ".") else f"{self.algo}:{name}"

    @property
    def observation_space(self):
        """The observation space of one env step that the model was trained on (the harness
        checks the shape); one frame of it for a frame-stacking agent."""
        space = self.model.observation_space
        extra = 0 if self.load_estimator is None else LoadFeatures.SIZE
        if self.frame_stack <= 1 and not extra:
            return space
        import gymnasium as gym

        dim = space.shape[-1] // self.frame_stack
        return gym.spaces.Box(space.low[..., -dim:space.shape[-1] - extra],
                              space.high[..., -dim:space.shape[-1] - extra], dtype=space.dtype)

    def set_observation_spec(self, spec) -> None:
        """Pass a ``CraneLift-v1`` observation spec to the residual base profile (and take
        the position of its time from it)."""
        self._time_index = spec.names.index("time_fraction")
        if self.base is not None and hasattr(self.base, "set_observation_spec"):
            self.base.set_observation_spec(spec)

    # the HoistPolicy interface
    def reset(self, num_envs: int) -> None:
        self.num_envs = int(num_envs)
        self._stack = None
        self._memory = self._last_time = None
        if self._load is not None:
            self._load.reset()
        if self.base is not None:
            self.base.reset(self.num_envs)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the model saw them in training (VecNormalize.normalize_obs)."""
        obs = np.asarray(obs, dtype=np.float32)
        if self.obs_mean is None:
            return obs
        out = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon),
                      -self.clip_obs, self.clip_obs)
        return out.astype(np.float32)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        model_in = self.normalize(self._stacked(self._with_load(obs)))
        if self.recurrent:
            actions = self._recurrent_predict(obs, model_in)
        else:
            actions, _ = self.model.predict(model_in, deterministic=self.deterministic)
        actions = np.asarray(actions, dtype=np.float64).reshape(len(obs), -1)
        if self.base is not None:
            base = np.asarray(self.base.act(obs), dtype=np.float64).reshape(len(obs), -1)
            actions = base + self.residual_scale * np.clip(actions, -1.0, 1.0)
        actions = np.clip(actions, -1.0, 1.0).astype(np.float32)
        return actions[0] if single else actions

    def _recurrent_predict(self, obs: np.ndarray, model_in: np.ndarray) -> np.ndarray:
        """The model's action with its memory: a row starts anew at the first call after
        :meth:`reset` and wherever its time observation went back."""
        t = obs[:, self._time_index].astype(np.float64)
        if self._last_time is None or len(self._last_time) != len(obs):
            self._memory = None  # a new batch: no memory to carry
        starts = lift_starts(t, self._last_time)
        self._last_time = t
        actions, self._memory = self.model.predict(model_in, state=self._memory,
                                                   episode_start=starts,
                                                   deterministic=self.deterministic)
        return actions

    def _with_load(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` with the load estimator's reading of each row's lift so far appended (an
        agent trained with ``load_estimate``); a row starts anew where its time went back."""
        if self._load is None:
            return obs
        return np.concatenate([obs, self._load.read(obs)], axis=1).astype(np.float32)

    def _stacked(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` (n, dim) with the earlier frames of this episode before it (frame stacking);
        the first call after :meth:`reset` pads with zeros, as ``VecFrameStack`` does."""
        k = self.frame_stack
        if k <= 1:
            return obs
        dim = obs.shape[1]
        if self._stack is None or self._stack.shape != (len(obs), k * dim):
            self._stack = np.zeros((len(obs), k * dim), dtype=np.float32)
        else:
            self._stack = np.roll(self._stack, -dim, axis=1)
        self._stack[:, -dim:] = obs
        return self._stack

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.act(obs)

    def describe(self) -> dict[str, Any]:
        return {"algo": self.algo, "model": str(self.model_path),
                "num_timesteps": int(self.model.num_timesteps),
                "seed": self.record.get("seed"), "git_revision": self.record.get("git_revision")}

    def __repr__(self) -> str:
        return f"SB3Policy({str(self.model_path)!r}, algo={self.algo!r})"


def load_vecnormalize(path: str | Path):
    """A pickled SB3 ``VecNormalize`` (without its env); :class:`~crane_env.ConfigError` for a
    corrupt or foreign file."""
    import pickle

    path = Path(path)
    try:
        with open(path, "rb") as fh:
            vn = pickle.load(fh)
    except Exception as exc:
        raise ConfigError("policy", f"cannot read the normaliser {path}: "
                                    f"{type(exc).__name__}: {exc} (a corrupt or incomplete "
                                    "file?)") from None
    if not hasattr(vn, "obs_rms") or not hasattr(vn, "clip_obs"):
        raise ConfigError("policy", f"{path} is not a VecNormalize pickle "
                                    f"(got {type(vn).__name__})")
    return vn


def looks_like_agent(path: str | Path) -> bool:
    """Whether ``path`` is a run directory with a model, a model ``.zip`` or the name of a
    committed agent."""
    from agents import TRAINED_DIR

    p = Path(path)
    if p.is_dir():
        return any((p / f).is_file() for f in ("model.zip", "best_model.zip",
                                                "best/best_model.zip"))
    if p.is_file():
        return p.suffix == ".zip"
    return str(path).lower() in ALGO_CLASSES and (TRAINED_DIR / str(path).lower()
                                                  / "model.zip").is_file()


def load_saved_agent(path: str | Path, *, normalize: bool = True,
                     **_options: Any) -> SB3Policy | None:
    """The policy loader that ``agents`` registers with ``baselines.base.as_policy``: an
    :class:`SB3Policy` for a saved agent, None for a path that is not one."""
    if not looks_like_agent(path):
        return None
    return SB3Policy(path, normalize=normalize)


__all__ = ["SB3Policy", "load_saved_agent", "load_vecnormalize", "looks_like_agent",
           "resolve_run"]
