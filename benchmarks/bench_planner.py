"""Cost of the MPC planners (baselines/planner.py) per lift: the oracle and the observing one.

    .venv/bin/python benchmarks/bench_planner.py [--n 4]

Plans the first ``n`` held-out lifts of CraneLift-v1 (friction preset) with the planner of
the reports (corrections to ``tuned_v1_friction``; 3 s horizon re-planned every 1 s, 24
candidates x 2 cross-entropy iterations), once as the oracle and once observing (which also
replays the nominal model through the applied actions at each plan), and prints for each the
wall time per lift, the rollout env steps per lift and per second, and the same lifts' time
under the best fixed profile for scale.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from baselines.evaluate import evaluate
from baselines.planner import Planner, plan_lift
from baselines.scenario_sets import get_scenario_set


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4)
    args = ap.parse_args()
    scen = get_scenario_set("heldout", args.n)
    plan_lift(scen[0], Planner(horizon=0.2, replan=0.1, candidates=2, elite=1, iterations=1),
              max_steps=2)  # compile
    t0 = time.perf_counter()
    evaluate("tuned_v1_friction", scen, env_id="CraneLift-v1", progress=False)
    profile = (time.perf_counter() - t0) / len(scen)
    print(f"the best fixed profile on the same lifts: {profile * 1e3:.1f} ms wall per lift "
          "(batched)")
    for oracle in (True, False):
        walls, steps = [], []
        for sc in scen:
            out = plan_lift(sc, Planner(base="tuned_v1_friction", sigma=0.15, oracle=oracle))
            walls.append(out["wall_time"])
            steps.append(out["rollout_steps"])
        kind = "oracle" if oracle else "observing"
        print(f"{kind} planner, {args.n} lifts: {np.mean(walls):.2f} s wall per lift "
              f"(range {min(walls):.2f}-{max(walls):.2f}), {np.mean(steps):.0f} rollout env "
              f"steps per lift, {np.sum(steps) / np.sum(walls):.0f} rollout env steps/s, "
              f"{np.mean(walls) / profile:.0f}x the profile")


if __name__ == "__main__":
    main()
