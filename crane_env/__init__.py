"""crane_env: energy-efficient hoisting control of ship-to-shore cranes.

The crane-cargo-ship model of Bogdevicius et al. (Eksploatacja i Niezawodnosc 2022) as a
numba-compiled physics core, with Gymnasium environments over it.

Public API: :func:`load_config`, :class:`Scenario`, :func:`simulate`, :class:`Trajectory`,
:class:`CraneConfig`, :class:`ConfigError`.
"""

from crane_env._version import __version__
from crane_env.config import load_config
from crane_env.envs import register_envs
from crane_env.errors import ConfigError
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario
from crane_env.simulation import Controller, Measurement, Trajectory, closure_error, simulate

register_envs()

__all__ = ["__version__", "ConfigError", "Controller", "CraneConfig", "Measurement", "Scenario", "Trajectory",
           "closure_error", "load_config", "simulate"]
