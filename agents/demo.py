"""The agents' section of ``crane-env demo``: the committed agents next to the full-speed
baseline (and the tuned baseline, when ``baselines`` has one) on a few held-out lifts."""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

from agents import ALGOS, TRAINED_DIR

DEMO_SCENARIOS = 16


def committed_agents() -> list[Path]:
    """Run directories of the committed agents (``agents/trained/<algo>/model.zip``)."""
    return [TRAINED_DIR / a for a in ALGOS if (TRAINED_DIR / a / "model.zip").exists()]


def demo_section(out: Path) -> None:
    print("Trained agents (Stable-Baselines3) on held-out lifts")
    runs = committed_agents()
    if not runs:
        print("  no committed agents in agents/trained/ (train: crane-env train --algo ppo)\n")
        return
    if importlib.util.find_spec("stable_baselines3") is None:
        print("  stable-baselines3 is not installed (pip install -e '.[rl]')\n")
        return
    from agents.evaluate import FullSpeed, evaluate_policies, format_table
    from agents.policy import SB3Policy

    t0 = time.time()
    policies: list = [FullSpeed()]
    try:
        from baselines.profiles import make_baseline

        policies.append(make_baseline("tuned"))
    except Exception:  # no baselines package or no tuned.json yet
        pass
    for run in runs:
        pol = SB3Policy(run)
        pol.name = f"{pol.algo} agent"
        policies.append(pol)
    res = evaluate_policies(policies, n=DEMO_SCENARIOS)
    for line in format_table(res, reference="full_speed").splitlines():
        print("  " + line)
    print(f"  ({DEMO_SCENARIOS} held-out lifts per policy, {time.time() - t0:.1f} s wall; on so few "
          "lifts the differences are within the per-lift scatter: the 64-lift table and its "
          "analysis are in docs/agents.md)")
    from crane_env.io import atomic_write_text

    atomic_write_text(Path(out) / "agents.md", format_table(res, reference="full_speed") + "\n")
    try:
        path = record_comparison(policies[1:], out / "agents.rrd")
    except ImportError as exc:  # rerun-sdk not installed
        print(f"  recording skipped: {exc}\n")
        return
    print(f"  rerun recording of {', '.join(p.name for p in policies[1:])} on held-out lift 0: "
          f"{path}\n  open it with: crane-env view {path}\n")


def record_comparison(policies: list, path: Path) -> Path:
    """One env episode per policy on the first held-out lift, all in one rerun recording
    (one entity tree per policy)."""
    import numpy as np

    from agents.envs import heldout_scenarios
    from crane_env.recording import make_env, record_trajectories, run_env_episode

    sc = heldout_scenarios(1)[0]
    episodes = {}
    for pol in policies:
        pol.reset(1)
        env = make_env("CraneLift-v0")
        try:
            episodes[str(pol.name).replace(" ", "_")] = run_env_episode(
                env, lambda o, p=pol: np.asarray(p.act(o[None, :]), dtype=np.float32).reshape(1),
                seed=0, options={"scenario": sc})
        finally:
            env.close()
    return record_trajectories(episodes, path)


__all__ = ["committed_agents", "demo_section", "record_comparison"]
