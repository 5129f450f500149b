"""Control steps per second of CraneLift-v0: the single env (through ``gymnasium.make``), the
natively batched vector env at 1, 16 and 256 envs, and the SB3 VecEnv.

Each figure is the median over ``--repeats`` timed runs of ``--steps`` control steps (0.1 s of
simulated time each, the default fast fidelity) after a warm-up; the vector figures count
sub-environment steps (num_envs x vector steps). Actions are uniform random in [-1, 1]; episodes
reset as they end (``TimeLimit`` / autoreset), so resets are included.

Usage: ``python benchmarks/bench_env.py [--steps 2000] [--repeats 5] [--fidelity fast|full]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numpy as np

from crane_env.envs import ENV_ID, register_envs


def bench_single(steps: int, repeats: int, kwargs: dict) -> float:
    env = gym.make(ENV_ID, **kwargs)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, (steps, 1)).astype(np.float32)

    def run(n):
        for k in range(n):
            _, _, term, trunc, _ = env.step(actions[k])
            if term or trunc:
                env.reset()

    run(min(steps, 200))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(steps)
        rates.append(steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench_vector(num_envs: int, steps: int, repeats: int, kwargs: dict) -> float:
    envs = gym.make_vec(ENV_ID, num_envs=num_envs, **kwargs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    n = max(10, steps // num_envs)
    actions = rng.uniform(-1, 1, (n, num_envs, 1)).astype(np.float32)

    def run(m):
        for k in range(m):
            envs.step(actions[k])

    run(min(n, 20))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(n)
        rates.append(n * num_envs / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench_sb3(num_envs: int, steps: int, repeats: int, kwargs: dict) -> float:
    from crane_env.envs.sb3 import CraneLiftSB3VecEnv

    venv = CraneLiftSB3VecEnv(num_envs=num_envs, seed=0, **kwargs)
    venv.reset()
    rng = np.random.default_rng(0)
    n = max(10, steps // num_envs)
    actions = rng.uniform(-1, 1, (n, num_envs, 1)).astype(np.float32)

    def run(m):
        for k in range(m):
            venv.step(actions[k])

    run(min(n, 20))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(n)
        rates.append(n * num_envs / (time.perf_counter() - t0))
    return statistics.median(rates)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=2000, help="control steps per timed run")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fidelity", choices=("fast", "full"), default="fast")
    args = ap.parse_args()
    register_envs()
    kwargs = {"fidelity": args.fidelity}
    print(f"CraneLift-v0, fidelity={args.fidelity}, control period 0.1 s, {os.cpu_count()} CPUs;"
          f" median of {args.repeats} runs of ~{args.steps} steps")
    rate = bench_single(args.steps, args.repeats, kwargs)
    print(f"  single env (gymnasium.make)       {rate:10.0f} steps/s")
    for n in (1, 16, 256):
        rate = bench_vector(n, args.steps, args.repeats, kwargs)
        print(f"  vector env, {n:4d} envs             {rate:10.0f} steps/s")
    for n in (16, 256):
        rate = bench_sb3(n, args.steps, args.repeats, kwargs)
        print(f"  SB3 VecEnv, {n:4d} envs             {rate:10.0f} steps/s")


if __name__ == "__main__":
    main()
