"""Paired comparison of the committed agents with the tuned baseline on one scenario set:
mean friction + contact energy, lift time, and the per-lift paired difference with its standard
error (the "Larger samples" table of docs/agents.md).

    .venv/bin/python scripts/agent_paired.py --set heldout --n 256
    .venv/bin/python scripts/agent_paired.py --set second --n 64     # scenario_set(n, 800000)
"""

from __future__ import annotations

import argparse

import numpy as np

from agents.demo import committed_agents
from agents.envs import heldout_scenarios, scenario_set
from agents.policy import SB3Policy
from baselines.evaluate import evaluate

SECOND_SET_SEED = 800000  # used by no training or evaluation run


def _fc(rows) -> np.ndarray:
    return np.array([r["friction_energy"] + r["contact_energy"] for r in rows])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", choices=("heldout", "second"), default="heldout")
    ap.add_argument("--n", type=int, default=256)
    args = ap.parse_args(argv)
    sc = (heldout_scenarios(args.n) if args.set == "heldout"
          else scenario_set(args.n, SECOND_SET_SEED))
    base = evaluate("tuned", sc, progress=False)
    fb = _fc(base)
    print(f"{args.set}, {args.n} lifts; tuned: F+C {fb.mean():.3f} kJ, lift time "
          f"{np.mean([r['lift_time'] for r in base]):.2f} s, success "
          f"{np.mean([r['success'] for r in base]):.2f}")
    for run in committed_agents():
        pol = SB3Policy(run)
        rows = evaluate(pol, sc, progress=False, name=f"{pol.algo}_agent")
        d = _fc(rows) - fb
        print(f"{pol.algo}_agent: F+C {_fc(rows).mean():.3f} kJ ({d.mean() / fb.mean():+.1%}), "
              f"lift time {np.mean([r['lift_time'] for r in rows]):.2f} s, success "
              f"{np.mean([r['success'] for r in rows]):.2f}; paired {d.mean():+.3f} +- "
              f"{d.std(ddof=1) / np.sqrt(len(d)):.3f} kJ (SE), better in {(d < 0).sum()} of "
              f"{len(d)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
