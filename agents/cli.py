"""``crane-env train``: train a Stable-Baselines3 agent (SB3 and torch load inside the
command, so the CLI starts fast)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents import ALGOS, CONFIG_DIR


def add_parser(sub) -> None:
    p = sub.add_parser(
        "train", help="train a PPO / SAC / TD3 agent on CraneLift-v0",
        description="Train a Stable-Baselines3 agent on the native SB3 VecEnv with "
        "VecNormalize, evaluation on a fixed scenario set, checkpoints and TensorBoard logs.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--algo", choices=ALGOS, required=True)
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
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    import yaml

    from agents.train import (
        TrainingInterrupted,
        checkpoint_files,
        export_run,
        load_train_config,
        run_dir_of,
        train,
    )
    from crane_env.errors import ConfigError
    from crane_env.io import numbered_dir

    if args.seed < 0:
        raise ConfigError("--seed", f"{args.seed}: a seed is an integer >= 0")
    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise ConfigError("--total-timesteps", f"{args.total_timesteps}: at least 1 is required")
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
            cfg = load_train_config(None, args.algo, rec.get("config") or {})
            seed = rec.get("seed", seed) if args.seed == 0 else seed
            config_path = rec.get("config_path")
        else:
            cfg = load_train_config(config_path or CONFIG_DIR / f"{args.algo}.yaml", args.algo)
    else:
        config_path = config_path or CONFIG_DIR / f"{args.algo}.yaml"
        cfg = load_train_config(config_path, args.algo)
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


__all__ = ["add_parser", "run"]
