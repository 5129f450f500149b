"""When in the lift a policy saves (or gives back) friction and contact energy: the F+C saving
against the fixed profile accumulated up to each time, for the planner's recorded lifts and
for policies flown on the same lifts.

For each lift of a round the planner flew alone (``scripts/dagger_planner.py collect``,
round 0), the planner's recorded speed references are replayed
(:class:`baselines.sensitivity.ReplayPolicy`: the recorded lift again), each ``--policy`` flies
the lift, and so does the fixed profile; a policy's saving at time t is its F+C up to t minus
the profile's up to t (each lift's own episode F+C, interpolated between control steps), the
mean over the lifts in kJ per lift.

    python scripts/saving_timeline.py --cache runs/dagger_liftoff --round 0 --count 96 \\
        --policy docs/agents_v1/friction/dagger_liftoff/student --out DIR
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def cumulative_fc(policy, scenario, preset: str) -> np.ndarray:
    """``(steps, 2)``: the lift time (s) and the episode's F+C so far (kJ) after each control
    step of ``policy`` flying ``scenario`` in a ``CraneLift-v1`` env."""
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(reward_preset=preset)
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    if hasattr(policy, "set_observation_spec"):
        policy.set_observation_spec(env.observation_spec())
    policy.reset(1)
    out = [(0.0, 0.0)]
    while True:
        obs, _, term, trunc, info = env.step(policy.act(obs[None])[0])
        out.append((float(info["time"]), float(info["ep_fc_energy"]) / 1e3))
        if term or trunc:
            return np.array(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, required=True)
    ap.add_argument("--round", type=int, default=0,
                    help="a round the planner flew alone (round 0 of a DAgger cache)")
    ap.add_argument("--count", type=int, default=None, help="its first COUNT lifts (all)")
    ap.add_argument("--policy", default="",
                    help="comma-separated policies to fly beside the planner (names or saved "
                         "policies)")
    ap.add_argument("--times", default="0.5,1,1.5,2,3,4,6,8,10,12,14,16,20",
                    help="lift times (s) of the table's rows")
    ap.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)

    import agents  # noqa: F401  (registers the loader of saved policies)
    from agents.distill import planner_round
    from baselines.base import as_policy
    from baselines.cli import policy_labels
    from baselines.evaluate import write_table
    from baselines.scenario_sets import get_scenario_set
    from baselines.sensitivity import ReplayPolicy
    from crane_env.io import atomic_dir

    try:
        times = [float(t) for t in args.times.split(",") if t.strip()]
    except ValueError:
        times = []
    if not times or any(not np.isfinite(t) or t <= 0 for t in times):
        print(f"saving_timeline: --times must be positive lift times in s, got {args.times!r}",
              file=sys.stderr)
        return 2
    if (args.out / "timeline.md").exists() and not args.force:
        print(f"saving_timeline: {args.out} holds a table; --force replaces it",
              file=sys.stderr)
        return 2
    try:
        files = planner_round(args.cache, args.round, args.count)
    except ValueError as e:
        print(f"saving_timeline: {e}", file=sys.stderr)
        return 2
    specs = [p.strip() for p in args.policy.split(",") if p.strip()]
    try:
        labels = policy_labels(specs) if specs else []
        policies = [as_policy(p) for p in specs]
    except (ValueError, FileNotFoundError) as e:
        print(f"saving_timeline: {e}", file=sys.stderr)
        return 2
    ref = f"tuned_v1_{args.preset}"
    grid = np.asarray(times)
    names = ["planner", *labels]
    total = {n: np.zeros(len(grid)) for n in names}
    recs = []
    for f in files:
        with np.load(f) as z:
            recs.append((z["actions"], int(z["train_index"])))
    train = get_scenario_set("train", max(i for _, i in recs) + 1)
    for actions, i in recs:
        sc = train[i]
        prof = cumulative_fc(as_policy(ref), sc, args.preset)
        at = lambda c: np.interp(grid, c[:, 0], c[:, 1])  # noqa: E731 (held after the end)
        for name, pol in zip(names, [ReplayPolicy(actions, ref), *policies], strict=True):
            total[name] += at(cumulative_fc(pol, sc, args.preset)) - at(prof)
        print(f"lift {i}: " + ", ".join(f"{n} {total[n][-1]:+.2f}" for n in names)
              + " kJ summed so far", flush=True)
    rows = [{"time_s": t, **{f"{n}_kJ": total[n][k] / len(files) for n in names}}
            for k, t in enumerate(times)]
    pre = (f"F+C saving against `{ref}` accumulated up to each lift time, kJ per lift, mean "
           f"over {len(files)} train lifts of round {args.round} of {args.cache} (planner: "
           f"its recorded references replayed). Command: `python scripts/saving_timeline.py "
           f"--cache {args.cache} --round {args.round}"
           + (f" --count {args.count}" if args.count else "")
           + (f" --policy {args.policy}" if specs else "") + " --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "timeline", preamble=pre)
    print((args.out / "timeline.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
