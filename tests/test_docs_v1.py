"""docs/cranelift_v1.md holds the spec's generated tables, unchanged."""

from pathlib import Path

from crane_env.envs.spec import markdown_tables


def test_cranelift_v1_doc_tables_match_the_spec():
    text = (Path(__file__).resolve().parent.parent / "docs" / "cranelift_v1.md").read_text()
    body = text.split("<!-- spec -->\n", 1)[1].split("\n<!-- /spec -->", 1)[0]
    assert body.strip() == markdown_tables().strip(), (
        "docs/cranelift_v1.md is out of date: regenerate its tables with "
        "`python -m crane_env.envs.spec`")


def test_agents_v1_results_table_is_the_reports():
    """Every figure of docs/agents.md's CraneLift-v1 results table is the one its report in
    docs/agents_v1/<preset>/ holds (evaluation.csv, paired.csv), to the digits shown."""
    import csv

    from test_docs import AGENTS, ROOT, agrees, numbers, table

    t = table(AGENTS, "preset", "difference against the best fixed profile")
    names = {"best fixed profile": "tuned_v1_{}", "PPO agent": "ppo_v1_{}",
             "oracle planner": "planner_oracle", "observing planner": "planner_observing"}
    checked = 0
    for row in t.body:
        preset = row[0].split()[0]
        label = row[1]
        rep = ROOT / "docs" / "agents_v1" / preset
        ev = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation.csv"))}
        said = {h: row[i] for i, h in enumerate(t.header)}
        full = float(ev["full_speed"]["lift_time"])
        if label.startswith(("observing planner with the lift-off load estimator",
                             "the same planner on all 256 lifts",
                             "the same planner starting each plan afresh",
                             "the same planner improving on `student`")):
            # its own table: the ablation's (paired on the planners' 64 lifts, or all 256)
            afresh = "afresh" in label
            improving = "improving" in label
            fine = rep / ("liftoff_estimator/fine" if label.startswith("observing") else
                          "dagger_liftoff_more/teacher_memoryless" if afresh else
                          "own_flights/teacher" if improving else
                          "dagger_liftoff_more/teacher")
            r = list(csv.DictReader(open(fine / "ablation.csv")))[1]
            assert r["variant"] == ("memoryless " * (afresh or improving) + "observing with "
                                    "the lift-off estimator replanning every 0.5 s and 0.1 s "
                                    "until 1.5 s" + " continued by the student" * improving)
            assert [n for n in numbers(label) if n in ("64", "256")][-1] == r["lifts"], label
            times = [float(e["lift_time"]) for e in csv.DictReader(open(fine / "episodes.csv"))
                     if e["policy"] != f"tuned_v1_{preset}"]
            cost, ratio = r["fc_energy"], sum(times) / len(times) / full
            source = [r["fc_difference"], r["ci95_low"], r["ci95_high"],
                      repr(100 * float(r["fc_relative"]))]
        else:
            own = {"DAgger student": ("dagger_liftoff", "student", "heldout"),
                   "PPO fine-tuning that student": ("dagger_liftoff_more", "ppo_on_student_s1",
                                                    "heldout"),
                   "residual student on it, taught by": ("improvement", "r5_res_silu",
                                                         "heldout/r5_res_silu"),
                   "residual student on it, taught on its own flights": (
                       "own_flights", "r7all_res_silu_m3", "heldout"),
                   "residual student on it, its teacher's elite labels": (
                       "own_flights", "r10_elite_stake", "heldout_elite"),
                   "residual student on it, the same with the teacher's `progress` weight 1.25": (
                       "own_flights", "r12_elite_stake", "heldout_w125"),
                   "the same agent and a fitted advantage": (
                       "advantage", "advantage_v1_friction", "heldout")}
            mine = next((v for k, v in own.items() if label.startswith(k)), None)
            if mine is not None:  # its own table, on the same 256 lifts
                rep = rep / mine[0] / mine[2]
                policy = mine[1]
                assert next(csv.DictReader(open(rep / "evaluation.csv")))["cost"] == ev[
                    "tuned_v1_friction"]["cost"]  # the same lifts: the reference's cost
                ev = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation.csv"))}
            else:
                policy = next(v for k, v in names.items() if label.startswith(k)).format(preset)
            pair = {(r["policy"], r["metric"]): r
                    for r in csv.DictReader(open(rep / "paired.csv"))}
            cost, ratio = ev[policy]["cost"], float(ev[policy]["lift_time"]) / full
            if "(" in label and "lifts)" in label:  # the planners: on their subset
                assert numbers(label)[0] == ev[policy]["episodes"], label
            p = pair.get((policy, "cost"))
            source = [] if policy.startswith("tuned_v1") else [
                p["difference"], p["ci95_low"], p["ci95_high"], repr(100 * float(p["relative"]))]
        assert agrees(numbers(said["cost"])[0], cost), (label, said["cost"])
        assert agrees(numbers(said["lift time / full speed"])[0], repr(ratio)), label
        diff = numbers(said["difference against the best fixed profile"])
        assert len(diff) == len(source) and all(map(agrees, diff, source)), (label, diff, source)
        checked += 1
    assert checked >= 18


def test_agents_v1_ablation_and_sensitivity_figures_are_the_reports():
    """The planner ablation's and the sensitivity study's figures quoted in docs/agents.md are
    those of their tables under docs/agents_v1/friction/ (built here from the CSVs, in the
    doc's format: relative difference % [95 % interval, kJ])."""
    import csv

    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    rep = ROOT / "docs" / "agents_v1" / "friction"

    def paired(table: str, variant: str) -> str:
        row = next(r for r in csv.DictReader(open(rep / table / "ablation.csv"))
                   if r["variant"] == variant)
        return (f"{100 * float(row['fc_relative']):.1f} % [{float(row['ci95_low']):.3f}, "
                f"{float(row['ci95_high']):+.3f}]")

    quotes = [paired("ablation_told", "told com 0.5 mm off"),
              paired("ablation_told", "told com 2 mm off"),
              paired("ablation_told", "oracle"),
              paired("ablation_from_1s_64", "given mass and com_offset from 1 s"),
              paired("ablation_ensemble", "observing ensemble 4 at 2 mm"),
              paired("replan_0.5s/oracle", "oracle replanning every 0.5 s"),
              paired("replan_0.5s/observing", "observing replanning every 0.5 s"),
              paired("replan_0.5s/observing_3_samples",
                     "observing replanning every 0.5 s reading 3 samples"),
              paired("replan_0.5s/from_0.5s",
                     "given mass and com_offset from 0.5 s replanning every 0.5 s")]
    rel = {r["variant"]: 100 * float(r["fc_relative"])
           for name in ("ablation_told_16", "ablation")
           for r in csv.DictReader(open(rep / name / "ablation.csv"))}
    quotes += [f"{rel['told mass 0.3 % off']:.1f} % against the oracle's {rel['oracle']:.1f} %"]
    s = {r["perturbation"]: r for r in csv.DictReader(open(rep / "sensitivity" / "summary.csv"))}
    com = s["com"]
    quotes += [f"where it was ({100 * float(com['median_relative']):.1f} %)",
               f"is {100 * float(com['median_spread']):.1f} % of the lift's F+C at the median",
               f"over 10 % on {com['lifts_spreading']} of the {com['lifts']} lifts",
               f"is {-100 * float(com['best_relative']):.1f} % below it on average",
               f"by {100 * float(s['speed']['median_spread']):.1f} % at the median",
               f"by {100 * float(s['mass']['median_spread']):.1f} %"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its tables: {missing}"


def _fmt(rel: float, lo: float, hi: float) -> str:
    """The doc's format of a paired difference: relative % [95 % interval, kJ]."""
    return f"{100 * rel:+.1f} % [{lo:+.3f}, {hi:+.3f}]".replace("+-", "-")


def _dagger_quotes(name: str, best: str, student: str,
                   versus: str) -> tuple[list[str], dict]:
    """What docs/agents.md must quote of the DAgger tables under
    docs/agents_v1/friction/<name>/: each round, the chosen student (``best`` of the selection,
    its copy evaluated as ``student``) on the evaluation set and on the held-out lifts, and
    against the committed agent (``versus`` it, in the doc's words); with the held-out lifts' F+C per policy and lift."""
    import csv

    from test_docs import ROOT

    rep = ROOT / "docs" / "agents_v1" / "friction" / name
    rounds = list(csv.DictReader(open(rep / "rounds" / "rounds.csv")))
    quotes = [_fmt(float(r["relative"]), float(r["ci95_low"]), float(r["ci95_high"]))
              for r in rounds]
    sel = list(csv.DictReader(open(rep / "selection" / "selection.csv")))
    eligible = [r for r in sel if int(r["lost"]) == 0 and float(r["lift_time_ratio"]) <= 1.05]
    chosen = min(eligible, key=lambda r: float(r["difference"]))
    assert chosen["policy"] == best  # the copy evaluated on the held-out lifts
    quotes += [_fmt(float(chosen["relative"]), float(chosen["ci95_low"]),
                    float(chosen["ci95_high"]))]
    rel = [100 * float(r["relative"]) for r in sel]
    quotes += [f"all between {max(rel):.1f} % and {min(rel):.1f} %"]
    pair = {(r["policy"], r["metric"]): r for r in csv.DictReader(
        open(rep / "heldout" / "paired.csv"))}
    h = pair[(student, "fc_energy")]
    quotes += [_fmt(float(h["relative"]), float(h["ci95_low"]), float(h["ci95_high"]))
               + " kJ on the 256 held-out lifts"]
    eps: dict = {}
    for r in csv.DictReader(open(rep / "heldout" / "episodes.csv")):
        eps.setdefault(r["policy"], {})[int(r["episode"])] = float(r["fc_energy"])
    d, lo, hi = _paired(eps[student], eps["ppo_v1_friction"])
    quotes += [f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] {versus} the committed agent".replace(
        "+-", "-")]
    return quotes, eps


def _first(eps: dict, n: int) -> dict:
    return {k: v for k, v in eps.items() if k < n}


def test_agents_v1_dagger_figures_are_the_reports():
    """The DAgger figures quoted in docs/agents.md are those of its tables under
    docs/agents_v1/friction/dagger/ (rounds, selection on the evaluation set, held-out)."""
    import numpy as np
    from test_docs import agents_docs_text

    text = agents_docs_text()
    quotes, eps = _dagger_quotes("dagger", "runs/dagger/sweep2/e400h32", "dagger_student",
                                 "above")
    d, lo, hi = _paired(_first(eps["dagger_student"], 64), _first(eps["tuned_v1_friction"], 64))
    quotes += [_fmt(d / np.mean(list(_first(eps["tuned_v1_friction"], 64).values())), lo, hi)]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its DAgger tables: {missing}"


def test_agents_v1_dagger_liftoff_figures_are_the_reports():
    """The figures of the DAgger of the planner with the lift-off estimator quoted in
    docs/agents.md are those of docs/agents_v1/friction/dagger_liftoff/, and its share of the
    teacher's saving is computed on the planners' 64 lifts (the teacher's table,
    liftoff_estimator/fine/, paired on the same lifts)."""
    import csv

    import numpy as np
    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    quotes, eps = _dagger_quotes("dagger_liftoff", "runs/dagger_liftoff/s3/li_h64_e1500",
                                 "student", "against")
    fine = ROOT / "docs" / "agents_v1" / "friction" / "liftoff_estimator" / "fine"
    teacher, ref = {}, {}
    for r in csv.DictReader(open(fine / "episodes.csv")):
        (ref if r["policy"] == "tuned_v1_friction" else teacher)[int(r["episode"])] = float(
            r["fc_energy"])
    assert ref == _first(eps["tuned_v1_friction"], 64)  # the same lifts, the same profile
    student = _first(eps["student"], 64)
    d, lo, hi = _paired(student, ref)
    quotes += [_fmt(d / np.mean(list(ref.values())), lo, hi)]
    t, _, _ = _paired(teacher, ref)
    quotes += [f"{100 * d / t:.0f} % of its teacher's {t:.3f} kJ",
               f"recovers {100 * d / t:.0f} % of its teacher's saving"]
    d, lo, hi = _paired(student, teacher)
    quotes += [f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] above the teacher"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its lift-off DAgger tables: {missing}"


def _paired(a: dict, b: dict) -> tuple[float, float, float]:
    """Mean of a - b over their common lifts, with its Student-t 95 % interval."""
    import numpy as np
    from scipy.stats import t

    d = np.array([a[k] - b[k] for k in sorted(a)])
    half = t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
    return d.mean(), d.mean() - half, d.mean() + half


def test_agents_v1_liftoff_estimator_figures_are_the_reports():
    """The lift-off estimator's figures in docs/agents.md and its README are those of the
    shipped file's stored validation errors and of the planner tables under
    docs/agents_v1/friction/."""
    import csv

    import numpy as np
    from test_docs import ROOT, agents_docs_text

    from baselines.load_estimator import LiftoffLoadEstimator

    text = agents_docs_text()
    rep = ROOT / "docs" / "agents_v1" / "friction"
    # the README's table is the file's validation
    est = LiftoffLoadEstimator()
    readme = (rep / "liftoff_estimator" / "README.md").read_text()
    table = readme.split("<!-- estimator -->")[1].split("<!-- /estimator -->")[0]
    rows = [line.split("|")[1:-1] for line in table.strip().splitlines()[2:]]
    m = est.meta
    expect = [[f"{k * 0.1:.1f}", f"{1e3 * x:.2f}", f"{1e3 * y:.2f}", f"{100 * w:.0f} %",
               f"{100 * e:.2f} %"] for k, x, y, w, e in zip(
                   est.steps, m["val_rmse_com_x"], m["val_rmse_com_y"], m["val_within_2mm"],
                   m["val_rmse_mass_rel"], strict=True)]
    assert [[c.strip() for c in r] for r in rows] == expect
    at = dict(zip(est.steps, zip(m["val_rmse_com_x"], m["val_rmse_com_y"], strict=True),
                  strict=True))
    quotes = [f"{1e3 * at[k][0]:.2f} / {1e3 * at[k][1]:.2f} mm at {k / 10:.1f} s"
              for k in (5, 7, 10)]

    def fmt(rel: float, lo: float, hi: float) -> str:
        return f"{100 * rel:+.1f} % [{lo:+.3f}, {hi:+.3f}]".replace("+-", "-")

    def eps(name: str) -> dict:
        with open(rep / name / "episodes.csv") as fh:
            return {int(r["episode"]): float(r["fc_energy"]) for r in csv.DictReader(fh)
                    if r["policy"] != "tuned_v1_friction"}

    for name in ("fine", "fine_without"):
        with open(rep / "liftoff_estimator" / name / "ablation.csv") as fh:
            r = list(csv.DictReader(fh))[1]
        quotes.append(fmt(float(r["fc_relative"]), float(r["ci95_low"]),
                          float(r["ci95_high"])))
    fine = eps("liftoff_estimator/fine")
    for other in ("replan_0.5s/observing", "replan_0.5s/oracle", "replan_0.5s/from_0.5s",
                  "liftoff_estimator/fine_without"):
        d, lo, hi = _paired(fine, eps(other))
        quotes.append(f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}]".replace("+-", "-"))
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its lift-off estimator tables: {missing}"
    assert np.isfinite(list(fine.values())).all()


def test_liftoff_estimator_mirror_figures_are_its_table():
    """The estimator README's mirror-image figures are those of mirror.md (written by
    scripts/load_estimator_mirror.py), whose plain errors are the shipped file's stored
    validation errors (the same 3000 lifts), and the symmetric mean is the closer at every
    step's centre of mass."""
    import numpy as np
    from test_docs import ROOT

    from baselines.load_estimator import LiftoffLoadEstimator

    d = ROOT / "docs" / "agents_v1" / "friction" / "liftoff_estimator"
    rows = {}
    for line in (d / "mirror.md").read_text().splitlines():
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if len(cells) == 9 and cells[0][:1].isdigit():
            rows[cells[0]] = cells
    m = LiftoffLoadEstimator().meta
    assert list(rows) == [f"{x:.1f}" for x in np.arange(3, 16) / 10]
    for i, (t, r) in enumerate(rows.items()):
        assert r[1] == f"{1e3 * m['val_rmse_com_x'][i]:.2f} / {1e3 * m['val_rmse_com_y'][i]:.2f}"
        assert r[3] == f"{100 * m['val_within_2mm'][i]:.1f} %", t
        px, py = (float(v) for v in r[1].split(" / "))
        sx, sy = (float(v) for v in r[2].split(" / "))
        assert sx < px and sy < py, t
        assert float(r[4].rstrip(" %")) > float(r[3].rstrip(" %")), t
    text = " ".join((d / "README.md").read_text().split("<!-- mirror -->")[1]
                    .split("<!-- /mirror -->")[0].split())
    r5, r7, r10 = rows["0.5"], rows["0.7"], rows["1.0"]
    quotes = [f"{r5[7]} mm apart at the median at 0.5 s ({r5[8]} mm at the 95th percentile), "
              f"{r10[7]} mm at 1.0 s ({r10[8]} mm)",
              f"within 2 mm on {r5[4]} of the lifts at 0.5 s ({r5[3]} for the plain estimate), "
              f"{r7[4]} at 0.7 s ({r7[3]}) and {r10[4]} at 1.0 s ({r10[3]})",
              f"RMSE at 1.0 s is {r10[2]} mm ({r10[1]} mm), its mass RMSE {r10[6]} ({r10[5]})"]
    # the planner with it, beside the plain one on the same lifts
    import csv

    sym = d / "symmetric"
    rows_a = list(csv.DictReader(open(sym / "ablation.csv")))
    assert [r["variant"].split(" replanning")[0] for r in rows_a[1:]] == [
        "observing with the lift-off estimator", "observing with the symmetric lift-off estimator"]
    plain_fine = list(csv.DictReader(open(d / "fine" / "ablation.csv")))[1]
    assert rows_a[1]["fc_difference"] == plain_fine["fc_difference"]  # (run again: the same)
    eps = list(csv.DictReader(open(sym / "episodes.csv")))

    def fc(prefix):
        return {int(r["episode"]): float(r["fc_energy"]) for r in eps
                if r["policy"].startswith(prefix)}

    full = " ".join((d / "README.md").read_text().split())
    for r in rows_a[2:0:-1]:
        quotes.append(f"{100 * float(r['fc_relative']):.1f} % [{float(r['ci95_low']):.3f}, "
                      f"{float(r['ci95_high']):.3f}]")
    dd, lo, hi = _paired(fc("observing with the symmetric"), fc("observing with the lift-off"))
    quotes.append(f"{dd:+.3f} kJ [{lo:+.3f}, {hi:+.3f}], not measurable")
    assert lo < 0 < hi
    missing = [q for q in quotes[:3] if q not in text] + [q for q in quotes[3:] if q not in full]
    assert not missing, f"the estimator README does not quote mirror.md: {missing}"


def test_agents_v1_after_dagger_figures_are_the_reports():
    """The figures of what was tried after the lift-off DAgger, quoted in docs/agents.md, are
    those of docs/agents_v1/friction/dagger_liftoff_more/: the fifth round, every candidate on
    the evaluation set, the chosen one (the best there within 1.05 x the full-speed time, no
    lift lost) on the held-out lifts, paired against the student, the committed agent and the
    teacher on the same 256 lifts."""
    import csv

    import numpy as np
    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    rep = ROOT / "docs" / "agents_v1" / "friction" / "dagger_liftoff_more"
    rounds = {r["round"]: r for r in csv.DictReader(open(rep / "rounds" / "rounds.csv"))}
    r4 = rounds["4"]
    quotes = [_fmt(float(r4["relative"]), float(r4["ci95_low"]), float(r4["ci95_high"]))]
    ev = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation" / "evaluation.csv"))}
    pair = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation" / "paired.csv"))
            if r["metric"] == "fc_energy"}
    full = float(ev["full_speed"]["lift_time"])
    cands = [p for p in pair if p not in ("full_speed",)]
    assert len(cands) == 7
    quotes += [f"`{p}` {100 * float(pair[p]['relative']):.1f} %" for p in cands]
    ok = [p for p in cands if float(ev[p]["success_rate"]) == 1.0
          and float(ev[p]["lift_time"]) / full <= 1.05]
    chosen = min(ok, key=lambda p: float(pair[p]["difference"]))
    assert chosen == "ppo_on_student_s1"  # the one evaluated on the held-out lifts
    eps: dict = {}
    for r in csv.DictReader(open(rep / "heldout" / "episodes.csv")):
        eps.setdefault(r["policy"], {})[int(r["episode"])] = float(r["fc_energy"])
    assert set(eps) == {"tuned_v1_friction", "ppo_v1_friction", "student", chosen}
    held = {r["policy"]: r for r in csv.DictReader(open(rep / "heldout" / "paired.csv"))
            if r["metric"] == "fc_energy"}[chosen]
    quotes += [_fmt(float(held["relative"]), float(held["ci95_low"]), float(held["ci95_high"]))
               + " kJ on the 256 held-out lifts"]
    for other, words in (("student", "against the student"),
                         ("ppo_v1_friction", "against the committed agent")):
        d, lo, hi = _paired(eps[chosen], eps[other])
        quotes += [f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] {words}".replace("+-", "-")]
    hev = {r["policy"]: r for r in csv.DictReader(open(rep / "heldout" / "evaluation.csv"))}
    quotes += [f"peak 1 ms power {100 * (float(hev[chosen]['peak_power_1ms']) / float(hev['tuned_v1_friction']['peak_power_1ms']) - 1):+.1f} %"]
    # the teacher on the same 256 lifts, and the shares of its saving
    teacher, ref = {}, {}
    for r in csv.DictReader(open(rep / "teacher" / "episodes.csv")):
        (ref if r["policy"] == "tuned_v1_friction" else teacher)[int(r["episode"])] = float(
            r["fc_energy"])
    assert ref == eps["tuned_v1_friction"]  # the same lifts, the same profile
    t, tlo, thi = _paired(teacher, ref)
    quotes += [_fmt(t / np.mean(list(ref.values())), tlo, thi) + " kJ on all 256"]
    for p in (chosen, "student"):
        d, _, _ = _paired(eps[p], ref)
        quotes += [f"`{p}` recovers {100 * d / t:.0f} %"]
    d, lo, hi = _paired(eps[chosen], teacher)
    quotes += [f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] above the teacher"]
    # where the teacher saves: broadly, and where the student falls short
    saved = np.array([teacher[k] - ref[k] for k in sorted(ref)])
    stud = np.array([eps["student"][k] - ref[k] for k in sorted(ref)])
    best = np.argsort(saved)[:10]
    rest = np.setdiff1d(np.arange(len(saved)), best)
    quotes += [f"the median lift saves {-np.median(saved):.3f} kJ",
               f"its ten best lifts give {100 * saved[best].sum() / saved.sum():.0f} % of the whole",
               f"the student saves {100 * stud[best].sum() / saved[best].sum():.0f} % of what the "
               f"teacher does, on the other {len(rest)} lifts "
               f"{100 * stud[rest].sum() / saved[rest].sum():.0f} %"]
    replay = {float(r["com_shift_mm"]): r for r in csv.DictReader(
        open(rep / "replay" / "replay.csv"))}
    r0 = rounds["0"]  # the replayed lifts are round 0's, to the last digit
    assert int(replay[0.0]["lifts"]) == int(r0["lifts"]) == 192
    assert abs(float(replay[0.0]["saving_kJ"]) - float(r0["difference"])) < 1e-5
    quotes += [f"0.5 mm, keep {100 * float(replay[0.5]['kept']):.0f} % of the saving, and "
               f"{100 * float(replay[2.0]['kept']):.0f} % at 2 mm"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its after-DAgger tables: {missing}"


def test_agents_v1_how_lift_specific_the_teacher_is_quotes_its_tables():
    """docs/agents.md's figures on how tied the teacher's saving is to its lift: the replays
    with the mass, the gaps and the ship's phase changed (each on round 0's 192 lifts, their
    exact replay the centre-of-mass table's to the digit), and the corrections moved to
    other lifts (on the evaluation set: the profile's lifts those of the evaluation table)."""
    import csv

    import numpy as np
    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    rep = ROOT / "docs" / "agents_v1" / "friction" / "dagger_liftoff_more"
    com = {float(r["com_shift_mm"]): r for r in csv.DictReader(open(rep / "replay" /
                                                                    "replay.csv"))}
    quotes = []
    for kind, sizes, words in (
            ("mass", (0.01, 0.1), "the cargo mass scaled by 1 +- 1 % the references keep "
                                  "{} % of the saving ({} % at 10 %"),
            ("gap", (0.05, 0.2), "with the gaps scaled by 1 +- 5 % {} % ({} % at 20 %"),
            ("phase", (0.3, 1.0), "shifted in phase by 0.3 rad (about 0.16 s at 0.3 Hz) only "
                                  "{} % ({} % at 1 rad")):
        rows = {float(r[f"{kind}_size"]): r for r in csv.DictReader(
            open(rep / f"replay_{kind}" / "replay.csv"))}
        assert sorted(rows) == [0.0, *sizes]
        assert rows[0.0]["saving_kJ"] == com[0.0]["saving_kJ"]  # the same recorded lifts
        assert int(rows[0.0]["lifts"]) == 192
        quotes.append(words.format(*(f"{100 * float(rows[x]['kept']):.0f}" for x in sizes)))
    tr = {r["corrections_from"]: r for r in csv.DictReader(open(rep / "transfer" /
                                                                 "transfer.csv"))}
    for name, words in (("nearest", " kJ taken from the recorded lift of the nearest"),
                        ("random", " from a random one"), ("mean", " as their mean")):
        r = tr[name]
        assert int(r["lifts"]) == 256 and int(r["lost"]) == 0
        quotes.append(_fmt(float(r["dFC_pct"]) / 100, float(r["ci95_low"]),
                           float(r["ci95_high"])) + words)
    prof = [float(r["profile_fc_kJ"]) for r in csv.DictReader(open(rep / "transfer" /
                                                                     "lifts.csv"))
            if r["corrections_from"] == "mean"]
    ev = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation" / "evaluation.csv"))}
    assert abs(np.mean(prof) - float(ev["tuned_v1_friction"]["fc_energy"])) < 1e-3
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its replay and transfer tables: {missing}"


def test_agents_v1_deeper_and_memoryless_students_quote_their_tables():
    """docs/agents.md's deeper and memoryless-teacher students are those of their tables on
    the evaluation set (the same lifts and profile as the evaluation table, `student` as it
    flew there), and the memoryless teacher's round 0 is quoted beside the usual one's."""
    import csv

    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    rep = ROOT / "docs" / "agents_v1" / "friction" / "dagger_liftoff_more"
    ev = {r["policy"]: r for r in csv.DictReader(open(rep / "evaluation" / "paired.csv"))
          if r["metric"] == "fc_energy"}
    quotes = []
    for d, names in (("deeper", ("r04_h256x3_silu", "r04_h256x3_silu_ensemble5",
                                 "r03_h256x3_silu")),
                     ("memoryless_bc", ("ml_r00_silu", "ml_r00_h64", "r00_silu"))):
        pair = {r["policy"]: r for r in csv.DictReader(open(rep / d / "paired.csv"))
                if r["metric"] == "fc_energy"}
        assert set(pair) >= set(names)
        for r in pair.values():
            assert r["reference_mean"] == ev["student"]["reference_mean"]  # the same lifts
        if "student" in pair:
            assert pair["student"]["difference"] == ev["student"]["difference"]
        quotes += [f"`{n}` {100 * float(pair[n]['relative']):.1f} %" for n in names]
    for d in ("rounds", "memoryless_rounds"):
        r0 = {r["round"]: r for r in csv.DictReader(open(rep / d / "rounds.csv"))}["0"]
        assert int(r0["lifts"]) == 192 and r0["flown_by"] == "planner"
        quotes.append(_fmt(float(r0["relative"]), float(r0["ci95_low"]),
                           float(r0["ci95_high"])))
    # the memoryless teacher on the held-out lifts, and against the usual one on them
    row = list(csv.DictReader(open(rep / "teacher_memoryless" / "ablation.csv")))[1]
    quotes.append(_fmt(float(row["fc_relative"]), float(row["ci95_low"]),
                       float(row["ci95_high"])) + " kJ on all 256 held-out lifts")
    fc: dict = {}
    for d in ("teacher", "teacher_memoryless"):
        for r in csv.DictReader(open(rep / d / "episodes.csv")):
            key = "profile" if r["policy"] == "tuned_v1_friction" else d
            fc.setdefault((key, d if key == "profile" else ""), {})[int(r["episode"])] = float(
                r["fc_energy"])
    assert fc[("profile", "teacher")] == fc[("profile", "teacher_memoryless")]
    d, lo, hi = _paired(fc[("teacher_memoryless", "")], fc[("teacher", "")])
    quotes.append(f"{d:+.3f} kJ [{lo:+.3f}, {hi:+.3f}] against the usual teacher".replace(
        "+-", "-"))
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its deeper/memoryless tables: {missing}"


def test_agents_v1_saving_timeline_is_quoted_from_its_table():
    """docs/agents.md's timeline figures (the student's share of the teacher's saving at 12 s,
    what each has at the end) are those of dagger_liftoff_more/timeline/timeline.csv."""
    import csv

    from test_docs import ROOT, agents_docs_text

    text = agents_docs_text()
    rows = {float(r["time_s"]): r for r in csv.DictReader(open(
        ROOT / "docs" / "agents_v1" / "friction" / "dagger_liftoff_more" / "timeline" /
        "timeline.csv"))}
    at = lambda t, k: float(rows[t][f"{k}_kJ"])  # noqa: E731
    end = max(rows)
    quotes = [f"`student` accumulates {100 * at(12.0, 'student') / at(12.0, 'planner'):.0f} % "
              f"of the teacher's saving ({at(12.0, 'student'):.3f} against "
              f"{at(12.0, 'planner'):.3f} kJ per lift)",
              f"({at(end, 'student'):.3f} kJ per lift at the end, the teacher "
              f"{at(end, 'planner'):.3f})",
              f"gives back less ({at(end, 'ppo_on_student'):.3f} at the end)"]
    assert 0.4 < at(end, "student") / at(12.0, "student") < 0.6  # "half of it back"
    missing = [q for q in quotes if q not in text]
    assert not missing, f"docs/agents.md does not quote its timeline table: {missing}"


def test_committed_copies_fly_as_their_tables_say():
    """The student and the PPO agent on it, as committed under docs/, fly the first two
    held-out lifts to the F+C and lift time their held-out table holds for them."""
    import csv

    import pytest
    from test_docs import ROOT

    import agents  # noqa: F401  (registers the loader of saved policies)
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set

    rep = ROOT / "docs" / "agents_v1" / "friction"
    rows = {(r["policy"], int(r["episode"])): r for r in csv.DictReader(
        open(rep / "dagger_liftoff_more" / "heldout" / "episodes.csv"))}
    scen = get_scenario_set("heldout", 2, seed=10000)
    for name, path in (("student", rep / "dagger_liftoff" / "student"),
                       ("ppo_on_student_s1", rep / "dagger_liftoff_more" / "ppo_on_student")):
        for r in evaluate(str(path), scen, env_id="CraneLift-v1",
                          env_kwargs={"reward_preset": "friction"}, progress=False):
            want = rows[(name, int(r["episode"]))]
            assert r["fc_energy"] == pytest.approx(float(want["fc_energy"]), rel=1e-4), name
            assert r["lift_time"] == pytest.approx(float(want["lift_time"]), abs=1e-9), name


def test_improvement_readme_quotes_its_tables():
    """docs/agents_v1/friction/improvement/README.md quotes its rounds, weights, students'
    and forecast tables (F+C paired against the fixed profile, the lift-time ratios against
    the full-speed time it names) as they are."""
    import csv

    import pytest
    from test_docs import ROOT

    rep = ROOT / "docs" / "agents_v1" / "friction" / "improvement"
    text = " ".join((rep / "README.md").read_text().split())
    quotes = []
    for d in ("round5", "round5_p2"):
        r = next(csv.DictReader(open(rep / d / "rounds.csv")))
        assert int(r["lifts"]) == 192 and int(r["lost"]) == 0
        quotes.append("**" + _fmt(float(r["relative"]), float(r["ci95_low"]),
                                  float(r["ci95_high"])) + " kJ**")
    w = {float(r["progress_weight"]): r for r in csv.DictReader(open(rep / "weights" /
                                                                      "weights.csv"))}
    quotes += [f"{100 * float(w[k]['relative']):+.1f} %".replace("+-", "-") for k in w]
    pace = {r["policy"]: float(r["lift_time"]) for r in csv.DictReader(open(
        rep / "pace" / "evaluation.csv"))}
    full = pace["full_speed"]
    assert f"lift time on the evaluation set is {full:.3f} s" in text
    base_t = None
    for d, name in (("students_p1", "r5_res_silu"), ("students_p2", "r5p2_res_silu"),
                    ("students_all", "r5all_res_silu")):
        rows = list(csv.DictReader(open(rep / d / "paired.csv")))
        fc = {r["policy"]: r for r in rows if r["metric"] == "fc_energy"}[name]
        t = {r["policy"]: r for r in rows if r["metric"] == "lift_time"}[name]
        base_t = float(t["reference_mean"])
        quotes.append(f"| {_fmt(float(fc['relative']), float(fc['ci95_low']), float(fc['ci95_high']))}"
                      + (" kJ |" if d == "students_p1" else " |"))
        quotes.append(f"| {float(t['policy_mean']) / full:.3f} |")
    assert f"({base_t / full:.3f} x)" in text and base_t == pytest.approx(
        pace["tuned_v1_friction"], abs=1e-3)
    fc = {r["policy"]: r for r in csv.DictReader(open(rep / "forecast" / "paired.csv"))
          if r["metric"] == "fc_energy"}["s04_silu"]
    quotes.append(_fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
                  + " kJ on the evaluation set")
    assert "explained 58.2%" in (rep / "forecast" / "fit.log").read_text()
    missing = [q for q in quotes if q not in text]
    assert not missing, f"improvement/README.md does not quote its tables: {missing}"
    # docs/agents.md quotes the same figures
    from test_docs import agents_docs_text

    agents = agents_docs_text()
    r5, r5p2 = (next(csv.DictReader(open(rep / d / "rounds.csv"))) for d in ("round5",
                                                                               "round5_p2"))
    short = [_fmt(float(r5["relative"]), float(r5["ci95_low"]), float(r5["ci95_high"]))
             + " kJ on 192 train lifts",
             _fmt(float(r5p2["relative"]), float(r5p2["ci95_low"]), float(r5p2["ci95_high"])),
             f"lifts {100 * float(r5['lift_time_relative']):.1f} % longer than the profile's"]
    for d, name, tail in (("students_p1", "r5_res_silu", " kJ at "),
                          ("students_all", "r5all_res_silu", " at ")):
        rows = list(csv.DictReader(open(rep / d / "paired.csv")))
        fc = {r["policy"]: r for r in rows if r["metric"] == "fc_energy"}[name]
        t = {r["policy"]: r for r in rows if r["metric"] == "lift_time"}[name]
        short.append(_fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
                     + f"{tail}{float(t['policy_mean']) / full:.3f} x")
    # round 6, its students, and the held-out lifts (README and docs/agents.md)
    r6 = next(csv.DictReader(open(rep / "round6" / "rounds.csv")))
    quotes = [_fmt(float(r6["relative"]), float(r6["ci95_low"]), float(r6["ci95_high"]))
              + " kJ on train lifts 1088-1279"]
    for d, name in (("r6", "r6_res_silu"), ("r56", "r56_res_silu")):
        rows = list(csv.DictReader(open(rep / "students6" / d / "paired.csv")))
        fc = {r["policy"]: r for r in rows if r["metric"] == "fc_energy"}[name]
        t = {r["policy"]: r for r in rows if r["metric"] == "lift_time"}[name]
        quotes.append(_fmt(float(fc["relative"]), float(fc["ci95_low"]),
                           float(fc["ci95_high"])) + f" kJ at {float(t['policy_mean']) / full:.3f} x"
                      if d == "r6" else
                      _fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
                      + f" at {float(t['policy_mean']) / full:.3f} x")
        short.append(f"{100 * float(fc['relative']):+.1f} %".replace("+-", "-"))
    for name in ("r5_res_silu", "r5all_res_silu"):
        h = rep / "heldout" / name
        fc = {r["policy"]: r for r in csv.DictReader(open(h / "paired.csv"))
              if r["metric"] == "fc_energy"}[name]
        t = {r["policy"]: float(r["lift_time"]) for r in csv.DictReader(open(
            h / "evaluation.csv"))}
        q = (f"`{name}` " + _fmt(float(fc["relative"]), float(fc["ci95_low"]),
                                 float(fc["ci95_high"]))
             + f"{' kJ' if name == 'r5_res_silu' else ''} at {t[name] / t['full_speed']:.3f} x")
        quotes.append(q)
        short.append(q)
    missing = [q for q in quotes if q not in text]
    assert not missing, f"improvement/README.md does not quote its tables: {missing}"
    missing = [q for q in short if q not in agents]
    assert not missing, f"docs/agents.md does not quote the improvement tables: {missing}"


def test_improvement_copies_fly_as_their_held_out_tables_say():
    """The residual students committed under docs/agents_v1/friction/improvement and
    own_flights fly the first two held-out lifts to the F+C and lift time of their held-out
    tables."""
    import csv

    import pytest
    from test_docs import ROOT

    import agents  # noqa: F401
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set

    rep = ROOT / "docs" / "agents_v1" / "friction" / "improvement"
    scen = get_scenario_set("heldout", 2, seed=10000)
    own = rep.parent / "own_flights"
    for name, where, table in (("r5_res_silu", rep, rep / "heldout" / "r5_res_silu"),
                               ("r5all_res_silu", rep, rep / "heldout" / "r5all_res_silu"),
                               ("r7all_res_silu_m3", own, own / "heldout"),
                               ("r10_elite_stake", own, own / "heldout_elite"),
                               ("r12_elite_stake", own, own / "heldout_w125"),
                               ("dagger_v1_friction", ROOT / "agents" / "trained",
                                own / "heldout_w125")):
        policy = "r12_elite_stake" if name == "dagger_v1_friction" else name
        want = [r for r in csv.DictReader(open(table / "episodes.csv"))
                if r["policy"] == policy and int(r["episode"]) < 2]
        got = evaluate(str(where / name), scen, env_id="CraneLift-v1",
                       env_kwargs={"reward_preset": "friction"}, progress=False)
        assert len(want) == 2
        for w, g in zip(sorted(want, key=lambda r: int(r["episode"])), got, strict=True):
            assert g["fc_energy"] == pytest.approx(float(w["fc_energy"]), rel=2e-3)  # (4 digits)
            assert g["lift_time"] == pytest.approx(float(w["lift_time"]))


def _own_flights_rows(path) -> list[dict]:
    """The per-lift rows of an own_flights table (``episodes.csv`` or its ``.gz``) as the
    evaluation harness gives them: episode as int, the metrics as float."""
    import csv
    import gzip

    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt") as f:
        rows = list(csv.DictReader(f))
    return [{"policy": r["policy"], "episode": int(r["episode"]),
             "fc_energy": float(r["fc_energy"])} for r in rows]


def test_own_flights_readme_quotes_its_tables():
    """docs/agents_v1/friction/own_flights/README.md quotes its rounds, the selection set's
    table, the chosen student's paired difference against `student` (recomputed from the
    per-lift tables) and its held-out tables as they are; docs/agents.md quotes the same."""
    import csv

    from test_docs import ROOT, agents_docs_text

    from baselines.evaluate import paired

    rep = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    text = " ".join((rep / "README.md").read_text().split())
    agents = agents_docs_text()
    readme = " ".join((ROOT / "README.md").read_text().split())
    quotes, short = [], []
    for d, lifts, words in (("round7", 384, " kJ on round 7's 384 train lifts"),
                            ("round8", 192, " on round 8's 192")):
        r = next(csv.DictReader(open(rep / d / "rounds.csv")))
        assert int(r["lifts"]) == lifts and int(r["lost"]) == 0
        quotes.append(_fmt(float(r["relative"]), float(r["ci95_low"]), float(r["ci95_high"]))
                      + words)

    def table(d):
        ev = {r["policy"]: r for r in csv.DictReader(open(rep / d / "evaluation.csv"))}
        pr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(rep / d /
                                                                          "paired.csv"))}
        assert all(float(r["success_rate"]) == 1.0 for r in ev.values())  # no lift lost
        return ev, pr, float(ev["full_speed"]["lift_time"])

    ev, pr, full = table("selection")
    assert f"full speed {full:.3f} s, the fixed profile " \
           f"{float(ev['tuned_v1_friction']['lift_time']) / full:.3f} x" in text
    for p in ev:
        if p in ("tuned_v1_friction", "full_speed"):
            continue
        fc, pk = pr[(p, "fc_energy")], pr[(p, "peak_power_1ms")]
        quotes.append(f"| `{p}` | {_fmt(float(fc['relative']), float(fc['ci95_low']), float(fc['ci95_high']))} "
                      f"| {float(ev[p]['lift_time']) / full:.3f} "
                      f"| {100 * float(pk['relative']):+.1f} % |".replace("+-", "-"))
    chosen = "r7all_res_silu_m3"
    for d, words in (("selection", " below `student` there"), ("heldout1024", " on the 1024")):
        rows = [r for r in _own_flights_rows(rep / d / "episodes.csv.gz")
                if r["policy"] in (chosen, "student")]
        p = paired(rows, "student", ("fc_energy",))[0]
        q = f"{p['difference']:+.3f} kJ [{p['ci95_low']:+.3f}, {p['ci95_high']:+.3f}]"
        quotes.append(q.replace("+-", "-") + (words if d == "selection" else ""))
        if d == "heldout1024":
            assert f"Against `student`, paired: {q} on the 1024" in text
            short.append(q)
    ev, pr, full = table("heldout")
    fc = pr[(chosen, "fc_energy")]
    q = (_fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
         + f" kJ on the 256 held-out lifts at {float(ev[chosen]['lift_time']) / full:.3f} x")
    quotes.append(q)
    short.append(q)
    quotes.append(f"peak 1 ms power {100 * float(pr[(chosen, 'peak_power_1ms')]['relative']):+.1f} %")
    teacher = list(csv.DictReader(open(rep.parent / "dagger_liftoff_more" / "teacher_memoryless"
                                       / "ablation.csv")))[1]
    quotes.append(f"saves {100 * float(teacher['fc_relative']):+.1f} % "
                  f"({float(teacher['fc_difference']):+.3f} kJ)".replace("+-", "-"))
    quotes.append(f"recovers {100 * float(fc['difference']) / float(teacher['fc_difference']):.0f}"
                  f" % of that")
    # the teacher itself on the 256 held-out lifts, and the share the student recovers
    mine = list(csv.DictReader(open(rep / "teacher" / "ablation.csv")))[1]
    assert mine["variant"].endswith("continued by the student") and mine["lifts"] == "256"
    times = [float(e["lift_time"]) for e in csv.DictReader(open(rep / "teacher" / "episodes.csv"))
             if e["policy"] == mine["variant"]]
    assert len(times) == 256
    q = (_fmt(float(mine["fc_relative"]), float(mine["ci95_low"]), float(mine["ci95_high"]))
         + f" kJ at {sum(times) / len(times) / full:.3f} x")
    share = f"recovers {100 * float(fc['difference']) / float(mine['fc_difference']):.0f} % of it"
    quotes += [q, share]
    short += [q, share]
    assert (f"{-100 * float(mine['fc_relative']):.1f} % on the 256 held-out lifts, the best "
            f"saving measured there" in readme)
    ev, pr, full = table("heldout1024")
    for p in (chosen, "student", "ppo_on_student"):
        fc = pr[(p, "fc_energy")]
        q = _fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
        quotes.append(q + (f" at {float(ev[p]['lift_time']) / full:.3f} x" if p == chosen
                           else ""))
        short.append(q)
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"
    missing = [q for q in short if q not in agents]
    assert not missing, f"docs/agents.md does not quote the own_flights tables: {missing}"


def _candidate_rows(d, full: float, skip: tuple[str, ...] = ("tuned_v1_friction",),
                    versus: str = "r7_res_silu", count: int = 8):
    """An own_flights candidates table (``d``: evaluation, paired and per-lift tables of the
    1024 selection lifts, no lift lost, ``count`` policies) as its README rows: F+C against the fixed profile,
    lift time over ``full``, the 1 ms peak power, and the paired F+C difference against
    ``versus`` recomputed from the per-lift table; and those differences by policy."""
    import csv

    from baselines.evaluate import paired

    ev = {r["policy"]: r for r in csv.DictReader(open(d / "evaluation.csv"))}
    pr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(d / "paired.csv"))}
    assert all(float(r["success_rate"]) == 1.0 for r in ev.values()) and len(ev) == count
    assert int(pr[(versus, "fc_energy")]["lifts"]) == 1024
    vs = {p["policy"]: p for p in paired(_own_flights_rows(d / "episodes.csv.gz"), versus,
                                         ("fc_energy",))}
    rows = []
    for p in ev:
        if p in skip:
            continue
        fc, pk = pr[(p, "fc_energy")], pr[(p, "peak_power_1ms")]
        row = (f"| `{p}` | {_fmt(float(fc['relative']), float(fc['ci95_low']), float(fc['ci95_high']))} "
               f"| {float(ev[p]['lift_time']) / full:.3f} "
               f"| {100 * float(pk['relative']):+.1f} % |").replace("+-", "-")
        if p != versus:
            v = vs[p]
            row += (f" {v['difference']:+.3f} [{v['ci95_low']:+.3f}, "
                    f"{v['ci95_high']:+.3f}] |").replace("+-", "-")
        rows.append(row)
    return ev, pr, rows, vs


def test_own_flights_labels_and_groups_quote_their_tables():
    """own_flights/README.md's labels table (each candidate against the fixed profile and,
    recomputed from the per-lift table, against `r7_res_silu`), the residuals' share of what
    their prior leaves on held-back lifts (from fit.log), and the held-out lifts grouped by
    the fixed profile's F+C (recomputed from the per-lift tables) are quoted as they are."""
    import csv
    import re

    import numpy as np
    from test_docs import ROOT

    from baselines.evaluate import paired

    rep = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    text = " ".join((rep / "README.md").read_text().split())
    full = float({r["policy"]: r for r in csv.DictReader(open(rep / "selection" / "evaluation.csv"))}
                 ["full_speed"]["lift_time"])
    ev, pr, quotes, _ = _candidate_rows(rep / "labels", full, skip=("tuned_v1_friction", "student"))
    # the residual's share of what the prior leaves on held-back lifts, from fit.log
    share = {}
    for name, line in re.findall(r"# runs/\S+/(\S+) \(its command in README.md\)\n(.*)",
                                 (rep / "fit.log").read_text()):
        e = float(re.search(r"explained ([\d.]+)%", line).group(1))
        p = float(re.search(r"prior alone explains ([\d.]+)%", line).group(1))
        share[name] = f"{100 * (e - p) / (100 - p):.0f} %"
    quotes += [f"explains {share['r9_elite']} of them against {share['r7_res_silu']} of the "
               f"best plan's",
               f"explains {share['r9_ship']} of what the prior leaves on held-back lifts with "
               f"it, {share['r7_res_silu']} without"]
    speed = float(ev["r7_res_silu"]["lift_time"]) - float(ev["r9_elite_stake"]["lift_time"])
    quotes.append(f"saving {speed:.2f} s sooner")
    # the held-out lifts in groups by the fixed profile's F+C
    held = {}
    for r in _own_flights_rows(rep / "heldout" / "episodes.csv") + _own_flights_rows(
            rep / "teacher" / "episodes.csv"):
        held.setdefault(r["policy"], {})[r["episode"]] = r["fc_energy"]
    teacher = next(p for p in held if p.endswith("continued by the student"))
    ref = np.array([held["tuned_v1_friction"][k] for k in range(256)])
    order = np.argsort(ref, kind="stable")
    for name, a, b in (("the 128 cheapest", 0, 128), ("the next 64", 128, 192),
                       ("the next 38", 192, 230), ("the 26 dearest", 230, 256)):
        idx = order[a:b]
        cells = [f"{ref[idx].min():.2f}-{ref[idx].max():.2f}",
                 f"{100 * ref[idx].sum() / ref.sum():.0f} %"]
        for p in (teacher, "student", "ppo_on_student", "r7all_res_silu_m3"):
            x = np.array([held[p][k] for k in idx])
            cells.append(f"{100 * (x.sum() - ref[idx].sum()) / ref[idx].sum():+.1f} %")
        quotes.append(f"| {name} | " + " | ".join(cells) + " |")
    # the teacher following its elite against following its best plan, the same 256 lifts
    el = list(csv.DictReader(open(rep / "teacher_elite" / "ablation.csv")))[1]
    assert el["variant"].endswith("following its elite") and el["lifts"] == "256"
    flown = {}
    for d in ("teacher", "teacher_elite"):
        for r in csv.DictReader(open(rep / d / "episodes.csv")):
            if r["policy"] != "tuned_v1_friction":
                assert r["success"] == "True"
                flown.setdefault(d, []).append({"policy": d, "episode": int(r["episode"]),
                                                "fc_energy": float(r["fc_energy"]),
                                                "lift_time": float(r["lift_time"])})
    p = paired(flown["teacher"] + flown["teacher_elite"], "teacher", ("fc_energy",))[0]
    pace = np.mean([r["lift_time"] for r in flown["teacher_elite"]]) / np.mean(
        [float(r["lift_time"]) for r in csv.DictReader(open(rep / "heldout" / "episodes.csv"))
         if r["policy"] == "full_speed"])
    quotes.insert(0, _fmt(float(el["fc_relative"]), float(el["ci95_low"]),
                          float(el["ci95_high"]))
                  + f" kJ at {pace:.3f} x, {p['difference']:+.3f} kJ [{p['ci95_low']:+.3f}, "
                  f"{p['ci95_high']:+.3f}] more")
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"
    # docs/agents.md: the candidates' range, the fit without them, and the groups' figures
    from test_docs import agents_docs_text

    agents = agents_docs_text()
    rel = {p: 100 * float(pr[(p, "fc_energy")]["relative"]) for p in ev
           if p not in ("tuned_v1_friction", "student")}
    others = [v for p, v in rel.items() if p != "r7_res_silu"]
    cheap, mid = (quotes[-4].split(" | "), quotes[-2].split(" | "))
    short = [f"give {max(others):.1f} % to {min(others):.1f} % on the selection set",
             f"the -{-rel['r7_res_silu']:.1f} % of the same fit",
             f"(`r7all_res_silu_m3` {cheap[-1].rstrip(' |')}), where the teacher saves "
             f"{cheap[3].lstrip('-')}",
             f"on the lifts of 5-7 kJ ({mid[3]} against {mid[-1].rstrip(' |')})"]
    missing = [q for q in short if q not in agents]
    assert not missing, f"docs/agents.md does not quote the labels tables: {missing}"


def test_own_flights_weights_and_the_chosen_students_held_out_tables_are_quoted():
    """own_flights/README.md's table of the teachers with a lower progress weight (against the
    fixed profile and `r7_res_silu`), the choice among them (the largest saving within
    1.05 x full speed), and the chosen student's held-out table with its paired differences
    and the first 256 lifts' figures, recomputed from the per-lift table; docs/agents.md and
    README.md quote the held-out figures."""
    import csv
    import gzip

    from test_docs import ROOT, agents_docs_text

    from baselines.evaluate import paired

    rep = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    text = " ".join((rep / "README.md").read_text().split())
    full = float({r["policy"]: r for r in csv.DictReader(open(rep / "selection" / "evaluation.csv"))}
                 ["full_speed"]["lift_time"])
    ev, pr, quotes, vs = _candidate_rows(rep / "weights", full)
    pace = {p: float(r["lift_time"]) / full for p, r in ev.items()}
    within = [p for p in ev if p.startswith("r1") and pace[p] <= 1.05]
    chosen = min(within, key=lambda p: float(pr[(p, "fc_energy")]["difference"]))
    assert chosen == "r10_elite_stake" and pace["r10"] > 1.05
    assert f"`r10` {pace['r10']:.4f} x" in text
    v = vs[chosen]
    quotes.append(f"{v['difference']:+.3f} kJ [{v['ci95_low']:+.3f}, {v['ci95_high']:+.3f}] "
                  f"below `r7_res_silu`".replace("+-", "-"))
    # the held-out lifts
    d = rep / "heldout1024_elite"
    hev = {r["policy"]: r for r in csv.DictReader(open(d / "evaluation.csv"))}
    hpr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(d / "paired.csv"))}
    assert all(float(r["success_rate"]) == 1.0 for r in hev.values())
    assert int(hpr[(chosen, "fc_energy")]["lifts"]) == 1024
    hfull = float(hev["full_speed"]["lift_time"])
    short = []
    for p in ("student", "r7all_res_silu_m3", chosen):
        fc, pk = hpr[(p, "fc_energy")], hpr[(p, "peak_power_1ms")]
        q = _fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
        quotes.append(f"| `{p}` | {q} | {float(hev[p]['lift_time']) / hfull:.3f} "
                      f"| {100 * float(pk['relative']):+.1f} % |".replace("+-", "-"))
    fc = hpr[(chosen, "fc_energy")]
    short.append(_fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
                 + f" at {float(hev[chosen]['lift_time']) / hfull:.3f} x")
    rows = _own_flights_rows(d / "episodes.csv.gz")
    for ref, words in (("student", "Against `student`, paired: "),
                       ("r7all_res_silu_m3", "against `r7all_res_silu_m3` ")):
        p = paired([r for r in rows if r["policy"] in (ref, chosen)], ref, ("fc_energy",))[0]
        q = f"{p['difference']:+.3f} kJ [{p['ci95_low']:+.3f}, {p['ci95_high']:+.3f}]"
        quotes.append(words + q.replace("+-", "-"))
        short.append(q.replace("+-", "-"))
    first = {p["policy"]: p for p in paired([r for r in rows if r["episode"] < 256],
                                            "tuned_v1_friction", ("fc_energy",))}
    times = {}
    for r in csv.DictReader(gzip.open(d / "episodes.csv.gz", "rt")):
        if int(r["episode"]) < 256:
            times.setdefault(r["policy"], []).append(float(r["lift_time"]))
    f256 = first[chosen]
    pace256 = sum(times[chosen]) / sum(times["full_speed"])
    quotes += [_fmt(f256["relative"], f256["ci95_low"], f256["ci95_high"])
               + f" kJ at {pace256:.3f} x",
               f"`r7all_res_silu_m3` saves {100 * first['r7all_res_silu_m3']['relative']:+.1f} %"
               .replace("+-", "-")]
    teacher = list(csv.DictReader(open(rep / "teacher" / "ablation.csv")))[1]
    planner = list(csv.DictReader(open(rep.parent / "dagger_liftoff_more" / "teacher_memoryless"
                                       / "ablation.csv")))[1]
    quotes += [f"{100 * f256['difference'] / float(teacher['fc_difference']):.0f} % of the "
               f"teacher's saving on those lifts and "
               f"{100 * f256['difference'] / float(planner['fc_difference']):.0f} % of the "
               f"memoryless observing planner's",
               f"missed by {10 + 100 * float(fc['relative']):.1f} points on the 1024"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"
    agents = agents_docs_text()
    missing = [q for q in short if q not in agents]
    assert not missing, f"docs/agents.md does not quote the chosen student's tables: {missing}"


def test_own_flights_gate_table_is_its_flights_and_the_readme_quotes_it_and_the_fits():
    """own_flights/gate: scales.csv is scripts/gate_student.py's table of the committed
    per-lift flights (recomputed), scales.md and the README quote it, and the README's gate
    figures are those of fit.log."""
    import csv
    import gzip
    import re

    import numpy as np
    from test_docs import ROOT

    from scripts.gate_student import scale_rows

    rep = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    d = rep / "gate"
    with gzip.open(d / "flights.csv.gz", "rt") as fh:
        rows = list(csv.DictReader(fh))
    flights: dict[float, dict] = {}
    for r in rows:
        f = flights.setdefault(float(r["scale"]), {"fc": [], "lift_time": [], "success": []})
        f["fc"].append(float(r["fc_energy"]))
        f["lift_time"].append(float(r["lift_time"]))
        f["success"].append(r["success"] == "True")
    assert sorted(flights) == [0.0, 0.5, 1.0, 1.25, 1.5, 2.0]
    assert {int(r["seed"]) - int(r["lift"]) for r in rows} == {30_000}
    assert all(len(f["fc"]) == 4096 for f in flights.values())
    got = scale_rows({s: {k: np.array(v) for k, v in f.items()} for s, f in flights.items()})
    kept = list(csv.DictReader(open(d / "scales.csv")))
    assert len(kept) == len(got)
    for g, k in zip(got, kept, strict=True):
        for key, v in g.items():
            assert np.isclose(float(k[key]), v, rtol=1e-9, atol=1e-12), (g["scale"], key)
    md = (d / "scales.md").read_text().splitlines()
    text = " ".join((rep / "README.md").read_text().split())
    for g in got:
        line = (f"| {g['scale']:g} | {g['succeeded']} / {g['lifts']} | {g['fc_mean']:.4f} | "
                f"{g['fc_difference']:+.4f} [{g['fc_ci95_low']:+.4f}, {g['fc_ci95_high']:+.4f}], "
                f"{100 * g['fc_relative']:+.1f} % | {g['lift_time_mean']:.3f} | "
                f"{g['lift_time_difference']:+.3f} [{g['lift_time_ci95_low']:+.3f}, "
                f"{g['lift_time_ci95_high']:+.3f}] |")
        assert line in md
        if g["scale"] != 1.0:
            assert line in text, line
    by = {g["scale"]: g for g in got}
    assert 4096 - by[2.0]["succeeded"] == 81 and "twice it loses 81 lifts" in text
    assert (f"1.25 times it buys {-100 * by[1.25]['fc_relative']:.1f} % for "
            f"{by[1.25]['lift_time_difference']:.2f} s") in text
    # the fits' figures
    log = (d / "fit.log").read_text()
    two, six = log.split("\n\n")
    r2 = [float(v) for v in re.findall(r"explains (-?[\d.]+) % of its variance", log)]
    assert len(r2) == 6 and 10.0 <= min(r2[0], r2[1]) and max(r2[0], r2[1]) < 11.0
    assert max(r2[2:]) < 0 and "explains 10-11 % of the variance" in text
    gate2 = re.search(r"\(([+-][\d.]+) %; the best scale per lift ([+-][\d.]+) %\)", two)
    gate6 = re.search(r"\(([+-][\d.]+) %; the best scale per lift ([+-][\d.]+) %\), lift time "
                      r"([\d.]+) s against ([\d.]+)", six)
    assert f"The gate it gives costs {gate2.group(1).lstrip('+')} % more than the student" in text
    assert f"or {gate2.group(2).lstrip('-')} % less with the choice between the profile" in text
    assert f"its best scale would cost {gate6.group(2).lstrip('-')} % less than" in text
    assert (f"with all six scales it saves {gate6.group(1).lstrip('-')} % but at "
            f"{float(gate6.group(3)) - float(gate6.group(4)):.2f} s longer lifts") in text


def _own_selection(table: str, versus: str):
    """The own_flights README (one line) and a 1024-lift selection table with its own
    full-speed row (``table``, six policies), as :func:`_candidate_rows` gives it against
    ``versus``, with each policy's pace (lift time over full speed) and the candidates
    (``r1...``) within 1.05 x."""
    import csv

    from test_docs import ROOT

    rep = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    text = " ".join((rep / "README.md").read_text().split())
    sel = {r["policy"]: r for r in csv.DictReader(open(rep / table / "evaluation.csv"))}
    full = float(sel["full_speed"]["lift_time"])
    ev, pr, quotes, vs = _candidate_rows(rep / table, full,
                                         skip=("tuned_v1_friction", "full_speed"),
                                         versus=versus, count=6)
    pace = {p: float(r["lift_time"]) / full for p, r in ev.items()}
    within = [p for p in ev if p.startswith("r1") and pace[p] <= 1.05]
    return rep, text, ev, pr, quotes, vs, pace, within


def test_own_flights_weight_125_and_the_committed_agent_are_quoted():
    """own_flights/README.md's table of the teacher weight 1.25 (against the fixed profile and
    `r10_elite_stake`), the choice by the rule of the earlier ones, the chosen student's
    held-out figures (1024 and the first 256, its share of the teachers' savings), and the
    committed agent: the same files, its record's figures those of the table, quoted by
    docs/agents.md and README.md."""
    import csv
    import json

    import numpy as np
    from test_docs import ROOT, agents_docs_text

    from baselines.evaluate import paired
    from crane_env.io import file_sha256

    rep, text, ev, pr, quotes, vs, pace, within = _own_selection("weights125",
                                                                 "r10_elite_stake")
    chosen = min(within, key=lambda p: float(pr[(p, "fc_energy")]["difference"]))
    assert chosen == "r12_elite_stake" and pace["r12"] > 1.05
    v = vs[chosen]
    assert v["ci95_low"] < 0 < v["ci95_high"]  # "not measurably better" than r10_elite_stake
    # the held-out lifts, 1024 and the first 256
    d = rep / "heldout1024_w125"
    hev = {r["policy"]: r for r in csv.DictReader(open(d / "evaluation.csv"))}
    hpr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(d / "paired.csv"))}
    assert all(float(r["success_rate"]) == 1.0 for r in hev.values())
    fc, pk = hpr[(chosen, "fc_energy")], hpr[(chosen, "peak_power_1ms")]
    assert int(fc["lifts"]) == 1024
    pace1024 = float(hev[chosen]["lift_time"]) / float(hev["full_speed"]["lift_time"])
    q1024 = _fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
    quotes.append(f"{q1024} kJ at {pace1024:.3f} x on the 1024, no lift lost, peak 1 ms power "
                  f"{100 * float(pk['relative']):+.1f} %")
    rows = _own_flights_rows(d / "episodes.csv.gz")
    p = paired([r for r in rows if r["policy"] in ("r10_elite_stake", chosen)],
               "r10_elite_stake", ("fc_energy",))[0]
    vs_r10 = f"{p['difference']:+.3f} kJ [{p['ci95_low']:+.3f}, {p['ci95_high']:+.3f}]"
    quotes.append(f"against `r10_elite_stake`, paired, {vs_r10}".replace("+-", "-"))
    h = rep / "heldout_w125"
    e256 = {r["policy"]: r for r in csv.DictReader(open(h / "evaluation.csv"))}
    f256 = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(h / "paired.csv"))}[
        (chosen, "fc_energy")]
    first = {q["policy"]: q for q in paired([r for r in rows if r["episode"] < 256],
                                            "tuned_v1_friction", ("fc_energy",))}[chosen]
    assert np.isclose(first["difference"], float(f256["difference"]), atol=1e-5)
    pace256 = float(e256[chosen]["lift_time"]) / float(e256["full_speed"]["lift_time"])
    q256 = _fmt(float(f256["relative"]), float(f256["ci95_low"]), float(f256["ci95_high"]))
    teacher = list(csv.DictReader(open(rep / "teacher" / "ablation.csv")))[1]
    planner = list(csv.DictReader(open(rep.parent / "dagger_liftoff_more" / "teacher_memoryless"
                                       / "ablation.csv")))[1]
    share_t = 100 * float(f256["difference"]) / float(teacher["fc_difference"])
    share_p = 100 * float(f256["difference"]) / float(planner["fc_difference"])
    missed = 10 + 100 * float(fc["relative"])
    quotes += [f"{q256} kJ at {pace256:.3f} x, {share_t:.0f} % of the teacher's saving on those "
               f"lifts and {share_p:.0f} % of the memoryless observing planner's",
               f"missed by {missed:.1f} points on the 1024"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"
    # docs/agents.md and README.md
    agents = agents_docs_text()
    sel_rel = float(pr[(chosen, "fc_energy")]["relative"])
    short = [f"{100 * sel_rel:.1f} % at {pace[chosen]:.3f} x on the selection set",
             f"{q1024} at {pace1024:.3f} x, no lift lost, {vs_r10} below `r10_elite_stake`"
             .replace("+-", "-"),
             f"{100 * float(f256['relative']):.1f} % on the first 256, {share_t:.0f} % of the "
             f"teacher's saving there",
             f"saves {q1024} at {pace1024:.3f} x there ({100 * float(f256['relative']):.1f} % on "
             f"the 256), {missed:.1f} points short of the target"]
    missing = [q for q in short if q not in agents]
    assert not missing, f"docs/agents.md does not quote the chosen student's tables: {missing}"
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"best residual student measured on 1024 held-out lifts: "
            f"{-100 * float(fc['relative']):.1f} % "
            f"at {pace1024:.3f} x the full-speed time" in readme)
    assert f"{missed:.1f} points short of the 10 % (`agents/trained/dagger_v1_friction`)" in readme
    # the committed agent: the chosen student's files, its record's figures the table's
    agent = ROOT / "agents" / "trained" / "dagger_v1_friction"
    for f in ("distilled.pt", "base.json"):
        assert (agent / f).read_bytes() == (rep / chosen / f).read_bytes(), f
    rec = json.loads((agent / "record.json").read_text())
    assert rec["distilled_sha256"] == file_sha256(agent / "distilled.pt")
    assert (ROOT / rec["copy_of"]).resolve() == (rep / chosen).resolve()
    assert rec["prior"]["distilled_sha256"] == file_sha256(ROOT / rec["prior"]["directory"]
                                                           / "distilled.pt")
    assert rec["heldout"]["fc_relative"] == float(fc["relative"])
    assert rec["heldout"]["fc_ci95_kJ"] == [float(fc["ci95_low"]), float(fc["ci95_high"])]
    assert rec["heldout"]["lift_time_over_full_speed"] == pace1024
    assert rec["heldout"]["success_rate"] == 1.0
    assert (ROOT / rec["heldout"]["table"]).parent == d and (ROOT / rec["selection"]["table"]).is_file()
    import torch

    model = torch.load(agent / "distilled.pt", weights_only=False)
    assert model["training"]["rounds"] == [12] and model["training"]["labels"] == "elite"
    assert model["training"]["weight"] == "stake" and "--weight stake" in rec["training"]["fit"]
    card = " ".join((agent / "README.md").read_text().split())
    assert f"{-100 * float(fc['relative']):.1f} % [{float(fc['ci95_low']):.3f}, " in card
    assert f"at {pace1024:.3f} x the full-speed lift time" in card
    assert f"{100 * float(f256['relative']):.1f} % on the first 256" in card
    assert f"missed by {missed:.1f} points" in card


def test_the_friction_pareto_of_every_policy_is_its_tables_means():
    """docs/agents_v1/friction/pareto_all: points.csv holds the means that
    scripts/pareto_v1_friction.py computes from the committed per-lift tables (every source
    there, every lift a success), points.md shows them, docs/agents.md shows the figure; the
    script refuses to overwrite it."""
    import csv

    import pytest
    from test_docs import AGENTS, ROOT

    from scripts.pareto_v1_friction import SOURCES, main, points

    d = ROOT / "docs" / "agents_v1" / "friction" / "pareto_all"
    kept = list(csv.DictReader(open(d / "points.csv")))
    got = points()
    assert len(got) == len(kept) == len(SOURCES)
    md = (d / "points.md").read_text()
    for g, k in zip(got, kept, strict=True):
        assert k["label"] == g["label"] and int(k["lifts"]) == g["lifts"]
        for key in ("lift_time", "fc_energy", "peak_power_1ms"):
            assert float(k[key]) == pytest.approx(g[key], rel=1e-12)
        assert (f"| {g['label']} | {g['lifts']} | {g['lift_time']:.2f} | {g['fc_energy']:.3f} | "
                f"{g['peak_power_1ms']:.1f} |") in md
    by = {g["label"]: g for g in got}
    # the best committed agent is the agent of least F+C, every 256-lift planner below it
    agents = [g for g in got if g["kind"] == "agent"]
    assert min(agents, key=lambda g: g["fc_energy"])["policy"] == "advantage_v1_friction"
    best = by["advantage agent (advantage_v1_friction)"]["fc_energy"]
    assert all(g["fc_energy"] < best for g in got if g["kind"] == "planner")
    assert (d / "pareto.png").stat().st_size > 20_000
    assert "agents_v1/friction/pareto_all/pareto.png" in AGENTS.read_text()
    assert main(["--out", str(d)]) == 2  # not overwritten


def test_own_flights_seeds_table_labels_agreement_and_fits_are_quoted():
    """own_flights/README.md's table of more lifts and the teacher's other seed (against the
    fixed profile and `r12_elite_stake`), that none within 1.05 x saves more than it (so
    nothing new was flown on the held-out lifts), the seed's effect, the labels' agreement
    (labels.log) and the held-back figures of the fits (fit.log)."""
    import re

    rep, text, ev, pr, quotes, vs, pace, within = _own_selection("seeds", "r12_elite_stake")
    rel = {p: float(pr[(p, "fc_energy")]["relative"]) for p in ev if p.startswith("r1")}
    assert within == ["r12_elite_stake"]  # the new ones all take longer than 1.05 x
    quotes.append(f"moves the student by {100 * (rel['r12_elite_stake'] - rel['r14_elite_stake']):.1f}"
                  f" points and {pace['r14_elite_stake'] - pace['r12_elite_stake']:.3f} x in pace")
    log = (rep / "seeds" / "labels.log").read_text()
    seeds, weights = log.split("\n\n")[:2]
    assert "runs/dagger_pi12:12 runs/dagger_pi14:14" in seeds
    assert "runs/dagger_pi10:10 runs/dagger_pi12:12" in weights

    def corr(block, name):
        return re.search(rf"{name} labels: the teachers' changes to the flown correction "
                         rf"correlate ([\d.]+)", block).group(1)

    quotes += [f"the two seeds' changes to the flown correction correlate {corr(seeds, 'elite')} "
               f"for the elite's labels and {corr(seeds, 'best plan')} for the best plan's, and "
               f"two weights' (1.5 and 1.25, one seed) {corr(weights, 'elite')} and "
               f"{corr(weights, 'best plan')}"]
    states = int(re.search(r"(\d+) states", seeds).group(1))
    quotes.append(f"over the {states // 1000} {states % 1000:03d} states")
    # the held-back figures of the section's fits
    fits = dict(re.findall(r"# runs/\S+/(\S+) \(its command in README.md\)\n(.*)",
                           (rep / "fit.log").read_text()))
    names = ("r12_elite_stake", "r1213_elite_stake", "r14_elite_stake", "r1214_elite_stake")
    e = [float(re.search(r"explained ([\d.]+)%", fits[n]).group(1)) for n in names]
    p = [float(re.search(r"prior alone explains ([\d.]+)%", fits[n]).group(1)) for n in names]
    assert all(a < b for a, b in zip(e, p, strict=True))
    quotes.append(f"explained {min(e):.1f}-{max(e):.1f} % against {min(p):.1f}-{max(p):.1f} %")
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"


def test_own_flights_regularised_residuals_are_quoted():
    """own_flights/README.md's table of the regularised residuals (against the fixed profile
    and `r12_elite_stake`), none saving more than it, and their held-back figures (fit.log):
    each explains more of the held-back labels than its prior, `r12_elite_stake` less."""
    import re

    rep, text, ev, pr, quotes, vs, pace, within = _own_selection("regularised",
                                                                 "r12_elite_stake")
    new = ("r12_e20", "r12_h64", "r12_wd")
    assert all(vs[p]["difference"] > 0 and pace[p] < pace["r12_elite_stake"] for p in new)
    fits = dict(re.findall(r"# runs/\S+/(\S+) \(its command in README.md\)\n(.*)",
                           (rep / "fit.log").read_text()))
    e = {n: float(re.search(r"explained ([\d.]+)%", fits[n]).group(1))
         for n in (*new, "r12_elite_stake")}
    prior = {float(re.search(r"prior alone explains ([\d.]+)%", fits[n]).group(1))
             for n in (*new, "r12_elite_stake")}
    assert len(prior) == 1  # one prior, the same held-back lifts
    (p,) = prior
    assert all(e[n] > p for n in new) and e["r12_elite_stake"] < p
    quotes.append(f"{min(e[n] for n in new):.1f}-{max(e[n] for n in new):.1f} % explained "
                  f"against {p:.1f} %, where `r12_elite_stake` explains {e['r12_elite_stake']:.1f} %")
    missing = [q for q in quotes if q not in text]
    assert not missing, f"own_flights/README.md does not quote its tables: {missing}"


def _adv_rows(path) -> list[dict]:
    """The per-lift rows of an advantage table, episode as int, F+C and lift time as float."""
    import csv
    import gzip

    with gzip.open(path, "rt") as f:
        return [{"policy": r["policy"], "episode": int(r["episode"]),
                 "fc_energy": float(r["fc_energy"]), "lift_time": float(r["lift_time"])}
                for r in csv.DictReader(f)]


def test_advantage_report_quotes_its_tables_to_six_rounds():
    """docs/agents_v1/friction/advantage/README.md up to six rounds: the fits' table is
    fit.log's, the selection tables are recomputed from their CSVs, the rule chooses the
    six-round candidate, and the paired and held-out figures (and the first 256) come from the
    per-lift tables."""
    import csv
    import re

    import numpy as np
    from test_docs import ROOT

    from baselines.evaluate import paired

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    text = " ".join((rep / "README.md").read_text().split())
    quotes = []
    for cmd, line in re.findall(r"\$ (.*)\n(advantage fit .*)", (rep / "fit.log").read_text()):
        save = cmd.split("--save runs/")[1]
        m = re.search(r"explained ([-\d.]+)% \(fitted ([-\d.]+)%\), stake kept by its best "
                      r"candidate ([-\d.]+)% \(fitted ([-\d.]+)%\)", line)
        if m is None:  # (the ensemble's members, fitted without held-back lifts)
            assert "--val-every" not in cmd and "--seed" in cmd, cmd
            continue
        quotes.append(f"| `{save}` |")
        quotes.append(f"| {m.group(1)} % ({m.group(2)} %) | {m.group(3)} % ({m.group(4)} %) |")
    assert len(quotes) == 56
    form = {r: (median, kept) for r, median, kept in re.findall(
        r"rounds \[(\d+)\], \d+ plans of 48 candidates: a quadratic of each plan's own "
        r"candidates explains ([\d.]+)% of their variance at the median plan \([\d.]+% on "
        r"average\), and its best candidate keeps ([\d.]+)% of the stake",
        (rep / "form.log").read_text())}
    # the learning curve: curve.log's two runs (the small network's, then the big one's)
    runs = (rep / "curve.log").read_text().split("\n\n")
    point = (r"fitted on (\d+) lifts \(\d+ plans\): held-back explained ([\d.]+)% \(fitted "
             r"([\d.]+)%\), stake kept by its best candidate ([\d.]+)%")
    curve = [{n: (e, f, k) for n, e, f, k in re.findall(point, run)}
             for run in runs if run.strip()]
    assert len(curve) == 2 and "--hidden 64" in runs[0] and "--hidden" not in runs[1]
    small, big = curve
    for n in sorted(small, key=int):
        e, f, k = small[n]
        row = f"| {n} | {e} % ({f} %) | {k} % |"
        if n in big:
            eb, fb, kb = big[n]
            row += f" {eb} % ({fb} %) | {kb} % |"
        quotes.append(row)
    sizes = ["18", "36", "72", "144", "288"]
    gains = [float(small[b][0]) - float(small[a][0]) for a, b in
             zip(sizes[:-1], sizes[1:], strict=True)]
    quotes.append("doubling of the lifts adds less to the small fit's held-back share ("
                  + ", ".join(f"{g:.1f}" for g in gains[:-1]) + f" and {gains[-1]:.1f} points)")
    assert gains == sorted(gains, reverse=True)
    # the same curve on five rounds (curve960.log)
    run960 = (rep / "curve960.log").read_text()
    assert "--rounds 16,18,20,21,22" in run960 and "held back: 240 lifts" in run960
    c960 = {n: (e, f, k) for n, e, f, k in re.findall(point, run960)}
    assert sorted(c960, key=int) == ["45", "90", "180", "360", "720"]
    for n, (e, f, k) in c960.items():
        quotes.append(f"| {n} | {e} % ({f} %) | {k} % |")
    last = [float(c960[n][0]) for n in ("180", "360", "720")]
    assert round(last[1] - last[0], 1) == round(last[2] - last[1], 1) == 2.5
    quotes.append("From 180 lifts on each doubling adds 2.5 points")
    quotes.append(f"explains {form['16'][0]} % of their variance at the median plan of round 16 "
                  f"({form['15'][0]} % of round 15), and its best candidate keeps {form['16'][1]} % "
                  f"of the stake ({form['15'][1]} %)")

    full = None
    best = {}
    ens = {r["policy"]: r for r in csv.DictReader(open(rep / "selection_ensemble" / "paired.csv"))
           if r["metric"] == "fc_energy"}
    ens_ev = {r["policy"]: r for r in csv.DictReader(open(rep / "selection_ensemble"
                                                           / "evaluation.csv"))}
    for p, r in ens.items():
        quotes.append(f"-{-100 * float(r['relative']):.1f} % at")
        pace_e = float(ens_ev[p]["lift_time"]) / 14.9753
        quotes.append(f"(`{p}`, {pace_e:.3f} x)")
    for table in ("selection", "selection_more", "selection_ensemble", "selection_spread",
                  "selection_noise", "selection_pace", "selection_mirror", "selection_data",
                  "selection_data23"):
        ev = {r["policy"]: r for r in csv.DictReader(open(rep / table / "evaluation.csv"))}
        pr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(rep / table / "paired.csv"))}
        full = full or float(ev["full_speed"]["lift_time"])
        for p, r in ev.items():
            if p == "tuned_v1_friction":
                continue
            f, k = pr[(p, "fc_energy")], pr[(p, "peak_power_1ms")]
            lost = round(1024 * (1 - float(r["success_rate"])))
            pace = float(r["lift_time"]) / full
            if p.startswith(("adv16p075", "adv16n06", "adv1618n06", "adv19", "adv16_mirror",
                             "adv1618_mirror", "adv16to22", "adv16to23")):  # (in words)
                quotes.append(f"{_fmt(float(f['relative']), float(f['ci95_low']), float(f['ci95_high']))}"
                              f" at")
                quotes.append(f"({pace:.3f} x)")
            elif table in ("selection", "selection_more"):  # (the ensemble: above)
                quotes.append(f"| `{p}` | {_fmt(float(f['relative']), float(f['ci95_low']), float(f['ci95_high']))}"
                              f" | {pace:.3f} | {lost} | {100 * float(k['relative']):+.1f} % |")
            if p.startswith("adv") and pace <= 1.05 and lost == 0:
                best[p] = float(f["difference"])
    chosen = min(best, key=best.get)
    assert chosen == "adv16to23_mirror_x025"
    earlier = "adv16_small_x025"  # the rule's choice before the five rounds
    rows = _adv_rows(rep / "selection" / "episodes.csv.gz")
    vs = {q["metric"]: q for q in paired([r for r in rows if r["policy"] in
                                          ("dagger_v1_friction", earlier)],
                                         "dagger_v1_friction", ("fc_energy", "lift_time"))}
    quotes.append(f"-{-vs['fc_energy']['difference']:.3f} kJ [{vs['fc_energy']['ci95_low']:+.3f}, "
                  f"{vs['fc_energy']['ci95_high']:+.3f}] at {-vs['lift_time']['difference']:.3f} s "
                  f"shorter lifts [{vs['lift_time']['ci95_low']:+.3f}, "
                  f"{vs['lift_time']['ci95_high']:+.3f}]")
    five = "adv16to22_mirror_x025"  # the rule's choice on five rounds
    rows = _adv_rows(rep / "selection_data" / "episodes.csv.gz")
    for ref, words in ((earlier, f" against `{earlier}` (not measurable) at "),
                       ("dagger_v1_friction", " against `dagger_v1_friction`.")):
        vs = {q["metric"]: q for q in paired([r for r in rows if r["policy"] in (ref, five)],
                                             ref, ("fc_energy", "lift_time"))}
        q = (f"{vs['fc_energy']['difference']:+.3f} kJ [{vs['fc_energy']['ci95_low']:+.3f}, "
             f"{vs['fc_energy']['ci95_high']:+.3f}]{words}").replace("+-", "-")
        if ref == earlier:
            assert vs["fc_energy"]["ci95_low"] < 0 < vs["fc_energy"]["ci95_high"]
            q += (f"{vs['lift_time']['difference']:.3f} s longer lifts "
                  f"[{vs['lift_time']['ci95_low']:+.3f}, {vs['lift_time']['ci95_high']:+.3f}]")
        quotes.append(q)
    rows = _adv_rows(rep / "selection_data23" / "episodes.csv.gz")
    vs = {q["metric"]: q for q in paired([r for r in rows if r["policy"] in (five, chosen)],
                                         five, ("fc_energy", "lift_time"))}
    assert vs["fc_energy"]["ci95_low"] < 0 < vs["fc_energy"]["ci95_high"]
    quotes.append(f"paired against `{five}`, {vs['fc_energy']['difference']:+.3f} kJ "
                  f"[{vs['fc_energy']['ci95_low']:+.3f}, {vs['fc_energy']['ci95_high']:+.3f}] (not "
                  f"measurable) at {-vs['lift_time']['difference']:.3f} s shorter lifts "
                  f"[{vs['lift_time']['ci95_low']:+.3f}, {vs['lift_time']['ci95_high']:+.3f}]"
                  .replace("+-", "-"))
    # the held-out lifts
    d = rep / "heldout1024_data"
    hev = {r["policy"]: r for r in csv.DictReader(open(d / "evaluation.csv"))}
    hpr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(d / "paired.csv"))}
    fc, pk = hpr[(chosen, "fc_energy")], hpr[(chosen, "peak_power_1ms")]
    assert int(fc["lifts"]) == 1024 and float(hev[chosen]["success_rate"]) == 1.0
    pace = float(hev[chosen]["lift_time"]) / float(hev["full_speed"]["lift_time"])
    q1024 = _fmt(float(fc["relative"]), float(fc["ci95_low"]), float(fc["ci95_high"]))
    quotes.append(f"| `{chosen}` | {q1024} | {pace:.3f} | 0 | {100 * float(pk['relative']):+.1f} % |")
    hrows = _adv_rows(d / "episodes.csv.gz")
    hv = {q["metric"]: q for q in paired([r for r in hrows if r["policy"] in
                                          ("dagger_v1_friction", chosen)],
                                         "dagger_v1_friction", ("fc_energy", "lift_time"))}
    hvs = (f"{hv['fc_energy']['difference']:+.3f} kJ [{hv['fc_energy']['ci95_low']:+.3f}, "
           f"{hv['fc_energy']['ci95_high']:+.3f}], at "
           f"{hv['lift_time']['difference']:+.3f} s [{hv['lift_time']['ci95_low']:+.3f}, "
           f"{hv['lift_time']['ci95_high']:+.3f}] in lift time").replace("+-", "-")
    assert hv["fc_energy"]["ci95_high"] < 0
    he = {q["metric"]: q for q in paired([r for r in hrows if r["policy"] in (earlier, chosen)],
                                         earlier, ("fc_energy", "lift_time"))}
    assert he["fc_energy"]["ci95_high"] < 0  # measurably below the earlier agent
    quotes.append(f"against `{earlier}`, {he['fc_energy']['difference']:+.3f} kJ "
                  f"[{he['fc_energy']['ci95_low']:+.3f}, {he['fc_energy']['ci95_high']:+.3f}] "
                  f"at {he['lift_time']['difference']:.3f} s longer lifts "
                  f"[{he['lift_time']['ci95_low']:+.3f}, {he['lift_time']['ci95_high']:+.3f}]"
                  .replace("+-", "-"))
    # the earlier agent's first flight on these lifts gave the same figures
    old = {r["policy"]: r for r in csv.DictReader(open(rep / "heldout1024" / "paired.csv"))
           if r["metric"] == "fc_energy"}
    assert old[earlier] == {r["policy"]: r for r in csv.DictReader(open(d / "paired.csv"))
                            if r["metric"] == "fc_energy"}[earlier]
    first = [r for r in hrows if r["episode"] < 256]
    f1 = {q["policy"]: q for q in paired(first, "tuned_v1_friction", ("fc_energy",))}[chosen]
    p256 = (np.mean([r["lift_time"] for r in first if r["policy"] == chosen])
            / np.mean([r["lift_time"] for r in first if r["policy"] == "full_speed"]))
    q256 = f"{100 * f1['relative']:.1f} % [{f1['ci95_low']:+.3f}, {f1['ci95_high']:+.3f}] kJ"
    missed = 10 + 100 * float(fc["relative"])
    share = 100 * -f1["difference"] / 0.551
    quotes += [hvs, f"saves {q256.replace('+-', '-')} at {p256:.3f} x",
               f"that is {share:.0f} % of the improvement teacher's saving there",
               f"{100 * -f1['difference'] / 0.486:.0f} % of the memoryless observing planner's",
               f"missed by {missed:.1f} points"]
    missing = [q for q in quotes if q not in text]
    assert not missing, f"advantage/README.md does not quote its tables: {missing}"
    # the earlier reports' figures it divides by
    own = ROOT / "docs" / "agents_v1" / "friction" / "own_flights"
    teacher = list(csv.DictReader(open(own / "teacher" / "ablation.csv")))
    assert f"{float(teacher[-1]['fc_difference']):.3f}" == "-0.551"
    assert "saves -14.0 % (-0.486 kJ) on the 256 held-out lifts" in " ".join(
        (own / "README.md").read_text().split())


def test_advantage_eleven_rounds_and_the_committed_agent():
    """docs/agents_v1/friction/advantage/README.md from eleven rounds on: the selection rows
    (with the pace's bound) are recomputed from their CSVs, the rule with the margin on the
    pace chooses the committed candidate (and the rule without it the ones the report names),
    the held-out figures on both held-out sets and on all 2048 come from the per-lift tables
    (the agent it chose was committed until the second selection; the committed agent's
    checks are in test_advantage_second_selection_and_the_committed_agent)."""
    import csv

    import numpy as np
    import pytest
    from test_docs import ROOT

    from baselines.evaluate import paired
    from scripts.select_candidate import candidates

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    text = " ".join((rep / "README.md").read_text().split())
    quotes, cands = [], {}
    tables = ("selection_data28", "selection_data28_share", "selection_data28_nets",
              "selection_data28_margin")
    for table in tables:
        ev = {r["policy"]: r for r in csv.DictReader(open(rep / table / "evaluation.csv"))}
        pr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(rep / table / "paired.csv"))}
        # (the pace and its bound: the selection rule's, against full speed's lifts)
        rule_rows = {r["policy"]: r for r in candidates([rep / "selection", rep / table])}
        for p, r in ev.items():
            if p == "tuned_v1_friction" or p in cands:  # (flown again beside the next ones)
                continue
            f, k = pr[(p, "fc_energy")], pr[(p, "peak_power_1ms")]
            pace, bound = rule_rows[p]["pace"], rule_rows[p]["pace_bound"]
            assert pace == pytest.approx(float(r["lift_time"]) / 14.9753, abs=2e-5)
            lost = round(1024 * (1 - float(r["success_rate"])))
            quotes.append(f"| `{p}` | {_fmt(float(f['relative']), float(f['ci95_low']), float(f['ci95_high']))}"
                          f" | {pace:.4f} | {bound:.4f} | {lost} | {100 * float(k['relative']):+.1f} % |")
            cands[p] = (float(f["difference"]), pace, bound, lost, table)
    new = {p: c for p, c in cands.items() if p.startswith("adv16to28")}
    assert len(new) == 15

    def rule(names, key):
        ok = [p for p in names if new[p][key] <= 1.05 and new[p][3] == 0]
        return min(ok, key=lambda p: new[p][0])

    first_two = [p for p in new if new[p][4] in tables[:2]]
    assert rule(first_two, 1) == "adv16to28_mirror_h128_x0375"
    assert rule([p for p in new if new[p][4] in tables[:3]], 1) == "adv16to28_mirror_h128l3_x0375"
    chosen = rule(list(new), 2)
    assert chosen == "adv16to28_mirror_h128l3_x0275"
    rows = _adv_rows(rep / "selection_data28" / "episodes.csv.gz")
    small = {q["metric"]: q for q in paired(
        [r for r in rows if r["policy"] in ("adv16to23_mirror_x025", "adv16to28_mirror_x025")],
        "adv16to23_mirror_x025", ("fc_energy",))}["fc_energy"]
    quotes.append(f"paired, {small['difference']:+.3f} kJ [{small['ci95_low']:+.3f}, "
                  f"{small['ci95_high']:+.3f}]".replace("+-", "-"))
    # the two held-out sets
    sets = {}
    for d in ("heldout1024_data28", "heldout1024_fresh"):
        ev = {r["policy"]: r for r in csv.DictReader(open(rep / d / "evaluation.csv"))}
        pr = {(r["policy"], r["metric"]): r for r in csv.DictReader(open(rep / d / "paired.csv"))}
        assert all(float(r["success_rate"]) == 1.0 for r in ev.values())
        assert {int(r["lifts"]) for r in pr.values()} == {1024}
        sets[d] = (ev, pr, _adv_rows(rep / d / "episodes.csv.gz"))
    (e1, p1, r1), (e2, p2, r2) = sets.values()

    def cells(ev, pr, p):  # a held-out set's F+C and pace columns of the report's table
        f = pr[(p, "fc_energy")]
        return (f" {_fmt(float(f['relative']), float(f['ci95_low']), float(f['ci95_high']))} | "
                f"{float(ev[p]['lift_time']) / float(ev['full_speed']['lift_time']):.3f} |")
    for p in e1:
        if p != "tuned_v1_friction":
            quotes.append(f"| `{p}` |" + cells(e1, p1, p) + (cells(e2, p2, p) if p in e2 else ""))

    def versus(rows, ref):
        v = {q["metric"]: q for q in paired([r for r in rows if r["policy"] in (ref, chosen)], ref,
                                            ("fc_energy", "lift_time"))}
        f, t = v["fc_energy"], v["lift_time"]
        assert f["ci95_high"] < 0
        return (f"{f['difference']:+.3f} kJ [{f['ci95_low']:+.3f}, {f['ci95_high']:+.3f}] at "
                f"{t['difference']:+.3f} s [{t['ci95_low']:+.3f}, {t['ci95_high']:+.3f}] in lift "
                f"time").replace("+-", "-")
    quotes += [versus(r2, "dagger_v1_friction") + " against `dagger_v1_friction`",
               versus(r2, "adv16to23_mirror_x025") + " against the agent it replaces",
               "(on the first set " + versus(r1, "dagger_v1_friction") + " and "
               + versus(r1, "adv16to23_mirror_x025") + ")"]
    fresh = p2[(chosen, "fc_energy")]
    assert float(fresh["relative"]) <= -0.10 and float(fresh["ci95_high"]) < 0
    pace2 = float(e2[chosen]["lift_time"]) / float(e2["full_speed"]["lift_time"])
    assert pace2 <= 1.05
    qfresh = (f"{100 * float(fresh['relative']):.1f} % [{float(fresh['ci95_low']):+.3f}, "
              f"{float(fresh['ci95_high']):+.3f}] kJ").replace("+-", "-")
    quotes.append(f"On the new lifts it saves {qfresh}, the target's 10 % with the interval below "
                  f"zero, at {pace2:.3f} x; on the first set "
                  f"{100 * float(p1[(chosen, 'fc_energy')]['relative']):.1f} %")
    both = r1 + [dict(r, episode=r["episode"] + 1024) for r in r2]
    pooled = {q["policy"]: q for q in paired([r for r in both if r["policy"] in
                                              ("tuned_v1_friction", chosen)],
                                             "tuned_v1_friction", ("fc_energy",))}[chosen]
    assert pooled["lifts"] == 2048
    pace_all = (np.mean([r["lift_time"] for r in both if r["policy"] == chosen])
                / np.mean([r["lift_time"] for r in both if r["policy"] == "full_speed"]))
    short = 10 + 100 * pooled["relative"]
    qpooled = (f"{100 * pooled['relative']:.1f} % [{pooled['ci95_low']:+.3f}, "
               f"{pooled['ci95_high']:+.3f}] kJ at {pace_all:.3f} x, {short:.1f} points short of "
               f"10 %").replace("+-", "-")
    quotes.append(f"on all 2048 held-out lifts together {qpooled}")
    first = [r for r in r1 if r["episode"] < 256]
    f1 = {q["policy"]: q for q in paired(first, "tuned_v1_friction", ("fc_energy",))}[chosen]
    p256 = (np.mean([r["lift_time"] for r in first if r["policy"] == chosen])
            / np.mean([r["lift_time"] for r in first if r["policy"] == "full_speed"]))
    q256 = (f"{100 * f1['relative']:.1f} % [{f1['ci95_low']:+.3f}, {f1['ci95_high']:+.3f}] kJ at "
            f"{p256:.3f} x").replace("+-", "-")
    share_t, share_p = 100 * -f1["difference"] / 0.551, 100 * -f1["difference"] / 0.486
    quotes.append(f"{q256}, that is {share_t:.0f} % of the improvement teacher's saving there and "
                  f"{share_p:.0f} % of the memoryless observing planner's")
    missing = [q for q in quotes if q not in text]
    assert not missing, f"advantage/README.md does not quote its tables: {missing}"


def _vs(rows: list[dict], policy: str, ref: str = "tuned_v1_friction",
        metric: str = "fc_energy") -> dict:
    """``baselines.evaluate.paired``'s row of ``policy`` against ``ref`` in ``metric``."""
    from baselines.evaluate import paired

    return paired([r for r in rows if r["policy"] in (policy, ref)], ref, (metric,))[0]


def _pace(rows: list[dict], policy: str) -> float:
    """``policy``'s mean lift time over full speed's on the same rows."""
    import numpy as np

    return (np.mean([r["lift_time"] for r in rows if r["policy"] == policy])
            / np.mean([r["lift_time"] for r in rows if r["policy"] == "full_speed"]))


def _pooled(sets: list[list[dict]]) -> list[dict]:
    """Per-lift rows of several 1024-lift tables as one table (episodes renumbered)."""
    return [dict(r, episode=r["episode"] + 1024 * k) for k, ep in enumerate(sets) for r in ep]


def _thirteen_round_quotes() -> dict[str, str]:
    """The figures of the advantage report's thirteen-round section, from its per-lift tables
    (the selection lifts, the three held-out sets): the name of each placeholder it once had,
    and the text it must hold there."""
    from test_docs import ROOT

    from scripts.select_candidate import read_episodes

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    m = "adv16to30_mirror_h128l3_"
    agent = "advantage_v1_friction"
    names = {"adv16to28_mirror_h128l3_x0275": agent}

    def rows(table):
        out = read_episodes(rep / table)
        for r in out:
            r["policy"] = names.get(r["policy"], r["policy"])
        return out

    def diff(ep, a, b, metric="fc_energy", unit="kJ"):
        q = _vs(ep, a, b, metric)
        return (f"{q['difference']:+.3f} {unit} [{q['ci95_low']:+.3f}, "
                f"{q['ci95_high']:+.3f}]").replace("+-", "-"), q

    sel = rows("selection_data30")
    out = {"SEED1_FC": diff(sel, m + "s1_x0275", m + "s0_x0275")[0],
           "SEED2_FC": diff(sel, m + "s2_x0275", m + "s0_x0275")[0],
           "SEED1_T": diff(sel, m + "s1_x0275", m + "s0_x0275", "lift_time", "s")[0],
           "ENS275": diff(sel, m + "e3_x0275", m + "s0_x0275")[0],
           "ENS30": diff(sel, m + "e3_x030", m + "s0_x030")[0],
           "DATA_FC": diff(sel, m + "s0_x0275", agent)[0]}
    sets = [rows(t) for t in ("heldout1024_data28", "heldout1024_fresh", "heldout1024_third")]

    def cell(ep, p):
        q = diff(ep, p, "tuned_v1_friction")[1]
        return f"{100 * q['relative']:+.1f} % [{q['ci95_low']:+.3f}, {q['ci95_high']:+.3f}]" \
            .replace("+-", "-")

    pace = _pace
    third = sets[2]
    lines = []
    for p in ("full_speed", "dagger_v1_friction", agent, m + "s0_x030", m + "e3_x0275"):
        old = [cell(ep, p) if any(r["policy"] == p for r in ep) else "" for ep in sets[:2]]
        cells = [f"`{p}`", *old, cell(third, p), f"{pace(third, p):.3f}"]
        lines.append("|" + "".join(f" {c} |" if c else " |" for c in cells))
    out["THIRD_ROWS"] = "\n".join(lines)
    new = diff(third, agent, "tuned_v1_friction")[1]
    out["AGENT_NEW"] = (cell(third, agent).replace("]", "] kJ")
                        + f" at {pace(third, agent):.3f} x")
    out["NEW_PCT"] = f"{100 * new['relative']:.1f} %"
    both = _pooled(sets)
    pooled = diff(both, agent, "tuned_v1_friction")[1]
    assert pooled["lifts"] == 3072
    out["POOLED"] = (f"{100 * pooled['relative']:.1f} % [{pooled['ci95_low']:+.3f}, "
                     f"{pooled['ci95_high']:+.3f}] kJ at {pace(both, agent):.3f} x") \
        .replace("+-", "-")
    vd, vt = (diff(third, agent, "dagger_v1_friction")[0],
              diff(third, agent, "dagger_v1_friction", "lift_time", "s")[0])
    out["VS_DAGGER"] = f"{vd} at {vt} in lift time"
    out["ENS_VS"] = diff(third, m + "e3_x0275", agent)[0]
    out["_pooled"], out["_new"] = pooled, new  # (for the assertions)
    out["_paces"] = (pace(third, agent), pace(both, agent))
    out["_lost"] = sum(not r["success"] for ep in sets for r in ep if r["policy"] == agent)
    out["_ens"] = diff(third, m + "e3_x0275", agent)[1]
    return out


def test_advantage_thirteen_rounds_the_ensemble_and_the_friction_target():
    """The thirteen-round section of docs/agents_v1/friction/advantage/README.md: the fits'
    held-back figures are fit.log's, the selection rows and the rule's choice (the committed
    agent) come from scripts/select_candidate.py on the selection table, the paired and
    held-out figures (the new set, all 3072 lifts) from the per-lift tables; the friction
    target holds for the agent then committed as the protocol judges it."""
    import re

    from test_docs import ROOT

    from scripts.select_candidate import candidates, choose, markdown

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    text = (rep / "README.md").read_text()
    flat = " ".join(text.split())
    sec = text[text.index("## Thirteen rounds"):text.index("## Commands")]
    # the protocol was committed before the results (its text stands first in the section)
    assert sec.index("The protocol, fixed and committed before") < sec.index("**The fits.**")
    # the fits' table rows are fit.log's lines
    log = (rep / "fit.log").read_text()
    block = log[log.index("--seeds 0,1,2 --save runs/adv16to30_mirror_h128l3_e3"):]
    pat = (r"explained ([\d.]+)% \(fitted ([\d.]+)%\), stake kept by its best candidate "
           r"([\d.]+)% \(fitted ([\d.]+)%\)")
    for k in range(3):
        e, ef, s, sf = re.search(rf"seed {k}: held-back lifts \(624, 27279 plans\): " + pat,
                                 block).groups()
        assert (f"| `adv16to30_mirror_h128l3_e3`, seed {k} | 16, 18, 20-30 | "
                f"`dagger_v1_friction` | three of 128, `--mirror` | {e} % ({ef} %) | {s} % "
                f"({sf} %) |") in text
    e, ef, s, sf = re.search(r"the ensemble's " + pat, block).groups()
    assert (f"three of 128, `--mirror`, their mean | {e} % ({ef} %) | {s} % ({sf} %) |" in text)
    assert "an ensemble of 3 fits (seeds [0, 1, 2]) on 2496 lifts" in block
    # the selection table and the rule's choice
    rows = candidates([rep / "selection_data30"])
    assert len(rows) == 10 and markdown(rows) in text
    assert choose(rows)["policy"] == "advantage_v1_friction"
    earlier = {r["policy"]: r for r in candidates([rep / "selection",
                                                   rep / "selection_data28_margin"])}
    again = {k: v for k, v in rows[0].items() if k not in ("policy", "table")}
    assert again == {k: v for k, v in earlier["adv16to28_mirror_h128l3_x0275"].items()
                     if k not in ("policy", "table")}  # (flown again, the same lifts' figures)
    new_only = choose([r for r in rows if r["policy"] != "advantage_v1_friction"])
    assert new_only["policy"] == "adv16to30_mirror_h128l3_s0_x030"
    q = _thirteen_round_quotes()
    assert "SEED1_FC" not in text and "THIRD_ROWS" not in text
    for key in ("SEED1_FC", "SEED2_FC", "SEED1_T", "ENS275", "ENS30", "DATA_FC", "AGENT_NEW", "POOLED",
                "NEW_PCT", "VS_DAGGER", "ENS_VS"):
        assert q[key] in flat, (key, q[key])
    assert f"in lift time seed 1 differs by {q['SEED1_T']}, the one difference" in flat
    assert q["THIRD_ROWS"] in text
    # the target, as the protocol judges it: the new set alone and all 3072 lifts
    pooled, new = q["_pooled"], q["_new"]
    for r in (pooled, new):
        assert r["relative"] <= -0.10 and r["ci95_high"] < 0
    assert max(q["_paces"]) <= 1.05 and q["_lost"] == 0
    rel = [f"{100 * r['ci95_low'] / r['reference_mean']:.1f} % to "
           f"{100 * r['ci95_high'] / r['reference_mean']:.1f} %" for r in (new, pooled)]
    assert f"is {rel[0]} on the new lifts and {rel[1]} on all 3072" in flat
    assert pooled["ci95_high"] / pooled["reference_mean"] > -0.10  # (it straddles 10 %)
    assert q["_ens"]["ci95_high"] < 0  # (the ensemble's saving over the agent, on the new set)


def _second_selection_figures() -> dict:
    """The second selection's figures (docs/agents_v1/friction/advantage/README.md, "A second
    selection, on lifts of its own"), from the per-lift tables: the choice's and the agent
    committed before it (named `advantage_v1_friction` in those tables) on the 2048 new
    held-out lifts, each set's, their paired difference, the choice's peak 1 ms power there,
    the new agent on the first 1024 (and 256) of seeds 10 000 + i."""
    from test_docs import ROOT

    from scripts.select_candidate import read_episodes

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    new, old = "adv16to30_mirror_h128l3_s0_x030", "advantage_v1_friction"

    fc, pace = _vs, _pace
    sets = [read_episodes(rep / t) for t in ("heldout1024_fourth", "heldout1024_fifth")]
    both = _pooled(sets)
    out = {"sets": {p: [(fc(ep, p), pace(ep, p)) for ep in sets] for p in (new, old)},
           "pooled": {p: (fc(both, p), pace(both, p)) for p in (new, old)},
           "versus": (fc(both, new, old), fc(both, new, old, "lift_time")),
           "lost": sum(not r["success"] for r in both if r["policy"] in (new, old)),
           "peak": fc(both, new, metric="peak_power_1ms")}
    first = read_episodes(rep / "heldout1024_data30")
    out["first_1024"] = (fc(first, old), pace(first, old))  # (the new agent, committed)
    h256 = [r for r in first if r["episode"] < 256]
    out["first_256"] = (fc(h256, old), pace(h256, old))
    return out


def test_advantage_second_selection_and_the_committed_agent():
    """The second selection of docs/agents_v1/friction/advantage/README.md: its protocol stands
    before its result, its table and choice come from scripts/select_candidate.py, the choice
    meets the friction target on the 2048 new held-out lifts (so it is the committed agent,
    whose files, record and README say so), and docs/agents.md and README.md quote the same;
    the agent flies the tables' lifts."""
    import csv
    import json

    import pytest
    from test_docs import ROOT, agents_docs_text

    from agents.advantage import AdvantageStudent
    from agents.distill import DistilledPolicy
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set
    from crane_env.io import file_sha256
    from scripts.select_candidate import candidates, choose, markdown, read_episodes

    rep = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
    text = (rep / "README.md").read_text()
    flat = " ".join(text.split())
    sec = text[text.index("### A second selection"):text.index("## Commands")]
    assert sec.index("Its protocol, committed before") < sec.index("**The result.**")
    rows = candidates([rep / "selection_second"])
    assert markdown(rows) in sec
    chosen = "adv16to30_mirror_h128l3_s0_x030"
    assert choose(rows)["policy"] == chosen
    f = _second_selection_figures()
    pq, pp = f["pooled"][chosen]
    # the target on the 2048 new lifts, as the protocol asks
    assert pq["lifts"] == 2048 and pq["relative"] <= -0.10 and pq["ci95_high"] < 0
    assert pp <= 1.05 and f["lost"] == 0

    def cell(q, unit="kJ"):
        return f"{100 * q['relative']:.1f} % [{q['ci95_low']:+.3f}, {q['ci95_high']:+.3f}] {unit}" \
            .replace("+-", "-")
    oq, op = f["pooled"]["advantage_v1_friction"]
    v, vt = f["versus"]
    rel = (f"{100 * pq['ci95_low'] / pq['reference_mean']:.1f} % to "
           f"{100 * pq['ci95_high'] / pq['reference_mean']:.1f} %")
    vs = f"{v['difference']:+.3f} kJ [{v['ci95_low']:+.3f}, {v['ci95_high']:+.3f}]" \
        .replace("+-", "-")
    f1, p1 = f["first_1024"]
    f256, p256 = f["first_256"]
    share_t, share_p = 100 * -f256["difference"] / 0.551, 100 * -f256["difference"] / 0.486
    sets = [f"{100 * q['relative']:.1f} %" for q, _ in f["sets"][chosen]]
    for want in (f"it saves **{cell(pq)} at {pp:.3f} x, no lift lost** ({sets[0]} and {sets[1]} "
                 f"on the two sets alone)",
                 f"The agent it replaces saves {cell(oq)} at {op:.3f} x there",
                 f"Paired, the new agent is {vs} against it, at {vt['difference']:+.3f} s",
                 f"has the interval {rel}, which straddles 10 %",
                 f"it saves {cell(f1)} at {p1:.3f} x",
                 f"On their first 256 it saves {cell(f256)} at {p256:.3f} x, that is "
                 f"{share_t:.0f} % of the improvement teacher's saving there and {share_p:.0f} % "
                 f"of the memoryless observing planner's"):
        assert want in flat, want
    # docs/agents.md and README.md
    agents = agents_docs_text()
    peak = f["peak"]
    for want in (f"saves {cell(pq)} at {pp:.3f} x, no lift lost, on 2048 held-out lifts (seeds "
                 f"13 072 + i and 14 096 + i) flown first after the protocol of its selection was "
                 f"committed; peak 1 ms power {100 * peak['relative']:+.1f} % there",
                 f"F+C, {rel}, straddles the 10 %",
                 f"{100 * oq['relative']:.1f} % on the new 2048; the two are not measurably "
                 f"different there ({vs})",
                 f"met it too: {_thirteen_round_quotes()['POOLED']} on the 3072 held-out lifts",
                 f"({100 * f256['relative']:.1f} % on the table's 256, {share_t:.0f} % of the",
                 f"{100 * f256['relative']:.1f} % | {p256:.3f} |"):
        assert want in agents, want
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"{-100 * pq['relative']:.1f} % at {pp:.3f} x the full-speed time on 2048 held-out "
            f"lifts never flown before, no lift lost (`agents/trained/advantage_v1_friction`)"
            in readme)
    # the committed agent: its files, record and README
    agent = ROOT / "agents" / "trained" / "advantage_v1_friction"
    rec = json.loads((agent / "record.json").read_text())
    assert rec["candidate"].startswith(chosen + " ")
    assert rec["advantage_sha256"] == file_sha256(agent / "advantage.pt")
    assert rec["distilled_sha256"] == file_sha256(agent / "distilled.pt")
    assert rec["heldout"]["fc_relative"] == pytest.approx(pq["relative"], abs=1e-12)
    assert rec["heldout"]["fc_ci95_kJ"] == pytest.approx([pq["ci95_low"], pq["ci95_high"]])
    assert rec["heldout"]["lift_time_over_full_speed"] == pytest.approx(pp)
    assert rec["heldout"]["lifts_lost"] == 0
    assert [s["fc_relative"] for s in rec["heldout_sets"]] == pytest.approx(
        [q["relative"] for q, _ in f["sets"][chosen]])
    assert rec["heldout_earlier"]["fc_relative"] == pytest.approx(f1["relative"])
    assert rec["previous"]["paired_difference_kJ"] == pytest.approx(
        [v["difference"], v["ci95_low"], v["ci95_high"]])
    assert all((ROOT / t).is_file() for t in rec["heldout"]["tables"] + rec["selection"]["tables"])
    pol = AdvantageStudent.load(agent)
    assert [st["scale"] for st in pol.stages] == [0.3]
    model = pol.stages[0]["model"]
    assert "members" not in model and model["training"]["seed"] == 0
    assert model["training"]["rounds"] == [16, 18, *range(20, 31)]
    assert model["training"]["mirror"] is True and model["training"]["lifts"] == 2496
    assert (model["hidden"], model["layers"]) == (128, 3)
    dagger = DistilledPolicy.load(ROOT / rec["student"]["directory"])
    for a, b in ((pol.student.model, dagger.model), (pol.student.model["prior"],
                                                     dagger.model["prior"])):
        assert a["state"].keys() == b["state"].keys()
        assert all((a["state"][k] == b["state"][k]).all() for k in a["state"])
    assert (agent / "base.json").read_bytes() == (ROOT / rec["student"]["directory"]
                                                  / "base.json").read_bytes()
    own = " ".join((agent / "README.md").read_text().split())
    assert (f"{-100 * pq['relative']:.1f} % [{pq['ci95_low']:.3f}, {pq['ci95_high']:.3f} kJ] "
            f"below the best fixed profile (`tuned_v1_friction`), paired, at {pp:.3f} x") in own
    assert f"the saving's interval relative to the profile, {rel}, straddles" in own.lower()
    assert "not measurably different" in own and vs in own
    # the agent's 256-lift table is the first 256 of its 1024 on seeds 10 000 + i
    h256 = {r["policy"]: r for r in csv.DictReader(open(rep / "heldout" / "paired.csv"))
            if r["metric"] == "fc_energy"}["advantage_v1_friction"]
    assert float(h256["difference"]) == pytest.approx(f256["difference"], abs=1e-4)
    # it flies the tables' lifts (the first four of a new set and of seeds 10 000 + i)
    for seed, table, name in ((13072, "heldout1024_fourth", chosen),
                              (10000, "heldout1024_data30", "advantage_v1_friction")):
        got = evaluate(str(agent), get_scenario_set("heldout", 4, seed=seed),
                       env_id="CraneLift-v1", env_kwargs={"reward_preset": "friction"},
                       progress=False)
        want = sorted((r for r in read_episodes(rep / table)
                       if r["policy"] == name and r["episode"] < 4), key=lambda r: r["episode"])
        for w, g in zip(want, got, strict=True):
            assert g["fc_energy"] == pytest.approx(w["fc_energy"], rel=2e-3)  # (the digits)
            assert g["lift_time"] == pytest.approx(w["lift_time"], rel=1e-4)
