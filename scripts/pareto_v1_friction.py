"""One Pareto figure of every friction-preset policy measured on the held-out lifts: the
profiles, the agents and the planners, from their committed per-lift tables.

    .venv/bin/python scripts/pareto_v1_friction.py --out docs/agents_v1/friction/pareto_all

Each point is a policy's mean lift time against its mean F+C (left) and its mean 1 ms peak
motor power (right) over the held-out lifts (seeds 10 000 + i) of its table: the first 256
for all but the two planners of the main report, which flew the first 64 (hollow markers;
their means are over those 64 only, so compare them with the fixed profile's mean on the same
64, also drawn). Writes OUT/points.csv, OUT/points.md and OUT/pareto.png, each atomically;
an OUT that holds them is refused unless ``--force``.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from crane_env.io import atomic_write_text  # noqa: E402

F = "docs/agents_v1/friction"
PLANNER = "observing with the lift-off estimator replanning every 0.5 s and 0.1 s until 1.5 s"
#: (label, kind, per-lift table, its policy column value, lifts)
SOURCES: tuple[tuple[str, str, str, str, int], ...] = (
    ("full speed", "profile", f"{F}/episodes.csv", "full_speed", 256),
    ("v0 tuned profile", "profile", f"{F}/episodes.csv", "tuned", 256),
    ("best fixed profile (trapezoid)", "profile", f"{F}/episodes.csv", "tuned_v1_friction", 256),
    ("linear ramp, tuned", "profile", f"{F}/episodes.csv", "tuned_v1_friction_linear_ramp", 256),
    ("s-curve, tuned", "profile", f"{F}/episodes.csv", "tuned_v1_friction_s_curve", 256),
    ("wall-aware, tuned", "profile", f"{F}/episodes.csv", "tuned_v1_friction_wall_aware", 256),
    ("mass-scheduled, tuned", "profile", f"{F}/episodes.csv", "tuned_v1_friction_mass_scheduled",
     256),
    ("PPO agent (ppo_v1_friction)", "agent", f"{F}/episodes.csv", "ppo_v1_friction", 256),
    ("DAgger student", "agent", f"{F}/dagger_liftoff/heldout/episodes.csv", "student", 256),
    ("DAgger residual agent (dagger_v1_friction)", "agent",
     f"{F}/own_flights/heldout_w125/episodes.csv", "r12_elite_stake", 256),
    ("advantage agent (advantage_v1_friction)", "agent",
     f"{F}/advantage/heldout1024_data30/episodes.csv.gz", "advantage_v1_friction", 256),
    ("observing planner, lift-off estimator", "planner",
     f"{F}/dagger_liftoff_more/teacher/episodes.csv", PLANNER, 256),
    ("the same, memoryless", "planner", f"{F}/dagger_liftoff_more/teacher_memoryless/episodes.csv",
     f"memoryless {PLANNER}", 256),
    ("the same, improving on the student", "planner", f"{F}/own_flights/teacher/episodes.csv",
     f"memoryless {PLANNER} continued by the student", 256),
    ("best fixed profile, first 64", "profile", f"{F}/episodes.csv", "tuned_v1_friction", 64),
    ("oracle planner (64)", "planner", f"{F}/planner_episodes.csv", "planner_oracle", 64),
    ("observing planner (64)", "planner", f"{F}/planner_episodes.csv", "planner_observing", 64),
)
COLUMNS = ("label", "kind", "lifts", "lift_time", "fc_energy", "peak_power_1ms", "table",
           "policy")


def points(root: Path = ROOT) -> list[dict]:
    """One row per source: the means over its first ``lifts`` episodes (all successes)."""
    rows = []
    for label, kind, table, policy, lifts in SOURCES:
        opener = gzip.open if table.endswith(".gz") else open
        with opener(root / table, "rt") as f:
            eps = sorted((r for r in csv.DictReader(f) if r["policy"] == policy),
                         key=lambda r: int(r["episode"]))
        eps = [r for r in eps if int(r["episode"]) < lifts]
        if [int(r["episode"]) for r in eps] != list(range(lifts)):
            raise ValueError(f"{table}: {policy!r} lacks some of the first {lifts} lifts")
        if not all(r["success"] == "True" for r in eps):
            raise ValueError(f"{table}: {policy!r} lost a lift; its mean time is not comparable")
        mean = {k: float(np.mean([float(r[k]) for r in eps]))
                for k in ("lift_time", "fc_energy", "peak_power_1ms")}
        rows.append({"label": label, "kind": kind, "lifts": lifts, **mean, "table": table,
                     "policy": policy})
    return rows


def figure(rows: list[dict], path: Path) -> None:
    """:func:`scripts.v1_report.pareto` of ``rows``, coloured by kind, hollow for 64 lifts."""
    from scripts.v1_report import pareto

    colours = {"profile": "tab:gray", "agent": "tab:blue", "planner": "tab:red"}

    def style(r):
        c = colours[r["kind"]]
        return {"color": c, "facecolors": c if r["lifts"] == 256 else "none"}

    pareto(rows, path, "friction", label=lambda r: r["label"], style=style, figsize=(13, 5),
           fontsize=6.5,
           title="CraneLift-v1, friction preset: means over 256 held-out lifts (hollow: the "
                 "first 64); grey profiles, blue agents, red planners")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an earlier figure in OUT")
    args = ap.parse_args(argv)
    names = ("points.csv", "points.md", "pareto.png")
    there = [n for n in names if (args.out / n).exists()]
    if there and not args.force:
        print(f"pareto_v1_friction: {args.out} holds {', '.join(there)}; --force replaces them",
              file=sys.stderr)
        return 2
    try:
        rows = points()
    except (OSError, ValueError) as e:
        print(f"pareto_v1_friction: {e}", file=sys.stderr)
        return 2
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    md = ["| policy | lifts | lift time (s) | F+C (kJ) | peak 1 ms power (kW) |",
          "|---|---:|---:|---:|---:|"]
    md += [f"| {r['label']} | {r['lifts']} | {r['lift_time']:.2f} | {r['fc_energy']:.3f} | "
           f"{r['peak_power_1ms']:.1f} |" for r in rows]
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "points.csv", buf.getvalue())
    atomic_write_text(args.out / "points.md", "\n".join(md) + "\n")
    figure(rows, args.out / "pareto.png")
    print("\n".join(md))
    print(f"wrote {args.out}/points.csv, points.md and pareto.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
