"""A model-predictive planner for ``CraneLift-v1``: what feedback on the whole state can reach.

Every ``replan`` seconds the planner copies the lift's exact state (``get_state``) into the
rows of a batched :class:`~crane_env.envs.lift_v1.LiftTaskV1` and optimises the speed reference
over the next ``horizon`` seconds by the cross-entropy method: ``candidates`` sequences of
speed levels at ``knots`` equally spaced times (linear between them), rolled out together
through the batch kernel (one numba call per control step, no Python loop per RK4 step), scored
by the reward preset's return over the horizon, and refitted to the best ``elite`` for
``iterations`` rounds. The first ``replan`` seconds of the best sequence are applied; the next
plan starts from the rest of it.

With ``base`` set (a policy name, e.g. ``"tuned_v1_friction"``), the planner optimises a
correction to that profile instead: the applied reference is ``clip(base(obs) + delta(t))``
with ``delta`` in ``[-delta_max, delta_max]`` sampled the same way, starting from 0, so the
profile itself is always a candidate (the rollouts run the profile on their own observations,
its rate-limiter state copied from the real lift at each plan).

This is the **oracle** planner: its rollouts use the true scenario (mass, centre-of-mass offset,
gaps, ship motion) and the exact state, so it bounds what a policy with full knowledge could
save. A planner that estimates the scenario from the observation alone is not implemented.

    from baselines.planner import Planner, evaluate_planner
    rows = evaluate_planner(get_scenario_set("heldout", 8), Planner())
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_env.envs import spec as S
from crane_env.envs.lift_v1 import CraneLiftV1Env, LiftTaskV1
from crane_env.scenario import Scenario


@dataclass
class Planner:
    """Cross-entropy MPC over speed-level sequences (see the module docstring).

    Attributes: ``horizon`` and ``replan`` in s (multiples of the control period),
    ``knots`` (speed levels per horizon), ``candidates`` (rollouts per iteration),
    ``elite``, ``iterations``, ``sigma`` (initial spread of the levels), ``v_min`` / ``v_max``
    (range of the levels, fractions of full speed), ``seed``.
    """

    horizon: float = 3.0
    replan: float = 1.0
    knots: int = 4
    candidates: int = 24
    elite: int = 6
    iterations: int = 2
    sigma: float = 0.25
    v_min: float = 0.7
    v_max: float = 1.0
    seed: int = 0
    base: str | None = None
    delta_max: float = 0.3

    def __post_init__(self):
        for name in ("horizon", "replan", "sigma"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"Planner.{name} must be a positive number, got {v!r}")
        if self.replan > self.horizon:
            raise ValueError(f"Planner.replan ({self.replan}) must not exceed the horizon "
                             f"({self.horizon})")
        for name in ("knots", "candidates", "elite", "iterations"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"Planner.{name} must be a positive integer, got {v!r}")
        if not self.elite <= self.candidates:
            raise ValueError("Planner.elite must not exceed Planner.candidates")
        if not 0.0 <= self.v_min < self.v_max <= 1.0:
            raise ValueError("Planner needs 0 <= v_min < v_max <= 1")
        if not 0.0 < self.delta_max <= 1.0:
            raise ValueError("Planner.delta_max must lie in (0, 1]")


def _sequences(levels: np.ndarray, steps: int) -> np.ndarray:
    """Per-step actions ``(k, steps)`` linear between the knot levels ``(k, knots)``."""
    knots = levels.shape[1]
    x = np.linspace(0.0, knots - 1, steps)
    i = np.minimum(np.floor(x).astype(int), knots - 2) if knots > 1 else np.zeros(steps, int)
    if knots == 1:
        return np.repeat(levels, steps, axis=1)
    frac = x - i
    return levels[:, i] * (1.0 - frac) + levels[:, i + 1] * frac


def _tile(policy, k: int):
    """A copy of a (one-env) profile with its per-env state repeated for ``k`` rows."""
    sim = copy.deepcopy(policy)
    for name, v in vars(sim).items():
        if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == 1:
            setattr(sim, name, np.repeat(v, k, axis=0))
    sim._n = k
    return sim


def plan_lift(scenario: Scenario, planner: Planner | None = None,
              env_kwargs: Mapping[str, Any] | None = None,
              max_steps: int = 400) -> dict[str, Any]:
    """Lift ``scenario`` under the planner in a :class:`CraneLiftV1Env`; returns the final
    ``info``, the applied actions with the observations they were taken on (and, with a base,
    the base profile's actions), and the cost figures (wall time, rollout steps)."""
    planner = planner or Planner()
    kw = dict(env_kwargs or {})
    env = CraneLiftV1Env(**kw)
    obs, info = env.reset(seed=0, options={"scenario": scenario})
    period = env.task.control_period
    h_steps = max(1, round(planner.horizon / period))
    r_steps = max(1, round(planner.replan / period))
    sim = LiftTaskV1(planner.candidates, parallel=False, **kw)
    sim.reset(range(planner.candidates), [scenario] * planner.candidates)
    rng = np.random.default_rng(planner.seed)
    base = None
    if planner.base is not None:
        from baselines.base import as_policy

        base = as_policy(planner.base)
        base.reset(1)
        if hasattr(base, "set_observation_spec"):
            base.set_observation_spec(env.observation_spec())
        lo, hi = -planner.delta_max, planner.delta_max
        mean = np.zeros(planner.knots)
    else:
        lo, hi = planner.v_min, planner.v_max
        mean = np.full(planner.knots, planner.v_max)
    actions: list[float] = []
    observations: list[np.ndarray] = []  # the observation each action was taken on
    base_actions: list[float] = []  # the base profile's action there (with a base)
    rollout_steps = 0
    t0 = time.perf_counter()
    done = False
    while not done and len(actions) < max_steps:
        state = env.get_state()
        sd = np.full(planner.knots, planner.sigma)
        best_seq, best_ret = None, -math.inf
        for _ in range(planner.iterations):
            levels = np.clip(mean + sd * rng.standard_normal((planner.candidates,
                                                              planner.knots)), lo, hi)
            levels[0] = np.clip(mean, lo, hi)  # keep the current plan
            seqs = _sequences(levels, h_steps)
            sim.set_state(range(planner.candidates), state)
            bsim = None if base is None else _tile(base, planner.candidates)
            ret = np.zeros(planner.candidates)
            alive = np.ones(planner.candidates, dtype=bool)
            for k in range(h_steps):
                a = seqs[:, k]
                if bsim is not None:
                    a = np.clip(bsim.act(sim.obs)[:, 0] + a, -1.0, 1.0)
                term = sim.step(np.where(alive, a, 0.0))
                ret += np.where(alive, sim.reward, 0.0)
                alive &= ~term
                rollout_steps += planner.candidates
                if not alive.any():
                    break
            order = np.argsort(-ret)
            if ret[order[0]] > best_ret:
                best_ret, best_seq = ret[order[0]], seqs[order[0]]
            elite = levels[order[:planner.elite]]
            mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.02
        for k in range(r_steps):
            a = float(best_seq[k])
            observations.append(obs.copy())
            if base is not None:
                b = float(base.act(obs[None])[0, 0])
                base_actions.append(b)
                a = float(np.clip(b + a, -1.0, 1.0))
            obs, _, term, _, info = env.step(np.array([a], dtype=np.float32))
            actions.append(a)
            if term or len(actions) >= max_steps:
                done = True
                break
        # the next plan starts from the rest of this one
        rest = best_seq[r_steps:]
        if rest.size:
            mean = np.interp(np.linspace(0, rest.size - 1, planner.knots),
                             np.arange(rest.size), rest)
    wall = time.perf_counter() - t0
    return {"info": info, "actions": np.array(actions), "observations": np.array(observations),
            "base_actions": np.array(base_actions), "wall_time": wall,
            "rollout_steps": rollout_steps, "steps": len(actions)}


def evaluate_planner(scenarios: Sequence[Scenario], planner: Planner | None = None, *,
                     env_kwargs: Mapping[str, Any] | None = None, name: str = "planner_oracle"
                     ) -> list[dict]:
    """One row per lift in the harness's format (:func:`baselines.evaluate.evaluate` with
    ``env_id="CraneLift-v1"``), so :func:`baselines.evaluate.paired` compares it with the
    profiles; plus ``wall_time`` (s) and ``rollouts_per_s`` (rollout env steps per second)."""
    rows = []
    for i, sc in enumerate(scenarios):
        out = plan_lift(sc, planner, env_kwargs)
        info = out["info"]
        ok = bool(info["is_success"])
        rows.append({
            "policy": name, "episode": i, "cargo_mass_t": sc.cargo_mass / 1e3,
            "success": ok, "failure": S.FAILURES[info["failure"]] or ("" if ok else "time_limit"),
            "lift_time": info["ep_lift_time"] if ok else math.nan,
            "friction_energy": info["ep_friction_energy"] / 1e3,
            "contact_energy": info["ep_contact_energy"] / 1e3,
            "fc_energy": info["ep_fc_energy"] / 1e3,
            "peak_power_1ms": info["ep_peak_motor_power"] / 1e3,
            "peak_tension_factor": info["ep_peak_tension_factor"],
            "peak_acc_z": info["ep_peak_acc_z"], "exit_sway_speed": info["ep_exit_sway_speed"],
            "cost": info["ep_cost"], "wall_time": out["wall_time"],
            "rollouts_per_s": out["rollout_steps"] / out["wall_time"]})
    return rows


__all__ = ["Planner", "evaluate_planner", "plan_lift"]
