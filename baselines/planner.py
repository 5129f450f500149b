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

``oracle=True`` (the default) is the **oracle** planner: its rollouts start from the lift's
exact state with the true scenario (mass, centre-of-mass offset, gaps, ship motion), so it
bounds what a policy with full knowledge could save. ``oracle=False`` is the **observing**
planner, which sees only what the observation gives it (:class:`ScenarioEstimator`):

* the scenario is estimated: the gaps and the initial offset from the first observation's
  wall margins and offset; the ship's X and Y motion from its observed amplitude, frequency and
  phase (none when the env does not show them, ``observe_ship`` other than ``"full"``); the
  mass and the centre-of-mass offset in X and Y from the fall tensions (force and moment
  balance) once the load hangs in the ropes, the distribution's mean mass and no offset
  before; what no observation shows (the offset's Z, the ship's Z motion) from the
  distribution's defaults;
* the load is **matched to the model**: those balances are biased (the Y offset's reading
  neglects the falls' inclination and reads 0.6-0.95 of it), so at each plan the nominal model
  is read the same way and its mass and offset are moved by the difference between the lift's
  reading and the model's reading of itself (a fixed-point iteration, one step per plan: the
  offset's Y component comes out within 1.1 % on five of the first eight held-out lifts,
  4.7-10.1 % off on the other three);
* its model's state at each plan is the nominal model's (the estimated scenario, run from
  the reset through the actions applied so far) with the container's observed lateral state
  put in: X, Y position and velocity relative to the cell, the three angles and their rates.

``Planner(load_estimator="default")`` replaces the observing planner's load reading by the
lift-off load estimator of :mod:`baselines.load_estimator` (a fitted map from the first
0.3-1.5 s of observations to the mass and the centre-of-mass offset) whenever it has one, and
``fine_replan`` re-plans more often during the lift-off (until ``fine_until`` s), when that
reading is new; ``load_symmetric=True`` reads it as the mean over the lift's mirror images
(``LiftoffLoadEstimator.estimate_batch(..., symmetric=True)``, closer to the true centre of
mass).

``memoryless=True`` starts each plan from no correction with the same random draws instead of
from the rest of the last plan, so that the planner's action depends on the state it plans
from alone (a teacher whose labels a policy of the observation can fit).

``continue_with`` (a saved student's directory, :class:`agents.distill.DistilledPolicy`) makes
it a **policy-improvement** teacher for that student: every rollout is flown by the student
(its corrections on the rollout's own observations, with its load reading of the real lift so
far as a fixed input: exact once the lift-off estimate is final, at 1.5 s), and the
candidates add their change to the student's correction over the first ``window`` s only.
The zero change is the student itself; the teacher's action is the best first move given
that the student takes over after it, a label the student can follow.

For studies of what the observing planner lacks: ``given`` hands it named fields of the true
scenario (from ``given_from`` s on), ``plan_lift(told=...)`` hands them from a slightly wrong
one instead, and ``ensemble`` makes it score each candidate over several nearby loads
(``scripts/planner_ablation.py``).

    from baselines.planner import Planner, evaluate_planner
    rows = evaluate_planner(get_scenario_set("heldout", 8), Planner())
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_env.envs import spec as S
from crane_env.envs.distribution import DEFAULT_DISTRIBUTION, ScenarioDistribution
from crane_env.envs.lift_v1 import CraneLiftV1Env, LiftTaskV1
from crane_env.kernel import layout as L
from crane_env.kernel.geometry import rot_matrix
from crane_env.scenario import Scenario, shift_load

#: which plan a planner applies: the best sequence its rollouts found ("best"), or the mean
#: of the last iteration's elite ("elite", the cross-entropy method's estimate of the optimum:
#: a smoother function of the state than the argmax over a fixed set of draws)
FOLLOW = ("best", "elite")


@dataclass
class Planner:
    """Cross-entropy MPC over speed-level sequences (see the module docstring).

    Attributes: ``horizon`` and ``replan`` in s (multiples of the control period),
    ``knots`` (speed levels per horizon), ``candidates`` (rollouts per iteration),
    ``elite``, ``iterations``, ``sigma`` (initial spread of the levels), ``v_min`` / ``v_max``
    (range of the levels, fractions of full speed), ``seed``, ``base`` and ``delta_max`` (the
    profile corrected and the corrections' range), ``oracle`` (the true state and scenario, or
    only the observation), ``given`` (for ablations of the observing planner: the
    :class:`~crane_env.scenario.Scenario` fields it takes from the true scenario instead of
    estimating them) and ``given_from`` (the lift time in s from which it has them; its
    estimate before). ``memoryless=True`` starts every plan afresh, from no correction (or
    full speed) with the same random draws, instead of from the rest of the last plan: the
    planner's action is then a function of the state it plans from alone (its model's state
    and load reading), what a policy of the observation can learn. ``follow`` (:data:`FOLLOW`)
    picks the plan applied: the best rollout's or the last elite's mean.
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
    oracle: bool = True
    given: tuple[str, ...] = ()
    given_from: float = 0.0
    ensemble: int = 1
    ensemble_com: float = 0.002
    load_window: int = 20
    load_estimator: str | None = None
    load_symmetric: bool = False
    fine_replan: float = 0.0
    fine_until: float = 1.5
    memoryless: bool = False
    continue_with: str | None = None
    window: float = 1.0
    follow: str = "best"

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
        if not isinstance(self.oracle, bool):
            raise ValueError(f"Planner.oracle must be True or False, got {self.oracle!r}")
        if self.follow not in FOLLOW:
            raise ValueError(f"Planner.follow must be one of {', '.join(FOLLOW)}, got "
                             f"{self.follow!r}")
        if not isinstance(self.memoryless, bool):
            raise ValueError(f"Planner.memoryless must be True or False, got "
                             f"{self.memoryless!r}")
        names = [f.name for f in dataclasses.fields(Scenario)]
        self.given = tuple(self.given)
        bad = [g for g in self.given if g not in names]
        if bad:
            raise ValueError(f"Planner.given: {', '.join(map(repr, bad))} not a Scenario field; "
                             f"fields: {', '.join(names)}")
        if not (isinstance(self.given_from, (int, float)) and self.given_from >= 0.0):
            raise ValueError(f"Planner.given_from must be a time >= 0 (s), got "
                             f"{self.given_from!r}")
        if self.given and self.oracle:
            raise ValueError("Planner.given is for the observing planner (oracle=False); the "
                             "oracle is given the whole scenario")
        if not (isinstance(self.load_window, int) and self.load_window >= 1):
            raise ValueError(f"Planner.load_window must be a positive integer (load samples), "
                             f"got {self.load_window!r}")
        if self.load_estimator is not None:
            if self.oracle:
                raise ValueError("Planner.load_estimator is for the observing planner "
                                 "(oracle=False); the oracle knows the load")
            if not isinstance(self.load_estimator, str) or not self.load_estimator:
                raise ValueError(f"Planner.load_estimator must be 'default' or the path of a "
                                 f"fitted estimator (.npz), got {self.load_estimator!r}")
        if not isinstance(self.load_symmetric, bool):
            raise ValueError(f"Planner.load_symmetric must be True or False, got "
                             f"{self.load_symmetric!r}")
        if self.load_symmetric and self.load_estimator is None:
            raise ValueError("Planner.load_symmetric is a way of reading the lift-off load "
                             "estimator; it needs load_estimator")
        for name in ("fine_replan", "fine_until"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"Planner.{name} must be a time >= 0 (s), got {v!r}")
        if self.fine_replan > self.replan:
            raise ValueError(f"Planner.fine_replan ({self.fine_replan}) must not exceed "
                             f"replan ({self.replan})")
        if self.continue_with is not None:
            if self.base is None:
                raise ValueError("Planner.continue_with needs a base profile (the student's "
                                 "corrections are to it)")
            if not (isinstance(self.window, (int, float)) and math.isfinite(self.window)
                    and self.replan <= self.window < self.horizon):
                raise ValueError(f"Planner.window must lie in [replan, horizon) = "
                                 f"[{self.replan}, {self.horizon}) s, got {self.window!r}")
        if not (isinstance(self.ensemble, int) and self.ensemble >= 1):
            raise ValueError(f"Planner.ensemble must be a positive integer, got "
                             f"{self.ensemble!r}")
        if self.ensemble > 1 and self.oracle:
            raise ValueError("Planner.ensemble is for the observing planner (oracle=False); "
                             "the oracle knows the load")
        if not (isinstance(self.ensemble_com, (int, float)) and math.isfinite(self.ensemble_com)
                and self.ensemble_com > 0):
            raise ValueError(f"Planner.ensemble_com must be a distance > 0 (m), got "
                             f"{self.ensemble_com!r}")


class ScenarioEstimator:
    """The scenario as the observation of one ``CraneLift-v1`` lift shows it (for the
    observing planner; see the module docstring for what comes from where).

    ``spec`` is the env's :class:`~crane_env.envs.spec.ObservationSpec`; ``params`` a packed
    parameter vector of the env's config (its fall geometry and spreader mass are read; they do
    not depend on the scenario); ``distribution`` gives the prior mean mass and the unobserved
    components. Call :meth:`start` with the reset's observation, :meth:`update` with every
    later one, and read :meth:`scenario`.
    """

    #: the load hangs in the ropes once the tensions' sum changed by less than this fraction
    #: over one control step (a lift-off or a snatch changes it faster)
    STEADY = 0.05

    def __init__(self, spec: S.ObservationSpec, params: np.ndarray, spreader_mass: float,
                 distribution: ScenarioDistribution = DEFAULT_DISTRIBUTION,
                 given: Mapping[str, Any] | None = None, given_from: float = 0.0,
                 window: int = 20):
        self.spec = spec
        self.window = int(window)  # load samples averaged by load()
        self.given = dict(given or {})  # Scenario fields known, not estimated (ablations)
        self.given_from = float(given_from)  # ... from this lift time on (s)
        d = distribution
        medium = 1.0 - d.heavy_fraction - d.light_fraction
        self.prior_mass = (d.heavy_fraction * np.mean(d.heavy_mass)
                           + d.light_fraction * np.mean(d.light_mass)
                           + medium * np.mean(d.medium_mass))
        self.spreader_mass = float(spreader_mass)
        p = params
        self._x = (p[L.P_AX_L] + p[L.P_FALL_DX], p[L.P_AX_R] + p[L.P_FALL_DX])
        self._y = (-p[L.P_AY] + p[L.P_FALL_DY], p[L.P_AY] + p[L.P_FALL_DY])
        self._g = p[L.P_G]
        self._h = p[L.P_AZ]  # height of the fall attachments above the centre of mass (m)
        self._half = np.array([p[L.P_LX], p[L.P_LY], p[L.P_LZ]])  # container half-sizes (m)
        self._fixed: dict[str, Any] = {}
        self._samples: list[tuple[float, float, float]] = []  # (mass, com x, com y)
        self._last: tuple[float, float, float] | None = None  # (t, hook speed, tension sum)

    def _get(self, obs: np.ndarray, name: str) -> np.ndarray:
        return self.spec.physical(np.asarray(obs)[None], name)[0]

    def start(self, obs: np.ndarray) -> None:
        """Read the gaps, the initial offset and the ship's motion from the reset's
        observation (time 0)."""
        margin = self._get(obs, "margin")  # +X, -X, +Y, -Y walls
        off = self._get(obs, "offset")
        e = {n: float(self._get(obs, n)) for n in (
            "ship_amp_x", "ship_amp_y", "ship_freq_x", "ship_freq_y", "ship_phase_sin_x",
            "ship_phase_cos_x", "ship_phase_sin_y", "ship_phase_cos_y")}
        if self.spec.mask[self.spec.names.index("ship_amp_x")] > 0:
            amp = (e["ship_amp_x"], e["ship_amp_y"])
            freq = (e["ship_freq_x"], e["ship_freq_y"])
            phase = (math.atan2(e["ship_phase_sin_x"], e["ship_phase_cos_x"]),
                     math.atan2(e["ship_phase_sin_y"], e["ship_phase_cos_y"]))
        else:  # the env does not show the ship's motion: the model's hold stands still
            amp, freq, phase = (0.0, 0.0), (0.3, 0.3), (0.0, 0.0)
        # the margins are the walls' distances from the outermost corners: the box's observed
        # rest tilt widens its footprint from (lx, ly) to the corners' extent (ex, ey)
        a = np.abs(np.array(rot_matrix(*self._get(obs, "tilt"))).reshape(3, 3))
        ex, ey = a[:2] @ self._half
        self._fixed = {
            "gap_x": float(max(1e-3, 0.5 * (margin[0] + margin[1]) + ex - self._half[0])),
            "gap_y": float(max(1e-3, 0.5 * (margin[2] + margin[3]) + ey - self._half[1])),
            "initial_offset": (float(off[0]), float(off[1])),
            "ship_amplitude": (max(amp[0], 0.0), max(amp[1], 0.0), 0.0),
            "ship_frequency": (max(freq[0], 1e-3), max(freq[1], 1e-3), 0.3),
            "ship_phase": (phase[0], phase[1], 0.0),
        }
        self._samples.clear()
        self._last = None
        self.update(obs)

    def update(self, obs: np.ndarray) -> None:
        """Add a load sample if the tensions are steady (mass from the force balance with the
        hook's acceleration, centre-of-mass offset from the moment balance of the falls)."""
        t = float(self._get(obs, "time_fraction"))
        v = float(self._get(obs, "hoist_speed"))
        ten = self._get(obs, "fall_tension")  # falls 0, 1 (rope 0), 2, 3 (rope 1)
        total = float(ten.sum())
        last, self._last = self._last, (t, v, total)
        if last is None or t <= last[0] or total <= 0.0:
            return
        if abs(total - last[2]) > self.STEADY * total:
            return
        acc = (v - last[1]) / (t - last[0])
        mass = total / (self._g + acc) - self.spreader_mass
        r0, r1 = ten[0] + ten[1], ten[2] + ten[3]
        # moment balance about the centre of mass in the world frame, with the box pitched by
        # th2: sum R_i ((X_i - cx) cos th2 + h sin th2) = 0
        cx = ((r0 * self._x[0] + r1 * self._x[1]) / total
              + self._h * math.tan(float(self._get(obs, "tilt_y"))))
        # the two falls of a rope share its tension (massless sheaves), so the Y offset shows
        # as the roll that brings the centre of mass under the falls: th1 = -atan(cy / h)
        # (the falls' inclination, neglected here, resists the roll: this reads 0.3-1.2 of
        # the offset on the first 8 held-out lifts)
        cy = -self._h * math.tan(float(self._get(obs, "tilt_x")))
        self._samples.append((mass, cx, cy))

    def load(self) -> np.ndarray | None:
        """The load reading ``(mass (kg), com x (m), com y (m))``: the means of the last
        ``window`` load samples (20 by default, about 2 s: the pitch and roll swing, 0.7 s
        period at 28 t, about their static values, and the tensions with them); None before
        any sample."""
        if not self._samples:
            return None
        return np.mean(self._samples[-self.window:], axis=0)

    def scenario(self, load: Sequence[float] | None = None) -> Scenario:
        """The estimate: the reading of :meth:`load` (the prior before any sample), or
        ``load`` when given (a model-matched one, see :func:`plan_lift`)."""
        if load is None:
            load = self.load()
        m, cx, cy = (self.prior_mass, 0.0, 0.0) if load is None else load
        est = {"cargo_mass": float(np.clip(m, 500.0, 60000.0)),
               "com_offset": (float(np.clip(cx, -0.8, 0.8)), float(np.clip(cy, -0.8, 0.8)), 0.0),
               "initial_slack": 0.0, **self._fixed}
        now = 0.0 if self._last is None else self._last[0]  # the last observation's time (s)
        return Scenario(**{**est, **(self.given if now >= self.given_from - 1e-9 else {})})


def inject_observed_state(task: LiftTaskV1, row: int, obs: np.ndarray,
                          spec: S.ObservationSpec) -> None:
    """Put the container's observed lateral state (X, Y position and velocity relative to the
    cell, the Cardan angles and their rates) into row ``row`` of ``task``'s state; the ship's
    observed position and velocity place it in the world (the model's own when not shown)."""
    o = np.asarray(obs)[None]
    y = task.ys[row]
    ang = spec.physical(o, "tilt")[0]
    y[L.S_ANG:L.S_ANG + 3] = ang
    y[L.S_ANGD:L.S_ANGD + 3] = spec.physical(o, "tilt_rate")[0]
    a = np.array(rot_matrix(*ang)).reshape(3, 3)
    com = task.ps[row, L.P_COM:L.P_COM + 3]
    if spec.mask[spec.names.index("ship_x")] > 0:
        ship = spec.physical(o, "ship_pos")[0]
        ship_v = spec.physical(o, "ship_vel")[0]
    else:
        ship = task.aux[row, L.A_SHIP_POS:L.A_SHIP_POS + 2]
        ship_v = task.aux[row, L.A_SHIP_VEL:L.A_SHIP_VEL + 2]
    off = spec.physical(o, "offset")[0]
    y[L.S_POS:L.S_POS + 2] = off + (a @ com)[:2] + ship
    y[L.S_VEL:L.S_VEL + 2] = spec.physical(o, "vel")[0] + ship_v


def _sequences(levels: np.ndarray, steps: int) -> np.ndarray:
    """Per-step actions ``(k, steps)`` linear between the knot levels ``(k, knots)``."""
    knots = levels.shape[1]
    x = np.linspace(0.0, knots - 1, steps)
    i = np.minimum(np.floor(x).astype(int), knots - 2) if knots > 1 else np.zeros(steps, int)
    if knots == 1:
        return np.repeat(levels, steps, axis=1)
    frac = x - i
    return levels[:, i] * (1.0 - frac) + levels[:, i + 1] * frac


def _window_sequences(levels: np.ndarray, w_steps: int, h_steps: int) -> np.ndarray:
    """:func:`_sequences` over the first ``w_steps`` and no change over the rest of the
    ``h_steps`` horizon (where a continuing student's corrections alone act)."""
    seqs = _sequences(levels, w_steps)
    if w_steps < h_steps:
        seqs = np.concatenate([seqs, np.zeros((len(seqs), h_steps - w_steps))], axis=1)
    return seqs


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
              max_steps: int = 400, told: Scenario | None = None,
              act_with: Any = None, beta: float = 0.0, mix_seed: int = 0) -> dict[str, Any]:
    """Lift ``scenario`` under the planner in a :class:`CraneLiftV1Env`; returns the final
    ``info``, the applied actions with the observations they were taken on (and, with a base,
    the base profile's actions), and the cost figures (wall time, rollout steps, plans).

    ``act_with`` (a hoist policy, for DAgger): the lift is flown by this policy instead, except
    in the replanning periods that the planner flies itself, each with probability ``beta``
    (drawn from ``mix_seed``); the planner plans every period from the state the lift is in,
    and ``teacher_actions`` are its actions on every observation (``actions``: those applied).
    ``best_actions`` and ``elite_actions`` are the actions of either plan (:data:`FOLLOW`) on
    every observation, whichever the planner follows (``teacher_actions`` is one of them).
    ``stakes``: on every observation, how much its plan's best return (over the horizon, in
    the model) exceeds that of the plan it started from (for a memoryless planner no change:
    the base, or the student it continues), i.e. what following the teacher there is worth;
    NaN in the periods the model's lift had ended and the plan was kept. ``plan_at``,
    ``plan_levels`` and ``plan_returns``: for every plan, the index of the observation it was
    made on, and every candidate it scored (``iterations x candidates``, in the order drawn;
    the first is the plan it started from) with its return over the horizon in the model
    (NaN where no plan was made): what :mod:`agents.advantage` fits.

    ``told``: the scenario the observing planner's ``given`` fields are read from (default
    ``scenario``, the truth); a slightly wrong one (say, the centre of mass 2 mm off) measures
    how exactly the planner must know them. The lift itself always runs ``scenario``."""
    planner = planner or Planner()
    if told is not None and not planner.given:
        raise ValueError("plan_lift(told=...) needs a planner with `given` fields (the "
                         "observing planner's ablations); the oracle uses the true scenario")
    told = scenario if told is None else told
    kw = dict(env_kwargs or {})
    env = CraneLiftV1Env(**kw)
    obs, info = env.reset(seed=0, options={"scenario": scenario})
    period = env.task.control_period
    h_steps = max(1, round(planner.horizon / period))
    r_steps = max(1, round(planner.replan / period))
    spec = env.observation_spec()
    estimator = twin = None
    if planner.oracle:
        model_scenario = scenario
    else:  # the observing planner never reads `scenario` (but its `given` fields) or the
        # env's state
        estimator = ScenarioEstimator(spec, env.task.ps[0],
                                      env.task.config.container.spreader_mass,
                                      env.task.distribution,
                                      given={g: getattr(told, g) for g in planner.given},
                                      given_from=planner.given_from,
                                      window=planner.load_window)
        estimator.start(obs)
        model_scenario = estimator.scenario()
        twin = LiftTaskV1(1, parallel=False, **kw)
        probe = ScenarioEstimator(spec, env.task.ps[0], estimator.spreader_mass,
                                  env.task.distribution, window=planner.load_window)
        # (the probe reads the model as the lift is read)
        model_load = None  # the model's (mass, com x, com y), matched to the readings
        # the ensemble's other models: the estimate with its centre of mass moved
        others = [LiftTaskV1(1, parallel=False, **kw) for _ in range(planner.ensemble - 1)]
    learned = None  # the lift-off load estimator and the observations it reads
    if planner.load_estimator is not None:
        from baselines.load_estimator import load

        learned = load(planner.load_estimator)
        learned.check(env.task)
    history = [obs.copy()]
    learned_load = None
    f_steps = max(1, round(planner.fine_replan / period)) if planner.fine_replan else r_steps
    c = planner.candidates
    sim = LiftTaskV1(c * planner.ensemble, parallel=False, **kw)
    sim.reset(range(c * planner.ensemble), [model_scenario] * (c * planner.ensemble))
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
    first_mean = mean.copy()
    cont = cont_mem = cont_x = None
    w_steps = h_steps
    if planner.continue_with is not None:
        from baselines.base import as_policy

        # (a saved student, read by the loader its package registers; baselines know only
        # its interface: correction(x) on the observation and its memory's features)
        cont = as_policy(str(planner.continue_with))
        if not hasattr(cont, "correction"):
            raise ValueError(f"Planner.continue_with: {planner.continue_with} is not a saved "
                             f"student (agents.distill.DistilledPolicy) whose corrections "
                             f"can fly the rollouts")
        cont_mem = getattr(cont, "memory", None)
        if hasattr(cont_mem, "record"):
            raise ValueError("Planner.continue_with: a student with a model forecast "
                             "(ForecastMemory) cannot fly the planner's rollouts")
        if cont_mem is not None:
            cont_mem.set_observation_spec(spec)
            cont_mem.reset(1)
            cont_x = cont_mem.features(obs[None])
        w_steps = max(1, round(planner.window / period))
    student = None
    if act_with is not None:
        from baselines.base import as_policy

        if not 0.0 <= beta <= 1.0:
            raise ValueError(f"plan_lift: beta must lie in [0, 1], got {beta}")
        student = as_policy(act_with)
        student.reset(1)
        if hasattr(student, "set_observation_spec"):
            student.set_observation_spec(env.observation_spec())
        mix = np.random.default_rng(mix_seed)  # (apart from the planner's own stream)
    actions: list[float] = []
    teacher: list[float] = []  # the planner's action on each observation
    labels: dict[str, list[float]] = {f: [] for f in FOLLOW}  # (each plan's, followed or not)
    stakes: list[float] = []  # on each observation: its plan's best return less its start's
    # every plan's candidates (levels and model returns over the horizon) and the index of
    # the observation it was made on: the data of an advantage fit (agents.advantage)
    n_cand = planner.iterations * planner.candidates
    plan_at: list[int] = []
    plan_levels: list[np.ndarray] = []
    plan_returns: list[np.ndarray] = []
    observations: list[np.ndarray] = []  # the observation each action was taken on
    base_actions: list[float] = []  # the base profile's action there (with a base)
    rollout_steps = 0
    t0 = time.perf_counter()
    done = False
    twin_stopped = 0  # plans whose nominal model had ended before the lift (base kept)
    plans = 0
    while not done and len(actions) < max_steps:
        if twin is None:
            state = env.get_state()
        else:
            # the readings' bias (e.g. the roll's, with the falls' inclination neglected) is
            # taken out by reading the nominal model the same way: its load is moved by the
            # difference between the lift's reading and the model's reading of itself
            if learned is not None:
                learned_load = learned.estimate(history, planner.load_symmetric)
            est = estimator.scenario(model_load if learned_load is None else learned_load)
            state = _observed_state(twin, est, actions, obs, spec, probe)
            members = [state] + [_observed_state(
                tw, shift_load(est, com_shift=planner.ensemble_com,
                               direction=2.0 * math.pi * m / len(others)),
                actions, obs, spec) for m, tw in enumerate(others)]
            members = [m for m in members if m is not None]
            if state is not None and len(members) < planner.ensemble:
                state = None  # (a model whose lift has ended: keep the current plan)
            reading, seen = estimator.load(), probe.load()
            if reading is not None:
                model_load = (reading.copy() if model_load is None or seen is None
                              else model_load + (reading - seen))
        plans += 1
        sd = np.full(planner.knots, planner.sigma)
        if planner.memoryless:  # (the first plan's start and draws, again)
            mean = first_mean.copy()
            rng = np.random.default_rng(planner.seed)
        best_seq, best_ret, own_ret = None, -math.inf, math.nan
        plan_at.append(len(actions))
        plan_levels.append(np.full((n_cand, planner.knots), np.nan))
        plan_returns.append(np.full(n_cand, np.nan))
        if state is None:  # keep the current plan
            twin_stopped += 1
            best_seq = _sequences(np.clip(mean, lo, hi)[None], h_steps)[0]
        for it in range(planner.iterations if state is not None else 0):
            levels = np.clip(mean + sd * rng.standard_normal((planner.candidates,
                                                              planner.knots)), lo, hi)
            levels[0] = np.clip(mean, lo, hi)  # keep the current plan
            seqs = _window_sequences(levels, w_steps, h_steps)
            for m, st in enumerate([state] if twin is None else members):
                sim.set_state(range(m * c, (m + 1) * c), st)  # row m c + j: candidate j
            rows = np.tile(seqs, (planner.ensemble, 1))
            bsim = None if base is None else _tile(base, sim.n)
            ret_rows = np.zeros(sim.n)
            alive = np.ones(sim.n, dtype=bool)
            for k in range(h_steps):
                a = rows[:, k]
                if cont is not None:  # the student's correction, the candidate's on top
                    a = a + cont.correction(_cont_inputs(sim.obs, cont_x, cont_mem))
                if bsim is not None:
                    a = np.clip(bsim.act(sim.obs)[:, 0] + a, -1.0, 1.0)
                term = sim.step(np.where(alive, a, 0.0))
                ret_rows += np.where(alive, sim.reward, 0.0)
                alive &= ~term
                rollout_steps += sim.n
                if not alive.any():
                    break
            ret = ret_rows.reshape(planner.ensemble, c).mean(axis=0)  # over the models
            plan_levels[-1][it * c:(it + 1) * c] = levels
            plan_returns[-1][it * c:(it + 1) * c] = ret
            order = np.argsort(-ret)
            if math.isnan(own_ret):  # (candidate 0 of the first iteration: the plan it starts
                own_ret = float(ret[0])  # from, for a memoryless one no change at all)
            if ret[order[0]] > best_ret:
                best_ret, best_seq = ret[order[0]], seqs[order[0]]
            elite = levels[order[:planner.elite]]
            mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.02
        plan = {"best": best_seq, "elite": best_seq}
        if state is not None:  # (the last elite's mean, as the candidates are sequenced)
            plan["elite"] = _window_sequences(np.clip(mean, lo, hi)[None], w_steps, h_steps)[0]
        own = student is None or mix.random() < beta  # the planner flies this period
        r = f_steps if len(actions) * period < planner.fine_until - 1e-9 else r_steps
        for k in range(r):
            add = 0.0 if cont is None else float(
                cont.correction(_cont_inputs(obs[None], cont_x, cont_mem))[0])
            observations.append(obs.copy())
            b = None
            if base is not None:
                b = float(base.act(obs[None])[0, 0])
                base_actions.append(b)
            for f in FOLLOW:
                v = float(plan[f][k]) + add
                labels[f].append(v if b is None else float(np.clip(b + v, -1.0, 1.0)))
            a = labels[planner.follow][-1]
            teacher.append(a)
            stakes.append(float(best_ret) - own_ret)  # (NaN where no plan was made)
            if student is not None:
                s_a = float(student.act(obs[None])[0, 0])  # (every step: its memory runs on)
                if not own:
                    a = s_a
            obs, _, term, _, info = env.step(np.array([a], dtype=np.float32))
            actions.append(a)
            history.append(obs.copy())
            if estimator is not None:
                estimator.update(obs)
            if cont_mem is not None:
                cont_x = cont_mem.features(obs[None])
            if term or len(actions) >= max_steps:
                done = True
                break
        # the next plan starts from the rest of this one
        rest = plan[planner.follow][r:w_steps]
        if rest.size:
            mean = np.interp(np.linspace(0, rest.size - 1, planner.knots),
                             np.arange(rest.size), rest)
    wall = time.perf_counter() - t0
    return {"info": info, "actions": np.array(actions), "observations": np.array(observations),
            "teacher_actions": np.array(teacher),
            **{f"{f}_actions": np.array(v) for f, v in labels.items()},
            "stakes": np.array(stakes),
            "plan_at": np.array(plan_at, dtype=np.int64),
            "plan_levels": np.array(plan_levels).reshape(len(plan_at), n_cand, planner.knots),
            "plan_returns": np.array(plan_returns).reshape(len(plan_at), n_cand),
            "base_actions": np.array(base_actions), "wall_time": wall,
            "rollout_steps": rollout_steps, "steps": len(actions),
            "estimate": None if estimator is None else estimator.scenario(
                model_load if learned_load is None else learned_load),
            "twin_stopped": twin_stopped, "plans": plans}


def _cont_inputs(obs: np.ndarray, feats: np.ndarray | None, memory: Any = None) -> np.ndarray:
    """A continuing student's inputs on observations ``(n, 40)``: with its memory's features
    of the real lift (one row) repeated; a memory's part that is a function of the present
    observation alone (a look-ahead, ``ship_features``) is computed on each row's own."""
    o = np.asarray(obs, dtype=np.float64)
    if feats is None:
        return o
    rows = np.repeat(feats, len(o), axis=0)
    if hasattr(memory, "ship_features"):
        own = memory.ship_features(o)
        rows[:, rows.shape[1] - own.shape[1]:] = own
    return np.concatenate([o, rows], axis=1)


def _observed_state(twin: LiftTaskV1, sc: Scenario, actions: Sequence[float], obs: np.ndarray,
                    spec: S.ObservationSpec, probe: ScenarioEstimator | None = None
                    ) -> dict[str, Any] | None:
    """The observing planner's model state: the nominal model of ``sc`` run from the reset
    through ``actions``, with the observed lateral state put in and the env's observation (the
    base profile reads it); None when the model's lift ended before the real one. ``probe``
    (restarted here), if given, reads the model's own observations on the way."""
    twin.reset([0], [sc])
    if probe is not None:
        probe.start(twin.obs[0])
    for a in actions:
        if twin.step(np.array([a]))[0]:
            return None
        if probe is not None:
            probe.update(twin.obs[0])
    inject_observed_state(twin, 0, obs, spec)
    state = twin.get_state(0)
    state["obs"] = np.asarray(obs, dtype=np.float32).copy()
    return state


def evaluate_planner(scenarios: Sequence[Scenario], planner: Planner | None = None, *,
                     env_kwargs: Mapping[str, Any] | None = None, name: str = "planner_oracle",
                     told: Sequence[Scenario] | None = None, jobs: int = 1) -> list[dict]:
    """One row per lift in the harness's format (:func:`baselines.evaluate.evaluate` with
    ``env_id="CraneLift-v1"``), so :func:`baselines.evaluate.paired` compares it with the
    profiles; plus ``wall_time`` (s) and ``rollouts_per_s`` (rollout env steps per second).
    ``told``: per lift, what the planner's ``given`` fields are read from (see
    :func:`plan_lift`). ``jobs``: worker processes, one lift each at a time (the rows are
    the same as with one)."""
    if told is not None and len(told) != len(scenarios):
        raise ValueError(f"evaluate_planner: told has {len(told)} scenarios for "
                         f"{len(scenarios)} lifts")
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"evaluate_planner: jobs must be a positive integer, got {jobs!r}")
    if jobs > 1 and len(scenarios) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(min(jobs, len(scenarios))) as pool:
            parts = list(pool.map(_planner_row, [
                (sc, planner, env_kwargs, name, None if told is None else told[i])
                for i, sc in enumerate(scenarios)]))
        return [{**row, "episode": i} for i, (row,) in enumerate(parts)]
    rows = []
    for i, sc in enumerate(scenarios):
        out = plan_lift(sc, planner, env_kwargs, told=None if told is None else told[i])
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


def _planner_row(job: tuple) -> list[dict]:
    """One lift of :func:`evaluate_planner` in a worker process."""
    sc, planner, env_kwargs, name, told = job
    return evaluate_planner([sc], planner, env_kwargs=env_kwargs, name=name,
                            told=None if told is None else [told])


__all__ = ["Planner", "ScenarioEstimator", "evaluate_planner", "inject_observed_state",
           "plan_lift"]
