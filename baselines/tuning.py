"""Tuning of the ``tuned`` profile: a small CMA-ES over the two-phase + S-curve family.

The family is :class:`~baselines.profiles.Tuned` (creep speed ``v_slow`` for the first
``h_switch`` m, ``v_fast`` after it, ``v_exit`` once the hook has travelled ``h_exit``, the
transitions limited by ``accel`` and ``jerk``). The objective is the mean of
:func:`baselines.evaluate.episode_objective` over the ``train`` scenario set (friction +
contact energy in kJ + 0.1 kJ per s of lift time beyond 15 s; a failed lift adds 50 kJ and
counts the time limit).

Every generation evaluates its whole population in one batched vector env (population x
scenarios sub-environments, the parameters as per-env arrays). The search is elitist: the
best candidate ever evaluated is returned. The first generation contains the members of the
family that reproduce the fixed baselines (S-curve, two-phase, ramps), so the result scores at
least as well as those on the training set.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.evaluate import evaluate
from baselines.profiles import TUNED_PATH, Tuned
from baselines.scenario_sets import TRAIN_SEED, get_scenario_set
from baselines.tuning_v1 import bounds_from_unit, bounds_to_unit
from crane_env.scenario import Scenario

#: tuned parameter -> (low, high, log-scale)
BOUNDS: dict[str, tuple[float, float, bool]] = {
    "v_slow": (0.1, 1.0, False),
    "h_switch": (0.0, 3.0, False),
    "v_fast": (0.5, 1.0, False),
    "accel": (0.2, 1.5, False),
    "jerk": (0.3, 30.0, True),
    "v_exit": (0.3, 1.0, False),
    "h_exit": (5.0, 10.2, False),
}
KEYS = tuple(BOUNDS)
#: members of the family in the first generation (the fixed baselines it contains)
SEEDS: tuple[dict[str, float], ...] = (
    {"v_slow": 1.0, "h_switch": 0.0, "v_fast": 1.0, "accel": 1.0, "jerk": 2.0, "v_exit": 1.0,
     "h_exit": 10.2},  # s_curve
    {"v_slow": 0.3, "h_switch": 0.5, "v_fast": 1.0, "accel": 1.0, "jerk": 30.0, "v_exit": 1.0,
     "h_exit": 10.2},  # two_phase
    {"v_slow": 1.0, "h_switch": 0.0, "v_fast": 1.0, "accel": 1.0 / 3.0, "jerk": 30.0,
     "v_exit": 1.0, "h_exit": 10.2},  # linear_ramp (3 s)
    {"v_slow": 1.0, "h_switch": 0.0, "v_fast": 1.0, "accel": 1.5, "jerk": 30.0, "v_exit": 1.0,
     "h_exit": 10.2},  # full speed (the drive's ramp)
)


def to_unit(params: dict[str, float]) -> np.ndarray:
    return bounds_to_unit(BOUNDS, params)


def from_unit(x: np.ndarray) -> dict[str, float]:
    return bounds_from_unit(BOUNDS, x)


def batch_objective(candidates: Sequence[dict[str, float]], scenarios: Sequence[Scenario],
                    *, env_kwargs=None) -> np.ndarray:
    """Mean training objective of each candidate over ``scenarios``, all in one batch."""
    m, k = len(candidates), len(scenarios)
    arrays = {key: np.repeat([c[key] for c in candidates], k) for key in KEYS}
    pol = Tuned(**arrays)
    res = evaluate(pol, list(scenarios) * m, env_kwargs=env_kwargs, progress=False,
                   batch=m * k)
    j = np.array([r["objective"] for r in res]).reshape(m, k)
    return j.mean(axis=1)


def cma_es(f, x0: np.ndarray, sigma0: float, *, popsize: int, generations: int,
           extra_first: Sequence[np.ndarray] = (), seed: int = 0, log=print):
    """A compact (mu/mu_w, lambda) CMA-ES on [0, 1]^d (samples clipped) minimising ``f``,
    which takes a list of points and returns their values. Returns the best point and value
    ever evaluated and the history (generation, best so far)."""
    rng = np.random.default_rng(seed)
    d = len(x0)
    lam = popsize
    mu = lam // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()
    mueff = 1.0 / np.sum(w ** 2)
    cc = (4 + mueff / d) / (d + 4 + 2 * mueff / d)
    cs = (mueff + 2) / (d + mueff + 5)
    c1 = 2 / ((d + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((d + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0, math.sqrt((mueff - 1) / (d + 1)) - 1) + cs
    chin = math.sqrt(d) * (1 - 1 / (4 * d) + 1 / (21 * d * d))
    mean, sigma = np.array(x0, float), float(sigma0)
    C = np.eye(d)
    ps, pc = np.zeros(d), np.zeros(d)
    best_x, best_f = None, math.inf
    history = []
    for g in range(generations):
        vals, vecs = np.linalg.eigh(C)
        vals = np.maximum(vals, 1e-20)
        B, D = vecs, np.sqrt(vals)
        z = rng.standard_normal((lam, d))
        y = z @ (B * D).T
        x = np.clip(mean + sigma * y, 0.0, 1.0)
        if g == 0 and extra_first:
            x = np.vstack([np.asarray(extra_first), x])
        fx = np.asarray(f(list(x)))
        if g == 0 and extra_first:
            ne = len(extra_first)
            if fx[:ne].min() < best_f:
                best_f, best_x = float(fx[:ne].min()), x[int(np.argmin(fx[:ne]))].copy()
            x, fx = x[ne:], fx[ne:]
        i = int(np.argmin(fx))
        if fx[i] < best_f:
            best_f, best_x = float(fx[i]), x[i].copy()
        history.append((g, best_f))
        log(f"  generation {g + 1:2d}/{generations}: best {fx[i]:.4f}, best ever {best_f:.4f}, "
            f"sigma {sigma:.3f}")
        order = np.argsort(fx)[:mu]
        y_sel = (x[order] - mean) / sigma  # steps actually taken (after clipping)
        yw = w @ y_sel
        mean = mean + sigma * yw
        c_inv_sqrt = B @ np.diag(1 / D) @ B.T
        ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * (c_inv_sqrt @ yw)
        hsig = (np.linalg.norm(ps) / math.sqrt(1 - (1 - cs) ** (2 * (g + 1))) / chin
                < 1.4 + 2 / (d + 1))
        pc = (1 - cc) * pc + hsig * math.sqrt(cc * (2 - cc) * mueff) * yw
        C = ((1 - c1 - cmu) * C + c1 * (np.outer(pc, pc) + (1 - hsig) * cc * (2 - cc) * C)
             + cmu * (y_sel.T * w) @ y_sel)
        sigma *= math.exp((cs / damps) * (np.linalg.norm(ps) / chin - 1))
        sigma = min(sigma, 0.5)
    return best_x, best_f, history


def tune(*, n_train: int = 48, popsize: int = 8, generations: int = 12, seed: int = 0,
         out: Path | None = TUNED_PATH, n_heldout: int = 64, log=print,
         objective=batch_objective) -> dict:
    """Tune the family on ``n_train`` scenarios of the ``train`` set; evaluate the result and
    the seeds on the first ``n_heldout`` of the ``heldout`` set; write ``out`` (JSON).

    ``objective``: how a list of candidates is scored (default :func:`batch_objective`, all
    in one batch; :func:`crane_env.distributed.tune_objective`: one Ray task per candidate,
    the same values)."""
    t0 = time.time()
    train = get_scenario_set("train", n_train)
    log(f"tuning {', '.join(KEYS)} on {n_train} train scenarios: CMA-ES, population "
        f"{popsize}, {generations} generations")
    count = [0]

    def f(xs):
        count[0] += len(xs)
        return objective([from_unit(x) for x in xs], train)

    seeds = [to_unit(s) for s in SEEDS]
    x0 = seeds[0]
    best_x, best_f, hist = cma_es(f, x0, 0.25, popsize=popsize, generations=generations,
                                  extra_first=seeds, seed=seed, log=log)
    # the rounded parameters (those written to the JSON) are the ones evaluated: single lifts
    # are chaotic, so even a 1e-7 change of a parameter changes the figures
    params = {k: round(v, 6) for k, v in from_unit(best_x).items()}
    train_j = float(objective([params], train)[0])
    held = get_scenario_set("heldout", n_heldout)
    held_j = float(objective([params], held)[0]) if n_heldout else None
    data = {
        "family": "Tuned (two-phase + exit zone + S-curve limits)",
        "params": params,
        "objective": {"definition": "mean over episodes of friction + contact energy (kJ) + "
                                    "0.1 kJ/s x max(0, lift time - 15 s); failure: +50 kJ, "
                                    "lift time = time limit",
                      "train": round(train_j, 6),
                      "heldout": None if held_j is None else round(held_j, 6)},
        "settings": {"train_set": f"train (seeds {TRAIN_SEED}..{TRAIN_SEED + n_train - 1})",
                     "n_train": n_train, "n_heldout": n_heldout, "popsize": popsize,
                     "generations": generations, "seed": seed, "evaluations": count[0],
                     "bounds": {k: list(v[:2]) for k, v in BOUNDS.items()},
                     "wall_time_s": round(time.time() - t0, 1)},
        "history": [round(h[1], 6) for h in hist],
    }
    held_text = "not evaluated (n_heldout 0)" if held_j is None else f"{held_j:.4f} kJ"
    log(f"best: {data['params']}\n  train objective {train_j:.4f} kJ, heldout "
        f"{held_text} ({count[0]} evaluations, {time.time() - t0:.0f} s)")
    if out is not None:
        from crane_env.io import atomic_write_text

        atomic_write_text(out, json.dumps(data, indent=2) + "\n")
        log(f"wrote {out}")
    return data


__all__ = ["BOUNDS", "KEYS", "SEEDS", "batch_objective", "cma_es", "from_unit", "to_unit",
           "tune"]
