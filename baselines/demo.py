"""The baselines' section of ``crane-env demo`` (``make demo``)."""

from __future__ import annotations

import time
from pathlib import Path


def demo_section(out: Path) -> None:
    """Print a compact comparison of every baseline on the ``table3`` lifts and write it to
    ``out/baselines.md`` and ``out/baselines.csv`` (a few seconds)."""
    from baselines.evaluate import evaluate, summarize, write_table
    from baselines.profiles import BASELINES, TUNED_PATH
    from baselines.scenario_sets import get_scenario_set

    t0 = time.time()
    scenarios = get_scenario_set("table3")
    names = [b for b in BASELINES if b != "tuned" or TUNED_PATH.exists()]
    results = []
    for name in names:
        results.extend(evaluate(name, scenarios, progress=False))
    rows = summarize(results)
    cols = ("policy", "success_rate", "lift_time", "friction_energy", "contact_energy",
            "peak_motor_power", "peak_contact_force", "objective")
    short = [{k: r[k] for k in cols} for r in rows]
    print("Hoist-profile baselines on the six Table 3 lifts (fast env; means over the lifts):")
    head = (f"  {'policy':<12} {'success':>7} {'time s':>7} {'friction kJ':>11} "
            f"{'contact kJ':>10} {'P_max kW':>8} {'F_max kN':>8} {'J kJ':>6}")
    print(head)
    for r in short:
        print(f"  {r['policy']:<12} {r['success_rate']:7.2f} {r['lift_time']:7.2f} "
              f"{r['friction_energy']:11.3f} {r['contact_energy']:10.3f} "
              f"{r['peak_motor_power']:8.1f} {r['peak_contact_force']:8.1f} "
              f"{r['objective']:6.3f}")
    from crane_env.io import atomic_dir

    out = Path(out)
    with atomic_dir(out) as tmp:
        write_table(rows, tmp / "baselines", preamble="Baselines on the `table3` set (fast env).")
    print(f"  ({time.time() - t0:.1f} s; J = friction + contact kJ + 0.1 kJ/s beyond 15 s; "
          f"held-out table: docs/baselines/heldout.md; wrote {out / 'baselines.md'})\n")


__all__ = ["demo_section"]
