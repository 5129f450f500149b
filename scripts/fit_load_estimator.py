"""Fit the lift-off load estimator (:mod:`baselines.load_estimator`) and print its errors.

    python scripts/fit_load_estimator.py --out baselines/load_estimator.npz --force

simulates ``--n-train`` lifts (scenario ``i`` drawn with seed ``--seed + i``; by default seeds
1 000 000 on, apart from the held-out, train and evaluation sets) and ``--n-val`` validation
lifts (seeds ``--val-seed + i``), flown by ``--base`` with random smooth corrections, fits
one network per control step of ``--steps`` and prints, per step, the validation RMSE of the
centre of mass's X and Y (mm), the share of lifts within 2 mm and the mass's relative RMSE.
The file records the seeds, the setting and these errors; writing is atomic, and an existing
``--out`` is kept unless ``--force``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def parse_steps(text: str) -> list[int]:
    """``"3-15"`` or ``"3,5,8"`` -> control steps."""
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-"))
            steps = list(range(a, b + 1))
        else:
            steps = sorted({int(x) for x in text.split(",")})
    except ValueError:
        raise ValueError(f"--steps must be 'a-b' or a comma-separated list of control steps, "
                         f"got {text!r}") from None
    if not steps or steps[0] < 1:
        raise ValueError(f"--steps must name control steps >= 1, got {text!r}")
    return steps


def traces(n: int, seed: int, steps: int, args, chunk: int = 5000):
    from baselines.load_estimator import lift_traces

    obs, truth = [], []
    for first in range(0, n, chunk):
        o, t = lift_traces(min(chunk, n - first), seed + first, steps, base=args.base,
                           jitter=args.jitter, env_kwargs={"reward_preset": args.preset})
        obs.append(o.astype(np.float32))
        truth.append(t)
    return np.concatenate(obs), np.concatenate(truth)


def errors(est_loads: np.ndarray, truth: np.ndarray) -> tuple[float, float, float, float]:
    """RMSE of com x and y (m), share within 2 mm, relative RMSE of the mass."""
    e = est_loads - truth
    return (float(np.sqrt(np.mean(e[:, 1] ** 2))), float(np.sqrt(np.mean(e[:, 2] ** 2))),
            float(np.mean(np.hypot(e[:, 1], e[:, 2]) < 0.002)),
            float(np.sqrt(np.mean((e[:, 0] / truth[:, 0]) ** 2))))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    ap.add_argument("--n-train", type=int, default=60000)
    ap.add_argument("--n-val", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--val-seed", type=int, default=2_000_000)
    ap.add_argument("--steps", default="3-15", help="control steps with a network (default "
                    "3-15: 0.3-1.5 s at the 0.1 s period)")
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--epochs", type=int, default=60)
    ap.add_argument("--base", default="tuned_v1_friction")
    ap.add_argument("--jitter", type=float, default=0.3)
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: its default)")
    args = ap.parse_args(argv)
    try:
        steps = parse_steps(args.steps)
    except ValueError as e:
        print(f"fit_load_estimator: {e}", file=sys.stderr)
        return 2
    if args.n_train < 100 or args.n_val < 10:
        print("fit_load_estimator: --n-train must be >= 100 and --n-val >= 10",
              file=sys.stderr)
        return 2
    if args.out.exists() and not args.force:
        print(f"fit_load_estimator: {args.out} exists; pass --force to replace it",
              file=sys.stderr)
        return 2
    import torch

    from baselines.load_estimator import LiftoffLoadEstimator, fit_step, save, setting
    from crane_env.envs.lift_v1 import LiftTaskV1

    if args.threads:
        torch.set_num_threads(args.threads)
    t0 = time.perf_counter()
    obs, truth = traces(args.n_train, args.seed, steps[-1], args)
    vobs, vtruth = traces(args.n_val, args.val_seed, steps[-1], args)
    print(f"{len(obs)} training and {len(vobs)} validation lifts simulated in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)
    task = LiftTaskV1(1, parallel=False, reward_preset=args.preset)
    nets = {}
    rows = []
    for k in steps:
        t1 = time.perf_counter()
        nets[k] = fit_step(obs, truth, k, hidden=args.hidden, epochs=args.epochs, seed=k)
        rows.append((k, time.perf_counter() - t1))
        print(f"step {k} fitted in {rows[-1][1]:.0f} s", flush=True)
    meta = {"control_period": task.control_period, "fidelity": str(task.fidelity),
            "params": setting(task), "base": args.base, "jitter": args.jitter,
            "seed": args.seed, "n_train": len(obs), "val_seed": args.val_seed,
            "n_val": len(vobs), "hidden": args.hidden, "epochs": args.epochs,
            "command": " ".join(["python", "scripts/fit_load_estimator.py",
                                 *(argv if argv is not None else sys.argv[1:])])}
    # validation errors per step, stored with the fit
    tmp = args.out.with_name(args.out.name + ".unvalidated.npz")
    save(tmp, nets, meta)
    est = LiftoffLoadEstimator(tmp)
    val = np.array([errors(est.estimate_batch(vobs[:, :k + 1]), vtruth) for k in steps])
    tmp.unlink()
    meta.update({"val_rmse_com_x": val[:, 0], "val_rmse_com_y": val[:, 1],
                 "val_within_2mm": val[:, 2], "val_rmse_mass_rel": val[:, 3]})
    save(args.out, nets, meta)
    print(f"\nvalidation on {len(vobs)} lifts (seeds {args.val_seed} on):")
    print("| time (s) | com x RMSE (mm) | com y RMSE (mm) | within 2 mm | mass RMSE |")
    print("|---:|---:|---:|---:|---:|")
    for k, (ex, ey, w, em) in zip(steps, val, strict=True):
        print(f"| {k * task.control_period:.1f} | {ex * 1e3:.2f} | {ey * 1e3:.2f} | "
              f"{100 * w:.0f} % | {100 * em:.2f} % |")
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s in all)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
