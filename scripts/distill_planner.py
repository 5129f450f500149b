"""Distil the oracle planner into a policy that sees only the observation (behaviour cloning),
and compare it, paired, with the best fixed profile on held-out lifts.

    .venv/bin/python scripts/distill_planner.py --preset friction --n-train 48 --n 256 \
        --out docs/agents_v1/friction_distilled --save agents/trained/bc_planner_friction

The planner (corrections to ``tuned_v1_<preset>``) flies the first ``--n-train`` lifts of the
train set (seeds 20 000 + i, the tuner's); the network learns its correction from the
observation; the result is evaluated on ``--n`` held-out lifts (seeds 10 000 + i), paired
against ``tuned_v1_<preset>``. Files are written atomically; an existing report needs --force.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.distill import DistilledPolicy, collect, fit
from baselines.evaluate import evaluate, paired, summarize, write_table
from baselines.scenario_sets import get_scenario_set
from baselines.tuning_v1 import load_tuned_v1
from crane_env.io import atomic_dir


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--n-train", type=int, default=48)
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--save", type=Path, default=None, help="directory for the policy")
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    if args.n < 1 or args.n_train < 1:
        print("distill_planner: --n and --n-train must be >= 1", file=sys.stderr)
        return 2
    if (args.out / "paired.md").exists() and not args.force:
        print(f"distill_planner: {args.out} holds a report; --force replaces it",
              file=sys.stderr)
        return 2
    ref = f"tuned_v1_{args.preset}"
    kw = {"reward_preset": args.preset}
    t0 = time.perf_counter()
    x, y = collect(get_scenario_set("train", args.n_train), ref,
                   {"sigma": 0.15}, env_kwargs=kw)
    t_collect = time.perf_counter() - t0
    model = fit(x, y)
    base = load_tuned_v1(args.preset)
    pol = DistilledPolicy(model, base.NAME, dict(base.params), name=f"bc_planner_{args.preset}")
    if args.save is not None:
        pol.save(args.save)
    scen = get_scenario_set("heldout", args.n)
    res = (evaluate(ref, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False)
           + evaluate(pol, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False))
    pre = (f"Behaviour cloning of the oracle planner, `{args.preset}` preset: {model['samples']} "
           f"(observation, correction) pairs from {args.n_train} train lifts "
           f"({t_collect:.0f} s of planning), MSE {model['loss']:.2e} against a target variance "
           f"{model['target_var']:.2e}; evaluated on {args.n} held-out lifts. Command: `python "
           f"scripts/distill_planner.py --preset {args.preset} --n-train {args.n_train} --n "
           f"{args.n} --out DIR`.")
    metrics = ("fc_energy", "lift_time", "peak_power_1ms", "peak_tension_factor", "peak_acc_z",
               "cost")
    with atomic_dir(args.out) as tmp:
        write_table(summarize(res), tmp / "evaluation", preamble=pre)
        write_table(paired(res, ref, metrics), tmp / "paired", preamble=pre)
    print((args.out / "paired.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
