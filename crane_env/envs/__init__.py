"""Gymnasium and Stable-Baselines3 environments over the batched crane kernel.

* :class:`~crane_env.envs.lift.CraneLiftEnv`: the Gymnasium environment ``CraneLift-v0``;
* :class:`~crane_env.envs.vector.CraneLiftVectorEnv`: its natively batched Gymnasium
  ``VectorEnv`` (``gymnasium.make_vec("CraneLift-v0", num_envs=64)``);
* :class:`~crane_env.envs.sb3.CraneLiftSB3VecEnv`: an SB3 ``VecEnv`` over the same batch;
* :class:`~crane_env.envs.lift.LiftTask`: the one batched implementation of the task
  (observation, reward, termination) that all three share;
* ``CraneLift-v1`` (:mod:`crane_env.envs.lift_v1`, defined by :mod:`crane_env.envs.spec`):
  :class:`~crane_env.envs.lift_v1.CraneLiftV1Env`,
  :class:`~crane_env.envs.vector.CraneLiftV1VectorEnv`,
  :class:`~crane_env.envs.sb3.CraneLiftV1SB3VecEnv` over
  :class:`~crane_env.envs.lift_v1.LiftTaskV1`.

This module imports nothing heavy: the classes load on first attribute access, so that
``crane_env`` can call :func:`register_envs` at import time cheaply.
"""

from __future__ import annotations

import importlib
from typing import Any

ENV_ID = "CraneLift-v0"
ENV_ID_V1 = "CraneLift-v1"
#: registered episode length in control steps (400 x 0.1 s = 40 s of simulated time)
DEFAULT_MAX_EPISODE_STEPS = 400

_LAZY = {
    "CraneLiftEnv": "crane_env.envs.lift",
    "LiftTask": "crane_env.envs.lift",
    "CraneLiftVectorEnv": "crane_env.envs.vector",
    "CraneLiftSB3VecEnv": "crane_env.envs.sb3",
    "CraneLiftV1Env": "crane_env.envs.lift_v1",
    "LiftTaskV1": "crane_env.envs.lift_v1",
    "CraneLiftV1VectorEnv": "crane_env.envs.vector",
    "CraneLiftV1SB3VecEnv": "crane_env.envs.sb3",
    "ScenarioDistribution": "crane_env.envs.distribution",
    "DEFAULT_DISTRIBUTION": "crane_env.envs.distribution",
}


#: id -> (entry point, vector entry point) of the registered environments
_ENTRY_POINTS = {
    ENV_ID: ("crane_env.envs.lift:CraneLiftEnv", "crane_env.envs.vector:CraneLiftVectorEnv"),
    ENV_ID_V1: ("crane_env.envs.lift_v1:CraneLiftV1Env",
                "crane_env.envs.vector:CraneLiftV1VectorEnv"),
}


def register_envs() -> None:
    """Register ``CraneLift-v0`` and ``CraneLift-v1`` with Gymnasium (idempotent)."""
    import gymnasium

    for env_id, (entry, vector_entry) in _ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, vector_entry_point=vector_entry,
                               max_episode_steps=DEFAULT_MAX_EPISODE_STEPS)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["DEFAULT_MAX_EPISODE_STEPS", "ENV_ID", "ENV_ID_V1", "register_envs", *_LAZY]
