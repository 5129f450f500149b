r"""Handcrafted hoist-speed profiles: what a crane engineer would program into the drive.

Every profile is a :class:`~baselines.base.HoistPolicy` over ``CraneLift-v0`` observations and
reads only a few of them (the same features in the environment and, through
:func:`~baselines.base.as_controller`, in :func:`crane_env.simulate`):

==========  ======================================  =========================================
feature     from                                    unit
==========  ======================================  =========================================
t           obs[24] x ``time_limit`` (40 s)         s since the start of the lift
h           obs[0] x ``depth`` (10 m)               m of hook travel (drum-derived)
margin      obs[20:24] x 0.1                        m from each wall to the container (< 0:
                                                    contact)
ship_v      obs[18:20] x 0.1                        m/s, the cell's (ship's) velocity X, Y
==========  ======================================  =========================================

Speeds are fractions of the full speed (the action: 1.0 = synchronous motor speed, about
0.70 m/s of hook speed in the paper profile, :data:`~baselines.base.PAPER_FULL_SPEED`);
accelerations are in full speed per second (1/s; x 0.70 for m/s^2) and jerks in 1/s^2. The
drive itself ramps from 0 to full speed in 0.7 s (1.43 /s), so an acceleration limit above
that is the drive's. Parameters may also be arrays of one value per env (used by the tuner to
evaluate a whole population in one batch).

Rate limits act on the commanded reference, sampled at the control instants ``t_k``:
``|u_k - u_{k-1}| <= accel (t_k - t_{k-1})`` and, with a jerk limit,
``|(u_k - u_{k-1}) - (u_{k-1} - u_{k-2})| <= jerk dt^2``; the reference starts from 0 at
``t = 0`` (the motor is at rest), so a rate-limited profile commands 0 in its first period.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import (
    DEFAULT_TIME_LIMIT,
    PAPER_DEPTH,
    PAPER_FULL_SPEED,
    HoistPolicy,
    lift_starts,
)
from crane_env.envs.lift import O_HOIST, O_MARGIN, O_SHIPV, O_TIME

TUNED_PATH = Path(__file__).with_name("tuned.json")
INF = math.inf


class Profile(HoistPolicy):
    """Base of the profiles: parameters, features, per-env state and the rate limiter.

    Subclasses set :attr:`PARAMS` (name -> (default, unit, meaning)) and implement
    :meth:`target` (the unlimited speed reference per env); the ``accel`` and ``jerk``
    parameters, where a profile has them, limit the commanded reference.

    Parameters
    ----------
    name : str, optional
        Name in tables (the class's :attr:`NAME` by default).
    time_limit : float
        The environment's ``time_limit`` (s), the divisor of obs[24].
    depth : float
        Hold depth (m), the divisor of obs[0] (10 m in the paper profile).
    **params
        Overrides of :attr:`PARAMS` (floats, or arrays of one value per env).
    """

    NAME = "profile"
    PARAMS: dict[str, tuple[float, str, str]] = {}

    def __init__(self, name: str | None = None, *, time_limit: float = DEFAULT_TIME_LIMIT,
                 depth: float = PAPER_DEPTH, **params: Any):
        self.name = name or self.NAME
        self.time_limit = float(time_limit)
        self.depth = float(depth)
        unknown = set(params) - set(self.PARAMS)
        if unknown:
            raise ValueError(f"{type(self).__name__}: unknown parameters {sorted(unknown)}; "
                             f"allowed: {', '.join(self.PARAMS)}")
        self.params: dict[str, Any] = {k: v[0] for k, v in self.PARAMS.items()}
        for k, v in params.items():
            self.params[k] = float(v) if np.ndim(v) == 0 else np.asarray(v, dtype=np.float64)
        self._n = 0
        self.reset(1)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v:g}" if np.ndim(v) == 0 else f"{k}=array" for k, v in
                         self.params.items())
        return f"{type(self).__name__}({args})"

    # -------------------------------------------------------------- state
    def reset(self, num_envs: int) -> None:
        n = int(num_envs)
        self._n = n
        self._t = np.full(n, -INF)  # time of the previous command
        self._u = np.zeros(n)  # previous command
        self._du = np.zeros(n)  # rate of the previous command (1/s)

    def _p(self, key: str) -> Any:
        return self.params[key]

    # -------------------------------------------------------------- features
    def set_observation_spec(self, spec) -> None:
        """Read the features of ``CraneLift-v1`` observations through ``spec`` (a
        :class:`crane_env.envs.spec.ObservationSpec`: indices and the divisors of the env's
        own parameter set, so a deeper hold or a faster hook scale correctly); ``None``:
        ``CraneLift-v0`` observations with the paper's divisors."""
        self._spec = spec

    def features(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        spec = getattr(self, "_spec", None)
        if spec is not None:
            return spec.features(obs)
        o = np.asarray(obs, dtype=np.float64)
        return {"t": o[:, O_TIME] * self.time_limit, "h": o[:, O_HOIST] * self.depth,
                "margin": o[:, O_MARGIN:O_MARGIN + 4] * 0.1,
                "ship_v": o[:, O_SHIPV:O_SHIPV + 2] * 0.1}

    def target(self, f: dict[str, np.ndarray]) -> np.ndarray:
        raise NotImplementedError

    # -------------------------------------------------------------- act
    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if obs.ndim == 1:
            obs = obs[None]
        n = len(obs)
        if n != self._n:
            self.reset(n)
        f = self.features(obs)
        t = f["t"]
        new = lift_starts(t, self._t)
        if new.any():
            self._t[new] = 0.0
            self._u[new] = 0.0
            self._du[new] = 0.0
        target = np.broadcast_to(np.asarray(self.target(f), dtype=np.float64), (n,))
        u = self._limit(target, t)
        self._t = t.copy()
        self._u = u
        return np.clip(u, -1.0, 1.0).astype(np.float32)[:, None]

    def _rate_limits(self) -> tuple[Any, Any]:
        """The acceleration and jerk limits (inf: none)."""
        return self.params.get("accel", INF), self.params.get("jerk", INF)

    def _limit(self, target: np.ndarray, t: np.ndarray) -> np.ndarray:
        acc, jrk = self._rate_limits()
        accel = np.broadcast_to(np.asarray(acc, float), target.shape)
        jerk = np.broadcast_to(np.asarray(jrk, float), target.shape)
        dt = t - self._t
        u0, du0 = self._u, self._du
        out = target.copy()
        lim = np.isfinite(accel) | np.isfinite(jerk)
        step = lim & (dt > 0)
        # rows at t = 0 with a limit hold the motor at rest
        out[lim & ~step] = 0.0
        self._du = np.where(step, self._du, 0.0)
        if not step.any():
            return out
        d, u, du = dt[step], u0[step], du0[step]
        a, j = accel[step], jerk[step]
        err = target[step] - u
        # rate wanted: reach the target within one step, at most accel, and (with a jerk
        # limit) no faster than the rate one can still bring back to 0 before the target
        want = err / d
        # with a jerk limit: the largest rate r after which the remaining error can still be
        # covered while the rate falls by j d per step: r^2 / (2 j) + 1.5 r d <= |err|
        jf = np.where(np.isfinite(j), j, 1.0)
        brake = jf * (np.sqrt(2.25 * d * d + 2.0 * np.abs(err) / jf) - 1.5 * d)
        want = np.where(np.isfinite(j), np.sign(err) * np.minimum(np.abs(want), brake), want)
        want = np.clip(want, -a, a)
        rate = np.clip(want, du - j * d, du + j * d)
        new_u = u + rate * d
        # never overshoot the target within one step
        over = (new_u - target[step]) * np.sign(err) > 0
        new_u = np.where(over, target[step], new_u)
        rate = (new_u - u) / d
        out[step] = new_u
        du_all = self._du.copy()
        du_all[step] = rate
        self._du = du_all
        return out


def _smooth_step(x: np.ndarray) -> np.ndarray:
    return np.clip(x, 0.0, 1.0)


# ------------------------------------------------------------------ the profiles
class FullSpeed(Profile):
    """The operator's lever: full speed (``v_max``) from the first instant; the drive's own
    0.7 s ramp and torque limit are the only limits."""

    NAME = "full_speed"
    PARAMS = {"v_max": (1.0, "-", "speed reference (fraction of full speed)")}

    def target(self, f):
        return np.full(len(f["t"]), 1.0) * self._p("v_max")


class LinearRamp(Profile):
    """A VFD's default ramp generator: the reference rises linearly from 0 at ``t = 0`` to
    ``v_max`` at ``t_ramp``, then stays there (time-based, open loop)."""

    NAME = "linear_ramp"
    PARAMS = {"v_max": (1.0, "-", "top speed (fraction of full speed)"),
              "t_ramp": (3.0, "s", "time from 0 to v_max")}

    def target(self, f):
        v = self._p("v_max")
        return v * np.clip(f["t"] / self._p("t_ramp"), 0.0, 1.0)


class Trapezoid(Profile):
    """Trapezoidal move: accelerate at ``accel`` to ``v_max``; decelerate at ``decel`` so as to
    pass ``h_end`` (m of hook travel; 10.1 m is the hold exit) at ``v_end``, and keep hoisting at
    ``v_end`` after it (``v_end = v_max``: no deceleration: keep hoisting at top speed)."""

    NAME = "trapezoid"
    PARAMS = {"v_max": (1.0, "-", "cruise speed (fraction of full speed)"),
              "accel": (1.0, "1/s", "acceleration limit (full speed per s; x 0.70 = m/s^2)"),
              "decel": (0.5, "1/s", "deceleration before h_end"),
              "v_end": (0.5, "-", "speed at and after h_end"),
              "h_end": (10.1, "m", "hook travel where the speed must be down to v_end")}

    def target(self, f):
        v_max, v_end = self._p("v_max"), self._p("v_end")
        full = f.get("full_hook_speed", PAPER_FULL_SPEED)  # m/s at the synchronous speed
        togo = np.maximum(self._p("h_end") - f["h"], 0.0) / full  # s at full speed
        brake = np.sqrt(v_end ** 2 + 2.0 * self._p("decel") * togo)
        return np.minimum(v_max, brake)


class SCurve(Profile):
    """Jerk-limited S-curve to ``v_max``: the acceleration rises at ``jerk`` to ``accel``, and
    falls at ``jerk`` to 0 as the speed reaches ``v_max``."""

    NAME = "s_curve"
    PARAMS = {"v_max": (1.0, "-", "top speed (fraction of full speed)"),
              "accel": (1.0, "1/s", "acceleration limit (full speed per s)"),
              "jerk": (2.0, "1/s^2", "jerk limit (full speed per s^2)")}

    def target(self, f):
        return np.full(len(f["t"]), 1.0) * self._p("v_max")


class TwoPhase(Profile):
    """Creep speed ``v_slow`` for the first ``h_switch`` metres of hook travel (slack take-up,
    lift-off and the settling of the tilted box against the cell guides), then ``v_fast``;
    transitions limited to ``accel``. ``v_exit`` (default: ``v_fast``) is the speed once the
    hook has travelled ``h_exit`` (the box's top leaves the cell guides at about 7.4 m in the
    paper profile: depth 10 m minus the 2.6 m box)."""

    NAME = "two_phase"
    PARAMS = {"v_slow": (0.3, "-", "creep speed near the floor (fraction of full speed)"),
              "h_switch": (0.5, "m", "hook travel at which the profile switches to v_fast"),
              "v_fast": (1.0, "-", "speed after the switch"),
              "accel": (1.0, "1/s", "acceleration limit (full speed per s)"),
              "v_exit": (np.nan, "-", "speed after h_exit (NaN: v_fast)"),
              "h_exit": (7.4, "m", "hook travel where v_exit starts")}

    def target(self, f):
        h = f["h"]
        v_exit = self._p("v_exit")
        v_exit = np.where(np.isnan(v_exit), self._p("v_fast"), v_exit)
        out = np.where(h < self._p("h_switch"), self._p("v_slow"), self._p("v_fast"))
        return np.where(h >= self._p("h_exit"), v_exit, out)


class WallAware(Profile):
    """Ship-motion-aware: slow down when the container is, or is about to be, against a cell
    wall. The predicted margin of each wall is its measured margin plus ``horizon`` times the
    rate at which the moving wall opens it (the wall moves with the ship: the +X margin grows at
    ``ship_vx``, the -X margin at ``-ship_vx``); the smallest one sets the speed, linearly from
    ``v_min`` (contact predicted) to ``v_max`` (margin >= ``margin_ref``); rate-limited to
    ``accel``."""

    NAME = "wall_aware"
    PARAMS = {"v_max": (1.0, "-", "speed with the walls clear (fraction of full speed)"),
              "v_min": (0.6, "-", "speed in (predicted) contact"),
              "margin_ref": (0.005, "m", "margin above which the speed is v_max"),
              "horizon": (0.3, "s", "look-ahead of the wall motion"),
              "accel": (1.0, "1/s", "acceleration limit (full speed per s)")}

    def target(self, f):
        m, sv = f["margin"], f["ship_v"]
        tau = self._p("horizon")
        pred = np.stack([m[:, 0] + tau * sv[:, 0], m[:, 1] - tau * sv[:, 0],
                         m[:, 2] + tau * sv[:, 1], m[:, 3] - tau * sv[:, 1]], axis=1).min(axis=1)
        x = _smooth_step(pred / self._p("margin_ref"))
        return self._p("v_min") + (self._p("v_max") - self._p("v_min")) * x


class Tuned(TwoPhase):
    """The two-phase family (with its exit zone) and an S-curve jerk limit, parameters
    optimised by :mod:`baselines.tuning` on the ``train`` scenario set
    (``baselines/tuned.json``; ``crane-env tune`` re-creates it)."""

    NAME = "tuned"
    PARAMS = {**TwoPhase.PARAMS,
              "jerk": (INF, "1/s^2", "jerk limit (full speed per s^2)")}

    @classmethod
    def load(cls, path: str | Path = TUNED_PATH, **kwargs) -> Tuned:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"{path} does not exist: run `crane-env tune` first")
        data = json.loads(path.read_text())
        return cls(**data["params"], **kwargs)


class MassScheduled(TwoPhase):
    """The two-phase profile with its parameters scheduled on the load: each parameter is
    interpolated linearly between its ``_light`` and ``_heavy`` value by the estimated load
    fraction ``f`` = suspended weight / rated weight (``CraneLift-v1`` only: the estimate is the
    sum of the four fall tensions, which the v1 observation gives with its divisors). Until the
    hook has travelled ``h_estimate / 2``, ``f`` follows the tensions; from then to
    ``h_estimate`` it is their running mean (which averages out most of the lift-off's
    dynamic overshoot), and after that it stays frozen for the rest of the lift."""

    NAME = "mass_scheduled"
    PARAMS = {**{f"{k}_{end}": (v, u, f"{m} ({end} load)") for end in ("light", "heavy")
                 for k, (v, u, m) in TwoPhase.PARAMS.items()
                 if k in ("v_slow", "h_switch", "v_fast", "accel")},
              "v_exit": TwoPhase.PARAMS["v_exit"], "h_exit": TwoPhase.PARAMS["h_exit"],
              "h_estimate": (1.0, "m", "hook travel after which the load estimate is frozen")}

    def reset(self, num_envs: int) -> None:
        super().reset(num_envs)
        n = int(num_envs)
        self._load = np.zeros(n)
        self._sum = np.zeros(n)
        self._count = np.zeros(n)

    def _p(self, key: str) -> Any:
        if key in ("v_slow", "h_switch", "v_fast", "accel"):
            lo, hi = self.params[f"{key}_light"], self.params[f"{key}_heavy"]
            return lo + (hi - lo) * self._load
        return self.params[key]

    def _rate_limits(self) -> tuple[Any, Any]:
        return self._p("accel"), INF

    def target(self, f):
        if "load_fraction" not in f:
            raise ValueError("mass_scheduled needs CraneLift-v1 observations (the fall "
                             "tensions with their divisors): call set_observation_spec")
        h, h_est = f["h"], self.params["h_estimate"]
        load = np.clip(f["load_fraction"], 0.0, 1.0)
        new = f["t"] <= 1e-12
        self._sum[new] = 0.0
        self._count[new] = 0.0
        window = (h >= 0.5 * h_est) & (h < h_est)
        self._sum += np.where(window, load, 0.0)
        self._count += window
        early = h < 0.5 * h_est
        mean = self._sum / np.maximum(self._count, 1.0)
        self._load = np.where(early, load, np.where(window | (self._count == 0), np.where(
            self._count > 0, mean, load), self._load))
        return super().target(f)


#: name -> class of every fixed baseline (``tuned`` loads its parameters from tuned.json)
PROFILE_CLASSES: dict[str, type[Profile]] = {
    c.NAME: c for c in (FullSpeed, LinearRamp, Trapezoid, SCurve, TwoPhase, WallAware, Tuned)}
BASELINES = tuple(PROFILE_CLASSES)
FIXED_BASELINES = tuple(k for k in BASELINES if k != "tuned")


def make_baseline(name: str, **kwargs) -> Profile:
    """The baseline ``name`` (one of :data:`BASELINES`) with its default parameters."""
    if name not in PROFILE_CLASSES:
        raise ValueError(f"unknown baseline {name!r}; baselines: {', '.join(BASELINES)}")
    cls = PROFILE_CLASSES[name]
    if cls is Tuned:
        return Tuned.load(**kwargs)
    return cls(**kwargs)


__all__ = ["BASELINES", "FIXED_BASELINES", "PROFILE_CLASSES", "TUNED_PATH", "FullSpeed",
           "LinearRamp", "MassScheduled", "Profile", "SCurve", "Trapezoid", "Tuned", "TwoPhase", "WallAware",
           "make_baseline"]
