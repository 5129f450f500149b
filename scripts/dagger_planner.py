"""DAgger of the observing planner: a policy that sees only the observation (and the
planner's own load reading over the lift so far) learns the planner's corrections to the best
fixed profile.

    # round 0 (behaviour cloning): the planner flies train lifts 0-95 (one core per call)
    python scripts/dagger_planner.py collect --cache runs/dagger --round 0 --first 0 --count 96
    # fit on the rounds collected so far; the policy goes to --save
    python scripts/dagger_planner.py fit --cache runs/dagger --rounds 0 --save runs/dagger/bc
    # round 1: the student flies new train lifts, the planner flies each 0.5 s period with
    # probability --beta and labels every observation
    python scripts/dagger_planner.py collect --cache runs/dagger --round 1 --first 96 \\
        --count 96 --student runs/dagger/bc --beta 0.5
    # how far two teachers' labels of the same flights agree (e.g. two planner seeds)
    python scripts/dagger_planner.py agree runs/dagger_a:2 runs/dagger_b:2

Each lift is one file ``<cache>/round<r>/lift_<i>.npz`` (train lift ``i``, seed 20 000 + i),
written atomically; ``collect`` skips the lifts already there, so a stopped call resumes and
calls on disjoint lifts run in parallel. The planner: ``Planner(base="tuned_v1_<preset>",
sigma=0.15, oracle=False, replan=0.5)``, the ablation's "observing replanning every 0.5 s".
Evaluate the saved policy with ``crane-env evaluate --policy tuned_v1_<preset>,<save dir>
--env CraneLift-v1 --reward-preset <preset> ...``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from crane_env.io import atomic_path, atomic_write_text


def _planner(preset: str, replan: float, settings: str | None):
    from baselines.planner import Planner

    kw = {"base": f"tuned_v1_{preset}", "sigma": 0.15, "oracle": False, "replan": replan}
    if settings:
        try:
            extra = json.loads(settings)
        except json.JSONDecodeError as e:
            raise ValueError(f"--planner is not JSON ({e}): {settings!r}") from None
        if not isinstance(extra, dict):
            raise ValueError(f"--planner must be a JSON object of Planner settings, got "
                             f"{settings!r}")
        kw.update(extra)
    try:
        return Planner(**kw)
    except TypeError as e:
        raise ValueError(f"--planner: {e}") from None


def collect(args) -> int:
    import agents  # noqa: F401  (registers the loader of saved policies)
    from agents.distill import lift_record
    from baselines.base import as_policy
    from baselines.scenario_sets import get_scenario_set

    if args.count < 1 or args.first < 0:
        print("dagger_planner: --first must be >= 0 and --count >= 1", file=sys.stderr)
        return 2
    if not 0.0 <= args.beta <= 1.0:
        print(f"dagger_planner: --beta must lie in [0, 1], got {args.beta}", file=sys.stderr)
        return 2
    if args.round > 0 and args.student is None:
        print("dagger_planner: rounds after 0 need --student (the policy of the last fit)",
              file=sys.stderr)
        return 2
    try:
        planner = _planner(args.preset, args.replan, args.planner)
    except ValueError as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    student = None if args.student is None else as_policy(str(args.student))
    directory = args.cache / f"round{args.round}"
    scen = get_scenario_set("train", args.first + args.count)[args.first:]
    # (--weights: the planner's own trade of lift time against its preset's cost; the
    # lifts' F+C and times are measured as always)
    from crane_env.envs.spec import reward_kwargs

    try:
        kw = reward_kwargs(args.preset, args.weights)
    except ValueError as e:
        print(f"dagger_planner: --weights: {e}", file=sys.stderr)
        return 2
    done = 0
    for j, sc in enumerate(scen):
        i = args.first + j
        path = directory / f"lift_{i:05d}.npz"
        if path.exists():
            continue
        t0 = time.perf_counter()
        rec = lift_record(sc, planner, kw, student=student,
                          beta=args.beta, mix_seed=i)
        rec["train_index"] = np.int64(i)
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez(f, **rec)
        done += 1
        print(f"round {args.round} lift {i}: F+C {float(rec['fc_energy']):.3f} kJ, "
              f"{float(rec['lift_time']):.1f} s, {time.perf_counter() - t0:.0f} s",
              flush=True)
    meta = directory / "collect.json"
    if not meta.exists():
        atomic_write_text(meta, json.dumps({
            "preset": args.preset, "replan": args.replan, "beta": args.beta,
            "planner": args.planner, "weights": args.weights,
            "student": None if args.student is None else str(args.student)}, indent=2) + "\n")
    print(f"round {args.round}: {done} lifts collected, {len(scen) - done} were there")
    return 0


def _rounds(cache: Path, spec: str) -> tuple[list[int], list[dict]]:
    """``--rounds`` ("0,1,2") parsed and their lift records loaded; ValueError with the
    message for the user when the list is malformed or a round holds no records."""
    try:
        rounds = [int(r) for r in spec.split(",")]
    except ValueError:
        raise ValueError(f"--rounds must be comma-separated round numbers, got "
                         f"{spec!r}") from None
    try:
        return rounds, load_rounds(cache, rounds)
    except FileNotFoundError as e:
        raise ValueError(str(e)) from None


def _fc_columns(f: dict) -> dict:
    """The F+C columns of a table row from a :func:`baselines.evaluate.paired` row."""
    return {k: f[k] for k in ("reference_mean", "policy_mean", "difference", "ci95_low",
                              "ci95_high", "relative")}


def _save_taken(args) -> bool:
    """Whether ``--save`` holds files that ``--force`` was not given to replace (said)."""
    if args.save.exists() and any(args.save.iterdir()) and not args.force:
        print(f"dagger_planner: {args.save} is not empty; --force replaces the policy there",
              file=sys.stderr)
        return True
    return False


def _lacking(recs: list[dict], key: str, option: str, what: str) -> bool:
    """Whether some lift records lack ``key`` (kept only by later collections), said with the
    option that needs it."""
    lacking = [r["path"] for r in recs if key not in r]
    if lacking:
        print(f"dagger_planner: {option}: {len(lacking)} of {len(recs)} lift records were "
              f"collected before {what} were kept (e.g. {lacking[0]}); collect them again",
              file=sys.stderr)
    return bool(lacking)


def reference_results(recs: list[dict], preset: str) -> list[dict]:
    """The best fixed profile's evaluation rows on the train lifts of ``recs``, in their
    order (episode k: ``recs[k]``'s lift)."""
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set

    idx = [int(r["train_index"]) for r in recs]
    train = get_scenario_set("train", max(idx) + 1)
    return evaluate(f"tuned_v1_{preset}", [train[i] for i in idx], env_id="CraneLift-v1",
                    env_kwargs={"reward_preset": preset}, progress=False)


def load_rounds(cache: Path, rounds: list[int]) -> list[dict]:
    """The lift records of ``rounds``, in lift order."""
    recs = []
    for r in rounds:
        files = sorted((cache / f"round{r}").glob("lift_*.npz"))
        if not files:
            raise FileNotFoundError(f"{cache / f'round{r}'} holds no lift records")
        for f in files:
            with np.load(f) as z:
                recs.append({k: z[k] for k in z.files} | {"round": r, "path": str(f)})
    return recs


def _forecast_job(job: tuple) -> np.ndarray:
    memory, obs, actions = job
    from agents.distill import inputs

    return inputs(obs, memory, actions)


def forecast_inputs(recs: list[dict], memory, jobs: int = 1) -> list[np.ndarray]:
    """The inputs of every lift record with a model forecast (``memory``, an
    :class:`agents.forecast.ForecastMemory`; about 1.5 s per lift and core), on ``jobs``
    processes; each record's inputs are kept in its ``<cache>/round<r>/forecast/`` file, keyed
    by the memory's settings, and read from there next time."""
    import hashlib
    from concurrent.futures import ProcessPoolExecutor

    from agents.distill import memory_key

    key = hashlib.sha256(memory_key(memory.to_dict()).encode()).hexdigest()[:16]
    out: list[np.ndarray | None] = [None] * len(recs)
    todo = []
    for k, r in enumerate(recs):
        path = Path(r["path"]).parent / "forecast" / f"{Path(r['path']).stem}_{key}.npy"
        if path.is_file():
            out[k] = np.load(path)
        else:
            todo.append((k, path))
    jobs_ = [(memory, recs[k]["observations"], recs[k]["actions"]) for k, _ in todo]
    if jobs > 1 and len(todo) > 1:
        with ProcessPoolExecutor(jobs) as pool:
            done = list(pool.map(_forecast_job, jobs_, chunksize=4))
    else:
        done = [_forecast_job(j) for j in jobs_]
    for (k, path), x in zip(todo, done, strict=True):
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.save(fh, x)
        out[k] = x
    return out


def fit_cmd(args) -> int:
    from agents.distill import (
        DistilledPolicy,
        LiftoffMemory,
        LoadMemory,
        ShipLookahead,
        check_fit_settings,
        ensemble,
        fit,
        inputs,
        predict,
    )
    from baselines.tuning_v1 import load_tuned_v1
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    if _save_taken(args):
        return 2
    if args.members < 1:
        print(f"dagger_planner: --members must be >= 1, got {args.members}", file=sys.stderr)
        return 2
    settings = {"hidden": args.hidden, "epochs": args.epochs, "layers": args.layers,
                "activation": args.activation, "batch_size": args.batch_size, "lr": args.lr}
    try:  # (refused before the samples are built, which takes minutes)
        check_fit_settings(**settings)
    except ValueError as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    settings["weight_decay"] = args.weight_decay
    try:
        rounds, recs = _rounds(args.cache, args.rounds)
    except ValueError as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    env = CraneLiftV1Env(reward_preset=args.preset)
    env.reset(seed=0)  # (the observation spec is known after a reset)
    base = load_tuned_v1(args.preset)
    if args.no_memory:
        memory = None
    elif args.memory == "forecast":
        from agents.forecast import ForecastMemory

        memory = ForecastMemory.of_env(env, base.NAME, dict(base.params))
    else:
        memory = {"liftoff": LiftoffMemory, "liftoff_ship": ShipLookahead}.get(
            args.memory, lambda: LoadMemory.of_env(env))()
    if memory is not None:
        memory.set_observation_spec(env.observation_spec())
    if args.memory == "forecast" and memory is not None:
        xs = forecast_inputs(recs, memory, args.jobs)
    else:
        xs = [inputs(r["observations"], memory) for r in recs]
    # (records collected before the planner could follow its elite hold its best plan's
    # corrections alone, as "corrections")
    for r in recs:
        r.setdefault("best_corrections", r["corrections"])
    key = f"{args.labels}_corrections"
    if _lacking(recs, key, f"--labels {args.labels}", "their elite's labels"):
        return 2
    ys = [r[key] for r in recs]
    prior = None
    if args.residual_of is not None:
        # the network learns the labels' departure from a student's corrections (its prior)
        from agents.distill import reads_prefix
        from agents.envs import student_path

        try:  # (refuses a gated or advantage student by name)
            found = student_path(str(args.residual_of))
        except ValueError as e:
            print(f"dagger_planner: --residual-of: {e}", file=sys.stderr)
            return 2
        if found is None:
            print(f"dagger_planner: --residual-of {args.residual_of} is not a saved student "
                  f"(a directory with distilled.pt and base.json)", file=sys.stderr)
            return 2
        prior = DistilledPolicy.load(found).model
        mine = None if memory is None else memory.to_dict()
        if not reads_prefix(prior.get("memory"), mine):
            print(f"dagger_planner: the student of --residual-of reads another memory "
                  f"({(prior.get('memory') or {}).get('kind', 'reading')!r}) than --memory "
                  f"{args.memory!r}", file=sys.stderr)
            return 2
        # (on the leading inputs; kept for the held-back lifts' score)
        prior_ys = [predict(prior, x[:, :int(prior["n_in"])]) for x in xs]
        ys = [y - p for y, p in zip(ys, prior_ys, strict=True)]
    if args.weight == "reference":
        # a lift's samples weigh by what is at stake on it: half a share each, half in
        # proportion to the fixed profile's F+C on that lift
        ref_fc = np.array([r["fc_energy"] for r in reference_results(recs, args.preset)])
        lift_w = 0.5 + 0.5 * ref_fc / ref_fc.mean()
    else:
        lift_w = np.ones(len(recs))
    ws = [np.full(len(y), w) for y, w in zip(ys, lift_w, strict=True)]
    if args.weight == "stake":
        # a sample weighs by what following the teacher there gains in its model: half a
        # share each, half in proportion to that stake (none where no plan was made); where
        # little is at stake the teacher's choice among near-equal plans is mostly noise
        if _lacking(recs, "stakes", "--weight stake", "their stakes"):
            return 2
        st = [np.nan_to_num(np.maximum(r["stakes"], 0.0), nan=0.0) for r in recs]
        scale = float(np.concatenate(st).mean())
        ws = [0.5 + 0.5 * (s / scale if scale > 0 else 0.0) for s in st]
    val = ""

    def fit_all(x, y, w):
        # --members networks from seeds seed, seed + 1, ...: one, or their mean (ensemble)
        fits = [fit(x, y, seed=args.seed + k, sample_weight=w, **settings)
                for k in range(args.members)]
        if len(fits) == 1:
            return fits[0]
        out = ensemble(fits)
        out["loss"] = float(np.average((predict(out, x) - np.clip(y, -out["limit"],
                                                                   out["limit"])) ** 2,
                                       weights=w))
        out["target_var"], out["samples"] = fits[0]["target_var"], fits[0]["samples"]
        return out

    if args.val_every > 1 and len(recs) >= args.val_every:
        # every val_every-th lift held back: how well the corrections of unseen lifts are
        # predicted (the final fit then uses every lift)
        held = np.arange(len(recs)) % args.val_every == args.val_every - 1
        part = fit_all(*(np.concatenate([a[k] for k in np.flatnonzero(~held)])
                         for a in (xs, ys, ws)))
        if prior is not None:  # (scored on the labels themselves, prior included)
            part["prior"] = prior
        xv = np.concatenate([xs[k] for k in np.flatnonzero(held)])
        yv = np.concatenate([ys[k] for k in np.flatnonzero(held)])
        if prior is not None:
            pv = np.concatenate([prior_ys[k] for k in np.flatnonzero(held)])
            yv = yv + pv
        else:
            yv = np.clip(yv, -part["limit"], part["limit"])
        wv = np.concatenate([ws[k] for k in np.flatnonzero(held)])
        # (weighted as the fit's loss: plain means for --weight uniform)
        mse = float(np.average((predict(part, xv) - yv) ** 2, weights=wv))
        var = float(np.average((yv - np.average(yv, weights=wv)) ** 2, weights=wv))
        val = (f"; held-back lifts ({int(held.sum())}): MSE {mse:.3e}, explained "
               f"{1.0 - mse / var:.1%} (train "
               f"{1.0 - part['loss'] / part['target_var']:.1%}"
               + ("" if prior is None else ", of the residual") + ")")
        if prior is not None:
            alone = float(np.average((pv - yv) ** 2, weights=wv))
            val += f"; the prior alone explains {1.0 - alone / var:.1%} there"
    model = fit_all(np.concatenate(xs), np.concatenate(ys), np.concatenate(ws))
    if prior is not None:
        model["prior"] = prior
    if memory is not None:
        model["memory"] = memory.to_dict()
    model["training"] = {"rounds": rounds, "lifts": len(recs), "cache": str(args.cache),
                         "preset": args.preset, "weight": args.weight,
                         "members": args.members, "labels": args.labels, **settings,
                         "seed": args.seed,
                         "residual_of": (None if args.residual_of is None
                                         else str(args.residual_of))}
    pol = DistilledPolicy(model, base.NAME, dict(base.params),
                          name=args.name or args.save.name)
    pol.save(args.save)
    fc = np.array([float(r["fc_energy"]) for r in recs])
    print(f"fit of {args.members} network(s) on {len(recs)} lifts of rounds {rounds} "
          f"({model['samples']} samples): MSE "
          f"{model['loss']:.3e} against a target variance {model['target_var']:.3e}{val}; "
          f"the lifts' mean F+C {fc.mean():.3f} kJ; saved to {args.save}")
    return 0


def combine(args) -> int:
    """An ensemble of saved students (the mean of their corrections), saved as one student."""
    from agents.distill import DistilledPolicy, ensemble

    students = [Path(p) for p in args.students.split(",") if p]
    bad = [str(p) for p in students if not DistilledPolicy.looks_like(p)]
    if len(students) < 2 or bad:
        what = ", ".join(bad) or "(fewer than two given)"
        print(f"dagger_planner: --students must name two or more saved students (directories "
              f"with distilled.pt and base.json); not one: {what}", file=sys.stderr)
        return 2
    if _save_taken(args):
        return 2
    pols = [DistilledPolicy.load(p) for p in students]
    bases = {(p.base_family, json.dumps(p.base_params, sort_keys=True)) for p in pols}
    if len(bases) != 1:
        print(f"dagger_planner: the students correct different base profiles "
              f"({sorted(b[0] for b in bases)}); an ensemble needs one", file=sys.stderr)
        return 2
    try:
        model = ensemble([p.model for p in pols])
    except ValueError as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    model["combined_from"] = [str(p) for p in students]
    DistilledPolicy(model, pols[0].base_family, pols[0].base_params,
                    name=args.save.name).save(args.save)
    print(f"ensemble of {len(model['members'])} networks from {len(students)} students saved "
          f"to {args.save}")
    return 0


def select(args) -> int:
    """The students, paired against the best fixed profile on the evaluation set (never the
    held-out lifts): F+C, lift time against the full-speed profile's, lost lifts; the best
    student (lowest F+C difference among those that lose no lift and keep to 1.05 x the
    full-speed lift time)."""
    import agents  # noqa: F401  (registers the loader of saved policies)
    from agents.distill import DistilledPolicy
    from baselines.evaluate import evaluate, paired, write_table
    from baselines.scenario_sets import get_scenario_set
    from crane_env.io import atomic_dir

    students = [Path(p) for p in args.students.split(",") if p]
    bad = [str(p) for p in students if not DistilledPolicy.looks_like(p)]
    if not students or bad:
        print(f"dagger_planner: --students must name saved students (directories with "
              f"distilled.pt and base.json); not one: {', '.join(bad) or '(none given)'}",
              file=sys.stderr)
        return 2
    if args.n < 2:
        print("dagger_planner: --n must be >= 2 (a paired interval)", file=sys.stderr)
        return 2
    if (args.out / "selection.md").exists() and not args.force:
        print(f"dagger_planner: {args.out} holds a selection; --force replaces it",
              file=sys.stderr)
        return 2
    ref = f"tuned_v1_{args.preset}"
    kw = {"reward_preset": args.preset}
    scen = get_scenario_set("heldout", args.n, seed=args.seed)
    res = [r for pol in ("full_speed", ref)
           for r in evaluate(pol, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False)]
    loaded = {str(p): DistilledPolicy.load(p, name=str(p)) for p in students}
    for pol in loaded.values():
        res += evaluate(pol, scen, env_id="CraneLift-v1", env_kwargs=kw, progress=False)
    full = np.mean([r["lift_time"] for r in res if r["policy"] == "full_speed"])
    pair = {(r["policy"], r["metric"]): r for r in paired(res, ref, ("fc_energy",))}
    rows = []
    for name, pol in loaded.items():
        mine = [r for r in res if r["policy"] == name]
        f = pair[(name, "fc_energy")]
        model = pol.model
        ratio = float(np.nanmean([r["lift_time"] for r in mine]) / full)
        rows.append({"policy": name, "lifts": len(mine),
                     "lost": sum(not r["success"] for r in mine),
                     "rounds": ",".join(str(r) for r in model.get("training", {}).get(
                         "rounds", [])),
                     "hidden": model["hidden"], "networks": len(model.get("members", [0])),
                     "memory": (model["memory"].get("kind", "reading") if "memory" in model
                                else "none"),
                     **_fc_columns(f), "lift_time_ratio": ratio})
    ok = [r for r in rows if r["lost"] == 0 and r["lift_time_ratio"] <= 1.05]
    best = min(ok, key=lambda r: r["difference"])["policy"] if ok else None
    pre = (f"DAgger students of the observing planner, `{args.preset}` preset, on the "
           f"evaluation set ({args.n} lifts, seed {args.seed} + i), paired against `{ref}` "
           f"(F+C in kJ); lift_time_ratio: mean lift time over the full-speed profile's. "
           f"Best: {best or 'none within the limits'}. Command: `python "
           f"scripts/dagger_planner.py select --students {args.students} --n {args.n} "
           f"--seed {args.seed} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "selection", preamble=pre)
    print((args.out / "selection.md").read_text())
    return 0


def rounds_cmd(args) -> int:
    """What flew each round, paired against the best fixed profile on the same train lifts
    (round 0: the planner itself; a round at beta 0: its student alone)."""
    from baselines.evaluate import paired, write_table
    from crane_env.io import atomic_dir

    if (args.out / "rounds.md").exists() and not args.force:
        print(f"dagger_planner: {args.out} holds a rounds table; --force replaces it",
              file=sys.stderr)
        return 2
    try:
        wanted, recs = _rounds(args.cache, args.rounds)
    except ValueError as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    ref = f"tuned_v1_{args.preset}"
    rows = []
    for rnd in wanted:
        mine = [r for r in recs if r["round"] == rnd]
        meta = json.loads((args.cache / f"round{rnd}" / "collect.json").read_text())
        idx = [int(r["train_index"]) for r in mine]
        res = reference_results(mine, args.preset)
        res += [{"policy": "flown", "episode": k, "fc_energy": float(r["fc_energy"]),
                 "lift_time": float(r["lift_time"]) if bool(r["success"]) else float("nan")}
                for k, r in enumerate(mine)]
        p = {r["metric"]: r for r in paired(res, ref, ("fc_energy", "lift_time"))}
        f = p["fc_energy"]
        rows.append({"round": rnd, "lifts": len(mine),
                     "train_lifts": f"{min(idx)}-{max(idx)}",
                     "flown_by": ("planner" if meta["student"] is None or meta["beta"] >= 1
                                  else f"{Path(meta['student']).name}, the planner at beta "
                                       f"{meta['beta']}"),
                     "lost": sum(not bool(r["success"]) for r in mine), **_fc_columns(f),
                     "lift_time_relative": p["lift_time"]["relative"]})
    pre = (f"DAgger rounds of the observing planner, `{args.preset}` preset: the lifts each "
           f"round flew (train lifts, seed 20 000 + i), F+C in kJ paired against `{ref}` on "
           f"the same lifts. Command: `python scripts/dagger_planner.py rounds --cache CACHE "
           f"--rounds {args.rounds} --out DIR`.")
    with atomic_dir(args.out) as tmp:
        write_table(rows, tmp / "rounds", preamble=pre)
    print((args.out / "rounds.md").read_text())
    return 0


def _round_spec(spec: str) -> tuple[Path, int]:
    cache, sep, rnd = spec.rpartition(":")
    try:
        if not sep or not cache:
            raise ValueError
        return Path(cache), int(rnd)
    except ValueError:
        raise ValueError(f"a round is CACHE:ROUND (e.g. runs/dagger_pi12:12), got "
                         f"{spec!r}") from None


def agree_cmd(args) -> int:
    """How far two rounds' labels of the same flights agree (the same train lifts flown the
    same way, labelled by two teachers, e.g. of two seeds): for the best plan's and the
    elite's labels, the correlation over every state of the change each teacher makes to
    the flown correction (its label minus what was flown), and their spreads. A change both
    teachers make is what a student can learn from the state; the rest is the teacher's own
    draw."""
    try:
        (ca, ra), (cb, rb) = _round_spec(args.a), _round_spec(args.b)
        recs = [{int(r["train_index"]): r for r in load_rounds(c, [n])}
                for c, n in ((ca, ra), (cb, rb))]
    except (ValueError, FileNotFoundError) as e:
        print(f"dagger_planner: {e}", file=sys.stderr)
        return 2
    if set(recs[0]) != set(recs[1]):
        print(f"dagger_planner: {args.a} and {args.b} hold other lifts", file=sys.stderr)
        return 2
    lifts = sorted(recs[0])
    for i in lifts:
        a, b = recs[0][i], recs[1][i]
        if not (np.array_equal(a["observations"], b["observations"])
                and np.array_equal(a["actions"], b["actions"])):
            print(f"dagger_planner: lift {i} was not flown the same way in {args.a} and "
                  f"{args.b}: their labels are of other states", file=sys.stderr)
            return 2
    print(f"{len(lifts)} lifts ({lifts[0]}-{lifts[-1]}), "
          f"{sum(len(recs[0][i]['observations']) for i in lifts)} states, flown the same way")
    for key, name in (("best_corrections", "best plan"), ("elite_corrections", "elite")):
        missing = [s for s, r in zip((args.a, args.b), recs, strict=True)
                   if key not in r[lifts[0]]]
        if missing:
            print(f"  {name}: not kept in {', '.join(missing)} (collected before it was)")
            continue
        ch = [np.concatenate([np.ravel(r[i][key]) - (np.ravel(r[i]["actions"])
                                                     - np.ravel(r[i]["base_actions"]))
                              for i in lifts]) for r in recs]
        corr = float(np.corrcoef(ch[0], ch[1])[0, 1])
        print(f"  {name} labels: the teachers' changes to the flown correction correlate "
              f"{corr:.3f} (spread {ch[0].std():.4f} and {ch[1].std():.4f} of full speed; "
              f"their mean's {(0.5 * (ch[0] + ch[1])).std():.4f})")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect", help="fly train lifts with the planner as teacher")
    c.add_argument("--cache", type=Path, required=True)
    c.add_argument("--round", type=int, required=True)
    c.add_argument("--first", type=int, default=0)
    c.add_argument("--count", type=int, default=96)
    c.add_argument("--student", type=Path, default=None)
    c.add_argument("--beta", type=float, default=1.0,
                   help="probability that the planner flies a replanning period itself")
    c.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    c.add_argument("--replan", type=float, default=0.5)
    c.add_argument("--weights", default=None,
                   help="JSON object of reward-term weights that replace the preset's in "
                        "the reward the planner maximises, e.g. '{\"progress\": 3.0}' (per "
                        "m of height gained; the friction preset's is 1.0)")
    c.add_argument("--planner", default=None,
                   help="JSON object of baselines.planner.Planner settings over the defaults")
    f = sub.add_parser("fit", help="fit the student on collected rounds")
    f.add_argument("--cache", type=Path, required=True)
    f.add_argument("--rounds", default="0")
    f.add_argument("--save", type=Path, required=True)
    f.add_argument("--name", default=None)
    f.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    f.add_argument("--hidden", type=int, default=64)
    f.add_argument("--layers", type=int, default=2, help="hidden layers (default 2)")
    f.add_argument("--activation", default="tanh", choices=("tanh", "silu"))
    f.add_argument("--epochs", type=int, default=1500,
                   help="full-batch steps, or passes over the samples with --batch-size")
    f.add_argument("--batch-size", type=int, default=None,
                   help="minibatches of this size, the rate on a cosine to 0 (default: full "
                        "batch at a constant rate)")
    f.add_argument("--lr", type=float, default=3e-3, help="Adam's (peak) rate")
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--weight-decay", type=float, default=0.0,
                   help="AdamW's decoupled weight decay (0: Adam)")
    f.add_argument("--val-every", type=int, default=0,
                   help="hold back every n-th lift for a validation error first (0: none)")
    f.add_argument("--members", type=int, default=1,
                   help="networks fitted from seeds seed, seed + 1, ...; more than one "
                        "makes an ensemble that applies their mean correction")
    f.add_argument("--weight", default="uniform", choices=("uniform", "reference", "stake"),
                   help="each sample's weight in the loss: equal; half equal and half in "
                        "proportion to the fixed profile's F+C on its lift; or half equal "
                        "and half in proportion to its stake (what the teacher's plan gains "
                        "there over no change, in its model)")
    f.add_argument("--no-memory", action="store_true",
                   help="the observation alone, without the load reading")
    f.add_argument("--memory", default="reading",
                   choices=("reading", "liftoff", "liftoff_ship", "forecast"),
                   help="the load reading given to the student: the observing planner's "
                        "(agents.distill.LoadMemory) or the lift-off load estimator's "
                        "(LiftoffMemory); liftoff_ship: the latter and where the ship's walls "
                        "will be (agents.distill.ShipLookahead); forecast: the lift-off "
                        "reading and the nominal model's forecast F+C under the base profile "
                        "(agents.forecast.ForecastMemory)")
    f.add_argument("--residual-of", type=Path, default=None,
                   help="a saved student (same --memory): fit the labels' departure from "
                        "its corrections; the saved student applies both")
    f.add_argument("--labels", default="best", choices=("best", "elite"),
                   help="the teacher's action learned: its best plan's or its last elite's "
                        "mean (baselines.planner.FOLLOW), whichever it followed")
    f.add_argument("--jobs", type=int, default=1,
                   help="processes computing the forecast inputs (--memory forecast)")
    f.add_argument("--force", action="store_true")
    m = sub.add_parser("combine", help="one student applying the mean correction of several")
    m.add_argument("--students", required=True, help="comma-separated student directories")
    m.add_argument("--save", type=Path, required=True)
    m.add_argument("--force", action="store_true")
    e = sub.add_parser("select", help="compare students on the evaluation set")
    e.add_argument("--students", required=True, help="comma-separated student directories")
    e.add_argument("--n", type=int, default=128)
    e.add_argument("--seed", type=int, default=900000,
                   help="base seed of the evaluation set (never the held-out 10 000)")
    e.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    e.add_argument("--out", type=Path, required=True)
    e.add_argument("--force", action="store_true")
    r = sub.add_parser("rounds", help="what flew each round, against the fixed profile")
    r.add_argument("--cache", type=Path, required=True)
    r.add_argument("--rounds", default="0")
    r.add_argument("--preset", default="friction", choices=("friction", "smooth"))
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--force", action="store_true")
    g = sub.add_parser("agree", help="how far two rounds' labels of the same flights agree")
    g.add_argument("a", help="CACHE:ROUND")
    g.add_argument("b", help="CACHE:ROUND, the same lifts flown the same way")
    args = ap.parse_args(argv)
    return {"collect": collect, "fit": fit_cmd, "combine": combine, "select": select,
            "rounds": rounds_cmd, "agree": agree_cmd}[args.cmd](args)


if __name__ == "__main__":
    raise SystemExit(main())
