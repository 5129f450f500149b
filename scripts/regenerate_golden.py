"""Regenerate the golden rollout of CraneLift-v0 checked by tests/test_reproducibility.py.

Run only when the env's behaviour changes on purpose, and bump the env version with it:

    .venv/bin/python scripts/regenerate_golden.py
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401  (registers CraneLift-v0)

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "golden" / "cranelift_v0.npz"
SEED = 123
STEPS = 120


def rollout(seed: int = SEED, steps: int = STEPS) -> dict[str, np.ndarray]:
    """A seeded episode with seeded random actions (hoisting bias): observations, rewards,
    and the cumulative friction and motor energies."""
    env = gym.make("CraneLift-v0")
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    out = {"obs": [obs], "reward": [], "friction": [], "motor": []}
    for _ in range(steps):
        action = np.clip(rng.normal(0.6, 0.5, size=1), -1, 1).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        out["obs"].append(obs)
        out["reward"].append(reward)
        out["friction"].append(info["wall_friction_energy"])
        out["motor"].append(info["motor_energy"])
        if terminated or truncated:
            break
    env.close()
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


if __name__ == "__main__":
    data = rollout()
    from crane_env.io import atomic_path

    with atomic_path(GOLDEN) as tmp:
        np.savez(tmp, seed=SEED, **data)
    print(f"wrote {GOLDEN}: {len(data['reward'])} steps, return {data['reward'].sum():.4f}")
