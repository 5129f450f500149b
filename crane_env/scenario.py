"""What varies from one lift to the next: the cargo, the gap and the ship's motion."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from crane_env.errors import ConfigError
from crane_env.params import check_value, p


def _vec(default: tuple[float, float, float], unit: str, doc: str, lo: float, hi: float):
    return field(default=default, metadata=dict(unit=unit, doc=doc, source="scenario", lo=lo,
                                                hi=hi, lo_open=False, hi_open=False, n=3))


#: the axes :meth:`Scenario.mirrored` reflects
MIRROR_AXES = ("x", "y")


@dataclass(frozen=True)
class Scenario:
    """One lift. SI units; the defaults are the paper's reference case (28 t, 10 mm, 0.30 Hz).

    Parameters
    ----------
    cargo_mass : float
        Gross container mass (kg), 500-60 000 (the paper measured 2-32 t).
    gap_x, gap_y : float
        Clearance between the container and the cell wall on each side (m), 1-100 mm.
    com_offset : (float, float, float)
        Centre of mass of container + spreader relative to the container's geometric centre, in
        the container frame (m). The paper's case has x_C = 0.09 m.
    ship_amplitude : (float, float, float)
        Amplitude of the hold's oscillation along X, Y, Z (m), eq. 66.
    ship_frequency : (float, float, float)
        Its frequency per axis (Hz).
    ship_phase : (float, float, float)
        Its phase per axis (rad): ``q_s = A sin(2 pi f t + phase)``.
    initial_offset : (float, float)
        Container centre relative to the cell centre at rest, X and Y (m); must lie within the gap.
    initial_slack : float
        Rope slack at the start (m of hook travel before the falls take load); 0 means taut.
    """

    cargo_mass: float = p(28000.0, "kg", "gross container mass", "scenario", 500.0, 60000.0)
    gap_x: float = p(0.010, "m", "clearance per side along X", "scenario", 0.001, 0.1)
    gap_y: float = p(0.010, "m", "clearance per side along Y", "scenario", 0.001, 0.1)
    com_offset: tuple[float, float, float] = _vec((0.09, 0.0, 0.0), "m", "centre-of-mass offset "
                                                  "in the container frame", -0.8, 0.8)
    ship_amplitude: tuple[float, float, float] = _vec((0.01, 0.01, 0.0), "m", "ship oscillation "
                                                      "amplitude per axis", 0.0, 0.5)
    ship_frequency: tuple[float, float, float] = _vec((0.30, 0.30, 0.30), "Hz", "ship oscillation "
                                                      "frequency per axis", 0.0, 2.0)
    ship_phase: tuple[float, float, float] = _vec((0.0, 0.0, 0.0), "rad", "ship oscillation phase"
                                                  " per axis", -100.0, 100.0)
    initial_offset: tuple[float, float] = field(default=(0.0, 0.0), metadata=dict(
        unit="m", doc="initial container offset in the cell", source="scenario", lo=-0.1,
        hi=0.1, lo_open=False, hi_open=False, n=2))
    initial_slack: float = p(0.0, "m", "rope slack at the start", "scenario", 0.0, 2.0)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            key = f"scenario.{f.name}"
            v = getattr(self, f.name)
            n = f.metadata.get("n")
            if n is None:
                object.__setattr__(self, f.name, check_value(key, v, f.metadata))
                continue
            try:
                items = tuple(v)
            except TypeError:
                raise ConfigError(key, f"expected {n} numbers in {f.metadata['unit']}, got "
                                       f"{v!r}") from None
            if len(items) != n:
                raise ConfigError(key, f"expected {n} numbers in {f.metadata['unit']}, got "
                                       f"{len(items)}: {v!r}")
            vals = tuple(check_value(f"{key}[{i}]", x, f.metadata) for i, x in enumerate(items))
            object.__setattr__(self, f.name, vals)
        if abs(self.initial_offset[0]) > self.gap_x:
            raise ConfigError("scenario.initial_offset[0]", f"{self.initial_offset[0]:g} m must "
                              f"lie within the gap: [-{self.gap_x:g}, {self.gap_x:g}] m")
        if abs(self.initial_offset[1]) > self.gap_y:
            raise ConfigError("scenario.initial_offset[1]", f"{self.initial_offset[1]:g} m must "
                              f"lie within the gap: [-{self.gap_y:g}, {self.gap_y:g}] m")

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def mirrored(self, axis: str) -> Scenario:
        """This lift reflected in the plane ``axis = 0`` (``"x"`` or ``"y"``): the centre of
        mass and the initial offset negated along ``axis``, the ship's phase along it moved
        by pi (``A sin(wt + phase +- pi) = -A sin(wt + phase)``). The crane is symmetric about
        both planes when its ropes' attachments are (``container.attach_x_left ==
        attach_x_right``, the default), so the mirrored lift runs as the mirror image of this
        one, its observations mapped by :func:`crane_env.envs.spec.mirror_observations`
        (tests/test_mirror_symmetry.py)."""
        if axis not in MIRROR_AXES:
            raise ValueError(f"mirror axis must be one of {', '.join(map(repr, MIRROR_AXES))}, "
                             f"got {axis!r}")
        k = MIRROR_AXES.index(axis)
        com, off, phase = list(self.com_offset), list(self.initial_offset), list(self.ship_phase)
        # (+-pi alike; the side that keeps the phase within its bounds)
        com[k], off[k] = -com[k], -off[k]
        phase[k] += math.pi if phase[k] <= 0.0 else -math.pi
        return dataclasses.replace(self, com_offset=tuple(com), initial_offset=tuple(off),
                                   ship_phase=tuple(phase))

    def to_dict(self) -> dict:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        names = {f.name for f in dataclasses.fields(cls)}
        for k in data:
            if k not in names:
                raise ConfigError(f"scenario.{k}", "unknown key; allowed keys: "
                                  + ", ".join(sorted(names)))
        return cls(**data)

    @property
    def ship_omega(self) -> tuple[float, float, float]:
        """Angular frequency per axis (rad/s)."""
        return tuple(2.0 * math.pi * f for f in self.ship_frequency)


def shift_load(scenario: Scenario, *, com_shift: float = 0.0, direction: float = 0.0,
               mass_factor: float = 1.0) -> Scenario:
    """``scenario`` with its centre of mass moved by ``com_shift`` m in the horizontal
    ``direction`` (rad from +X) and its cargo mass multiplied by ``mass_factor``."""
    if not (math.isfinite(com_shift) and com_shift >= 0.0):
        raise ValueError(f"com_shift must be a distance >= 0 (m), got {com_shift!r}")
    if not (math.isfinite(mass_factor) and mass_factor > 0.0):
        raise ValueError(f"mass_factor must be > 0, got {mass_factor!r}")
    cx, cy, cz = scenario.com_offset
    return dataclasses.replace(
        scenario, cargo_mass=scenario.cargo_mass * mass_factor,
        com_offset=(cx + com_shift * math.cos(direction), cy + com_shift * math.sin(direction),
                    cz))
