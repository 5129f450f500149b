"""Environment construction for training and evaluating agents: env arguments from plain YAML
values, the held-out and evaluation scenario sets, and a VecEnv that replays a fixed set of
scenarios at every reset."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from crane_env.envs.distribution import DEFAULT_DISTRIBUTION, ScenarioDistribution
from crane_env.errors import ConfigError
from crane_env.scenario import Scenario

#: held-out scenario ``i`` is the first draw of the default distribution with seed ``10_000 + i``
#: (never used in training: training sub-environments are seeded from 1_000_000 on)
HELDOUT_SEED = 10_000
#: the EvalCallback's scenario set during training (disjoint from training and held-out seeds)
EVAL_SEED = 900_000
#: training sub-environment ``i`` of a run with seed ``s`` starts from seed ``TRAIN_SEED + 1000 s + i``
TRAIN_SEED = 1_000_000

#: CraneLiftSB3VecEnv arguments that a YAML config may set (all plain values)
ENV_KEYS = ("id", "num_envs", "config", "fidelity", "control_period", "substeps", "time_limit",
            "max_episode_steps", "reward_weights", "rated_load", "overload_factor",
            "max_contact_force", "clear_margin", "parallel", "distribution",
            # CraneLift-v1 only
            "reward_preset", "observe_ship", "action_mode", "interpolate", "ramp_rate")
ENV_IDS = ("CraneLift-v0", "CraneLift-v1")
V1_KEYS = ("reward_preset", "observe_ship", "action_mode", "interpolate", "ramp_rate")
#: arguments that change the physics or the episode (kept when evaluating; the reward weights
#: and the batch size are not)
PHYSICS_KEYS = ("id", "config", "fidelity", "control_period", "substeps", "time_limit",
                "max_episode_steps", "rated_load", "overload_factor", "max_contact_force",
                "clear_margin", "distribution", "reward_preset", "observe_ship", "action_mode",
                "interpolate", "ramp_rate")


def scenario_set(n: int, seed: int = HELDOUT_SEED,
                 distribution: ScenarioDistribution | None = None) -> list[Scenario]:
    """``n`` scenarios: scenario ``i`` is the first draw of ``distribution`` (default: the
    paper's) from a generator seeded with ``seed + i``."""
    dist = DEFAULT_DISTRIBUTION if distribution is None else distribution
    return [dist.sample(seeding.np_random(seed + i)[0]) for i in range(int(n))]


def heldout_scenarios(n: int = 64) -> list[Scenario]:
    """The held-out evaluation set (seeds 10 000 + i of the default distribution)."""
    return scenario_set(n, HELDOUT_SEED)


def _distribution(value: Any) -> ScenarioDistribution | None:
    if value is None or isinstance(value, ScenarioDistribution):
        return value
    if isinstance(value, Mapping):
        fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in value.items()}
        try:
            return ScenarioDistribution(**fields)
        except TypeError as exc:
            raise ConfigError("env.distribution", str(exc)) from None
    raise ConfigError("env.distribution", f"expected a mapping of ScenarioDistribution fields, "
                                          f"got {value!r}")


def env_kwargs(env_cfg: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validated ``CraneLiftSB3VecEnv`` keyword arguments from the ``env`` section of a config
    (``num_envs`` included)."""
    env_cfg = dict(env_cfg or {})
    for key in env_cfg:
        if key not in ENV_KEYS:
            raise ConfigError(f"env.{key}", f"unknown env argument; allowed: {', '.join(ENV_KEYS)}")
    kwargs = dict(env_cfg)
    env_id = kwargs.get("id", "CraneLift-v0")
    if env_id not in ENV_IDS:
        raise ConfigError("env.id", f"{env_id!r}; allowed: {', '.join(ENV_IDS)}")
    if env_id == "CraneLift-v0":
        for key in V1_KEYS:
            if key in kwargs:
                raise ConfigError(f"env.{key}", "a CraneLift-v1 argument; set env.id: "
                                                "CraneLift-v1")
    if "distribution" in kwargs:
        kwargs["distribution"] = _distribution(kwargs["distribution"])
    if kwargs.get("reward_weights") is not None:
        kwargs["reward_weights"] = {k: float(v) for k, v in kwargs["reward_weights"].items()}
    return kwargs


def physics_kwargs(env_cfg: Mapping[str, Any] | None) -> dict[str, Any]:
    """The env arguments that matter for evaluation (no reward weights, no batch size)."""
    kw = env_kwargs(env_cfg)
    return {k: v for k, v in kw.items() if k in PHYSICS_KEYS}


def _vec_class(env_id: str):
    from crane_env.envs.sb3 import CraneLiftSB3VecEnv, CraneLiftV1SB3VecEnv

    if env_id not in ENV_IDS:
        raise ConfigError("env.id", f"{env_id!r}; allowed: {', '.join(ENV_IDS)}")
    return CraneLiftV1SB3VecEnv if env_id == "CraneLift-v1" else CraneLiftSB3VecEnv


#: v0's names of the episode energies (cumulative since the reset, as v0's ledger columns are)
#: and the v1 columns that hold them
_V0_NAMES = {"wall_friction_energy": "ep_friction_energy",
             "wall_contact_energy": "ep_contact_energy", "motor_energy": "ep_motor_energy"}


def _with_v0_names(venv):
    """A v1 VecEnv whose infos also carry v0's names of the episode energies, so the training
    monitor and the agents' reports read both versions."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class V0NamedInfos(VecEnvWrapper):
        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            obs, rew, done, infos = self.venv.step_wait()
            for info in infos:
                for old, new in _V0_NAMES.items():
                    info[old] = info[new]
            return obs, rew, done, infos

    return V0NamedInfos(venv)


def make_vec_env(num_envs: int = 1, seed: int | None = None, id: str = "CraneLift-v0",
                 **kwargs):
    """A native SB3 VecEnv of ``id`` (:class:`~crane_env.envs.sb3.CraneLiftSB3VecEnv` or, for
    ``CraneLift-v1``, :class:`~crane_env.envs.sb3.CraneLiftV1SB3VecEnv` with v0's names of the
    episode energies added to its infos)."""
    kwargs = dict(kwargs)
    kwargs.pop("num_envs", None)
    venv = _vec_class(id)(num_envs=int(num_envs), seed=seed, **kwargs)
    return _with_v0_names(venv) if id == "CraneLift-v1" else venv


def make_fixed_vec_env(scenarios: Sequence[Scenario], seed: int = 0, id: str = "CraneLift-v0",
                       **kwargs):
    """An SB3 VecEnv with one sub-environment per scenario that starts every :meth:`reset`
    from exactly these scenarios (auto-resets after an episode draw from the distribution, as
    usual; an evaluation counts one episode per sub-environment)."""
    base_cls = _vec_class(id)

    class FixedScenarioVecEnv(base_cls):
        def __init__(self, scenarios, **kw):
            self.fixed_scenarios = list(scenarios)
            self._fixed_seed = seed
            super().__init__(num_envs=len(self.fixed_scenarios), **kw)

        def reset(self):
            self.seed(self._fixed_seed)
            for i, sc in enumerate(self.fixed_scenarios):
                self._options[i] = {"scenario": sc}
            return super().reset()

    kwargs = dict(kwargs)
    kwargs.pop("num_envs", None)
    venv = FixedScenarioVecEnv(scenarios, **kwargs)
    return _with_v0_names(venv) if id == "CraneLift-v1" else venv


def episode_metrics(infos: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Means over final ``info`` dicts of episodes (one per episode)."""
    if not infos:
        return {}
    succ = np.array([bool(i["is_success"]) for i in infos])
    t = np.array([float(i["time"]) for i in infos])
    fric = np.array([float(i["wall_friction_energy"]) for i in infos])
    cont = np.array([float(i["wall_contact_energy"]) for i in infos])
    motor = np.array([float(i["motor_energy"]) for i in infos])
    return {"success_rate": float(succ.mean()), "lift_time": float(t.mean()),
            "friction_energy": float(fric.mean()), "contact_energy": float(cont.mean()),
            "friction_plus_contact": float((fric + cont).mean()),
            "motor_energy": float(motor.mean())}


__all__ = ["EVAL_SEED", "HELDOUT_SEED", "TRAIN_SEED", "env_kwargs", "episode_metrics",
           "heldout_scenarios", "make_fixed_vec_env", "make_vec_env", "physics_kwargs",
           "scenario_set"]


# ------------------------------------------------------------------ residual agents
def make_base_policy(spec: Mapping[str, Any]) -> tuple[Any, dict]:
    """The baseline under a residual agent and its parameters: ``spec`` is the config's
    ``residual`` section, ``{baseline: NAME, params: {...} or absent, scale: S}`` (a run's
    record adds ``family``, the profile class's name); without ``params`` the baseline's
    defaults (for ``tuned``: ``baselines/tuned.json`` as it is now; for ``tuned_v1_<preset>
    [_<family>]``: ``baselines/tuned_v1.json``).
    The parameters are returned so that the run records them: the agent is tied to the base it
    was trained on, not to a later retuning."""
    import json

    from baselines.profiles import PROFILE_CLASSES, TUNED_PATH

    name = spec.get("baseline", "tuned")
    student = student_base(name, spec.get("student_sha256"))
    if student is not None:
        return student, {}
    if spec.get("family") and spec.get("params") is not None:  # a run's record
        from baselines.tuning_v1 import make_profile

        params = {k: float(v) for k, v in spec["params"].items()}
        return make_profile(spec["family"], params), params
    if name.startswith("tuned_v1_"):
        from baselines.tuning_v1 import FAMILIES, load_tuned_v1

        preset, _, family = name[len("tuned_v1_"):].partition("_")
        base = load_tuned_v1(preset, family or None)
        return base, {k: float(base.params[k]) for k in FAMILIES[base.NAME]}
    if name not in PROFILE_CLASSES:
        raise ConfigError("residual.baseline", f"expected one of {', '.join(PROFILE_CLASSES)}, "
                                               f"got {name!r}")
    params = spec.get("params")
    if params is None:
        params = json.loads(TUNED_PATH.read_text())["params"] if name == "tuned" else {}
    params = {k: float(v) for k, v in params.items()}
    return PROFILE_CLASSES[name](**params), params


def student_base(name: str, sha256: str | None = None):
    """The distilled student (:class:`agents.distill.DistilledPolicy`) saved in directory
    ``name`` (as given, or relative to the repository), as a residual agent's base; None when
    ``name`` is no such directory. ``sha256``: the digest of its ``distilled.pt`` recorded when
    the agent was trained; another file is refused (the agent corrects that student)."""
    from agents.distill import DistilledPolicy
    from crane_env.io import file_sha256

    path = student_path(name)
    if path is None:
        return None
    digest = file_sha256(path / "distilled.pt")
    if sha256 is not None and digest != sha256:
        raise ConfigError("residual.baseline", f"the agent was trained on the student of digest "
                                               f"{sha256[:12]}..., but {path / 'distilled.pt'} "
                                               f"is {digest[:12]}...: restore the student it "
                                               "was trained on")
    return DistilledPolicy.load(path)


def student_path(name: str) -> Path | None:
    """The directory of the distilled student ``name`` names (as given, or relative to the
    repository), or None when it names none."""
    from agents.advantage import AdvantageStudent
    from agents.distill import DistilledPolicy
    from agents.gate import GatedStudent

    for path in (Path(name), Path(__file__).resolve().parent.parent / name):
        for kind, what, file in ((GatedStudent, "a gated student (agents.gate)", "gate.pt"),
                                 (AdvantageStudent, "an advantage student (agents.advantage)",
                                  "advantage.pt")):
            if kind.looks_like(path):
                raise ValueError(f"{path} is {what}; a base or a continuing student must be "
                                 f"a plain one (its directory without {file})")
        if DistilledPolicy.looks_like(path):
            return path
    return None


def wrap_memory(venv, frame_stack: int | None):
    """``venv`` with SB3's ``VecFrameStack`` when ``frame_stack`` > 1 (the policy sees its last
    ``frame_stack`` observations, oldest first, zeros before the reset's); else ``venv``. It
    wraps the residual wrapper, whose base profile reads the current observation alone."""
    if not frame_stack or int(frame_stack) <= 1:
        return venv
    from stable_baselines3.common.vec_env import VecFrameStack

    return VecFrameStack(venv, int(frame_stack))


def load_estimator(spec: str | None, sha256: str | None = None):
    """The lift-off load estimator a config's ``load_estimate`` names (``"default"``: the
    shipped fit; else a path), or None. ``sha256``: the file's digest recorded when the agent
    was trained; another file is refused (the agent would read other inputs)."""
    if not spec:
        return None
    from baselines.load_estimator import load

    est = load(spec)
    if sha256 is not None and est.sha256 != sha256:
        raise ConfigError("load_estimate", f"the agent was trained with the load estimator "
                                           f"of digest {sha256[:12]}..., but {est.path} is "
                                           f"{est.sha256[:12]}...: restore the file it was "
                                           "trained with")
    return est


def wrap_load_estimate(venv, spec: str | None, symmetric: bool = False):
    """``venv`` with the lift-off load estimator's reading appended to every observation
    (:class:`baselines.load_estimator.LoadFeatures`, 4 elements) when ``spec`` names one;
    else ``venv``. ``symmetric``: the reading is the mean over the lift's four mirror images
    (``LiftoffLoadEstimator.estimate_batch(..., symmetric=True)``; config
    ``load_estimate_symmetric``). It wraps the residual wrapper (the base profile reads the
    env's own observation) and is wrapped by the frame stack."""
    est = load_estimator(spec)
    if est is None:
        return venv
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from baselines.load_estimator import LoadFeatures

    inner = venv.observation_space
    k = LoadFeatures.SIZE
    space = gym.spaces.Box(np.concatenate([inner.low, np.full(k, -10.0, np.float32)]),
                           np.concatenate([inner.high, np.full(k, 10.0, np.float32)]),
                           dtype=np.float32)

    class LoadEstimateVecEnv(VecEnvWrapper):
        """Observations with the load estimator's reading of the lift so far appended."""

        def __init__(self, venv):
            super().__init__(venv, observation_space=space)
            task = getattr(venv.unwrapped, "task", None)
            if task is not None:
                est.check(task)
            self.features = LoadFeatures(est, self.num_envs, symmetric)

        def _with(self, obs):
            return np.concatenate([obs, self.features.features()], axis=1).astype(np.float32)

        def reset(self):
            obs = self.venv.reset()
            self.features.start(np.arange(self.num_envs), obs)
            return self._with(obs)

        def step_wait(self):
            obs, rew, done, infos = self.venv.step_wait()
            done = np.asarray(done, dtype=bool)
            if not done.any():
                self.features.push(obs)
                return self._with(obs), rew, done, infos
            # autoreset: a finished lift's last observation is in its info; the observation
            # is the next lift's first
            last = np.array(obs, copy=True)
            ended = [i for i in np.flatnonzero(done) if "terminal_observation" in infos[i]]
            for i in ended:
                last[i] = infos[i]["terminal_observation"]
            self.features.push(last)
            f = self.features.features()
            for i in ended:
                infos[i]["terminal_observation"] = np.concatenate(
                    [last[i], f[i]]).astype(np.float32)
            self.features.start(done, obs[done])
            return self._with(obs), rew, done, infos

    return LoadEstimateVecEnv(venv)


def wrap_agent_inputs(venv, cfg: Mapping[str, Any]):
    """``venv`` as a training config's agent sees and acts on it: the residual action wrapper
    (``residual``), the lift-off reading appended (``load_estimate``,
    ``load_estimate_symmetric``), then the frame stack (``frame_stack``), in that order (what
    :class:`agents.policy.SB3Policy` rebuilds from the run's config)."""
    return wrap_memory(wrap_load_estimate(wrap_residual(venv, cfg.get("residual")),
                                          cfg.get("load_estimate"),
                                          bool(cfg.get("load_estimate_symmetric"))),
                       cfg.get("frame_stack"))


def wrap_residual(venv, spec: Mapping[str, Any] | None):
    """``venv`` with the residual action wrapper when ``spec`` is set (else ``venv``)."""
    if not spec:
        return venv
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ResidualVecEnv(VecEnvWrapper):
        """The applied speed reference is ``clip(base(obs) + scale * action, -1, 1)``: the
        agent learns a correction to a baseline profile (residual RL)."""

        def __init__(self, venv, base, scale: float):
            super().__init__(venv)
            self.base = base
            self.scale = float(scale)
            self._obs = None

        def reset(self):
            obs = self.venv.reset()
            self.base.reset(self.num_envs)
            task = self.venv.unwrapped.task
            if hasattr(self.base, "set_observation_spec") and hasattr(task, "observation_spec"):
                self.base.set_observation_spec(task.observation_spec(0))  # v1: its divisors
            self._obs = obs
            return obs

        def step_async(self, actions):
            base = np.asarray(self.base.act(self._obs), dtype=np.float64).reshape(-1, 1)
            a = np.asarray(actions, dtype=np.float64).reshape(-1, 1)
            self.venv.step_async(np.clip(base + self.scale * a, -1.0, 1.0))

        def step_wait(self):
            obs, rew, done, infos = self.venv.step_wait()
            self._obs = obs
            return obs, rew, done, infos

    base, _ = make_base_policy(spec)
    return ResidualVecEnv(venv, base, float(spec.get("scale", 0.5)))
