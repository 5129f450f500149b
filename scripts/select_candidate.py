"""Apply the agents' selection rule to evaluation tables of the same selection lifts.

Each table is a directory written by ``crane-env evaluate ... --episodes --out DIR`` (its
``episodes.csv``, or ``episodes.csv.gz``). For every candidate policy the script prints its
F+C (``fc_energy``) paired against ``--reference`` (the relative difference and the 95 %
interval in kJ), its pace (mean lift time over full speed's on the same lifts), the pace's
one-sided 95 % upper bound (``--z`` standard errors of the paired lift-time difference to full
speed), the lifts it lost and its peak 1 ms power relative to the reference; then the rule's
choice: **the largest F+C saving whose pace bound is at most ``--limit``, with no lift
lost.** ``--plain`` judges the mean pace instead of its bound (the rule before the margin).

The tables must fly the same lifts (the paired comparison matches them by episode); the
reference and ``full_speed`` are taken from the first table holding them::

    python scripts/select_candidate.py docs/agents_v1/friction/advantage/selection \\
        docs/agents_v1/friction/advantage/selection_data28_margin --only adv16to28

exits 0 with the choice, 1 when no candidate passes, 2 on bad input.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

FULL = "full_speed"


def read_episodes(table: Path) -> list[dict]:
    """A table's per-lift rows (``episodes.csv`` or ``episodes.csv.gz``): policy, episode,
    success, F+C, lift time and peak 1 ms power; ValueError naming what is missing."""
    plain, packed = table / "episodes.csv", table / "episodes.csv.gz"
    if plain.is_file():
        f = open(plain, newline="")
    elif packed.is_file():
        f = gzip.open(packed, "rt", newline="")
    else:
        raise ValueError(f"{table} has no episodes.csv or episodes.csv.gz (evaluate with "
                         f"--episodes)")
    with f:
        rows = list(csv.DictReader(f))
    need = ("policy", "episode", "success", "fc_energy", "lift_time", "peak_power_1ms")
    if not rows or any(k not in rows[0] for k in need):
        raise ValueError(f"{table}: the per-lift table needs the columns {', '.join(need)} "
                         f"(a CraneLift-v1 evaluation)")
    return [{"policy": r["policy"], "episode": int(r["episode"]),
             "success": r["success"] == "True", "fc_energy": float(r["fc_energy"]),
             "lift_time": float(r["lift_time"]), "peak_power_1ms": float(r["peak_power_1ms"])}
            for r in rows]


def candidates(tables: list[Path], reference: str = "tuned_v1_friction", z: float = 1.645,
               only: str = "") -> list[dict]:
    """One row per candidate policy of ``tables`` (the first table flying it; the reference,
    full speed and names without ``only`` left out), with ``fc_relative``, ``fc_ci95``,
    ``fc_difference``, ``pace``, ``pace_bound``, ``lost``, ``peak_power_relative`` and
    ``table``."""
    from baselines.evaluate import paired

    per = [(t, read_episodes(t)) for t in tables]
    fixed = {}
    for name in (reference, FULL):
        holders = [rows for _, rows in per if any(r["policy"] == name for r in rows)]
        if not holders:
            raise ValueError(f"no table holds {name!r}; evaluate it beside the candidates "
                             f"on the same lifts")
        fixed[name] = [r for r in holders[0] if r["policy"] == name]
    out, seen = [], {reference, FULL}
    for table, rows in per:
        for name in dict.fromkeys(r["policy"] for r in rows):
            if name in seen or only not in name:
                continue
            seen.add(name)
            mine = [r for r in rows if r["policy"] == name]
            try:
                f, k = paired(mine + fixed[reference], reference,
                              ("fc_energy", "peak_power_1ms"))
                t = paired(mine + fixed[FULL], FULL, ("lift_time",))[0]
            except ValueError as e:
                raise ValueError(f"{table}: {e} (the tables must fly the same lifts)") from None
            m = t["reference_mean"]
            out.append({"policy": name, "table": str(table), "fc_relative": f["relative"],
                        "fc_difference": f["difference"],
                        "fc_ci95": (f["ci95_low"], f["ci95_high"]),
                        "pace": t["policy_mean"] / m,
                        "pace_bound": (m + t["difference"] + z * t["se"]) / m,
                        "lost": sum(not r["success"] for r in mine),
                        "peak_power_relative": k["relative"]})
    return out


def choose(rows: list[dict], limit: float = 1.05, plain: bool = False) -> dict | None:
    """The candidate of largest F+C saving within the pace limit (its bound, or its mean
    with ``plain``) with no lift lost; None when none passes."""
    key = "pace" if plain else "pace_bound"
    ok = [r for r in rows if r[key] <= limit and r["lost"] == 0]
    return min(ok, key=lambda r: r["fc_difference"]) if ok else None


def markdown(rows: list[dict]) -> str:
    lines = ["| policy | F+C | lift time / full speed | its 95 % bound | lost | peak 1 ms power |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lo, hi = r["fc_ci95"]
        fc = f"{100 * r['fc_relative']:+.1f} % [{lo:+.3f}, {hi:+.3f}]".replace("+-", "-")
        lines.append(f"| `{r['policy']}` | {fc} | {r['pace']:.4f} | {r['pace_bound']:.4f} | "
                     f"{r['lost']} | {100 * r['peak_power_relative']:+.1f} % |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tables", type=Path, nargs="+")
    ap.add_argument("--reference", default="tuned_v1_friction")
    ap.add_argument("--limit", type=float, default=1.05,
                    help="the most lift time over full speed's (default 1.05)")
    ap.add_argument("--z", type=float, default=1.645,
                    help="standard errors in the pace's bound (default 1.645: one-sided 95 %%)")
    ap.add_argument("--plain", action="store_true",
                    help="judge the mean pace, not its bound")
    ap.add_argument("--only", default="", help="only candidates whose name holds this")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.limit) and args.limit >= 1.0):
        print(f"select_candidate: --limit must be a finite number of at least 1, got "
              f"{args.limit}", file=sys.stderr)
        return 2
    if not (math.isfinite(args.z) and args.z >= 0.0):
        print(f"select_candidate: --z must be finite and non-negative, got {args.z}",
              file=sys.stderr)
        return 2
    try:
        rows = candidates(args.tables, args.reference, args.z, args.only)
    except ValueError as e:
        print(f"select_candidate: {e}", file=sys.stderr)
        return 2
    print(markdown(rows))
    pick = choose(rows, args.limit, args.plain)
    what = "mean pace" if args.plain else "pace bound"
    if pick is None:
        print(f"\nno candidate has its {what} within {args.limit:g} x and no lift lost")
        return 1
    print(f"\nchosen ({what} within {args.limit:g} x, no lift lost, the largest F+C saving): "
          f"{pick['policy']} ({100 * pick['fc_relative']:+.1f} % at {pick['pace']:.4f} x, "
          f"bound {pick['pace_bound']:.4f} x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
