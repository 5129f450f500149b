"""``crane-env sweep``: Ray Tune over training hyperparameters or reward weights.

Each trial is one Stable-Baselines3 run of :func:`agents.train.train` (the project's training
code: its config validation, VecNormalize, evaluation set, checkpoints and run record), in its
own run directory ``OUT/trials/<trial id>/`` (``config.yaml``, ``checkpoints/``, ``best/``,
``model.zip``, ...). Every evaluation on the evaluation set is reported to Tune (``timesteps``
and the figures of :func:`agents.envs.episode_metrics`, with ``mean_reward``); the ASHA
scheduler stops the trials that fall behind at its rungs (``timesteps`` = the first
evaluation x 2^k). The sampler is Optuna's TPE (``optuna``), Optuna's CMA-ES (``cma``, which
needs the ``cmaes`` package) or Tune's random search (``random``), all seeded.

A parameter is a dotted key of the training config with a distribution::

    hyperparams.learning_rate=loguniform:1e-4:1e-3
    hyperparams.n_epochs=int:2:10
    env.reward_weights.friction=uniform:1:10
    hyperparams.policy_kwargs.net_arch=choice:[64,64],[256,256]

``OUT`` must be on storage every node can write (NFS, or a single machine's disk); the sweep
writes ``OUT/sweep.csv`` and ``OUT/sweep.md`` (one row per trial, the best first) and Tune's own
records under ``OUT/tune/``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from crane_env.errors import ConfigError

DISTRIBUTIONS = ("uniform", "loguniform", "int", "choice")
#: metric -> mode (the reported figures of one evaluation)
METRICS = {"mean_reward": "max", "friction_plus_contact": "min", "friction_energy": "min",
           "contact_energy": "min", "success_rate": "max", "lift_time": "min"}
SEARCHERS = ("optuna", "cma", "random")


def parse_param(item: str) -> tuple[str, tuple]:
    """``KEY=DIST:A:B`` (uniform, loguniform, int: inclusive bounds) or ``KEY=choice:V,V,...``
    (YAML values, split at top-level commas) -> ``(key, (dist, args...))``."""
    import yaml

    key, sep, spec = item.partition("=")
    key = key.strip()
    if not sep or not key or not spec:
        raise ConfigError("--param", f"{item!r}: expected KEY=DIST:LOW:HIGH or "
                                     "KEY=choice:V1,V2 (e.g. hyperparams.learning_rate="
                                     "loguniform:1e-4:1e-3)")
    dist, _, rest = spec.partition(":")
    if dist not in DISTRIBUTIONS:
        raise ConfigError("--param", f"{item!r}: distribution {dist!r}; allowed: "
                                     f"{', '.join(DISTRIBUTIONS)}")
    if dist == "choice":
        values = [yaml.safe_load(v) for v in _split_top(rest)]
        if len(values) < 2:
            raise ConfigError("--param", f"{item!r}: a choice needs at least two values")
        return key, ("choice", values)
    parts = rest.split(":")
    try:
        lo, hi = (int(p) if dist == "int" else float(p) for p in parts)
    except ValueError:
        raise ConfigError("--param", f"{item!r}: {dist} needs two numbers LOW:HIGH"
                                     + (" (integers)" if dist == "int" else "")) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError("--param", f"{item!r}: LOW < HIGH, both finite, is required")
    if dist == "loguniform" and lo <= 0:
        raise ConfigError("--param", f"{item!r}: loguniform needs LOW > 0")
    return key, (dist, lo, hi)


def _split_top(text: str) -> list[str]:
    """Split at the commas outside brackets: ``[64,64],[256,256]`` -> two items."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur:
        out.append(cur)
    return [s.strip() for s in out if s.strip()]


def tune_space(params: Mapping[str, tuple]) -> dict[str, Any]:
    """The Ray Tune search space of the parsed parameters."""
    from ray import tune

    space = {}
    for key, spec in params.items():
        dist = spec[0]
        if dist == "uniform":
            space[key] = tune.uniform(spec[1], spec[2])
        elif dist == "loguniform":
            space[key] = tune.loguniform(spec[1], spec[2])
        elif dist == "int":
            space[key] = tune.randint(spec[1], spec[2] + 1)  # inclusive HIGH
        else:
            space[key] = tune.choice(spec[1])
    return space


def _nested(key: str, value: Any) -> dict:
    out: dict = {}
    cur = out
    parts = key.split(".")
    for p in parts[:-1]:
        cur = cur.setdefault(p, {})
    cur[parts[-1]] = value
    return out


def trial_config(algo: str, config_path: str | Path | None, entry: str | None,
                 overrides: Mapping, values: Mapping[str, Any]) -> dict:
    """The validated training config of one trial: the file, ``overrides``, then the sampled
    ``values`` (dotted keys; ``hyperparams.*`` merged key by key into the file's)."""
    from agents.train import deep_update, load_train_config

    over = copy.deepcopy(dict(overrides))
    hyper: dict = dict(over.pop("hyperparams", None) or {})  # merged key by key, not replaced
    for key, v in values.items():
        v = v.item() if hasattr(v, "item") else v  # numpy scalars from a sampler
        if key.startswith("hyperparams."):
            deep_update(hyper, _nested(key[len("hyperparams."):], v))
        else:
            deep_update(over, _nested(key, v))
    return load_train_config(config_path, algo, over, entry=entry, hyperparams=hyper)


def _searcher(name: str, metric: str, mode: str, seed: int):
    if name == "random":
        from ray.tune.search.basic_variant import BasicVariantGenerator

        return BasicVariantGenerator(random_state=seed)
    from ray.tune.search.optuna import OptunaSearch

    if name == "cma":
        import optuna

        sampler = optuna.samplers.CmaEsSampler(seed=seed)
    else:
        import optuna

        sampler = optuna.samplers.TPESampler(seed=seed)
    return OptunaSearch(metric=metric, mode=mode, sampler=sampler)


def check_searcher(name: str) -> None:
    """The packages of sampler ``name`` are importable (else a ConfigError with the hint)."""
    import importlib.util

    need = {"optuna": ("optuna",), "cma": ("optuna", "cmaes"), "random": ()}[name]
    for mod in need:
        if importlib.util.find_spec(mod) is None:
            raise ConfigError("--search", f"{name!r} needs the {mod} package: pip install "
                                          "'crane_env[dist]'")


def sweep(*, algo: str, out: Path, params: Mapping[str, tuple], num_samples: int,
          config_path: str | Path | None = None, entry: str | None = None,
          overrides: Mapping | None = None, seed: int = 0, metric: str = "mean_reward",
          search: str = "optuna", reduction_factor: int = 2, max_concurrent: int | None = None,
          cluster=None, verbose: int = 1, log: Callable[[str], None] = print) -> list[dict]:
    """Run the sweep (see the module docstring) on ``cluster`` (a connected
    :class:`crane_env.distributed.Cluster`); returns one row per trial, best first, and writes
    ``OUT/sweep.csv`` / ``.md``. Every trial trains with seed ``seed``: the trials differ only
    in their parameters."""
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    from agents.train import train
    from baselines.evaluate import format_markdown, write_table
    from crane_env.distributed import _one_thread
    from crane_env.io import atomic_dir

    overrides = dict(overrides or {})
    mode = METRICS[metric]
    out = Path(out).resolve()
    trials_dir = out / "trials"
    # every corner of the space is a valid config before anything runs
    first = trial_config(algo, config_path, entry, overrides, _corner(params))
    total = int(first["total_timesteps"])
    freq = int(first["eval"]["freq"])
    num_envs = int(first["env"].get("num_envs", 16))
    step = max(1, freq // num_envs) * num_envs  # the callback's evaluation interval (steps)
    if step > total:
        raise ConfigError("--eval-freq", f"{freq}: no evaluation within {total} steps, so a "
                                         "trial would report nothing to Tune")

    def trainable(values: dict) -> None:
        _one_thread()
        trial_id = tune.get_context().get_trial_id()
        cfg = trial_config(algo, config_path, entry, overrides, values)

        last: dict = {}

        def report(num_timesteps: int, figures: dict) -> None:
            last.clear()
            last.update({"timesteps": num_timesteps, **figures})
            if num_timesteps < total:  # the last one after the run is saved (a stop kills it)
                tune.report(dict(last))

        train(cfg, seed=seed, out=trials_dir / trial_id, verbose=0, on_evaluation=report)
        if last and last["timesteps"] >= total:
            tune.report(last)

    scheduler = ASHAScheduler(time_attr="timesteps", metric=metric, mode=mode,
                              grace_period=step, max_t=2 * total,  # never cut a last evaluation
                              reduction_factor=reduction_factor)
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": 1}), param_space=tune_space(params),
        tune_config=tune.TuneConfig(search_alg=_searcher(search, metric, mode, seed),
                                    scheduler=scheduler, num_samples=num_samples,
                                    max_concurrent_trials=max_concurrent),
        run_config=tune.RunConfig(name="tune", storage_path=str(out), verbose=verbose))
    grid = tuner.fit()
    rows = []
    for res in grid:
        cfg = res.config or {}
        trial_id = res.metrics.get("trial_id") if res.metrics else None
        run_dir = trials_dir / trial_id if trial_id else None
        m = res.metrics or {}
        finished = run_dir is not None and (run_dir / "model.zip").exists()
        status = ("error" if res.error else "completed" if finished else "stopped by ASHA")
        row: dict[str, Any] = {"trial": trial_id or "?", "status": status}
        for key in params:
            v = cfg.get(key)
            row[key] = v.item() if hasattr(v, "item") else v
        row["timesteps"] = int(m.get("timesteps", 0) or 0)
        row["evaluations"] = int(m.get("training_iteration", 0) or 0)
        row[metric] = float(m[metric]) if metric in m else math.nan
        row["run_dir"] = str(run_dir.relative_to(out)) if run_dir is not None else ""
        rows.append(row)
        if res.error:
            log(f"trial {row['trial']} failed: {type(res.error).__name__}: {res.error}")
    sign = -1.0 if mode == "max" else 1.0
    rows.sort(key=lambda r: (math.isnan(r[metric]), sign * r[metric] if not math.isnan(
        r[metric]) else 0.0, r["trial"]))
    pre = (f"`crane-env sweep`: {algo}, {num_samples} trials, {search} sampler, ASHA "
           f"(reduction {reduction_factor}, rungs every evaluation x {reduction_factor}^k from "
           f"{step} steps), metric `{metric}` ({mode}) at each trial's last evaluation. Run "
           "directories under this directory.")
    with atomic_dir(out) as tmp:
        write_table(rows, tmp / "sweep", preamble=pre)
    log(format_markdown(rows))
    return rows


def _corner(params: Mapping[str, tuple]) -> dict[str, Any]:
    """The low end (or first choice) of every parameter: a config to validate up front."""
    return {k: (s[1][0] if s[0] == "choice" else s[1]) for k, s in params.items()}


def parse_params(items: Sequence[str] | None) -> dict[str, tuple]:
    if not items:
        raise ConfigError("--param", "at least one parameter to sweep is required")
    out = {}
    for item in items:
        key, spec = parse_param(item)
        if key in out:
            raise ConfigError("--param", f"{key} is given twice")
        out[key] = spec
    return out


__all__ = ["DISTRIBUTIONS", "METRICS", "SEARCHERS", "check_searcher", "parse_param",
           "parse_params", "sweep", "trial_config", "tune_space"]
