"""Cost of the oracle MPC planner (baselines/planner.py) per lift.

    .venv/bin/python benchmarks/bench_planner.py [--n 4]

Plans the first ``n`` held-out lifts of CraneLift-v1 (friction preset) with the planner of
the reports (corrections to ``tuned_v1_friction``; 3 s horizon re-planned every 1 s, 24
candidates x 2 cross-entropy iterations) and prints the wall time per lift, the rollout env steps per lift and per second, and the same
lifts' time under the best fixed profile for scale.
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
    walls, steps = [], []
    for sc in scen:
        out = plan_lift(sc, Planner(base="tuned_v1_friction", sigma=0.15))
        walls.append(out["wall_time"])
        steps.append(out["rollout_steps"])
    t0 = time.perf_counter()
    evaluate("tuned_v1_friction", scen, env_id="CraneLift-v1", progress=False)
    profile = (time.perf_counter() - t0) / len(scen)
    print(f"planner, {args.n} lifts: {np.mean(walls):.2f} s wall per lift "
          f"(range {min(walls):.2f}-{max(walls):.2f}), {np.mean(steps):.0f} rollout env steps "
          f"per lift, {np.sum(steps) / np.sum(walls):.0f} rollout env steps/s")
    print(f"the best fixed profile on the same lifts: {profile * 1e3:.1f} ms wall per lift "
          f"(batched); planner / profile: {np.mean(walls) / profile:.0f}x")


if __name__ == "__main__":
    main()
