r"""The task spec of ``CraneLift-v1``: every measurement, observation element, reward term and
info column, defined once.

Everything else derives from the tables of this module: the numba task kernel's column offsets
(:mod:`crane_env.envs.task_kernel_v1`), the observation space and its bounds,
``env.unwrapped.observation_structure`` (name -> index or slice, as Gymnasium's MuJoCo v5 envs
have), the environment docstring's tables (:func:`observation_table`, :func:`reward_table`,
:func:`info_table`), the baselines' feature scaling (:meth:`ObservationSpec.features`) and the
tests. Adding an observation of an existing measurement means adding one row to
:data:`OBSERVATION`; a new measurement also needs its line in the task kernel's
``_measure``.

Measurements
    Physical quantities in SI units, computed by the task kernel at the end of every control
    step (and at reset) into the measurement buffer; the observation is a selection of them,
    each divided by a divisor and clipped to its bounds; every measurement is also an info
    column. "Per step" quantities (``peak_*``, ``*_energy``, ``motor_work``) cover the control
    period that just ended; peaks are over every RK4 step of it (sub-steps included).

Divisors
    A divisor is a number or the name of a quantity of the current parameter set
    (:data:`DIVISORS`): ``depth`` is the config's hold depth, ``full_hook_speed`` its hook speed
    at the synchronous motor speed, so the ``sts`` profile's 14 m hold and faster hook scale
    correctly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_env.kernel import layout as L
from crane_env.params import GRAVITY


@dataclass(frozen=True)
class Measurement:
    """A physical quantity the task kernel computes every step."""

    name: str
    unit: str
    meaning: str


@dataclass(frozen=True)
class ObsElement:
    """One observation element: ``clip(measurement / divisor, low, high)``."""

    name: str
    source: str  # the measurement
    divisor: str | float  # a key of DIVISORS or a number in the measurement's unit
    low: float
    high: float
    ship: str = ""  # "", "position" or "motion": masked by observe_ship (see OBSERVE_SHIP)


@dataclass(frozen=True)
class RewardTerm:
    """One named reward term: ``reward_<name> = sign x weight x quantity``."""

    name: str
    unit: str  # of the quantity the weight multiplies
    definition: str
    sign: float  # +1: a gain, -1: a cost
    weights: Mapping[str, float]  # preset -> default weight


# ---------------------------------------------------------------- measurements
MEASUREMENTS: tuple[Measurement, ...] = (
    Measurement("hoist_position", "m", "hook travel r10 phi10 / 2 since the start (drum-derived)"),
    Measurement("hoist_speed", "m/s", "hook speed r10 w10 / 2"),
    Measurement("fall_tension_0", "N", "tension of fall 0 (rope 0, -y)"),
    Measurement("fall_tension_1", "N", "tension of fall 1 (rope 0, +y)"),
    Measurement("fall_tension_2", "N", "tension of fall 2 (rope 1, -y)"),
    Measurement("fall_tension_3", "N", "tension of fall 3 (rope 1, +y)"),
    Measurement("motor_speed", "rad/s", "motor rotor speed w1"),
    Measurement("motor_torque", "N m", "motor torque"),
    Measurement("offset_x", "m", "container centre X relative to the (moving) cell centre"),
    Measurement("offset_y", "m", "container centre Y relative to the cell centre"),
    Measurement("vel_x", "m/s", "container centre-of-mass velocity X relative to the cell"),
    Measurement("vel_y", "m/s", "container centre-of-mass velocity Y relative to the cell"),
    Measurement("tilt_x", "rad", "Cardan angle th1 (about X)"),
    Measurement("tilt_y", "rad", "Cardan angle th2 (about Y)"),
    Measurement("yaw", "rad", "Cardan angle th3 (about Z)"),
    Measurement("tilt_x_rate", "rad/s", "d th1 / dt"),
    Measurement("tilt_y_rate", "rad/s", "d th2 / dt"),
    Measurement("yaw_rate", "rad/s", "d th3 / dt"),
    Measurement("ship_x", "m", "cell (ship) offset X"),
    Measurement("ship_y", "m", "cell (ship) offset Y"),
    Measurement("ship_vx", "m/s", "cell (ship) velocity X"),
    Measurement("ship_vy", "m/s", "cell (ship) velocity Y"),
    Measurement("ship_amp_x", "m", "amplitude of the ship's X motion"),
    Measurement("ship_amp_y", "m", "amplitude of the ship's Y motion"),
    Measurement("ship_freq_x", "Hz", "frequency of the ship's X motion"),
    Measurement("ship_freq_y", "Hz", "frequency of the ship's Y motion"),
    Measurement("ship_phase_sin_x", "-", "sin of the X motion's phase w t + phi "
                "(ship_x = amp sin(phase))"),
    Measurement("ship_phase_cos_x", "-", "cos of the X motion's phase"),
    Measurement("ship_phase_sin_y", "-", "sin of the Y motion's phase"),
    Measurement("ship_phase_cos_y", "-", "cos of the Y motion's phase"),
    Measurement("margin_px", "m", "gap between the +X wall and the outermost container corner "
                "below the rim (< 0: contact; no corner below the rim: the element's high "
                "bound x divisor)"),
    Measurement("margin_mx", "m", "same, -X wall"),
    Measurement("margin_py", "m", "same, +Y wall"),
    Measurement("margin_my", "m", "same, -Y wall"),
    Measurement("wall_force_px", "N", "normal force of the +X wall on the container, end of step"),
    Measurement("wall_force_mx", "N", "same, -X wall"),
    Measurement("wall_force_py", "N", "same, +Y wall"),
    Measurement("wall_force_my", "N", "same, -Y wall"),
    Measurement("reference", "-", "speed reference at the end of the step (fraction of w0): "
                "the last action (level mode) or the ramped level (ramp mode)"),
    Measurement("time", "s", "time since the reset"),
    # info only
    Measurement("motor_power", "W", "motor shaft power M w1 at the end of the step"),
    Measurement("peak_motor_power", "W", "largest motor shaft power at any RK4 step of the step"),
    Measurement("peak_fall_tension", "N", "largest fall tension at any RK4 step of the step"),
    Measurement("peak_corner_force", "N", "largest corner-wall normal force at any RK4 step"),
    Measurement("tension_factor", "-", "dynamic rope-tension factor of the step: "
                "peak_fall_tension / static share (suspended weight / 4) - 1"),
    Measurement("peak_acc_z", "m/s^2", "largest |vertical acceleration| of the container's "
                "centre of mass at any RK4 step of the step"),
    Measurement("friction_energy", "J", "energy dissipated by wall friction during the step "
                "(energy ledger)"),
    Measurement("contact_energy", "J", "energy dissipated in the wall contacts during the step "
                "(energy ledger, contact hysteresis)"),
    Measurement("motor_work", "J", "motor shaft work during the step (negative: regenerated)"),
    Measurement("clearance", "m", "lowest bottom corner above the rim"),
    Measurement("height", "m", "container centre-of-mass height in the hold frame"),
    Measurement("lateral_speed", "m/s", "container centre-of-mass speed in X-Y relative to the "
                "cell"),
    Measurement("exit_sway_speed", "m/s", "lateral_speed on the step in which the lowest bottom "
                "corner passes the rim, 0 on every other step"),
    Measurement("n_wall_contacts", "-", "number of active corner-wall contacts"),
)
MEASUREMENT_NAMES = tuple(m.name for m in MEASUREMENTS)
M = {name: i for i, name in enumerate(MEASUREMENT_NAMES)}
N_MEAS = len(MEASUREMENTS)

# ---------------------------------------------------------------- divisors
#: named divisors: name -> what it is (the values: :func:`divisor_values`)
DIVISORS: dict[str, str] = {
    "depth": "the config's hold depth (10 m paper, 14 m sts)",
    "full_hook_speed": "hook speed at the synchronous speed, w0 r10 / (2 u)",
    "rated_share": "rated static fall share (rated_load + spreader) g / 4",
    "w0": "synchronous motor speed",
    "torque_limit": "the drive's torque limit",
    "wall_force": "a tenth of the rated weight, (rated_load + spreader) g / 10",
    "time_limit": "the episode's time limit (s)",
}


def divisor_values(p: np.ndarray, *, rated_load: float, spreader_mass: float,
                   time_limit: float) -> dict[str, float]:
    """The named divisors for the packed parameters ``p`` of one lift."""
    rated_weight = (rated_load + spreader_mass) * GRAVITY
    return {"depth": float(p[L.P_DEPTH]),
            "full_hook_speed": float(0.5 * p[L.P_R10] * p[L.P_W0] / p[L.P_U]),
            "rated_share": rated_weight / 4.0, "w0": float(p[L.P_W0]),
            "torque_limit": float(p[L.P_MMAX]), "wall_force": rated_weight / 10.0,
            "time_limit": float(time_limit)}


# ---------------------------------------------------------------- observation
OBSERVATION: tuple[ObsElement, ...] = (
    ObsElement("hoist_position", "hoist_position", "depth", -1.0, 2.0),
    ObsElement("hoist_speed", "hoist_speed", "full_hook_speed", -2.0, 2.0),
    *(ObsElement(f"fall_tension_{i}", f"fall_tension_{i}", "rated_share", 0.0, 3.0)
      for i in range(4)),
    ObsElement("motor_speed", "motor_speed", "w0", -2.0, 2.0),
    ObsElement("motor_torque", "motor_torque", "torque_limit", -1.5, 1.5),
    ObsElement("offset_x", "offset_x", 0.1, -2.0, 2.0),
    ObsElement("offset_y", "offset_y", 0.1, -2.0, 2.0),
    ObsElement("vel_x", "vel_x", 0.1, -2.0, 2.0),
    ObsElement("vel_y", "vel_y", 0.1, -2.0, 2.0),
    ObsElement("tilt_x", "tilt_x", 0.05, -2.0, 2.0),
    ObsElement("tilt_y", "tilt_y", 0.05, -2.0, 2.0),
    ObsElement("yaw", "yaw", 0.05, -2.0, 2.0),
    ObsElement("tilt_x_rate", "tilt_x_rate", 0.2, -2.0, 2.0),
    ObsElement("tilt_y_rate", "tilt_y_rate", 0.2, -2.0, 2.0),
    ObsElement("yaw_rate", "yaw_rate", 0.2, -2.0, 2.0),
    ObsElement("ship_x", "ship_x", 0.05, -2.0, 2.0, "position"),
    ObsElement("ship_y", "ship_y", 0.05, -2.0, 2.0, "position"),
    ObsElement("ship_vx", "ship_vx", 0.1, -2.0, 2.0, "position"),
    ObsElement("ship_vy", "ship_vy", 0.1, -2.0, 2.0, "position"),
    ObsElement("ship_amp_x", "ship_amp_x", 0.05, 0.0, 2.0, "motion"),
    ObsElement("ship_amp_y", "ship_amp_y", 0.05, 0.0, 2.0, "motion"),
    ObsElement("ship_freq_x", "ship_freq_x", 0.5, 0.0, 2.0, "motion"),
    ObsElement("ship_freq_y", "ship_freq_y", 0.5, 0.0, 2.0, "motion"),
    ObsElement("ship_phase_sin_x", "ship_phase_sin_x", 1.0, -1.0, 1.0, "motion"),
    ObsElement("ship_phase_cos_x", "ship_phase_cos_x", 1.0, -1.0, 1.0, "motion"),
    ObsElement("ship_phase_sin_y", "ship_phase_sin_y", 1.0, -1.0, 1.0, "motion"),
    ObsElement("ship_phase_cos_y", "ship_phase_cos_y", 1.0, -1.0, 1.0, "motion"),
    ObsElement("margin_px", "margin_px", 0.1, -1.0, 2.0),
    ObsElement("margin_mx", "margin_mx", 0.1, -1.0, 2.0),
    ObsElement("margin_py", "margin_py", 0.1, -1.0, 2.0),
    ObsElement("margin_my", "margin_my", 0.1, -1.0, 2.0),
    ObsElement("wall_force_px", "wall_force_px", "wall_force", 0.0, 10.0),
    ObsElement("wall_force_mx", "wall_force_mx", "wall_force", 0.0, 10.0),
    ObsElement("wall_force_py", "wall_force_py", "wall_force", 0.0, 10.0),
    ObsElement("wall_force_my", "wall_force_my", "wall_force", 0.0, 10.0),
    ObsElement("prev_action", "reference", 1.0, -1.0, 1.0),
    ObsElement("time_fraction", "time", "time_limit", 0.0, 1.0),
)
OBS_NAMES = tuple(o.name for o in OBSERVATION)
OBS_DIM = len(OBSERVATION)
OBS_INDEX = {name: i for i, name in enumerate(OBS_NAMES)}
OBS_SOURCE = tuple(M[o.source] for o in OBSERVATION)
OBS_LOW = np.array([o.low for o in OBSERVATION], dtype=np.float32)
OBS_HIGH = np.array([o.high for o in OBSERVATION], dtype=np.float32)

#: ``observe_ship`` values -> the ship groups that are observed ("position": the cell's offset
#: and velocity, as a trolley camera or laser sees them; "motion": amplitude, frequency and
#: phase, as an IMU on the ship with a motion estimator gives them). A group that is not
#: observed reads 0.
OBSERVE_SHIP: dict[str, tuple[str, ...]] = {
    "full": ("position", "motion"), "position": ("position",), "none": ()}


#: the observation under the reflection in the plane ``axis = 0`` of the world (the crane's
#: symmetry, :meth:`crane_env.scenario.Scenario.mirrored`): per axis, the elements whose sign
#: flips and the pairs that swap. A reflection flips the positions and velocities along the
#: axis and the angles about the two other axes (angles are pseudovectors); along x the two
#: ropes (falls 0, 1 and 2, 3) and the walls at +-x swap, along y each rope's two falls and
#: the walls at +-y.
MIRROR_RULES: dict[str, tuple[tuple[str, ...], tuple[tuple[str, str], ...]]] = {
    "x": (("offset_x", "vel_x", "tilt_y", "yaw", "tilt_y_rate", "yaw_rate", "ship_x",
           "ship_vx", "ship_phase_sin_x", "ship_phase_cos_x"),
          (("fall_tension_0", "fall_tension_2"), ("fall_tension_1", "fall_tension_3"),
           ("margin_px", "margin_mx"), ("wall_force_px", "wall_force_mx"))),
    "y": (("offset_y", "vel_y", "tilt_x", "yaw", "tilt_x_rate", "yaw_rate", "ship_y",
           "ship_vy", "ship_phase_sin_y", "ship_phase_cos_y"),
          (("fall_tension_0", "fall_tension_1"), ("fall_tension_2", "fall_tension_3"),
           ("margin_py", "margin_my"), ("wall_force_py", "wall_force_my"))),
}


#: a lift's three mirror images: reflected in x, in y, and in both (a half turn about the
#: vertical)
MIRRORS = ("x", "y", "xy")


def mirror_map(axis: str) -> tuple[np.ndarray, np.ndarray]:
    """``(index, sign)``, each ``(OBS_DIM,)``: element ``j`` of the mirrored observation is
    ``sign[j] * obs[index[j]]`` (:data:`MIRROR_RULES`; ``"xy"``: the two reflections one
    after the other)."""
    if axis not in MIRRORS:
        raise ValueError(f"mirror axis must be one of {', '.join(map(repr, MIRRORS))}, "
                         f"got {axis!r}")
    index, sign = np.arange(OBS_DIM), np.ones(OBS_DIM)
    for a in axis:
        flips, swaps = MIRROR_RULES[a]
        step, flip = np.arange(OBS_DIM), np.ones(OBS_DIM)
        for u, v in swaps:
            step[OBS_INDEX[u]], step[OBS_INDEX[v]] = OBS_INDEX[v], OBS_INDEX[u]
        for name in flips:
            flip[OBS_INDEX[name]] = -1.0
        index, sign = index[step], sign[step] * flip
    return index, sign


def mirror_observations(obs: np.ndarray, axis: str) -> np.ndarray:
    """Observations ``(..., OBS_DIM)`` of the lift mirrored along ``axis`` (``"x"``, ``"y"``
    or ``"xy"``, :data:`MIRRORS`): what the env shows for the mirrored scenario at the same
    moment."""
    obs = np.asarray(obs)
    if obs.shape[-1] != OBS_DIM:
        raise ValueError(f"mirror_observations: observations have {obs.shape[-1]} elements; "
                         f"CraneLift-v1's have {OBS_DIM}")
    index, sign = mirror_map(axis)
    return (obs[..., index] * sign).astype(obs.dtype, copy=False)


def observation_structure() -> dict[str, int | slice]:
    """Name -> index of every observation element, plus slices of the groups of elements
    (``fall_tension``, ``offset``, ``vel``, ``tilt`` (the three angles), ``tilt_rate``,
    ``ship_pos``, ``ship_vel``, ``ship_motion``, ``margin``, ``wall_force``)."""
    out: dict[str, int | slice] = dict(OBS_INDEX)
    groups = {"fall_tension": ("fall_tension_0", "fall_tension_3"),
              "offset": ("offset_x", "offset_y"), "vel": ("vel_x", "vel_y"),
              "tilt": ("tilt_x", "yaw"), "tilt_rate": ("tilt_x_rate", "yaw_rate"),
              "ship_pos": ("ship_x", "ship_y"), "ship_vel": ("ship_vx", "ship_vy"),
              "ship_motion": ("ship_amp_x", "ship_phase_cos_y"),
              "margin": ("margin_px", "margin_my"), "wall_force": ("wall_force_px",
                                                                   "wall_force_my")}
    for g, (a, b) in groups.items():
        out[g] = slice(OBS_INDEX[a], OBS_INDEX[b] + 1)
    return out


def obs_divisors(div: Mapping[str, float]) -> np.ndarray:
    """The divisor of every observation element (float64 ``(OBS_DIM,)``) from the named values
    of :func:`divisor_values`."""
    return np.array([div[o.divisor] if isinstance(o.divisor, str) else float(o.divisor)
                     for o in OBSERVATION])


def obs_mask(observe_ship: str) -> np.ndarray:
    """1.0 for every observed element, 0.0 for the ship groups ``observe_ship`` hides."""
    if observe_ship not in OBSERVE_SHIP:
        raise ValueError(f"observe_ship must be one of {', '.join(map(repr, OBSERVE_SHIP))}, "
                         f"got {observe_ship!r}")
    seen = OBSERVE_SHIP[observe_ship]
    return np.array([0.0 if (o.ship and o.ship not in seen) else 1.0 for o in OBSERVATION])


class ObservationSpec:
    """The observation of one environment instance: element indices and the divisors of its
    parameter set. A policy uses it to read physical features from observations
    (:meth:`features`) without hand-numbered offsets or paper constants."""

    def __init__(self, divisors: np.ndarray, mask: np.ndarray):
        self.divisors = np.asarray(divisors, dtype=np.float64).copy()
        self.mask = np.asarray(mask, dtype=np.float64).copy()
        self.structure = observation_structure()
        self.names = OBS_NAMES

    def physical(self, obs: np.ndarray, name: str) -> np.ndarray:
        """Observation element(s) ``name`` (an element or group of :func:`observation_structure`)
        of a batch ``obs (n, OBS_DIM)`` in physical units (clipped values stay clipped)."""
        idx = self.structure[name]
        return np.asarray(obs, dtype=np.float64)[:, idx] * self.divisors[idx]

    def features(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """The features of the handcrafted profiles: ``t`` (s), ``h`` (m of hook travel),
        ``margin`` (m, 4 walls), ``ship_v`` (m/s, X and Y; 0 when not observed),
        ``load_fraction`` (sum of the fall tensions / the rated weight), ``full_hook_speed``
        (m/s, a scalar)."""
        return {"t": self.physical(obs, "time_fraction"),
                "h": self.physical(obs, "hoist_position"),
                "margin": self.physical(obs, "margin"),
                "ship_v": self.physical(obs, "ship_vel"),
                "load_fraction": self.physical(obs, "fall_tension").sum(axis=1)
                / (4.0 * self.divisors[OBS_INDEX["fall_tension_0"]]),
                "full_hook_speed": float(self.divisors[OBS_INDEX["hoist_speed"]])}


# ---------------------------------------------------------------- reward
PRESETS = ("friction", "smooth")
REWARD: tuple[RewardTerm, ...] = (
    RewardTerm("friction", "kJ", "energy dissipated by wall friction during the step "
               "(energy ledger)", -1.0, {"friction": 1.0, "smooth": 0.0}),
    RewardTerm("contact", "kJ", "energy dissipated in the wall contacts during the step "
               "(energy ledger)", -1.0, {"friction": 1.0, "smooth": 0.0}),
    RewardTerm("energy", "MJ", "positive part of the motor's shaft work during the step",
               -1.0, {"friction": 0.0, "smooth": 0.0}),
    RewardTerm("progress", "m", "height gained by the container's centre of mass in the hold "
               "frame during the step", 1.0, {"friction": 1.0, "smooth": 1.0}),
    RewardTerm("time", "s", "the control period (simulated seconds)", -1.0,
               {"friction": 0.2, "smooth": 0.2}),
    RewardTerm("peak_power", "100 kW", "rise of the episode's peak motor shaft power "
               "(every RK4 step) during the step; sums to the episode's peak",
               -1.0, {"friction": 0.0, "smooth": 1.0}),
    RewardTerm("tension", "-", "rise of the episode's peak dynamic rope-tension factor "
               "(max(0, tension_factor)) during the step; sums to the episode's peak",
               -1.0, {"friction": 0.0, "smooth": 5.0}),
    RewardTerm("acceleration", "m/s^2", "rise of the episode's peak |vertical acceleration| "
               "(every RK4 step) during the step; sums to the episode's peak",
               -1.0, {"friction": 0.0, "smooth": 1.0}),
    RewardTerm("exit_sway", "m/s", "lateral speed at the rim exit (exit_sway_speed), once",
               -1.0, {"friction": 0.0, "smooth": 10.0}),
    RewardTerm("success", "-", "1 on the step that ends in success", 1.0,
               {"friction": 10.0, "smooth": 10.0}),
    RewardTerm("failure", "-", "1 on the step that ends in failure", -1.0,
               {"friction": 10.0, "smooth": 10.0}),
)
REWARD_TERMS = tuple(t.name for t in REWARD)
R = {name: i for i, name in enumerate(REWARD_TERMS)}
N_TERMS = len(REWARD)
#: the terms that make up a preset's cost (``ep_cost``): its weighted costs without the
#: task-completion terms (progress, success, failure)
COST_TERMS: dict[str, tuple[str, ...]] = {
    "friction": ("friction", "contact"),
    "smooth": ("peak_power", "tension", "acceleration", "exit_sway"),
}


def reward_weights(preset: str = "friction",
                   overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """The weights of ``preset`` with ``overrides`` (term -> weight) applied."""
    if preset not in PRESETS:
        raise ValueError(f"reward_preset must be one of {', '.join(map(repr, PRESETS))}, got "
                         f"{preset!r}")
    w = {t.name: float(t.weights[preset]) for t in REWARD}
    for k, v in (overrides or {}).items():
        if k not in w:
            raise ValueError(f"unknown reward term {k!r}; terms: {', '.join(REWARD_TERMS)}")
        if isinstance(v, bool) or not (isinstance(v, (int, float, np.floating, np.integer))
                                       and math.isfinite(float(v))):
            raise ValueError(f"reward weight {k!r} must be a finite number, got {v!r}")
        w[k] = float(v)
    return w


def reward_kwargs(preset: str, weights_json: str | None = None) -> dict[str, Any]:
    """The env keywords of a command line's ``--preset`` and ``--weights``: the reward preset
    and, when given, the reward-weight overrides as JSON (``'{"progress": 2.0}'``), checked
    against the preset (:func:`reward_weights`); ValueError naming what is wrong."""
    import json

    kw: dict[str, Any] = {"reward_preset": preset}
    if weights_json is None:
        return kw
    try:
        w = json.loads(weights_json)
    except json.JSONDecodeError as e:
        raise ValueError(f"not JSON ({e}): {weights_json!r}") from None
    if not isinstance(w, dict):
        raise ValueError(f"not a JSON object of reward terms: {weights_json!r}")
    reward_weights(preset, w)
    kw["reward_weights"] = {k: float(v) for k, v in w.items()}
    return kw


# ---------------------------------------------------------------- episode metrics
#: running episode figures (info ``ep_<name>``; at the episode's end, its metrics)
EPISODE: tuple[Measurement, ...] = (
    Measurement("fc_energy", "J", "wall friction + wall contact energy since the reset"),
    Measurement("friction_energy", "J", "wall friction energy since the reset"),
    Measurement("contact_energy", "J", "wall contact energy since the reset"),
    Measurement("motor_energy", "J", "motor shaft work since the reset"),
    Measurement("peak_motor_power", "W", "largest motor shaft power (every RK4 step)"),
    Measurement("peak_tension_factor", "-", "largest dynamic rope-tension factor, >= 0"),
    Measurement("peak_acc_z", "m/s^2", "largest |vertical acceleration| (every RK4 step)"),
    Measurement("exit_sway_speed", "m/s", "lateral speed at the rim exit (0 before it)"),
    Measurement("lift_time", "s", "time of success (0 before it)"),
    Measurement("cost", "-", "the preset's cost: the weighted sum of its COST_TERMS so far"),
)
EPISODE_NAMES = tuple(f"ep_{m.name}" for m in EPISODE)
EP = {m.name: i for i, m in enumerate(EPISODE)}
N_EP = len(EPISODE)

#: ``info["failure"]`` integer codes -> names (0: none)
FAILURES = ("", "numerical", "rope_overload", "contact_force", "energy_ledger",
            "cardan_singularity")

#: every info key, in order: reward terms, measurements, episode figures, then the flags and
#: counters (``is_success`` bool; ``failure``, ``action_clipped``, ``obs_clipped`` int)
INFO_KEYS = (tuple(f"reward_{k}" for k in REWARD_TERMS) + MEASUREMENT_NAMES + EPISODE_NAMES
             + ("is_success", "failure", "action_clipped", "obs_clipped"))


# ---------------------------------------------------------------- docs tables
def _rst(rows: list[tuple[str, ...]], head: tuple[str, ...]) -> str:
    cols = list(zip(head, *rows, strict=True))
    widths = [max(len(str(c)) for c in col) for col in cols]
    rule = "  ".join("=" * w for w in widths)
    fmt = "  ".join("{:<" + str(w) + "}" for w in widths)
    lines = [rule, fmt.format(*head), rule]
    lines += [fmt.format(*r) for r in rows]
    lines.append(rule)
    return "\n".join(lines)


def _div_text(d: str | float) -> str:
    return d if isinstance(d, str) else f"{d:g}"


def observation_table() -> str:
    """The observation as a reST table (index, name, unit, divisor, low, high, meaning)."""
    units = {m.name: (m.unit, m.meaning) for m in MEASUREMENTS}
    rows = [(str(i), o.name, units[o.source][0], _div_text(o.divisor), f"{o.low:g}",
             f"{o.high:g}", units[o.source][1]) for i, o in enumerate(OBSERVATION)]
    return _rst(rows, ("idx", "name", "unit", "divisor", "low", "high", "meaning"))


def reward_table() -> str:
    """The reward terms as a reST table (term, unit, sign, preset weights, definition)."""
    rows = [(t.name, t.unit, "+" if t.sign > 0 else "-",
             *(f"{t.weights[p]:g}" for p in PRESETS), t.definition) for t in REWARD]
    return _rst(rows, ("term", "unit", "sign", *PRESETS, "definition"))


def info_table() -> str:
    """The measurements and episode figures (info columns) as a reST table."""
    rows = [(m.name, m.unit, m.meaning) for m in MEASUREMENTS]
    rows += [(f"ep_{m.name}", m.unit, m.meaning) for m in EPISODE]
    return _rst(rows, ("key", "unit", "meaning"))


def _md(rows: list[tuple[str, ...]], head: tuple[str, ...]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def markdown_tables() -> str:
    """The observation, reward and info tables in Markdown (docs/cranelift_v1.md holds this
    text between its ``<!-- spec -->`` markers; a test keeps the two equal)."""
    units = {m.name: (m.unit, m.meaning) for m in MEASUREMENTS}
    obs = [(str(i), f"`{o.name}`", units[o.source][0], _div_text(o.divisor), f"{o.low:g}",
            f"{o.high:g}", o.ship or "", units[o.source][1]) for i, o in enumerate(OBSERVATION)]
    rew = [(f"`{t.name}`", t.unit, "+" if t.sign > 0 else "-",
            *(f"{t.weights[p]:g}" for p in PRESETS), t.definition) for t in REWARD]
    info = [(f"`{m.name}`", m.unit, m.meaning) for m in MEASUREMENTS]
    info += [(f"`ep_{m.name}`", m.unit, m.meaning) for m in EPISODE]
    div = [(f"`{k}`", v) for k, v in DIVISORS.items()]
    cost = [(p, ", ".join(f"`{t}`" for t in COST_TERMS[p])) for p in PRESETS]
    return "\n\n".join([
        "### Observation\n\n" + _md(obs, ("idx", "name", "unit", "divisor", "low", "high",
                                            "ship group", "meaning")),
        "Named divisors:\n\n" + _md(div, ("divisor", "value")),
        "### Reward terms and presets\n\n" + _md(rew, ("term", "unit", "sign", *PRESETS,
                                                       "definition")),
        "Cost of each preset (`ep_cost`, the paired comparisons' `cost`):\n\n"
        + _md(cost, ("preset", "terms")),
        "### Info columns\n\n" + _md(info, ("key", "unit", "meaning")),
        "Failure codes (`info[\"failure\"]`): " + ", ".join(
            f"{i} `{n or 'none'}`" for i, n in enumerate(FAILURES)) + "."])


if __name__ == "__main__":
    print(markdown_tables())


__all__ = ["COST_TERMS", "DIVISORS", "EP", "EPISODE", "EPISODE_NAMES", "FAILURES", "INFO_KEYS",
           "M", "MEASUREMENTS", "MEASUREMENT_NAMES", "MIRRORS", "MIRROR_RULES", "N_EP", "N_MEAS",
           "N_TERMS",
           "OBSERVATION", "OBSERVE_SHIP", "OBS_DIM", "OBS_HIGH", "OBS_INDEX", "OBS_LOW",
           "OBS_NAMES", "OBS_SOURCE", "PRESETS", "R", "REWARD", "REWARD_TERMS", "ObsElement",
           "ObservationSpec", "RewardTerm", "divisor_values", "info_table", "markdown_tables",
           "mirror_map", "mirror_observations", "obs_divisors", "obs_mask",
           "observation_structure", "observation_table", "reward_table", "reward_weights"]
