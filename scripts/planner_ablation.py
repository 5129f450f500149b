"""What the observing planner lacks: the planner handed parts of the true scenario.

The observing planner of baselines/planner.py estimates the scenario from the observation and
rebuilds its model's state by replaying the nominal model with the observed lateral state put
in. This script runs it on the first N held-out lifts of CraneLift-v1 as it is, with each group
of scenario fields taken from the truth instead (``Planner(given=...)``), with all of them, and
the oracle, and pairs every variant against the best fixed profile of the preset on the same
lifts. A group whose knowledge brings the observing planner to the oracle is what its
estimate misses; "all" equal to the oracle shows that the state reconstruction itself loses
nothing. "from 1 s": the fields only from the second plan on (the first plans the first second
of the lift from the estimate, before the load hangs in the ropes). "told com 2 mm off" and
the other "told" variants: the whole scenario, but the load slightly wrong (the centre of mass
moved by that much in a random horizontal direction, or the mass scaled; seeded by the lift's
index), which measures how exactly the oracle's saving needs the load known. "observing
ensemble 4 at 2 mm": the observing planner scoring its candidates by their mean return over
its estimate and three models with the centre of mass 2 mm from it (``Planner(ensemble=4)``).
"replanning every 0.5 s": the planner re-optimised twice a second (its second plan, at 0.5 s,
comes during the lift-off, before the observation shows the load); "reading 3 samples": its
load reading the mean of the last 3 load samples instead of 20 (``Planner(load_window=3)``); "memoryless": every plan starts
afresh from no correction instead of from the rest of the last one
(``Planner(memoryless=True)``); "continued by the student": the memoryless planner whose
rollouts the student of ``--continue-with`` flies, its candidates changing the student's
correction over the first ``--window`` s (``Planner(continue_with=..., window=...)``);
"following its elite": the planner applies its last elite's mean instead of its best plan
(``Planner(follow="elite")``); "the symmetric lift-off estimator": the estimator's reading
averaged over the lift's mirror images (``Planner(load_symmetric=True)``).

    .venv/bin/python scripts/planner_ablation.py --n 16 --out docs/agents_v1/friction/ablation

Writes OUT/ablation.{csv,md} (one row per variant: mean F+C, lift time, the paired difference
against the profile with its 95 % interval) and OUT/episodes.{csv,md} (per lift); an existing
OUT is refused unless --force. Each variant costs about 5-13 s of CPU per lift.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from baselines.evaluate import evaluate, paired, write_table
from baselines.planner import Planner, evaluate_planner
from baselines.scenario_sets import get_scenario_set
from baselines.sensitivity import shift_load
from crane_env.envs.spec import reward_kwargs
from crane_env.io import atomic_dir
from crane_env.scenario import Scenario


class Variant(NamedTuple):
    """The Scenario fields given to the observing planner (None: the oracle), the lift time
    (s) from which it has them, and the error of the load it is told: its centre of mass
    moved by ``com_error`` m, its mass scaled by ``1 +- mass_error``."""

    given: tuple[str, ...] | None
    since: float = 0.0
    com_error: float = 0.0
    mass_error: float = 0.0
    ensemble: int = 1  # models the observing planner scores its candidates on (Planner)
    replan: float = 1.0  # the planner's replanning period (s)
    load_window: int = 20  # load samples the observing planner's reading averages
    estimator: bool = False  # the observing planner's load from the lift-off load estimator
    symmetric: bool = False  # that reading averaged over the lift's mirror images (Planner)
    fine: float = 0.0  # re-planning period (s) until 1.5 s into the lift (0: `replan` always)
    extra: bool = False  # run only when named in --variants
    memoryless: bool = False  # every plan afresh, not from the rest of the last (Planner)
    continued: bool = False  # the student of --continue-with flies the rollouts (Planner)
    follow: str = "best"  # the plan it applies: its best, or its last elite's mean (Planner)

ALL = tuple(f.name for f in dataclasses.fields(Scenario))
#: the variants by name
GROUPS: dict[str, Variant] = {
    "oracle": Variant(None),
    "observing": Variant(()),
    "given com_offset": Variant(("com_offset",)),
    "given cargo_mass": Variant(("cargo_mass",)),
    "given mass and com_offset": Variant(("cargo_mass", "com_offset")),
    "given ship motion": Variant(("ship_amplitude", "ship_frequency", "ship_phase")),
    "given gaps and offset": Variant(("gap_x", "gap_y", "initial_offset")),
    "given mass and com_offset from 1 s": Variant(("cargo_mass", "com_offset"), 1.0),
    "given all": Variant(ALL),
    "told com 0.5 mm off": Variant(ALL, com_error=0.0005, extra=True),
    "told com 2 mm off": Variant(ALL, com_error=0.002, extra=True),
    "told mass 0.3 % off": Variant(ALL, mass_error=0.003, extra=True),
    "observing ensemble 4 at 2 mm": Variant((), ensemble=4, extra=True),
    "oracle replanning every 0.5 s": Variant(None, replan=0.5, extra=True),
    "observing replanning every 0.5 s": Variant((), replan=0.5, extra=True),
    "observing replanning every 0.5 s reading 3 samples": Variant((), replan=0.5,
                                                                  load_window=3, extra=True),
    "given mass and com_offset from 0.5 s replanning every 0.5 s": Variant(
        ("cargo_mass", "com_offset"), 0.5, replan=0.5, extra=True),
    "observing with the lift-off estimator replanning every 0.5 s": Variant(
        (), replan=0.5, estimator=True, extra=True),
    "observing with the lift-off estimator replanning every 0.5 s and 0.1 s until 1.5 s": Variant(
        (), replan=0.5, estimator=True, fine=0.1, extra=True),
    "observing with the symmetric lift-off estimator replanning every 0.5 s and 0.1 s until "
    "1.5 s": Variant((), replan=0.5, estimator=True, symmetric=True, fine=0.1, extra=True),
    "observing replanning every 0.5 s and 0.1 s until 1.5 s": Variant(
        (), replan=0.5, fine=0.1, extra=True),
    "oracle replanning every 0.5 s and 0.1 s until 1.5 s": Variant(
        None, replan=0.5, fine=0.1, extra=True),
    "memoryless observing with the lift-off estimator replanning every 0.5 s and 0.1 s "
    "until 1.5 s": Variant((), replan=0.5, estimator=True, fine=0.1, extra=True,
                           memoryless=True),
    "memoryless observing with the lift-off estimator replanning every 0.5 s and 0.1 s "
    "until 1.5 s continued by the student": Variant(
        (), replan=0.5, estimator=True, fine=0.1, extra=True, memoryless=True, continued=True),
    "memoryless observing with the lift-off estimator replanning every 0.5 s and 0.1 s "
    "until 1.5 s continued by the student following its elite": Variant(
        (), replan=0.5, estimator=True, fine=0.1, extra=True, memoryless=True, continued=True,
        follow="elite"),
}

#: what runs without --variants: all but the extra ones (the "told" and ensemble variants)
DEFAULT = [name for name, v in GROUPS.items() if not v.extra]


def told_scenarios(scenarios: list[Scenario], v: Variant) -> list[Scenario] | None:
    """What the planner of variant ``v`` is told about each lift (None: the truth); lift i's
    error direction and sign from ``numpy.random.default_rng(i)``."""
    if not (v.com_error or v.mass_error):
        return None
    out = []
    for i, sc in enumerate(scenarios):
        rng = np.random.default_rng(i)
        direction = rng.uniform(0.0, 2.0 * np.pi)
        sign = rng.choice((-1.0, 1.0))
        out.append(shift_load(sc, com_shift=v.com_error, direction=direction,
                              mass_factor=1.0 + sign * v.mass_error))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--n", type=int, default=16, help="held-out lifts (the first N)")
    ap.add_argument("--variants", default=",".join(DEFAULT),
                    help=(f"comma-separated, from: {', '.join(GROUPS)} (default: all but "
                          f"{', '.join(n for n in GROUPS if n not in DEFAULT)})").replace(
                              "%", "%%"))  # (argparse formats help with %: "0.3 %" broke it)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    ap.add_argument("--estimator", default="default",
                    help="the lift-off load estimator of the variants that use one (default: "
                         "the shipped baselines/load_estimator.npz)")
    ap.add_argument("--continue-with", default=None,
                    help="the saved student that flies the rollouts of the 'continued by the "
                         "student' variant (Planner.continue_with)")
    ap.add_argument("--window", type=float, default=1.0,
                    help="s of the horizon over which that variant's candidates change the "
                         "student's correction (Planner.window)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (one lift each)")
    ap.add_argument("--weights", default=None,
                    help="the planners' own reward weights, a JSON object of terms "
                         "('{\"progress\": 2.0}'); the lifts' F+C and times are measured as "
                         "always")
    args = ap.parse_args(argv)
    names = [v.strip() for v in args.variants.split(",") if v.strip()]
    bad = [v for v in names if v not in GROUPS]
    if bad or not names or args.n < 2:
        print(f"planner_ablation: --variants from {', '.join(GROUPS)} (got {bad or names}); "
              f"--n >= 2 (got {args.n})", file=sys.stderr)
        return 2
    if any(GROUPS[n].continued for n in names) and args.continue_with is None:
        print("planner_ablation: a 'continued by the student' variant needs --continue-with "
              "(a saved student's directory)", file=sys.stderr)
        return 2
    try:
        kw = reward_kwargs(args.preset, args.weights)
    except ValueError as e:
        print(f"planner_ablation: --weights: {e}", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.iterdir()) and not args.force:
        print(f"planner_ablation: {args.out} is not empty; --force replaces it",
              file=sys.stderr)
        return 2
    scen = get_scenario_set("heldout", args.n)
    ref = f"tuned_v1_{args.preset}"
    results = evaluate(ref, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False,
                       name=ref)
    for name in names:
        v = GROUPS[name]
        planner = Planner(base=ref, sigma=0.15, oracle=v.given is None, given=v.given or (),
                          given_from=v.since, ensemble=v.ensemble, replan=v.replan,
                          load_window=v.load_window,
                          load_estimator=args.estimator if v.estimator else None,
                          load_symmetric=v.symmetric,
                          fine_replan=v.fine, memoryless=v.memoryless, follow=v.follow,
                          **({"continue_with": args.continue_with, "window": args.window}
                             if v.continued else {}))
        print(f"{name} on {len(scen)} lifts", flush=True)
        results += evaluate_planner(scen, planner, env_kwargs=kw, name=name,
                                    told=told_scenarios(scen, v), jobs=args.jobs)
    pair = {(r["policy"], r["metric"]): r for r in paired(results, ref,
                                                          ("fc_energy", "lift_time"))}
    table = []
    for name in [ref, *names]:
        rows = [r for r in results if r["policy"] == name]
        row = {"variant": name, "lifts": len(rows),
               "fc_energy": sum(r["fc_energy"] for r in rows) / len(rows),
               "lift_time": sum(r["lift_time"] for r in rows) / len(rows)}
        p = pair.get((name, "fc_energy"), {})  # none for the profile itself
        nan = float("nan")
        row.update({"fc_difference": p.get("difference", nan),
                    "ci95_low": p.get("ci95_low", nan), "ci95_high": p.get("ci95_high", nan),
                    "fc_relative": p.get("relative", nan)})
        table.append(row)
    pre = (f"CraneLift-v1, `{args.preset}` preset, the first {args.n} held-out lifts (seed "
           f"10 000 + i); F+C in kJ, paired against `{ref}`. Command: `python "
           f"scripts/planner_ablation.py --preset {args.preset} --n {args.n}"
           + ("" if names == DEFAULT else f" --variants \"{','.join(names)}\"")
           + ("" if args.estimator == "default" or not any(GROUPS[n].estimator for n in names)
              else f" --estimator {args.estimator}")
           + ("" if not any(GROUPS[n].continued for n in names) else
              f" --continue-with {args.continue_with} --window {args.window:g}")
           + ("" if args.weights is None else f" --weights '{args.weights}'")
           + " --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(table, tmp / "ablation", preamble=pre)
        # the profile's and the planners' rows have different columns: write their union
        keys = list(dict.fromkeys(k for r in results for k in r))
        write_table([{k: r.get(k, float("nan")) for k in keys} for r in results],
                    tmp / "episodes")
    print((args.out / "ablation.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
