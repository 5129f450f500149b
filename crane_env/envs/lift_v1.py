r"""``CraneLift-v1``: the lifting task with the lateral state observed, the speed reference
interpolated, and a reward integrated over each step.

:class:`LiftTaskV1` holds ``n`` lifts as rows of float64 arrays and advances all of them with
one call of the numba task kernel (:mod:`crane_env.envs.task_kernel_v1`);
:class:`CraneLiftV1Env` is its ``n = 1`` Gymnasium environment, and
:class:`~crane_env.envs.vector.CraneLiftV1VectorEnv` and
:class:`~crane_env.envs.sb3.CraneLiftV1SB3VecEnv` are the batched adapters over the same task.
What is observed, rewarded and reported is defined once in :mod:`crane_env.envs.spec`.

Differences from v0 (which stays unchanged for its committed agents):

* observation (40 elements): adds the container's lateral velocity, the normal force of each
  wall, the ship motion's amplitude, frequency and phase (sin, cos), and the previous action;
  a wall's margin counts only the corners below the rim (v0 kept counting the top corners
  after they had left the cell guides, giving margins < 0 without contact);
* action: the speed reference is interpolated linearly across the control period from the
  previous action to the new one (``interpolate=False``: held, as in v0); ``action_mode=
  "ramp"`` makes the action a rate of change of the reference;
* reward: friction and contact energy integrated over the step from the energy ledger, peak
  costs measured at every RK4 step, two presets (``reward_preset="friction" | "smooth"``);
* info: every measurement, the running episode metrics (``ep_*``), all numeric (``failure`` is
  an integer code of :data:`crane_env.envs.spec.FAILURES`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from crane_env.envs import spec as S
from crane_env.envs import task_kernel_v1 as TK
from crane_env.envs.distribution import ScenarioDistribution
from crane_env.envs.lift import (
    PARALLEL_THRESHOLD,
    CraneLiftEnv,
    choose_substeps,
    env_control_period,
    positive_number,
    resolve_config,
    set_task_arguments,
)
from crane_env.envs.viewing import (
    RENDER_MODES,
    check_render_mode,
    render_metadata,
)
from crane_env.kernel import evaluate
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.params import GRAVITY, CraneConfig
from crane_env.scenario import Scenario

ACTION_MODES = ("level", "ramp")
_CORNERS = np.array(L.CORNER_SIGNS, dtype=np.float64)
_STATE_KEYS = ("ys", "ps", "aux", "_fs", "_is", "meas", "obs")


class LiftTaskV1:
    """``n`` lifts of ``CraneLift-v1`` advanced together (see :class:`CraneLiftV1Env` for the
    arguments). All arrays have the batch as their first axis; physics in float64."""

    def __init__(self, num_envs: int = 1, *, config: CraneConfig | str | Path | None = None,
                 fidelity: str | None = None, control_period: float | None = None,
                 substeps: int | None = None, time_limit: float | None = None,
                 distribution: ScenarioDistribution | None = None,
                 reward_preset: str = "friction",
                 reward_weights: Mapping[str, float] | None = None,
                 observe_ship: str = "full", action_mode: str = "level",
                 interpolate: bool = True, ramp_rate: float | None = None,
                 rated_load: float = 40000.0, overload_factor: float = 2.5,
                 max_contact_force: float = 1.0e6, clear_margin: float = 0.1,
                 parallel: bool | None = None):
        cfg = set_task_arguments(self, num_envs, config, fidelity, control_period, substeps,
                                 time_limit, distribution, rated_load, overload_factor,
                                 max_contact_force, clear_margin)
        n = self.n
        self.reward_preset = reward_preset
        self.reward_weights = S.reward_weights(reward_preset, reward_weights)
        self.observe_ship = observe_ship
        self._mask = S.obs_mask(observe_ship)
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {', '.join(map(repr, ACTION_MODES))}, "
                             f"got {action_mode!r}")
        self.action_mode = action_mode
        if not isinstance(interpolate, (bool, np.bool_)):
            raise ValueError(f"interpolate must be True or False, got {interpolate!r}")
        self.interpolate = bool(interpolate)
        self.ramp_rate = None if ramp_rate is None else positive_number("ramp_rate", ramp_rate)
        self.fidelity = fidelity
        self.parallel = n >= PARALLEL_THRESHOLD if parallel is None else bool(parallel)
        self._task_kernel = TK.task_step_parallel if self.parallel else TK.task_step

        self.ys = np.zeros((n, L.N_STATE))
        self.ps = np.zeros((n, L.N_PARAM))
        self.aux = np.zeros((n, L.N_AUX))
        self.work = np.zeros((n, TK.W_ROWS, TK.W_COLS))
        self._fs = np.zeros((n, TK.NF))
        self._is = np.zeros((n, TK.NI), dtype=np.int64)
        self.meas = np.zeros((n, S.N_MEAS))
        self.obs = np.zeros((n, S.OBS_DIM), dtype=np.float32)
        self.divisors = np.ones((n, S.OBS_DIM))
        self.scenarios: list[Scenario | None] = [None] * n
        self.obs_low = S.OBS_LOW.copy()
        self.obs_high = S.OBS_HIGH.copy()
        self.set_config(cfg)

    # ---------------------------------------------------------------- views
    @property
    def t(self) -> np.ndarray:
        return self._fs[:, TK.F_T]

    @property
    def steps(self) -> np.ndarray:
        return self._is[:, TK.I_STEPS]

    @property
    def reward(self) -> np.ndarray:
        return self._fs[:, TK.F_REWARD]

    @property
    def action_clipped(self) -> np.ndarray:
        """Actions clipped since each env's reset (a view; ``+=`` writes through)."""
        return self._is[:, TK.I_ACLIP]

    @action_clipped.setter
    def action_clipped(self, value: np.ndarray) -> None:
        self._is[:, TK.I_ACLIP] = value

    @property
    def success(self) -> np.ndarray:
        return self._is[:, TK.I_SUCCESS] != 0

    @property
    def failure(self) -> np.ndarray:
        return self._is[:, TK.I_FAILURE]

    def observation_spec(self, i: int = 0) -> S.ObservationSpec:
        """The observation's structure and divisors of env ``i`` (for policies)."""
        if self.scenarios[i] is None:
            raise RuntimeError("the observation spec is known after the first reset()")
        return S.ObservationSpec(self.divisors[i], self._mask)

    # ---------------------------------------------------------------- configuration
    def set_config(self, config: CraneConfig | str | Path | None) -> None:
        """Use another parameter set from the next :meth:`reset` of each env on."""
        cfg = resolve_config(config, self.fidelity)
        env_control_period(cfg, self.control_period)  # a set period must agree
        self.config = cfg
        self.substeps = choose_substeps(cfg, self.control_period, self._substeps_arg)
        self.dt = self.control_period / self.substeps
        self.rated_weight = (self.rated_load + cfg.container.spreader_mass) * GRAVITY
        self.rated_share = self.rated_weight / 4.0
        self.tension_limit = self.overload_factor * self.rated_share
        fs = self._fs
        fs[:, TK.F_DT] = self.dt
        fs[:, TK.F_NSUB] = self.substeps
        fs[:, TK.F_PERIOD] = self.dt * self.substeps
        fs[:, TK.F_CPERIOD] = self.control_period
        fs[:, TK.F_TLIM] = self.tension_limit
        fs[:, TK.F_MAXCF] = self.max_contact_force
        fs[:, TK.F_CLEARM] = self.clear_margin
        cost = S.COST_TERMS[self.reward_preset]
        for j, term in enumerate(S.REWARD_TERMS):
            fs[:, TK.F_W + j] = self.reward_weights[term]
            fs[:, TK.F_COST + j] = 1.0 if term in cost else 0.0
        fs[:, TK.F_INTERP] = 1.0 if self.interpolate else 0.0
        fs[:, TK.F_RAMP_MODE] = 1.0 if self.action_mode == "ramp" else 0.0

    # ---------------------------------------------------------------- reset and step
    def reset(self, rows: Sequence[int] | np.ndarray, scenarios: Sequence[Scenario]) -> None:
        """Start new lifts in ``rows`` with ``scenarios``; updates :attr:`obs` for them."""
        cfg = self.config
        dy = np.zeros(L.N_STATE)
        fs = self._fs
        for i, sc in zip(rows, scenarios, strict=True):
            p = pack_params(cfg, sc)
            self.ys[i] = initial_state(cfg, sc, p)  # (sets the falls' unstretched lengths)
            self.ps[i] = p
            ax = self.aux[i]
            evaluate(0.0, self.ys[i], self.ps[i], 0.0, dy, ax)
            ax[L.A_PEAK_CORNER_FN] = ax[L.A_CORNER_FN:L.A_CORNER_FN + 8].max()
            ax[L.A_PEAK_FALL_T] = ax[L.A_FALL_T:L.A_FALL_T + 4].max()
            ax[L.A_PEAK_MOTOR_POWER] = ax[L.A_MOTOR_POWER]
            ax[L.A_PEAK_ACC_Z] = abs(dy[L.S_VEL + 2])
            self.scenarios[i] = sc
            div = S.obs_divisors(S.divisor_values(
                p, rated_load=self.rated_load, spreader_mass=cfg.container.spreader_mass,
                time_limit=self.time_limit))
            self.divisors[i] = div
            fs[i, TK.F_INV:TK.F_INV + S.OBS_DIM] = self._mask / div
            half = np.array([p[L.P_LX], p[L.P_LY], p[L.P_LZ]])
            com = p[L.P_COM:L.P_COM + 3]
            fs[i, TK.F_COM:TK.F_COM + 3] = com
            fs[i, TK.F_LOCAL:TK.F_LOCAL + 24] = (_CORNERS * half - com).ravel()
            fs[i, TK.F_WALL:TK.F_WALL + 2] = (p[L.P_LX] + p[L.P_GAPX], p[L.P_LY] + p[L.P_GAPY])
            fs[i, TK.F_STATIC] = p[L.P_MASS] * p[L.P_G] / 4.0
            # ramp mode: the drive's own rate (full speed in ramp_time) unless given
            fs[i, TK.F_RAMP_RATE] = (p[L.P_RAMP] / p[L.P_W0] if self.ramp_rate is None
                                     else self.ramp_rate)
        TK.task_reset_rows(np.asarray(rows, dtype=np.int64), self.ys, self.ps, self.aux, fs,
                           self._is, self.meas, self.obs)

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Advance every env by one control period with ``actions`` (float64 ``(n,)`` in
        [-1, 1], already clipped); returns the termination flags."""
        self._fs[:, TK.F_ACTION] = actions
        self._task_kernel(self.ys, self.ps, self.aux, self.work, self._fs, self._is, self.meas,
                          self.obs)
        return self._is[:, TK.I_DONE] != 0

    def step_one(self, action: float) -> bool:
        """:meth:`step` for ``n == 1`` and a float action; returns whether it terminated."""
        self._fs[0, TK.F_ACTION] = action
        return self._task_kernel(self.ys, self.ps, self.aux, self.work, self._fs, self._is,
                                 self.meas, self.obs) > 0

    # ---------------------------------------------------------------- state
    def get_state(self, i: int) -> dict[str, Any]:
        """A copy of everything env ``i``'s continuation depends on (for planners): with
        :meth:`set_state` the continuation is bit-identical."""
        st: dict[str, Any] = {k: getattr(self, k)[i].copy() for k in _STATE_KEYS}
        st["divisors"] = self.divisors[i].copy()
        st["scenario"] = self.scenarios[i]
        return st

    def set_state(self, rows: int | Sequence[int] | np.ndarray, state: Mapping[str, Any]) -> None:
        """Put the state of :meth:`get_state` into env(s) ``rows`` (the task constants, such
        as the reward weights, stay this task's)."""
        idx = np.atleast_1d(np.asarray(rows, dtype=np.int64))
        for k in _STATE_KEYS:
            arr = getattr(self, k)
            if np.shape(state[k]) != arr.shape[1:]:
                raise ValueError(f"state[{k!r}] has shape {np.shape(state[k])}; expected "
                                 f"{arr.shape[1:]}")
        keep = self._fs[idx][:, _CONSTANT_COLS].copy()
        for k in _STATE_KEYS:
            getattr(self, k)[idx] = state[k]
        self._fs[np.ix_(idx, _CONSTANT_COLS)] = keep
        self.divisors[idx] = state["divisors"]
        for i in idx:
            self.scenarios[int(i)] = state["scenario"]

    # ---------------------------------------------------------------- info
    def info_columns(self) -> dict[str, np.ndarray]:
        """``info`` of every env as fresh numeric arrays of shape ``(n,)`` (keys
        :data:`crane_env.envs.spec.INFO_KEYS`)."""
        fs, ist = self._fs, self._is
        out: dict[str, np.ndarray] = {}
        terms = fs[:, TK.F_TERMS:TK.F_TERMS + S.N_TERMS].T.copy()
        out.update(zip(_REWARD_KEYS, terms, strict=True))
        out.update(zip(S.MEASUREMENT_NAMES, self.meas.T.copy(), strict=True))
        out.update(zip(S.EPISODE_NAMES, fs[:, TK.F_EP:TK.F_EP + S.N_EP].T.copy(), strict=True))
        out["is_success"] = ist[:, TK.I_SUCCESS] != 0
        out["failure"] = ist[:, TK.I_FAILURE].copy()
        out["action_clipped"] = ist[:, TK.I_ACLIP].copy()
        out["obs_clipped"] = ist[:, TK.I_OCLIP].copy()
        return out

    def info_row(self, i: int) -> dict[str, Any]:
        """``info`` of env ``i`` as a dict of Python scalars."""
        f = self._fs[i]
        r = self._is[i]
        vals = (f[TK.F_TERMS:TK.F_TERMS + S.N_TERMS].tolist() + self.meas[i].tolist()
                + f[TK.F_EP:TK.F_EP + S.N_EP].tolist())
        out = dict(zip(_FLOAT_KEYS, vals, strict=True))
        out["is_success"] = bool(r[TK.I_SUCCESS])
        out["failure"] = int(r[TK.I_FAILURE])
        out["action_clipped"] = int(r[TK.I_ACLIP])
        out["obs_clipped"] = int(r[TK.I_OCLIP])
        return out

    def info_list(self) -> list[dict]:
        return [self.info_row(i) for i in range(self.n)]


_REWARD_KEYS = tuple(f"reward_{k}" for k in S.REWARD_TERMS)
_FLOAT_KEYS = _REWARD_KEYS + S.MEASUREMENT_NAMES + S.EPISODE_NAMES
assert _FLOAT_KEYS + ("is_success", "failure", "action_clipped", "obs_clipped") == S.INFO_KEYS
_CONSTANT_COLS = np.array(
    [TK.F_DT, TK.F_NSUB, TK.F_PERIOD, TK.F_CPERIOD, TK.F_TLIM, TK.F_MAXCF, TK.F_CLEARM,
     *range(TK.F_W, TK.F_W + S.N_TERMS), *range(TK.F_COST, TK.F_COST + S.N_TERMS),
     TK.F_INTERP, TK.F_RAMP_MODE], dtype=np.int64)


# ------------------------------------------------------------------ the Gymnasium env
class CraneLiftV1Env(CraneLiftEnv):
    __doc__ = (r"""Lift a container out of a ship's cell guide: the hoist speed reference is the
    action; the reward penalises wall friction and contact energy (``"friction"`` preset) or
    peak power, rope-tension and acceleration peaks (``"smooth"`` preset).

    The physics is the numba kernel of :mod:`crane_env.kernel` (the crane-cargo-ship model of
    Bogdevicius et al. 2022, see :class:`crane_env.envs.lift.CraneLiftEnv`); this class is the
    ``n = 1`` case of :class:`LiftTaskV1`, which the vector env and SB3 VecEnv share. Every table
    below is generated from :mod:`crane_env.envs.spec`.

    Action Space
    ------------
    ``Box(-1.0, 1.0, (1,), float32)``. ``action_mode="level"`` (default): the motor speed
    reference as a fraction of the synchronous speed w0, reached at the end of the control
    period: the kernel's command is interpolated linearly from the previous action (0 at reset)
    to this one at every RK4 stage (``interpolate=False``: held over the period, as in v0).
    ``action_mode="ramp"``: the action is the reference's rate of change, ``ramp_rate`` (default
    the drive's own, full speed in 0.7 s) times the action, per second; the reference is clipped
    to [-1, 1]. A finite action outside [-1, 1] is clipped and counted in
    ``info["action_clipped"]``; a non-finite one raises ``ValueError``.

    Observation Space
    -----------------
    ``Box(low, high, (OBS_DIM,), float32)``: each element is its measurement divided by its divisor,
    clipped to [low, high]. ``observe_ship="full"`` observes the ship's motion as an IMU on the
    ship with a motion estimator would (amplitude, frequency, phase) and the cell's offset and
    velocity as a trolley camera would; ``"position"`` only the latter (the v0 observation);
    ``"none"`` neither. Hidden elements read 0. ``env.unwrapped.observation_structure`` maps
    names and groups to indices; :meth:`observation_spec` gives the divisors too. History:
    wrap with ``gymnasium.wrappers.FrameStackObservation(env, k)`` (or use a recurrent policy).

    """.replace("OBS_DIM", str(S.OBS_DIM)) + S.observation_table().replace("\n", "\n    ") + r"""

    Named divisors: """ + "; ".join(f"``{k}``: {v}" for k, v in S.DIVISORS.items()) + r""".

    Rewards
    -------
    The reward is the sum of the terms below, in this order; each is ``info["reward_<term>"]``
    and they add up to the reward exactly. Weights: ``reward_preset`` (``"friction"`` or
    ``"smooth"``), overridden term by term by ``reward_weights``. The peak terms reward the
    rise of the episode's running peak, so over an episode they sum to minus the weight times
    the episode's peak.

    """ + S.reward_table().replace("\n", "\n    ") + r"""

    Episode End
    -----------
    As ``CraneLift-v0``: success when the lowest bottom corner is ``clear_margin`` above the rim;
    failures ``rope_overload``, ``contact_force``, ``numerical``, ``energy_ledger`` (integer
    codes in ``info["failure"]``, names in :data:`crane_env.envs.spec.FAILURES`); truncation
    after 400 steps by ``gymnasium.make``'s ``TimeLimit``.

    Info
    ----
    Every step and reset: ``reward_<term>``, every measurement and the running episode figures
    (at the episode's end, its metrics), ``is_success``, ``failure``, ``action_clipped``,
    ``obs_clipped``:

    """ + S.info_table().replace("\n", "\n    ") + r"""

    Arguments
    ---------
    ``gymnasium.make("CraneLift-v1", **kwargs)``: those of ``CraneLift-v0`` (``config``,
    ``fidelity``, ``control_period``, ``substeps``, ``time_limit``, ``distribution``,
    ``rated_load``, ``overload_factor``, ``max_contact_force``, ``clear_margin``) and
    ``reward_preset`` ("friction"), ``reward_weights`` (None), ``observe_ship`` ("full"),
    ``action_mode`` ("level"), ``interpolate`` (True), ``ramp_rate`` (None: the drive's),
    ``render_mode`` (None, "rgb_array": a side view of the hold, the container, the falls,
    the contacts and a power/tension strip, or "human": the same shown live in a matplotlib
    window, one warning and no window on a headless machine). ``time_limit`` None: the
    truncation of ``gymnasium.make`` (``max_episode_steps``, 400 registered) x
    ``control_period``.

    Version History
    ---------------
    * v1: lateral state, ship motion and previous action observed; margins fixed above the
      rim; interpolated or ramped reference; ledger-integrated and per-RK4-step reward terms
      with two presets; numeric infos with episode metrics.
    """)

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any):
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        kwargs.pop("parallel", None)
        self._time_limit_arg = kwargs.get("time_limit")
        self.task = LiftTaskV1(1, parallel=False, **kwargs)
        self.metadata = render_metadata(self.metadata, self.task.control_period)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = spaces.Box(self.task.obs_low.copy(), self.task.obs_high.copy(),
                                            dtype=np.float32)
        self.observation_structure = S.observation_structure()
        self._started = False

    # reset() and step() are CraneLiftEnv's: the task (its observation, reward and info) is
    # what differs

    def observation_spec(self) -> S.ObservationSpec:
        """Indices and divisors of the current lift's observation."""
        return self.task.observation_spec(0)

    def get_state(self) -> dict[str, Any]:
        """A copy of the env's state (the lift's physics, the task's counters and running
        figures, the generator's state); :meth:`set_state` restores it for a bit-identical
        continuation."""
        st = self.task.get_state(0)
        st["np_random"] = self.np_random.bit_generator.state
        st["started"] = self._started
        return st

    def set_state(self, state: Mapping[str, Any]) -> None:
        self.task.set_state(0, state)
        self.np_random.bit_generator.state = state["np_random"]
        self._started = bool(state["started"])


__all__ = ["ACTION_MODES", "CraneLiftV1Env", "LiftTaskV1"]
