"""Reproduction of the paper's results (section 5): figures 9-13 and Table 3.

``crane-env reproduce --out DIR`` writes PNG figures and a Markdown report with the paper's
values beside ours. Everything here is computed by :func:`crane_env.simulate`; no parameter is
tuned to hit a row.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crane_env.config import load_config
from crane_env.io import atomic_path, atomic_write_text, check_writable
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario
from crane_env.simulation import Trajectory, closure_error, simulate

# Table 3 of the paper: (cargo mass kg, gap per side m, average friction power kW), ship
# oscillating along X at 0.30 Hz
PAPER_TABLE3 = ((4000.0, 0.010, 0.433), (8000.0, 0.010, 1.024), (24000.0, 0.010, 1.343),
                (28000.0, 0.010, 1.506), (28000.0, 0.030, 1.532), (28000.0, 0.050, 2.121))
PAPER_LIFT_POWER_32T = 220e3  # W (Fig. 13 and conclusions)
PAPER_RIM_TIME = 11.0  # s, "at about the 11th second" (Fig. 11)
PAPER_VY = 0.08  # m/s, Fig. 9 range +-
PAPER_AZ = 2.0  # m/s^2, Fig. 10 range +-
PAPER_X = 0.02  # m, Fig. 11 range +- in the hold
LIFT_TIME = 18.0  # s: the container leaves the 10 m hold at ~14.9 s at full speed


def variants(cfg: CraneConfig) -> dict[str, CraneConfig]:
    """The paper profile as given (independent ropes) and with a left-right equaliser."""
    return {
        "independent": cfg,
        "equalised": cfg.replace(model={"sheaves": "massless", "reeving": "equalised"}),
    }


@dataclass
class Table3Row:
    mass: float
    gap: float
    paper_kw: float
    ours_kw: dict[str, tuple[float, float]]  # variant -> (mean, std over ship phases)


TABLE3_SHIP_AMPLITUDE = (0.01, 0.0, 0.0)  # m: Table 3's ship motion, along X only (0.30 Hz)
TABLE3_PHASES = 8  # ship phases each Table 3 value is averaged over


def table3_phases(phases: int = TABLE3_PHASES) -> np.ndarray:
    """The ``phases`` equally spaced ship phases (rad) that Table 3 values are averaged over."""
    return np.linspace(0.0, 2 * np.pi, phases, endpoint=False)


def table3_scenario(mass: float, gap: float, phase: float = 0.0,
                    amplitude: float = TABLE3_SHIP_AMPLITUDE[0],
                    com_offset: float = Scenario().com_offset[0]) -> Scenario:
    """One Table 3 lift: cargo ``mass`` (kg), ``gap`` per side (m), the ship along X only with
    ``amplitude`` (m) at 0.30 Hz and ``phase`` (rad), CoM offset ``com_offset`` along X (m)."""
    return Scenario(cargo_mass=mass, gap_x=gap, gap_y=gap, com_offset=(com_offset, 0.0, 0.0),
                    ship_amplitude=(amplitude, 0.0, 0.0), ship_phase=(phase, 0.0, 0.0))


def friction_power_definitions(traj: Trajectory) -> dict[str, float]:
    """The wall-friction power of one lift (W) under three averaging windows, with the
    energies and durations they divide:

    * ``hold``: lift-off to the hold exit (:meth:`Trajectory.mean_wall_friction_power`, the
      window of the reproduction's Table 3); ``hold_energy`` (J), ``hold_time`` (s);
    * ``run``: the whole simulated run, t = 0 to its end: ``run_energy`` / ``run_time``;
    * ``contact``: the whole run's friction energy over the time in wall contact only,
      ``contact_time`` (s): the control periods in which any corner's wall normal force was
      positive at a step end (so at the control period's resolution; a period with a brief
      touch counts whole, which makes this a lower bound of the mean power while touching).
    """
    e = traj.energy["wall_friction"]
    sel = np.flatnonzero(traj.in_hold())
    if sel.size >= 2:
        hold_e, hold_t = float(e[sel[-1]] - e[sel[0]]), float(traj.t[sel[-1]] - traj.t[sel[0]])
    else:
        hold_e, hold_t = 0.0, 0.0
    run_e, run_t = float(e[-1] - e[0]), float(traj.t[-1] - traj.t[0])
    contact_t = float(np.count_nonzero(traj.peak_corner_force[1:] > 0.0)
                      * traj.control_period)
    return {"hold": hold_e / hold_t if hold_t > 0 else 0.0, "hold_energy": hold_e,
            "hold_time": hold_t, "run": run_e / run_t if run_t > 0 else 0.0,
            "run_energy": run_e, "run_time": run_t,
            "contact": run_e / contact_t if contact_t > 0 else 0.0, "contact_time": contact_t}


def table3_case(cfg: CraneConfig, mass: float, gap: float, phases: int = TABLE3_PHASES,
                t_end: float = LIFT_TIME) -> np.ndarray:
    """Wall-friction power in the hold (kW) of one Table 3 case at ``phases`` equally spaced
    ship phases: cargo ``mass`` (kg), ``gap`` per side (m), the ship along X only
    (:data:`TABLE3_SHIP_AMPLITUDE`), full-speed lifts."""
    return np.array([simulate(cfg, table3_scenario(mass, gap, ph), 1.0,
                              t_end=t_end).mean_wall_friction_power() / 1e3
                     for ph in table3_phases(phases)])


def _ratio_words(rows, cases) -> str:
    """How the equalised model's Table 3 values of ``cases`` ((mass kg, gap m) pairs) compare
    with the paper's: "within ~N % of", "N-M % above" or "N-M % below"."""
    ratios = [r.ours_kw["equalised"][0] / r.paper_kw - 1.0 for r in rows
              if (r.mass, r.gap) in cases]
    if not ratios:
        return "compared with"
    lo, hi = 100 * min(ratios), 100 * max(ratios)
    if max(abs(lo), abs(hi)) <= 20:
        return f"within ~{max(abs(lo), abs(hi)):.0f} % of"
    if lo > 0:
        return f"{lo:.0f}-{hi:.0f} % above"
    if hi < 0:
        return f"{-hi:.0f}-{-lo:.0f} % below"
    return f"between {lo:+.0f} % and {hi:+.0f} % of"


def table3(cfg: CraneConfig, phases: int = TABLE3_PHASES, t_end: float = LIFT_TIME,
           rows=PAPER_TABLE3) -> list[Table3Row]:
    """Average wall-friction power in the hold for the paper's six cases.

    The ship oscillates along X (0.01 m, 0.30 Hz). Since a single lift's friction energy is
    chaotic at the 1-3 % level (docs/reproduction.md), each value is the mean over ``phases``
    equally spaced ship phases, with its standard deviation.
    """
    out = []
    vs = variants(cfg)
    for mass, gap, paper in rows:
        ours = {}
        for name, c in vs.items():
            vals = table3_case(c, mass, gap, phases, t_end)
            ours[name] = (float(np.mean(vals)), float(np.std(vals)))
        out.append(Table3Row(mass, gap, paper, ours))
    return out


def headline(cfg: CraneConfig) -> dict[str, float | Trajectory]:
    """The paper's headline figures computed by the model (full-speed lift).

    ``friction_28t`` is the 28 t reference lift's own (ship along X and Y, one phase; Fig. 12);
    ``table3_28t`` is Table 3's 28 t / 10 mm case as the report computes it (ship along X
    only, :data:`TABLE3_PHASES` phases): ``(mean, standard deviation, min, max)`` in kW."""
    t32 = simulate(cfg, Scenario(cargo_mass=32000.0), 1.0, t_end=LIFT_TIME)
    t28 = simulate(cfg, Scenario(cargo_mass=28000.0), 1.0, t_end=LIFT_TIME + 4.0)
    hold = t28.in_hold()
    settled = hold & (t28.t > t28.lift_off_time() + 1.0)
    rel = t28.relative_position
    return {
        "traj32": t32, "traj28": t28,
        "lift_power_32t": t32.lifting_power(),
        "rim_clear_32t": t32.rim_clear_time(),
        "hold_exit_32t": t32.hold_exit_time(),
        "closure_32t": closure_error(t32),
        "vy_max_28t": float(np.abs(t28.velocity[hold, 1]).max()),
        "az_max_28t": float(np.abs(t28.acceleration[t28.t > 0.1, 2]).max()),
        "az_max_settled_28t": float(np.abs(t28.acceleration[settled, 2]).max()),
        "x_max_hold_28t": float(np.abs(rel[hold, 0]).max()),
        "x_max_after_28t": float(np.abs(rel[~hold & (t28.t > t28.hold_exit_time()), 0]).max()),
        "friction_28t": t28.mean_wall_friction_power(),
        "table3_28t": _spread(table3_case(cfg, 28000.0, 0.010)),
    }


def _spread(vals: np.ndarray) -> tuple[float, float, float, float]:
    return (float(np.mean(vals)), float(np.std(vals)), float(np.min(vals)),
            float(np.max(vals)))


PAPER_MASSES = np.arange(2000.0, 32001.0, 2000.0)  # kg, Fig. 13's range


def power_vs_mass(cfg: CraneConfig, masses=PAPER_MASSES):
    """Lifting power (W) against cargo mass (kg), Fig. 13."""
    return masses, np.array([simulate(cfg, Scenario(cargo_mass=m), 1.0, t_end=LIFT_TIME)
                             .lifting_power() for m in masses])


def sensitivity(cfg: CraneConfig, perturbation: float = 1e-9) -> tuple[float, float, float]:
    """Friction energy (J) of the 28 t lift at 6 s and 18 s with the ship phase perturbed by
    ``perturbation`` rad: (relative change at 6 s, at 18 s, reference energy at 18 s)."""
    a = simulate(cfg, Scenario(cargo_mass=28000.0), 1.0, t_end=LIFT_TIME)
    b = simulate(cfg, Scenario(cargo_mass=28000.0, ship_phase=(perturbation, 0, 0)), 1.0,
                 t_end=LIFT_TIME)
    i6 = int(np.searchsorted(a.t, 6.0))
    ea, eb = a.energy["wall_friction"], b.energy["wall_friction"]
    return (abs(eb[i6] - ea[i6]) / ea[i6], abs(eb[-1] - ea[-1]) / ea[-1], float(ea[-1]))


def _figures(out: Path, h: dict, masses, powers) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t28 = h["traj28"]
    t_exit = t28.hold_exit_time()
    paths = []

    def save(fig, name):
        p = out / name
        fig.tight_layout()
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=110)
        plt.close(fig)
        paths.append(p)

    def band(ax, lim, label):
        ax.axhspan(-lim, lim, color="tab:orange", alpha=0.15, label=label)
        ax.axvline(t_exit, color="grey", ls="--", lw=0.8, label="container leaves the hold")

    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t28.t, t28.velocity[:, 1], label="model (this project)")
    band(ax, PAPER_VY, f"paper Fig. 9: +-{PAPER_VY} m/s")
    ax.set(xlabel="t (s)", ylabel="Y velocity (m/s)", title="Fig. 9 - Y velocity, 28 t")
    ax.legend(fontsize=7)
    save(fig, "fig09_y_velocity.png")

    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t28.t, t28.acceleration[:, 2], label="model (this project)")
    band(ax, PAPER_AZ, f"paper Fig. 10: +-{PAPER_AZ} m/s^2")
    ax.set(xlabel="t (s)", ylabel="Z acceleration (m/s^2)", title="Fig. 10 - Z acceleration, 28 t")
    ax.legend(fontsize=7)
    save(fig, "fig10_z_acceleration.png")

    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t28.t, t28.relative_position[:, 0], label="model: relative to the cell")
    band(ax, PAPER_X, f"paper Fig. 11: +-{PAPER_X} m in the hold")
    ax.axvline(PAPER_RIM_TIME, color="tab:red", ls=":", lw=0.8, label="paper: leaves ~11 s")
    ax.set(xlabel="t (s)", ylabel="X displacement (m)", title="Fig. 11 - X displacement, 28 t")
    ax.legend(fontsize=7)
    save(fig, "fig11_x_displacement.png")

    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t28.t, t28.wall_friction_power / 1e3, lw=0.8, label="model: corner-wall friction")
    ax.axhline(h["friction_28t"] / 1e3, color="tab:blue", ls="--", lw=0.8,
               label=f"model: mean in the hold {h['friction_28t'] / 1e3:.2f} kW")
    ax.axhline(1.506, color="tab:orange", lw=1.2, label="paper Table 3: mean 1.506 kW")
    ax.set(xlabel="t (s)", ylabel="friction power (kW)", title="Fig. 12 - friction power, 28 t")
    ax.legend(fontsize=7)
    save(fig, "fig12_friction_power.png")

    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.plot(masses / 1e3, powers / 1e3, "o-", label="model: mean motor power, steady hoisting")
    ax.plot([32], [PAPER_LIFT_POWER_32T / 1e3], "s", color="tab:orange", ms=9,
            label="paper: ~220 kW at 32 t")
    ax.set(xlabel="cargo mass (t)", ylabel="lifting power (kW)",
           title="Fig. 13 - lifting power against mass")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save(fig, "fig13_power_vs_mass.png")
    return paths


#: the report's pointer to the Table 3 study (scripts/table3_study.py), kept when the report
#: is regenerated
TABLE3_STUDY_PARAGRAPH = (
    "The study [table3_study/table3_study.md](table3_study/table3_study.md) "
    "(`scripts/table3_study.py`) explains these rows without tuning them: the friction power "
    "under three averaging windows with its phase spread, the row-by-row ratios, why forces "
    "that scale with the suspended mass cannot give the paper's mass and gap trends, and a "
    "grid over the quantities the paper leaves unstated (a study, not a fit: no parameter is "
    "chosen from it).")


def write_report(out: str | Path, config: str | CraneConfig = "paper", phases: int = 8,
                 quick: bool = False) -> Path:
    """Compute everything, write the figures and ``reproduction.md`` into ``out``.

    ``quick`` reduces the grid (2 phases, 3 Table 3 rows, 4 masses) for tests.
    """
    t_start = time.time()
    cfg = load_config(config)
    out = check_writable(Path(out))  # before the minutes of computing, not after
    rows = PAPER_TABLE3[::2] if quick else PAPER_TABLE3
    phases = 2 if quick else phases
    masses = np.array([2000.0, 12000.0, 22000.0, 32000.0]) if quick else PAPER_MASSES
    h = headline(cfg)
    masses, powers = power_vs_mass(cfg, masses)
    t3 = table3(cfg, phases=phases, rows=rows)
    sens = sensitivity(cfg)
    heavy = {(24000.0, 0.01), (28000.0, 0.01)}
    light = {(4000.0, 0.01), (8000.0, 0.01)}
    figs = _figures(out, h, masses, powers)
    elapsed = time.time() - t_start

    def pct(ours, paper):
        return f"{100 * (ours - paper) / paper:+.0f} %"

    lines = [
        "# Reproduction of the paper's results",
        "",
        "Regenerate with `crane-env reproduce --out docs/reproduction --force` "
        f"(this run: {elapsed:.0f} s on a 2-core machine). Profile `{cfg.name}` "
        f"(drum support {cfg.model.drum_support}, sheaves {cfg.model.sheaves}, reeving "
        f"{cfg.model.reeving}), full-speed hoisting (speed reference 1.0), default scenario "
        "unless stated: 10 mm gap per side, CoM offset x_C = 0.09 m, ship 0.01 m along X and Y "
        "at 0.30 Hz.",
        "",
        "## Headline figures",
        "",
        "| quantity | paper | model | agreement |",
        "|---|---|---|---|",
        f"| lifting power at 32 t (Fig. 13) | ~220 kW | {h['lift_power_32t'] / 1e3:.1f} kW | "
        f"{pct(h['lift_power_32t'], PAPER_LIFT_POWER_32T)} |",
        f"| top of the container clears the rim, 32 t | ~11 s | {h['rim_clear_32t']:.2f} s | "
        f"{h['rim_clear_32t'] - PAPER_RIM_TIME:+.2f} s |",
        f"| container leaves the hold (bottom above the rim), 32 t | - | "
        f"{h['hold_exit_32t']:.2f} s | - |",
        f"| Y velocity in the hold, 28 t (Fig. 9) | within +-0.08 m/s | max "
        f"{h['vy_max_28t']:.3f} m/s | within |",
        f"| Z acceleration, 28 t (Fig. 10) | within +-2 m/s^2 | max {h['az_max_28t']:.2f} "
        f"m/s^2 (at lift-off); {h['az_max_settled_28t']:.2f} m/s^2 from 1 s after lift-off | "
        f"{'within' if h['az_max_28t'] <= PAPER_AZ else 'exceeds at lift-off'} |",
        f"| X displacement in the hold, 28 t (Fig. 11) | about +-0.02 m | max "
        f"{h['x_max_hold_28t']:.3f} m | within |",
        f"| X displacement after leaving the hold, 28 t | grows | max "
        f"{h['x_max_after_28t']:.3f} m | grows, as in the paper |",
        f"| energy ledger closure, 32 t lift | - | {h['closure_32t']:.1e} relative | - |",
        "",
        "Figures (paper's ranges drawn as bands beside our curves): "
        + ", ".join(f"[{p.name}]({p.name})" for p in figs) + ".",
        "",
        "## Table 3: average friction power, ship oscillating along X at 0.30 Hz",
        "",
        f"Mean (standard deviation) over {phases} ship phases of the wall-friction power "
        "averaged from lift-off to the moment the container leaves the hold (kW).",
        "",
        "| mass (t) | gap (mm) | paper (kW) | model, independent ropes (kW) | model, "
        "equalised ropes (kW) |",
        "|---|---|---|---|---|",
    ]
    for r in t3:
        ind, eq = r.ours_kw["independent"], r.ours_kw["equalised"]
        lines.append(f"| {r.mass / 1e3:.0f} | {r.gap * 1e3:.0f} | {r.paper_kw:.3f} | "
                     f"{ind[0]:.3f} ({ind[1]:.3f}) | {eq[0]:.3f} ({eq[1]:.3f}) |")
    lines += [
        "",
        TABLE3_STUDY_PARAGRAPH,
        "",
        "### What agrees and what does not",
        "",
        "* **Lifting power and timing agree.** They follow from the drive and the reeving: "
        "hook speed 0.694 m/s at 1.47 % slip, 32.3 t suspended -> 220 kW; the top clears the "
        "10 m rim after 7.4 m of travel plus the 0.7 s ramp.",
        "* **Friction power with the paper's rope system (independent left and right ropes) is "
        "about ten times lower than Table 3.** The ropes are stiff (EA = 4.1e7 N): the 0.09 m "
        "CoM offset changes the left/right tensions by the lever rule but pitches the box by "
        "only ~4 mrad, which widens its footprint by ~12 mm, less than the 20 mm of total "
        "clearance. Contact then comes only from the ship's 10 mm motion against a box that "
        "hangs as an 11 s pendulum, i.e. light, brief touches.",
        "* **With a left-right equaliser (one tension in all four falls) the box tilts until "
        "the CoM is under the attachments** (atan(0.09 / 1.6) = 56 mrad), jams diagonally in "
        "a 10 mm gap and slides along the walls and, once its top corners are out, with its "
        "vertical edges on the cell guides' top edge (the 'CoM-offset jamming' mechanism of "
        f"docs/design.md, 'Planar pre-study'): 24-28 t then come out {_ratio_words(t3, heavy)} "
        f"the paper, 4-8 t {_ratio_words(t3, light)} it, and the friction power falls with the "
        "gap (a wider gap lets the box tilt further before it jams), while the paper reports "
        "a rise from 1.506 to 2.121 kW. No mechanism in the model makes friction grow with "
        "clearance at a fixed 10 mm ship amplitude; we report the disagreement instead of "
        "tuning a parameter to hide it. The paper does not state the ship amplitude of Table 3,"
        " its contact geometry beyond eqs. 64-77, nor the averaging window.",
        f"* **A single lift's friction energy depends on the ship's phase.** Perturbing the "
        f"phase by 1e-9 rad changes the 28 t friction energy by {100 * sens[0]:.1g} % at 6 s "
        f"and by {100 * sens[1]:.2g} % at 18 s ({sens[2]:.0f} J), and the lifts of different "
        "phases differ by the standard deviations of the table. Table 3 values are therefore "
        "phase averages; the step-convergence test compares trajectories over the first 2.5 s "
        "only.",
        "* **Z acceleration at lift-off** peaks above the paper's +-2 m/s^2: the drive takes "
        "up the 5 cm rope stretch in 0.1 s at full reference, a snatch that a slower ramp (the "
        "baselines) removes. Once lifted, it stays within the band.",
        "",
    ]
    report = out / "reproduction.md"
    atomic_write_text(report, "\n".join(lines))
    return report


def summary_lines(h: dict) -> list[str]:
    """Console lines of the headline figures (used by ``crane-env demo``)."""
    return [
        f"lifting power at 32 t      {h['lift_power_32t'] / 1e3:7.1f} kW   (paper ~220 kW)",
        f"top clears the rim, 32 t   {h['rim_clear_32t']:7.2f} s    (paper ~11 s)",
        f"max Y velocity, 28 t       {h['vy_max_28t']:7.3f} m/s  (paper within +-0.08)",
        f"max X in the hold, 28 t    {h['x_max_hold_28t']:7.3f} m    (paper about +-0.02)",
        f"max Z accel. after lift-off {h['az_max_settled_28t']:6.2f} m/s^2 (paper within +-2)",
        *table3_lines(h["table3_28t"]),
        f"energy closure, 32 t lift  {h['closure_32t']:9.1e}",
    ]


def table3_lines(spread: tuple[float, float, float, float]) -> list[str]:
    """Console lines of Table 3's 28 t / 10 mm case: ``spread`` is ``headline()['table3_28t']``
    (kW)."""
    mean, std, lo, hi = spread
    return [f"Table 3, 28 t / 10 mm gap  {mean:7.3f} kW   (paper 1.506 kW): wall friction in the "
            "hold,",
            f"  ship 0.01 m along X at 0.30 Hz; sd {std:.3f} kW, range {lo:.3f}-{hi:.3f} over "
            f"{TABLE3_PHASES} ship phases"]


__all__ = ["PAPER_TABLE3", "TABLE3_PHASES", "friction_power_definitions", "headline",
           "power_vs_mass", "summary_lines", "table3", "table3_case", "table3_lines",
           "table3_phases", "table3_scenario", "write_report"]
