"""What the observing planner lacks: the planner handed parts of the true scenario.

The observing planner of baselines/planner.py estimates the scenario from the observation and
rebuilds its model's state by replaying the nominal model with the observed lateral state put
in. This script runs it on the first N held-out lifts of CraneLift-v1 as it is, with each group
of scenario fields taken from the truth instead (``Planner(given=...)``), with all of them, and
the oracle, and pairs every variant against the best fixed profile of the preset on the same
lifts. A group whose knowledge brings the observing planner to the oracle is what its
estimate misses; "all" equal to the oracle shows that the state reconstruction itself loses
nothing. "from 1 s": the fields only from the second plan on (the first plans the first second
of the lift from the estimate, before the load hangs in the ropes).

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

from baselines.evaluate import evaluate, paired, write_table
from baselines.planner import Planner, evaluate_planner
from baselines.scenario_sets import get_scenario_set
from crane_env.io import atomic_dir
from crane_env.scenario import Scenario

#: the variants: name -> the Scenario fields given to the observing planner (None: the
#: oracle), and the lift time (s) from which it has them
GROUPS: dict[str, tuple[tuple[str, ...] | None, float]] = {
    "oracle": (None, 0.0),
    "observing": ((), 0.0),
    "given com_offset": (("com_offset",), 0.0),
    "given cargo_mass": (("cargo_mass",), 0.0),
    "given mass and com_offset": (("cargo_mass", "com_offset"), 0.0),
    "given ship motion": (("ship_amplitude", "ship_frequency", "ship_phase"), 0.0),
    "given gaps and offset": (("gap_x", "gap_y", "initial_offset"), 0.0),
    "given mass and com_offset from 1 s": (("cargo_mass", "com_offset"), 1.0),
    "given all": (tuple(f.name for f in dataclasses.fields(Scenario)), 0.0),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--n", type=int, default=16, help="held-out lifts (the first N)")
    ap.add_argument("--variants", default=",".join(GROUPS),
                    help=f"comma-separated, from: {', '.join(GROUPS)}")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)
    names = [v.strip() for v in args.variants.split(",") if v.strip()]
    bad = [v for v in names if v not in GROUPS]
    if bad or not names or args.n < 2:
        print(f"planner_ablation: --variants from {', '.join(GROUPS)} (got {bad or names}); "
              f"--n >= 2 (got {args.n})", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.iterdir()) and not args.force:
        print(f"planner_ablation: {args.out} is not empty; --force replaces it",
              file=sys.stderr)
        return 2
    scen = get_scenario_set("heldout", args.n)
    kw = {"reward_preset": args.preset}
    ref = f"tuned_v1_{args.preset}"
    results = evaluate(ref, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False,
                       name=ref)
    for name in names:
        given, since = GROUPS[name]
        planner = Planner(base=ref, sigma=0.15, oracle=given is None, given=given or (),
                          given_from=since)
        print(f"{name} on {len(scen)} lifts", flush=True)
        results += evaluate_planner(scen, planner, env_kwargs=kw, name=name)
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
           + ("" if names == list(GROUPS) else f" --variants \"{','.join(names)}\"")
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
