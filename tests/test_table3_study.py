"""scripts/table3_study.py (issue 13, item 6): the study runs on a tiny grid, refuses to
overwrite, and its report is internally consistent; so is the published report in
docs/reproduction/table3_study.

Consistency means: every derived CSV column is recomputed from the CSV's own base columns
(powers from energies and times, row errors from the means and the paper's values, the
worst-row error as the largest row error, ratios from the means), and every number the
Markdown tables show is the CSV's, rounded."""

from __future__ import annotations

import csv
import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
PUBLISHED = ROOT / "docs" / "reproduction" / "table3_study"


def _module():
    spec = importlib.util.spec_from_file_location("table3_study",
                                                  ROOT / "scripts" / "table3_study.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("table3_study", mod)  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


S = _module()


def _csv(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _tables(text: str) -> list[list[list[str]]]:
    """Markdown tables as lists of rows of cells (header first, the --- line dropped)."""
    out, cur = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(re.fullmatch(r"-+", c) for c in cells):
                cur.append(cells)
        elif cur:
            out.append(cur)
            cur = []
    return out


def _table(text: str, first: str, has: str) -> list[list[str]]:
    t = [t for t in _tables(text) if t[0][0] == first and has in t[0]]
    assert t, f"no table starting {first!r} with a column {has!r}"
    return t


def _shown(cell: str, value: float) -> bool:
    """A Markdown cell shows ``value`` rounded to its own decimals ('inf' for infinity)."""
    if math.isinf(value):
        return cell == "inf"
    dec = len(cell.split(".")[1]) if "." in cell else 0
    return abs(float(cell) - value) <= 0.5 * 10 ** -dec + 1e-9


def _f(x: str) -> float:
    return float(x)


def check_report(out: Path) -> None:
    text = (out / S.REPORT).read_text(encoding="utf-8")
    lifts = _csv(out / "stated_model.csv")
    cells = _csv(out / "cells.csv")
    paper = S.PAPER
    rows = [(m, g) for m, g, _ in S.PAPER_TABLE3]

    # --- stated_model.csv: each power is its energy over its time
    for r in lifts:
        for d, e, t in (("hold", "hold_energy_J", "hold_time_s"),
                        ("run", "run_energy_J", "run_time_s"),
                        ("contact", "run_energy_J", "contact_time_s")):
            expect = _f(r[e]) / _f(r[t]) if _f(r[t]) > 0 else 0.0
            assert math.isclose(_f(r[f"P_{d}_W"]), expect, rel_tol=1e-12, abs_tol=1e-9), (r, d)
        assert _f(r["contact_time_s"]) <= _f(r["run_time_s"]) + 1e-9
        assert _f(r["run_energy_J"]) >= _f(r["hold_energy_J"]) - 1e-6

    # --- section 1 tables: the Markdown shows the CSV's phase statistics
    per = {}
    for reeving in S.STATED:
        for i, (m, g) in enumerate(rows):
            sel = [r for r in lifts if r["reeving"] == reeving and _f(r["mass_kg"]) == m
                   and _f(r["gap_m"]) == g]
            assert sel, (reeving, m, g)
            per[reeving, i] = {d: np.array([_f(r[f"P_{d}_W"]) for r in sel]) / 1e3
                               for d in S.DEFINITIONS}
    defs = _table(text, "row", "time in contact (% of run)")
    assert len(defs) == len(S.STATED)
    for reeving, t in zip(S.STATED, defs, strict=True):
        assert len(t) == 7
        for i, line in enumerate(t[1:]):
            assert line[0] == S.ROW_LABELS[i] and _shown(line[1], paper[i])
            for k, d in enumerate(S.DEFINITIONS):
                v = per[reeving, i][d]
                m = re.fullmatch(r"(\S+) \((\S+)\) \[(\S+)-(\S+)\]", line[2 + k])
                assert m, line[2 + k]
                for s, x in zip(m.groups(), (v.mean(), v.std(), v.min(), v.max()), strict=True):
                    assert _shown(s, x), (reeving, i, d, s, x)
    ratios = _table(text, "row", "independent, hold")[0]
    for i, line in enumerate(ratios[1:]):
        for k, (reeving, d) in enumerate((r, d) for r in S.STATED for d in S.DEFINITIONS):
            assert _shown(line[1 + k], per[reeving, i][d].mean() / paper[i])
    trends = _table(text, "ratio", "mass scaling")[0]
    pt = S.trend_ratios(paper)
    for line, key in zip(trends[1:], S.TREND_TEXT, strict=True):
        assert line[0] == S.TREND_TEXT[key] and _shown(line[1], pt[key])
        for k, reeving in enumerate(S.STATED):
            means = np.array([per[reeving, i]["hold"].mean() for i in range(6)])
            got = S.trend_ratios(means)[key]
            assert line[3 + k] == "-" if math.isnan(got) else _shown(line[3 + k], got)

    # --- cells.csv: derived columns from the base columns
    assert cells
    for c in cells:
        means = np.array([_f(c[f"mean_{i + 1}"]) for i in range(6)])
        le = [_f(c[f"log_err_{i + 1}"]) for i in range(6)]
        with np.errstate(divide="ignore"):
            expect = np.abs(np.log(means / paper))
        assert all(a == b or math.isclose(a, b, rel_tol=1e-12)
                   for a, b in zip(le, expect, strict=True)), (le, expect)
        assert _f(c["worst_log_err"]) == max(le)
        assert math.isclose(_f(c["worst_rel_err"]), float(np.max(np.abs(means / paper - 1))),
                            rel_tol=1e-12)
        assert _f(c["worst_mass_log_err"]) == max(le[:4])
        assert _f(c["worst_gap_log_err"]) == max(le[3:])
        for key, got in S.trend_ratios(means).items():
            val = _f(c[key])
            assert (math.isnan(val) and math.isnan(got)) or math.isclose(val, got, rel_tol=1e-12)
        spreader = _f(c["spreader"])
        assert math.isclose(_f(c["bound_P8/P24"]), (8000 + spreader) / (24000 + spreader))
        assert int(c["rise"]) == int(means[3] < means[4] < means[5])

    # --- the best-cells tables show CSV rows, and the best is the CSV's minimum
    key = {(c["layout"], c["reeving"], f"{_f(c['amplitude']) * 1e3:g}", f"{_f(c['com']):g}",
            f"{_f(c['modulus']) / 1e9:g}", f"{_f(c['spreader']):g}"): c for c in cells}
    best_tables = _table(text, "fall layout", "worst-row error")
    assert len(best_tables) == 2
    for t in best_tables:
        h = t[0]
        for line in t[1:]:
            c = key[tuple(line[:6])]
            for i in range(6):
                assert _shown(line[6 + i], _f(c[f"mean_{i + 1}"]))
            assert _shown(line[h.index("worst-row error")], _f(c["worst_log_err"]))
            assert _shown(line[h.index("P8/P24")], _f(c["P8/P24"])) or \
                line[h.index("P8/P24")] == "-"
    top = best_tables[0]
    worst = [_f(c["worst_log_err"]) for c in cells]
    assert _shown(top[1][top[0].index("worst-row error")], min(worst))
    shown = [float("inf") if x == "inf" else float(x)
             for x in (line[top[0].index("worst-row error")] for line in top[1:])]
    assert shown == sorted(shown) and len(top) - 1 == min(10, len(cells))
    m = re.search(r"Best achievable worst-row error: \*\*(\S+)\*\*", text)
    assert m and _shown(m.group(1), min(worst))
    assert "This is a study, not a fit." in text


def test_tiny_study_writes_a_consistent_report_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["--out", str(out), "--grid", "tiny", "--phases", "1", "--baseline-phases", "2",
            "--t-end", "2.5", "--workers", "1"]
    assert S.main(args) == 0
    for name in ("table3_study.md", "stated_model.csv", "cells.csv", "mechanism.csv"):
        assert (out / name).stat().st_size > 0
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left
    check_report(out)
    before = (out / S.REPORT).read_text()
    assert S.main(args) == 2 and "--force" in capsys.readouterr().err
    assert (out / S.REPORT).read_text() == before
    assert S.main(["--out", str(tmp_path / "x"), "--phases", "3"]) == 2  # 3 does not divide 8


def test_mass_bound_and_error_measures():
    assert math.isclose(S.mass_bound(8000, 24000, 300), 8300 / 24300)
    assert S.log_errors(S.PAPER).max() == 0.0
    e = S.log_errors(S.PAPER * np.array([2, 0.5, 1, 1, 1, 1]))
    assert np.allclose(e[:2], math.log(2)) and e[2:].max() == 0
    assert math.isinf(S.log_errors(np.zeros(6)).max())
    err, c = S.shape_error(S.PAPER * 3.0)
    assert err < 1e-12 and math.isclose(c, 1 / 3)


@pytest.mark.skipif(not (PUBLISHED / S.REPORT).exists(), reason="report not published")
def test_published_table3_study_is_consistent():
    check_report(PUBLISHED)
    text = (PUBLISHED / S.REPORT).read_text(encoding="utf-8")
    assert "grid `full`" in text
    assert len(_csv(PUBLISHED / "cells.csv")) == len(S.full_grid())
