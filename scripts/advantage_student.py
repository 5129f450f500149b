"""Fit an advantage student (:class:`agents.advantage.AdvantageStudent`) on DAgger rounds
whose teacher improved on ``--student`` and kept its candidates
(``scripts/dagger_planner.py collect`` with ``--planner '{..., "continue_with": STUDENT}'``).

With ``--val-every k`` every k-th lift is first held back: the fit on the others is scored
on its plans (the share of the candidates' advantage variance explained, and the share of the
teacher's stake kept by choosing the candidate of highest fitted advantage, both in units of
each plan's spread of advantages, :func:`agents.advantage.per_plan`); the saved fit then
uses every lift::

    python scripts/advantage_student.py fit --cache runs/dagger_pi15 --rounds 15 \
        --student docs/agents_v1/friction/dagger_liftoff/student --val-every 4 \
        --save runs/adv15

``--student`` may itself be an advantage student (a teacher improving on it): the fit is
then saved as its next stage. ``scale`` copies a saved advantage student with another share
of its last stage's change flown::

    python scripts/advantage_student.py scale runs/adv15 0.25 runs/adv15_x025

Evaluate the saved student with ``crane-env evaluate --policy tuned_v1_friction,<save dir>
--env CraneLift-v1 --reward-preset friction ...``. An existing ``--save`` (or ``scale``'s
destination) is refused.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit", help="fit an advantage on collected rounds")
    f.add_argument("--cache", type=Path, required=True)
    f.add_argument("--rounds", required=True, help="comma-separated round numbers")
    f.add_argument("--student", type=Path, required=True,
                   help="the student the teacher continued with (its inputs are read)")
    f.add_argument("--save", type=Path, required=True)
    f.add_argument("--scale", type=float, default=1.0,
                   help="the share of the fitted change flown (default 1)")
    f.add_argument("--val-every", type=int, default=0)
    f.add_argument("--hidden", type=int, default=256)
    f.add_argument("--layers", type=int, default=3)
    f.add_argument("--activation", default="silu")
    f.add_argument("--epochs", type=int, default=100)
    f.add_argument("--batch-size", type=int, default=256)
    f.add_argument("--lr", type=float, default=1e-3)
    f.add_argument("--weight-decay", type=float, default=0.0)
    f.add_argument("--seed", type=int, default=0)
    c = sub.add_parser("scale", help="copy an advantage student with another last-stage scale")
    c.add_argument("source", type=Path)
    c.add_argument("scale", type=float)
    c.add_argument("dest", type=Path)
    args = ap.parse_args(argv)
    return fit_cmd(args) if args.cmd == "fit" else scale_cmd(args)


def scale_cmd(args) -> int:
    from agents.advantage import AdvantageStudent

    if args.dest.exists():
        print(f"advantage_student: {args.dest} exists; choose another destination",
              file=sys.stderr)
        return 2
    if not AdvantageStudent.looks_like(args.source):
        print(f"advantage_student: {args.source} is not an advantage student (no "
              f"advantage.pt)", file=sys.stderr)
        return 2
    try:
        pol = AdvantageStudent.load(args.source).with_scale(args.scale, name=args.dest.name)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    pol.save(args.dest)
    print(f"saved {args.source} with its last stage's scale {args.scale:g} to {args.dest}")
    return 0


def fit_cmd(args) -> int:
    from agents.advantage import (
        AdvantageStudent,
        fit_advantage,
        held_back_scores,
        load_student,
        per_plan,
        plan_samples,
    )
    from agents.distill import check_fit_settings, inputs
    from crane_env.envs.lift_v1 import CraneLiftV1Env
    from scripts.dagger_planner import _rounds

    if args.save.exists():
        print(f"advantage_student: {args.save} exists; choose another --save",
              file=sys.stderr)
        return 2
    settings = {"hidden": args.hidden, "epochs": args.epochs, "layers": args.layers,
                "activation": args.activation, "batch_size": args.batch_size, "lr": args.lr}
    try:
        check_fit_settings(**settings)
        student = load_student(args.student)
        rounds, recs = _rounds(args.cache, args.rounds)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    for r in recs:
        meta = Path(r["path"]).parent / "collect.json"
        if not meta.is_file():
            print(f"advantage_student: {meta} is missing (written when a collect call "
                  f"ends): is the round still being collected?", file=sys.stderr)
            return 2
        planner = json.loads(json.loads(meta.read_text()).get("planner") or "{}")
        if Path(str(planner.get("continue_with"))).resolve() != args.student.resolve():
            print(f"advantage_student: round {r['round']}'s teacher continued with "
                  f"{planner.get('continue_with')!r}, not --student {args.student}: its "
                  f"advantages are over another policy", file=sys.stderr)
            return 2
    env = CraneLiftV1Env(reward_preset="friction")
    env.reset(seed=0)
    student.memory.set_observation_spec(env.observation_spec())
    xs = [inputs(r["observations"], student.memory) for r in recs]
    try:
        x, lev, adv, lift = plan_samples(recs, xs)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    adv, spread = per_plan(adv)
    x, lev, adv, lift = x[spread], lev[spread], adv[spread], lift[spread]
    limit = float(planner.get("delta_max", 0.3))
    kw = dict(settings, weight_decay=args.weight_decay, seed=args.seed, limit=limit)
    val = ""
    if args.val_every > 1 and len(recs) >= args.val_every:
        held = lift % args.val_every == args.val_every - 1
        part = fit_advantage(x[~held], lev[~held], adv[~held], **kw)
        s_in = held_back_scores(part, x[~held], lev[~held], adv[~held])
        s_out = held_back_scores(part, x[held], lev[held], adv[held])
        val = (f"; held-back lifts ({len(np.unique(lift[held]))}, {int(held.sum())} plans): "
               f"explained {s_out['explained']:.1%} (fitted {s_in['explained']:.1%}), stake "
               f"kept by its best candidate {s_out['stake_kept']:.1%} (fitted "
               f"{s_in['stake_kept']:.1%})")
    model = fit_advantage(x, lev, adv, **kw)
    model["training"] = {"rounds": rounds, "lifts": len(recs), "plans": len(x),
                         "cache": str(args.cache), "student": str(args.student), **kw}
    if isinstance(student, AdvantageStudent):  # (the fit is its next stage)
        pol = student.with_stage(model, args.scale, name=args.save.name)
    else:
        pol = AdvantageStudent(student, [{"model": model, "scale": args.scale}],
                               name=args.save.name)
    pol.save(args.save)
    print(f"advantage fit on {len(recs)} lifts of rounds {rounds} ({len(x)} plans, "
          f"{model['samples']} candidates): MSE {model['loss']:.3e} against a variance "
          f"{model['target_var']:.3e}{val}; saved to {args.save} (stage {len(pol.stages)})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
