"""``crane-env evaluate`` and ``crane-env tune``.

    crane-env evaluate --policy all --scenarios heldout --out docs/baselines
    crane-env evaluate --policy full_speed,tuned,runs/ppo --scenarios table3 --out out/eval
    crane-env tune
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    """Register ``evaluate`` and ``tune`` on ``sub`` (an argparse subparsers object)."""
    from baselines.scenario_sets import SETS

    p = sub.add_parser("evaluate", help="evaluate hoist policies on a scenario set",
                       description="Run policies (baseline names, 'all', or saved agent "
                       "directories) over a named scenario set in the batched env; write "
                       "DIR/evaluation.csv and DIR/evaluation.md, one row per policy.")
    p.add_argument("--policy", default="all",
                   help="comma-separated baseline names, 'all' (every baseline) or paths to "
                        "saved SB3 agents")
    p.add_argument("--scenarios", default="heldout", choices=SETS, help="scenario set")
    p.add_argument("--n", type=int, default=None, help="first N scenarios of the set")
    p.add_argument("--seed", type=int, default=None,
                   help="base seed of a drawn set (heldout: 10000, train: 20000)")
    p.add_argument("--phases", type=int, default=1, help="ship phases per table3 case")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--episodes", action="store_true",
                   help="also write DIR/episodes.csv (one row per episode)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--env", default="CraneLift-v0", choices=("CraneLift-v0", "CraneLift-v1"),
                   help="environment (v1 adds the 1 ms peaks, the tension factor, the exit sway "
                        "and the preset's cost)")
    p.add_argument("--reward-preset", default="friction", choices=("friction", "smooth"),
                   help="CraneLift-v1's reward preset (its cost column)")
    p.add_argument("--reference", default=None,
                   help="policy that the others are compared with, lift by lift "
                        "(DIR/paired.csv and .md: mean difference, standard error, 95 %% "
                        "interval); default: the first policy")
    p.set_defaults(func=run_evaluate)

    t = sub.add_parser("tune", help="tune the 'tuned' hoist profile (writes baselines/tuned.json)")
    t.add_argument("--n-train", type=int, default=48, help="train scenarios")
    t.add_argument("--popsize", type=int, default=8, help="CMA-ES population")
    t.add_argument("--generations", type=int, default=12, help="CMA-ES generations")
    t.add_argument("--seed", type=int, default=0, help="CMA-ES seed")
    t.add_argument("--n-heldout", type=int, default=64, help="held-out scenarios for the report")
    t.add_argument("--out", type=Path, default=None, help="JSON path (default baselines/tuned.json)")
    t.set_defaults(func=run_tune)


def policy_list(spec: str) -> list[str]:
    """Expand a ``--policy`` value: comma-separated names or paths; ``all``: every baseline."""
    from baselines.profiles import BASELINES

    out: list[str] = []
    for item in (s.strip() for s in spec.split(",")):
        if not item:
            continue
        if item == "all":
            out.extend(b for b in BASELINES if b not in out)
        else:
            out.append(item)
    return out


def run_evaluate(args: argparse.Namespace) -> int:
    import sys

    from baselines.base import as_policy
    from baselines.evaluate import evaluate, paired, summarize, write_table
    from baselines.scenario_sets import get_scenario_set

    scenarios = get_scenario_set(args.scenarios, args.n, seed=args.seed, phases=args.phases)
    names = policy_list(args.policy)
    if not names:
        print("crane-env evaluate: error: no policy given", file=sys.stderr)
        return 2
    policies = []
    for name in names:
        try:
            policies.append((name, as_policy(name)))
        except (ValueError, RuntimeError, FileNotFoundError) as exc:
            print(f"crane-env evaluate: error: {exc}", file=sys.stderr)
            return 2
    env_kwargs = {"reward_preset": args.reward_preset} if args.env == "CraneLift-v1" else {}
    results = []
    labels = []
    for name, pol in policies:
        label = Path(name).name if Path(name).exists() else name
        labels.append(label)
        try:
            results.extend(evaluate(pol, scenarios, progress=not args.no_progress, name=label,
                                    env_id=args.env, env_kwargs=env_kwargs))
        except ValueError as exc:
            print(f"crane-env evaluate: error: {exc}", file=sys.stderr)
            return 2
    reference = args.reference or labels[0]
    if reference not in labels:
        print(f"crane-env evaluate: error: --reference {reference!r} is not among the policies "
              f"({', '.join(labels)})", file=sys.stderr)
        return 2
    rows = summarize(results)
    out = Path(args.out)
    preamble = (f"Evaluation on the `{args.scenarios}` set ({len(scenarios)} lifts). Command: "
                f"`crane-env evaluate --policy {args.policy} --scenarios {args.scenarios}"
                + (f" --n {args.n}" if args.n is not None else "")
                + (f" --seed {args.seed}" if args.seed is not None else "")
                + (f" --phases {args.phases}" if args.phases != 1 else "")
                + (f" --env {args.env} --reward-preset {args.reward_preset}"
                   if args.env != "CraneLift-v0" else "") + " --out DIR`.")
    csv_path, md_path = write_table(rows, out / "evaluation", preamble=preamble)
    if args.episodes:
        write_table(results, out / "episodes")
    metrics = ("fc_energy", "lift_time", "peak_power_1ms", "peak_tension_factor", "peak_acc_z",
               "cost") if args.env == "CraneLift-v1" else ("friction_energy", "contact_energy",
                                                           "lift_time", "objective")
    if len(labels) > 1:
        pair_rows = paired(results, reference, metrics)
        write_table(pair_rows, out / "paired", preamble=(
            f"Paired differences against `{reference}` on the same {len(scenarios)} lifts "
            "(mean of per-lift differences, its standard error and Student-t 95 % interval)."))
    from baselines.evaluate import format_markdown

    print(format_markdown(rows), end="")
    print(f"wrote {csv_path} and {md_path}")
    return 0


def run_tune(args: argparse.Namespace) -> int:
    from baselines.profiles import TUNED_PATH
    from baselines.tuning import tune

    tune(n_train=args.n_train, popsize=args.popsize, generations=args.generations,
         seed=args.seed, n_heldout=args.n_heldout, out=args.out or TUNED_PATH)
    return 0


__all__ = ["add_parser", "policy_list", "run_evaluate", "run_tune"]
