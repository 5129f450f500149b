"""The policy interface shared by the baselines, the evaluation harness and trained agents.

A :class:`HoistPolicy` maps a batch of ``CraneLift-v0`` observations ``(n, 25)`` to a batch of
actions ``(n, 1)`` in [-1, 1] (the hoist speed reference as a fraction of the synchronous
speed). The same object runs

* in the single environment (``policy.reset(1)``; ``policy.act(obs[None])[0]``),
* in the batched vector environment (``policy.reset(num_envs)``; ``policy.act(obs)``), and
* in the simulation API, through :func:`as_controller`, which rebuilds the 25-element
  observation from the :class:`crane_env.Measurement` that :func:`crane_env.simulate` hands to a
  controller (the environment's own formulas and divisors, see :func:`observation_from_measurement`).

Policies with internal state (rate limiters, phase timers) keep one row of state per env and
detect a new episode of a row themselves: the ``time_fraction`` observation (element 24) goes
back to 0 at every reset, so a row whose time decreased has started a new lift (this is what
makes them work under the vector environment's autoreset).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.envs import DEFAULT_MAX_EPISODE_STEPS
from crane_env.envs.lift import (
    DEFAULT_CONTROL_PERIOD,
    O_ANG,
    O_ANGD,
    O_HOIST,
    O_HSPEED,
    O_MARGIN,
    O_OFFSET,
    O_SHIP,
    O_SHIPV,
    O_TENSION,
    O_TIME,
    O_TORQUE,
    O_WMOTOR,
    OBS_DIM,
    OBS_HIGH,
    OBS_LOW,
)
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.params import GRAVITY

#: the environments' default ``time_limit`` (s): the divisor of observation 24
DEFAULT_TIME_LIMIT = DEFAULT_MAX_EPISODE_STEPS * DEFAULT_CONTROL_PERIOD
#: hold depth of the paper profile (m): the divisor of observation 0
PAPER_DEPTH = 10.0
#: hook speed at the synchronous speed in the paper profile, w0 r10 / (2 u) (m/s): the divisor
#: of observation 1 and the hook speed that an action of 1.0 asks for (before slip)
PAPER_FULL_SPEED = 78.83 * 0.5 / (2.0 * 28.0)


def lift_starts(t: np.ndarray, last: np.ndarray | None) -> np.ndarray:
    """The rows whose lift has started since the previous call, whose times were ``last``:
    their time went back or is 0 (every row when ``last`` is None or of another length). How
    policies with internal state find a new episode under the vector env's autoreset."""
    t = np.asarray(t)
    if last is None or len(last) != len(t):
        return np.ones(len(t), dtype=bool)
    return (t < last) | (t <= 1e-12)


class HoistPolicy(ABC):
    """A hoist policy over batches of ``CraneLift-v0`` observations.

    Attributes
    ----------
    name : str
        Short name used in tables.
    """

    name: str = "policy"

    def reset(self, num_envs: int) -> None:  # noqa: B027 - optional hook
        """Prepare for ``num_envs`` parallel lifts (clears any internal state)."""

    @abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` (n, 25) float32 observations -> (n, 1) float32 actions in [-1, 1]."""


class CallablePolicy(HoistPolicy):
    """A user's function ``obs (n, 25) -> actions`` (shape (n,), (n, 1) or a scalar) as a
    :class:`HoistPolicy`; the actions are clipped to [-1, 1]."""

    def __init__(self, fn: Callable[[np.ndarray], Any], name: str | None = None):
        self.fn = fn
        self.name = name or getattr(fn, "__name__", "callable")

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        a = np.asarray(self.fn(obs), dtype=np.float32)
        return np.clip(np.broadcast_to(a.reshape(-1, 1) if a.ndim else a, (len(obs), 1)),
                       -1.0, 1.0).astype(np.float32)


#: loaders of saved policies (a path -> a HoistPolicy, or None when the path is not theirs),
#: registered by the packages that own the formats (``agents`` registers its SB3 loader)
_POLICY_LOADERS: list[Callable[..., HoistPolicy | None]] = []
#: the entry-point group through which an installed package offers a loader
LOADER_ENTRY_POINTS = "crane_env.policy_loaders"


def register_policy_loader(loader: Callable[..., HoistPolicy | None]) -> None:
    """Make :func:`as_policy` accept the saved policies that ``loader`` reads: it is called
    as ``loader(path, **options)`` and returns a :class:`HoistPolicy`, or None for a path that
    is not its format. Baselines know no policy format but their own; ``agents`` registers its
    Stable-Baselines3 loader on import, and installed packages offer theirs through the
    ``crane_env.policy_loaders`` entry points."""
    if loader not in _POLICY_LOADERS:
        _POLICY_LOADERS.append(loader)


def _policy_loaders() -> list[Callable[..., HoistPolicy | None]]:
    loaders = list(_POLICY_LOADERS)
    try:
        from importlib.metadata import entry_points

        for ep in entry_points(group=LOADER_ENTRY_POINTS):
            try:
                fn = ep.load()
            except ImportError:  # its package (or an optional dependency) is not installed
                continue
            if fn not in loaders:
                loaders.append(fn)
    except Exception:  # broken metadata must not hide the registered loaders
        pass
    # (loading an entry point imports its package, which may register loaders of its own)
    loaders += [fn for fn in _POLICY_LOADERS if fn not in loaders]
    return loaders


def as_policy(policy: Any, **options: Any) -> HoistPolicy:
    """A :class:`HoistPolicy` from a policy, a baseline name, a path to a saved agent (read by
    a registered loader, see :func:`register_policy_loader`) or a callable ``obs -> action``.
    ``options`` go to the loaders of saved policies (``normalize=False`` runs an SB3 agent
    without its observation statistics)."""
    if isinstance(policy, HoistPolicy):
        return policy
    if isinstance(policy, (str, Path)):
        from baselines.profiles import BASELINES, make_baseline

        if isinstance(policy, str) and policy in BASELINES:
            return make_baseline(policy)
        if isinstance(policy, str) and policy.startswith("tuned_v1_"):
            from baselines.tuning_v1 import load_tuned_v1

            preset, _, family = policy[len("tuned_v1_"):].partition("_")
            return load_tuned_v1(preset, family or None)
        path = Path(policy)
        if path.exists():
            loaders = _policy_loaders()
            for loader in loaders:
                pol = loader(path, **options)
                if pol is not None:
                    return pol
            if not loaders:
                raise RuntimeError(f"{path} may be a saved agent, but no loader of saved "
                                   "policies is registered: import agents (pip install "
                                   "'crane_env[rl]') or register one with "
                                   "baselines.base.register_policy_loader")
            raise ValueError(f"{path} is not a saved policy that a registered loader reads "
                             "(a run directory with model.zip or a model .zip)")
        for loader in _policy_loaders():
            pol = loader(path, **options)
            if pol is not None:  # a loader may resolve names too (a committed agent's)
                return pol
        raise ValueError(f"unknown policy {str(policy)!r}: not a baseline "
                         f"({', '.join(BASELINES)}), no such path and no saved agent of "
                         "that name")
    if callable(policy):
        return CallablePolicy(policy)
    raise TypeError(f"expected a HoistPolicy, a baseline name, a path or a callable, got "
                    f"{type(policy).__name__}")


# ------------------------------------------------------------------ simulation API adapter
def observation_from_measurement(m, p: np.ndarray, *, rated_share: float, time_limit: float,
                                 tilt_rate: np.ndarray | None = None) -> np.ndarray:
    """The ``CraneLift-v0`` observation (25,) float32 of one :class:`crane_env.Measurement`.

    ``p`` is the packed parameter vector of the lift (:func:`crane_env.packing.pack_params`),
    ``rated_share`` the divisor of the fall tensions (N), ``time_limit`` that of the time (s).
    Every element uses the environment's formula and divisor; the one thing a Measurement does
    not carry is the tilt rate (elements 13-15), which is ``tilt_rate`` (rad/s, e.g. a finite
    difference of the tilt between two calls) or 0.
    """
    raw = np.zeros(OBS_DIM)
    w0 = p[L.P_W0]
    full_speed = w0 * p[L.P_R10] / (2.0 * p[L.P_U])
    raw[O_HOIST] = m.hoist_position / p[L.P_DEPTH]
    raw[O_HSPEED] = m.hoist_speed / full_speed
    raw[O_TENSION:O_TENSION + 4] = np.asarray(m.fall_tension) / rated_share
    raw[O_WMOTOR] = m.motor_speed / w0
    raw[O_TORQUE] = m.motor_torque / p[L.P_MMAX]
    off = np.asarray(m.container_offset, dtype=float)
    raw[O_OFFSET:O_OFFSET + 2] = off / 0.1
    tilt = np.asarray(m.tilt, dtype=float)
    raw[O_ANG:O_ANG + 3] = tilt / 0.05
    if tilt_rate is not None:
        raw[O_ANGD:O_ANGD + 3] = np.asarray(tilt_rate) / 0.2
    raw[O_SHIP:O_SHIP + 2] = np.asarray(m.ship_position)[:2] / 0.05
    raw[O_SHIPV:O_SHIPV + 2] = np.asarray(m.ship_velocity)[:2] / 0.1
    # corners relative to the cell centre (x, y) from the geometric centre and the rotation
    rot = G.rotation_matrices(tilt[None].astype(np.float64))[0, :2]
    half = np.array([p[L.P_LX], p[L.P_LY], p[L.P_LZ]])
    corners = (np.array(L.CORNER_SIGNS, dtype=float) * half) @ rot.T + off  # (8, 2)
    wall_x, wall_y = p[L.P_LX] + p[L.P_GAPX], p[L.P_LY] + p[L.P_GAPY]
    cmax, cmin = corners.max(axis=0), corners.min(axis=0)
    raw[O_MARGIN] = (wall_x - cmax[0]) / 0.1
    raw[O_MARGIN + 1] = (cmin[0] + wall_x) / 0.1
    raw[O_MARGIN + 2] = (wall_y - cmax[1]) / 0.1
    raw[O_MARGIN + 3] = (cmin[1] + wall_y) / 0.1
    raw[O_TIME] = m.t / time_limit
    return np.clip(raw, OBS_LOW, OBS_HIGH).astype(np.float32)


class PolicyController:
    """A :class:`crane_env.Controller` running a :class:`HoistPolicy` in
    :func:`crane_env.simulate` (see :func:`as_controller`)."""

    def __init__(self, policy: HoistPolicy, *, time_limit: float = DEFAULT_TIME_LIMIT,
                 rated_load: float = 40000.0):
        self.policy = as_policy(policy)
        self.time_limit = float(time_limit)
        self.rated_load = float(rated_load)
        self._p: np.ndarray | None = None
        self._rated_share = 1.0
        self._last: tuple[float, np.ndarray] | None = None
        self.actions: list[float] = []

    def reset(self, config, scenario) -> None:
        from crane_env.packing import pack_params

        self._p = pack_params(config, scenario)
        self._rated_share = (self.rated_load + config.container.spreader_mass) * GRAVITY / 4.0
        self._last = None
        self.actions = []
        self.policy.reset(1)

    def __call__(self, m) -> float:
        if self._p is None:
            raise RuntimeError("PolicyController.reset(config, scenario) was not called")
        tilt = np.asarray(m.tilt, dtype=float)
        rate = None
        if self._last is not None and m.t > self._last[0]:
            rate = (tilt - self._last[1]) / (m.t - self._last[0])
        self._last = (float(m.t), tilt.copy())
        obs = observation_from_measurement(m, self._p, rated_share=self._rated_share,
                                           time_limit=self.time_limit, tilt_rate=rate)
        a = float(np.asarray(self.policy.act(obs[None]), dtype=np.float64).reshape(-1)[0])
        a = min(1.0, max(-1.0, a)) if math.isfinite(a) else 0.0
        self.actions.append(a)
        return a


def as_controller(policy: Any, *, time_limit: float = DEFAULT_TIME_LIMIT,
                  rated_load: float = 40000.0) -> PolicyController:
    """A :class:`crane_env.Controller` for :func:`crane_env.simulate` that runs ``policy``
    (a :class:`HoistPolicy`, a baseline name, an agent path or a callable ``obs -> action``).

    ``time_limit`` (s) and ``rated_load`` (kg) must match the environment the policy was
    designed or trained for (they are divisors of observations 24 and 2-5). The controller is
    called every :func:`crane_env.simulation.simulate_control_period` (0.05 s unless the
    config's ``numerics.control_period`` sets it; the environment's default is 0.1 s): time-based profiles read the time from the observation,
    so they give the same reference at both periods.
    """
    return PolicyController(policy, time_limit=time_limit, rated_load=rated_load)


__all__ = ["DEFAULT_TIME_LIMIT", "LOADER_ENTRY_POINTS", "PAPER_DEPTH", "PAPER_FULL_SPEED",
           "CallablePolicy", "HoistPolicy", "PolicyController", "as_controller", "as_policy",
           "lift_starts", "observation_from_measurement", "register_policy_loader"]
