"""Speed reference and wall-friction power of the committed agents beside the tuned baseline on
a few held-out lifts: what the agent does differently (docs/agents/profiles.png).

    .venv/bin/python scripts/agent_profiles.py [--n 3] [--out docs/agents/profiles.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers CraneLift-v0)
from agents.demo import committed_agents
from agents.envs import heldout_scenarios
from agents.policy import SB3Policy
from baselines.profiles import make_baseline


def episode(policy, scenario) -> dict[str, np.ndarray]:
    """One lift in the single env: time, applied speed reference, friction power, F+C."""
    env = gym.make("CraneLift-v0")
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    policy.reset(1)
    rows = []
    done = False
    while not done:
        a = np.asarray(policy.act(obs[None, :]), dtype=np.float32).reshape(1)
        obs, _, term, trunc, info = env.step(a)
        rows.append((info["time"], float(a[0]), info["friction_power"],
                     info["wall_friction_energy"] + info["wall_contact_energy"]))
        done = term or trunc
    env.close()
    t, a, p, e = (np.array(c) for c in zip(*rows, strict=True))
    return {"t": t, "action": a, "friction_power": p, "energy": e}


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/agents/profiles.png"))
    args = ap.parse_args(argv)
    policies = [("tuned", make_baseline("tuned"))]
    policies += [(f"{SB3Policy(r).algo} agent", SB3Policy(r)) for r in committed_agents()]
    scs = heldout_scenarios(args.n)
    fig, axes = plt.subplots(2, args.n, figsize=(5 * args.n, 6.5), sharex=True, squeeze=False)
    for j, sc in enumerate(scs):
        for name, pol in policies:
            ep = episode(pol, sc)
            axes[0, j].plot(ep["t"], ep["action"], label=f"{name} ({ep['t'][-1]:.1f} s)")
            axes[1, j].plot(ep["t"], ep["friction_power"] / 1e3,
                            label=f"{name}: F+C {ep['energy'][-1] / 1e3:.2f} kJ")
        axes[0, j].set_title(f"held-out {j}: {sc.cargo_mass / 1e3:.1f} t, gaps "
                             f"{sc.gap_x * 1e3:.0f}/{sc.gap_y * 1e3:.0f} mm", fontsize=9)
        axes[0, j].set_ylabel("speed reference (-)")
        axes[1, j].set_ylabel("wall-friction power (kW)")
        axes[1, j].set_xlabel("time (s)")
        axes[0, j].legend(fontsize=7)
        axes[1, j].legend(fontsize=7)
    fig.tight_layout()
    from crane_env.io import atomic_path

    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
