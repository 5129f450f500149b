"""How far a lift's wall friction and contact energy moves under perturbations no policy sees.

Runs the best fixed profile of the preset on the first N held-out lifts of CraneLift-v1, each
lift as K copies perturbed by ``baselines.sensitivity.perturbed_runs`` (copy 0 as it is):
the centre of mass moved by --com m, the mass scaled by 1 +- --mass, the speed reference
jittered by --speed (fractions of full speed, knots 1 s apart). Lift i's perturbations are
seeded with i.

    .venv/bin/python scripts/fc_sensitivity.py --n 64 --out docs/agents_v1/friction/sensitivity

Writes OUT/lifts.{csv,md} (per lift and perturbation: the unperturbed F+C and the perturbed
copies' minimum, 10th percentile, median, 90th percentile and maximum, in kJ) and
OUT/summary.{csv,md} (per perturbation, over the lifts: the mean F+C unperturbed, of the
medians and of the minima, with the latter two relative to the first; the median relative
spread p90 - p10; the lifts that spread by more than 10 %). An existing OUT is refused unless
--force. About 2 s of CPU per lift and perturbation at K = 32.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from baselines.evaluate import write_table
from baselines.scenario_sets import get_scenario_set
from baselines.sensitivity import perturbed_runs
from crane_env.io import atomic_dir

#: a lift "spreads" when its perturbed copies' p90 - p10 exceeds this fraction of its F+C
SPREAD = 0.10


def lift_rows(policy: str, scenarios, kinds: dict[str, float], k: int, preset: str
              ) -> list[dict]:
    """One row per lift and perturbation kind (see the module docstring)."""
    rows = []
    for i, sc in enumerate(scenarios):
        for kind, size in kinds.items():
            runs = perturbed_runs(policy, sc, kind=kind, size=size, k=k, seed=i,
                                  env_kwargs={"reward_preset": preset})
            fc = np.array([r["fc_energy"] for r in runs])
            q = np.percentile(fc[1:], [0, 10, 50, 90, 100])
            rows.append({"lift": i, "cargo_mass_t": sc.cargo_mass / 1e3,
                         "gap_x_mm": sc.gap_x * 1e3, "gap_y_mm": sc.gap_y * 1e3,
                         "perturbation": kind, "size": size,
                         "lost": sum(not r["success"] for r in runs),
                         "fc_nominal": fc[0], "fc_min": q[0], "fc_p10": q[1],
                         "fc_median": q[2], "fc_p90": q[3], "fc_max": q[4]})
    return rows


def summary_rows(rows: list[dict]) -> list[dict]:
    """Per perturbation kind, over the lifts (see the module docstring)."""
    out = []
    for kind in dict.fromkeys(r["perturbation"] for r in rows):
        rs = [r for r in rows if r["perturbation"] == kind]
        nominal = np.mean([r["fc_nominal"] for r in rs])
        median = np.mean([r["fc_median"] for r in rs])
        best = np.mean([r["fc_min"] for r in rs])
        spread = [(r["fc_p90"] - r["fc_p10"]) / r["fc_nominal"] for r in rs
                  if r["fc_nominal"] > 0]
        out.append({"perturbation": kind, "size": rs[0]["size"], "lifts": len(rs),
                    "lost": sum(r["lost"] for r in rs),
                    "fc_nominal": nominal, "fc_median": median,
                    "median_relative": median / nominal - 1.0,
                    "fc_best_of_k": best, "best_relative": best / nominal - 1.0,
                    "median_spread": float(np.median(spread)) if spread else float("nan"),
                    "lifts_spreading": sum(s > SPREAD for s in spread)})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--n", type=int, default=64, help="held-out lifts (the first N)")
    ap.add_argument("--k", type=int, default=32, help="copies per lift (copy 0 unperturbed)")
    ap.add_argument("--com", type=float, default=0.002, help="centre-of-mass shift (m)")
    ap.add_argument("--mass", type=float, default=0.003, help="relative mass change")
    ap.add_argument("--speed", type=float, default=0.01,
                    help="speed jitter (fraction of full speed)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)
    kinds = {"com": args.com, "mass": args.mass, "speed": args.speed}
    bad = [f"--{n} {v}" for n, v in kinds.items() if not v > 0]
    if bad or args.n < 1 or not 2 <= args.k <= 64:
        print(f"fc_sensitivity: --com, --mass, --speed must be > 0 (got {', '.join(bad) or 'ok'}),"
              f" --n >= 1 (got {args.n}), 2 <= --k <= 64 (got {args.k})", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.iterdir()) and not args.force:
        print(f"fc_sensitivity: {args.out} is not empty; --force replaces it", file=sys.stderr)
        return 2
    policy = f"tuned_v1_{args.preset}"
    rows = lift_rows(policy, get_scenario_set("heldout", args.n), kinds, args.k, args.preset)
    pre = (f"CraneLift-v1, `{args.preset}` preset, `{policy}` on the first {args.n} held-out "
           f"lifts (seed 10 000 + i), each as {args.k} copies (copy 0 unperturbed); F+C in kJ. "
           f"Command: `python scripts/fc_sensitivity.py --preset {args.preset} --n {args.n} "
           f"--k {args.k} --com {args.com} --mass {args.mass} --speed {args.speed} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "lifts", preamble=pre)
        write_table(summary_rows(rows), tmp / "summary", preamble=pre)
    print((args.out / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
