"""Handcrafted hoist-profile baselines for ``CraneLift-v0`` and the evaluation harness.

* :mod:`baselines.base`: the :class:`HoistPolicy` interface and its adapters
  (:func:`as_policy`, :func:`as_controller` for :func:`crane_env.simulate`);
* :mod:`baselines.profiles`: the profiles (full speed, linear ramp, trapezoid, S-curve,
  two-phase, wall-aware, tuned);
* :mod:`baselines.tuning`: the tuning of the ``tuned`` profile;
* :mod:`baselines.evaluate`: :func:`evaluate`, :func:`summarize`, :func:`write_table`;
* :mod:`baselines.scenario_sets`: the named scenario sets (``table3``, ``heldout``, ``train``).
"""

from baselines.base import CallablePolicy, HoistPolicy, as_controller, as_policy
from baselines.profiles import BASELINES, FIXED_BASELINES, make_baseline

__all__ = ["BASELINES", "FIXED_BASELINES", "CallablePolicy", "HoistPolicy", "as_controller",
           "as_policy", "make_baseline"]
