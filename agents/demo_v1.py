"""The ``crane-env demo`` section of CraneLift-v1: the best fixed profile, the committed v1
agents and the oracle planner on one held-out lift, side by side in one rerun recording."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: the committed v1 agents (run directories under agents/trained/: SB3 runs and, for the
#: friction preset, the distilled residual student of the planner and the advantage student
#: on it, the best agent there)
V1_AGENTS = ("ppo_v1_friction", "dagger_v1_friction", "advantage_v1_friction", "ppo_v1_smooth")
TRAINED = Path(__file__).with_name("trained")


def _replay(actions: np.ndarray):
    """A policy that replays ``actions`` step by step (the planner's, open loop: the env is
    deterministic, so the replay is the planner's own lift)."""
    state = {"k": 0}

    def act(obs):
        k = state["k"]
        state["k"] = k + 1
        return np.array([actions[min(k, len(actions) - 1)]], dtype=np.float32)

    return act


def _with_spec(env, pol):
    """``obs -> action`` of a HoistPolicy on a v1 env (its observation spec set at the first
    call, after the env's reset)."""
    pol.reset(1)
    done = {"spec": False}

    def act(obs):
        if not done["spec"] and hasattr(pol, "set_observation_spec"):
            pol.set_observation_spec(env.unwrapped.observation_spec())
            done["spec"] = True
        return np.asarray(pol.act(obs[None, :]), dtype=np.float32).reshape(1)

    return act


def comparison(out: Path, preset: str = "friction", lift: int = 0) -> tuple[list, Path | None]:
    """Episodes of the best fixed v1 profile, the committed agents and the planner on held-out
    lift ``lift``; returns (rows, recording path or None without rerun)."""
    from agents.envs import heldout_scenarios
    from baselines.base import as_policy
    from baselines.planner import Planner, plan_lift
    from crane_env.recording import make_env, run_env_episode

    sc = heldout_scenarios(lift + 1)[lift]
    kw = {"reward_preset": preset}
    entries = [(f"tuned_v1_{preset}", as_policy(f"tuned_v1_{preset}"))]
    from agents.distill import DistilledPolicy

    for name in V1_AGENTS:
        run = TRAINED / name
        if name.endswith(preset) and ((run / "model.zip").exists()
                                      or DistilledPolicy.looks_like(run)):
            entries.append((name, as_policy(str(run))))
    episodes, rows = {}, []
    for name, pol in entries:
        env = make_env("CraneLift-v1", **kw)
        try:
            episodes[name] = run_env_episode(env, _with_spec(env, pol), seed=0,
                                             options={"scenario": sc})
        finally:
            env.close()
    plan = plan_lift(sc, Planner(base=f"tuned_v1_{preset}", sigma=0.15), env_kwargs=kw)
    env = make_env("CraneLift-v1", **kw)
    try:
        episodes["planner_oracle"] = run_env_episode(env, _replay(plan["actions"]), seed=0,
                                                     options={"scenario": sc})
    finally:
        env.close()
    for name, ep in episodes.items():
        info = ep.infos[-1]
        rows.append((name, bool(info["is_success"]), info["ep_lift_time"],
                     info["ep_fc_energy"] / 1e3, info["ep_peak_motor_power"] / 1e3))
    path = None
    try:
        from crane_env.recording import record_trajectories

        path = record_trajectories(episodes, out / f"v1_{preset}_comparison.rrd")
    except ImportError:
        pass
    return rows, path


def demo_section(out: Path) -> None:
    from baselines.tuning_v1 import TUNED_V1_PATH

    if not TUNED_V1_PATH.exists():
        return
    print("CraneLift-v1 (friction preset), held-out lift 0: the best fixed profile, the "
          "committed v1 agents and the oracle planner")
    rows, path = comparison(Path(out))
    print(f"  {'policy':<22} {'lift time (s)':>13} {'F+C (kJ)':>9} {'peak 1 ms (kW)':>15}")
    for name, ok, t, fc, pk in rows:
        print(f"  {name:<22} {t if ok else float('nan'):>13.2f} {fc:>9.3f} {pk:>15.1f}")
    print("  one lift is anecdote: the paired comparison on 256 held-out lifts is in "
          "docs/agents.md")
    if path is not None:
        print(f"  rerun recording of them all: {path}\n  open it with: crane-env view {path}\n")


__all__ = ["V1_AGENTS", "comparison", "demo_section"]
