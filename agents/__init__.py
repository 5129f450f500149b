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
#: the shipped training configurations (package data of crane_env: ``configs/agents`` in the
#: repository is ``crane_env/configs/agents``)
CONFIG_DIR = Path(__file__).resolve().parent.parent / "crane_env" / "configs" / "agents"
ALGOS = ("ppo", "sac", "td3")



def _load_saved_agent(path, **options):
    """baselines' policy loader for saved SB3 agents (imports SB3 only when it is one) and
    distilled planners (:mod:`agents.distill`), gated (:mod:`agents.gate`) or with a fitted
    advantage (:mod:`agents.advantage`)."""
    from agents.advantage import AdvantageStudent
    from agents.distill import DistilledPolicy
    from agents.gate import GatedStudent
    from agents.policy import load_saved_agent, looks_like_agent

    # (before DistilledPolicy: each holds a student's files)
    if GatedStudent.looks_like(path):
        return GatedStudent.load(path)
    if AdvantageStudent.looks_like(path):
        return AdvantageStudent.load(path)
    if DistilledPolicy.looks_like(path):
        return DistilledPolicy.load(path)
    if not looks_like_agent(path):
        return None
    return load_saved_agent(path, **options)


def _register() -> None:
    try:
        from baselines.base import register_policy_loader
    except ImportError:  # baselines not installed: agents still train and evaluate themselves
        return
    register_policy_loader(_load_saved_agent)


_register()

__all__ = ["ALGOS", "CONFIG_DIR", "TRAINED_DIR"]
