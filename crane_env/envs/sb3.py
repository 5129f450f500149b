"""A Stable-Baselines3 ``VecEnv`` over the batched crane task (SB3 does not accept Gymnasium
vector environments).

All sub-environments are rows of one :class:`~crane_env.envs.lift.LiftTask`, advanced by one
kernel call per step. SB3 conventions: a sub-environment that terminates or truncates is reset
in the same step; the returned observation is the new episode's first one, the final one is in
``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` is true when the
episode ended by the time limit and not by termination; at an episode's end
``infos[i]["episode"]`` is SB3's record (``r``: return, ``l``: length, ``t``: wall time since
the VecEnv was made), so SB3 logs ``ep_rew_mean`` without a ``VecMonitor`` (wrapping one
anyway is harmless: it keeps its own). Rewards are float32, dones bool.
``render_mode="rgb_array"``: ``get_images()`` / ``render()`` give the frames (SB3's
``VecVideoRecorder`` records them).
``seed(s)`` seeds sub-environment ``i`` with ``s + i`` at the next :meth:`reset`, which makes it
identical to a :class:`~crane_env.envs.lift.CraneLiftEnv` reset with ``seed = s + i``.

Usage::

    from stable_baselines3 import PPO
    from crane_env.envs.sb3 import CraneLiftSB3VecEnv
    venv = CraneLiftSB3VecEnv(num_envs=16, seed=0)
    PPO("MlpPolicy", venv).learn(100_000)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

from crane_env.envs import DEFAULT_MAX_EPISODE_STEPS
from crane_env.envs.lift import (
    LiftTask,
    as_actions,
    as_scenario,
    check_options,
    env_control_period,
    resolve_config,
    scenario_dict,
)
from crane_env.envs.viewing import RenderMixin, check_render_mode


class _SubEnv:
    """What ``get_attr`` / ``set_attr`` / ``env_method`` see as sub-environment ``i``."""

    render_mode = None

    def __init__(self, owner: CraneLiftSB3VecEnv, index: int):
        self._owner = owner
        self._index = index

    @property
    def scenario(self):
        return self._owner.task.scenarios[self._index]

    @property
    def np_random(self) -> np.random.Generator:
        return self._owner.rngs[self._index]

    @property
    def config(self):
        return self._owner.task.config

    @property
    def reward_weights(self) -> dict:
        return dict(self._owner.task.reward_weights)

    def get_scenario_dict(self) -> dict:
        sc = self.scenario
        return {} if sc is None else scenario_dict(sc)

    def __getattr__(self, name: str) -> Any:
        # attributes shared by all sub-environments live on the owner
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self._owner, name)


class CraneLiftSB3VecEnv(RenderMixin, VecEnv):
    """``num_envs`` lifts as an SB3 ``VecEnv`` (spaces, reward and episode end: see
    :class:`~crane_env.envs.lift.CraneLiftEnv`).

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    seed : int or None
        Seed of the first :meth:`reset` (sub-environment ``i`` gets ``seed + i``).
    max_episode_steps : int or None
        Truncation after this many steps (default 400, as registered); None: never.
    parallel : bool or None
        Multi-threaded kernel; None: from :data:`~crane_env.envs.lift.PARALLEL_THRESHOLD` (4) envs on.
    render_mode : None or "rgb_array"
        ``"rgb_array"``: :meth:`get_images` returns one frame per sub-environment.
    **kwargs
        The other arguments of :class:`~crane_env.envs.lift.CraneLiftEnv`.

    ``set_options({"scenario": ..., "config": ...})`` applies at the next :meth:`reset` (per
    sub-environment for the scenario; the config must be the same for all).
    """

    #: the batched task (``CraneLift-v1``: :class:`~crane_env.envs.lift_v1.LiftTaskV1`)
    task_class: type = LiftTask

    def __init__(self, num_envs: int = 1, *, seed: int | None = None,
                 max_episode_steps: int | None = DEFAULT_MAX_EPISODE_STEPS,
                 parallel: bool | None = None, time_limit: float | None = None,
                 control_period: float | None = None,
                 render_mode: str | None = None, **kwargs: Any):
        render_mode = check_render_mode(render_mode, ("rgb_array",))
        if max_episode_steps is not None and max_episode_steps <= 0:
            max_episode_steps = None
        self.max_episode_steps = max_episode_steps
        # parsed once, for the period and the task
        kwargs["config"] = resolve_config(kwargs.get("config"), kwargs.get("fidelity"))
        control_period = env_control_period(kwargs["config"], control_period)
        if time_limit is None and max_episode_steps is not None:
            time_limit = max_episode_steps * control_period
        self.task = self.task_class(num_envs, time_limit=time_limit,
                                    control_period=control_period, parallel=parallel, **kwargs)
        n = self.task.n
        self.render_mode = render_mode  # before super().__init__, which reads it via get_attr
        self._subs = [_SubEnv(self, i) for i in range(n)]
        self.rngs: list[np.random.Generator] | None = None
        self._actions: np.ndarray | None = None
        obs_space = spaces.Box(self.task.obs_low.copy(), self.task.obs_high.copy(),
                               dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        super().__init__(n, obs_space, act_space)
        self._t_start = time.time()
        self._ep_return = np.zeros(n)
        self._ep_len = np.zeros(n, dtype=np.int64)
        if seed is not None:
            self.seed(seed)

    # ---------------------------------------------------------------- core API
    def reset(self) -> np.ndarray:
        n = self.num_envs
        if self.rngs is None:
            self.rngs = [seeding.np_random(s)[0] for s in self._seeds]
        else:
            for i, s in enumerate(self._seeds):
                if s is not None:
                    self.rngs[i] = seeding.np_random(s)[0]
        configs = [o.get("config") for o in self._options if "config" in o]
        for o in self._options:
            check_options(o)
        if configs:
            if len(configs) != n or any(c is not configs[0] and c != configs[0]
                                        for c in configs):
                raise ValueError("options['config'] must be the same for every sub-environment")
            self.task.set_config(configs[0])
        scenarios = []
        for i in range(n):
            sc = self._options[i].get("scenario")
            scenarios.append(self.task.distribution.sample(self.rngs[i]) if sc is None
                             else as_scenario(sc))
        self.task.reset(np.arange(n), scenarios)
        self.reset_infos = self.task.info_list()
        self._reset_seeds()
        self._reset_options()
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        return self.task.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = as_actions(actions, self.num_envs, ((self.num_envs, 1), (self.num_envs,)))

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("call step_async() before step_wait()")
        if self.rngs is None:
            raise RuntimeError("call reset() before stepping")
        task = self.task
        a = self._actions
        self._actions = None
        clipped = np.clip(a, -1.0, 1.0)
        task.action_clipped += clipped != a
        terminated = task.step(clipped)
        if self.max_episode_steps is not None:
            truncated = (task.steps >= self.max_episode_steps) & ~terminated
        else:
            truncated = np.zeros(self.num_envs, dtype=bool)
        dones = terminated | truncated
        obs = task.obs.copy()
        rewards = task.reward.astype(np.float32)
        infos = task.info_list()
        trunc_list = truncated.tolist()
        for i, info in enumerate(infos):
            info["TimeLimit.truncated"] = trunc_list[i]
        self._ep_return += task.reward  # float64, before the finished rows are reset
        self._ep_len += 1
        if dones.any():
            rows = np.flatnonzero(dones)
            now = round(time.time() - self._t_start, 6)
            for i in rows:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["episode"] = {"r": float(self._ep_return[i]),
                                       "l": int(self._ep_len[i]), "t": now}
            self._ep_return[rows] = 0.0
            self._ep_len[rows] = 0
            self.task.reset(rows, [task.distribution.sample(self.rngs[i]) for i in rows])
            obs[rows] = task.obs[rows]
            reset_infos = task.info_list()
            for i in rows:
                self.reset_infos[i] = reset_infos[i]
        return obs, rewards, dones, infos

    def close(self) -> None:
        pass

    # ---------------------------------------------------------------- attributes
    def _indices(self, indices: None | int | Sequence[int]) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return [int(i) for i in indices]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode":
            return [self.render_mode for _ in self._indices(indices)]
        return [getattr(self._subs[i], attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        idx = self._indices(indices)
        if isinstance(getattr(_SubEnv, attr_name, None), property):
            raise AttributeError(f"{attr_name!r} cannot be set per sub-environment; use "
                                 "set_options() for the scenario and config of the next reset")
        if len(idx) != self.num_envs:
            raise AttributeError(f"{attr_name!r} is shared by all sub-environments; set it for "
                                 "all of them (indices=None)")
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [getattr(self._subs[i], method_name)(*method_args, **method_kwargs)
                for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self):
        if self.render_mode == "rgb_array":
            return self._frames(range(self.num_envs))
        return [None for _ in range(self.num_envs)]


class CraneLiftV1SB3VecEnv(CraneLiftSB3VecEnv):
    """``CraneLift-v1`` as an SB3 ``VecEnv``: :class:`CraneLiftSB3VecEnv` over
    :class:`~crane_env.envs.lift_v1.LiftTaskV1` (the extra arguments of
    :class:`~crane_env.envs.lift_v1.CraneLiftV1Env` pass through), with the same
    ``"episode"`` records at episode ends."""

    @property
    def task_class(self):
        from crane_env.envs.lift_v1 import LiftTaskV1

        return LiftTaskV1


__all__ = ["CraneLiftSB3VecEnv", "CraneLiftV1SB3VecEnv"]
