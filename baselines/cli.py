"""``crane-env evaluate`` and ``crane-env tune``.

    crane-env evaluate --policy all --scenarios heldout --out docs/baselines
    crane-env evaluate --policy full_speed,tuned,runs/ppo --scenarios table3 --out out/eval
    crane-env tune                       # writes runs/tune/seed0[_k]/tuned.json
    crane-env tune --update-shipped      # replaces baselines/tuned.json (after a backup)
    crane-env evaluate --policy all --n 128 --out out/eval --ray     # the same files, on Ray
    crane-env plan --n 8 --out out/plan --ray   # the oracle planner, one Ray task per lift
    crane-env plan --n 8 --observing --out out/plan_obs   # from the observation alone
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path


def add_parser(sub) -> None:
    """Register ``evaluate`` and ``tune`` on ``sub`` (an argparse subparsers object)."""
    from baselines.scenario_sets import SETS

    p = sub.add_parser("evaluate", help="evaluate hoist policies on a scenario set",
                       description="Run policies (baseline names, 'all', or saved agent "
                       "directories) over a named scenario set in the batched env; write "
                       "DIR/evaluation.csv and DIR/evaluation.md, one row per policy, and "
                       "DIR/evaluation.png (mean wall energy against lift time, the Pareto "
                       "front joined).")
    p.add_argument("--policy", default="all",
                   help="comma-separated baseline names, 'all' (every baseline), paths to "
                        "saved SB3 agents or committed agent names (ppo, sac)")
    p.add_argument("--scenarios", default="heldout", choices=SETS, help="scenario set")
    p.add_argument("--n", type=int, default=None, help="first N scenarios of the set")
    p.add_argument("--seed", type=int, default=None,
                   help="base seed of a drawn set (heldout: 10000, train: 20000)")
    p.add_argument("--phases", type=int, default=1, help="ship phases per table3 case")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--episodes", action="store_true",
                   help="also write DIR/episodes.csv (one row per episode)")
    p.add_argument("--no-normalize", action="store_true",
                   help="run saved agents whose vecnormalize.pkl is missing on raw "
                        "observations (refused otherwise)")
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
    from crane_env.distributed import add_ray_arguments

    add_ray_arguments(p, "the (policy, chunk of lifts) pairs")
    p.add_argument("--chunk", type=int, default=64,
                   help="lifts per Ray task (1-64; 64 is the local batch)")
    p.set_defaults(func=run_evaluate)

    t = sub.add_parser("tune", help="tune the 'tuned' hoist profile (into a new run directory)",
                       description="CMA-ES tuning of the 'tuned' profile. The result goes to "
                       "OUT/tuned.json (and its convergence plot OUT/tune.png) in a new, "
                       "numbered run directory; the shipped "
                       "baselines/tuned.json is replaced only with --update-shipped.")
    _tuning_args(t, "tune", "tuned.json", generations=12)
    add_ray_arguments(t, "each generation's candidates (one task each)")
    t.set_defaults(func=run_tune)

    v = sub.add_parser("tune-v1", help="tune every profile family on CraneLift-v1 (each preset)",
                       description="CMA-ES (the cma package) of every profile family over the "
                       "train set on CraneLift-v1, for each reward preset (baselines/tuning_v1.py"
                       "). The result goes to OUT/tuned_v1.json in a new, numbered run directory;"
                       " the shipped baselines/tuned_v1.json is replaced only with "
                       "--update-shipped.")
    v.add_argument("--presets", default="friction,smooth", help="comma-separated presets")
    v.add_argument("--families", default="all", help="comma-separated families, or 'all'")
    _tuning_args(v, "tune_v1", "tuned_v1.json", generations=10)
    add_ray_arguments(v, "each generation's candidates (one task each)")
    v.set_defaults(func=run_tune_v1)
    _add_plan_parser(sub)


def _tuning_args(p, kind: str, result: str, generations: int) -> None:
    """The arguments ``tune`` and ``tune-v1`` share (``kind``: the runs/ folder; ``result``:
    the JSON file written into the run directory and shipped under baselines/)."""
    p.add_argument("--n-train", type=int, default=48, help="train scenarios")
    p.add_argument("--popsize", type=int, default=8, help="CMA-ES population")
    p.add_argument("--generations", type=int, default=generations, help="CMA-ES generations")
    p.add_argument("--seed", type=int, default=0, help="CMA-ES seed")
    p.add_argument("--n-heldout", type=int, default=64, help="held-out scenarios for the report")
    p.add_argument("--out", type=Path, default=None,
                   help=f"run directory, new or empty (default: runs/{kind}/seed<seed>, "
                        "numbered _2, _3... when taken)")
    p.add_argument("--update-shipped", action="store_true",
                   help=f"also replace the shipped baselines/{result} (the old one is kept as "
                        f"{result}.bak-<k>)")


def _tuning_run_dir(args: argparse.Namespace, kind: str, result: str, shipped: Path) -> Path:
    """Check the shared tuning arguments before the work; returns the run directory."""
    from crane_env.errors import ConfigError
    from crane_env.io import check_writable, numbered_dir

    for name in ("n_train", "popsize", "generations"):
        _positive("--" + name.replace("_", "-"), getattr(args, name))
    if args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    if args.n_heldout < 0:
        raise ConfigError("--n-heldout", f"{args.n_heldout}: 0 or more")
    if args.out is None:
        out = numbered_dir(Path("runs") / kind / f"seed{args.seed}")
    else:
        out = Path(args.out)
        if out.suffix == ".json" or out.is_file():
            raise ConfigError("--out", f"{out}: a run directory is expected (the result is "
                                       f"written to OUT/{result})")
        if out.is_dir() and (out / result).exists():
            raise ConfigError("--out", f"{out / result} exists; choose a new directory")
        check_writable(out)
    if args.update_shipped:
        check_writable(shipped.parent, "--update-shipped")
    return out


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


def policy_labels(names: list[str]) -> list[str]:
    """The label of each ``--policy`` item in the tables: a name as given, a path by its last
    component, or by as many trailing components as tell it from the others' labels (two
    students saved as ``s3/best`` and ``s4/best`` would otherwise share one row, their lifts
    pooled). ConfigError when one policy is given twice (by the same name or path)."""
    import os

    from crane_env.errors import ConfigError

    paths = [Path(os.path.normpath(n)) if Path(n).exists() else None for n in names]
    keys = [str(p.resolve()) if p is not None else n for p, n in zip(paths, names, strict=True)]
    twice = sorted({n for n, k in zip(names, keys, strict=True) if keys.count(k) > 1})
    if twice:
        raise ConfigError("--policy", f"{', '.join(twice)}: the same policy given more than "
                                      "once (its rows would be pooled); give each one once")

    def label(i: int, k: int) -> str:
        p = paths[i]
        return names[i] if p is None else "/".join(p.parts[-k:])

    out = []
    for i in range(len(names)):
        k = 1
        while (paths[i] is not None and k < len(paths[i].parts)
               and any(label(i, k) == label(j, k) for j in range(len(names)) if j != i)):
            k += 1
        out.append(label(i, k))
    return out


def _positive(name: str, value: int | None) -> None:
    from crane_env.errors import ConfigError

    if value is not None and value < 1:
        raise ConfigError(name, f"{value}: at least 1 is required (an empty evaluation would "
                                "overwrite earlier results with an empty table)")


def run_evaluate(args: argparse.Namespace) -> int:
    from baselines.base import as_policy
    from baselines.evaluate import evaluate, format_markdown, paired, summarize, write_table
    from baselines.scenario_sets import get_scenario_set
    from crane_env.errors import ConfigError
    from crane_env.io import atomic_dir, check_writable

    _positive("--n", args.n)
    _positive("--phases", args.phases)
    _check_ray_args(args)
    if args.seed is not None and args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    out = check_writable(Path(args.out))  # before the work, not after it
    scenarios = get_scenario_set(args.scenarios, args.n, seed=args.seed, phases=args.phases)
    if not scenarios:
        raise ConfigError("--scenarios", f"the set {args.scenarios!r} gave no scenarios")
    names = policy_list(args.policy)
    if not names:
        raise ConfigError("--policy", "no policy given")
    labels = policy_labels(names)  # (a policy given twice is refused before any is loaded)
    options = {"normalize": False} if args.no_normalize else {}
    policies = []
    for name in names:
        try:
            policies.append((name, as_policy(name, **options)))
        except (ValueError, RuntimeError, FileNotFoundError) as exc:
            raise ConfigError("--policy", str(exc)) from None
    env_kwargs = {"reward_preset": args.reward_preset} if args.env == "CraneLift-v1" else {}
    results = []
    if _wants_ray(args):  # the same rows, one Ray task per (policy, chunk of lifts)
        from crane_env import distributed

        cluster = distributed.connect_from_args(args)
        try:
            results = distributed.evaluate_ray(
                cluster, [(name, options, label) for (name, _), label in zip(policies, labels,
                                                                             strict=True)],
                scenarios, env_id=args.env, env_kwargs=env_kwargs, chunk=args.chunk,
                progress=not args.no_progress)
        except ValueError as exc:
            raise ConfigError("--policy", str(exc)) from None
        finally:
            distributed.close(cluster)
    else:
        for (_name, pol), label in zip(policies, labels, strict=True):
            try:
                results.extend(evaluate(pol, scenarios, progress=not args.no_progress,
                                        name=label, env_id=args.env, env_kwargs=env_kwargs))
            except ValueError as exc:
                raise ConfigError("--policy", str(exc)) from None
    reference = args.reference or labels[0]
    if reference not in labels:
        raise ConfigError("--reference", f"{reference!r} is not among the policies "
                                         f"({', '.join(labels)})")
    rows = summarize(results)
    preamble = (f"Evaluation on the `{args.scenarios}` set ({len(scenarios)} lifts). Command: "
                f"`crane-env evaluate --policy {args.policy} --scenarios {args.scenarios}"
                + (f" --n {args.n}" if args.n is not None else "")
                + (f" --seed {args.seed}" if args.seed is not None else "")
                + (f" --phases {args.phases}" if args.phases != 1 else "")
                + (f" --env {args.env} --reward-preset {args.reward_preset}"
                   if args.env != "CraneLift-v0" else "") + " --out DIR`.")
    metrics = ("fc_energy", "lift_time", "peak_power_1ms", "peak_tension_factor", "peak_acc_z",
               "cost") if args.env == "CraneLift-v1" else ("friction_energy", "contact_energy",
                                                           "lift_time", "objective")
    with atomic_dir(out) as tmp:  # every table appears complete, or not at all
        write_table(rows, tmp / "evaluation", preamble=preamble)
        if args.episodes:
            write_table(results, tmp / "episodes")
        from crane_env.figures import pareto_figure

        pareto_figure(rows, tmp / "evaluation.png",
                      title=f"{args.env}, {args.scenarios} set ({len(scenarios)} lifts)")
        if len(labels) > 1:
            write_table(paired(results, reference, metrics), tmp / "paired", preamble=(
                f"Paired differences against `{reference}` on the same {len(scenarios)} lifts "
                "(mean of per-lift differences, its standard error and Student-t 95 % "
                "interval)."))
    print(format_markdown(rows), end="")
    print(f"wrote {out / 'evaluation.csv'}, {out / 'evaluation.md'} and the Pareto plot "
          f"{out / 'evaluation.png'}")
    return 0


def run_tune(args: argparse.Namespace) -> int:
    from baselines.profiles import TUNED_PATH
    from baselines.tuning import tune
    from crane_env.io import atomic_write_text

    _check_ray_args(args)
    out = _tuning_run_dir(args, "tune", "tuned.json", TUNED_PATH)
    with _tuning_objective(args, "tune_objective") as (cluster, kwargs):
        data = tune(n_train=args.n_train, popsize=args.popsize, generations=args.generations,
                    seed=args.seed, n_heldout=args.n_heldout, out=None, **kwargs)
    # the wall time is the run's, not the result's: OUT/timing.json, so that tuned.json is the
    # same file (byte for byte) however and wherever it was computed
    timing = {"wall_time_s": data["settings"].pop("wall_time_s", None),
              "ray": cluster is not None,
              "cluster_cpus": cluster.cpus if cluster is not None else None}
    text = json.dumps(data, indent=2) + "\n"
    path = atomic_write_text(out / "tuned.json", text)
    atomic_write_text(out / "timing.json", json.dumps(timing, indent=2) + "\n")
    from crane_env.figures import convergence_figure

    fig = convergence_figure(data.get("history") or [], out / "tune.png",
                             title=f"CMA-ES, popsize {args.popsize}, seed {args.seed}")
    print(f"wrote {path} and the convergence plot {fig}")
    if args.update_shipped:
        _replace_shipped(TUNED_PATH, text)
    else:
        print(f"the shipped {TUNED_PATH} is unchanged (use it with --update-shipped)")
    return 0


@contextlib.contextmanager
def _tuning_objective(args: argparse.Namespace, factory: str):
    """``(cluster, kwargs)`` for a tuner: with ``--ray`` a connected cluster and
    ``{"objective": crane_env.distributed.<factory>(cluster)}`` (the seeded CMA-ES stays here,
    each candidate is a Ray task), closed on exit; else ``(None, {})``."""
    if not _wants_ray(args):
        yield None, {}
        return
    from crane_env import distributed

    cluster = distributed.connect_from_args(args)
    try:
        yield cluster, {"objective": getattr(distributed, factory)(cluster)}
    finally:
        distributed.close(cluster)


def _replace_shipped(path: Path, text: str) -> None:
    from crane_env.io import atomic_write_text

    if path.exists():
        k = 1
        while (bak := path.with_name(f"{path.name}.bak-{k}")).exists():
            k += 1
        atomic_write_text(bak, path.read_text())
        print(f"kept the previous {path.name} as {bak}")
    atomic_write_text(path, text)
    print(f"replaced the shipped {path}")


def _wants_ray(args: argparse.Namespace) -> bool:
    from crane_env.distributed import wants_ray

    return wants_ray(args)


def _check_ray_args(args: argparse.Namespace) -> None:
    """The Ray arguments, before any work: Ray installed (else exit 2 with the install hint),
    a positive --num-cpus and --chunk."""
    from crane_env.distributed import require_ray
    from crane_env.errors import ConfigError

    chunk = getattr(args, "chunk", 64)
    if not 1 <= chunk <= 64:
        raise ConfigError("--chunk", f"{chunk}: 1 to 64 lifts per Ray task")
    if args.num_cpus is not None and args.num_cpus < 1:
        raise ConfigError("--num-cpus", f"{args.num_cpus}: at least 1 CPU is required")
    if _wants_ray(args):
        require_ray("--address" if args.address and not args.ray else "--ray")


PLAN_TIMING = ("wall_time", "rollouts_per_s")  # run-specific: OUT/timing.json, not the tables
PLAN_SUMMARY = ("lift_time", "friction_energy", "contact_energy", "fc_energy",
                "peak_power_1ms", "peak_tension_factor", "peak_acc_z", "exit_sway_speed", "cost")


def _add_plan_parser(sub) -> None:
    from baselines.scenario_sets import SETS
    from crane_env.distributed import add_ray_arguments

    q = sub.add_parser("plan", help="the MPC planner on CraneLift-v1 (heavy: --ray)",
                       description="Run the cross-entropy planner of baselines/planner.py "
                       "(the oracle, from the full state and the true scenario, or with "
                       "--observing from the observation alone) over a scenario set on "
                       "CraneLift-v1; "
                       "write OUT/episodes.csv (one row per lift, the columns of evaluate), "
                       "OUT/evaluation.csv and .md (the means) and OUT/timing.json (the wall "
                       "time per lift: the only run-specific figures). Seconds of CPU per lift: "
                       "--ray runs one lift per task.")
    q.add_argument("--scenarios", default="heldout", choices=SETS, help="scenario set")
    q.add_argument("--n", type=int, default=8, help="first N scenarios of the set")
    q.add_argument("--seed", type=int, default=None, help="base seed of a drawn set")
    q.add_argument("--preset", default="friction", choices=("friction", "smooth"),
                   help="reward preset: the return the planner maximises")
    q.add_argument("--base", default=None,
                   help="profile the planner corrects (default tuned_v1_<preset>; 'none': "
                        "plan speed levels directly)")
    q.add_argument("--sigma", type=float, default=0.15, help="initial spread of the levels")
    q.add_argument("--candidates", type=int, default=24, help="rollouts per iteration")
    q.add_argument("--iterations", type=int, default=2, help="cross-entropy iterations")
    q.add_argument("--horizon", type=float, default=3.0, help="planning horizon (s)")
    q.add_argument("--replan", type=float, default=1.0, help="re-planning interval (s)")
    q.add_argument("--observing", action="store_true",
                   help="the observing planner: scenario estimated from the observation, the "
                        "model's state the nominal one with the observed lateral state "
                        "(default: the oracle)")
    q.add_argument("--out", type=Path, required=True, help="output directory, new or empty")
    q.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_ray_arguments(q, "the lifts (one task each)")
    q.set_defaults(func=run_plan)


def run_plan(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from baselines.evaluate import format_markdown, write_table
    from baselines.planner import Planner, evaluate_planner
    from baselines.scenario_sets import get_scenario_set
    from crane_env.errors import ConfigError
    from crane_env.io import atomic_dir, atomic_write_text, check_writable

    _positive("--n", args.n)
    _check_ray_args(args)
    if args.seed is not None and args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    base = args.base or f"tuned_v1_{args.preset}"
    try:
        planner = Planner(base=None if base == "none" else base, sigma=args.sigma,
                          candidates=args.candidates, iterations=args.iterations,
                          elite=min(6, args.candidates), horizon=args.horizon,
                          replan=args.replan, oracle=not args.observing)
    except ValueError as exc:
        raise ConfigError("--" + str(exc).split()[0].split(".")[-1].replace("_", "-"),
                          str(exc)) from None
    if planner.base is not None:
        from baselines.base import as_policy

        try:
            as_policy(planner.base)
        except (ValueError, RuntimeError, FileNotFoundError) as exc:
            raise ConfigError("--base", str(exc)) from None
    out = Path(args.out)
    if (out / "episodes.csv").exists():
        raise ConfigError("--out", f"{out / 'episodes.csv'} exists; choose a new directory")
    check_writable(out)
    scenarios = get_scenario_set(args.scenarios, args.n, seed=args.seed)
    kw = {"reward_preset": args.preset}
    name = "planner_observing" if args.observing else "planner_oracle"
    t0 = time.perf_counter()
    cluster = None
    if _wants_ray(args):
        from crane_env import distributed

        cluster = distributed.connect_from_args(args)
        try:
            rows = distributed.plan_ray(cluster, scenarios, planner, env_kwargs=kw, name=name,
                                        progress=not args.no_progress)
        finally:
            distributed.close(cluster)
    else:
        rows = []
        for i, sc in enumerate(scenarios):  # one lift at a time, as the Ray tasks
            row = evaluate_planner([sc], planner, env_kwargs=kw, name=name)[0]
            row["episode"] = i
            rows.append(row)
            if not args.no_progress:
                print(f"  lift {i + 1}/{len(scenarios)}: {row['wall_time']:.1f} s", flush=True)
    wall = time.perf_counter() - t0
    timing = {"wall_time_s": round(wall, 2), "ray": cluster is not None,
              "cluster_cpus": cluster.cpus if cluster is not None else None,
              "lifts": [{"episode": r["episode"], **{k: round(r[k], 3) for k in PLAN_TIMING}}
                        for r in rows]}
    episodes = [{k: v for k, v in r.items() if k not in PLAN_TIMING} for r in rows]
    summary = {"policy": name, "episodes": len(rows),
               "success_rate": float(np.mean([r["success"] for r in rows]))}
    for k in PLAN_SUMMARY:
        v = np.array([r[k] for r in rows], dtype=float)
        summary[k] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
    pre = (f"The oracle planner (corrections to `{base}`, sigma {args.sigma:g}, "
           f"{args.candidates} candidates x {args.iterations} iterations, horizon "
           f"{args.horizon:g} s, re-planned every {args.replan:g} s) on CraneLift-v1, "
           f"`{args.preset}` preset, the `{args.scenarios}` set ({len(scenarios)} lifts).")
    with atomic_dir(out) as tmp:
        write_table(episodes, tmp / "episodes")
        write_table([summary], tmp / "evaluation", preamble=pre)
    atomic_write_text(out / "timing.json", json.dumps(timing, indent=2) + "\n")
    print(format_markdown([summary]), end="")
    print(f"wrote {out / 'evaluation.md'}, {out / 'episodes.csv'} and {out / 'timing.json'} "
          f"({wall:.1f} s)")
    return 0


def run_tune_v1(args: argparse.Namespace) -> int:
    from baselines.tuning_v1 import FAMILIES, TUNED_V1_PATH, merge_presets, tune_v1
    from crane_env.envs.spec import PRESETS
    from crane_env.errors import ConfigError
    from crane_env.io import atomic_write_text

    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    families = (list(FAMILIES) if args.families == "all"
                else [f.strip() for f in args.families.split(",") if f.strip()])
    for p in presets:
        if p not in PRESETS:
            raise ConfigError("--presets", f"{p!r}; allowed: {', '.join(PRESETS)}")
    for f in families:
        if f not in FAMILIES:
            raise ConfigError("--families", f"{f!r}; allowed: all, {', '.join(FAMILIES)}")
    _check_ray_args(args)
    out = _tuning_run_dir(args, "tune_v1", "tuned_v1.json", TUNED_V1_PATH)
    with _tuning_objective(args, "tune_v1_objective") as (cluster, kwargs):
        data = tune_v1(presets=presets, families=families, n_train=args.n_train,
                       popsize=args.popsize, generations=args.generations, seed=args.seed,
                       n_heldout=args.n_heldout, **kwargs)
    # the wall time is the run's: OUT/timing.json, so that tuned_v1.json is the same file
    # however and wherever it was computed
    timing = {"wall_time_s": data.pop("wall_time_s", None), "ray": cluster is not None,
              "cluster_cpus": cluster.cpus if cluster is not None else None}
    text = json.dumps(data, indent=2) + "\n"
    print(f"wrote {atomic_write_text(out / 'tuned_v1.json', text)}")
    atomic_write_text(out / "timing.json", json.dumps(timing, indent=2) + "\n")
    if args.update_shipped:  # the presets not retuned here are kept
        old = json.loads(TUNED_V1_PATH.read_text()) if TUNED_V1_PATH.exists() else None
        _replace_shipped(TUNED_V1_PATH, json.dumps(merge_presets(old, data), indent=2) + "\n")
    return 0


__all__ = ["add_parser", "policy_list", "run_evaluate", "run_plan", "run_tune", "run_tune_v1"]
