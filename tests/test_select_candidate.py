"""scripts/select_candidate.py: the agents' selection rule (the largest F+C saving whose pace
bound lies within the limit, no lift lost) as a command, on the committed selection tables
and on a small table written here."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from scripts import select_candidate

ROOT = Path(__file__).resolve().parent.parent
REP = ROOT / "docs" / "agents_v1" / "friction" / "advantage"
TABLES = [REP / t for t in ("selection", "selection_data28", "selection_data28_share",
                            "selection_data28_nets", "selection_data28_margin")]


def test_the_rule_chooses_the_committed_candidates_of_the_report(capsys):
    assert select_candidate.main([*map(str, TABLES), "--only", "adv16to28"]) == 0
    out = capsys.readouterr().out
    assert "| `adv16to28_mirror_h128l3_x0275` | -11.2 % [-0.431, -0.322] | 1.0456 | 1.0490 | 0 |" in out
    assert out.strip().endswith("adv16to28_mirror_h128l3_x0275 (-11.2 % at 1.0456 x, bound "
                                "1.0490 x)")
    assert select_candidate.main([*map(str, TABLES[:4]), "--only", "adv16to28", "--plain"]) == 0
    assert "chosen (mean pace within 1.05 x" in (out := capsys.readouterr().out)
    assert out.strip().endswith("adv16to28_mirror_h128l3_x0375 (-11.5 % at 1.0496 x, bound "
                                "1.0534 x)")
    rows = select_candidate.candidates(TABLES, only="adv16to28")
    assert len(rows) == 15 and all(r["pace_bound"] > r["pace"] for r in rows)
    # a tighter limit than any candidate's bound: none passes, exit 1
    assert select_candidate.main([*map(str, TABLES), "--only", "adv16to28",
                                  "--limit", "1.04"]) == 1
    assert "no candidate has its pace bound within 1.04 x" in capsys.readouterr().out


def _table(path: Path, rows: list[tuple]) -> Path:
    path.mkdir()
    with open(path / "episodes.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["policy", "episode", "success", "fc_energy", "lift_time", "peak_power_1ms"])
        w.writerows(rows)
    return path


def test_a_lost_lift_or_a_slow_bound_rules_a_candidate_out_and_bad_input_is_named(
        tmp_path, capsys):
    rows = []
    for k in range(4):
        rows += [("tuned_v1_friction", k, "True", 2.0 + 0.1 * k, 15.0, 200.0),
                 ("full_speed", k, "True", 2.2, 14.0 + 0.01 * k, 210.0),
                 ("fast", k, "True", 1.9 + 0.1 * k, 14.2 + 0.01 * k, 220.0),
                 ("best_but_lost", k, str(k != 2), 1.0, 14.2, 220.0),
                 ("best_but_slow", k, "True", 1.2, 14.4 + 0.4 * (k % 2), 220.0)]
    t = _table(tmp_path / "t", rows)
    got = {r["policy"]: r for r in select_candidate.candidates([t])}
    assert set(got) == {"fast", "best_but_lost", "best_but_slow"}
    assert got["best_but_lost"]["lost"] == 1
    assert got["fast"]["pace"] == pytest.approx(14.215 / 14.015)
    assert got["fast"]["fc_relative"] == pytest.approx(-0.1 / 2.15)
    assert got["best_but_slow"]["pace"] < 1.05 < got["best_but_slow"]["pace_bound"]
    assert select_candidate.choose(list(got.values()))["policy"] == "fast"
    assert select_candidate.choose(list(got.values()), plain=True)["policy"] == "best_but_slow"
    for argv, says in (([str(tmp_path / "none")], "has no episodes.csv"),
                       ([str(t), "--reference", "other"], "no table holds 'other'"),
                       ([str(t), "--limit", "0.9"], "--limit must be a finite number of at least 1"),
                       ([str(t), "--z", "-1"], "--z must be finite and non-negative")):
        assert select_candidate.main(argv) == 2
        assert says in capsys.readouterr().err
    other = _table(tmp_path / "u", [r for r in rows if r[1] < 3 or r[0] != "fast"])
    assert select_candidate.main([str(t), str(other)]) == 0  # (fast: from the first table)
    capsys.readouterr()
    assert select_candidate.main([str(other)]) == 2
    assert "the tables must fly the same lifts" in capsys.readouterr().err
