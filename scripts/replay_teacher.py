"""How much of the planner's saving on a lift is tied to that very lift: its recorded speed
references replayed open loop on copies of the lift with its load or its hold changed.

For each lift the planner flew in a DAgger round (``scripts/dagger_planner.py collect``; its
record holds the applied actions), the actions are replayed
(:class:`baselines.sensitivity.ReplayPolicy`, the fixed profile after the sequence ends) on
``k`` copies of the lift, copy 0 as it is (the recorded lift again, to the last digit) and
copies 1..k-1 changed by SIZE (``--kind com``, the default: the centre of mass moved SIZE m
in random directions; ``mass``: the cargo mass scaled by 1 +- SIZE; ``phase``: the ship's
motion shifted in phase by +- SIZE rad per axis; ``gap``: the gaps scaled by 1 +- SIZE; see
:func:`baselines.sensitivity.perturbed_runs`); the fixed profile
flies the same copies. A lift's saving at a size is the mean over its perturbed copies of
replay minus profile, paired over the lifts; ``kept`` is that over the saving of the recorded
lifts.

    python scripts/replay_teacher.py --cache runs/dagger_liftoff --round 0 --count 96 \\
        --sizes 0.0005,0.002 --out docs/agents_v1/friction/dagger_liftoff_more/replay
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

#: what the copies of each kind change, for the table's preamble
CHANGES = {"com": "the load's centre of mass moved by the size (m) in random directions",
           "mass": "the cargo mass scaled by 1 +- the size (random sign)",
           "phase": "the ship's X and Y motion each shifted in phase by +- the size (rad, "
                    "random signs)",
           "gap": "both gaps and the initial offset scaled by 1 +- the size (random sign)"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, required=True)
    ap.add_argument("--round", type=int, default=0,
                    help="a round the planner flew alone (round 0 of a DAgger cache)")
    ap.add_argument("--count", type=int, default=None, help="its first COUNT lifts (all)")
    ap.add_argument("--kind", default="com", choices=("com", "mass", "phase", "gap"),
                    help="what the copies change (default: the centre of mass)")
    ap.add_argument("--sizes", default="0.0005,0.002",
                    help="perturbation sizes: m for com, fractions for mass and gap, rad "
                         "for phase")
    ap.add_argument("--k", type=int, default=8, help="copies per lift, copy 0 unperturbed")
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)

    from agents.distill import planner_round
    from baselines.evaluate import mean_ci, write_table
    from baselines.scenario_sets import get_scenario_set
    from baselines.sensitivity import ReplayPolicy, perturbed_runs
    from crane_env.io import atomic_dir

    try:
        sizes = [float(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        sizes = []
    if not sizes or any(not np.isfinite(s) or s <= 0 for s in sizes) or args.k < 2:
        print(f"replay_teacher: --sizes must be positive sizes (got {args.sizes!r}) and "
              f"--k >= 2 (got {args.k})", file=sys.stderr)
        return 2
    if (args.out / "replay.md").exists() and not args.force:
        print(f"replay_teacher: {args.out} holds a table; --force replaces it", file=sys.stderr)
        return 2
    try:
        files = planner_round(args.cache, args.round, args.count)
    except ValueError as e:
        print(f"replay_teacher: {e}", file=sys.stderr)
        return 2
    recs = []
    for f in files:
        with np.load(f) as z:
            recs.append({k: z[k] for k in ("actions", "fc_energy", "train_index")})
    train = get_scenario_set("train", max(int(r["train_index"]) for r in recs) + 1)
    ref = f"tuned_v1_{args.preset}"
    kw = {"reward_preset": args.preset}
    # (the centre-of-mass table keeps the columns it was first written with)
    size_col = "com_shift_m" if args.kind == "com" else "size"
    table_col, table_scale = (("com_shift_mm", 1000.0) if args.kind == "com"
                              else (f"{args.kind}_size", 1.0))
    lifts, saving = [], {s: [] for s in [0.0, *sizes]}
    for r in recs:
        i = int(r["train_index"])
        for s in sizes:
            rep = perturbed_runs(ReplayPolicy(r["actions"], ref), train[i], kind=args.kind, size=s,
                                 k=args.k, seed=i, env_kwargs=kw)
            prof = perturbed_runs(ref, train[i], kind=args.kind, size=s, k=args.k, seed=i,
                                  env_kwargs=kw)
            d = np.array([a["fc_energy"] - b["fc_energy"] for a, b in zip(rep, prof,
                                                                          strict=True)])
            if not np.isclose(rep[0]["fc_energy"], float(r["fc_energy"]), rtol=1e-9):
                print(f"replay_teacher: lift {i} replayed gives F+C {rep[0]['fc_energy']:.6f} "
                      f"kJ, its record {float(r['fc_energy']):.6f}: not the recorded lift",
                      file=sys.stderr)
                return 1
            if s == sizes[0]:
                saving[0.0].append(d[0])
            saving[s].append(d[1:].mean())
            lifts.append({"train_lift": i, size_col: s, "exact": d[0],
                          "perturbed_mean": d[1:].mean(), "lost": sum(
                              not a["success"] for a in rep[1:])})
        print(f"lift {i}: saving {lifts[-1]['exact']:+.3f} kJ as recorded, "
              + ", ".join(f"{x['perturbed_mean']:+.3f} at {args.kind} {x[size_col]:g}"
                          for x in lifts[-len(sizes):]), flush=True)
    exact = np.mean(saving[0.0])
    rows = []
    for s in [0.0, *sizes]:
        m, _, lo, hi = mean_ci(np.asarray(saving[s]))
        rows.append({table_col: table_scale * s, "lifts": len(saving[s]),
                     "copies": 1 if s == 0 else args.k - 1, "saving_kJ": m, "ci95_low": lo,
                     "ci95_high": hi, "kept": m / exact})
    pre = (f"The planner's recorded speed references (round {args.round} of {args.cache}, "
           f"{len(recs)} train lifts) replayed open loop against `{ref}`, F+C in kJ, on the "
           f"recorded lift (size 0) and on {args.k - 1} copies per lift with "
           f"{CHANGES[args.kind]}; kept: the saving over the recorded lifts'. Command: "
           f"`python scripts/replay_teacher.py --cache {args.cache} --round {args.round}"
           + ("" if args.kind == "com" else f" --kind {args.kind}")
           + (f" --count {args.count}" if args.count else "")
           + f" --sizes {args.sizes} --k {args.k} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "replay", preamble=pre)
        write_table(lifts, tmp / "lifts")
    print((args.out / "replay.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
