"""Whether the planner's correction on one lift helps another: its recorded corrections to
the fixed profile added, open loop, to the profile on lifts it never planned.

For each target lift (the evaluation set, ``--seed`` + i, never used for training) the
corrections of one lift of a DAgger round the planner flew alone (round 0) are added to the
fixed profile (:class:`baselines.sensitivity.CorrectionReplayPolicy`; the profile stays
closed loop), chosen three ways:

* ``nearest``: the recorded lift whose scenario is nearest the target's (mass, gaps, centre
  of mass, ship amplitude, frequency and phase, initial offset and slack, each scaled by its
  spread over the recorded lifts). This reads the target's true scenario, more than any
  policy sees: an upper bound on a look-up by what the lift shows;
* ``random``: a recorded lift drawn at random (seeded);
* ``mean``: the mean correction over the recorded lifts, the same on every target.

Each is paired against the fixed profile on the same targets (F+C in kJ, its share of the
profile's, the lift time over the profile's, lost lifts).

    python scripts/transfer_teacher.py --cache runs/dagger_liftoff --round 0 --n 256 \\
        --out docs/agents_v1/friction/dagger_liftoff_more/transfer
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

CHUNK = 64  # target lifts per vector env


def scenario_features(sc) -> np.ndarray:
    """The scenario as numbers of order one: mass / 10 t, gaps in cm, centre of mass in dm,
    ship amplitudes in cm, frequencies in Hz, the phases' cosines and sines, the initial
    offset in cm and the slack in m."""
    return np.array([sc.cargo_mass / 1e4, 100 * sc.gap_x, 100 * sc.gap_y,
                     *(10 * np.asarray(sc.com_offset)), *(100 * np.asarray(sc.ship_amplitude)),
                     *sc.ship_frequency, *np.cos(sc.ship_phase), *np.sin(sc.ship_phase),
                     *(100 * np.asarray(sc.initial_offset)), sc.initial_slack])


def nearest(library, targets) -> np.ndarray:
    """For each target scenario the index of the nearest library scenario, each feature
    scaled by its spread over the library (a feature the library does not vary is ignored)."""
    lib = np.array([scenario_features(s) for s in library])
    tg = np.array([scenario_features(s) for s in targets])
    sd = lib.std(axis=0)
    keep = sd > 1e-12
    d = (((tg[:, None, keep] - lib[None, :, keep]) / sd[keep]) ** 2).sum(axis=-1)
    return np.argmin(d, axis=1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, required=True)
    ap.add_argument("--round", type=int, default=0,
                    help="a round the planner flew alone (round 0 of a DAgger cache)")
    ap.add_argument("--n", type=int, default=256, help="target lifts of the evaluation set")
    ap.add_argument("--seed", type=int, default=900_000,
                    help="target lift i is drawn with seed SEED + i")
    ap.add_argument("--draw-seed", type=int, default=0, help="seed of the random choice")
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)

    from agents.distill import planner_round
    from baselines.evaluate import evaluate, mean_ci, write_table
    from baselines.scenario_sets import get_scenario_set
    from baselines.sensitivity import CorrectionReplayPolicy
    from crane_env.io import atomic_dir

    if args.n < 2:
        print(f"transfer_teacher: --n must be >= 2 (a paired interval), got {args.n}",
              file=sys.stderr)
        return 2
    if (args.out / "transfer.md").exists() and not args.force:
        print(f"transfer_teacher: {args.out} holds a table; --force replaces it",
              file=sys.stderr)
        return 2
    try:
        files = planner_round(args.cache, args.round, at_least=2)
    except ValueError as e:
        print(f"transfer_teacher: {e}", file=sys.stderr)
        return 2
    corr, idx = [], []
    for f in files:
        with np.load(f) as z:
            corr.append(np.asarray(z["corrections"], dtype=np.float64))
            idx.append(int(z["train_index"]))
    train = get_scenario_set("train", max(idx) + 1)
    library = [train[i] for i in idx]
    targets = get_scenario_set("heldout", args.n, seed=args.seed)
    width = max(len(c) for c in corr)
    mean_seq = np.mean([np.pad(c, (0, width - len(c))) for c in corr], axis=0)
    pick = {"nearest": nearest(library, targets),
            "random": np.random.default_rng(args.draw_seed).integers(0, len(corr), args.n)}
    ref = f"tuned_v1_{args.preset}"
    kw = {"env_id": "CraneLift-v1", "env_kwargs": {"reward_preset": args.preset},
          "progress": False}
    base = evaluate(ref, targets, **kw)
    fc = lambda rows: np.array([r["friction_energy"] + r["contact_energy"]  # noqa: E731
                                for r in rows])
    ref_fc = fc(base)
    ref_time = np.array([r["lift_time"] for r in base])
    rows, lifts = [], []
    for variant in ("nearest", "random", "mean"):
        res = []
        for s in range(0, args.n, CHUNK):
            part = targets[s:s + CHUNK]
            seqs = ([mean_seq] * len(part) if variant == "mean"
                    else [corr[j] for j in pick[variant][s:s + CHUNK]])
            res += evaluate(CorrectionReplayPolicy(seqs, ref, name=variant), part, seed=s,
                            batch=len(part), **kw)
        d = fc(res) - ref_fc
        m, _, lo, hi = mean_ci(d)
        t = np.array([r["lift_time"] for r in res])
        ok = np.isfinite(t) & np.isfinite(ref_time)
        rows.append({"corrections_from": variant, "lifts": args.n, "dFC_kJ": m,
                     "ci95_low": lo, "ci95_high": hi, "dFC_pct": 100 * m / ref_fc.mean(),
                     "time_ratio": float(t[ok].mean() / ref_time[ok].mean()) if ok.any()
                     else math.nan,
                     "lost": sum(not r["success"] for r in res)})
        for i, r in enumerate(res):
            lifts.append({"corrections_from": variant, "target": i,
                          "recorded_lift": -1 if variant == "mean" else idx[pick[variant][i]],
                          "profile_fc_kJ": ref_fc[i], "dFC_kJ": d[i],
                          "success": r["success"]})
        print(f"{variant}: F+C {m:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] ({rows[-1]['dFC_pct']:+.1f} "
              f"%), time x{rows[-1]['time_ratio']:.3f}, lost {rows[-1]['lost']}", flush=True)
    pre = (f"The planner's recorded corrections to `{ref}` (round {args.round} of "
           f"{args.cache}, {len(corr)} train lifts) added open loop to the profile on "
           f"{args.n} evaluation-set lifts (seed {args.seed} + i), paired against the "
           f"profile alone (F+C {ref_fc.mean():.3f} kJ per lift); nearest: the recorded lift "
           f"of the nearest true scenario, random: one drawn (seed {args.draw_seed}), mean: "
           f"the mean correction. Command: `python scripts/transfer_teacher.py --cache "
           f"{args.cache} --round {args.round} --n {args.n} --seed {args.seed} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "transfer", preamble=pre)
        write_table(lifts, tmp / "lifts")
    print((args.out / "transfer.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
