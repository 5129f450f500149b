"""How much one lift's outcome moves under perturbations too small for any policy to see.

The wall friction and contact energy (F+C) of a lift in a narrow cell is decided by which
corners touch which walls, and when. :func:`perturbed_runs` runs one policy on ``k`` copies
of a lift that differ by a small, fixed-size perturbation and returns the harness's rows for
all of them (copy 0 unperturbed), so the spread of F+C shows how sensitive the lift is:

* ``"com"``: the load's centre of mass moved by ``size`` m in the horizontal plane, each
  copy in its own random direction (the observing planner reads the X offset to about 2 mm);
* ``"mass"``: the cargo mass scaled by ``1 +- size`` (random sign; the planner reads it to
  about 0.3 %);
* ``"phase"``: the ship's X and Y motion shifted in phase by ``size`` rad, each axis
  earlier or later at random (the same hold motion, ``size / (2 pi f)`` s off);
* ``"gap"``: both gaps scaled by ``1 +- size`` (random sign), the initial offset with them;
* ``"speed"``: the policy's speed reference plus a slow jitter, linear between knots
  :data:`KNOT_PERIOD` apart drawn from N(0, ``size``) (fractions of full speed).

:func:`crane_env.scenario.shift_load` (re-exported here) is the perturbation of one
scenario, shared with the planner ablation (``scripts/planner_ablation.py``, the planner told a
slightly wrong load) and the planner's ensemble.

    from baselines.sensitivity import perturbed_runs
    rows = perturbed_runs("tuned_v1_friction", scenario, kind="com", size=0.002, k=32)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from baselines.base import HoistPolicy, as_policy, lift_starts
from baselines.evaluate import evaluate
from crane_env.scenario import Scenario, shift_load

KINDS = ("com", "mass", "phase", "gap", "speed")
#: time between the speed jitter's knots (s)
KNOT_PERIOD = 1.0


class JitteredPolicy(HoistPolicy):
    """``inner``'s speed reference plus a slow random jitter per env (see the module
    docstring); env 0 of every batch is left unjittered. A row's jitter restarts at its
    reset (its ``time_fraction`` observation goes back)."""

    def __init__(self, inner: Any, size: float, seed: int = 0, control_period: float = 0.1):
        self.inner = as_policy(inner)
        self.name = f"{self.inner.name}+jitter"
        self.size = float(size)
        self.seed = int(seed)
        self.knot_steps = max(1, round(KNOT_PERIOD / control_period))
        self._time_index: int | None = None

    def set_observation_spec(self, spec) -> None:
        if hasattr(self.inner, "set_observation_spec"):
            self.inner.set_observation_spec(spec)
        self._time_index = spec.names.index("time_fraction")

    def reset(self, num_envs: int) -> None:
        self.inner.reset(num_envs)
        self._rng = np.random.default_rng(self.seed)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._last_time: np.ndarray | None = None
        self._knots = np.zeros((num_envs, 2))
        if self._time_index is None:  # no time to see a lift start by: draw them now
            self._new_knots(np.arange(num_envs))

    def _new_knots(self, rows: np.ndarray) -> None:
        fresh = self._rng.normal(0.0, self.size, (len(rows), 2))
        fresh[rows == 0] = 0.0
        self._knots[rows] = fresh

    def act(self, obs: np.ndarray) -> np.ndarray:
        a = self.inner.act(obs)
        if self._time_index is not None:  # a row whose lift has started: a fresh jitter
            t = obs[:, self._time_index].astype(np.float64)
            new = np.flatnonzero(lift_starts(t, self._last_time))
            self._last_time = t
            if new.size:
                self._steps[new] = 0
                self._new_knots(new)
        phase = self._steps % self.knot_steps
        roll = np.flatnonzero((phase == 0) & (self._steps > 0))
        if roll.size:  # the next segment starts where the last one ended
            self._knots[roll, 0] = self._knots[roll, 1]
            self._knots[roll, 1] = self._rng.normal(0.0, self.size, roll.size)
            self._knots[roll[roll == 0], 1] = 0.0
        f = phase / self.knot_steps
        jitter = self._knots[:, 0] * (1.0 - f) + self._knots[:, 1] * f
        self._steps += 1
        return np.clip(a + jitter[:, None], -1.0, 1.0).astype(np.float32)


class _SequencePolicy(HoistPolicy):
    """What the recorded-sequence policies share: an inner policy (the fallback or base) told
    the env's observation spec and reset with them, and each row's step count within its
    lift, restarted where the lift starts (:func:`baselines.base.lift_starts`)."""

    def __init__(self, inner: Any, name: str):
        self.inner = as_policy(inner)
        self.name = name
        self._time_index: int | None = None

    def set_observation_spec(self, spec) -> None:
        if hasattr(self.inner, "set_observation_spec"):
            self.inner.set_observation_spec(spec)
        self._time_index = spec.names.index("time_fraction")

    def reset(self, num_envs: int) -> None:
        self.inner.reset(num_envs)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._last_time: np.ndarray | None = None

    def _step_and_inner(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each row's step within its lift (0 at its first) and the inner policy's actions
        ``(n,)`` on ``obs``; the counts move on by one."""
        if self._time_index is None:
            raise RuntimeError(f"{type(self).__name__} needs the observation spec (a "
                               f"CraneLift-v1 env) to see where a lift starts")
        a = np.asarray(self.inner.act(obs), dtype=np.float64).reshape(len(obs))
        t = obs[:, self._time_index].astype(np.float64)
        self._steps[lift_starts(t, self._last_time)] = 0
        self._last_time = t
        steps = self._steps.copy()
        self._steps += 1
        return steps, a


class ReplayPolicy(_SequencePolicy):
    """A recorded speed-reference sequence flown open loop: step ``k`` of a lift applies
    ``actions[k]`` whatever it observes, and ``fallback``'s action after the sequence ends
    (a lift that runs longer than the recorded one). Replayed on the recorded lift it is that
    lift again; on a perturbed copy, what the same commands do there."""

    def __init__(self, actions: Any, fallback: Any, name: str = "replay"):
        self.actions = np.asarray(actions, dtype=np.float64).ravel()
        if not self.actions.size or not np.all(np.isfinite(self.actions)):
            raise ValueError("ReplayPolicy: actions must be a non-empty sequence of finite "
                             f"speed references, got {self.actions.size} values")
        super().__init__(fallback, name)

    def act(self, obs: np.ndarray) -> np.ndarray:
        steps, out = self._step_and_inner(obs)
        have = steps < self.actions.size
        out[have] = self.actions[steps[have]]
        return out.astype(np.float32)[:, None]


class CorrectionReplayPolicy(_SequencePolicy):
    """Recorded corrections added to a profile, one sequence per env row: row ``i`` applies
    ``clip(base(obs) + corrections[i][k], -1, 1)`` at step ``k`` of its lift (the profile
    alone after its sequence ends). The profile stays closed loop; only the correction is
    open loop. How one lift's planned correction does on another lift."""

    def __init__(self, corrections: Any, base: Any, name: str = "correction replay"):
        seqs = [np.asarray(c, dtype=np.float64).ravel() for c in corrections]
        if not seqs or any(not c.size or not np.all(np.isfinite(c)) for c in seqs):
            raise ValueError("CorrectionReplayPolicy: corrections must be one non-empty "
                             "sequence of finite values per env row")
        # one row per sequence, zero after its end (the profile alone)
        self.table = np.zeros((len(seqs), max(c.size for c in seqs) + 1))
        for i, c in enumerate(seqs):
            self.table[i, :c.size] = c
        super().__init__(base, name)

    def reset(self, num_envs: int) -> None:
        if num_envs != len(self.table):
            raise ValueError(f"CorrectionReplayPolicy holds {len(self.table)} sequences, one "
                             f"per env row; asked to fly {num_envs} rows")
        super().reset(num_envs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        steps, a = self._step_and_inner(obs)
        add = self.table[np.arange(len(obs)), np.minimum(steps, self.table.shape[1] - 1)]
        return np.clip(a + add, -1.0, 1.0).astype(np.float32)[:, None]


def perturbed_copies(scenario: Scenario, *, kind: str, size: float, k: int = 32,
                     seed: int = 0) -> list[Scenario]:
    """``k`` copies of ``scenario``, copy 0 as it is and copies 1..k-1 perturbed by ``kind``
    of ``size`` (see the module docstring; ``"speed"`` leaves the scenario as it is)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if not (isinstance(size, (int, float)) and math.isfinite(size) and size > 0):
        raise ValueError(f"size must be a positive number, got {size!r}")
    if not (isinstance(k, int) and k >= 2):
        raise ValueError(f"k must be an integer >= 2 (copy 0 is the unperturbed lift), got {k!r}")
    if kind == "gap" and size >= 1.0:
        raise ValueError(f"a gap perturbation scales the gaps by 1 +- size; size must be "
                         f"below 1, got {size!r}")
    rng = np.random.default_rng(seed)
    copies = [scenario]
    for _ in range(k - 1):
        if kind == "com":
            copies.append(shift_load(scenario, com_shift=size,
                                     direction=rng.uniform(0.0, 2.0 * math.pi)))
        elif kind == "mass":
            copies.append(shift_load(scenario, mass_factor=1.0 + size * rng.choice((-1, 1))))
        elif kind == "phase":
            px, py, pz = scenario.ship_phase
            sx, sy = size * rng.choice((-1, 1), size=2)
            copies.append(dataclasses.replace(scenario, ship_phase=(px + sx, py + sy, pz)))
        elif kind == "gap":
            f = 1.0 + size * rng.choice((-1, 1))
            ox, oy = scenario.initial_offset
            copies.append(dataclasses.replace(
                scenario, gap_x=scenario.gap_x * f, gap_y=scenario.gap_y * f,
                initial_offset=(ox * f, oy * f)))
        else:
            copies.append(scenario)
    return copies


def perturbed_runs(policy: Any, scenario: Scenario, *, kind: str, size: float, k: int = 32,
                   seed: int = 0, env_kwargs: Mapping[str, Any] | None = None
                   ) -> list[dict]:
    """``k`` lifts of ``scenario`` under ``policy`` in ``CraneLift-v1`` (one batch), copy 0 as
    it is and copies 1..k-1 perturbed by ``kind`` of ``size`` (:func:`perturbed_copies`);
    the harness's rows (:func:`baselines.evaluate.evaluate`), ``episode`` = the copy."""
    copies = perturbed_copies(scenario, kind=kind, size=size, k=k, seed=seed)
    kw = dict(env_kwargs or {})
    pol = as_policy(policy)
    if kind == "speed":
        pol = JitteredPolicy(pol, size, seed, kw.get("control_period") or 0.1)
    return evaluate(pol, copies, env_id="CraneLift-v1", env_kwargs=kw, progress=False,
                    batch=k, name=getattr(pol, "name", None))


__all__ = ["CorrectionReplayPolicy", "JitteredPolicy", "KINDS", "KNOT_PERIOD", "ReplayPolicy",
           "perturbed_copies", "perturbed_runs", "shift_load"]
