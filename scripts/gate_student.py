"""Fit a lift-off gate on a distilled student (:class:`agents.gate.GatedStudent`).

``fly``: fly the student with one fixed scale of its correction from its lift-off reading on
(scale 1: the student; 0: the base profile from then on) over drawn training lifts (the
``train`` distribution, seeds ``--seed + i``), and keep each lift's F+C, lift time, success and
the student's inputs at the decision::

    python scripts/gate_student.py fly --student DIR --scale 0 --seed 30000 --n 4096 \
        --out runs/gate/x0.npz

``fit``: from the flights of the scales (one of them 1, all on the same lifts), fit one
regression per scale of its F+C difference to scale 1 from those inputs; print how well the
regressions and the gate do on the last ``--check`` lifts when fitted on the others; then fit
on all the lifts and save the gated student::

    python scripts/gate_student.py fit --student DIR --flights runs/gate/x0.npz \
        runs/gate/x1.npz --save runs/gate/gated

``table``: the flights of the scales as tables (every lift, and per scale the F+C and lift
time paired against scale 1)::

    python scripts/gate_student.py table --flights runs/gate/x*.npz --out DIR

None of them overwrites an existing file or directory.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.distill import DistilledPolicy, check_fit_settings, fit, predict  # noqa: E402
from agents.gate import GatedStudent, check_scales  # noqa: E402
from crane_env.io import atomic_dir, atomic_write_bytes, file_sha256  # noqa: E402

# seeds the gate must not be fitted on: the held-out lifts and the selection lifts of
# docs/agents_v1/friction/own_flights (each 1024 long)
RESERVED = ((10_000, 1024), (600_000, 1024))


def _refuse_reserved(seed: int, n: int) -> None:
    for s0, m in RESERVED:
        if seed < s0 + m and s0 < seed + n:
            raise SystemExit(f"error: seeds {seed}..{seed + n - 1} overlap the reserved lifts "
                             f"{s0}..{s0 + m - 1} (held-out or selection); choose another "
                             "--seed")


def fly(args) -> int:
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set

    out = Path(args.out)
    if out.exists():
        raise SystemExit(f"error: {out} exists; the flights are not overwritten")
    if args.n < 1:
        raise SystemExit(f"error: --n must be at least 1, got {args.n}")
    _refuse_reserved(args.seed, args.n)
    student = DistilledPolicy.load(args.student)
    pol = GatedStudent(student, fixed=args.scale, record=True)
    rows = evaluate(pol, get_scenario_set("train", args.n, seed=args.seed), seed=args.seed,
                    env_kwargs={"reward_preset": "friction"}, progress=False,
                    env_id="CraneLift-v1", name=pol.name)
    n_in = int(student.model["n_in"])
    x = np.full((args.n, n_in), np.nan)
    for i, xi in pol.decisions.items():
        if i < args.n:
            x[i] = xi
    buf = io.BytesIO()
    np.savez(buf, fc=np.array([r["fc_energy"] for r in rows]),
             lift_time=np.array([r["lift_time"] for r in rows], dtype=float),
             success=np.array([r["success"] for r in rows]), x=x, scale=args.scale,
             seed=args.seed, n=args.n,
             student_sha256=file_sha256(Path(args.student) / "distilled.pt"))
    atomic_write_bytes(out, buf.getvalue())
    ok = np.array([r["success"] for r in rows])
    print(f"scale {args.scale:g}: {args.n} lifts (seeds {args.seed}+i), {ok.sum()} succeeded, "
          f"{np.isfinite(x[:, 0]).sum()} decided; F+C {np.mean([r['fc_energy'] for r in rows]):.4f}"
          f" kJ -> {out}")
    return 0


def _load_flights(paths, student_dir) -> tuple[tuple[float, ...], dict, np.ndarray]:
    digest = file_sha256(Path(student_dir) / "distilled.pt")
    flights = {}
    for p in paths:
        d = np.load(p)
        if str(d["student_sha256"]) != digest:
            raise SystemExit(f"error: {p} was flown by another student than {student_dir}")
        flights[float(d["scale"])] = d
    try:
        scales = check_scales(sorted(flights))
    except ValueError as e:
        raise SystemExit(f"error: --flights: {e}") from None
    ref = flights[1.0]
    for s, d in flights.items():
        if int(d["seed"]) != int(ref["seed"]) or int(d["n"]) != int(ref["n"]):
            raise SystemExit(f"error: the flights of scale {s:g} are of other lifts (seeds "
                             f"{int(d['seed'])}+i, {int(d['n'])}) than scale 1's "
                             f"({int(ref['seed'])}+i, {int(ref['n'])})")
        if not np.array_equal(d["x"], ref["x"], equal_nan=True):
            raise SystemExit(f"error: the decision inputs of scale {s:g} differ from scale 1's: "
                             "the flights must agree until the decision")
    keep = np.isfinite(ref["x"][:, 0])
    for d in flights.values():
        keep &= d["success"]
    return scales, flights, keep


def _gate_figures(scales, pred: np.ndarray, fc: np.ndarray, margin: float) -> np.ndarray:
    """The F+C of each lift flown by the gate on predictions ``pred`` (n, len(scales))."""
    best = np.argmin(pred, axis=1)
    take = pred[np.arange(len(pred)), best] < -margin
    choice = np.where(take, best, scales.index(1.0))
    return fc[np.arange(len(fc)), choice], choice


def fit_gate(args) -> int:
    save = Path(args.save)
    if save.exists():
        raise SystemExit(f"error: {save} exists; a gated student is not overwritten")
    try:
        check_fit_settings(hidden=args.hidden, epochs=args.epochs, layers=args.layers,
                           activation=args.activation, batch_size=args.batch_size, lr=args.lr)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None
    if not np.isfinite(args.margin):
        raise SystemExit(f"error: --margin must be finite, got {args.margin}")
    scales, flights, keep = _load_flights(args.flights, args.student)
    idx = np.flatnonzero(keep)
    if args.check < 0 or len(idx) - args.check < 8:
        raise SystemExit(f"error: --check must leave at least 8 of the {len(idx)} lifts to fit "
                         f"on, got {args.check}")
    x = flights[1.0]["x"][idx]
    fc = np.stack([flights[s]["fc"][idx] for s in scales], axis=1)
    lt = np.stack([flights[s]["lift_time"][idx] for s in scales], axis=1)
    ref = scales.index(1.0)
    y = fc - fc[:, [ref]]
    kw = dict(limit=args.limit, hidden=args.hidden, layers=args.layers, epochs=args.epochs,
              lr=args.lr, weight_decay=args.weight_decay, activation=args.activation,
              batch_size=args.batch_size, seed=args.fit_seed)

    def models_on(rows):
        return {str(s): fit(x[rows], y[rows, j], **kw) for j, s in enumerate(scales)
                if s != 1.0}

    print(f"{len(idx)} lifts ({(~keep).sum()} without a decision or a success left out); "
          f"mean F+C by scale: " + ", ".join(f"{s:g}: {fc[:, j].mean():.4f} kJ"
                                              for j, s in enumerate(scales)))
    if args.check:
        tr, te = np.arange(len(idx) - args.check), np.arange(len(idx) - args.check, len(idx))
        models = models_on(tr)
        pred = np.zeros((len(te), len(scales)))
        for j, s in enumerate(scales):
            if s != 1.0:
                pred[:, j] = predict(models[str(s)], x[te])
                r2 = 1.0 - np.mean((pred[:, j] - y[te, j]) ** 2) / np.var(y[te, j])
                print(f"  scale {s:g}: F+C minus the student's on the {len(te)} held-back lifts "
                      f"{y[te, j].mean():+.4f} kJ; its regression explains {100 * r2:.1f} % "
                      f"of its variance")
        got, choice = _gate_figures(scales, pred, fc[te], args.margin)
        base = fc[te, ref].mean()
        oracle = fc[te].min(axis=1).mean()
        t = lt[te][np.arange(len(te)), choice].mean()
        print(f"  the gate (margin {args.margin:g} kJ) on them: F+C {got.mean():.4f} kJ against "
              f"the student's {base:.4f} ({100 * (got.mean() / base - 1):+.1f} %; the best scale "
              f"per lift {100 * (oracle / base - 1):+.1f} %), lift time {t:.3f} s against "
              f"{lt[te, ref].mean():.3f}; scales chosen "
              + ", ".join(f"{s:g}: {(choice == j).sum()}" for j, s in enumerate(scales)))
    models = models_on(np.arange(len(idx)))
    gate = {"scales": list(scales), "models": models, "margin": float(args.margin),
            "flights": {"seed": int(flights[1.0]["seed"]), "n": int(flights[1.0]["n"]),
                        "lifts": int(len(idx))},
            "fit": {k: v for k, v in kw.items()}}
    student = DistilledPolicy.load(args.student)
    with atomic_dir(save) as tmp:
        GatedStudent(student, gate, name=save.name).save(tmp)
        (tmp / "gate.json").write_text(json.dumps(
            {"scales": list(scales), "margin": float(args.margin), "fit": gate["fit"],
             "flights": gate["flights"], "student": str(args.student)}, indent=2) + "\n")
    print(f"saved {save}")
    return 0


def scale_rows(flights: dict[float, Any]) -> list[dict]:
    """Per scale of ``flights`` (scale -> the arrays of one ``fly`` output: ``fc``,
    ``lift_time``, ``success``): the lifts, the successes, and the F+C and lift time paired
    against scale 1 on the lifts both flew to success (``baselines.evaluate.mean_ci``)."""
    from baselines.evaluate import mean_ci

    ref = flights[1.0]
    rows = []
    for s in sorted(flights):
        d = flights[s]
        both = np.asarray(d["success"], bool) & np.asarray(ref["success"], bool)
        row = {"scale": s, "lifts": int(len(d["fc"])), "succeeded": int(np.sum(d["success"])),
               "paired_lifts": int(both.sum())}
        for key in ("fc", "lift_time"):
            a, b = np.asarray(d[key], float)[both], np.asarray(ref[key], float)[both]
            mean, se, lo, hi = mean_ci(a - b)
            row.update({f"{key}_mean": float(a.mean()), f"{key}_student": float(b.mean()),
                        f"{key}_difference": mean, f"{key}_ci95_low": lo,
                        f"{key}_ci95_high": hi, f"{key}_relative": mean / float(b.mean())})
        rows.append(row)
    return rows


def _digits(v) -> np.ndarray:
    return np.array([float(f"{x:.6g}") for x in np.asarray(v, float)])


def table(args) -> int:
    """``flights.csv.gz`` (every lift of every scale) and ``scales.csv`` / ``scales.md``
    (:func:`scale_rows`) in ``--out``."""
    import csv
    import gzip

    out = Path(args.out)
    names = ("flights.csv.gz", "scales.csv", "scales.md")
    clash = [n for n in names if (out / n).exists()]
    if clash:
        raise SystemExit(f"error: {out} already holds {', '.join(clash)}; not overwritten")
    flights = {}
    for p in args.flights:
        d = np.load(p)
        # (to 6 digits, as flights.csv.gz keeps them: the tables are those of that file)
        flights[float(d["scale"])] = {
            "fc": _digits(d["fc"]), "lift_time": _digits(d["lift_time"]),
            "success": d["success"], "seed": d["seed"]}
    try:
        check_scales(sorted(flights))
    except ValueError as e:
        raise SystemExit(f"error: --flights: {e}") from None
    if (len({len(d["fc"]) for d in flights.values()}) != 1
            or len({int(d["seed"]) for d in flights.values()}) != 1):
        raise SystemExit("error: --flights: the flights are of different lifts")
    rows = scale_rows(flights)
    seed = int(flights[1.0]["seed"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["scale", "lift", "seed", "success", "fc_energy", "lift_time"])
    for s in sorted(flights):
        d = flights[s]
        for i in range(len(d["fc"])):
            w.writerow([f"{s:g}", i, seed + i, bool(d["success"][i]), f"{d['fc'][i]:.6g}",
                        f"{d['lift_time'][i]:.6g}"])
    gz = io.BytesIO()
    with gzip.GzipFile(fileobj=gz, mode="wb", mtime=0) as fh:
        fh.write(buf.getvalue().encode())
    cbuf = io.StringIO()
    cw = csv.DictWriter(cbuf, fieldnames=list(rows[0]), lineterminator="\n")
    cw.writeheader()
    cw.writerows(rows)
    md = ["| scale | succeeded | F+C (kJ) | F+C against the student (kJ) | lift time (s) | "
          "against the student (s) |", "|---:|---:|---:|---|---:|---|"]
    for r in rows:
        md.append(f"| {r['scale']:g} | {r['succeeded']} / {r['lifts']} | {r['fc_mean']:.4f} | "
                  f"{r['fc_difference']:+.4f} [{r['fc_ci95_low']:+.4f}, "
                  f"{r['fc_ci95_high']:+.4f}], {100 * r['fc_relative']:+.1f} % | "
                  f"{r['lift_time_mean']:.3f} | {r['lift_time_difference']:+.3f} "
                  f"[{r['lift_time_ci95_low']:+.3f}, {r['lift_time_ci95_high']:+.3f}] |")
    atomic_write_bytes(out / "flights.csv.gz", gz.getvalue())
    atomic_write_bytes(out / "scales.csv", cbuf.getvalue().encode())
    atomic_write_bytes(out / "scales.md", ("\n".join(md) + "\n").encode())
    print("\n".join(md))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fly", help="fly one fixed scale over training lifts")
    f.add_argument("--student", required=True)
    f.add_argument("--scale", type=float, required=True)
    f.add_argument("--seed", type=int, default=30_000)
    f.add_argument("--n", type=int, default=4096)
    f.add_argument("--out", required=True)
    g = sub.add_parser("fit", help="fit the gate's regressions and save the gated student")
    g.add_argument("--student", required=True)
    g.add_argument("--flights", nargs="+", required=True)
    g.add_argument("--save", required=True)
    g.add_argument("--margin", type=float, default=0.0, help="kJ a scale must be predicted "
                   "to save before the gate leaves the student (default 0)")
    g.add_argument("--check", type=int, default=1024, help="lifts held back to score the fit "
                   "(the last ones; 0: none)")
    g.add_argument("--limit", type=float, default=5.0, help="bound of a prediction (kJ)")
    g.add_argument("--hidden", type=int, default=64)
    g.add_argument("--layers", type=int, default=2)
    g.add_argument("--activation", default="silu")
    g.add_argument("--epochs", type=int, default=200)
    g.add_argument("--batch-size", type=int, default=256)
    g.add_argument("--lr", type=float, default=1e-3)
    g.add_argument("--weight-decay", type=float, default=0.01)
    g.add_argument("--fit-seed", type=int, default=0)
    t = sub.add_parser("table", help="the flights of the scales as tables")
    t.add_argument("--flights", nargs="+", required=True)
    t.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "table":
        return table(args)
    if args.cmd == "fly":
        try:
            check_scales([args.scale, 1.0 if args.scale != 1.0 else 0.0])
        except ValueError as e:
            raise SystemExit(f"error: --scale: {e}") from None
        return fly(args)
    return fit_gate(args)


if __name__ == "__main__":
    sys.exit(main())
