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

``fit --seeds 0,1,2`` fits one advantage per seed and saves their ensemble (the stage flies
the maximiser of their mean, :func:`agents.advantage.advantage_ensemble`); with
``--val-every`` each seed's held-back scores are printed and the ensemble's. ``member``
copies such a student with the ensemble replaced by one member (one seed's fit alone)::

    python scripts/advantage_student.py member runs/adv_e3 0 runs/adv_e3_seed0

``curve`` scores fits on more and more of the lifts not held back on the same held-back
lifts (how the fit's reach grows with its lifts)::

    python scripts/advantage_student.py curve --cache runs/dagger_pi16 --rounds 16,18 \
        --student agents/trained/dagger_v1_friction --hidden 64 --layers 2 --weight-decay 0.1 \
        --sizes 18,36,72,144,288

``form`` says how well the quadratic form fits each plan's own candidates alone (least
squares per plan), the bound on what the form lets a fit of the state reach::

    python scripts/advantage_student.py form --cache runs/dagger_pi16 --rounds 16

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
    _fit_options(f)
    f.add_argument("--save", type=Path, required=True)
    f.add_argument("--scale", type=float, default=1.0,
                   help="the share of the fitted change flown (default 1)")
    f.add_argument("--val-every", type=int, default=0)
    f.add_argument("--seeds", default=None,
                   help="comma-separated seeds: fit one advantage per seed and fly the "
                        "maximiser of their mean (an ensemble); replaces --seed")
    k = sub.add_parser("curve", help="held-back scores of fits on more and more lifts")
    _fit_options(k)
    k.add_argument("--sizes", required=True,
                   help="comma-separated numbers of lifts to fit on, each at most the lifts "
                        "not held back")
    k.add_argument("--val-every", type=int, default=4,
                   help="every k-th lift is held back and scores every fit (default 4)")
    c = sub.add_parser("scale", help="copy an advantage student with another last-stage scale")
    c.add_argument("source", type=Path)
    c.add_argument("scale", type=float)
    c.add_argument("dest", type=Path)
    e = sub.add_parser("member", help="copy an advantage student with its last stage's "
                       "ensemble replaced by one of its members")
    e.add_argument("source", type=Path)
    e.add_argument("index", type=int)
    e.add_argument("dest", type=Path)
    q = sub.add_parser("form", help="how well a quadratic fits each plan's candidates alone")
    q.add_argument("--cache", type=Path, required=True)
    q.add_argument("--rounds", required=True, help="comma-separated round numbers")
    args = ap.parse_args(argv)
    return {"fit": fit_cmd, "scale": scale_cmd, "form": form_cmd, "curve": curve_cmd,
            "member": member_cmd}[args.cmd](args)


def _fit_options(f) -> None:
    """The data and network options of ``fit`` and ``curve``."""
    f.add_argument("--cache", type=Path, required=True)
    f.add_argument("--rounds", required=True, help="comma-separated round numbers")
    f.add_argument("--student", type=Path, required=True,
                   help="the student the teacher continued with (its inputs are read)")
    f.add_argument("--hidden", type=int, default=256)
    f.add_argument("--layers", type=int, default=3)
    f.add_argument("--activation", default="silu")
    f.add_argument("--epochs", type=int, default=100)
    f.add_argument("--batch-size", type=int, default=256)
    f.add_argument("--lr", type=float, default=1e-3)
    f.add_argument("--weight-decay", type=float, default=0.0)
    f.add_argument("--input-noise", type=float, default=0.0,
                   help="Gaussian noise on the standardised inputs in training, in standard "
                        "deviations (default 0: none)")
    f.add_argument("--spread-power", type=float, default=1.0,
                   help="each plan's advantages divided by their spread to this power "
                        "(default 1: in units of the spread; 0: raw)")
    f.add_argument("--mirror", action="store_true",
                   help="fit on every plan and its three mirror images (the crane's "
                        "symmetries: the inputs mirrored along x, y and both, the same "
                        "candidates and advantages); the held-back scores stay on the plans "
                        "themselves")
    f.add_argument("--seed", type=int, default=0)


def _images(args, x, lev, adv):
    """The samples, and with ``--mirror`` their mirror images after them
    (:func:`agents.distill.mirror_inputs`)."""
    if not args.mirror:
        return x, lev, adv
    from agents.distill import mirror_inputs
    from crane_env.envs.spec import MIRRORS

    xs = [x] + [mirror_inputs(x, m) for m in MIRRORS]
    return np.concatenate(xs), np.concatenate([lev] * 4), np.concatenate([adv] * 4)


def _copy_source(args):
    """``scale``'s and ``member``'s source, loaded: None (the reason printed) when the
    destination exists or the source is no advantage student or does not load."""
    from agents.advantage import AdvantageStudent

    if args.dest.exists():
        print(f"advantage_student: {args.dest} exists; choose another destination",
              file=sys.stderr)
        return None
    if not AdvantageStudent.looks_like(args.source):
        print(f"advantage_student: {args.source} is not an advantage student (no "
              f"advantage.pt)", file=sys.stderr)
        return None
    try:
        return AdvantageStudent.load(args.source)
    except ValueError as e:  # (another student's files under the advantage, say)
        print(f"advantage_student: {e}", file=sys.stderr)
        return None


def scale_cmd(args) -> int:
    source = _copy_source(args)
    if source is None:
        return 2
    try:
        pol = source.with_scale(args.scale, name=args.dest.name)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    pol.save(args.dest)
    print(f"saved {args.source} with its last stage's scale {args.scale:g} to {args.dest}")
    return 0


def _teacher_range(recs: list[dict], student: Path) -> float:
    """The teacher's range of changes (``Planner.delta_max``) of the records' rounds, read
    from each round's ``collect.json``; ValueError when one is missing, when a round's
    teacher did not continue with ``student``, or when the rounds' ranges differ."""
    from baselines.planner import Planner

    ranges = set()
    for directory in sorted({Path(r["path"]).parent for r in recs}):
        meta = directory / "collect.json"
        if not meta.is_file():
            raise ValueError(f"{meta} is missing (written when a collect call ends): is the "
                             f"round still being collected?")
        planner = json.loads(json.loads(meta.read_text()).get("planner") or "{}")
        if Path(str(planner.get("continue_with"))).resolve() != student.resolve():
            raise ValueError(f"{directory.name}'s teacher continued with "
                             f"{planner.get('continue_with')!r}, not --student {student}: its "
                             f"advantages are over another policy")
        ranges.add(float(planner.get("delta_max", Planner.delta_max)))
    if len(ranges) != 1:
        raise ValueError(f"the rounds' teachers change the student's correction over other "
                         f"ranges ({sorted(ranges)}); fit them apart")
    return ranges.pop()


def form_cmd(args) -> int:
    """How well a quadratic of the levels (not held concave) fits each plan's own candidates
    alone (least squares per plan, in units of its spread): what the form could give a fit
    that knew each state's advantage exactly."""
    from agents.advantage import per_plan, plan_samples
    from scripts.dagger_planner import _rounds

    try:
        rounds, recs = _rounds(args.cache, args.rounds)
        _, lev, adv, _ = plan_samples(recs, [np.zeros((len(r["observations"]), 0))
                                             for r in recs])
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    adv, spread = per_plan(adv)
    lev, adv = lev[spread], adv[spread]
    k = lev.shape[2]
    iu = np.triu_indices(k)
    feats = np.concatenate([lev, (lev[..., :, None] * lev[..., None, :])[..., iu[0], iu[1]]],
                           axis=-1)
    r2, kept, best = np.empty(len(adv)), np.empty(len(adv)), adv.max(axis=1)
    for p in range(len(adv)):
        coef, *_ = np.linalg.lstsq(feats[p], adv[p], rcond=None)
        pred = feats[p] @ coef
        r2[p] = 1.0 - np.mean((pred - adv[p]) ** 2) / adv[p].var()
        kept[p] = adv[p][np.argmax(pred)]
    print(f"{len(recs)} lifts of rounds {rounds}, {len(adv)} plans of {adv.shape[1]} "
          f"candidates: a quadratic of each plan's own candidates explains "
          f"{np.median(r2):.1%} of their variance at the median plan ({r2.mean():.1%} on "
          f"average), and its best candidate keeps {kept.sum() / best.sum():.1%} of the stake")
    return 0


def _samples(args):
    """``(student, rounds, recs, x, levels, advantages, lift, fit keywords)`` of ``fit`` and
    ``curve``'s options: the plans with a spread, each in the units ``--spread-power`` sets;
    ValueError with the message for the user."""
    from agents.advantage import (
        INPUT_NOISE_RANGE,
        INPUT_NOISE_UNIT,
        SPREAD_POWER_RANGE,
        check_range,
        load_student,
        per_plan,
        plan_samples,
    )
    from agents.distill import check_fit_settings, inputs
    from crane_env.envs.lift_v1 import CraneLiftV1Env
    from scripts.dagger_planner import _rounds

    settings = {"hidden": args.hidden, "epochs": args.epochs, "layers": args.layers,
                "activation": args.activation, "batch_size": args.batch_size, "lr": args.lr}
    check_fit_settings(**settings)
    # (before the records are read; the fit checks them again)
    check_range("--input-noise", args.input_noise, INPUT_NOISE_RANGE, INPUT_NOISE_UNIT)
    check_range("--spread-power", args.spread_power, SPREAD_POWER_RANGE)
    student = load_student(args.student)
    rounds, recs = _rounds(args.cache, args.rounds)
    limit = _teacher_range(recs, args.student)
    env = CraneLiftV1Env(reward_preset="friction")
    env.reset(seed=0)
    student.memory.set_observation_spec(env.observation_spec())
    xs = [inputs(r["observations"], student.memory) for r in recs]
    x, lev, adv, lift = plan_samples(recs, xs)
    adv, spread = per_plan(adv, args.spread_power)
    kw = dict(settings, weight_decay=args.weight_decay, seed=args.seed, limit=limit,
              input_noise=args.input_noise)
    return (student, rounds, recs, x[spread], lev[spread], adv[spread], lift[spread], kw)


def _scores_line(s_out: dict, s_in: dict) -> str:
    return (f"explained {s_out['explained']:.1%} (fitted {s_in['explained']:.1%}), stake kept "
            f"by its best candidate {s_out['stake_kept']:.1%} (fitted {s_in['stake_kept']:.1%})")


def curve_cmd(args) -> int:
    """Fits on the first n of the lifts not held back (in a seeded random order, for each n
    of ``--sizes``), each scored on the same held-back lifts: how the fit's reach to new
    lifts grows with the lifts it has."""
    from agents.advantage import fit_advantage, held_back_scores

    try:
        sizes = [int(n) for n in args.sizes.split(",")]
        if args.val_every < 2:
            raise ValueError(f"--val-every must be at least 2, got {args.val_every}")
        _, rounds, recs, x, lev, adv, lift, kw = _samples(args)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    held = lift % args.val_every == args.val_every - 1
    pool = np.array([k for k in range(len(recs)) if k % args.val_every != args.val_every - 1])
    bad = [n for n in sizes if not 1 <= n <= len(pool)]
    if bad:
        print(f"advantage_student: --sizes {bad} out of range: {len(pool)} of the "
              f"{len(recs)} lifts are not held back", file=sys.stderr)
        return 2
    order = np.random.default_rng(args.seed).permutation(pool)
    print(f"{len(recs)} lifts of rounds {rounds}; held back: {len(np.unique(lift[held]))} "
          f"lifts, {int(held.sum())} plans", flush=True)
    for n in sizes:
        use = np.isin(lift, order[:n])
        part = fit_advantage(*_images(args, x[use], lev[use], adv[use]), **kw)
        print(f"fitted on {n} lifts ({int(use.sum())} plans): held-back "
              + _scores_line(held_back_scores(part, x[held], lev[held], adv[held]),
                             held_back_scores(part, x[use], lev[use], adv[use])), flush=True)
    return 0


def _seeds(args) -> list[int]:
    """``--seeds`` as a list (``[--seed]`` without it); ValueError for the user."""
    if args.seeds is None:
        return [args.seed]
    try:
        seeds = [int(t) for t in args.seeds.split(",")]
    except ValueError:
        raise ValueError(f"--seeds must be comma-separated integers, got {args.seeds!r}") from None
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds needs at least two different seeds, got {args.seeds!r}")
    return seeds


def _fit_members(args, seeds, x, lev, adv, kw, training=None):
    """One fit per seed on the samples (with their mirror images when asked), each with
    ``training`` and its seed as its record when given, and their
    :func:`~agents.advantage.advantage_ensemble` when there are several."""
    from agents.advantage import advantage_ensemble, fit_advantage

    fits = [fit_advantage(*_images(args, x, lev, adv), **dict(kw, seed=s)) for s in seeds]
    if training is not None:
        for m, s in zip(fits, seeds, strict=True):
            m["training"] = dict(training, seed=s)
    return fits, (fits[0] if len(fits) == 1 else advantage_ensemble(fits))


def fit_cmd(args) -> int:
    from agents.advantage import AdvantageStudent, held_back_scores

    if args.save.exists():
        print(f"advantage_student: {args.save} exists; choose another --save",
              file=sys.stderr)
        return 2
    try:
        seeds = _seeds(args)
        student, rounds, recs, x, lev, adv, lift, kw = _samples(args)
    except ValueError as e:
        print(f"advantage_student: {e}", file=sys.stderr)
        return 2
    val = ""
    if args.val_every > 1 and len(recs) >= args.val_every:
        held = lift % args.val_every == args.val_every - 1
        h = (f"{len(np.unique(lift[held]))}, {int(held.sum())} plans")
        parts, part = _fit_members(args, seeds, x[~held], lev[~held], adv[~held], kw)

        def scores(m):
            return _scores_line(held_back_scores(m, x[held], lev[held], adv[held]),
                                held_back_scores(m, x[~held], lev[~held], adv[~held]))

        if len(seeds) > 1:
            for s, m in zip(seeds, parts, strict=True):
                print(f"seed {s}: held-back lifts ({h}): {scores(m)}", flush=True)
        val = (f"; held-back lifts ({h}): "
               + ("the ensemble's " if len(seeds) > 1 else "") + scores(part))
    training = {"rounds": rounds, "lifts": len(recs), "plans": len(x), "cache": str(args.cache),
                "student": str(args.student), "spread_power": args.spread_power,
                "mirror": bool(args.mirror), **kw}
    fits, model = _fit_members(args, seeds, x, lev, adv, kw, training)
    if len(fits) > 1:  # (each member's record is under members_training)
        model["training"] = dict(fits[0]["training"], seeds=seeds)
    if isinstance(student, AdvantageStudent):  # (the fit is its next stage)
        pol = student.with_stage(model, args.scale, name=args.save.name)
    else:
        pol = AdvantageStudent(student, [{"model": model, "scale": args.scale}],
                               name=args.save.name)
    pol.save(args.save)
    what = (f"an ensemble of {len(seeds)} fits (seeds {seeds})" if len(seeds) > 1
            else "advantage fit")
    mse = ", ".join(f"{m['loss']:.3e}" for m in fits)
    print(f"{what} on {len(recs)} lifts of rounds {rounds} ({len(x)} plans, "
          f"{model['samples']} candidates): MSE {mse} against a variance "
          f"{model['target_var']:.3e}{val}; saved to {args.save} (stage {len(pol.stages)})",
          flush=True)
    return 0


def member_cmd(args) -> int:
    """The advantage student of ``source`` with its last stage's ensemble replaced by its
    ``index``-th member alone (same share): one seed's fit flown by itself."""
    from agents.advantage import AdvantageStudent

    pol = _copy_source(args)
    if pol is None:
        return 2
    last = pol.stages[-1]["model"]
    members = last.get("members", [])
    if not 0 <= args.index < len(members):
        print(f"advantage_student: {args.source}'s last stage has {len(members)} ensemble "
              f"members; INDEX must lie in [0, {len(members) - 1}], got {args.index}"
              if members else f"advantage_student: {args.source}'s last stage is a single "
              f"fit, not an ensemble", file=sys.stderr)
        return 2
    model = dict(members[args.index])
    model["training"] = (last.get("members_training") or [None] * len(members))[args.index]
    stages = [dict(st) for st in pol.stages]
    stages[-1]["model"] = model
    AdvantageStudent(pol.student, stages, name=args.dest.name).save(args.dest)
    print(f"saved member {args.index} of {args.source}'s last stage (share "
          f"{stages[-1]['scale']:g}) to {args.dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
