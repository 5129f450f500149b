"""The default distribution of lifts (scenarios) that the environments draw at reset.

The cargo masses follow the paper's measured distribution of container masses at the terminal:
67 % of the containers weigh 25-32 t, 15 % less than 4 t (here 2-4 t) and the rest 4-25 t.
The other fields are drawn uniformly:

==================  ==========================================  =====
field               distribution                                unit
==================  ==========================================  =====
cargo_mass          mixture: 67 % U(25 000, 32 000), 15 %       kg
                    U(2 000, 4 000), 18 % U(4 000, 25 000)
gap_x, gap_y        U(0.010, 0.050) each, independent           m
com_offset          (U(-0.15, 0.15), U(-0.05, 0.05), 0)         m
ship_amplitude      (U(0, 0.02), U(0, 0.02), 0)                 m
ship_frequency      (U(0.2, 0.4), U(0.2, 0.4), 0.3)             Hz
ship_phase          (U(-pi, pi), U(-pi, pi), 0)                 rad
initial_offset      (0.5 gap_x U(-1, 1), 0.5 gap_y U(-1, 1))    m
initial_slack       0                                           m
==================  ==========================================  =====

All draws of one scenario come from one call ``rng.random(14)`` in the order of the table, so a
scenario is a pure function of the generator's state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crane_env.scenario import Scenario


@dataclass(frozen=True)
class ScenarioDistribution:
    """A distribution of :class:`~crane_env.scenario.Scenario` (defaults: the paper's terminal).

    Ranges are ``(low, high)`` tuples of uniform distributions in SI units.
    """

    heavy_fraction: float = 0.67
    heavy_mass: tuple[float, float] = (25000.0, 32000.0)
    light_fraction: float = 0.15
    light_mass: tuple[float, float] = (2000.0, 4000.0)
    medium_mass: tuple[float, float] = (4000.0, 25000.0)
    gap: tuple[float, float] = (0.010, 0.050)
    com_x: float = 0.15
    com_y: float = 0.05
    ship_amplitude: tuple[float, float] = (0.0, 0.02)
    ship_frequency: tuple[float, float] = (0.2, 0.4)
    initial_offset_fraction: float = 0.5

    def __post_init__(self):
        if not (0.0 <= self.heavy_fraction and 0.0 <= self.light_fraction
                and self.heavy_fraction + self.light_fraction <= 1.0):
            raise ValueError("heavy_fraction and light_fraction must be >= 0 and sum to <= 1, got "
                             f"{self.heavy_fraction} and {self.light_fraction}")
        if not 0.0 <= self.initial_offset_fraction <= 1.0:
            raise ValueError("initial_offset_fraction must lie in [0, 1], got "
                             f"{self.initial_offset_fraction}")

    def sample(self, rng: np.random.Generator) -> Scenario:
        """Draw one scenario with ``rng`` (14 uniform numbers, in the order of the table)."""
        u = rng.random(14)

        def lerp(rng_: tuple[float, float], x: float) -> float:
            return float(rng_[0] + (rng_[1] - rng_[0]) * x)

        if u[0] < self.heavy_fraction:
            mass = lerp(self.heavy_mass, u[1])
        elif u[0] < self.heavy_fraction + self.light_fraction:
            mass = lerp(self.light_mass, u[1])
        else:
            mass = lerp(self.medium_mass, u[1])
        gap_x, gap_y = lerp(self.gap, u[2]), lerp(self.gap, u[3])
        com = (self.com_x * (2.0 * u[4] - 1.0), self.com_y * (2.0 * u[5] - 1.0), 0.0)
        amp = (lerp(self.ship_amplitude, u[6]), lerp(self.ship_amplitude, u[7]), 0.0)
        freq = (lerp(self.ship_frequency, u[8]), lerp(self.ship_frequency, u[9]), 0.3)
        phase = (math.pi * (2.0 * u[10] - 1.0), math.pi * (2.0 * u[11] - 1.0), 0.0)
        f = self.initial_offset_fraction
        offset = (f * gap_x * (2.0 * u[12] - 1.0), f * gap_y * (2.0 * u[13] - 1.0))
        return Scenario(cargo_mass=mass, gap_x=gap_x, gap_y=gap_y, com_offset=com,
                        ship_amplitude=amp, ship_frequency=freq, ship_phase=phase,
                        initial_offset=offset, initial_slack=0.0)


DEFAULT_DISTRIBUTION = ScenarioDistribution()

__all__ = ["DEFAULT_DISTRIBUTION", "ScenarioDistribution"]
