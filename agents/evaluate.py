"""A minimal batched evaluation of hoist policies on a scenario set (one lift per scenario,
all lifts in one SB3 VecEnv), independent of ``baselines`` so the agents can be checked without
it. ``baselines.evaluate`` is the project's full harness; this loop reports the same figures:
success rate, lift time, motor, wall-friction and wall-contact energy."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from agents.envs import heldout_scenarios, make_vec_env


class FullSpeed:
    """The full-speed baseline: speed reference 1.0 at every step."""

    name = "full_speed"

    def reset(self, num_envs: int) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.ones((len(obs), 1), dtype=np.float32)


class ConstantSpeed(FullSpeed):
    def __init__(self, speed: float):
        self.speed = float(speed)
        self.name = f"constant_{speed:g}"

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.full((len(obs), 1), self.speed, dtype=np.float32)


def run_episodes(policy: Any, scenarios: Sequence, env_kwargs: Mapping[str, Any] | None = None,
                 max_steps: int | None = None) -> list[dict]:
    """One episode per scenario; returns each episode's final ``info`` with ``return`` and
    ``steps`` added (the env's own reward weights unless ``env_kwargs`` sets them)."""
    kw = dict(env_kwargs or {})
    kw.pop("num_envs", None)
    n = len(scenarios)
    venv = make_vec_env(n, seed=0, **kw)
    for i, sc in enumerate(scenarios):
        venv._options[i] = {"scenario": sc}
    obs = venv.reset()
    act: Callable = policy.act
    if hasattr(policy, "reset"):
        policy.reset(n)
    done = np.zeros(n, dtype=bool)
    ret = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    final: list[dict | None] = [None] * n
    limit = max_steps or (venv.max_episode_steps or 10_000) + 1
    for _ in range(limit):
        a = np.asarray(act(obs), dtype=np.float32).reshape(n, 1)
        obs, r, d, infos = venv.step(a)
        live = ~done
        ret[live] += r[live]
        steps[live] += 1
        for i in np.flatnonzero(d & live):
            info = dict(infos[i])
            info.pop("terminal_observation", None)
            info["return"] = float(ret[i])
            info["steps"] = int(steps[i])
            final[i] = info
        done |= d
        if done.all():
            break
    venv.close()
    return [f for f in final if f is not None]


def summarize(episodes: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Means over episodes; ``lift_time`` is over successful lifts only."""
    succ = np.array([bool(e["is_success"]) for e in episodes])
    t = np.array([float(e["time"]) for e in episodes])
    fric = np.array([float(e["wall_friction_energy"]) for e in episodes])
    cont = np.array([float(e["wall_contact_energy"]) for e in episodes])
    return {
        "n": len(episodes),
        "success_rate": float(succ.mean()),
        "lift_time": float(t[succ].mean()) if succ.any() else float("nan"),
        "motor_energy": float(np.mean([e["motor_energy"] for e in episodes])),
        "friction_energy": float(fric.mean()),
        "contact_energy": float(cont.mean()),
        "friction_plus_contact": float((fric + cont).mean()),
        "peak_contact_force": float(np.mean([e["contact_force_max"] for e in episodes])),
        "return": float(np.mean([e["return"] for e in episodes])),
    }


def evaluate_policies(policies: Sequence[Any], n: int = 64,
                      env_kwargs: Mapping[str, Any] | None = None) -> dict[str, dict]:
    """:func:`summarize` of each policy on the first ``n`` held-out scenarios."""
    scen = heldout_scenarios(n)
    return {getattr(p, "name", repr(p)): summarize(run_episodes(p, scen, env_kwargs))
            for p in policies}


def format_table(results: Mapping[str, Mapping[str, float]], reference: str | None = None) -> str:
    """A Markdown table of :func:`evaluate_policies` results (changes vs ``reference``)."""
    lines = ["| policy | success | lift time (s) | motor (MJ) | friction (J) | contact (J) | "
             "friction + contact (J) |" + (" vs reference |" if reference else ""),
             "|---|---|---|---|---|---|---|" + ("---|" if reference else "")]
    ref = results.get(reference) if reference else None
    for name, m in results.items():
        row = (f"| {name} | {m['success_rate']:.3f} | {m['lift_time']:.2f} | "
               f"{m['motor_energy'] / 1e6:.3f} | {m['friction_energy']:.0f} | "
               f"{m['contact_energy']:.0f} | {m['friction_plus_contact']:.0f} |")
        if ref:
            dt = 100 * (m["lift_time"] / ref["lift_time"] - 1)
            de = 100 * (m["friction_plus_contact"] / ref["friction_plus_contact"] - 1)
            row += f" time {dt:+.1f} %, friction + contact {de:+.1f} % |"
        lines.append(row)
    return "\n".join(lines)


__all__ = ["ConstantSpeed", "FullSpeed", "evaluate_policies", "format_table", "run_episodes",
           "summarize"]
