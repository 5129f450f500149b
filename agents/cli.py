"""``crane-env train``: train a Stable-Baselines3 agent (SB3 and torch load inside the
command, so the CLI starts fast)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents import ALGOS, CONFIG_DIR

#: what `crane-env train` trains: the committed agents' algorithms and sb3-contrib's
#: RecurrentPPO (no default config: --config, e.g. configs/agents/recurrent_ppo_v1_friction.yaml)
TRAIN_ALGOS = (*ALGOS, "recurrent_ppo")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "train", help="train a PPO / SAC / TD3 / RecurrentPPO agent on CraneLift-v0 or -v1",
        description="Train a Stable-Baselines3 agent on the native SB3 VecEnv with "
        "VecNormalize, evaluation on a fixed scenario set, checkpoints and TensorBoard logs.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--algo", choices=TRAIN_ALGOS, required=True)
    p.add_argument("--config", type=Path, default=None,
                   help="training YAML (default: configs/agents/<algo>.yaml; with --resume: the "
                        "run's own config.yaml)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None,
                   help="run directory, new or empty (default: runs/<algo>_seed<seed>, "
                        "numbered _2, _3... when taken; with --resume: the checkpoint's run)")
    p.add_argument("--force", action="store_true",
                   help="use --out even if it holds files: the old directory is moved aside "
                        "to DIR.replaced-<k> first (nothing is deleted)")
    p.add_argument("--total-timesteps", type=int, default=None,
                   help="steps in all (a resumed run continues up to this count)")
    p.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR|CHECKPOINT",
                   help="a run directory (resumes from its latest checkpoint or its model.zip, "
                        "with the normaliser and an off-policy replay buffer) or a checkpoint "
                        "zip (its VecNormalize pkl beside it)")
    p.add_argument("--export", type=Path, default=None, metavar="DIR",
                   help="afterwards copy the best model + normaliser + config + curve to DIR")
    p.add_argument("--entry", default=None,
                   help="the entry of a keyed config file (one config per env id or variant, "
                        "sharing values through YAML anchors, as rl-zoo's); default "
                        "CraneLift-v0")
    p.add_argument("--hyperparams", nargs="+", default=None, metavar="KEY=VALUE",
                   help="override SB3 hyperparameters, values in YAML: n_steps=128 "
                        "learning_rate=3e-4 policy_kwargs.net_arch=[64,64]")
    p.add_argument("--eval-freq", type=int, default=None, metavar="STEPS",
                   help="evaluate on the evaluation set every STEPS steps (the config's "
                        "eval.freq)")
    p.add_argument("--save-freq", type=int, default=None, metavar="STEPS",
                   help="checkpoint every STEPS steps (the config's checkpoint.freq)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)
    q = sub.add_parser(
        "enjoy", help="replay a saved agent on CraneLift-v0 (returns; frames or a live view)",
        description="Run a saved agent (a run directory, its best/ model or a model zip) for a "
        "few episodes through gymnasium.make('CraneLift-v0') with the run's physics and "
        "reward weights: prints each episode's return, length, success and failure; "
        "--render rgb_array writes the frames as an animated GIF, --render human shows them "
        "live (a matplotlib window; on a headless machine one warning and no window).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    q.add_argument("run", type=Path, help="run directory or model zip")
    q.add_argument("--episodes", type=int, default=1)
    q.add_argument("--seed", type=int, default=0, help="seed of the first episode's scenario")
    q.add_argument("--render", choices=("none", "rgb_array", "human"), default="none")
    q.add_argument("--out", type=Path, default=Path("enjoy.gif"),
                   help="the GIF of --render rgb_array")
    q.add_argument("--stochastic", action="store_true", help="sample the policy's actions")
    q.set_defaults(func=enjoy)
    _add_sweep_parser(sub)


def _add_sweep_parser(sub) -> None:
    from crane_env.distributed import add_ray_arguments

    w = sub.add_parser(
        "sweep", help="Ray Tune over hyperparameters or reward weights (one SB3 run per trial)",
        description="Sample training configs (an Optuna TPE, Optuna CMA-ES or random sampler, "
        "seeded) with ASHA early stopping; each trial is one `crane-env train` run in "
        "OUT/trials/<trial id>/ with its checkpoints, reporting every evaluation to Tune. "
        "Writes OUT/sweep.csv and OUT/sweep.md (the best trial first). Parameters are "
        "dotted config keys: --param hyperparams.learning_rate=loguniform:1e-4:1e-3 "
        "env.reward_weights.friction=uniform:1:10 hyperparams.n_epochs=int:2:10 "
        "hyperparams.policy_kwargs.net_arch=choice:[64,64],[256,256]. Needs the dist extra.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    w.add_argument("--algo", choices=ALGOS, required=True)
    w.add_argument("--config", type=Path, default=None,
                   help="training YAML (default: configs/agents/<algo>.yaml)")
    w.add_argument("--entry", default=None, help="the entry of a keyed config file")
    w.add_argument("--param", nargs="+", required=True, metavar="KEY=DIST:LOW:HIGH",
                   help="a swept parameter: uniform, loguniform, int (inclusive) or "
                        "choice:V1,V2,...")
    w.add_argument("--num-samples", type=int, default=8, help="trials")
    w.add_argument("--search", choices=("optuna", "cma", "random"), default="optuna",
                   help="sampler (optuna: TPE; cma: Optuna's CMA-ES)")
    w.add_argument("--metric", default="mean_reward",
                   choices=("mean_reward", "friction_plus_contact", "friction_energy",
                            "contact_energy", "success_rate", "lift_time"),
                   help="the evaluation figure compared (max for mean_reward and success_rate,"
                        " min for the others); reward-weight sweeps change the reward, so "
                        "compare them on a physical figure")
    w.add_argument("--reduction-factor", type=int, default=2, help="ASHA's reduction factor")
    w.add_argument("--max-concurrent", type=int, default=None,
                   help="trials at once (default: one per CPU)")
    w.add_argument("--seed", type=int, default=0, help="sampler seed and every trial's seed")
    w.add_argument("--total-timesteps", type=int, default=None, help="steps per trial")
    w.add_argument("--eval-freq", type=int, default=None, metavar="STEPS",
                   help="evaluate (and report to Tune) every STEPS steps")
    w.add_argument("--save-freq", type=int, default=None, metavar="STEPS",
                   help="checkpoint every STEPS steps")
    w.add_argument("--hyperparams", nargs="+", default=None, metavar="KEY=VALUE",
                   help="fixed SB3 hyperparameter overrides (as crane-env train)")
    w.add_argument("--out", type=Path, default=None,
                   help="sweep directory on storage every node can write, new or empty "
                        "(default: runs/sweep/<algo>_seed<seed>, numbered _2, _3...)")
    w.add_argument("--quiet", action="store_true", help="no Tune progress table")
    add_ray_arguments(w, "the trials")
    w.set_defaults(func=run_sweep)


def run_sweep(args) -> int:
    from agents.sweep import check_searcher, parse_params, sweep
    from agents.train import parse_overrides
    from crane_env import distributed
    from crane_env.errors import ConfigError
    from crane_env.io import check_writable, numbered_dir

    distributed.require_ray("--ray" if not args.address else "--address")
    if args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    for flag, v in (("--num-samples", args.num_samples), ("--total-timesteps",
                    args.total_timesteps), ("--eval-freq", args.eval_freq),
                    ("--save-freq", args.save_freq), ("--max-concurrent", args.max_concurrent),
                    ("--num-cpus", args.num_cpus)):
        if v is not None and v < 1:
            raise ConfigError(flag, f"{v}: at least 1 is required")
    if args.reduction_factor < 2:
        raise ConfigError("--reduction-factor", f"{args.reduction_factor}: at least 2")
    check_searcher(args.search)
    params = parse_params(args.param)
    overrides: dict = {}
    if args.total_timesteps is not None:
        overrides["total_timesteps"] = args.total_timesteps
    if args.eval_freq is not None:
        overrides["eval"] = {"freq": args.eval_freq}
    if args.save_freq is not None:
        overrides["checkpoint"] = {"freq": args.save_freq}
    hp = parse_overrides(args.hyperparams)
    if hp:
        overrides_hp = {f"hyperparams.{k}": v for k, v in hp.items()}
        clash = set(overrides_hp) & set(params)
        if clash:
            raise ConfigError("--hyperparams", f"{sorted(clash)[0]} is also swept (--param)")
    else:
        overrides_hp = {}
    config_path = args.config or CONFIG_DIR / f"{args.algo}.yaml"
    if args.out is None:
        out = numbered_dir(Path("runs") / "sweep" / f"{args.algo}_seed{args.seed}")
    else:
        out = Path(args.out)
        if out.is_file():
            raise ConfigError("--out", f"{out} is a file; a sweep directory is expected")
        if out.is_dir() and any(out.iterdir()):
            raise ConfigError("--out", f"{out} is not empty; choose a new directory (earlier "
                                       "trials are never overwritten)")
        check_writable(out)
    fixed = {**overrides}
    if overrides_hp:  # fixed hyperparameters travel with every trial's sampled values
        from agents.sweep import _nested
        from agents.train import deep_update

        for k, v in overrides_hp.items():
            deep_update(fixed, _nested(k, v))
    cluster = distributed.connect_from_args(args)
    try:
        rows = sweep(algo=args.algo, out=out, params=params, num_samples=args.num_samples,
                     config_path=config_path, entry=args.entry, overrides=fixed,
                     seed=args.seed, metric=args.metric, search=args.search,
                     reduction_factor=args.reduction_factor,
                     max_concurrent=args.max_concurrent, cluster=cluster,
                     verbose=0 if args.quiet else 1)
    finally:
        distributed.close(cluster)
    best = rows[0] if rows else None
    print(f"wrote {out / 'sweep.csv'} and {out / 'sweep.md'}"
          + (f"; best trial {best['trial']} ({best['run_dir']})" if best else ""))
    return 0


def run(args) -> int:
    import yaml

    from agents.train import (
        TrainingInterrupted,
        checkpoint_files,
        deep_update,
        export_run,
        load_train_config,
        parse_overrides,
        run_dir_of,
        train,
    )
    from crane_env.errors import ConfigError
    from crane_env.io import numbered_dir

    if args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise ConfigError("--total-timesteps", f"{args.total_timesteps}: at least 1 is required")
    for flag, v in (("--eval-freq", args.eval_freq), ("--save-freq", args.save_freq)):
        if v is not None and v < 1:
            raise ConfigError(flag, f"{v}: at least 1 step is required")
    overrides: dict = {}
    if args.eval_freq is not None:
        overrides["eval"] = {"freq": args.eval_freq}
    if args.save_freq is not None:
        overrides["checkpoint"] = {"freq": args.save_freq}
    hp = parse_overrides(args.hyperparams)
    config_path = args.config
    seed = args.seed
    out = args.out
    if args.resume is not None:
        model_path = checkpoint_files(args.resume)[0]  # refuses a missing or corrupt one
        run_dir = run_dir_of(model_path)
        out = out or run_dir
        record = run_dir / "config.yaml"
        if config_path is None and record.exists():
            rec = yaml.safe_load(record.read_text()) or {}
            cfg = load_train_config(None, args.algo,
                                    deep_update(dict(rec.get("config") or {}), overrides),
                                    hyperparams=hp)
            seed = rec.get("seed", seed) if args.seed == 0 else seed
            config_path = rec.get("config_path")
        else:
            cfg = load_train_config(config_path or CONFIG_DIR / f"{args.algo}.yaml", args.algo,
                                    overrides, entry=args.entry, hyperparams=hp)
    else:
        config_path = config_path or CONFIG_DIR / f"{args.algo}.yaml"
        if args.config is None and not config_path.exists():
            print(f"crane-env train: --algo {args.algo} has no default config "
                  f"({config_path} does not exist); pass --config, e.g. "
                  f"{CONFIG_DIR / (args.algo + '_v1_friction.yaml')}", file=sys.stderr)
            return 2
        cfg = load_train_config(config_path, args.algo, overrides, entry=args.entry,
                                hyperparams=hp)
    if out is None:
        out = numbered_dir(Path("runs") / f"{args.algo}_seed{seed}")
    try:
        run_dir = train(cfg, seed=seed, out=out, total_timesteps=args.total_timesteps,
                        resume=args.resume, config_path=config_path,
                        verbose=0 if args.quiet else 1, force=args.force)
    except TrainingInterrupted as exc:
        print(f"crane-env train: {exc}; continue with: crane-env train --algo {args.algo} "
              f"--resume {exc.run_dir}", file=sys.stderr)
        return 128 + exc.signum
    print(f"trained {args.algo} (seed {seed}) into {run_dir}")
    if args.export is not None:
        dest = export_run(run_dir, args.export)
        print(f"exported the best model to {dest}")
    return 0


def enjoy(args) -> int:
    """``crane-env enjoy``: the episodes of a saved agent (see the parser's description)."""
    import gymnasium as gym

    from agents.envs import physics_kwargs
    from agents.policy import SB3Policy
    from crane_env.envs import ENV_ID, register_envs
    from crane_env.envs.lift import failure_name
    from crane_env.errors import ConfigError

    if args.episodes < 1:
        raise ConfigError("--episodes", f"{args.episodes}: at least 1 is required")
    pol = SB3Policy(args.run, deterministic=not args.stochastic)
    env_cfg = (pol.record.get("config") or {}).get("env") or {}
    kwargs = physics_kwargs(env_cfg)
    steps = kwargs.pop("max_episode_steps", None)
    if env_cfg.get("reward_weights"):
        kwargs["reward_weights"] = {k: float(v) for k, v in env_cfg["reward_weights"].items()}
    register_envs()
    mode = None if args.render == "none" else args.render
    env = gym.make(ENV_ID, render_mode=mode, max_episode_steps=steps, **kwargs)
    frames = []
    try:
        for ep in range(args.episodes):
            obs, info = env.reset(seed=args.seed + ep)
            if mode == "rgb_array":
                frames.append(env.render())
            ret, n, done = 0.0, 0, False
            while not done:
                obs, r, term, trunc, info = env.step(pol.act(obs))
                ret += float(r)
                n += 1
                done = term or trunc
                if mode == "rgb_array":
                    frames.append(env.render())
            fail = failure_name(info["failure"]) or ("time_limit" if trunc else "none")
            print(f"episode {ep}: return {ret:.3f}, {n} steps ({info['time']:.1f} s), "
                  f"success {bool(info['is_success'])}, failure {fail}")
    finally:
        env.close()
    if frames:
        from crane_env.envs.render import save_animation

        path = save_animation(frames, args.out, fps=env.metadata.get("render_fps", 10.0))
        print(f"{len(frames)} frames written to {path}")
    return 0


__all__ = ["add_parser", "enjoy", "run", "run_sweep"]
