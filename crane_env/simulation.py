r"""The simulation API: one lift, from rest in the cell, under a hoist speed reference.

>>> import crane_env
>>> cfg = crane_env.load_config("paper")
>>> traj = crane_env.simulate(cfg, crane_env.Scenario(cargo_mass=32000), 1.0, t_end=20.0)
>>> round(traj.lifting_power() / 1e3)   # kW
220
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from crane_env import kernel as K
from crane_env.config import load_config
from crane_env.errors import ConfigError
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.numerics import check_dt
from crane_env.packing import default_dt, initial_state, pack_params
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario


@dataclass(frozen=True)
class Measurement:
    """What a crane controller can measure at one control instant (SI units)."""
    t: float  # s
    hoist_position: float  # m of hook travel since the start (drum angle r10 phi10 / 2)
    hoist_speed: float  # m/s (drum speed)
    fall_tension: np.ndarray  # (4,) N
    motor_speed: float  # rad/s
    motor_torque: float  # N m
    container_offset: np.ndarray  # (2,) m, geometric centre relative to the cell centre
    container_height: float  # m, bottom of the container above the cell floor
    tilt: np.ndarray  # (3,) rad, Cardan angles
    ship_position: np.ndarray  # (3,) m
    ship_velocity: np.ndarray  # (3,) m/s
    depth: float  # m, hold depth (rim above the floor)
    synchronous_speed: float  # rad/s, the speed reference's scale


@runtime_checkable
class Controller(Protocol):
    """A hoist controller: returns the speed reference in [-1, 1] (fraction of w0)."""

    def reset(self, config: CraneConfig, scenario: Scenario) -> None: ...

    def __call__(self, m: Measurement) -> float: ...


SpeedReference = float | Callable[[float], float] | Controller


@dataclass
class Trajectory:
    """A simulated lift, sampled at every control period.

    Arrays (``n`` samples): ``t`` (s); ``position``, ``velocity``, ``acceleration`` (n, 3) of the
    container's centre of mass (m, m/s, m/s^2, world frame); ``orientation`` (n, 3) Cardan
    angles (rad); ``relative_position`` (n, 3) of the geometric centre relative to the
    oscillating cell (m); ``fall_tension`` (n, 4) (N); ``corner_normal_force`` (n, 8) wall
    normal force per corner (N); ``floor_force`` (n, 4) (N); ``wall_force`` (n, 4) per wall
    +X, -X, +Y, -Y (N); ``motor_speed`` (rad/s); ``motor_torque`` (N m); ``motor_power`` (W);
    ``friction_power`` (W, corner-wall plus bearing friction), ``wall_friction_power``,
    ``bearing_friction_power``, ``floor_friction_power`` (W); ``speed_reference`` (-, [-1, 1]);
    ``hoist_position`` (m), ``hoist_speed`` (m/s); ``ship_position``, ``ship_velocity`` (n, 3);
    ``energy``: cumulative ledger terms (J) and the closure ``residual`` (J).
    """

    config: CraneConfig
    scenario: Scenario
    dt: float
    control_period: float
    t: np.ndarray
    states: np.ndarray
    aux: np.ndarray
    derivatives: np.ndarray
    speed_reference: np.ndarray
    params: np.ndarray
    energy: dict[str, np.ndarray] = field(default_factory=dict)
    status: int = K.STATUS_OK

    def __post_init__(self):
        self.energy = energy_ledger(self.states, self.aux)

    # -- kinematics
    @property
    def position(self) -> np.ndarray:
        return self.states[:, L.S_POS:L.S_POS + 3]

    @property
    def velocity(self) -> np.ndarray:
        return self.states[:, L.S_VEL:L.S_VEL + 3]

    @property
    def acceleration(self) -> np.ndarray:
        return self.derivatives[:, L.S_VEL:L.S_VEL + 3]

    @property
    def orientation(self) -> np.ndarray:
        return self.states[:, L.S_ANG:L.S_ANG + 3]

    @property
    def ship_position(self) -> np.ndarray:
        return self.aux[:, L.A_SHIP_POS:L.A_SHIP_POS + 3]

    @property
    def ship_velocity(self) -> np.ndarray:
        return self.aux[:, L.A_SHIP_VEL:L.A_SHIP_VEL + 3]

    @property
    def relative_position(self) -> np.ndarray:
        """Geometric centre relative to the cell centre (m); the CoM offset rotated out."""
        return self.corner_positions().mean(axis=1) - self.ship_position

    @property
    def hoist_position(self) -> np.ndarray:
        return self.params[L.P_R10] * self.states[:, L.S_PHI10] / 2.0

    @property
    def hoist_speed(self) -> np.ndarray:
        return self.params[L.P_R10] * self.states[:, L.S_W10] / 2.0

    # -- loads and powers
    @property
    def fall_tension(self) -> np.ndarray:
        return self.aux[:, L.A_FALL_T:L.A_FALL_T + 4]

    @property
    def corner_normal_force(self) -> np.ndarray:
        return self.aux[:, L.A_CORNER_FN:L.A_CORNER_FN + 8]

    @property
    def peak_corner_force(self) -> np.ndarray:
        """Largest corner wall normal force over each control period, at every RK4 step (N)."""
        return self.aux[:, L.A_PEAK_CORNER_FN]

    @property
    def peak_fall_tension(self) -> np.ndarray:
        """Largest fall tension over each control period, at every RK4 step (N)."""
        return self.aux[:, L.A_PEAK_FALL_T]

    @property
    def floor_force(self) -> np.ndarray:
        return self.aux[:, L.A_FLOOR_FN:L.A_FLOOR_FN + 4]

    @property
    def wall_force(self) -> np.ndarray:
        return self.aux[:, L.A_WALL_FN:L.A_WALL_FN + 4]

    @property
    def motor_speed(self) -> np.ndarray:
        return self.states[:, L.S_W1]

    @property
    def motor_torque(self) -> np.ndarray:
        return self.aux[:, L.A_MOTOR_TORQUE]

    @property
    def motor_power(self) -> np.ndarray:
        return self.aux[:, L.A_MOTOR_POWER]

    @property
    def wall_friction_power(self) -> np.ndarray:
        return self.aux[:, L.A_WALL_FRICTION_POWER]

    @property
    def bearing_friction_power(self) -> np.ndarray:
        return self.aux[:, L.A_BEARING_FRICTION_POWER]

    @property
    def floor_friction_power(self) -> np.ndarray:
        return self.aux[:, L.A_FLOOR_FRICTION_POWER]

    @property
    def friction_power(self) -> np.ndarray:
        return self.wall_friction_power + self.bearing_friction_power

    # -- geometry
    def corner_positions(self) -> np.ndarray:
        """World positions of the 8 corners (n, 8, 3) (m), order of layout.CORNER_SIGNS."""
        local = G.corner_offsets(self.params)
        return self.position[:, None, :] + np.einsum("nij,kj->nki", self.rotation(), local)

    def rotation(self) -> np.ndarray:
        """Rotation matrices body -> world (n, 3, 3)."""
        return rotation_matrices(self.orientation)

    def fall_endpoints(self) -> np.ndarray:
        """(n, 4, 2, 3): for each fall, its spreader end and its upper (drum/trolley) end (m)."""
        p = self.params
        n = len(self.t)
        out = np.zeros((n, 4, 2, 3))
        rot = self.rotation()
        ends = G.fall_attachments(p)  # the kernel's fall geometry
        for f in range(4):
            out[:, f, 0] = self.position + rot @ ends[f, 0]
            out[:, f, 1] = ends[f, 1]
            if f % 2 == 0:  # fall A's upper end moves with the drum centre
                out[:, f, 1, 0] += self.states[:, L.S_DX]
                out[:, f, 1, 2] += self.states[:, L.S_DZ]
        return out

    # -- events and figures
    def top_height(self) -> np.ndarray:
        """Height of the lowest top corner above the rim (m); > 0 once the top is clear."""
        rim = self.ship_position[:, 2] + self.params[L.P_DEPTH]
        return self.corner_positions()[:, 4:, 2].min(axis=1) - rim

    def bottom_height(self) -> np.ndarray:
        """Height of the lowest bottom corner above the rim (m); > 0 once out of the hold."""
        rim = self.ship_position[:, 2] + self.params[L.P_DEPTH]
        return self.corner_positions()[:, :4, 2].min(axis=1) - rim

    def _first(self, mask: np.ndarray) -> float:
        idx = np.flatnonzero(mask)
        return float(self.t[idx[0]]) if idx.size else math.nan

    def lift_off_time(self) -> float:
        """First time all floor contacts are released (s); NaN if it never lifts off."""
        return self._first(self.floor_force.sum(axis=1) <= 0.0)

    def rim_clear_time(self) -> float:
        """First time all top corners are above the rim (s)."""
        return self._first(self.top_height() > 0.0)

    def hold_exit_time(self) -> float:
        """First time the whole container is above the rim (s)."""
        return self._first(self.bottom_height() > 0.0)

    def in_hold(self) -> np.ndarray:
        """Samples between lift-off and the moment the bottom clears the rim."""
        t_off, t_exit = self.lift_off_time(), self.hold_exit_time()
        t_exit = self.t[-1] if math.isnan(t_exit) else t_exit
        return (self.t >= t_off) & (self.t <= t_exit)

    def lifting_power(self, window: tuple[float, float] | None = None) -> float:
        """Mean motor power at steady hoisting (W): between 3 s after lift-off and the hold
        exit, unless ``window`` (s, s) is given."""
        if window is None:
            t_off = self.lift_off_time()
            t_exit = self.hold_exit_time()
            window = (t_off + 3.0, self.t[-1] if math.isnan(t_exit) else t_exit)
        sel = (self.t >= window[0]) & (self.t <= window[1])
        return float(self.motor_power[sel].mean())

    def mean_wall_friction_power(self) -> float:
        """Average corner-wall friction power while the container is in the hold (W):
        friction energy dissipated from lift-off to the hold exit over that duration."""
        sel = np.flatnonzero(self.in_hold())
        if sel.size < 2:
            return 0.0
        e = self.energy["wall_friction"]
        return float((e[sel[-1]] - e[sel[0]]) / (self.t[sel[-1]] - self.t[sel[0]]))


def rotation_matrices(ang: np.ndarray) -> np.ndarray:
    """A = Rx(th1) Ry(th2) Rz(th3) for each row of ``ang`` (n, 3) -> (n, 3, 3) (the kernel's,
    :func:`crane_env.kernel.geometry.rotation_matrices`)."""
    return G.rotation_matrices(np.ascontiguousarray(ang, dtype=np.float64))


def energy_ledger(states: np.ndarray, aux: np.ndarray) -> dict[str, np.ndarray]:
    """Cumulative energy terms since the first sample (J) and the closure residual.

    ``motor_work + wall_work = kinetic + potential + spring + sum(dissipation) + rope_paid``,
    where kinetic, potential and spring are changes since the first sample.
    """
    led = {name: states[:, L.N_DYN + i] - states[0, L.N_DYN + i]
           for i, name in enumerate(L.LEDGER_NAMES)}
    led["kinetic"] = aux[:, L.A_KINETIC] - aux[0, L.A_KINETIC]
    led["potential"] = aux[:, L.A_POTENTIAL] - aux[0, L.A_POTENTIAL]
    spring = aux[:, L.A_U_ROPE] + aux[:, L.A_U_CONTACT] + aux[:, L.A_U_SHAFT]
    led["spring"] = spring - spring[0]
    dissipation = sum(led[k] for k in DISSIPATION_TERMS)
    led["dissipation"] = dissipation
    supplied = led["motor_work"] + led["wall_work"]
    stored = led["kinetic"] + led["potential"] + led["spring"] + led["rope_paid"]
    led["residual"] = supplied - stored - dissipation
    return led


DISSIPATION_TERMS = ("rope_damping", "shaft_damping", "bearing_contact", "bearing_friction",
                     "wall_contact", "wall_friction", "floor_contact", "floor_friction",
                     "rim_release", "brake_friction")


def closure_error(traj: Trajectory) -> float:
    """Largest ledger residual relative to the largest energy flow of the lift (-): the
    largest of |motor work|, |work of the moving hold|, |potential energy change| and 1 J."""
    e = traj.energy
    scale = max(np.abs(e["motor_work"]).max(), np.abs(e["wall_work"]).max(),
                np.abs(e["potential"]).max(), 1.0)
    return float(np.abs(e["residual"]).max() / scale)


#: controller sampling period of :func:`simulate` when ``numerics.control_period`` is 0 (s)
SIMULATE_CONTROL_PERIOD = 0.05


def simulate_control_period(cfg: CraneConfig) -> float:
    """The period at which :func:`simulate` samples its controller (s): the config's
    ``numerics.control_period``, or :data:`SIMULATE_CONTROL_PERIOD` when that is 0."""
    return cfg.numerics.control_period or SIMULATE_CONTROL_PERIOD


def _resolve_dt(cfg: CraneConfig, dt: float | None) -> tuple[float, int]:
    h = default_dt(cfg) if dt is None else float(dt)
    if not (h > 0.0 and math.isfinite(h)):
        raise ConfigError("dt", f"{dt!r} s: must be a positive number of seconds")
    if dt is not None:
        check_dt(cfg, h)
    period = simulate_control_period(cfg)
    nsub = max(1, round(period / h))
    if abs(nsub * h - period) > 1e-9 * period:
        raise ConfigError("dt", f"{h:g} s must divide numerics.control_period {period:g} s "
                                "into a whole number of steps")
    return h, nsub


REFERENCE_REFINEMENT = 10  # the fine reference mode divides the default step by this


def simulate(config: CraneConfig | str = "paper", scenario: Scenario | None = None,
             speed_reference: SpeedReference = 1.0, t_end: float = 20.0,
             dt: float | None = None, reference: bool = False) -> Trajectory:
    """Simulate one lift from rest in the cell.

    Parameters
    ----------
    config : CraneConfig or str
        Parameter set or profile name / YAML path for :func:`crane_env.load_config`.
    scenario : Scenario, optional
        Cargo, gap, ship motion; the paper's reference case by default.
    speed_reference : float, callable or Controller
        Hoist speed reference in [-1, 1] (fraction of the synchronous speed, positive hoists):
        a constant, a function of time ``f(t) -> float``, or a :class:`Controller` called with a
        :class:`Measurement` every control period. Held constant over each control period.
    t_end : float
        Duration (s).
    dt : float, optional
        RK4 step (s); the config's default for its fidelity if omitted. Must divide the
        control period.
    reference : bool
        Fine reference mode for convergence checks: the default step divided by
        ``REFERENCE_REFINEMENT`` (10). Cannot be combined with ``dt``.
    """
    cfg = load_config(config)
    sc = Scenario() if scenario is None else scenario
    if not isinstance(sc, Scenario):
        raise ConfigError("scenario", f"expected a crane_env.Scenario, got {type(sc).__name__}")
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and 0 < t_end <= 3600):
        raise ConfigError("t_end", f"{t_end!r} s: allowed (0, 3600] s")
    if reference:
        if dt is not None:
            raise ConfigError("dt", "give either dt or reference=True, not both")
        dt = default_dt(cfg) / REFERENCE_REFINEMENT
    h, nsub = _resolve_dt(cfg, dt)
    period = nsub * h
    n = int(round(t_end / period))
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    work = K.new_work()
    aux = np.zeros(L.N_AUX)
    ys = np.zeros((n + 1, L.N_STATE))
    auxs = np.zeros((n + 1, L.N_AUX))
    dys = np.zeros((n + 1, L.N_STATE))
    t = np.arange(n + 1) * period
    w0 = p[L.P_W0]

    if isinstance(speed_reference, Controller):
        speed_reference.reset(cfg, sc)
        refs = np.zeros(n + 1)
        K.evaluate(0.0, y, p, 0.0, dys[0], auxs[0])
        ys[0] = y
        rows = n + 1
        status = K.STATUS_OK
        for i in range(n):
            ref = _check_ref(speed_reference(measure(p, ys[i], auxs[i], t[i])), t[i])
            refs[i] = ref
            st = K.advance(t[i], y, p, ref * w0, h, nsub, work, aux)
            if st != K.STATUS_OK:
                rows = i + 1
                status = st
                break
            ys[i + 1] = y
            auxs[i + 1] = aux
            dys[i + 1] = work[0]
        refs[-1] = refs[-2] if n > 0 else 0.0
    else:
        if callable(speed_reference):
            refs = np.array([_check_ref(speed_reference(float(ti)), ti) for ti in t])
        else:
            refs = np.full(n + 1, _check_ref(speed_reference, 0.0))
        rows, status = K.record(0.0, y, p, refs[:n] * w0, h, nsub, work, aux, ys, auxs, dys)
    return Trajectory(config=cfg, scenario=sc, dt=h, control_period=period, t=t[:rows],
                      states=ys[:rows], aux=auxs[:rows], derivatives=dys[:rows],
                      speed_reference=refs[:rows], params=p, status=status)


def _check_ref(value: Any, t: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError("speed_reference", f"at t = {t:g} s got {value!r}; expected a number "
                                             "in [-1, 1]") from None
    if not (math.isfinite(v) and -1.0 <= v <= 1.0):
        raise ConfigError("speed_reference", f"at t = {t:g} s got {v!r}; allowed [-1, 1] "
                                             "(fraction of the synchronous speed)")
    return v


def measure(p: np.ndarray, y: np.ndarray, aux: np.ndarray, t: float) -> Measurement:
    """The controller's view of one state."""
    rot = rotation_matrices(y[None, L.S_ANG:L.S_ANG + 3])[0]
    com = p[L.P_COM:L.P_COM + 3]
    centre = y[L.S_POS:L.S_POS + 3] - rot @ com
    ship = aux[L.A_SHIP_POS:L.A_SHIP_POS + 3].copy()
    half = p[[L.P_LX, L.P_LY, L.P_LZ]]
    corners = centre + (np.array(L.CORNER_SIGNS[:4]) * half) @ rot.T
    return Measurement(
        t=float(t), hoist_position=float(p[L.P_R10] * y[L.S_PHI10] / 2.0),
        hoist_speed=float(p[L.P_R10] * y[L.S_W10] / 2.0),
        fall_tension=aux[L.A_FALL_T:L.A_FALL_T + 4].copy(), motor_speed=float(y[L.S_W1]),
        motor_torque=float(aux[L.A_MOTOR_TORQUE]),
        container_offset=(centre[:2] - ship[:2]).copy(),
        container_height=float(corners[:, 2].min() - ship[2]),
        tilt=y[L.S_ANG:L.S_ANG + 3].copy(), ship_position=ship,
        ship_velocity=aux[L.A_SHIP_VEL:L.A_SHIP_VEL + 3].copy(),
        depth=float(p[L.P_DEPTH]), synchronous_speed=float(p[L.P_W0]))
