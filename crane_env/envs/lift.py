r"""The lifting task: one batched implementation, and the single Gymnasium environment over it.

:class:`LiftTask` holds ``n`` independent lifts as rows of float64 arrays and advances all of
them with one call of the numba kernel; it computes observations, reward terms, termination and
the numeric ``info`` values for the whole batch in the same compiled call
(:mod:`crane_env.envs.task_kernel`; the numpy implementation is kept as the reference,
:meth:`LiftTask._step_reference`). The single environment
(:class:`CraneLiftEnv`, ``n = 1``), the Gymnasium vector environment
(:mod:`crane_env.envs.vector`) and the SB3 ``VecEnv`` (:mod:`crane_env.envs.sb3`) are thin
adapters over it, so the three produce identical trajectories for the same seeds.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crane_env.config import load_config
from crane_env.envs import DEFAULT_MAX_EPISODE_STEPS
from crane_env.envs import task_kernel as TK
from crane_env.envs.distribution import DEFAULT_DISTRIBUTION, ScenarioDistribution
from crane_env.envs.viewing import (
    RENDER_MODES,
    SingleEnvRendering,
    check_render_mode,
    render_metadata,
)
from crane_env.errors import ConfigError
from crane_env.kernel import (
    STATUS_CARDAN,
    STATUS_LEDGER,
    STATUS_OK,
    batch_advance,
    batch_advance_parallel,
    evaluate,
)
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.numerics import stability_limit
from crane_env.packing import default_dt, initial_state, pack_params
from crane_env.params import GRAVITY, CraneConfig
from crane_env.scenario import Scenario

DEFAULT_CONTROL_PERIOD = 0.1  # s
#: number of envs from which on the batch uses the multi-threaded kernel
PARALLEL_THRESHOLD = 4
#: an observed quantity beyond this many times its divisor means the integration diverged
DIVERGENCE_LIMIT = 1.0e3

# ------------------------------------------------------------------ observation table
# (name, meaning, unit, divisor text, low, high); the value is (physical value) / divisor
OBS_TABLE: tuple[tuple[str, str, str, str, float, float], ...] = (
    ("hoist_position", "hook travel r10 phi10 / 2 since the start (drum-derived)", "m",
     "hold depth", -1.0, 2.0),
    ("hoist_speed", "hook speed r10 w10 / 2", "m/s", "hook speed at synchronous speed", -2.0,
     2.0),
    ("fall_tension_0", "tension of fall 0 (rope 0, -y)", "N", "rated share (see Arguments)",
     0.0, 3.0),
    ("fall_tension_1", "tension of fall 1 (rope 0, +y)", "N", "rated share", 0.0, 3.0),
    ("fall_tension_2", "tension of fall 2 (rope 1, -y)", "N", "rated share", 0.0, 3.0),
    ("fall_tension_3", "tension of fall 3 (rope 1, +y)", "N", "rated share", 0.0, 3.0),
    ("motor_speed", "motor rotor speed w1", "rad/s", "synchronous speed w0", -2.0, 2.0),
    ("motor_torque", "motor torque", "N m", "drive torque limit", -1.5, 1.5),
    ("offset_x", "container centre X relative to the cell centre", "m", "0.1 m", -2.0, 2.0),
    ("offset_y", "container centre Y relative to the cell centre", "m", "0.1 m", -2.0, 2.0),
    ("tilt_x", "Cardan angle th1 (about X)", "rad", "0.05 rad", -2.0, 2.0),
    ("tilt_y", "Cardan angle th2 (about Y)", "rad", "0.05 rad", -2.0, 2.0),
    ("yaw", "Cardan angle th3 (about Z)", "rad", "0.05 rad", -2.0, 2.0),
    ("tilt_x_rate", "d th1 / dt", "rad/s", "0.2 rad/s", -2.0, 2.0),
    ("tilt_y_rate", "d th2 / dt", "rad/s", "0.2 rad/s", -2.0, 2.0),
    ("yaw_rate", "d th3 / dt", "rad/s", "0.2 rad/s", -2.0, 2.0),
    ("ship_x", "cell (ship) offset X", "m", "0.05 m", -2.0, 2.0),
    ("ship_y", "cell (ship) offset Y", "m", "0.05 m", -2.0, 2.0),
    ("ship_vx", "cell (ship) velocity X", "m/s", "0.1 m/s", -2.0, 2.0),
    ("ship_vy", "cell (ship) velocity Y", "m/s", "0.1 m/s", -2.0, 2.0),
    ("margin_px", "gap between the +X wall and the container's outermost corner", "m",
     "0.1 m", -1.0, 2.0),
    ("margin_mx", "same, -X wall", "m", "0.1 m", -1.0, 2.0),
    ("margin_py", "same, +Y wall", "m", "0.1 m", -1.0, 2.0),
    ("margin_my", "same, -Y wall", "m", "0.1 m", -1.0, 2.0),
    ("time_fraction", "elapsed time / time limit", "s", "time_limit", 0.0, 1.0),
)
OBS_NAMES = tuple(row[0] for row in OBS_TABLE)
OBS_DIM = len(OBS_TABLE)
OBS_LOW = np.array([row[4] for row in OBS_TABLE], dtype=np.float32)
OBS_HIGH = np.array([row[5] for row in OBS_TABLE], dtype=np.float32)
_OBS_LOW64 = OBS_LOW.astype(np.float64)
_OBS_HIGH64 = OBS_HIGH.astype(np.float64)
(O_HOIST, O_HSPEED, O_TENSION, O_WMOTOR, O_TORQUE, O_OFFSET, O_ANG, O_ANGD, O_SHIP, O_SHIPV,
 O_MARGIN, O_TIME) = 0, 1, 2, 6, 7, 8, 10, 13, 16, 18, 20, 24

# ------------------------------------------------------------------ reward
REWARD_TERMS = ("friction", "contact", "energy", "progress", "time", "success", "failure")
DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "friction": 0.1,  # per kJ dissipated by wall friction
    "contact": 1.0,  # per (rated weight x second) of sampled wall normal force
    "energy": 1.0,  # per MJ of positive motor work
    "progress": 1.0,  # per m of container height gained
    "time": 0.01,  # per control step
    "success": 10.0,  # once, at success
    "failure": 10.0,  # once, at failure
}

#: ``info["failure"]`` integer codes -> names (0: none); the same table as ``CraneLift-v1``'s
#: :data:`crane_env.envs.spec.FAILURES`
FAILURES = ("", "numerical", "rope_overload", "contact_force", "energy_ledger",
            "cardan_singularity")
F_NONE, F_NUMERICAL, F_OVERLOAD, F_CONTACT, F_LEDGER, F_CARDAN = 0, 1, 2, 3, 4, 5


def failure_name(code: Any) -> str:
    """The name of ``info["failure"]``'s integer code (``""``: none)."""
    return FAILURES[int(code)]


#: ``info["scenario_<field>"]``: the Scenario's fields as numbers, ``(field, width)``; width 0:
#: a float, else a float64 array of that length (batched: ``(n,)`` and ``(n, width)``). Flat
#: keys, not a nested dict: every client batches them (torchrl's info reader does not nest)
SCENARIO_FIELDS: tuple[tuple[str, int], ...] = tuple(
    (f.name, len(f.default) if isinstance(f.default, tuple) else 0)
    for f in dataclasses.fields(Scenario))
_SC_SLICES: tuple[tuple[str, int, int], ...] = tuple(
    (name, sum(max(w, 1) for _, w in SCENARIO_FIELDS[:j]), w)
    for j, (name, w) in enumerate(SCENARIO_FIELDS))
SC_WIDTH = sum(max(w, 1) for _, w in SCENARIO_FIELDS)


def scenario_values(sc: Scenario) -> np.ndarray:
    """The scenario's fields as one float64 vector (the layout of :data:`SCENARIO_FIELDS`)."""
    out = np.empty(SC_WIDTH)
    for name, j, w in _SC_SLICES:
        v = getattr(sc, name)
        if w:
            out[j:j + w] = v
        else:
            out[j] = v
    return out


SCENARIO_KEYS = tuple(f"scenario_{name}" for name, _ in SCENARIO_FIELDS)


def scenario_from_info(info: Mapping, i: int | None = None) -> Scenario:
    """The :class:`Scenario` of one env's ``info`` (its ``scenario_<field>`` values), or of
    row ``i`` of a vector env's ``infos``."""
    out = {}
    for (name, w), key in zip(SCENARIO_FIELDS, SCENARIO_KEYS, strict=True):
        v = np.asarray(info[key] if i is None else info[key][i], dtype=np.float64)
        out[name] = tuple(v.tolist()) if w else float(v)
    return Scenario(**out)

INFO_KEYS = (tuple(f"reward_{k}" for k in REWARD_TERMS) + (
    "motor_power", "friction_power", "motor_energy", "wall_friction_energy",
    "wall_contact_energy", "floor_friction_energy", "hoist_height", "clearance",
    "contact_force", "contact_force_max", "fall_tension_max", "n_wall_contacts", "time",
    "is_success", "failure", "action_clipped", "obs_clipped", *SCENARIO_KEYS))

# the task kernel's info block holds INFO_KEYS[:N_INFO] (n_wall_contacts and time as floats)
_INFO_FLOAT_KEYS = INFO_KEYS[:TK.N_INFO - 2]
_I_NWALL = TK.N_INFO - 2
assert INFO_KEYS[_I_NWALL:TK.N_INFO] == ("n_wall_contacts", "time")
assert INFO_KEYS[:7] == tuple(f"reward_{k}" for k in REWARD_TERMS)
_OPTION_KEYS = ("scenario", "config")


# ------------------------------------------------------------------ helpers
def resolve_config(config: CraneConfig | str | Path | None, fidelity: str | None) -> CraneConfig:
    """The parameter set of the environment.

    ``config`` is a :class:`CraneConfig`, a profile name or YAML path for
    :func:`crane_env.load_config`, or ``None`` for the paper profile. ``fidelity``: ``"fast"``
    (massless sheaves, rigid drum support), ``"full"`` (inertial sheaves, drum in its bearing) or
    ``None`` (the config's own switches; the fast variant when ``config`` is ``None``).
    """
    if fidelity not in (None, "fast", "full"):
        raise ValueError(f"fidelity must be 'fast', 'full' or None, got {fidelity!r}")
    if config is None:
        cfg = load_config("paper")
        fidelity = fidelity or "fast"
    elif isinstance(config, CraneConfig):
        cfg = config
    elif isinstance(config, (str, Path)):
        cfg = load_config(config)
    else:
        raise ConfigError("config", "expected a CraneConfig, a profile name or a YAML path, got "
                                    f"{type(config).__name__} {config!r}")
    if fidelity == "fast":
        cfg = cfg.replace(model={"sheaves": "massless", "drum_support": "rigid"})
    elif fidelity == "full":
        cfg = cfg.replace(model={"sheaves": "inertial", "drum_support": "bearing"})
    return cfg


def as_scenario(value: Any) -> Scenario:
    """A :class:`Scenario` from a scenario or a mapping of its fields."""
    if isinstance(value, Scenario):
        return value
    if isinstance(value, Mapping):
        return Scenario.from_dict(dict(value))
    raise ConfigError("scenario", "expected a Scenario or a dict of its fields, got "
                                  f"{type(value).__name__} {value!r}")


def check_options(options: Mapping | None, extra: Sequence[str] = ()) -> dict:
    """Validate the keys of ``reset(options=...)``."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict, got {type(options).__name__} {options!r}")
    allowed = (*_OPTION_KEYS, *extra)
    for key in options:
        if key not in allowed:
            raise ValueError(f"unknown reset option {key!r}; allowed: {', '.join(allowed)}")
    return dict(options)


def as_actions(action: Any, n: int, shapes: Sequence[tuple[int, ...]]) -> np.ndarray:
    """Validate an action batch; returns a fresh float64 array of shape ``(n,)`` (unclipped).

    Raises ``ValueError`` naming the value and the expected shape and range when it is not
    numeric, has the wrong shape or is not finite.
    """
    expect = " or ".join(str(s) for s in shapes)
    try:
        a = np.array(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action {action!r} is not numeric; expected an array of shape "
                         f"{expect} in [-1, 1]") from None
    if a.shape not in [tuple(s) for s in shapes]:
        raise ValueError(f"action {action!r} has shape {a.shape}; expected shape {expect} "
                         "in [-1, 1]")
    a = a.reshape(n)
    if not np.isfinite(a).all():
        raise ValueError(f"action {action!r} is not finite; expected finite values of shape "
                         f"{expect} in [-1, 1]")
    return a


def scenario_dict(sc: Scenario) -> dict:
    """The scenario as a plain dict (tuples for vectors, so a shallow copy is independent)."""
    return {k: (tuple(v) if isinstance(v, list) else v) for k, v in sc.to_dict().items()}


def choose_substeps(cfg: CraneConfig, control_period: float, substeps: int | None) -> int:
    """RK4 steps per control period: ``substeps``, or ``ceil(control_period / default_dt)``
    when None. Raises :class:`ConfigError` when the step would exceed the fidelity's stability
    limit."""
    if substeps is None:
        return max(1, math.ceil(control_period / default_dt(cfg) - 1e-9))
    limit = stability_limit(cfg)
    if control_period / substeps > limit:
        raise ConfigError(
            "substeps", f"{substeps} gives an RK4 step of "
            f"{control_period / substeps:g} s (control_period "
            f"{control_period:g} s / substeps), above the stability limit "
            f"{limit:.3g} s of this fidelity (drum_support={cfg.model.drum_support}, "
            f"sheaves={cfg.model.sheaves}); allowed: substeps >= "
            f"{math.ceil(control_period / limit - 1e-9)}")
    return substeps


def _wrapping_time_limit(env: Any) -> int | None:
    """``max_episode_steps`` of the ``TimeLimit`` wrapper whose ``reset`` is calling ``env``'s
    (None when there is none). ``gymnasium.make`` gives the env itself a spec without
    ``max_episode_steps`` and adds the wrapper outside it, so the override of
    ``gymnasium.make(id, max_episode_steps=k)`` is only seen on the call stack of ``reset``."""
    frame = sys._getframe(2)
    for _ in range(16):
        if frame is None:
            return None
        owner = frame.f_locals.get("self")
        if (isinstance(owner, gym.wrappers.TimeLimit)
                and getattr(owner, "unwrapped", None) is env):
            return int(owner._max_episode_steps)
        frame = frame.f_back
    return None


def spec_time_limit(env: Any, time_limit: float | None) -> float:
    """The ``time_fraction`` divisor of a single env at a reset: ``time_limit`` when given,
    else the truncation of the ``TimeLimit`` wrapping it (``gymnasium.make(...,
    max_episode_steps=k)``) or of its spec, times the control period, as the vector envs
    derive it from their ``max_episode_steps``; else 400 x the control period."""
    if time_limit is not None:
        return float(time_limit)
    steps = _wrapping_time_limit(env)
    if steps is None:
        steps = getattr(getattr(env, "spec", None), "max_episode_steps", None)
    if steps is None or steps <= 0:
        steps = DEFAULT_MAX_EPISODE_STEPS
    return steps * env.task.control_period


def env_control_period(cfg: CraneConfig, control_period: Any) -> float:
    """The control period of an environment with the (resolved) config ``cfg`` (s):
    ``control_period`` when given; else the config's ``numerics.control_period`` when it is
    set (> 0); else :data:`DEFAULT_CONTROL_PERIOD`. An argument that contradicts a set config
    value is refused (``ValueError`` naming both), so neither is silently ignored."""
    from_config = cfg.numerics.control_period
    if control_period is None:
        return from_config or DEFAULT_CONTROL_PERIOD
    cp = check_control_period(control_period)
    if from_config and abs(from_config - cp) > 1e-12 * cp:
        raise ValueError(f"control_period={control_period!r} s contradicts the config's "
                         f"numerics.control_period {from_config:g} s; give one of them (or "
                         "the same value in both)")
    return cp


def check_control_period(control_period: Any) -> float:
    """``control_period`` as a float in [1e-4, 10] s; else ``ValueError``."""
    try:
        cp = positive_number("control_period", control_period)
    except ValueError:
        cp = math.nan
    if not 1e-4 <= cp <= 10.0:
        raise ValueError(f"control_period must be in [1e-4, 10] s, got {control_period!r}")
    return cp


def positive_number(name: str, v: Any) -> float:
    """``v`` as a float if it is a finite number > 0 (not a bool); else ``ValueError``."""
    if isinstance(v, (bool, np.bool_)) or not (
            isinstance(v, (int, float, np.integer, np.floating)) and math.isfinite(float(v))
            and float(v) > 0):
        raise ValueError(f"{name} must be a positive number, got {v!r}")
    return float(v)


def _positive_int(v: Any) -> bool:
    return (isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
            and v >= 1)


def set_task_arguments(task: Any, num_envs: Any, config: Any, fidelity: Any,
                       control_period: Any, substeps: Any,
                       time_limit: Any, distribution: Any, rated_load: Any,
                       overload_factor: Any, max_contact_force: Any,
                       clear_margin: Any) -> CraneConfig:
    """Check the arguments every batched task (v0 and v1) takes and set them on ``task``:
    ``n``, ``control_period`` (:func:`env_control_period`), ``_substeps_arg``, ``time_limit``,
    ``distribution``, ``rated_load``, ``overload_factor``, ``max_contact_force``,
    ``clear_margin``. Returns the resolved config (:func:`resolve_config`), for the task's
    first :meth:`set_config`."""
    if not _positive_int(num_envs):
        raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
    task.n = int(num_envs)
    cfg = resolve_config(config, fidelity)
    cp = env_control_period(cfg, control_period)
    task.control_period = cp
    if substeps is not None and not _positive_int(substeps):
        raise ValueError(f"substeps must be a positive integer or None, got {substeps!r}")
    task._substeps_arg = None if substeps is None else int(substeps)
    if time_limit is None:
        task.time_limit = DEFAULT_MAX_EPISODE_STEPS * cp
    else:
        try:
            task.time_limit = positive_number("time_limit", time_limit)
        except ValueError:
            raise ValueError(f"time_limit must be a positive number of seconds, got "
                             f"{time_limit!r}") from None
    task.distribution = DEFAULT_DISTRIBUTION if distribution is None else distribution
    if not isinstance(task.distribution, ScenarioDistribution):
        raise ValueError("distribution must be a ScenarioDistribution, got "
                         f"{type(task.distribution).__name__}")
    task.rated_load = positive_number("rated_load", rated_load)
    task.overload_factor = positive_number("overload_factor", overload_factor)
    task.max_contact_force = positive_number("max_contact_force", max_contact_force)
    task.clear_margin = float(clear_margin)
    return cfg


# ------------------------------------------------------------------ the batched task
class LiftTask:
    """``n`` lifts advanced together: state, observation, reward and termination, batched.

    All arrays have the batch as their first axis; physics in float64. One :meth:`step` is one
    control period: the actions (fractions of the synchronous speed, already clipped) are held
    for ``substeps`` RK4 steps of ``dt`` by one call of ``batch_advance`` (or
    ``batch_advance_parallel`` from :data:`PARALLEL_THRESHOLD` envs on: on a quiet 2-core machine it gave 1.85-1.97x
    the serial kernel's sub-env steps/s for N = 16-256; on a loaded shared VM it can be slower
    than serial, BENCHMARKS.md).

    See :class:`CraneLiftEnv` for the meaning of the arguments.
    """

    def __init__(self, num_envs: int = 1, *, config: CraneConfig | str | Path | None = None,
                 fidelity: str | None = None, control_period: float | None = None,
                 substeps: int | None = None, time_limit: float | None = None,
                 distribution: ScenarioDistribution | None = None,
                 reward_weights: Mapping[str, float] | None = None,
                 rated_load: float = 40000.0, overload_factor: float = 2.5,
                 max_contact_force: float = 1.0e6, clear_margin: float = 0.1,
                 parallel: bool | None = None):
        cfg = set_task_arguments(self, num_envs, config, fidelity, control_period, substeps,
                                 time_limit, distribution, rated_load, overload_factor,
                                 max_contact_force, clear_margin)
        n = self.n
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        for k, v in (reward_weights or {}).items():
            if k not in weights:
                raise ValueError(f"unknown reward term {k!r}; terms: {', '.join(REWARD_TERMS)}")
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"reward weight {k!r} must be a finite number, got {v!r}")
            weights[k] = float(v)
        self.reward_weights = weights
        self.fidelity = fidelity
        self.parallel = n >= PARALLEL_THRESHOLD if parallel is None else bool(parallel)
        # _kernel: the physics kernel (the numpy reference step uses it); _task_kernel: the
        # whole-step task kernel (both set by _bind_views)
        #: True: step with the numpy reference implementation (tests compare the two)
        self._reference = False

        self.ys = np.zeros((n, L.N_STATE))
        self.ps = np.zeros((n, L.N_PARAM))
        self.aux = np.zeros((n, L.N_AUX))
        # rows 0-4: RK4 work; 5, 6: the state and outputs before the step (for a rollback)
        self.work = np.zeros((n, TK.W_ROWS, TK.W_COLS))
        # every other per-env value lives in two packed buffers (few kernel arguments); the
        # attributes bound by _bind_views are views of their columns
        self._fs = np.zeros((n, TK.NF))
        self._is = np.zeros((n, TK.NI), dtype=np.int64)
        self._bind_views()
        self._inv_scale[:] = 1.0
        self.scenarios: list[Scenario | None] = [None] * n
        self._sc_values = np.zeros((n, SC_WIDTH))  # info["scenario_*"], see SCENARIO_FIELDS
        self.obs = np.zeros((n, OBS_DIM), dtype=np.float32)
        self._diverged = np.zeros(n, dtype=bool)
        self.set_config(cfg)

    _VIEWS = ("status", "t", "steps", "_prev_motor", "_prev_fric", "_prev_height",
              "action_clipped", "obs_clipped", "_inv_scale", "_local", "_wall", "_com", "terms",
              "reward", "failure", "_clearance", "_height", "_kernel", "_task_kernel")

    def _bind_views(self) -> None:
        """The per-env attributes as views of the packed buffers ``_fs`` and ``_is``."""
        fs, ist, n = self._fs, self._is, self.n
        self._kernel = batch_advance_parallel if self.parallel else batch_advance
        self._task_kernel = TK.task_step_parallel if self.parallel else TK.task_step
        self.status = ist[:, TK.I_STATUS]
        self.t = fs[:, TK.F_T]
        self.steps = ist[:, TK.I_STEPS]
        self._prev_motor = fs[:, TK.F_PREV_MOTOR]
        self._prev_fric = fs[:, TK.F_PREV_FRIC]
        self._prev_height = fs[:, TK.F_PREV_HEIGHT]
        self.action_clipped = ist[:, TK.I_ACLIP]
        self.obs_clipped = ist[:, TK.I_OCLIP]
        # per-env constants (set at reset)
        self._inv_scale = fs[:, TK.F_INV:TK.F_INV + OBS_DIM]
        # corners relative to the CoM, body frame
        self._local = fs[:, TK.F_LOCAL:TK.F_LOCAL + 24].reshape(n, 8, 3)
        assert np.shares_memory(self._local, fs)
        self._wall = fs[:, TK.F_WALL:TK.F_WALL + 2]  # wall distance from the cell centre, X, Y
        self._com = fs[:, TK.F_COM:TK.F_COM + 3]
        # results of the last step / reset
        self.terms = {k: fs[:, TK.F_TERMS + j] for j, k in enumerate(REWARD_TERMS)}
        self.reward = fs[:, TK.F_REWARD]
        self.failure = ist[:, TK.I_FAILURE]
        self._clearance = fs[:, TK.F_CLEAR]
        self._height = fs[:, TK.F_HEIGHT]

    def __getstate__(self) -> dict:
        # views would be pickled (and deep-copied) as independent arrays: rebind them instead
        state = self.__dict__.copy()
        for k in self._VIEWS:
            state.pop(k, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()

    @property
    def success(self) -> np.ndarray:
        """Whether each env's last step ended in success (fresh bool array)."""
        return self._is[:, TK.I_SUCCESS] != 0

    #: the observation's bounds (the adapters build their spaces from them)
    obs_low = OBS_LOW
    obs_high = OBS_HIGH

    # ---------------------------------------------------------------- configuration
    def set_config(self, config: CraneConfig | str | Path) -> None:
        """Use another parameter set from the next :meth:`reset` of each env on."""
        cfg = resolve_config(config, self.fidelity)
        env_control_period(cfg, self.control_period)  # a set period must agree
        self.config = cfg
        self.substeps = choose_substeps(cfg, self.control_period, self._substeps_arg)
        self.dt = self.control_period / self.substeps
        self._period = self.dt * self.substeps
        mass = self.rated_load + cfg.container.spreader_mass
        self.rated_weight = mass * GRAVITY  # N
        self.rated_share = self.rated_weight / 4.0  # N per fall
        self.tension_limit = self.overload_factor * self.rated_share  # N
        self._sync_constants()

    def _sync_constants(self) -> None:
        """Copy the task's constants (step, limits, reward weights) into the kernel buffer."""
        fs = self._fs
        fs[:, TK.F_DT] = self.dt
        fs[:, TK.F_NSUB] = self.substeps
        fs[:, TK.F_PERIOD] = self._period
        fs[:, TK.F_CPERIOD] = self.control_period
        fs[:, TK.F_RATED_W] = self.rated_weight
        fs[:, TK.F_TLIM] = self.tension_limit
        fs[:, TK.F_MAXCF] = self.max_contact_force
        fs[:, TK.F_CLEARM] = self.clear_margin
        for j, k in enumerate(REWARD_TERMS):
            fs[:, TK.F_W + j] = self.reward_weights[k]

    # ---------------------------------------------------------------- reset
    def reset(self, rows: Sequence[int] | np.ndarray, scenarios: Sequence[Scenario]) -> None:
        """Start new lifts in ``rows`` with ``scenarios``; updates :attr:`obs` for them."""
        cfg = self.config
        dy = np.zeros(L.N_STATE)
        for i, sc in zip(rows, scenarios, strict=True):
            p = pack_params(cfg, sc)
            y = initial_state(cfg, sc, p)
            self.ps[i] = p
            self.ys[i] = y
            evaluate(0.0, self.ys[i], self.ps[i], 0.0, dy, self.aux[i])
            self.aux[i, L.A_PEAK_CORNER_FN] = self.aux[i, L.A_CORNER_FN:L.A_CORNER_FN + 8].max()
            self.aux[i, L.A_PEAK_FALL_T] = self.aux[i, L.A_FALL_T:L.A_FALL_T + 4].max()
            self.scenarios[i] = sc
            self._sc_values[i] = scenario_values(sc)
            inv = np.ones(OBS_DIM)
            inv[O_HOIST] = 1.0 / p[L.P_DEPTH]
            inv[O_HSPEED] = p[L.P_U] / p[L.P_W0]
            inv[O_TENSION:O_TENSION + 4] = 1.0 / self.rated_share
            inv[O_WMOTOR] = 1.0 / p[L.P_W0]
            inv[O_TORQUE] = 1.0 / p[L.P_MMAX]
            inv[O_OFFSET:O_OFFSET + 2] = 1.0 / 0.1
            inv[O_ANG:O_ANG + 3] = 1.0 / 0.05
            inv[O_ANGD:O_ANGD + 3] = 1.0 / 0.2
            inv[O_SHIP:O_SHIP + 2] = 1.0 / 0.05
            inv[O_SHIPV:O_SHIPV + 2] = 1.0 / 0.1
            inv[O_MARGIN:O_MARGIN + 4] = 1.0 / 0.1
            inv[O_TIME] = 1.0 / self.time_limit
            self._inv_scale[i] = inv
            self._com[i] = p[L.P_COM:L.P_COM + 3]
            self._local[i] = G.corner_offsets(p)  # the kernel's corners, from the CoM
            self._wall[i] = (p[L.P_LX] + p[L.P_GAPX], p[L.P_LY] + p[L.P_GAPY])
        rows = np.asarray(rows, dtype=np.int64)
        self._sync_constants()
        if self._reference:
            self._reset_reference(rows)
        else:
            TK.task_reset_rows(rows, self.ys, self.ps, self.aux, self._fs, self._is, self.obs)

    # ---------------------------------------------------------------- step
    def step(self, actions: np.ndarray) -> np.ndarray:
        """Advance every env by one control period with ``actions`` (float64 ``(n,)`` in
        [-1, 1]); returns the termination flags and updates :attr:`obs`, :attr:`reward`,
        :attr:`terms`, :attr:`success` and :attr:`failure`."""
        if self._reference:
            return self._step_reference(actions)
        self._fs[:, TK.F_ACTION] = actions
        self._task_kernel(self.ys, self.ps, self.aux, self.work, self._fs, self._is, self.obs)
        return self._is[:, TK.I_DONE] != 0

    def step_one(self, action: float) -> bool:
        """:meth:`step` for a single env (``n == 1``) and a float action in [-1, 1]; returns
        whether it terminated."""
        if self._reference:
            return bool(self._step_reference(np.array([action]))[0])
        self._fs[0, TK.F_ACTION] = action
        return self._task_kernel(self.ys, self.ps, self.aux, self.work, self._fs, self._is,
                                 self.obs) > 0

    # ---------------------------------------------------------------- numpy reference
    def _reset_reference(self, rows: np.ndarray) -> None:
        self.t[rows] = 0.0
        self.steps[rows] = 0
        self.action_clipped[rows] = 0
        self.obs_clipped[rows] = 0
        for k in REWARD_TERMS:
            self.terms[k][rows] = 0.0
        self.reward[rows] = 0.0
        self._is[rows, TK.I_SUCCESS] = 0
        self._is[rows, TK.I_DONE] = 0
        self.failure[rows] = F_NONE
        obs, nclip = self._measure()
        self.obs[rows] = obs[rows]
        self.obs_clipped[rows] = nclip[rows]
        self._prev_motor[rows] = self.ys[rows, L.S_E_MOTOR]
        self._prev_fric[rows] = self.ys[rows, L.S_D_WALL_FRICTION]
        self._prev_height[rows] = self._height[rows]
        self._fill_info_reference()

    def _fill_info_reference(self) -> None:
        ys, aux, fs = self.ys, self.aux, self._fs
        fs[:, TK.F_MOTOR_POWER] = aux[:, L.A_MOTOR_POWER]
        fs[:, TK.F_FRICTION_POWER] = aux[:, L.A_WALL_FRICTION_POWER]
        fs[:, TK.F_MOTOR_ENERGY] = ys[:, L.S_E_MOTOR]
        fs[:, TK.F_WALL_FRICTION_ENERGY] = ys[:, L.S_D_WALL_FRICTION]
        fs[:, TK.F_WALL_CONTACT_ENERGY] = ys[:, L.S_D_WALL_CONTACT]
        fs[:, TK.F_FLOOR_FRICTION_ENERGY] = ys[:, L.S_D_FLOOR_FRICTION]
        fs[:, TK.F_HOIST_HEIGHT] = 0.5 * self.ps[:, L.P_R10] * ys[:, L.S_PHI10]
        fs[:, TK.F_CONTACT_FORCE] = aux[:, L.A_CORNER_FN:L.A_CORNER_FN + 8].sum(axis=1)
        fs[:, TK.F_CONTACT_FORCE_MAX] = aux[:, L.A_PEAK_CORNER_FN]
        fs[:, TK.F_FALL_TENSION_MAX] = aux[:, L.A_PEAK_FALL_T]
        fs[:, TK.F_N_WALL_CONTACTS] = aux[:, L.A_N_WALL_CONTACTS]

    def _measure(self) -> tuple[np.ndarray, np.ndarray]:
        """Observation of every env (clipped float32, fresh) and the number of clipped elements;
        updates the container's clearance above the rim and its height in the hold frame."""
        ys, aux = self.ys, self.aux
        n = self.n
        th = ys[:, L.S_ANG:L.S_ANG + 3]
        a = G.rotation_matrices(np.ascontiguousarray(th))
        pos = ys[:, L.S_POS:L.S_POS + 3]
        at = a.transpose(0, 2, 1)
        corners = pos[:, None, :] + self._local @ at  # (n, 8, 3) world
        centre = pos - (self._com[:, None, :] @ at)[:, 0, :]
        ship = aux[:, L.A_SHIP_POS:L.A_SHIP_POS + 3]
        self._clearance[:] = (corners[:, :4, 2].min(axis=1) - ship[:, 2]
                              - self.ps[:, L.P_DEPTH])
        self._height[:] = pos[:, 2] - ship[:, 2]

        raw = np.empty((n, OBS_DIM))
        half_r = 0.5 * self.ps[:, L.P_R10]
        raw[:, O_HOIST] = half_r * ys[:, L.S_PHI10]
        raw[:, O_HSPEED] = ys[:, L.S_W10]  # x u / w0 == hook speed / full hook speed
        raw[:, O_TENSION:O_TENSION + 4] = aux[:, L.A_FALL_T:L.A_FALL_T + 4]
        raw[:, O_WMOTOR] = ys[:, L.S_W1]
        raw[:, O_TORQUE] = aux[:, L.A_MOTOR_TORQUE]
        raw[:, O_OFFSET:O_OFFSET + 2] = centre[:, :2] - ship[:, :2]
        raw[:, O_ANG:O_ANG + 3] = th
        raw[:, O_ANGD:O_ANGD + 3] = ys[:, L.S_ANGD:L.S_ANGD + 3]
        raw[:, O_SHIP:O_SHIP + 2] = ship[:, :2]
        raw[:, O_SHIPV:O_SHIPV + 2] = aux[:, L.A_SHIP_VEL:L.A_SHIP_VEL + 2]
        cmax = corners.max(axis=1)
        cmin = corners.min(axis=1)
        raw[:, O_MARGIN] = ship[:, 0] + self._wall[:, 0] - cmax[:, 0]
        raw[:, O_MARGIN + 1] = cmin[:, 0] - (ship[:, 0] - self._wall[:, 0])
        raw[:, O_MARGIN + 2] = ship[:, 1] + self._wall[:, 1] - cmax[:, 1]
        raw[:, O_MARGIN + 3] = cmin[:, 1] - (ship[:, 1] - self._wall[:, 1])
        raw[:, O_TIME] = self.t
        raw *= self._inv_scale
        clipped = np.clip(raw, _OBS_LOW64, _OBS_HIGH64)
        nclip = np.count_nonzero(clipped != raw, axis=1)
        self._diverged = np.abs(raw).max(axis=1) > DIVERGENCE_LIMIT
        return clipped.astype(np.float32), nclip

    def _step_reference(self, actions: np.ndarray) -> np.ndarray:
        """:meth:`step` in vectorised numpy (the implementation before the task kernel)."""
        ys_prev = self.ys.copy()
        aux_prev = self.aux.copy()
        w_cmd = actions * self.ps[:, L.P_W0]
        status = np.zeros(self.n, dtype=np.int64)
        self._kernel(self.t.copy(), self.ys, self.ps, w_cmd, self.dt, self.substeps,
                     self.work[:, :5].copy(), self.aux, status)
        self.status[:] = status
        self.steps += 1
        self.t[:] = self.steps * self._period
        # a diverged env keeps its state before the step: its observation stays finite
        bad = self.status != STATUS_OK
        if bad.any():
            self.ys[bad] = ys_prev[bad]
            self.aux[bad] = aux_prev[bad]
        obs, nclip = self._measure()
        diverged = self._diverged
        if diverged.any():
            self.ys[diverged] = ys_prev[diverged]
            self.aux[diverged] = aux_prev[diverged]
            obs, nclip = self._measure()
            bad = bad | diverged
        self.obs[:] = obs
        self.obs_clipped += nclip

        ys, aux, w = self.ys, self.aux, self.reward_weights
        e_motor = ys[:, L.S_E_MOTOR]
        fric = ys[:, L.S_D_WALL_FRICTION]
        d_motor = np.maximum(e_motor - self._prev_motor, 0.0)
        d_fric = fric - self._prev_fric
        gain = self._height - self._prev_height
        self._prev_motor[:] = e_motor
        self._prev_fric[:] = fric
        self._prev_height[:] = self._height

        # peaks over every RK4 step of the period (the kernel tracks them): short impacts count
        t_max = aux[:, L.A_PEAK_FALL_T]
        f_max = aux[:, L.A_PEAK_CORNER_FN]
        failure = np.zeros(self.n, dtype=np.int64)
        failure[f_max > self.max_contact_force] = F_CONTACT
        failure[t_max > self.tension_limit] = F_OVERLOAD
        failure[bad] = F_NUMERICAL
        failure[self.status == STATUS_LEDGER] = F_LEDGER
        failure[self.status == STATUS_CARDAN] = F_CARDAN
        failed = failure != F_NONE
        success = (self._clearance > self.clear_margin) & ~failed
        self.failure[:] = failure
        self._is[:, TK.I_SUCCESS] = success

        f_sum = aux[:, L.A_CORNER_FN:L.A_CORNER_FN + 8].sum(axis=1)
        terms = self.terms
        terms["friction"][:] = -w["friction"] * (d_fric * 1e-3)
        terms["contact"][:] = -w["contact"] * (f_sum / self.rated_weight * self.control_period)
        terms["energy"][:] = -w["energy"] * (d_motor * 1e-6)
        terms["progress"][:] = w["progress"] * gain
        terms["time"][:] = np.full(self.n, -w["time"])
        terms["success"][:] = w["success"] * success
        terms["failure"][:] = -w["failure"] * failed
        total = np.zeros(self.n)
        for k in REWARD_TERMS:  # the same order as ``sum(info[f"reward_{k}"] ...)``
            total = total + terms[k]
        self.reward[:] = total
        self._fill_info_reference()
        done = success | failed
        self._is[:, TK.I_DONE] = done
        return done

    # ---------------------------------------------------------------- info
    # The numeric info values were computed with the step (or reset) into the columns
    # F_INFO .. F_INFO + N_INFO of the float buffer, in INFO_KEYS order; these only copy them.
    def info_columns(self) -> dict[str, np.ndarray]:
        """``info`` of every env as fresh arrays of shape ``(n,)`` (keys :data:`INFO_KEYS`)."""
        fs, ist = self._fs, self._is
        # one transposed copy; each key gets its own row of it
        block = fs[:, TK.F_INFO:TK.F_INFO + len(_INFO_FLOAT_KEYS)].T.copy()
        out: dict[str, np.ndarray] = dict(zip(_INFO_FLOAT_KEYS, block, strict=True))
        out["n_wall_contacts"] = fs[:, TK.F_N_WALL_CONTACTS].astype(np.int64)
        out["time"] = fs[:, TK.F_T].copy()
        out["is_success"] = ist[:, TK.I_SUCCESS] != 0
        out["failure"] = ist[:, TK.I_FAILURE].copy()
        out["action_clipped"] = ist[:, TK.I_ACLIP].copy()
        out["obs_clipped"] = ist[:, TK.I_OCLIP].copy()
        vals = self._sc_values
        for key, (_, j, w) in zip(SCENARIO_KEYS, _SC_SLICES, strict=True):
            out[key] = vals[:, j:j + w].copy() if w else vals[:, j].copy()
        return out

    def info_row(self, i: int) -> dict:
        """``info`` of env ``i`` as a dict of Python scalars (keys :data:`INFO_KEYS`)."""
        return _info_dict(self._fs[i, _INFO_SLICE].tolist(), self._is[i].tolist(),
                          self._sc_values[i])

    def info_list(self) -> list[dict]:
        """``info`` of every env as a list of dicts of Python scalars."""
        return [_info_dict(v, r, d) for v, r, d in zip(self._fs[:, _INFO_SLICE].tolist(),
                                                       self._is.tolist(), self._sc_values,
                                                       strict=True)]


def _scenario_info(values: np.ndarray) -> dict:
    """One env's ``scenario_<field>`` values: floats and fresh float64 arrays."""
    row = values.copy()
    flat = row.tolist()
    return {key: (row[j:j + w] if w else flat[j])
            for key, (_, j, w) in zip(SCENARIO_KEYS, _SC_SLICES, strict=True)}


def _info_dict(v: list, r: list, scenario: np.ndarray) -> dict:
    """One env's ``info`` from its numeric block ``v`` (``fs[F_INFO:F_INFO + N_INFO]`` as a
    list) and its integer row ``r`` (``ist``). A dict display: twice as fast as
    ``dict(zip(INFO_KEYS, ...))``; the import-time check below keeps it in step with
    :data:`INFO_KEYS` and the task kernel's columns."""
    return {
        "reward_friction": v[0], "reward_contact": v[1], "reward_energy": v[2],
        "reward_progress": v[3], "reward_time": v[4], "reward_success": v[5],
        "reward_failure": v[6], "motor_power": v[7], "friction_power": v[8],
        "motor_energy": v[9], "wall_friction_energy": v[10], "wall_contact_energy": v[11],
        "floor_friction_energy": v[12], "hoist_height": v[13], "clearance": v[14],
        "contact_force": v[15], "contact_force_max": v[16], "fall_tension_max": v[17],
        "n_wall_contacts": int(v[18]), "time": v[19],
        "is_success": r[5] != 0, "failure": r[2], "action_clipped": r[3],
        "obs_clipped": r[4], **_scenario_info(scenario),
    }


_INFO_SLICE = slice(TK.F_INFO, TK.F_INFO + TK.N_INFO)
assert (TK.I_SUCCESS, TK.I_FAILURE, TK.I_ACLIP, TK.I_OCLIP) == (5, 2, 3, 4)
assert tuple(_info_dict(list(range(TK.N_INFO)), [0] * TK.NI, np.zeros(SC_WIDTH))) == INFO_KEYS
assert [TK.F_INFO + j for j in (7, 14, 18, 19)] == [TK.F_MOTOR_POWER, TK.F_CLEAR,
                                                    TK.F_N_WALL_CONTACTS, TK.F_T]


# ------------------------------------------------------------------ the Gymnasium env
class CraneLiftEnv(SingleEnvRendering, gym.Env):
    r"""Lift a container out of a ship's cell guide with a ship-to-shore crane's hoist.

    Description
    -----------
    The crane-cargo-ship model of Bogdevicius et al. (Eksploatacja i Niezawodnosc 2022): an
    asynchronous hoist motor with a torque lag and a ramped drive, an elastic two-shaft gearbox,
    the hoist drum, two wire ropes reeved 2:1 (four load-bearing falls) and the container +
    spreader as a rigid body in the ship's cell guide, whose walls oscillate with the ship
    (Hertz contact with Stribeck friction at the container's corners). The agent sets the hoist
    motor's speed reference each control period; the task is to lift the container clear of the
    hold quickly while wasting little energy and rubbing and striking the cell walls as little
    as possible. The physics (float64, fixed-step RK4) is the numba kernel of
    :mod:`crane_env.kernel`; this class is the ``n = 1`` case of :class:`LiftTask`, the
    batched task that :class:`~crane_env.envs.vector.CraneLiftVectorEnv` and
    :class:`~crane_env.envs.sb3.CraneLiftSB3VecEnv` share.

    Action Space
    ------------
    ``Box(-1.0, 1.0, (1,), float32)``:

    ===  ====================  ======  =====================================================
    idx  name                  unit    meaning and scaling
    ===  ====================  ======  =====================================================
    0    hoist_speed_ref       -       motor speed reference as a fraction of the synchronous
                                       speed w0 (78.83 rad/s in the paper profile): the
                                       kernel's command is ``action * w0`` rad/s; positive
                                       hoists, negative lowers; 1.0 is full hoisting speed
                                       (about 0.69 m/s of hook speed at rated slip). The
                                       drive's ramp (0 to w0 in 0.7 s) and torque limit act
                                       on it physically.
    ===  ====================  ======  =====================================================

    The action is held for one control period (``control_period``, default 0.1 s). A finite
    action outside [-1, 1] is clipped and counted in ``info["action_clipped"]``; a non-finite
    action or one of another shape than ``(1,)`` (or a scalar) raises ``ValueError``.

    Observation Space
    -----------------
    ``Box(low, high, (25,), float32)``. Each element is its physical value divided by the
    divisor below, then clipped to ``[low, high]``; the number of clipped elements is counted in
    ``info["obs_clipped"]``. Every call returns a fresh array.

    ===  ================  =====  ========================================  ====================  ====  ====
    idx  name              unit   meaning                                   divisor               low   high
    ===  ================  =====  ========================================  ====================  ====  ====
    0    hoist_position    m      hook travel ``r10 phi10 / 2`` since the   hold depth (10 m)     -1    2
                                  start (drum-derived, 2:1 reeving)
    1    hoist_speed       m/s    hook speed ``r10 w10 / 2``                full hook speed       -2    2
                                                                            ``w0 r10 / (2 u)``
    2-5  fall_tension_i    N      tension of fall i (0, 1: rope 0 at        rated share           0     3
                                  -y, +y; 2, 3: rope 1)                     ``(rated_load +
                                                                            spreader) g / 4``
    6    motor_speed       rad/s  motor rotor speed                         w0                    -2    2
    7    motor_torque      N m    motor torque                              torque limit          -1.5  1.5
    8    offset_x          m      container centre X relative to the        0.1 m                 -2    2
                                  (moving) cell centre
    9    offset_y          m      same, Y                                   0.1 m                 -2    2
    10   tilt_x            rad    Cardan angle th1 (about X)                0.05 rad              -2    2
    11   tilt_y            rad    Cardan angle th2 (about Y)                0.05 rad              -2    2
    12   yaw               rad    Cardan angle th3 (about Z)                0.05 rad              -2    2
    13   tilt_x_rate       rad/s  d th1 / dt                                0.2 rad/s             -2    2
    14   tilt_y_rate       rad/s  d th2 / dt                                0.2 rad/s             -2    2
    15   yaw_rate          rad/s  d th3 / dt                                0.2 rad/s             -2    2
    16   ship_x            m      cell (ship) offset X                      0.05 m                -2    2
    17   ship_y            m      cell (ship) offset Y                      0.05 m                -2    2
    18   ship_vx           m/s    cell (ship) velocity X                    0.1 m/s               -2    2
    19   ship_vy           m/s    cell (ship) velocity Y                    0.1 m/s               -2    2
    20   margin_px         m      distance from the +X wall to the          0.1 m                 -1    2
                                  container's outermost corner (< 0: in
                                  contact)
    21   margin_mx         m      same, -X wall                             0.1 m                 -1    2
    22   margin_py         m      same, +Y wall                             0.1 m                 -1    2
    23   margin_my         m      same, -Y wall                             0.1 m                 -1    2
    24   time_fraction     s      elapsed time                              ``time_limit``        0     1
    ===  ================  =====  ========================================  ====================  ====  ====

    The ship's Z motion is not observed: the default distribution keeps it at zero.

    Rewards
    -------
    The reward of a step is the sum, in this order, of the terms below; each is also returned as
    ``info["reward_<term>"]`` and they add up to the reward exactly
    (``reward == sum(info[f"reward_{k}"] for k in REWARD_TERMS)``). The weights ``w`` are the
    ``reward_weights`` argument (a dict overriding :data:`DEFAULT_REWARD_WEIGHTS`).

    ==========  ========  ==============================================================
    term        default   value
    ==========  ========  ==============================================================
    friction    0.1       ``-w`` x energy dissipated by wall friction during the step (kJ)
                          (= mean wall-friction power x control period), from the kernel's
                          energy ledger
    contact     1.0       ``-w`` x sum of the 8 corner-wall normal forces at the end of the
                          step / rated weight ``(rated_load + spreader) g`` x control
                          period (s): a sampled wall impulse
    energy      1.0       ``-w`` x positive part of the motor's shaft work during the step
                          (MJ), from the ledger; regenerated energy is not rewarded
    progress    1.0       ``+w`` x height gained by the container's centre of mass in the
                          hold frame during the step (m; negative when lowered)
    time        0.01      ``-w`` every step
    success     10.0      ``+w`` on the step that ends in success
    failure     10.0      ``-w`` on the step that ends in failure
    ==========  ========  ==============================================================

    Starting State
    --------------
    The container rests on the hold floor (the container below) in the centre of its cell,
    moving with the ship, ropes just taut, motor at standstill. The scenario (cargo mass,
    centre-of-mass offset, gaps, ship motion, initial offset in the cell) is
    ``reset(options={"scenario": Scenario or dict})`` or drawn with ``self.np_random`` from
    ``distribution`` (default :data:`~crane_env.envs.distribution.DEFAULT_DISTRIBUTION`: the
    paper's measured masses, 67 % 25-32 t, 15 % 2-4 t, the rest 4-25 t; gaps 10-50 mm per side;
    ship motion 0-20 mm at 0.2-0.4 Hz in X and Y with random phase; small centre-of-mass
    offsets). ``options={"config": CraneConfig, profile name or YAML path}`` replaces the
    parameter set from that reset on.

    Episode End
    -----------
    Termination (``terminated=True``):

    * success: the lowest bottom corner of the container is more than ``clear_margin``
      (0.1 m) above the rim of the cell (``info["is_success"]=True``);
    * failure ``"rope_overload"``: a fall tension exceeds ``overload_factor`` (2.5) x the
      static share of the rated load, ``(rated_load + spreader) g / 4`` (247 kN by default), at
      any RK4 step of the control period;
    * failure ``"contact_force"``: a corner's wall normal force exceeds ``max_contact_force``
      (1 MN) at any RK4 step of the control period;
    * failure ``"numerical"``: the integration diverged: the kernel reported a non-finite
      state, or an observed quantity exceeds 1000 x its divisor (:data:`DIVERGENCE_LIMIT`,
      e.g. a fall tension of 1000 rated shares); the state before the step is kept, so the
      final observation is finite and the step's physical reward terms are 0.
    * failure ``"energy_ledger"``: the state stayed finite but the energy ledger stopped
      closing: over the control period, the work done on the system differs from its change
      of stored energy plus its dissipation by more than 1 % of the period's energy flow plus
      1 J (:data:`crane_env.kernel.integrator.LEDGER_REL_TOL`, ``LEDGER_ABS_TOL``; a healthy
      integration stays below 1e-4 of the flow even in a full-speed drop on the floor). The
      state before the step is kept, as for ``"numerical"``.
    * failure ``"cardan_singularity"``: the container's pitch passed 80 degrees
      (:data:`crane_env.kernel.geometry.PITCH_LIMIT`; the Cardan angles are singular at 90);
      the state before the step is kept, as for ``"numerical"``.

    ``info["failure"]`` is the failure's integer code: 0 none, 1 ``numerical``, 2
    ``rope_overload``, 3 ``contact_force``, 4 ``energy_ledger`` (names: :data:`FAILURES`,
    :func:`failure_name`; the same codes as ``CraneLift-v1``). Truncation: after
    ``max_episode_steps`` (400 steps = 40 s) by Gymnasium's ``TimeLimit`` wrapper that
    ``gymnasium.make`` adds. A full-speed lift takes about 15 s.

    Arguments
    ---------
    ``gymnasium.make("CraneLift-v0", **kwargs)``:

    ==================  ===========  =========================================================
    argument            default      meaning
    ==================  ===========  =========================================================
    config              None         CraneConfig, profile name (``"paper"``, ``"sts"``) or
                                     YAML path; None: the paper profile
    fidelity            None         ``"fast"``: massless sheaves + rigid drum support
                                     (the same 1 ms step, ~30 % cheaper, see
                                     :func:`crane_env.packing.default_dt`); ``"full"``:
                                     inertial sheaves + drum in its bearing; None: the
                                     config's own switches, or ``"fast"`` when ``config`` is
                                     None
    control_period      None         s per step (the action is held over it); None: the
                                     config's ``numerics.control_period`` when it is
                                     set (> 0), else 0.1; a value that contradicts a
                                     set config value is refused (``ValueError``)
    substeps            None         RK4 steps per control period; None:
                                     ``ceil(control_period / default_dt(config))``; the RK4
                                     step is control_period / substeps and may not exceed
                                     the fidelity's stability limit (``ConfigError``)
    time_limit          None         s, the divisor of ``time_fraction``; None:
                                     the spec's ``max_episode_steps`` (400 unless
                                     ``gymnasium.make`` is given another) x control_period
    distribution        None         :class:`ScenarioDistribution` of the reset scenarios
    reward_weights      None         dict overriding :data:`DEFAULT_REWARD_WEIGHTS`
    rated_load          40000        kg, the crane's rated load under the spreader
    overload_factor     2.5          rope overload limit, x the rated static fall share
    max_contact_force   1e6          N, corner wall-force failure limit
    clear_margin        0.1          m above the rim for success
    render_mode         None         ``"rgb_array"``: ``render()`` returns a side view of
                                     the hold (walls, tilted container, falls, contacts)
                                     and a power/tension strip; ``"human"``: shown live in
                                     a matplotlib window (headless: one warning, no window)
    ==================  ===========  =========================================================

    ``info`` (every step and reset): ``reward_<term>`` for each term (0 at reset),
    ``motor_power`` and ``friction_power`` (W, at the end of the step), the ledger's cumulative
    ``motor_energy``, ``wall_friction_energy``, ``wall_contact_energy`` and
    ``floor_friction_energy`` (J), ``hoist_height`` (m), ``clearance`` (m, lowest bottom corner
    above the rim), ``contact_force`` (N, sum of the corner-wall normal forces at the end of
    the step), ``contact_force_max`` and ``fall_tension_max`` (N, the largest corner-wall
    normal force and fall tension at any RK4 step of the step: the failure criteria),
    ``n_wall_contacts``, ``time`` (s), ``is_success``, ``failure``, ``action_clipped`` and
    ``obs_clipped`` (counts since the reset), and the Scenario's fields as numbers,
    ``scenario_<field>`` (floats, and float64 arrays for the vectors, e.g.
    ``scenario_com_offset`` (3,); :func:`scenario_from_info` turns them back into a Scenario).
    Every value is numeric, so the vector envs batch them: ``(n,)`` arrays,
    ``infos["scenario_com_offset"]`` ``(n, 3)``.

    Version History
    ---------------
    * v0: initial version (pre-release; the kernel's contact-aware step refinement changed
      trajectories with fast impacts, and the golden rollout was regenerated with it).
      Later, with the same trajectories: ``info["failure"]`` an integer code and the
      scenario in numeric ``info["scenario_<field>"]`` (were a name and
      ``info["scenario"]``, a dict with tuples); render modes
      ``"rgb_array"`` and ``"human"``; ``time_fraction`` from the spec's truncation.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(self, render_mode: str | None = None, *,
                 config: CraneConfig | str | Path | None = None, fidelity: str | None = None,
                 control_period: float | None = None, substeps: int | None = None,
                 time_limit: float | None = None,
                 distribution: ScenarioDistribution | None = None,
                 reward_weights: Mapping[str, float] | None = None,
                 rated_load: float = 40000.0, overload_factor: float = 2.5,
                 max_contact_force: float = 1.0e6, clear_margin: float = 0.1):
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.task = LiftTask(1, config=config, fidelity=fidelity, control_period=control_period,
                             substeps=substeps, time_limit=time_limit,
                             distribution=distribution, reward_weights=reward_weights,
                             rated_load=rated_load, overload_factor=overload_factor,
                             max_contact_force=max_contact_force, clear_margin=clear_margin,
                             parallel=False)
        self._time_limit_arg = time_limit
        self.metadata = render_metadata(self.metadata, self.task.control_period)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = spaces.Box(OBS_LOW.copy(), OBS_HIGH.copy(), dtype=np.float32)
        self._started = False

    @property
    def scenario(self) -> Scenario | None:
        """The current lift's scenario."""
        return self.task.scenarios[0]

    @property
    def config(self) -> CraneConfig:
        """The current parameter set."""
        return self.task.config

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        opts = check_options(options)
        if "config" in opts:
            self.task.set_config(opts["config"])
        if opts.get("scenario") is not None:
            sc = as_scenario(opts["scenario"])
        else:
            sc = self.task.distribution.sample(self.np_random)
        self.task.time_limit = spec_time_limit(self, self._time_limit_arg)
        self.task.reset([0], [sc])
        self._started = True
        if self.render_mode == "human":
            self._show_human()
        return self.task.obs[0].copy(), self._info()

    def step(self, action):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        task = self.task
        # fast path for the usual float ndarray of shape (1,); anything else is validated
        if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
            a = float(action[0])
            if not math.isfinite(a):
                as_actions(action, 1, ((1,), ()))  # raises the ValueError
        else:
            a = float(as_actions(action, 1, ((1,), ()))[0])
        clipped = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
        if clipped != a:
            task.action_clipped[0] += 1
        terminated = task.step_one(clipped)
        if self.render_mode == "human":
            self._show_human()
        return (task.obs[0].copy(), float(task.reward[0]), bool(terminated), False,
                task.info_row(0))

    def _info(self) -> dict:
        return self.task.info_row(0)


__all__ = ["DEFAULT_CONTROL_PERIOD", "PARALLEL_THRESHOLD", "choose_substeps",
           "positive_number", "set_task_arguments", "DEFAULT_REWARD_WEIGHTS", "FAILURES", "INFO_KEYS",
           "OBS_DIM", "OBS_HIGH", "OBS_LOW", "OBS_NAMES", "OBS_TABLE", "REWARD_TERMS",
           "CraneLiftEnv", "LiftTask", "as_actions", "as_scenario", "check_options",
           "resolve_config", "scenario_dict", "failure_name", "scenario_from_info",
           "scenario_values", "SCENARIO_FIELDS", "SCENARIO_KEYS", "spec_time_limit"]
