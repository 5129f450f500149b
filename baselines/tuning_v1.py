"""The best fixed profile of each family on ``CraneLift-v1``, for each reward preset.

Every family of :mod:`baselines.profiles` (and the mass-scheduled two-phase profile,
:class:`~baselines.profiles.MassScheduled`) is tuned by CMA-ES (the maintained ``cma`` package,
ask/tell, seeded) over the ``train`` scenario set. The objective of a candidate is the mean
over the lifts of

    J = cost + TIME_PENALTY x max(0, T - TIME_FACTOR x T_full)

with ``cost`` the preset's episode cost (``ep_cost``: friction + contact energy in kJ for
``"friction"``; the weighted peak power, tension, acceleration and exit-sway terms for
``"smooth"``), ``T`` the lift time and ``T_full`` the full-speed profile's lift time on the
same lift (the targets of the agents allow 1.05 x the full-speed time); a failed or truncated
lift counts ``T`` = the time limit and adds :data:`FAILURE_PENALTY`.

Each generation evaluates its whole population in one batched vector env (population x
lifts sub-environments; the parameters as per-env arrays). The search is elitist (the best
candidate ever evaluated wins) and its first generation holds the family's default
parameters, so the result is never worse on the training set than the untuned profile.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.evaluate import evaluate
from baselines.profiles import PROFILE_CLASSES, MassScheduled
from baselines.scenario_sets import get_scenario_set
from crane_env.envs.spec import PRESETS
from crane_env.scenario import Scenario

TIME_FACTOR = 1.05
#: cost units per second of lift time beyond TIME_FACTOR x the full-speed time. The smooth
#: preset's cost falls as the lift slows, so a mild penalty is a price, not a limit: at 1
#: per s its best profile took 1.098 x the full-speed time. At 20 per s a 0.1 s overrun costs
#: 2 units (the best profile's whole cost is 6.5), which keeps it within the 1.05 x of the
#: targets (1.042 x on the held-out lifts).
TIME_PENALTY = {"friction": 1.0, "smooth": 20.0}
FAILURE_PENALTY = 50.0
ENV_ID = "CraneLift-v1"
TUNED_V1_PATH = Path(__file__).with_name("tuned_v1.json")

_J = (0.2, 1.5, False)  # accelerations (full speed per s)
#: family -> parameter -> (low, high, log-scale)
FAMILIES: dict[str, dict[str, tuple[float, float, bool]]] = {
    "full_speed": {"v_max": (0.5, 1.0, False)},
    "linear_ramp": {"v_max": (0.5, 1.0, False), "t_ramp": (0.3, 6.0, False)},
    "trapezoid": {"v_max": (0.5, 1.0, False), "accel": _J, "decel": (0.1, 2.0, True),
                  "v_end": (0.3, 1.0, False), "h_end": (5.0, 10.2, False)},
    "s_curve": {"v_max": (0.5, 1.0, False), "accel": _J, "jerk": (0.3, 30.0, True)},
    "two_phase": {"v_slow": (0.1, 1.0, False), "h_switch": (0.0, 3.0, False),
                  "v_fast": (0.5, 1.0, False), "accel": _J, "v_exit": (0.3, 1.0, False),
                  "h_exit": (5.0, 10.2, False)},
    "wall_aware": {"v_max": (0.5, 1.0, False), "v_min": (0.2, 1.0, False),
                   "margin_ref": (0.001, 0.05, True), "horizon": (0.05, 1.0, False),
                   "accel": _J},
    "tuned": {"v_slow": (0.1, 1.0, False), "h_switch": (0.0, 3.0, False),
              "v_fast": (0.5, 1.0, False), "accel": _J, "jerk": (0.3, 30.0, True),
              "v_exit": (0.3, 1.0, False), "h_exit": (5.0, 10.2, False)},
    "mass_scheduled": {f"{k}_{end}": b for end in ("light", "heavy") for k, b in (
        ("v_slow", (0.1, 1.0, False)), ("h_switch", (0.0, 3.0, False)),
        ("v_fast", (0.5, 1.0, False)), ("accel", _J))},
}


def family_class(family: str) -> type:
    if family == "mass_scheduled":
        return MassScheduled
    if family not in PROFILE_CLASSES:
        raise ValueError(f"unknown family {family!r}; families: {', '.join(FAMILIES)}")
    return PROFILE_CLASSES[family]


def defaults(family: str) -> dict[str, float]:
    """The family's default parameters, clipped into its bounds (the first candidate)."""
    cls = family_class(family)
    out = {}
    for k, (lo, hi, _) in FAMILIES[family].items():
        v = cls.PARAMS[k][0]
        v = hi if (v is None or not math.isfinite(v)) else v
        out[k] = float(min(max(v, lo), hi))
    return out


def bounds_to_unit(bounds: Mapping[str, tuple[float, float, bool]],
                   params: Mapping[str, float]) -> np.ndarray:
    """Parameters -> the unit cube of ``bounds`` (name -> (low, high, log-scale)), clipped."""
    x = []
    for k, (lo, hi, log) in bounds.items():
        v = min(max(params[k], lo), hi)
        x.append((math.log(v / lo) / math.log(hi / lo)) if log else (v - lo) / (hi - lo))
    return np.array(x)


def bounds_from_unit(bounds: Mapping[str, tuple[float, float, bool]],
                     x: np.ndarray) -> dict[str, float]:
    """The unit cube of ``bounds`` -> parameters (``x`` clipped to [0, 1])."""
    out = {}
    for (k, (lo, hi, log)), xi in zip(bounds.items(), np.clip(x, 0.0, 1.0), strict=True):
        out[k] = float(lo * (hi / lo) ** xi) if log else float(lo + (hi - lo) * xi)
    return out


def to_unit(family: str, params: Mapping[str, float]) -> np.ndarray:
    return bounds_to_unit(FAMILIES[family], params)


def from_unit(family: str, x: np.ndarray) -> dict[str, float]:
    return bounds_from_unit(FAMILIES[family], x)


def make_profile(family: str, params: Mapping[str, Any], name: str | None = None):
    """A profile of ``family`` with ``params`` (floats, or arrays of one value per env)."""
    return family_class(family)(name=name, **params)


def episode_objective_v1(r: Mapping[str, Any], t_full: float, preset: str,
                         time_limit: float) -> float:
    """J of one lift (see the module docstring)."""
    t = r["lift_time"] if r["success"] else time_limit
    j = r["cost"] + TIME_PENALTY[preset] * max(0.0, t - TIME_FACTOR * t_full)
    return float(j + (0.0 if r["success"] else FAILURE_PENALTY))


def full_speed_times(scenarios: Sequence[Scenario], preset: str) -> np.ndarray:
    """The full-speed profile's lift time on each lift (s)."""
    res = evaluate("full_speed", list(scenarios), env_id=ENV_ID,
                   env_kwargs={"reward_preset": preset}, progress=False,
                   batch=max(1, len(scenarios)))
    t = np.array([r["lift_time"] for r in res])
    if not np.isfinite(t).all():
        raise RuntimeError("the full-speed profile failed a training lift: its time is the "
                           "reference of the time constraint")
    return t


def batch_objective(family: str, candidates: Sequence[Mapping[str, float]],
                    scenarios: Sequence[Scenario], t_full: np.ndarray, preset: str
                    ) -> np.ndarray:
    """Mean J of each candidate over ``scenarios``, all candidates in one batch."""
    m, k = len(candidates), len(scenarios)
    arrays = {key: np.repeat([c[key] for c in candidates], k) for key in FAMILIES[family]}
    res = evaluate(make_profile(family, arrays), list(scenarios) * m, env_id=ENV_ID,
                   env_kwargs={"reward_preset": preset}, progress=False, batch=m * k)
    tl = float(res[0]["time_limit"])
    j = np.array([episode_objective_v1(r, t_full[i % k], preset, tl)
                  for i, r in enumerate(res)])
    return j.reshape(m, k).mean(axis=1)


def tune_family(family: str, preset: str, scenarios: Sequence[Scenario], t_full: np.ndarray,
                *, popsize: int = 8, generations: int = 12, seed: int = 0, sigma0: float = 0.25,
                log: Callable[[str], None] = print,
                objective: Callable[..., np.ndarray] = batch_objective) -> dict[str, Any]:
    """CMA-ES (``cma``, seeded with ``seed + 1``: 0 means random there) on one family.
    ``objective`` scores a generation (:func:`batch_objective`'s signature; default: all
    candidates in one batch; :func:`crane_env.distributed.tune_v1_objective`: one Ray task per
    candidate, the optimiser staying here)."""
    import cma

    x0 = to_unit(family, defaults(family))
    es = cma.CMAEvolutionStrategy(x0, sigma0, {"bounds": [0.0, 1.0], "popsize": popsize,
                                               "seed": seed + 1, "verbose": -9})
    best_x, best_j = x0, math.inf
    history = []
    for g in range(generations):
        xs = es.ask()
        if g == 0:
            xs[0] = x0.copy()  # the default profile is a candidate
        js = objective(family, [from_unit(family, x) for x in xs], scenarios, t_full, preset)
        es.tell(xs, js.tolist())
        i = int(np.argmin(js))
        if js[i] < best_j:
            best_j, best_x = float(js[i]), np.array(xs[i])
        history.append(float(js.min()))
        log(f"  {family} [{preset}] generation {g + 1}/{generations}: best {js.min():.4f}, "
            f"best so far {best_j:.4f}")
    return {"params": from_unit(family, best_x), "objective": best_j, "history": history}


def tune_v1(*, presets: Sequence[str] = PRESETS, families: Sequence[str] = tuple(FAMILIES),
            n_train: int = 48, popsize: int = 8, generations: int = 12, seed: int = 0,
            n_heldout: int = 64, log: Callable[[str], None] = print,
            objective: Callable[..., np.ndarray] = batch_objective) -> dict[str, Any]:
    """Tune every family for every preset; returns the data of ``tuned_v1.json``
    (``objective``: see :func:`tune_family`)."""
    for p in presets:
        if p not in PRESETS:
            raise ValueError(f"unknown preset {p!r}; presets: {', '.join(PRESETS)}")
    for f in families:
        if f not in FAMILIES:
            raise ValueError(f"unknown family {f!r}; families: {', '.join(FAMILIES)}")
    train = get_scenario_set("train", n_train)
    held = get_scenario_set("heldout", n_heldout) if n_heldout else []
    t0 = time.perf_counter()
    data: dict[str, Any] = {
        "env": ENV_ID, "objective": "mean over lifts of ep_cost + "
        f"{TIME_PENALTY} x max(0, T - {TIME_FACTOR} T_full) (+{FAILURE_PENALTY} if failed)",
        "settings": {"n_train": n_train, "n_heldout": n_heldout, "popsize": popsize,
                     "generations": generations, "seed": seed,
                     "optimiser": "cma (CMA-ES), seed + 1"},
        "presets": {}}
    for preset in presets:
        t_full = full_speed_times(train, preset)
        t_held = full_speed_times(held, preset) if n_heldout else None
        out: dict[str, Any] = {}
        for fam in families:
            r = tune_family(fam, preset, train, t_full, popsize=popsize,
                            generations=generations, seed=seed, log=log, objective=objective)
            if n_heldout:
                r["heldout"] = float(objective(fam, [r["params"]], held, t_held, preset)[0])
            out[fam] = r
        best = min(out, key=lambda f: out[f]["objective"])
        data["presets"][preset] = {"best": best, "families": out,
                                   "settings": dict(data["settings"])}
        log(f"[{preset}] best family on the training set: {best} "
            f"({out[best]['objective']:.4f})")
    data["wall_time_s"] = round(time.perf_counter() - t0, 1)
    return data


def merge_presets(old: Mapping[str, Any] | None, new: Mapping[str, Any]) -> dict[str, Any]:
    """``new`` with the presets of ``old`` that ``new`` does not retune (each preset keeps its
    own settings), so presets can be tuned in separate runs."""
    out = dict(new)
    if old and old.get("env") == new.get("env"):
        out["presets"] = {**old.get("presets", {}), **new["presets"]}
    return out


def load_tuned_v1(preset: str, family: str | None = None, path: str | Path = TUNED_V1_PATH):
    """The tuned profile of ``family`` (None: the preset's best family on the training set)
    from ``tuned_v1.json``, named ``tuned_v1_<preset>[_<family>]``."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run `crane-env tune-v1` first")
    data = json.loads(path.read_text())
    if preset not in data["presets"]:
        raise ValueError(f"{path} has no preset {preset!r} (has {', '.join(data['presets'])})")
    entry = data["presets"][preset]
    fam = family or entry["best"]
    if fam not in entry["families"]:
        raise ValueError(f"{path} has no family {fam!r} for {preset!r}")
    name = f"tuned_v1_{preset}" + ("" if family is None else f"_{family}")
    return make_profile(fam, entry["families"][fam]["params"], name=name)


__all__ = ["FAILURE_PENALTY", "FAMILIES", "bounds_from_unit", "bounds_to_unit", "TIME_FACTOR", "TIME_PENALTY", "TUNED_V1_PATH",
           "batch_objective", "defaults", "episode_objective_v1", "from_unit",
           "full_speed_times", "load_tuned_v1", "make_profile", "merge_presets", "to_unit", "tune_family",
           "tune_v1"]
