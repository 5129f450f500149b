"""Soak test: step the vector env for many control steps and report memory (RSS) over time.

    .venv/bin/python scripts/soak.py --steps 1000000 --envs 64

Prints RSS at intervals; exits non-zero if it grows by more than --max-growth-mb after the
warm-up. tests/test_reliability.py runs a short version.
"""

from __future__ import annotations

import argparse
import gc
import resource
import sys
import time

import numpy as np


def rss_mb() -> float:
    """Current resident set size (MB), from /proc (Linux) or the peak as a fallback."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def soak(steps: int, envs: int, reports: int = 10, seed: int = 0, quiet: bool = False):
    """Step ``envs`` sub-envs for ``steps`` control steps in total (random actions, biased to
    hoisting, so episodes end and auto-reset). Returns [(steps done, RSS MB)]."""
    from crane_env.envs.vector import CraneLiftVectorEnv

    env = CraneLiftVectorEnv(num_envs=envs, max_episode_steps=400)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    iters = max(1, steps // envs)
    every = max(1, iters // reports)
    samples = []
    t0 = time.time()
    episodes = 0
    for i in range(1, iters + 1):
        a = np.clip(rng.normal(0.5, 0.6, size=(envs, 1)), -1, 1).astype(np.float32)
        obs, rew, term, trunc, info = env.step(a)
        if not np.isfinite(obs).all():
            raise RuntimeError(f"non-finite observation at iteration {i}")
        episodes += int(term.sum() + trunc.sum())
        if i % every == 0 or i == iters:
            gc.collect()
            samples.append((i * envs, rss_mb()))
            if not quiet:
                rate = i * envs / (time.time() - t0)
                print(f"{i * envs:>10d} steps  {episodes:>7d} episodes  RSS {samples[-1][1]:8.1f}"
                      f" MB  {rate:8.0f} steps/s", flush=True)
    env.close()
    return samples


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--max-growth-mb", type=float, default=20.0)
    args = ap.parse_args(argv)
    samples = soak(args.steps, args.envs)
    base = samples[min(1, len(samples) - 1)][1]  # after the warm-up interval
    growth = max(s[1] for s in samples) - base
    print(f"RSS growth after warm-up: {growth:.1f} MB (limit {args.max_growth_mb} MB)")
    return 0 if growth <= args.max_growth_mb else 1


if __name__ == "__main__":
    sys.exit(main())
