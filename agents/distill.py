"""Behaviour cloning of the planner: a network that predicts the oracle planner's correction to
a base profile from the observation alone.

:func:`collect` plans lifts with :class:`baselines.planner.Planner` around a base profile and
keeps ``(observation, correction)`` pairs; :func:`fit` trains a small MLP on them (mean squared
error, Adam, full batch, seeded); :class:`DistilledPolicy` applies
``clip(base(obs) + net(obs), -1, 1)`` and is saved to / loaded from a directory
(``distilled.pt``: the weights, the observation statistics, the base's family and parameters).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import HoistPolicy
from crane_env.io import atomic_path, atomic_write_text
from crane_env.scenario import Scenario


def collect(scenarios: Sequence[Scenario], base: str, planner_kwargs: dict | None = None,
            env_kwargs: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(obs (N, OBS_DIM), correction (N,))`` of the planner around ``base`` on the lifts."""
    from baselines.planner import Planner, plan_lift

    planner = Planner(base=base, **(planner_kwargs or {}))
    xs, ys = [], []
    for sc in scenarios:
        out = plan_lift(sc, planner, env_kwargs)
        xs.append(out["observations"])
        ys.append(out["actions"] - out["base_actions"])
    return np.concatenate(xs), np.concatenate(ys)


def _net(n_in: int, hidden: int, limit: float):
    import torch.nn as nn

    class Net(nn.Module):
        def __init__(self):
            super().__init__()
            self.body = nn.Sequential(nn.Linear(n_in, hidden), nn.Tanh(), nn.Linear(hidden, hidden),
                                      nn.Tanh(), nn.Linear(hidden, 1), nn.Tanh())
            self.limit = limit

        def forward(self, x):
            return self.limit * self.body(x)[:, 0]

    return Net()


def fit(x: np.ndarray, y: np.ndarray, *, limit: float = 0.3, hidden: int = 64,
        epochs: int = 1500, lr: float = 3e-3, seed: int = 0) -> dict[str, Any]:
    """Train the correction network; returns its state (weights, statistics, settings)."""
    import torch

    torch.manual_seed(seed)
    mean = x.mean(axis=0)
    std = x.std(axis=0) + 1e-6
    xt = torch.as_tensor((x - mean) / std, dtype=torch.float32)
    yt = torch.as_tensor(np.clip(y, -limit, limit), dtype=torch.float32)
    net = _net(x.shape[1], hidden, limit)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    for _ in range(epochs):
        opt.zero_grad()
        loss = torch.mean((net(xt) - yt) ** 2)
        loss.backward()
        opt.step()
    return {"state": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "mean": mean, "std": std, "limit": limit, "hidden": hidden,
            "n_in": int(x.shape[1]), "loss": float(loss.detach()), "samples": int(len(x)),
            "target_var": float(np.var(np.clip(y, -limit, limit)))}


class DistilledPolicy(HoistPolicy):
    """``clip(base(obs) + net(obs), -1, 1)`` on ``CraneLift-v1`` observations."""

    def __init__(self, model: dict[str, Any], base_family: str, base_params: dict[str, float],
                 name: str = "bc_planner"):
        import torch

        from baselines.tuning_v1 import make_profile

        self.name = name
        self.model = model
        self.base_family, self.base_params = base_family, dict(base_params)
        self.base = make_profile(base_family, base_params)
        self.net = _net(model["n_in"], model["hidden"], model["limit"])
        self.net.load_state_dict(model["state"])
        self.net.eval()
        self._torch = torch

    def set_observation_spec(self, spec) -> None:
        self.base.set_observation_spec(spec)

    def reset(self, num_envs: int) -> None:
        self.base.reset(num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        b = np.asarray(self.base.act(obs), dtype=np.float64)[:, 0]
        x = (obs - self.model["mean"]) / self.model["std"]
        with self._torch.no_grad():
            d = self.net(self._torch.as_tensor(x, dtype=self._torch.float32)).numpy()
        return np.clip(b + d, -1.0, 1.0).astype(np.float32)[:, None]

    def save(self, directory: str | Path) -> Path:
        import torch

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        with atomic_path(directory / "distilled.pt") as tmp:
            torch.save(self.model, tmp)
        atomic_write_text(directory / "base.json", json.dumps(
            {"family": self.base_family, "params": self.base_params}, indent=2) + "\n")
        return directory

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> DistilledPolicy:
        import torch

        directory = Path(directory)
        model = torch.load(directory / "distilled.pt", weights_only=False)
        base = json.loads((directory / "base.json").read_text())
        return cls(model, base["family"], base["params"], name=name or directory.name)


__all__ = ["DistilledPolicy", "collect", "fit"]
