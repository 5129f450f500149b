"""Named sets of lifts for evaluation and tuning.

==========  =====================================================================  ==========
name        content                                                                default n
==========  =====================================================================  ==========
table3      the six cases of the paper's Table 3: (4 t, 10 mm), (8 t, 10 mm),      6
            (24 t, 10 mm), (28 t, 10 mm), (28 t, 30 mm), (28 t, 50 mm) gap per
            side, ship 0.01 m along X at 0.30 Hz (phase 0), centre-of-mass offset
            x_C = 0.09 m; ``phases > 1`` repeats each case at equally spaced
            ship phases
heldout     drawn from ``DEFAULT_DISTRIBUTION``, scenario i with the generator     64
            ``seeding.np_random(10_000 + i)``: never used for tuning or training
train       the same distribution, seeds ``20_000 + i``: the tuning set            48
==========  =====================================================================  ==========

A scenario drawn with seed ``s`` is the one a ``CraneLift-v0`` env draws after
``reset(seed=s)``.
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding

from crane_env.envs.distribution import DEFAULT_DISTRIBUTION, ScenarioDistribution
from crane_env.scenario import Scenario

TABLE3_CASES: tuple[tuple[float, float], ...] = (
    (4000.0, 0.010), (8000.0, 0.010), (24000.0, 0.010), (28000.0, 0.010), (28000.0, 0.030),
    (28000.0, 0.050))
HELDOUT_SEED = 10_000
TRAIN_SEED = 20_000
SETS = ("table3", "heldout", "train")
DEFAULT_SIZES = {"table3": 6, "heldout": 64, "train": 48}


def table3(phases: int = 1) -> list[Scenario]:
    """The six Table 3 cases, each at ``phases`` equally spaced ship phases."""
    out = []
    for mass, gap in TABLE3_CASES:
        for ph in np.linspace(0.0, 2.0 * np.pi, phases, endpoint=False):
            out.append(Scenario(cargo_mass=mass, gap_x=gap, gap_y=gap,
                                ship_amplitude=(0.01, 0.0, 0.0), ship_frequency=(0.3, 0.3, 0.3),
                                ship_phase=(float(ph), 0.0, 0.0)))
    return out


def drawn(n: int, seed: int,
          distribution: ScenarioDistribution = DEFAULT_DISTRIBUTION) -> list[Scenario]:
    """``n`` scenarios, scenario ``i`` drawn with the generator of seed ``seed + i``."""
    return [distribution.sample(seeding.np_random(seed + i)[0]) for i in range(n)]


def get_scenario_set(name: str, n: int | None = None, *, seed: int | None = None,
                     phases: int = 1) -> list[Scenario]:
    """The scenario set ``name`` (``table3``, ``heldout`` or ``train``).

    ``n``: the first ``n`` scenarios (default: the set's size, see the module docstring; the
    drawn sets can be longer). ``seed`` replaces the base seed of a drawn set. ``phases``: ship
    phases per Table 3 case.
    """
    if name == "table3":
        sc = table3(phases)
        return sc if n is None else sc[:n]
    if name in ("heldout", "train"):
        base = (HELDOUT_SEED if name == "heldout" else TRAIN_SEED) if seed is None else seed
        return drawn(DEFAULT_SIZES[name] if n is None else int(n), base)
    raise ValueError(f"unknown scenario set {name!r}; sets: {', '.join(SETS)}")


def describe(sc: Scenario) -> str:
    """A short label: mass, gap and ship amplitude."""
    return (f"{sc.cargo_mass / 1e3:.1f} t, gap {sc.gap_x * 1e3:.0f}/{sc.gap_y * 1e3:.0f} mm, "
            f"ship {sc.ship_amplitude[0] * 1e3:.0f}/{sc.ship_amplitude[1] * 1e3:.0f} mm")


__all__ = ["DEFAULT_SIZES", "HELDOUT_SEED", "SETS", "TABLE3_CASES", "TRAIN_SEED", "describe",
           "drawn", "get_scenario_set", "table3"]
