r"""Physical parameters of the crane-cargo-ship model, grouped by component.

Every field carries its unit, meaning, source and the range in which the model is valid.
Sources: "paper T2" is Table 2 of the paper (Bogdevicius et al. 2022); "design" is the
derivation in docs/design.md, "Parameters" (with the paper's errata corrected); "estimate" is
an engineering estimate stated in the field's text.

The layer rule: this module knows nothing about numba or the environment. It validates values
and hands them to :mod:`crane_env.packing`, which converts them once into the flat float64
array the kernel reads.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

from crane_env.errors import ConfigError

GRAVITY = 9.81  # m/s^2, standard value used throughout the paper


def p(default: float, unit: str, doc: str, source: str, lo: float = -math.inf,
      hi: float = math.inf, lo_open: bool = False, hi_open: bool = False) -> Any:
    """A physical parameter field with its unit, meaning, source and valid range."""
    return field(default=default, metadata=dict(unit=unit, doc=doc, source=source, lo=lo, hi=hi,
                                                lo_open=lo_open, hi_open=hi_open))


def choice(default: str, options: tuple[str, ...], doc: str) -> Any:
    """A switch between model fidelities."""
    return field(default=default, metadata=dict(unit="-", doc=doc, source="design",
                                                options=options))


def flag(default: bool, doc: str, source: str) -> Any:
    """A switch that is on or off (YAML ``true`` / ``false``)."""
    return field(default=default, metadata=dict(unit="-", doc=doc, source=source, boolean=True))


def describe_range(meta: dict) -> str:
    """Human-readable allowed range of a field, e.g. ``(0, 1e12] N/m``."""
    if meta.get("boolean"):
        return "true or false"
    if "options" in meta:
        return "one of " + ", ".join(repr(o) for o in meta["options"])
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] or lo == -math.inf else "["
    right = ")" if meta["hi_open"] or hi == math.inf else "]"
    los = "-inf" if lo == -math.inf else f"{lo:g}"
    his = "inf" if hi == math.inf else f"{hi:g}"
    return f"{left}{los}, {his}{right} {meta['unit']}"


def _is_real(value: Any) -> bool:
    """A real number: int, float, a numpy integer or floating scalar or a 0-d array of one;
    not a bool, a string or a complex number."""
    if isinstance(value, (bool, str, bytes)) or type(value).__name__ == "bool_":
        return False
    if isinstance(value, numbers.Real):
        return True
    shape, kind = getattr(value, "shape", None), getattr(getattr(value, "dtype", None), "kind", "")
    return shape == () and kind in "iuf" and kind != ""


def check_value(key: str, value: Any, meta: dict) -> Any:
    """Validate one value against its field metadata; return it normalised (float, str or
    bool)."""
    if meta.get("boolean"):
        if isinstance(value, bool) or type(value).__name__ == "bool_":
            return bool(value)
        raise ConfigError(key, f"got {value!r}; allowed: {describe_range(meta)}")
    if "options" in meta:
        if not isinstance(value, str) or value not in meta["options"]:
            raise ConfigError(key, f"got {value!r}; allowed: {describe_range(meta)}")
        return value
    if not _is_real(value):
        raise ConfigError(key, f"expected a number in {meta['unit']}, got {type(value).__name__} "
                               f"{value!r}; allowed: {describe_range(meta)}")
    v = float(value)
    lo, hi = meta["lo"], meta["hi"]
    bad = (not math.isfinite(v) or v < lo or v > hi or (meta["lo_open"] and v == lo)
           or (meta["hi_open"] and v == hi))
    if bad:
        raise ConfigError(key, f"{v:g} {meta['unit']} is outside the allowed range "
                               f"{describe_range(meta)} ({meta['doc']})")
    return v


class _Group:
    """Validation shared by all parameter groups (frozen dataclasses)."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = check_value(f"{self._section}.{f.name}", getattr(self, f.name), f.metadata)
            object.__setattr__(self, f.name, v)

    _section = "?"


@dataclass(frozen=True)
class MotorParams(_Group):
    """Asynchronous hoist motor with a first-order torque lag (the paper's eq. 4, erratum form).

    ``T_e dM/dt + M = beta (w_ref - w1)`` with ``T_e = 1/d_v``; the speed reference ``w_ref``
    is the action scaled by ``synchronous_speed`` and passed through the drive's ramp.
    """
    _section = "motor"
    synchronous_speed: float = p(78.83, "rad/s", "synchronous speed w0 (8-pole, 50 Hz); the "
                                 "speed reference 1.0 maps to it", "paper T2", 1.0, 1000.0)
    lag_rate: float = p(405.3, "1/s", "inverse torque lag time constant d_v = 1/T_e", "paper T2",
                        1.0, 1e4)
    slip_gain: float = p(2440.0, "N m s/rad", "torque per unit slip speed beta (c_v = beta d_v);"
                         " gives 1.47 % slip at the 32.3 t holding torque", "design", 1.0, 1e7,
                         lo_open=True)
    rotor_inertia: float = p(10.0, "kg m^2", "rotor inertia I1", "design", 0.01, 1e4, lo_open=True)
    torque_limit: float = p(7930.0, "N m", "drive torque limit, ~2.5x rated torque "
                            "(250 kW / 78.83 rad/s = 3171 N m)", "design", 10.0, 1e6)
    ramp_time: float = p(0.7, "s", "time for the drive's reference ramp from 0 to w0",
                         "design", 0.01, 30.0)


@dataclass(frozen=True)
class GearboxParams(_Group):
    """Planetary + two-gear reducer reduced to two elastic shafts (the paper's eqs. 1-6, errata)."""
    _section = "gearbox"
    ratio: float = p(28.0, "-", "total reduction u_R = w_motor / w_drum (5.6 x 5)", "design",
                     1.0, 500.0)
    output_inertia: float = p(1000.0, "kg m^2", "reduced gearbox inertia I2R on the drum side",
                              "design", 0.1, 1e6, lo_open=True)
    motor_shaft_stiffness: float = p(1.636e5, "N m/rad", "motor-side shaft stiffness k12",
                                     "paper T2", 1.0, 1e10, lo_open=True)
    motor_shaft_damping: float = p(200.0, "N m s/rad", "motor-side shaft damping c12", "design",
                                   0.0, 1e7)
    drum_shaft_stiffness: float = p(1.0e7, "N m/rad", "drum-side shaft stiffness k910",
                                    "design", 1.0, 1e11, lo_open=True)
    drum_shaft_damping: float = p(8.0e3, "N m s/rad", "drum-side shaft damping c910", "design",
                                  0.0, 1e8)
    viscous_loss: float = p(0.0, "N m s/rad", "viscous loss of the gearbox output c2", "estimate",
                            0.0, 1e6)


@dataclass(frozen=True)
class DrumParams(_Group):
    """Hoist drum on a journal bearing with radial clearance (the paper's eqs. 7-27, errata)."""
    _section = "drum"
    radius: float = p(0.50, "m", "drum radius r10 (the paper's 20 m is a typo)", "design", 0.05,
                      5.0)
    mass: float = p(3000.0, "kg", "drum mass m10", "design", 1.0, 1e5, lo_open=True)
    inertia: float = p(600.0, "kg m^2", "drum inertia I10", "design", 0.1, 1e6, lo_open=True)
    viscous_loss: float = p(0.0, "N m s/rad", "viscous loss of the drum c10", "estimate", 0.0,
                            1e6)
    shaft_radius: float = p(0.10, "m", "journal radius r_shaft", "design", 0.005, 1.0)
    clearance: float = p(1.5e-4, "m", "radial bearing clearance", "design", 0.0, 0.01)
    bearing_stiffness: float = p(1e11, "N/m^1.5", "Hertz stiffness of the journal contact",
                                 "design", 1e6, 1e14, lo_open=True)
    bearing_exponent: float = p(1.5, "-", "Hertz exponent of the journal contact", "design",
                                1.0, 2.0)
    bearing_damping: float = p(11.25, "s/m", "Hunt-Crossley damping factor chi of the journal "
                               "contact, memoryless (the journal is a persistent contact): "
                               "3 (1 - 0.5^2) / (4 x 0.05 m/s), the former law's value, a "
                               "restitution of 0.73 at 5 cm/s falling with speed "
                               "(docs/model.md, \"Contact laws\")", "estimate", 0.0, 1e4)
    friction_static: float = p(0.006, "-", "static friction coefficient of the journal mu0",
                               "design", 0.0, 1.0)
    friction_kinetic: float = p(0.004, "-", "kinetic friction coefficient of the journal mu1",
                                "design", 0.0, 1.0)


@dataclass(frozen=True)
class RopeParams(_Group):
    """Wire ropes: two ropes reeved 2:1, four load-bearing falls (the paper's eqs. 42-57, errata).

    Each fall is a tension-only spring-damper ``F = max(0, k e + c e_dot)`` with ``k = EA/l`` at
    the current unstretched length ``l``; the damping is stiffness-proportional,
    ``c = k tau`` with ``tau = damping * initial_fall_length / (E A)``, so a fall of the initial
    length has exactly ``damping``.
    """
    _section = "rope"
    metallic_area: float = p(4.10e-4, "m^2", "metallic cross-section A", "design", 1e-6, 0.05,
                             lo_open=True)
    youngs_modulus: float = p(1.0e11, "Pa", "rope modulus E (missing in the paper)", "design",
                              1e9, 3e11)
    damping: float = p(2.0e4, "N s/m", "damping per fall at the initial fall length", "paper T2",
                       0.0, 1e8)
    initial_fall_length: float = p(30.0, "m", "fall length from the spreader sheave to the "
                                   "trolley at the start of the lift", "design", 12.0, 100.0)


@dataclass(frozen=True)
class SheaveParams(_Group):
    """Three spreader sheaves per rope, coupled by short rope segments (the paper's eqs. 58-63)."""
    _section = "sheaves"
    radius: float = p(0.40, "m", "sheave radius (the paper's 1973 m is a typo)", "design", 0.05,
                      3.0)
    inertia: float = p(13.5, "kg m^2", "sheave inertia", "design", 0.01, 1e4, lo_open=True)
    segment_length: float = p(0.719, "m", "rope segment between neighbouring sheaves "
                              "(= the paper's b)", "estimate", 0.1, 5.0)
    viscous_loss: float = p(0.0, "N m s/rad", "sheave bearing viscous loss", "estimate", 0.0,
                            1e4)


@dataclass(frozen=True)
class ContainerParams(_Group):
    """Container + spreader as one rigid body (the paper's eqs. 28-41); ISO 20 ft box by default."""
    _section = "container"
    length: float = p(6.058, "m", "container length (X)", "paper T2", 1.0, 20.0)
    width: float = p(2.438, "m", "container width (Y)", "paper T2", 1.0, 5.0)
    height: float = p(2.60, "m", "container height (Z)", "paper T2", 1.0, 5.0)
    spreader_mass: float = p(300.0, "kg", "spreader ('grapper') mass, suspended with the cargo",
                             "paper T2", 0.0, 6e4)
    attach_x_left: float = p(1.0, "m", "X distance of the left rope's falls from the centre a1",
                             "paper T2", 0.05, 10.0)
    attach_x_right: float = p(1.0, "m", "X distance of the right rope's falls from the centre a2",
                              "paper T2", 0.05, 10.0)
    attach_y: float = p(0.719, "m", "Y half-spacing of the two falls of a rope b", "paper T2",
                        0.05, 2.5)
    spreader_height: float = p(0.30, "m", "height of the fall attachments above the container "
                               "top h2", "paper T2", 0.0, 3.0)


@dataclass(frozen=True)
class HoldParams(_Group):
    """The ship's cargo-hold cell and its walls' contact law (the paper's eqs. 64-77, errata)."""
    _section = "hold"
    depth: float = p(10.0, "m", "depth of the cell from its floor to the rim", "paper T2", 2.0,
                     40.0)
    wall_stiffness: float = p(1.5e9, "N/m^1.5", "Hertz stiffness k_SC of corner-wall contact",
                              "paper T2", 1e5, 1e13, lo_open=True)
    wall_exponent: float = p(1.5, "-", "Hertz exponent n", "paper T2", 1.0, 2.0)
    wall_restitution: float = p(0.5, "-", "restitution e_RES of a corner striking a wall, "
                                "honoured at every impact speed above restitution_min_speed: "
                                "chi = zeta(e) / v_impact (Hunt-Crossley with each contact's "
                                "impact speed latched at onset; zeta exact, docs/model.md)",
                                "paper T2", 0.05, 1.0)
    restitution_min_speed: float = p(0.01, "m/s", "smallest impact speed of the wall damping: a "
                                     "contact that begins slower (a corner drifting onto a wall, "
                                     "a jam) is damped as at this speed, so its restitution "
                                     "rises towards 1 as it slows", "design (the 1-30 cm/s range "
                                     "of issue 13)", 1e-4, 10.0)
    wall_friction_static: float = p(0.30, "-", "static friction mu0 steel on steel", "design",
                                    0.0, 2.0)
    wall_friction_kinetic: float = p(0.20, "-", "kinetic friction mu1", "design", 0.0, 2.0)
    stribeck_speed: float = p(0.01, "m/s", "Stribeck speed v_s of mu(v)", "design", 1e-5, 10.0)
    friction_regularisation: float = p(1e-3, "m/s", "regularisation speed eps of the vector "
                                       "friction law", "design", 1e-6, 1.0)
    entry_chamfer: float = p(0.05, "m", "height of the cell guides' entry chamfer below the rim "
                             "over which the wall contact fades out", "estimate", 0.001, 1.0)
    floor_stiffness: float = p(1.5e9, "N/m^1.5", "Hertz stiffness of the corner castings on the "
                               "container below", "estimate (= wall)", 1e5, 1e13, lo_open=True)
    floor_damping: float = p(11.25, "s/m", "Hunt-Crossley damping factor chi of the corner "
                             "castings on the container below, memoryless (the floor is a "
                             "resting contact): 3 (1 - 0.5^2) / (4 x 0.05 m/s), the former law's "
                             "value, a restitution of 0.93 at 1 cm/s, 0.73 at 5, 0.56 at 10 and "
                             "0.28 at 30 cm/s (docs/model.md, \"Contact laws\")",
                             "estimate (former law)", 0.0, 1e4)
    floor_friction: float = p(0.30, "-", "friction coefficient on the container below",
                              "estimate", 0.0, 2.0)
    floor_regularisation: float = p(1e-2, "m/s", "regularisation speed of the floor friction "
                                    "(creep speed under ship motion ~1e-4 m/s)", "estimate",
                                    1e-5, 1.0)


@dataclass(frozen=True)
class ModelParams(_Group):
    """Fidelity switches: the simplifications of docs/design.md, "Fidelities", for speed."""
    _section = "model"
    drum_support: str = choice("bearing", ("bearing", "rigid"),
                               "'bearing': drum centre moves in the clearance (the paper's "
                               "eqs. 7-27); "
                               "'rigid': fixed drum centre")
    sheaves: str = choice("inertial", ("inertial", "massless"),
                          "'inertial': sheave rotations with inertia (the paper's eqs. 58-63); "
                          "'massless': one tension per rope")
    reeving: str = choice("independent", ("independent", "equalised"),
                          "'independent': left and right ropes carry their own tension (the "
                          "paper's Fig. 4); 'equalised': a left-right equaliser gives all four "
                          "falls one tension, so a centre-of-mass offset tilts the box "
                          "(needs sheaves: massless)")
    fall_layout: str = choice("geometric_centre", ("geometric_centre", "mass_centre"),
                              "where the falls' pattern (a1, a2, b) is centred: "
                              "'geometric_centre': on the container's geometric centre, so a "
                              "centre-of-mass offset loads the left and right ropes unequally "
                              "(the paper's Fig. 4 text); 'mass_centre': on the centre of mass, "
                              "the trolley above it, so the load hangs balanced")


@dataclass(frozen=True)
class BrakeParams(_Group):
    r"""The hoist's holding brake on the motor shaft, with the drive's zero-speed logic
    (issue 13; docs/model.md, "Holding brake").

    It sets when the speed command and the ramped reference are zero (within
    ``reference_deadband``) and the motor turns slower than ``set_speed``; it is then a Dahl
    friction element of capacity ``torque_capacity`` and presliding stiffness ``stiffness``,
    which holds a torque below its capacity without creep. With a command the drive first
    builds the torque that carries the load (torque proving), and the brake releases once the
    motor torque carries it. Without the brake (``enabled: false``) the drive's slip law alone
    holds the load at zero reference, and it sinks at the slip speed (9 mm/s at 28 t).
    """
    _section = "brake"
    enabled: bool = flag(True, "holding brake fitted; false: none, the load sinks at zero "
                         "reference at the drive's slip speed", "design (issue 13)")
    torque_capacity: float = p(5074.0, "N m", "holding torque at the motor shaft: 1.6 x the "
                               "rated torque 3171 N m (250 kW / 78.83 rad/s), 1.79 x the 32.3 t "
                               "holding torque 2829 N m; ASME B30.2 asks a hoist holding brake of "
                               ">= 125 % of the rated-load hoisting torque at the brake",
                               "estimate (hoist brake sizing)", 1.0, 1e6)
    stiffness: float = p(1.636e5, "N m/rad", "presliding torsional stiffness of the set brake "
                         "(disc, pads, coupling) at the motor shaft, taken as the motor shaft's "
                         "k12: the load's 2829 N m deflects it 17 mrad (0.16 mm of hook "
                         "travel)", "estimate (= gearbox.motor_shaft_stiffness)", 1e2, 1e10,
                         lo_open=True)
    set_speed: float = p(3.94, "rad/s", "motor speed below which the brake sets at zero "
                         "reference: 5 % of the synchronous speed, above the slip speed at the "
                         "torque limit (7930 / 2440 = 3.25 rad/s), so the drive at zero "
                         "reference always comes within it", "design", 0.0, 100.0)
    reference_deadband: float = p(0.7883, "rad/s", "speed command and ramped reference that "
                                  "count as zero: 1 % of the synchronous speed", "estimate",
                                  0.0, 100.0)


@dataclass(frozen=True)
class NumericsParams(_Group):
    """Fixed-step integration."""
    _section = "numerics"
    dt: float = p(0.0, "s", "RK4 step; 0 selects the default of the chosen fidelity", "design",
                  0.0, 0.02)
    control_period: float = p(0.0, "s", "period at which the speed reference is sampled; 0 "
                              "selects each user's default: 0.05 s for crane_env.simulate "
                              "controllers (a drive PLC cycle), 0.1 s (or their control_period "
                              "argument) for the environments; a value > 0 is used by both",
                              "estimate (drive PLC cycle)", 0.0, 1.0)

    def __post_init__(self):
        super().__post_init__()
        if 0.0 < self.control_period < 1e-4:
            raise ConfigError("numerics.control_period",
                              f"{self.control_period:g} s: must be 0 (each user's default) or "
                              "in [1e-4, 1] s")


@dataclass(frozen=True)
class CraneConfig:
    """A complete, validated parameter set (one YAML profile)."""
    name: str = "paper"
    motor: MotorParams = field(default_factory=MotorParams)
    gearbox: GearboxParams = field(default_factory=GearboxParams)
    drum: DrumParams = field(default_factory=DrumParams)
    rope: RopeParams = field(default_factory=RopeParams)
    sheaves: SheaveParams = field(default_factory=SheaveParams)
    container: ContainerParams = field(default_factory=ContainerParams)
    hold: HoldParams = field(default_factory=HoldParams)
    model: ModelParams = field(default_factory=ModelParams)
    brake: BrakeParams = field(default_factory=BrakeParams)
    numerics: NumericsParams = field(default_factory=NumericsParams)

    def __post_init__(self):
        d = self.drum
        if d.friction_kinetic > d.friction_static:
            raise ConfigError("drum.friction_kinetic", "must not exceed drum.friction_static "
                              f"({d.friction_static:g} -)")
        if self.hold.wall_friction_kinetic > self.hold.wall_friction_static:
            raise ConfigError("hold.wall_friction_kinetic", "must not exceed "
                              f"hold.wall_friction_static ({self.hold.wall_friction_static:g} -)")
        if d.shaft_radius >= d.radius:
            raise ConfigError("drum.shaft_radius", f"{d.shaft_radius:g} m must be below the "
                              f"drum radius {d.radius:g} m")
        if self.model.reeving == "equalised" and self.model.sheaves != "massless":
            raise ConfigError("model.reeving", "'equalised' needs model.sheaves: 'massless' "
                              "(the equaliser is modelled as one massless rope)")
        c = self.container
        if c.attach_x_left >= c.length / 2 or c.attach_x_right >= c.length / 2:
            raise ConfigError("container.attach_x_left", "the falls must attach within the "
                              f"spreader: (0, {c.length / 2:g}) m")
        if c.attach_y >= c.width / 2 + 0.5:
            raise ConfigError("container.attach_y", f"(0, {c.width / 2 + 0.5:g}) m allowed")
        if self.hold.depth <= c.height:
            raise ConfigError("hold.depth", f"{self.hold.depth:g} m must exceed the container "
                              f"height {c.height:g} m")
        if self.rope.initial_fall_length <= self.hold.depth - c.height + 1.0:
            raise ConfigError("rope.initial_fall_length", "the trolley must be at least 1 m "
                              f"above the rim: > {self.hold.depth - c.height + 1.0:g} m")

    @property
    def hoist_speed_max(self) -> float:
        """Hook speed at synchronous motor speed (m/s), 2:1 reeving."""
        return self.motor.synchronous_speed / self.gearbox.ratio * self.drum.radius / 2.0

    def replace(self, **groups: dict) -> CraneConfig:
        """A copy with some fields changed: ``cfg.replace(model={"sheaves": "massless"})``."""
        return config_from_dict({**to_dict(self), **{k: {**to_dict(self)[k], **v}
                                                     for k, v in groups.items()}})


GROUPS: dict[str, type] = {
    "motor": MotorParams, "gearbox": GearboxParams, "drum": DrumParams, "rope": RopeParams,
    "sheaves": SheaveParams, "container": ContainerParams, "hold": HoldParams,
    "model": ModelParams, "brake": BrakeParams, "numerics": NumericsParams,
}


#: keys that earlier versions accepted but that never had an effect on the model: a file that
#: still sets one is refused with the reason, rather than silently ignored
REMOVED_KEYS: dict[str, str] = {
    "motor.rated_power": "it had no effect on the model (no code path read it). The drive's "
                         "power is limited by motor.torque_limit times the motor speed (at most "
                         "motor.synchronous_speed); delete the key",
    "rope.diameter": "it had no effect on the model (no code path read it). The falls' "
                     "stiffness comes from rope.metallic_area and rope.youngs_modulus; delete "
                     "the key",
    "hold.restitution_speed": "the walls' damping now scales with each contact's own impact "
                              "speed, so hold.wall_restitution holds at every speed (issue 13); "
                              "the floor's and the journal's memoryless damping factors are "
                              "hold.floor_damping and drum.bearing_damping (s/m), and the "
                              "slowest impact speed honoured is hold.restitution_min_speed; "
                              "delete the key",
    "drum.bearing_restitution": "the journal's memoryless damping is now given directly as "
                                "drum.bearing_damping (s/m; 11.25 is the former 0.5 at "
                                "0.05 m/s); delete the key",
}


def _build_group(cls: type, section: str, values: Any) -> Any:
    if not isinstance(values, dict):
        raise ConfigError(section, f"expected a mapping of {cls.__name__} fields, got "
                                   f"{type(values).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    for key in values:
        if f"{section}.{key}" in REMOVED_KEYS:
            raise ConfigError(f"{section}.{key}", "was removed: "
                                                  + REMOVED_KEYS[f"{section}.{key}"])
        if key not in names:
            raise ConfigError(f"{section}.{key}", "unknown key; allowed keys: "
                              + ", ".join(sorted(names)))
    return cls(**values)


def config_from_dict(data: dict) -> CraneConfig:
    """Validate a nested mapping (as read from YAML) and build a :class:`CraneConfig`."""
    if not isinstance(data, dict):
        raise ConfigError("<root>", f"expected a mapping of sections, got {type(data).__name__}")
    allowed = {"name", *GROUPS}
    for key in data:
        if key not in allowed:
            raise ConfigError(str(key), "unknown section; allowed: " + ", ".join(sorted(allowed)))
    name = data.get("name", "custom")
    if not isinstance(name, str):
        raise ConfigError("name", f"expected a string, got {name!r}")
    groups = {k: _build_group(cls, k, data.get(k, {})) for k, cls in GROUPS.items()}
    return CraneConfig(name=name, **groups)


def to_dict(cfg: CraneConfig) -> dict:
    """The config as a plain nested dict (YAML-ready)."""
    out: dict[str, Any] = {"name": cfg.name}
    for k in GROUPS:
        g = getattr(cfg, k)
        out[k] = {f.name: getattr(g, f.name) for f in dataclasses.fields(g)}
    return out


def parameter_table() -> list[tuple[str, str, str, str, str]]:
    """Rows (key, default, unit, meaning, source) for the docs."""
    rows = []
    for k, cls in GROUPS.items():
        for f in dataclasses.fields(cls):
            rows.append((f"{k}.{f.name}", str(f.default), f.metadata["unit"], f.metadata["doc"],
                         f.metadata["source"]))
    return rows
