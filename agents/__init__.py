"""Stable-Baselines3 agents for ``CraneLift-v0``: training (:mod:`agents.train`), the saved
agent as a hoist policy (:mod:`agents.policy`), a batched evaluation loop
(:mod:`agents.evaluate`), the ``crane-env train`` subcommand (:mod:`agents.cli`) and the demo
section (:mod:`agents.demo`).

Nothing heavy is imported here: SB3 and torch load only when a model is trained or loaded.
"""

from __future__ import annotations

from pathlib import Path

#: the committed agents, one run directory per algorithm
TRAINED_DIR = Path(__file__).resolve().parent / "trained"
#: the shipped training configurations
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "agents"
ALGOS = ("ppo", "sac", "td3")

__all__ = ["ALGOS", "CONFIG_DIR", "TRAINED_DIR"]
