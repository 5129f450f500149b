"""Table 3 explained, not tuned (issue 13, item 6): what the stated model gives for the paper's
six friction-power rows, under which averaging window, over which unstated quantities, and why
it cannot give all six.

    PYTHONPATH=. .venv/bin/python scripts/table3_study.py --out docs/reproduction/table3_study

Writes OUT/table3_study.md (the report), OUT/stated_model.csv (every lift of the stated model,
both reevings, all ship phases, the three friction-power definitions), OUT/cells.csv (one line
per grid cell: its six row means and spreads, errors and ratios) and OUT/mechanism.csv (the
demonstration lifts). Every file is written atomically, into a directory that must not hold an
earlier report (``--force`` replaces one). ``--grid tiny`` (2 cells) with ``--phases 2
--t-end 3`` is the test's run.

This is a study, not a fit: no parameter of the model is chosen from it.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from crane_env.config import load_config
from crane_env.io import atomic_dir, check_writable
from crane_env.reproduction import (
    LIFT_TIME,
    PAPER_TABLE3,
    friction_power_definitions,
    table3_phases,
    table3_scenario,
)
from crane_env.simulation import simulate

REPORT = "table3_study.md"
ROW_LABELS = ("4 t / 10 mm", "8 t / 10 mm", "24 t / 10 mm", "28 t / 10 mm", "28 t / 30 mm",
              "28 t / 50 mm")
PAPER = np.array([r[2] for r in PAPER_TABLE3])  # kW
DEFINITIONS = ("hold", "run", "contact")
DEFINITION_TEXT = {
    "hold": "lift-off to hold exit (the reproduction's Table 3)",
    "run": "whole run, t = 0 to the end of the simulation",
    "contact": "contact time only (whole run's energy / time in wall contact)",
}
MU_KINETIC = 0.20  # hold.wall_friction_kinetic of the paper profile (for the preload example)
V_HOIST = 0.694  # m/s, full-speed hook speed (docs/design.md, 'Worked numbers')


@dataclass(frozen=True)
class Cell:
    """One point of the grid over the quantities the paper does not state."""
    layout: str  # model.fall_layout
    reeving: str  # model.reeving
    amplitude: float  # m, ship amplitude along X
    com: float  # m, CoM offset along X
    modulus: float  # Pa, rope.youngs_modulus
    spreader: float  # kg, container.spreader_mass

    def label(self) -> str:
        return (f"{self.layout}, {self.reeving}, A = {self.amplitude * 1e3:g} mm, x_C = "
                f"{self.com:g} m, E = {self.modulus / 1e9:g} GPa, spreader {self.spreader:g} kg")


STATED = {r: Cell("geometric_centre", r, 0.010, 0.09, 1.0e11, 300.0)
          for r in ("independent", "equalised")}

#: the grid's levels and why (the report prints this table)
LEVELS = {
    "layout": (("geometric_centre", "mass_centre"), "both readings of the paper's Fig. 4 "
               "(docs/model.md, 'Fall layout')"),
    "reeving": (("independent", "equalised"), "the paper's two ropes, and a left-right "
                "equaliser (a different topology the paper does not exclude)"),
    "amplitude": ((0.010, 0.020, 0.050, 0.100), "the paper does not state Table 3's ship "
                  "amplitude; 10 mm (the Fig. 9-12 case) up to 100 mm, a large surge/sway for "
                  "a moored ship (0.36 m/s^2 at 0.30 Hz)"),
    "com": ((0.0, 0.09, 0.30), "no offset; the paper's 0.09 m; 0.30 m = 5 % of the length, "
            "the limit of the 60/40 loading rule"),
    "modulus": ((5.0e10, 1.0e11, 1.5e11), "the paper gives no rope modulus; 50-150 GPa on the "
                "metallic area spans fibre-core to IWRC ropes (+-50 % about the design's "
                "100 GPa)"),
    "spreader": ((300.0, 3000.0, 10000.0), "the paper's 300 kg 'grapper', 3 t, and 10 t (a "
                 "telescopic STS spreader with headblock); it adds mass that is suspended but "
                 "not cargo"),
}


def full_grid() -> list[Cell]:
    keys = list(LEVELS)
    return [Cell(**dict(zip(keys, vals, strict=True)))
            for vals in itertools.product(*(LEVELS[k][0] for k in keys))]


def tiny_grid() -> list[Cell]:
    return [STATED["independent"], Cell("mass_centre", "equalised", 0.05, 0.09, 1.0e11, 300.0)]


# ------------------------------------------------------------------ one lift

@lru_cache(maxsize=64)
def _config(layout: str, reeving: str, modulus: float, spreader: float):
    cfg = load_config("paper")
    model = {"fall_layout": layout, "reeving": reeving}
    if reeving == "equalised":
        model["sheaves"] = "massless"  # as reproduction.variants()
    return cfg.replace(model=model, rope={"youngs_modulus": modulus},
                       container={"spreader_mass": spreader})


def lift(job: tuple) -> dict:
    """Simulate one lift: ``job = (cell, mass, gap, phase, t_end)``; the three friction-power
    definitions (W) and what they divide."""
    cell, mass, gap, phase, t_end = job
    cfg = _config(cell.layout, cell.reeving, cell.modulus, cell.spreader)
    traj = simulate(cfg, table3_scenario(mass, gap, phase, cell.amplitude, cell.com), 1.0,
                    t_end=t_end)
    out = friction_power_definitions(traj)
    out.update(status=int(traj.status), lift_off=traj.lift_off_time(),
               hold_exit=traj.hold_exit_time())
    return out


def run_jobs(jobs: list[tuple], workers: int) -> dict[tuple, dict]:
    unique = list(dict.fromkeys(jobs))
    if workers <= 1:
        res = [lift(j) for j in unique]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            res = list(pool.map(lift, unique, chunksize=max(1, len(unique) // (workers * 16))))
    return dict(zip(unique, res, strict=True))


def cell_jobs(cell: Cell, phases: np.ndarray, t_end: float, rows=PAPER_TABLE3,
              amplitudes=None) -> list[tuple]:
    """The lifts of one cell: each row at each phase (``amplitudes``: per row, else the
    cell's)."""
    jobs = []
    for i, (mass, gap, _) in enumerate(rows):
        c = cell if amplitudes is None else Cell(**{**asdict(cell), "amplitude": amplitudes[i]})
        jobs += [(c, mass, gap, float(ph), t_end) for ph in phases]
    return jobs


def row_values(results: dict, jobs: list[tuple], nphase: int, key: str = "hold") -> np.ndarray:
    """(6, nphase) array of ``key`` (kW for powers) of a cell's lifts, from cell_jobs order."""
    v = np.array([results[j][key] for j in jobs], dtype=float).reshape(-1, nphase)
    return v / 1e3 if key in DEFINITIONS else v


# ------------------------------------------------------------------ errors and ratios

def log_errors(means: np.ndarray) -> np.ndarray:
    """|ln(model / paper)| per row (inf for a zero value)."""
    with np.errstate(divide="ignore"):
        return np.abs(np.log(np.asarray(means, dtype=float) / PAPER))


def rel_errors(means: np.ndarray) -> np.ndarray:
    """|model / paper - 1| per row."""
    return np.abs(np.asarray(means, dtype=float) / PAPER - 1.0)


def shape_error(means: np.ndarray) -> tuple[float, float]:
    """Worst-row |ln| error after the best common scale factor c on all six rows (a
    diagnostic of the trends alone, not a calibration): (error, c)."""
    with np.errstate(divide="ignore"):
        lr = np.log(np.asarray(means, dtype=float) / PAPER)
    if not np.all(np.isfinite(lr)):
        return math.inf, math.nan
    return float((lr.max() - lr.min()) / 2), float(math.exp(-(lr.max() + lr.min()) / 2))


def ratio(a: float, b: float) -> float:
    return a / b if b > 0 else math.nan


def trend_ratios(m: np.ndarray) -> dict[str, float]:
    """The ratios of neighbouring rows that carry Table 3's trends."""
    return {"P4/P8": ratio(m[0], m[1]), "P8/P24": ratio(m[1], m[2]),
            "P24/P28": ratio(m[2], m[3]), "P30/P10": ratio(m[4], m[3]),
            "P50/P10": ratio(m[5], m[3])}


TREND_TEXT = {"P4/P8": "P(4 t) / P(8 t)", "P8/P24": "P(8 t) / P(24 t)",
              "P24/P28": "P(24 t) / P(28 t)", "P30/P10": "P(28 t, 30 mm) / P(28 t, 10 mm)",
              "P50/P10": "P(28 t, 50 mm) / P(28 t, 10 mm)"}


def mass_bound(m_a: float, m_b: float, spreader: float) -> float:
    """Ratio of the friction powers of cargo ``m_a`` and ``m_b`` if every force scales with
    the suspended mass (cargo + spreader): (m_a + s) / (m_b + s)."""
    return (m_a + spreader) / (m_b + spreader)


def affine_fit() -> tuple[float, float, float]:
    """Best P = a + b M (a, b >= 0, M = cargo + 300 kg) for the paper's four 10 mm rows in the
    worst-row |ln| sense, by a dense search: (worst error, a kW, b kW/t)."""
    masses = np.array([4.3, 8.3, 24.3, 28.3])
    p = PAPER[:4]
    a = np.linspace(0.0, 1.6, 801)[:, None, None]
    b = np.linspace(0.0, 0.2, 801)[None, :, None]
    with np.errstate(divide="ignore"):
        err = np.abs(np.log((a + b * masses) / p)).max(axis=2)
    err[~np.isfinite(err)] = np.inf
    i, j = np.unravel_index(np.argmin(err), err.shape)
    return float(err[i, j]), float(a[i, 0, 0]), float(b[0, j, 0])


# ------------------------------------------------------------------ formatting

def f3(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def ferr(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:.3f}"


def md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *["| " + " | ".join(r) + " |" for r in rows], ""]


def csv_text(header: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def fmt_csv(x) -> str:
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return "inf" if math.isinf(x) else ("nan" if math.isnan(x) else repr(x))
    return str(x)


# ------------------------------------------------------------------ the study

def summarise_cell(cell: Cell, results: dict, jobs: list[tuple], nphase: int) -> dict:
    v = row_values(results, jobs, nphase)
    means, sds = v.mean(axis=1), v.std(axis=1)
    le, re = log_errors(means), rel_errors(means)
    sh, scale = shape_error(means)
    statuses = [results[j]["status"] for j in jobs]
    return {"cell": cell, "values": v, "means": means, "sds": sds, "log_err": le,
            "rel_err": re, "worst_log": float(le.max()), "worst_rel": float(re.max()),
            "worst_mass_log": float(le[:4].max()), "worst_gap_log": float(le[3:].max()),
            "shape": sh, "scale": scale, "trends": trend_ratios(means),
            "bound": mass_bound(8000.0, 24000.0, cell.spreader),
            "p8_p24_extreme": ratio(v[1].max(), v[2].min()),
            "rise": bool(means[3] < means[4] < means[5]),
            "rise_50": bool(means[5] - means[3] > 2 * math.hypot(sds[5], sds[3])
                            / math.sqrt(nphase)),
            "failed": sum(s != 0 for s in statuses)}


CELL_FIELDS = ["layout", "reeving", "amplitude", "com", "modulus", "spreader"]


def cells_csv(summaries: list[dict]) -> str:
    header = (CELL_FIELDS + [f"mean_{i + 1}" for i in range(6)] + [f"sd_{i + 1}" for i in range(6)]
              + [f"log_err_{i + 1}" for i in range(6)]
              + ["worst_log_err", "worst_rel_err", "worst_mass_log_err", "worst_gap_log_err",
                 "shape_err", "shape_scale", *TREND_TEXT, "bound_P8/P24", "P8/P24_extreme",
                 "rise", "failed"])
    rows = []
    for s in summaries:
        c = asdict(s["cell"])
        rows.append([fmt_csv(c[k]) for k in CELL_FIELDS]
                    + [fmt_csv(float(x)) for x in (*s["means"], *s["sds"], *s["log_err"])]
                    + [fmt_csv(s[k]) for k in ("worst_log", "worst_rel", "worst_mass_log",
                                               "worst_gap_log", "shape", "scale")]
                    + [fmt_csv(s["trends"][k]) for k in TREND_TEXT]
                    + [fmt_csv(s["bound"]), fmt_csv(s["p8_p24_extreme"]), int(s["rise"]),
                       s["failed"]])
    return csv_text(header, rows)


def cell_row(s: dict) -> list[str]:
    c = s["cell"]
    return [c.layout, c.reeving, f"{c.amplitude * 1e3:g}", f"{c.com:g}", f"{c.modulus / 1e9:g}",
            f"{c.spreader:g}", *[f3(x) for x in s["means"]], ferr(s["worst_log"]),
            ferr(s["worst_rel"]), f3(s["trends"]["P8/P24"]), f3(s["bound"]),
            f3(s["trends"]["P50/P10"])]


CELL_HEADER = ["fall layout", "reeving", "A (mm)", "x_C (m)", "E (GPa)", "spreader (kg)",
               *[f"{lab} (kW)" for lab in ROW_LABELS], "worst-row error", "worst abs(r - 1)",
               "P8/P24", "bound (8+s)/(24+s)", "P50/P10"]


def study(grid: list[Cell], phases: int, base_phases: int, t_end: float, workers: int) -> dict:
    if base_phases % phases:
        raise SystemExit("table3_study: --phases must divide --baseline-phases (the grid's "
                         "phases are a subset of the stated model's)")
    ph_base = table3_phases(base_phases)
    ph_grid = ph_base[::base_phases // phases]
    jobs: list[tuple] = []
    base_jobs = {r: cell_jobs(c, ph_base, t_end) for r, c in STATED.items()}
    grid_jobs = {c: cell_jobs(c, ph_grid, t_end) for c in grid}
    # the mechanism demonstration: the ship amplitude proportional to the gap (A = k gap)
    demo = {(r, k): cell_jobs(STATED[r], ph_grid, t_end,
                              amplitudes=[k * g for _, g, _ in PAPER_TABLE3])
            for r in STATED for k in (1.5, 3.0)}
    for js in (*base_jobs.values(), *grid_jobs.values(), *demo.values()):
        jobs += js
    t0, c0 = time.time(), _cpu()
    results = run_jobs(jobs, workers)
    return {"cpu": _cpu() - c0, "results": results, "base_jobs": base_jobs, "grid_jobs": grid_jobs, "demo": demo,
            "n_lifts": len(results), "elapsed": time.time() - t0, "ph_base": ph_base,
            "ph_grid": ph_grid, "t_end": t_end, "workers": workers}


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    import resource

    return sum(resource.getrusage(w).ru_utime + resource.getrusage(w).ru_stime
               for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def stated_csv(st: dict) -> str:
    header = ["reeving", "mass_kg", "gap_m", "phase_rad", "status", "lift_off_s", "hold_exit_s",
              "hold_energy_J", "hold_time_s", "P_hold_W", "run_energy_J", "run_time_s",
              "P_run_W", "contact_time_s", "P_contact_W"]
    rows = []
    for r, jobs in st["base_jobs"].items():
        for j in jobs:
            x = st["results"][j]
            rows.append([r, fmt_csv(j[1]), fmt_csv(j[2]), fmt_csv(j[3]), x["status"],
                         *[fmt_csv(float(x[k])) for k in (
                             "lift_off", "hold_exit", "hold_energy", "hold_time", "hold",
                             "run_energy", "run_time", "run", "contact_time", "contact")]])
    return csv_text(header, rows)


def mechanism_csv(st: dict, nphase: int) -> str:
    header = ["reeving", "k", *[f"mean_{i + 1}" for i in range(6)],
              *[f"sd_{i + 1}" for i in range(6)]]
    rows = []
    for (r, k), jobs in st["demo"].items():
        v = row_values(st["results"], jobs, nphase)
        rows.append([r, fmt_csv(k), *[fmt_csv(float(x)) for x in (*v.mean(1), *v.std(1))]])
    return csv_text(header, rows)


def report(st: dict, grid_name: str, total: float) -> str:
    res, nb, ng = st["results"], len(st["ph_base"]), len(st["ph_grid"])
    base = {r: {d: row_values(res, js, nb, d) for d in DEFINITIONS}
            for r, js in st["base_jobs"].items()}
    frac = {r: row_values(res, js, nb, "contact_time") / row_values(res, js, nb, "run_time")
            for r, js in st["base_jobs"].items()}
    sums = [summarise_cell(c, res, js, ng) for c, js in st["grid_jobs"].items()]
    ranked = sorted(sums, key=lambda s: (s["worst_log"], s["worst_rel"]))
    best = ranked[0]
    L = [
        "# Table 3 explained, not tuned",
        "",
        "Issue 13, item 6. Regenerate with `PYTHONPATH=. .venv/bin/python scripts/table3_study.py"
        " --out docs/reproduction/table3_study` (add `--force` to replace this report). This run: "
        f"{st['n_lifts']} lifts of {st['t_end']:g} s in {total:.0f} s with {st['workers']} "
        f"worker processes on a 2-core machine shared with other jobs ({st['cpu']:.0f} CPU-s "
        f"in all, so about {st['cpu'] / 2:.0f} s on two free cores); grid `{grid_name}`. Data: "
        "[stated_model.csv](stated_model.csv) (every lift of the stated model), "
        "[cells.csv](cells.csv) (every grid cell), [mechanism.csv](mechanism.csv). Back to the "
        "[reproduction report](../reproduction.md).",
        "",
        "**This is a study, not a fit.** No parameter of the model is chosen from it: the "
        "profile `paper` and the reproduction report keep their values; the grid below only "
        "asks whether *any* setting of the quantities the paper leaves unstated could give its "
        "six rows.",
        "",
        "All lifts: full-speed hoisting (speed reference 1.0), ship along X only at 0.30 Hz "
        "(Table 3's 'ship's oscillating toward X direction'), gap equal along X and Y. "
        "'Friction power' is the corner-wall friction (the paper's eqs. 74-75); bearing and "
        "floor friction are not counted.",
        "",
        "## 1. The stated model under three friction-power definitions",
        "",
        "The stated model: profile `paper`, ship amplitude 10 mm, x_C = 0.09 m, E = 100 GPa, "
        "spreader 300 kg, fall layout `geometric_centre`; the paper's independent ropes and, "
        f"beside them, the equalised reeving. Mean (standard deviation) [min-max] over {nb} "
        "ship phases, kW. The paper does not say over which window its 'average power of "
        "friction forces' is taken, so three are given:",
        "",
        *[f"* **{d}**: {DEFINITION_TEXT[d]}" for d in DEFINITIONS],
        "",
        "The contact time is counted in control periods (50 ms) in which a corner's wall "
        "normal force is positive at a step end, so a brief touch counts a whole period: the "
        "'contact' value is a lower bound of the mean power while touching.",
        "",
    ]
    for r in STATED:
        L.append(f"### {r} ropes")
        L.append("")
        rows = []
        for i, lab in enumerate(ROW_LABELS):
            cells = [lab, f"{PAPER[i]:.3f}"]
            for d in DEFINITIONS:
                v = base[r][d][i]
                cells.append(f"{v.mean():.3f} ({v.std():.3f}) [{v.min():.3f}-{v.max():.3f}]")
            cells.append(f"{100 * frac[r][i].mean():.1f}")
            rows.append(cells)
        L += md_table(["row", "paper (kW)", *[f"{d} (kW)" for d in DEFINITIONS],
                       "time in contact (% of run)"], rows)
    L += ["### Model / paper, row by row", "",
          "The ratio of the phase mean to the paper's value, per definition.", ""]
    rows = []
    for i, lab in enumerate(ROW_LABELS):
        rows.append([lab, *[f3(base[r][d][i].mean() / PAPER[i]) for r in STATED
                            for d in DEFINITIONS]])
    L += md_table(["row", *[f"{r}, {d}" for r in STATED for d in DEFINITIONS]], rows)

    # trends of the stated model against the paper
    L += ["### The trends: ratios of neighbouring rows", "",
          "'mass scaling' is the ratio of the suspended masses (cargo + 300 kg spreader), the "
          "value of a friction power proportional to the suspended mass (section 2); for the "
          "gap rows it is 1. Model: lift-off to hold exit.", ""]
    pt = trend_ratios(PAPER)
    scal = {"P4/P8": mass_bound(4000, 8000, 300), "P8/P24": mass_bound(8000, 24000, 300),
            "P24/P28": mass_bound(24000, 28000, 300), "P30/P10": 1.0, "P50/P10": 1.0}
    mt = {r: trend_ratios(base[r]["hold"].mean(axis=1)) for r in STATED}
    L += md_table(["ratio", "paper", "mass scaling", *[f"model, {r}" for r in STATED]],
                  [[TREND_TEXT[k], f3(pt[k]), f3(scal[k]), *[f3(mt[r][k]) for r in STATED]]
                   for k in TREND_TEXT])

    # phase spread: 4 of the 8 phases against all 8
    step = nb // ng
    L += [f"### Phase spread: {ng} phases (the grid's) against {nb}", "",
          f"The grid averages over {ng} ship phases, one in {step} of the {nb} above (the "
          "same lifts). Lift-off to hold exit, kW.", ""]
    rows = []
    for r in STATED:
        v = base[r]["hold"]
        sub = v[:, ::step]
        for i, lab in enumerate(ROW_LABELS):
            se = v[i].std() / math.sqrt(ng)
            rows.append([r, lab, f3(v[i].mean()), f3(v[i].std()), f3(sub[i].mean()),
                         f3(sub[i].std()), f3(sub[i].mean() - v[i].mean()), f3(se)])
    L += md_table(["reeving", "row", f"mean, {nb}", f"sd, {nb}", f"mean, {ng}", f"sd, {ng}",
                   f"difference ({ng} - {nb})", f"sd({nb}) / sqrt({ng})"], rows)

    # ---- section 2: the scaling argument
    s0 = 300.0
    b0 = mass_bound(8000, 24000, s0)
    need = (24000 * pt["P8/P24"] - 8000) / (1 - pt["P8/P24"])
    lb = 0.5 * math.log(pt["P8/P24"] / b0)
    lbg = 0.5 * math.log(pt["P50/P10"])
    aff = affine_fit()
    bounds = {s: mass_bound(8000, 24000, s) for s in LEVELS["spreader"][0]}
    L += [
        "## 2. Why the stated model cannot give all six rows",
        "",
        "### Every wall force scales with the suspended mass",
        "",
        "Write the suspended body's equations (container + spreader, mass M = m + s, inertia "
        "M times a fixed box's radii of gyration) with every force per unit of M. Gravity is "
        "M g. A fall's tension is (EA / l) e, so per unit mass (EA / M) e / l. A corner's "
        "Hunt-Crossley wall force is k_SC d^1.5 (1 + chi d'), per unit mass (k_SC / M) "
        "d^1.5 (1 + chi d'); chi, the restitution and the friction law mu(v) do not involve M. "
        "The ship's motion (the walls) and the hoist speed are imposed kinematics (the drive "
        "holds the hook speed within its 1.47 % slip at 32 t). So M enters the container's "
        "motion only through EA / M, k_SC / M and the rope damping per unit mass: if those "
        "were held fixed, the motion would be the same for every M and every force, the wall "
        "normal forces N_k included, would be proportional to M. The friction power "
        "P = sum_k mu(v_k) N_k |v_k|, with the slip speed v_k set by the motion, is then "
        "proportional to M:",
        "",
        f"P(8 t) / P(24 t) = (8 t + s) / (24 t + s) = {b0:.3f} with the paper's s = 300 kg, "
        f"against the paper's {pt['P8/P24']:.3f}.",
        "",
        "With EA and k_SC fixed (the model), the three departures from exact scaling are:",
        "",
        "* **Rope stretch, proportional to M / EA.** With independent ropes and the falls "
        "centred on the geometric centre, the CoM offset loads the two ropes unequally and "
        "the difference in their stretch pitches the box by an angle proportional to M / EA "
        "(about 4 mrad at 28 t). The box jams only once that tilt widens its footprint beyond "
        "the clearance, so a heavier box jams sooner and harder: P grows *faster* than M and "
        "the ratio falls *below* the bound. With the equaliser the tilt (atan(x_C / 1.6 m)) "
        "does not depend on M and the jam forces are proportional to M: the ratio sits at "
        "the bound.",
        "* **Contact compliance**: the Hertz penetration at a given force per unit mass grows "
        "as M^(2/3), a fraction of a millimetre at 28 t against a 10-50 mm clearance; it "
        "moves contact times slightly, not the forces' scale.",
        "* **Ship-driven impacts**: the walls' motion is imposed, the box's response to it "
        "is inertial (an 11 s pendulum against a 3.3 s ship period), so the impulse of an "
        "impact is M times a relative speed fixed by the kinematics: proportional to M.",
        "",
        "The first pushes the ratio below the scaling value, the other two leave it there; "
        "section 3 measures how far the model's ratios actually depart from it. The spreader "
        "mass is the only unstated quantity that moves the scaling value itself:",
        "",
        *md_table(["spreader mass s (kg)", "bound (8 t + s) / (24 t + s)"],
                  [[f"{s:g}", f3(b)] for s, b in bounds.items()]),
        f"The paper's {pt['P8/P24']:.3f} would need s = {need / 1e3:.1f} t of non-cargo "
        "suspended mass, heavier than the 24 t container. Consequence: a cell whose ratio is "
        "rho leaves, from the 8 t and 24 t rows alone and even at the best common level, a "
        f"worst-row error of at least (1/2) ln({pt['P8/P24']:.3f} / rho): {lb:.3f} (a factor "
        f"{math.exp(lb):.2f}) at rho = {b0:.3f}.",
        "",
        "A mass-independent contribution (a preload, section 4) raises the ratio, but the "
        "paper's 4 t row limits what adding one to a mass-proportional part can do: the best "
        f"P = a + b M (a, b >= 0) for the four 10 mm rows still has a worst-row error of "
        f"{aff[0]:.3f} (a factor {math.exp(aff[0]):.2f}; a = {aff[1]:.3f} kW, "
        f"b = {aff[2]:.4f} kW/t). The paper's per-tonne friction power "
        "goes " + ", ".join(f"{PAPER[i] / m:.3f}" for i, m in enumerate((4.3, 8.3, 24.3, 28.3)))
        + " kW/t at 4, 8, 24, 28 t: it doubles from 4 to 8 t, then halves by 24 t. No single "
        "power law or affine law gives that shape.",
        "",
        "### The gap",
        "",
        "* **Jamming under the CoM offset** falls with the gap: the normal forces sum to about "
        "2 M g (x_C - h_att 2 gap / H_c) / H_c (docs/design.md, 'Planar pre-study'), because a "
        "wider gap lets the box tilt further before it jams.",
        "* **Ship-driven contact** with the box at rest in the middle of the cell needs "
        "A > gap, and the wall then meets the box at omega sqrt(A^2 - gap^2): it falls with "
        "the gap at a fixed amplitude. The grid (section 3) measures what the rattling box "
        "actually does when A is comparable to the gap.",
        "",
        f"If the friction power does not rise with the gap, the paper's P(50 mm) / P(10 mm) = "
        f"{pt['P50/P10']:.3f} alone leaves a worst-row error of at least (1/2) ln "
        f"{pt['P50/P10']:.3f} = {lbg:.3f}.",
        "",
    ]

    # ---- section 3: the grid
    n = len(sums)
    fin = [s for s in sums if math.isfinite(s["trends"]["P8/P24"])]
    r824 = np.array([s["trends"]["P8/P24"] for s in fin])
    over = [s for s in fin if s["trends"]["P8/P24"] > s["bound"]]
    rises = [s for s in sums if s["rise"]]
    rises50 = [s for s in sums if s["rise_50"]]
    r50 = np.array([s["trends"]["P50/P10"] for s in sums
                    if math.isfinite(s["trends"]["P50/P10"])])
    failed = sum(s["failed"] for s in sums)
    shape_best = min(sums, key=lambda s: s["shape"])
    mass_best = min(sums, key=lambda s: s["worst_mass_log"])
    gap_best = min(sums, key=lambda s: s["worst_gap_log"])
    L += [
        "## 3. A grid over the unstated quantities",
        "",
        f"{n} cells, each with all six rows at {ng} ship phases (lift-off to hold exit). "
        "Levels and why:",
        "",
        *md_table(["quantity", "levels", "why"],
                  [[k, ", ".join(f"{v:g}" if isinstance(v, float) else v for v in lv), why]
                   for k, (lv, why) in LEVELS.items()]),
        "With x_C = 0 the two fall layouts coincide (their cells are the same lifts). "
        f"Lifts that ended early (a kernel status other than OK): {failed}.",
        "",
        "**Error measure.** Per row r = model / paper; the row error is |ln r| (symmetric: a "
        "factor 2 too high or too low both give 0.693; a zero value gives inf); a cell's "
        "worst-row error is the largest of its six. |r - 1| of the same row is shown beside "
        "it.",
        "",
        "### The best cells",
        "",
        f"The 10 cells with the smallest worst-row error (of {n}):",
        "",
        *md_table(CELL_HEADER, [cell_row(s) for s in ranked[:10]]),
        "The best cell of each reeving and fall layout:",
        "",
        *md_table(CELL_HEADER, [cell_row(min((s for s in sums if s["cell"].reeving == r
                                              and s["cell"].layout == lay),
                                             key=lambda s: s["worst_log"]))
                                for r in LEVELS["reeving"][0] for lay in LEVELS["layout"][0]
                                if any(s["cell"].reeving == r and s["cell"].layout == lay
                                       for s in sums)]),
        f"Best achievable worst-row error: **{ferr(best['worst_log'])}** (a factor "
        f"{math.exp(best['worst_log']):.2f}; |r - 1| up to {best['worst_rel']:.3f}), cell "
        f"{best['cell'].label()}. Its worst row is "
        f"{ROW_LABELS[int(np.argmax(best['log_err']))]}.",
        "",
        f"Taking subsets of rows separately (each its own best cell): the four 10 mm mass rows "
        f"at best {ferr(mass_best['worst_mass_log'])} ({mass_best['cell'].label()}); the three "
        f"28 t gap rows at best {ferr(gap_best['worst_gap_log'])} "
        f"({gap_best['cell'].label()}).",
        "",
        f"Trends only (a diagnostic, not a calibration): allowing each cell a free common "
        f"factor c on all six rows, the smallest worst-row error is "
        f"{ferr(shape_best['shape'])} (c = {shape_best['scale']:.2f}, "
        f"{shape_best['cell'].label()}).",
        "",
        "### P(8 t) / P(24 t) against the mass-scaling bound",
        "",
    ]
    if len(r824):
        rows = []
        for sp in LEVELS["spreader"][0]:
            sel = [s for s in fin if s["cell"].spreader == sp]
            if not sel:
                continue
            rr = np.array([s["trends"]["P8/P24"] for s in sel])
            xx = rr / mass_bound(8000, 24000, sp)
            ee = np.array([s["p8_p24_extreme"] for s in sel
                           if math.isfinite(s["p8_p24_extreme"])])
            rows.append([f"{sp:g}", str(len(sel)), f3(mass_bound(8000, 24000, sp)),
                         f3(rr.min()), f3(float(np.median(rr))), f3(rr.max()),
                         f"{np.median(xx):.3f} ({np.quantile(xx, 0.1):.3f}-"
                         f"{np.quantile(xx, 0.9):.3f})", f3(xx.max()),
                         f3(pt["P8/P24"] / mass_bound(8000, 24000, sp)),
                         f3(0.5 * math.log(pt["P8/P24"] / rr.max())),
                         f3(ee.max()) if len(ee) else "-"])
        L += md_table(["spreader (kg)", "cells", "bound (8+s)/(24+s)", "min", "median", "max",
                       "ratio / bound, median (10-90 %)", "ratio / bound, max",
                       "paper / bound", "error floor from max", "largest single-phase ratio"],
                      rows)
        top = max(fin, key=lambda s: s["trends"]["P8/P24"] / s["bound"])
        xs = np.array([s["trends"]["P8/P24"] / s["bound"] for s in fin])
        strong = [s for s in fin if s["means"][2] >= 0.3]
        xstrong = np.array([s["trends"]["P8/P24"] / s["bound"] for s in strong])
        reach = [s for s in fin if s["p8_p24_extreme"] >= pt["P8/P24"]]
        low = [s for s in fin if s["trends"]["P8/P24"] < 0.8 * s["bound"]]
        low_rs = [s for s in low if s["cell"].reeving == "independent"
                  and s["cell"].layout == "geometric_centre" and s["cell"].com > 0]
        L += [
            f"Over the {len(fin)} cells with a non-zero 24 t value, P(8 t) / P(24 t) (phase "
            f"means) runs from {r824.min():.3f} to {r824.max():.3f} (paper "
            f"{pt['P8/P24']:.3f}); no cell reaches the paper's ratio."
            if r824.max() < pt["P8/P24"] else
            f"Over the {len(fin)} cells with a non-zero 24 t value, P(8 t) / P(24 t) (phase "
            f"means) runs from {r824.min():.3f} to {r824.max():.3f}: some cells reach the "
            f"paper's {pt['P8/P24']:.3f}.",
            "",
            f"Measured against its own bound, the ratio has a median of {np.median(xs):.3f} "
            f"(10-90 %: {np.quantile(xs, 0.1):.3f}-{np.quantile(xs, 0.9):.3f}; the middle half "
            f"{np.quantile(xs, 0.25):.3f}-{np.quantile(xs, 0.75):.3f}); of the "
            f"{len(low)} cells below 0.8 of it, {len(low_rs)} have independent ropes, "
            "geometric-centre falls and x_C > 0, the rope-stretch jamming of section 2 "
            "(heavier boxes jam harder); the high tail stays within "
            f"{100 * (np.quantile(xs, 0.9) - 1):.0f} % for 90 % of the cells. "
            f"{len(over)} cells lie above their bound, so the bound is not strict; "
            f"the largest excess is a factor {xs.max():.3f} ({top['cell'].label()}, a cell of "
            f"light touches: {top['means'][1]:.3f} and {top['means'][2]:.3f} kW at 8 and "
            f"24 t); among the {len(strong)} cells with at least 0.3 kW at 24 t it is "
            f"{xstrong.max() if len(xstrong) else math.nan:.3f}. Reaching the paper's ratio "
            "would need the factor in the 'paper / bound' column. 'Error floor from max' is "
            "(1/2) ln(paper ratio / the level's largest ratio), the least worst-row error any "
            "cell of that spreader mass can have.",
            "",
            "The 'largest single-phase ratio' pairs the highest 8 t phase with the lowest 24 t "
            "phase of a cell, as a table of single lifts could by chance. "
            + (f"It stays below the paper's {pt['P8/P24']:.3f} in every cell."
               if not reach else
               f"It reaches the paper's {pt['P8/P24']:.3f} in {len(reach)} cells, all with a "
               + ", ".join(sorted({f"{s['cell'].spreader:g} kg" for s in reach}))
               + " spreader: with a heavy spreader, single lifts scatter enough that one such "
               "pair could show the paper's ratio, though not as a phase average."),
            "",
        ]
    rows = []
    for r in LEVELS["reeving"][0]:
        for a in LEVELS["amplitude"][0]:
            sel = [s for s in sums if s["cell"].reeving == r and s["cell"].amplitude == a]
            if not sel:
                continue

            def med(k, sel=sel):
                x = np.array([s["trends"][k] for s in sel])
                x = x[np.isfinite(x)]
                return f3(float(np.median(x))) if len(x) else "-"

            rows.append([r, f"{a * 1e3:g}", str(len(sel)), *[med(k) for k in TREND_TEXT],
                         str(sum(s["rise"] for s in sel))])
    L += ["### Trends with mass and gap across the grid", "",
          "Medians over the cells of each reeving and ship amplitude (the other four "
          "quantities vary); paper: " + ", ".join(f"{TREND_TEXT[k]} {pt[k]:.3f}"
                                                  for k in TREND_TEXT) + ".", "",
          *md_table(["reeving", "A (mm)", "cells", *TREND_TEXT.values(),
                     "cells with P(10) < P(30) < P(50)"], rows)]
    max_rise_med = max((float(np.median([s["trends"]["P50/P10"] for s in sums
                                         if s["cell"].reeving == r and s["cell"].amplitude == a
                                         and math.isfinite(s["trends"]["P50/P10"])] or [0.0]))
                        for r in LEVELS["reeving"][0] for a in LEVELS["amplitude"][0]),
                       default=math.nan)
    rtop = max(sums, key=lambda s: s["trends"]["P50/P10"]
               if math.isfinite(s["trends"]["P50/P10"]) else -1)
    L += [
        f"Rise with the gap: {len(rises)} of {n} cells have P(10 mm) < P(30 mm) < P(50 mm) "
        f"in their phase means; {len(rises50)} have P(50 mm) above P(10 mm) by more than "
        f"two standard errors of the {ng}-phase means. P(50 mm) / P(10 mm) runs from "
        f"{r50.min() if len(r50) else math.nan:.3f} to "
        f"{r50.max() if len(r50) else math.nan:.3f} (paper {pt['P50/P10']:.3f}); the largest "
        f"is {rtop['cell'].label()}.",
        "",
    ]
    if rises:
        good = [s for s in rises if s["trends"]["P8/P24"] > 0.5]
        by_a = {a: sum(s["cell"].amplitude == a for s in rises) for a in LEVELS["amplitude"][0]}
        brise = min(rises, key=lambda s: s["worst_log"])
        L += [
            "Rising cells by ship amplitude: " + ", ".join(f"{a * 1e3:g} mm: {k}"
                                                          for a, k in by_a.items())
            + ". The rise is ship-driven contact at an amplitude comparable to the gaps: "
            "with a 10 mm gap a 20 mm ship stroke pushes the box along with the wall, with "
            "30-50 mm the box has room to rattle across the clearance and meets the walls "
            "faster (our reading of the numbers, not a separate test). So whether ship-driven "
            "contact falls with the gap depends on the amplitude (the counts above): the "
            "issue's premise that it falls does not hold in general. "
            f"Of the rising cells, {len(good)} also have P(8 t) / P(24 t) above 0.5; the best "
            f"worst-row error among them is {ferr(brise['worst_log'])} "
            f"({brise['cell'].label()}).",
            "",
        ]

    # ---- section 4: mechanisms
    b824 = (PAPER[2] - PAPER[1]) / (24.3 - 8.3)  # kW/t through the 8 t and 24 t rows
    a824 = PAPER[1] - b824 * 8.3
    f0 = a824 * 1e3 / (MU_KINETIC * V_HOIST)
    p4_824 = a824 + b824 * 4.3
    mech = {key: row_values(res, js, ng) for key, js in st["demo"].items()}
    cvs = [v.std() / v.mean() for r in STATED for v in base[r]["hold"] if v.mean() >= 0.05]
    cv_max = 100 * max(cvs) if cvs else math.nan
    xs_all = np.array([s["trends"]["P8/P24"] / s["bound"] for s in fin])
    L += [
        "## 4. What would produce the paper's trends",
        "",
        "**Rise with the gap: a ship-driven contact whose amplitude grows with the gap.** "
        "If the hold's motion relative to the box grows with the clearance (for example a "
        "ship amplitude set as a multiple of the gap, or guides whose misalignment is "
        "specified relative to the gap), the wall meets the box at a relative speed "
        "proportional to the gap and the mean normal force, hence the friction power, grows "
        "with it. Demonstration (not part of the model; the stated model otherwise, 28 t "
        f"rows shown, {ng} phases, kW):",
        "",
    ]
    rows = []
    for (r, k), v in mech.items():
        m = v.mean(axis=1)
        rows.append([r, f"{k:g}", *[f3(x) for x in m[3:]], f3(ratio(m[5], m[3])),
                     f3(ratio(m[1], m[2]))])
    L += md_table(["reeving", "A / gap", "28 t, 10 mm", "28 t, 30 mm", "28 t, 50 mm",
                   "P50/P10", "P8/P24"], rows)
    eq_rises = any(v.mean(1)[5] > v.mean(1)[3] for (r, _), v in mech.items()
                   if r == "equalised")
    L += [
        "It does not change the mass trend: P(8 t) / P(24 t) stays at "
        f"{min(ratio(v.mean(1)[1], v.mean(1)[2]) for v in mech.values()):.3f}-"
        f"{max(ratio(v.mean(1)[1], v.mean(1)[2]) for v in mech.values()):.3f} (scaling value "
        f"{b0:.3f}), every force still proportional to M. "
        + ("With the equaliser it does not rise: jamming, which falls with the gap, "
           "dominates." if not eq_rises else
           "With the equaliser it rises too."),
        "",
        "**The mass trend: a contact force that does not scale with the suspended mass.** "
        "A spreader's guide arms or flippers pressed on the cell guides, a guide rail the "
        "box is forced along by a misalignment against the structure's own stiffness, or "
        "wind on the exposed part of the box give a normal force F_0 independent of M and a "
        "friction power mu_1 F_0 v_hoist that lifts P(8 t) / P(24 t) towards 1. Added to a "
        "mass-proportional part and chosen to give the 8 t and 24 t rows exactly, it would "
        f"be {a824:.3f} kW (F_0 = {f0 / 1e3:.1f} kN at mu_1 = {MU_KINETIC:g} and "
        f"{V_HOIST:g} m/s) plus {b824:.4f} kW/t, and would predict {p4_824:.3f} kW at 4 t, "
        f"{p4_824 / PAPER[0]:.1f} times the paper's {PAPER[0]:.3f}; the best affine law "
        f"misses some mass row by a factor {math.exp(aff[0]):.2f} (section 2). The "
        "paper's rows need a friction power that grows faster than M between 4 and 8 t and "
        "far slower between 8 and 24 t, for example a contact that switches on between 4 and "
        "8 t (a rope-stretch tilt that reaches the clearance) and then saturates. The seed's "
        "equations contain no force that saturates with M; we do not add one.",
        "",
        "**A caution on the paper's rows themselves.** The friction energy of a single lift "
        "is chaotic (the reproduction report); in the stated model the phase standard "
        f"deviation is up to {cv_max:.0f} % of the mean (rows of at least 0.05 kW, both "
        "reevings). If the paper's rows are single lifts, their trends carry that scatter; "
        "the extreme single-phase ratios of section 3 show how far it reaches.",
        "",
        "## 5. Conclusion",
        "",
        f"* Under every definition, the stated model's friction power is "
        f"{min(base['independent']['hold'].mean(1) / PAPER):.2f}-"
        f"{max(base['independent']['hold'].mean(1) / PAPER):.2f} of the paper's with "
        f"independent ropes and {min(base['equalised']['hold'].mean(1) / PAPER):.2f}-"
        f"{max(base['equalised']['hold'].mean(1) / PAPER):.2f} with the equaliser "
        "(lift-off to hold exit; the other windows in section 1).",
        f"* Mass: the seed's wall forces scale with the suspended mass, so P(8 t) / P(24 t) "
        f"sits near (8 t + s) / (24 t + s), {b0:.3f} at the paper's 300 kg spreader (the "
        f"issue's 0.34 is confirmed), against the paper's {pt['P8/P24']:.3f}. Measured over "
        f"the grid: ratio / bound median {np.median(xs_all) if len(xs_all) else math.nan:.3f},"
        f" at most {xs_all.max() if len(xs_all) else math.nan:.3f}; {len(over)} of {len(fin)}"
        f" cells lie above their bound (it is a scaling value, not a strict bound); the "
        f"ratios run {r824.min() if len(r824) else math.nan:.3f}-"
        f"{r824.max() if len(r824) else math.nan:.3f} and "
        + ("none reaches the paper's." if len(r824) and r824.max() < pt["P8/P24"]
           else "some reach the paper's.")
        + " The unstated spreader mass moves the scaling value itself ("
        f"{mass_bound(8000, 24000, max(LEVELS['spreader'][0])):.3f} at "
        f"{max(LEVELS['spreader'][0]) / 1e3:g} t).",
        (f"* Gap: jamming falls with the gap, but ship-driven contact can rise with it: "
         f"{len(rises)} of {n} cells rise monotonically (by ship amplitude: "
         + ", ".join(f"{a * 1e3:g} mm: {sum(s['cell'].amplitude == a for s in rises)}"
                     for a in LEVELS["amplitude"][0])
         + f"; median P(50 mm) / P(10 mm) up to {max_rise_med:.3f} for one reeving and "
         "amplitude), so the issue's 'both fall' does not hold at every amplitude. The best "
         "worst-row error among the rising cells is "
         f"{ferr(min(s['worst_log'] for s in rises))}."
         if rises else
         "* Gap: no cell rises with the gap: jamming and ship-driven contact both fall, as "
         "the issue says."),
        f"* Best worst-row error over the grid: {ferr(best['worst_log'])} (factor "
        f"{math.exp(best['worst_log']):.2f}), {best['cell'].label()}: no cell gets all six "
        f"rows within a factor {math.exp(best['worst_log']):.2f}"
        + (", and none follows both the paper's mass trend (its P(8 t) / P(24 t)) and its "
           "rise with the gap. " if not rises or not len(r824)
           or r824.max() < pt["P8/P24"] else
           ". ")
        + "The paper's rows need a mechanism the "
        "seed's equations do not contain (section 4); this study does not add one and "
        "chooses no parameter.",
        "",
    ]
    return "\n".join(L)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing report")
    ap.add_argument("--grid", choices=("full", "tiny"), default="full")
    ap.add_argument("--phases", type=int, default=4, help="ship phases per grid cell")
    ap.add_argument("--baseline-phases", type=int, default=8,
                    help="ship phases of the stated model (a multiple of --phases)")
    ap.add_argument("--t-end", type=float, default=LIFT_TIME, help="lift duration (s)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args(argv)
    if args.phases < 1 or args.baseline_phases < 1 or args.baseline_phases % args.phases:
        print("table3_study: --phases must be >= 1 and divide --baseline-phases",
              file=sys.stderr)
        return 2
    if (args.out / REPORT).exists() and not args.force:
        print(f"table3_study: {args.out} holds a report; --force replaces it", file=sys.stderr)
        return 2
    check_writable(args.out)
    t0 = time.time()
    grid = full_grid() if args.grid == "full" else tiny_grid()
    st = study(grid, args.phases, args.baseline_phases, args.t_end, args.workers)
    text = report(st, args.grid, time.time() - t0)
    with atomic_dir(args.out) as tmp:
        (tmp / "stated_model.csv").write_text(stated_csv(st))
        (tmp / "cells.csv").write_text(cells_csv(
            [summarise_cell(c, st["results"], js, len(st["ph_grid"]))
             for c, js in st["grid_jobs"].items()]))
        (tmp / "mechanism.csv").write_text(mechanism_csv(st, len(st["ph_grid"])))
        (tmp / REPORT).write_text(text)
    print(f"table3_study: {st['n_lifts']} lifts in {time.time() - t0:.0f} s -> "
          f"{args.out / REPORT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
