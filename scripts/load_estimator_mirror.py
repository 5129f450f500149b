"""How far the lift-off load estimator is from the crane's mirror symmetry, and what the mean
over a lift's four mirror images (``LiftoffLoadEstimator.estimate_batch(..., symmetric=True)``)
gains.

    python scripts/load_estimator_mirror.py --out docs/agents_v1/friction/liftoff_estimator/mirror.md

simulates ``--n`` lifts as the estimator's own validation does (seeds ``--seed + i``, by
default its validation seeds; flown by the base profile of its fit with its random smooth
corrections) and writes, per fitted step, the errors of the plain and of the symmetric
estimate (centre of mass X / Y RMSE, share within 2 mm, mass RMSE) and how far the plain
estimates of a lift and of its images are apart (the largest horizontal distance between
the lift's estimate and an image's estimate reflected back; median and 95th percentile over
the lifts). The table is written atomically; an existing ``--out`` is kept. It then prints
what one call of each costs (on every lift, and on one lift, at the last fitted step).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.fit_load_estimator import errors, traces  # noqa: E402


def apart(est, obs: np.ndarray) -> np.ndarray:
    """Per lift, the largest horizontal distance (m) between the plain estimate and the plain
    estimates of its three mirror images, reflected back."""
    from baselines.load_estimator import reflection
    from crane_env.envs import spec as S

    base = est.estimate_batch(obs)
    out = np.zeros(len(obs))
    for m in S.MIRRORS:
        back = est.estimate_batch(S.mirror_observations(obs, m)) * reflection(m)
        out = np.maximum(out, np.hypot(*(base - back)[:, 1:].T))
    return out


def table(est, obs: np.ndarray, truth: np.ndarray, period: float) -> str:
    lines = ["| time (s) | com x / y RMSE (mm), plain | symmetric | within 2 mm, plain | "
             "symmetric | mass RMSE, plain | symmetric | images apart, median (mm) | "
             "95th percentile (mm) |", "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for k in est.steps:
        o = obs[:, :k + 1].astype(np.float64)
        p = errors(est.estimate_batch(o), truth)
        s = errors(est.estimate_batch(o, symmetric=True), truth)
        d = apart(est, o)
        lines.append(f"| {k * period:.1f} | {p[0] * 1e3:.2f} / {p[1] * 1e3:.2f} | "
                     f"{s[0] * 1e3:.2f} / {s[1] * 1e3:.2f} | {100 * p[2]:.1f} % | "
                     f"{100 * s[2]:.1f} % | {100 * p[3]:.2f} % | {100 * s[3]:.2f} % | "
                     f"{np.median(d) * 1e3:.2f} | {np.quantile(d, 0.95) * 1e3:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--estimator", default="default", help="'default' or an .npz path")
    ap.add_argument("--n", type=int, default=3000, help="lifts (at least 10)")
    ap.add_argument("--seed", type=int, default=None,
                    help="first seed (default: the estimator's validation seed)")
    args = ap.parse_args(argv)
    if args.out.exists():
        print(f"load_estimator_mirror: {args.out} exists; choose another --out",
              file=sys.stderr)
        return 2
    if args.n < 10:
        print(f"load_estimator_mirror: --n must be at least 10, got {args.n}", file=sys.stderr)
        return 2
    from baselines.load_estimator import load
    from crane_env.io import atomic_write_text

    est = load(args.estimator)
    meta = est.meta
    seed = int(meta["val_seed"]) if args.seed is None else args.seed
    fly = argparse.Namespace(base=str(meta["base"]), jitter=float(meta["jitter"]),
                             preset="friction")
    obs, truth = traces(args.n, seed, est.steps[-1], fly)
    period = float(meta["control_period"])
    text = (f"{len(obs)} lifts (seeds {seed} + i), flown by {fly.base} with the fit's random "
            f"corrections (jitter {fly.jitter:g}); the estimator {est.path.name} "
            f"(sha256 {est.sha256[:12]}).\n\n"
            f"$ python scripts/load_estimator_mirror.py "
            f"{' '.join(argv if argv is not None else sys.argv[1:])}\n\n"
            + table(est, obs, truth, period))
    atomic_write_text(args.out, text)
    print(text, end="")
    # what the mean costs: one call on every lift, and on one, at the last step (best of 5)
    k = est.steps[-1]
    for label, o in (("every lift", obs[:, :k + 1]), ("one lift", obs[:1, :k + 1])):
        cost = []
        for symmetric in (False, True):
            best = np.inf
            for _ in range(5):
                t0 = time.perf_counter()
                est.estimate_batch(o, symmetric)
                best = min(best, time.perf_counter() - t0)
            cost.append(best)
        print(f"estimate at {k * period:.1f} s on {label} ({len(o)}): plain "
              f"{cost[0] * 1e3:.3f} ms, symmetric {cost[1] * 1e3:.3f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
