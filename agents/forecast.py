"""A model forecast as policy input: what the nominal model says the next seconds of the lift
will cost if the policy stops correcting its base profile now.

The observing planner (:mod:`baselines.planner`) decides from rollouts of a nominal model of
the lift; a network of the observation alone has to infer from the present state when a
corner will hit a wall in one to three seconds. :class:`ForecastMemory` hands it that
inference: per env row it keeps the observing planner's model of the lift (the scenario read
from the first observation and the lift-off load estimator, run through the actions applied
so far, with the container's observed lateral state put in, as
:func:`baselines.planner._observed_state` does) and rolls it forward ``horizon`` seconds under
the base profile alone, one rollout per control step for all rows together (one numba call per
control step of the horizon). Its features are the rollout's wall friction and contact energy
in ``bins`` equal windows (``log1p(E / 10 J)``), the share of the horizon before the model's
lift ends, a flag (0 before the load estimate is final, at 1.5 s, and after the model's lift
ended) and the lift-off estimator's four load features (:class:`agents.distill.LiftoffMemory`).

One rollout of ``horizon / control_period`` steps per control step is ``bins``-independent
compute: with the defaults 30 model steps per 0.1 s of lift, a fifth of the observing
planner's (24 candidates x 2 iterations x 30 steps per 1 s plan, more during the lift-off).

The policy must tell the memory the actions it applied (:meth:`ForecastMemory.record`, which
:class:`agents.distill.DistilledPolicy` does); :func:`agents.distill.inputs` takes a recorded
lift's actions for the same purpose.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

#: J; the energy scale of the features' log1p
ENERGY_SCALE = 10.0


class ForecastMemory:
    """The base profile's forecast F+C over the next ``horizon`` s, per env row (see the
    module docstring). ``params`` and ``spreader_mass``: the crane's packed parameters and
    spreader mass (the load reading's geometry), ``base_family`` / ``base_params``: the
    profile the rollouts fly, ``env_kwargs``: the nominal model's env arguments (its reward
    preset, config, fidelity), ``sha256``: the lift-off load estimator's digest."""

    def __init__(self, params: np.ndarray, spreader_mass: float, base_family: str,
                 base_params: dict[str, float], *, horizon: float = 3.0, bins: int = 30,
                 env_kwargs: dict[str, Any] | None = None, sha256: str | None = None):
        from agents.envs import load_estimator
        from baselines.load_estimator import LoadReader

        if not (isinstance(bins, (int, np.integer)) and bins >= 1):
            raise ValueError(f"ForecastMemory: bins must be a positive integer, got {bins!r}")
        if not (isinstance(horizon, (int, float)) and math.isfinite(horizon) and horizon > 0):
            raise ValueError(f"ForecastMemory: horizon must be a time > 0 (s), got {horizon!r}")
        self.params = np.asarray(params, dtype=np.float64).copy()
        self.spreader_mass = float(spreader_mass)
        self.base_family, self.base_params = base_family, dict(base_params)
        self.horizon, self.bins = float(horizon), int(bins)
        self.env_kwargs = dict(env_kwargs or {})
        self.est = load_estimator("default", sha256)
        self._reader = LoadReader(self.est)
        self.DIM = 4 + 2 + self.bins
        self.spec = None
        self._n = 0

    @classmethod
    def of_env(cls, env, base_family: str, base_params: dict[str, float],
               **kw) -> ForecastMemory:
        """The memory of a :class:`~crane_env.envs.lift_v1.CraneLiftV1Env`'s crane."""
        return cls(env.task.ps[0], env.task.config.container.spreader_mass, base_family,
                   base_params, env_kwargs={"reward_preset": env.task.reward_preset}, **kw)

    # ------------------------------------------------------------------ set-up
    def set_observation_spec(self, spec) -> None:
        self.spec = spec
        self._n = 0

    def reset(self, num_envs: int) -> None:
        self._n = 0
        self._reader.reset()

    def _build(self, n: int) -> None:
        from baselines.tuning_v1 import make_profile
        from crane_env.envs.lift_v1 import LiftTaskV1
        from crane_env.scenario import Scenario

        self.twin = LiftTaskV1(n, parallel=False, **self.env_kwargs)
        self.sim = LiftTaskV1(n, parallel=False, **self.env_kwargs)
        self._one = LiftTaskV1(1, parallel=False, **self.env_kwargs)
        for task in (self.twin, self.sim):
            task.reset(range(n), [Scenario()] * n)
        self.est.check(self.twin)
        self.steps_h = max(1, round(self.horizon / self.twin.control_period))
        if self.steps_h % self.bins:
            raise ValueError(f"ForecastMemory: the horizon's {self.steps_h} control steps do "
                             f"not split into {self.bins} equal bins")
        self.base = make_profile(self.base_family, self.base_params)
        self.base.set_observation_spec(self.spec)
        self.base.reset(n)
        self._scen: list[Any] = [None] * n  # each row's ScenarioEstimator
        self._acts: list[list[float]] = [[] for _ in range(n)]
        self._live = np.zeros(n, dtype=bool)  # the twin row runs the row's lift
        self._ended = np.zeros(n, dtype=bool)  # the model's lift ended before the real one
        self._pending: np.ndarray | None = None  # the actions recorded since the last features
        self._last_t: np.ndarray | None = None
        self._n = n

    def record(self, actions: np.ndarray) -> None:
        """The actions ``(n,)`` or ``(n, 1)`` applied on the observations of the last
        :meth:`features` call."""
        self._pending = np.asarray(actions, dtype=np.float64).reshape(-1).copy()

    # ------------------------------------------------------------------ features
    def features(self, obs: np.ndarray) -> np.ndarray:
        """``(n, DIM)``: per row, the load features, the flag, the share of the horizon the
        model's lift lasts and the ``bins`` forecast energies (zeros but the load features
        while the flag is 0)."""
        from baselines.base import lift_starts
        from baselines.load_estimator import from_targets
        from baselines.planner import ScenarioEstimator, inject_observed_state

        if self.spec is None:
            raise RuntimeError("ForecastMemory needs the env's observation spec first "
                               "(set_observation_spec)")
        obs = np.asarray(obs, dtype=np.float64)
        n = len(obs)
        if n != self._n:
            self._build(n)
            self._pending, self._last_t = None, None
        load = self._reader.read(obs)
        t = self.spec.physical(obs, "time_fraction")
        new = lift_starts(t, self._last_t)
        self._last_t = t.copy()
        if self._pending is not None and len(self._pending) != n:
            raise ValueError(f"ForecastMemory: {len(self._pending)} actions recorded for "
                             f"{n} rows")
        # the twin rows advance by the actions applied since the last call
        go = self._live & ~new
        if self._pending is not None and go.any():
            term = self.twin.step(np.where(go, self._pending, 0.0))
            self._ended |= go & term
            self._live &= ~(go & term)
        for i in np.flatnonzero(~new):
            if self._pending is not None:
                self._acts[i].append(float(self._pending[i]))
        self._pending = None
        for i in np.flatnonzero(new):
            est = ScenarioEstimator(self.spec, self.params, self.spreader_mass)
            est.start(obs[i])
            self._scen[i] = est
            self._acts[i] = []
            self._live[i] = self._ended[i] = False
        final = self._reader._f.count >= self._reader._f.depth
        for i in np.flatnonzero(final & ~self._live & ~self._ended):
            self._start_twin(i, from_targets(load[i:i + 1, 1:])[0])
        out = np.zeros((n, self.DIM))
        out[:, :4] = load
        rows = np.flatnonzero(self._live)
        sim = self.sim
        bsim = copy.deepcopy(self.base)  # (its rate limiter after the last observation)
        self.base.act(obs)
        if rows.size == 0:
            return out
        for i in rows:
            st = self.twin.get_state(int(i))
            sim.set_state(int(i), st)
            inject_observed_state(sim, int(i), obs[i], self.spec)
            sim.obs[i] = obs[i].astype(np.float32)
        alive = np.zeros(n, dtype=bool)
        alive[rows] = True
        energy = np.zeros((n, self.steps_h))
        fc = _fc_column()
        before = sim._fs[:, fc].copy()
        lasted = np.zeros(n)
        for k in range(self.steps_h):
            a = bsim.act(sim.obs)[:, 0].astype(np.float64)
            term = sim.step(np.where(alive, a, 0.0))
            now = sim._fs[:, fc].copy()
            energy[:, k] = np.where(alive, now - before, 0.0)
            before = now
            lasted += alive
            alive &= ~term
            if not alive.any():
                break
        per = self.steps_h // self.bins
        e_bins = energy.reshape(n, self.bins, per).sum(axis=2)  # J
        out[rows, 4] = 1.0
        out[rows, 5] = lasted[rows] / self.steps_h
        out[rows, 6:] = np.log1p(np.maximum(e_bins[rows], 0.0) / ENERGY_SCALE)
        return out

    def _start_twin(self, i: int, load: np.ndarray) -> None:
        """Row ``i``'s model: its estimated scenario from the reset through its actions."""
        sc = self._scen[i].scenario(load)
        one = self._one
        one.reset([0], [sc])
        for a in self._acts[i]:
            if one.step_one(a):
                self._ended[i] = True
                return
        self.twin.set_state(i, one.get_state(0))
        self._live[i] = True

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "forecast", "params": self.params, "spreader_mass": self.spreader_mass,
                "base_family": self.base_family, "base_params": self.base_params,
                "horizon": self.horizon, "bins": self.bins, "env_kwargs": self.env_kwargs,
                "sha256": self.est.sha256}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ForecastMemory:
        return cls(d["params"], d["spreader_mass"], d["base_family"], d["base_params"],
                   horizon=d["horizon"], bins=d["bins"], env_kwargs=d["env_kwargs"],
                   sha256=d["sha256"])


def _fc_column() -> int:
    """The task's column of the episode's wall friction and contact energy (J, the energy
    ledger's), whatever the reward preset."""
    from crane_env.envs import task_kernel_v1 as TK

    return TK.F_EP + TK.E_FC


__all__ = ["ForecastMemory"]
