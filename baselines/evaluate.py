"""The evaluation harness: any hoist policy over a list of lifts in the batched environment.

:func:`evaluate` runs one episode per scenario, all of them as sub-environments of one
:class:`~crane_env.envs.vector.CraneLiftVectorEnv` (in chunks of ``batch``), and returns one
dict per episode with the figures of :data:`METRICS`; :func:`summarize` averages them per
policy and :func:`write_table` writes the rows as CSV and Markdown.

The tuning objective (:func:`objective`, the ``objective`` column): per episode

    J = friction energy (kJ) + contact energy (kJ) + time_weight (kJ/s) x max(0, T - T_ref)

with T the lift time (time to lift the whole box 0.1 m above the rim), T_ref =
:data:`T_REF` (15 s, the full-speed lift time of the paper profile) and ``time_weight``
:data:`TIME_WEIGHT` (0.1 kJ per s); a failed or truncated lift counts T = the time limit and
adds :data:`FAILURE_PENALTY` (50 kJ). Lower is better.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import HoistPolicy, as_policy
from crane_env.envs.spec import FAILURES
from crane_env.envs.vector import CraneLiftV1VectorEnv, CraneLiftVectorEnv
from crane_env.scenario import Scenario

ENVS = {"CraneLift-v0": CraneLiftVectorEnv, "CraneLift-v1": CraneLiftV1VectorEnv}

#: per-episode figures: key -> (unit, meaning)
METRICS: dict[str, tuple[str, str]] = {
    "success": ("-", "the box left the hold without failure within the time limit"),
    "lift_time": ("s", "time to lift the box's bottom 0.1 m above the rim (successes)"),
    "motor_energy": ("kJ", "motor shaft work (mostly m g h: not reducible)"),
    "friction_energy": ("kJ", "energy dissipated by friction on the cell walls"),
    "contact_energy": ("kJ", "energy dissipated in the wall contacts (impacts)"),
    "contact_impulse": ("N s", "integral of the sum of the corner-wall normal forces"),
    "peak_motor_power": ("kW", "largest motor power at the control instants"),
    "peak_contact_force": ("kN", "largest corner-wall normal force (every RK4 step)"),
    "peak_rope_tension": ("kN", "largest fall tension (every RK4 step)"),
    "objective": ("kJ", "tuning objective J (see the module docstring)"),
}
#: the further per-episode figures of ``CraneLift-v1`` (from its ``ep_*`` info columns)
METRICS_V1: dict[str, tuple[str, str]] = {
    "fc_energy": ("kJ", "wall friction + contact energy (energy ledger)"),
    "peak_power_1ms": ("kW", "largest motor shaft power at any RK4 step"),
    "peak_tension_factor": ("-", "largest dynamic rope-tension factor (peak / static - 1)"),
    "peak_acc_z": ("m/s^2", "largest |vertical acceleration| of the container (every RK4 step)"),
    "exit_sway_speed": ("m/s", "lateral speed of the container at the rim exit"),
    "cost": ("-", "the reward preset's cost (weighted sum of its cost terms)"),
}
_EP_V1 = {"fc_energy": ("ep_fc_energy", 1e-3), "peak_power_1ms": ("ep_peak_motor_power", 1e-3),
          "peak_tension_factor": ("ep_peak_tension_factor", 1.0),
          "peak_acc_z": ("ep_peak_acc_z", 1.0), "exit_sway_speed": ("ep_exit_sway_speed", 1.0),
          "cost": ("ep_cost", 1.0)}
T_REF = 15.0  # s
TIME_WEIGHT = 0.1  # kJ per s beyond T_REF
FAILURE_PENALTY = 50.0  # kJ


def episode_objective(r: Mapping[str, Any], time_limit: float, *,
                      time_weight: float = TIME_WEIGHT, t_ref: float = T_REF,
                      failure_penalty: float = FAILURE_PENALTY) -> float:
    """The tuning objective J of one episode (kJ)."""
    t = r["lift_time"] if r["success"] else time_limit
    j = r["friction_energy"] + r["contact_energy"] + time_weight * max(0.0, t - t_ref)
    return float(j + (0.0 if r["success"] else failure_penalty))


def objective(results: Sequence[Mapping[str, Any]]) -> float:
    """Mean :func:`episode_objective` over the episodes (kJ)."""
    return float(np.mean([r["objective"] for r in results]))


def _policy_name(policy: Any, pol: HoistPolicy) -> str:
    if isinstance(policy, (str, Path)):
        return Path(policy).name if Path(str(policy)).exists() else str(policy)
    return getattr(pol, "name", type(pol).__name__)


def evaluate(policy: Any, scenarios: Sequence[Scenario | None] | int, *, seed: int = 0,
             env_kwargs: Mapping[str, Any] | None = None, progress: bool = True,
             batch: int = 64, name: str | None = None,
             env_id: str = "CraneLift-v0") -> list[dict]:
    """Run ``policy`` for one episode per scenario; one dict per episode.

    Parameters
    ----------
    policy
        A :class:`~baselines.base.HoistPolicy`, a baseline name, a path to a saved agent or a
        callable ``obs (n, 25) -> actions``.
    scenarios
        Scenarios (a ``None`` entry is drawn by the env), or an int: that many drawn scenarios.
        Sub-env ``i`` of a chunk is reset with seed ``seed + i`` (the draw of a ``None`` entry).
    env_kwargs
        Arguments of :class:`~crane_env.envs.vector.CraneLiftVectorEnv` (``config``,
        ``fidelity``, ``control_period``, ``max_episode_steps``, ...); default: ``CraneLift-v0``.
    progress
        Show a tqdm progress bar (episodes done).
    batch
        Sub-environments per vector env (at most 64 runs the single-threaded kernel).
    env_id
        ``"CraneLift-v0"`` or ``"CraneLift-v1"`` (v1 adds :data:`METRICS_V1`; a policy with a
        ``set_observation_spec`` method gets the env's observation spec).
    """
    if env_id not in ENVS:
        raise ValueError(f"unknown env_id {env_id!r}; allowed: {', '.join(ENVS)}")
    pol = as_policy(policy)
    label = name or _policy_name(policy, pol)
    if isinstance(scenarios, (int, np.integer)):
        scenarios = [None] * int(scenarios)
    scenarios = list(scenarios)
    kwargs = dict(env_kwargs or {})
    results: list[dict] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(scenarios), desc=f"evaluate {label}", unit="lift", leave=False)
    try:
        for start in range(0, len(scenarios), batch):
            chunk = scenarios[start:start + batch]
            results.extend(_run_chunk(pol, label, chunk, seed + start, kwargs, start, bar,
                                      ENVS[env_id]))
    finally:
        if bar is not None:
            bar.close()
    return results


def _v0_columns(info: dict) -> dict:
    """``CraneLift-v1`` infos with the v0 columns the harness reads (same quantities)."""
    out = dict(info)
    out["contact_force"] = (info["wall_force_px"] + info["wall_force_mx"] + info["wall_force_py"]
                            + info["wall_force_my"])
    out["contact_force_max"] = info["peak_corner_force"]
    out["fall_tension_max"] = info["peak_fall_tension"]
    out["motor_energy"] = info["ep_motor_energy"]
    out["wall_friction_energy"] = info["ep_friction_energy"]
    out["wall_contact_energy"] = info["ep_contact_energy"]
    return out


def _run_chunk(pol: HoistPolicy, label: str, scenarios: list, seed: int, kwargs: dict,
               index0: int, bar, env_cls=CraneLiftVectorEnv) -> list[dict]:
    n = len(scenarios)
    env = env_cls(num_envs=n, **kwargs)
    v1 = env_cls is CraneLiftV1VectorEnv
    space = getattr(pol, "observation_space", None)
    if space is not None and space.shape != env.single_observation_space.shape:
        raise ValueError(f"policy {label!r} expects observations of shape {space.shape}; "
                         f"{'CraneLift-v1' if v1 else 'CraneLift-v0'} gives "
                         f"{env.single_observation_space.shape}")
    obs, info = env.reset(seed=seed, options={"scenario": scenarios})
    if v1 and hasattr(pol, "set_observation_spec"):
        pol.set_observation_spec(env.observation_spec(0))  # the divisors of this config
    used = env.scenarios
    period = env.task.control_period
    time_limit = env.task.time_limit
    pol.reset(n)
    if v1:
        info = _v0_columns(info)
    e0 = {k: info[k].astype(float).copy() for k in
          ("motor_energy", "wall_friction_energy", "wall_contact_energy")}
    active = np.ones(n, dtype=bool)
    impulse = np.zeros(n)
    p_motor = np.full(n, -np.inf)
    f_peak = np.zeros(n)
    t_peak = info["fall_tension_max"].astype(float).copy()
    final: dict[int, dict] = {}
    max_steps = env.max_episode_steps or 10 ** 9
    for _ in range(max_steps + 1):
        act = np.asarray(pol.act(obs), dtype=np.float32).reshape(n, 1)
        act = np.where(active[:, None], np.nan_to_num(act), 0.0)
        obs, _r, term, trunc, info = env.step(act)
        if v1:
            info = _v0_columns(info)
        impulse[active] += info["contact_force"][active] * period
        p_motor[active] = np.maximum(p_motor[active], info["motor_power"][active])
        f_peak[active] = np.maximum(f_peak[active], info["contact_force_max"][active])
        t_peak[active] = np.maximum(t_peak[active], info["fall_tension_max"][active])
        done = (term | trunc) & active
        for i in np.flatnonzero(done):
            ok = bool(info["is_success"][i])
            fail = FAILURES[int(info["failure"][i])]  # the same integer codes in v0 and v1
            final[i] = {
                "success": ok, "failure": fail or ("" if ok else "time_limit"),
                "time": float(info["time"][i]),
                "motor_energy": (info["motor_energy"][i] - e0["motor_energy"][i]) / 1e3,
                "friction_energy": (info["wall_friction_energy"][i]
                                    - e0["wall_friction_energy"][i]) / 1e3,
                "contact_energy": (info["wall_contact_energy"][i]
                                   - e0["wall_contact_energy"][i]) / 1e3,
            }
            if v1:
                for key, (col, scale) in _EP_V1.items():
                    final[i][key] = float(info[col][i]) * scale
        active &= ~done
        if bar is not None and done.any():
            bar.update(int(done.sum()))
        if not active.any():
            break
    out = []
    for i in range(n):
        f = final.get(i)
        if f is None:  # cannot happen with a time limit; without one, stopped at max_steps
            f = {"success": False, "failure": "time_limit", "time": float(env.task.t[i]),
                 "motor_energy": math.nan, "friction_energy": math.nan,
                 "contact_energy": math.nan}
        sc = used[i]
        r = {"policy": label, "episode": index0 + i, "cargo_mass_t": sc.cargo_mass / 1e3,
             "gap_x_mm": sc.gap_x * 1e3, "gap_y_mm": sc.gap_y * 1e3,
             "success": f["success"], "failure": f["failure"],
             "lift_time": f["time"] if f["success"] else math.nan,
             "motor_energy": float(f["motor_energy"]),
             "friction_energy": float(f["friction_energy"]),
             "contact_energy": float(f["contact_energy"]),
             "contact_impulse": float(impulse[i]),
             "peak_motor_power": float(p_motor[i]) / 1e3,
             "peak_contact_force": float(f_peak[i]) / 1e3,
             "peak_rope_tension": float(t_peak[i]) / 1e3,
             "time_limit": time_limit}
        r["objective"] = episode_objective(r, time_limit)
        if v1:
            for key in _EP_V1:
                r[key] = float(f.get(key, math.nan))
        out.append(r)
    env.close()
    return out


SUMMARY_COLUMNS = ("policy", "episodes", "success_rate", "lift_time", "motor_energy",
                   "friction_energy", "contact_energy", "contact_impulse", "peak_motor_power",
                   "peak_contact_force", "peak_rope_tension", "objective")
SUMMARY_COLUMNS_V1 = SUMMARY_COLUMNS + tuple(METRICS_V1)


def summarize(results: Sequence[Mapping[str, Any]]) -> list[dict]:
    """One row per policy (in order of first appearance): episodes, success rate and the mean
    of each figure over the episodes (the lift time over the successful ones; the peaks are the
    means of the per-episode peaks)."""
    rows = []
    names = list(dict.fromkeys(r["policy"] for r in results))
    for name in names:
        rs = [r for r in results if r["policy"] == name]
        row: dict[str, Any] = {"policy": name, "episodes": len(rs),
                               "success_rate": float(np.mean([r["success"] for r in rs]))}
        keys = SUMMARY_COLUMNS_V1 if "fc_energy" in rs[0] else SUMMARY_COLUMNS
        for key in keys[3:]:
            vals = np.array([r[key] for r in rs], dtype=float)
            vals = vals[np.isfinite(vals)]
            row[key] = float(vals.mean()) if vals.size else math.nan
        rows.append(row)
    return rows


PAIRED_COLUMNS = ("policy", "reference", "metric", "lifts", "reference_mean", "policy_mean",
                  "difference", "se", "ci95_low", "ci95_high", "relative")


def mean_ci(d: np.ndarray) -> tuple[float, float, float, float]:
    """``(mean, se, low, high)`` of the values ``d``: the standard error ``sd / sqrt(n)`` and
    the 95 % interval ``mean +- t(0.975, n - 1) se`` (Student's t); NaN where ``n`` is too
    small (no value: all NaN; one: its mean)."""
    from scipy.stats import t as student_t

    d = np.asarray(d, dtype=float)
    n = len(d)
    mean = float(d.mean()) if n else math.nan
    se = float(d.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    half = float(student_t.ppf(0.975, n - 1) * se) if n > 1 else math.nan
    return mean, se, mean - half, mean + half


def paired(results: Sequence[Mapping[str, Any]], reference: str,
           metrics: Sequence[str] = ("friction_energy", "contact_energy", "objective")
           ) -> list[dict]:
    """Paired comparison of every policy against ``reference`` on the same lifts.

    For each policy and metric: the mean of the per-lift differences ``policy - reference``
    over the lifts where both values are finite, its standard error ``sd / sqrt(n)`` and the
    95 % interval ``mean +- t(0.975, n - 1) se`` (Student's t), and the difference relative to
    the reference's mean on those lifts. Lifts are matched by their ``episode`` index, so all
    policies must have been evaluated on the same scenario list."""
    by = {}
    for r in results:
        by.setdefault(r["policy"], {})[r["episode"]] = r
    if reference not in by:
        raise ValueError(f"reference policy {reference!r} is not among the results "
                         f"({', '.join(by)})")
    ref = by[reference]
    rows = []
    for name, eps in by.items():
        if name == reference:
            continue
        if set(eps) != set(ref):
            raise ValueError(f"policy {name!r} was evaluated on other lifts than {reference!r}")
        for m in metrics:
            a = np.array([eps[k][m] for k in sorted(ref)], dtype=float)
            b = np.array([ref[k][m] for k in sorted(ref)], dtype=float)
            ok = np.isfinite(a) & np.isfinite(b)
            d = a[ok] - b[ok]
            n = int(ok.sum())
            mean, se, lo, hi = mean_ci(d)
            base = float(b[ok].mean()) if n else math.nan
            rows.append({"policy": name, "reference": reference, "metric": m, "lifts": n,
                         "reference_mean": base, "policy_mean": float(a[ok].mean()) if n
                         else math.nan, "difference": mean, "se": se,
                         "ci95_low": lo, "ci95_high": hi,
                         "relative": mean / base if n and base != 0 else math.nan})
    return rows


_UNITS = {"episodes": "", "success_rate": "", **{k: v[0] for k, v in METRICS.items()},
          **{k: v[0] for k, v in METRICS_V1.items()}}
_FORMATS = {"success_rate": "{:.2f}", "lift_time": "{:.2f}", "motor_energy": "{:.1f}",
            "friction_energy": "{:.3f}", "contact_energy": "{:.3f}", "contact_impulse": "{:.0f}",
            "peak_motor_power": "{:.1f}", "peak_contact_force": "{:.1f}",
            "peak_rope_tension": "{:.1f}", "objective": "{:.3f}", "fc_energy": "{:.3f}",
            "peak_power_1ms": "{:.1f}", "peak_tension_factor": "{:.3f}", "peak_acc_z": "{:.2f}",
            "exit_sway_speed": "{:.3f}", "cost": "{:.3f}", "relative": "{:+.2%}",
            "difference": "{:+.4g}", "se": "{:.3g}", "ci95_low": "{:+.4g}",
            "ci95_high": "{:+.4g}", "reference_mean": "{:.4g}", "policy_mean": "{:.4g}"}


def _fmt(key: str, v: Any) -> str:
    if isinstance(v, float):
        return "n/a" if math.isnan(v) else _FORMATS.get(key, "{:.4g}").format(v)
    return str(v)


def format_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as a Markdown table (header with units)."""
    if not rows:
        return ""
    keys = list(rows[0])
    head = [f"{k} ({_UNITS[k]})" if _UNITS.get(k) not in (None, "", "-") else k for k in keys]
    lines = ["| " + " | ".join(head) + " |",
             "|" + "|".join("---" if k == "policy" else "---:" for k in keys) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(k, r[k]) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def write_table(rows: Sequence[Mapping[str, Any]], path_stem: str | Path,
                preamble: str = "") -> tuple[Path, Path]:
    """Write ``rows`` to ``<path_stem>.csv`` and ``<path_stem>.md``; returns both paths."""
    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    keys = list(rows[0]) if rows else list(SUMMARY_COLUMNS)
    with csv_path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    md_path.write_text((preamble.rstrip() + "\n\n" if preamble else "") + format_markdown(rows))
    return csv_path, md_path


__all__ = ["ENVS", "FAILURE_PENALTY", "METRICS", "METRICS_V1", "PAIRED_COLUMNS",
           "SUMMARY_COLUMNS", "SUMMARY_COLUMNS_V1", "paired", "TIME_WEIGHT", "T_REF",
           "episode_objective", "evaluate", "format_markdown", "mean_ci", "objective", "summarize",
           "write_table"]
