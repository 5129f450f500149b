"""The CraneLift-v1 comparison: profiles, tuned families, agents and the planner on held-out
lifts, paired against the best fixed profile, with a Pareto figure.

    .venv/bin/python scripts/v1_report.py --preset friction --n 256 --out docs/agents_v1/friction \
        --agents agents/trained/ppo_v1_friction --planner-n 32 [--ray]

Writes OUT/evaluation.{csv,md} (means per policy), OUT/paired.{csv,md} (per-lift differences
against the reference ``tuned_v1_<preset>``: mean, SE, Student-t 95 % interval) and
OUT/episodes.{csv,md} and OUT/planner_episodes.{csv,md} (per lift) and
OUT/pareto.png (lift time against F+C energy and against the 1 ms peak power, one point per
policy). The planners (the MPC of baselines/planner.py planning corrections to the reference
profile, seconds of CPU per lift; ``--planners``: ``oracle`` from the true state and scenario,
``observing`` from the observation alone) run on the first ``--planner-n`` lifts only and are
compared, paired, with the reference on those.
The held-out lifts (seed 10 000 + i) are used neither for tuning (train set) nor for choosing
an agent (evaluation set, seed 900 000 + i). Every file is written atomically, into a
directory that must not hold an earlier report (``--force`` replaces one).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from baselines.evaluate import evaluate, paired, summarize, write_table
from baselines.scenario_sets import get_scenario_set
from baselines.tuning_v1 import FAMILIES, TUNED_V1_PATH
from crane_env.io import atomic_dir, atomic_path

METRICS = ("fc_energy", "lift_time", "peak_power_1ms", "peak_tension_factor", "peak_acc_z",
           "exit_sway_speed", "cost")


def pareto(rows: list[dict], path: Path, preset: str, *, title: str | None = None,
           label=None, style=None, figsize: tuple[float, float] = (11, 4.2),
           fontsize: float = 7) -> None:
    """Mean lift time against F+C and against the 1 ms peak power, one point per row.
    ``label(row)``: its annotation (default the policy, ``tuned_v1_`` as ``v1:``);
    ``style(row)``: its ``scatter`` keywords (default matplotlib's colour cycle)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    label = label or (lambda r: r["policy"].replace("tuned_v1_", "v1:"))
    style = style or (lambda r: {})
    fig, axes = plt.subplots(1, 2, figsize=figsize)
    for ax, key, ylabel in ((axes[0], "fc_energy", "friction + contact energy (kJ)"),
                            (axes[1], "peak_power_1ms", "peak motor power at 1 ms (kW)")):
        for r in rows:
            ax.scatter(r["lift_time"], r[key], s=28, **style(r))
            ax.annotate(label(r), (r["lift_time"], r[key]), fontsize=fontsize, xytext=(3, 3),
                        textcoords="offset points")
        ax.set_xlabel("mean lift time (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if title is None:
        fig.suptitle(f"CraneLift-v1, {preset} preset: means over the held-out lifts "
                     "(the planner on its subset)")
    else:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--seed", type=int, default=None, help="held-out base seed (10 000)")
    ap.add_argument("--agents", default="", help="comma-separated saved agents")
    ap.add_argument("--planner-n", type=int, default=0, help="lifts for the planner (0: none)")
    ap.add_argument("--planners", default="oracle,observing",
                    help="planner kinds: oracle (true state and scenario), observing (the "
                         "observation only)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true")
    from crane_env.distributed import add_ray_arguments, connect_from_args, wants_ray

    add_ray_arguments(ap, "the policies' lifts and the planner's (one lift per task)")
    args = ap.parse_args(argv)
    if args.n < 1 or args.planner_n < 0:
        print("v1_report: --n must be >= 1 and --planner-n >= 0", file=sys.stderr)
        return 2
    kinds = [k for k in args.planners.split(",") if k]
    if not set(kinds) <= {"oracle", "observing"}:
        print(f"v1_report: --planners takes oracle and/or observing, got {args.planners!r}",
              file=sys.stderr)
        return 2
    if (args.out / "paired.md").exists() and not args.force:
        print(f"v1_report: {args.out} holds a report; --force replaces it", file=sys.stderr)
        return 2
    scen = get_scenario_set("heldout", args.n, seed=args.seed)
    kw = {"reward_preset": args.preset}
    ref = f"tuned_v1_{args.preset}"
    best = json.loads(TUNED_V1_PATH.read_text())["presets"][args.preset]["best"]
    # the best family is the reference itself
    policies = ["full_speed", "tuned", ref] + [f"{ref}_{f}" for f in FAMILIES if f != best]
    policies += [a for a in args.agents.split(",") if a]
    from baselines.cli import policy_labels
    from crane_env.errors import ConfigError

    try:  # (two agents saved in directories of one name keep their own rows)
        labels = dict(zip(policies, policy_labels(policies), strict=True))
    except ConfigError as exc:
        print(f"v1_report: --agents: {exc}", file=sys.stderr)
        return 2
    results = []
    cluster = None
    if wants_ray(args):  # the same rows, on Ray
        try:
            cluster = connect_from_args(args)
        except ConfigError as exc:  # Ray not installed, or no cluster at --address
            print(f"v1_report: {exc}", file=sys.stderr)
            return 2
    if cluster is not None:
        from crane_env.distributed import evaluate_ray

        results = evaluate_ray(cluster, [(p, {}, labels[p]) for p in policies], scen,
                               env_id="CraneLift-v1",
                               env_kwargs=kw, progress=False)
    else:
        for pol in policies:
            name = labels[pol]
            print(f"evaluating {name} on {len(scen)} lifts", flush=True)
            results += evaluate(pol, scen, env_id="CraneLift-v1", env_kwargs=kw,
                                progress=False, name=name)
    rows = summarize(results)
    pair = paired(results, ref, METRICS)
    planned: list[dict] = []  # the planners' lifts
    for kind in (kinds if args.planner_n else []):
        from baselines.planner import Planner, evaluate_planner

        sub = scen[:args.planner_n]
        name = f"planner_{kind}"
        print(f"{name} on {len(sub)} lifts", flush=True)
        # corrections around the reference profile (the profile itself is a candidate)
        planner = Planner(base=ref, sigma=0.15, oracle=kind == "oracle")
        if cluster is not None:
            from crane_env.distributed import plan_ray

            plan = plan_ray(cluster, sub, planner, env_kwargs=kw, name=name, progress=False)
        else:
            plan = evaluate_planner(sub, planner, env_kwargs=kw, name=name)
        ref_sub = [r for r in results if r["policy"] == ref][:len(sub)]
        pair += paired(plan + ref_sub, ref, METRICS)
        planned += plan
        prow = {"policy": name, "episodes": len(plan),
                "success_rate": float(np.mean([r["success"] for r in plan]))}
        for k in ("lift_time", *METRICS, "wall_time", "rollouts_per_s"):
            v = np.array([r[k] for r in plan], dtype=float)
            prow[k] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
        rows.append(prow)
    if cluster is not None:
        from crane_env.distributed import close

        close(cluster)
    keep = ("policy", "episodes", "success_rate", *METRICS)
    table = [{k: r.get(k, float("nan")) for k in keep} for r in rows]
    pre = (f"CraneLift-v1, `{args.preset}` preset, held-out lifts (seed 10 000 + i, n = "
           f"{len(scen)}; the planner on the first {args.planner_n}). Command: `python "
           f"scripts/v1_report.py --preset {args.preset} --n {args.n} --agents {args.agents} "
           f"--planner-n {args.planner_n} --planners {args.planners} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(table, tmp / "evaluation", preamble=pre)
        write_table(pair, tmp / "paired", preamble=pre + f" Paired against `{ref}`.")
        write_table(results, tmp / "episodes")
        if planned:
            write_table(planned, tmp / "planner_episodes")
        pareto(table, tmp / "pareto.png", args.preset)
    print((args.out / "paired.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
