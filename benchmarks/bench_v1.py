"""CraneLift-v1 against CraneLift-v0: env steps per second, measured side by side.

    .venv/bin/python benchmarks/bench_v1.py [--steps 3000] [--rounds 3]

Each round runs v0 and v1 back to back (single env through ``gymnasium.make``, and the native
vector env at N = 16 and 256) with a full-speed action, restarting episodes as they end; the
ratio v1 / v0 is taken within each round, so the machine's load cancels as far as it can, and
the round with the median ratio is printed. Also times ``render()`` of v0 and v1 (ms per rgb_array frame).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import crane_env  # noqa: F401


def single(env_id: str, steps: int) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    a = np.array([1.0], dtype=np.float32)
    for _ in range(50):  # warm
        env.step(a)
    env.reset(seed=1)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector(env_id: str, n: int, steps: int) -> float:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    a = np.ones((n, 1), dtype=np.float32)
    for _ in range(5):
        env.step(a)
    k = max(1, steps // n)
    t0 = time.perf_counter()
    for _ in range(k):
        env.step(a)
    return k * n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    cases = [("single env", lambda e: single(e, args.steps)),
             ("vector env N=16", lambda e: vector(e, 16, 4 * args.steps)),
             ("vector env N=256", lambda e: vector(e, 256, 8 * args.steps))]
    print(f"{'case':<18} {'v0 steps/s':>12} {'v1 steps/s':>12} {'v1/v0 (median)':>16} "
          f"{'v1/v0 range':>14}")
    for label, fn in cases:
        runs = []
        for _ in range(args.rounds):
            r0 = fn("CraneLift-v0")
            r1 = fn("CraneLift-v1")
            runs.append((r1 / r0, r0, r1))
        runs.sort()
        ratio, r0, r1 = runs[len(runs) // 2]
        print(f"{label:<18} {r0:>12.0f} {r1:>12.0f} {ratio:>16.3f} "
              f"{runs[0][0]:>6.2f}-{runs[-1][0]:<6.2f}")
    for env_id in ("CraneLift-v0", "CraneLift-v1"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        env.render()
        t0 = time.perf_counter()
        for _ in range(50):
            env.render()
        print(f"{env_id} render rgb_array: {(time.perf_counter() - t0) / 50 * 1e3:.2f} ms "
              "per frame")


if __name__ == "__main__":
    main()
