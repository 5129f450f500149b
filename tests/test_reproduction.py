"""`crane-env reproduce` on a reduced grid writes its figures and a report with numbers."""

import crane_env
from crane_env.cli import main
from crane_env.reproduction import PAPER_TABLE3, TABLE3_STUDY_PARAGRAPH


def test_reproduce_quick_writes_figures_and_report(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--quick"]) == 0
    for n in (9, 10, 11, 12, 13):
        png = list(tmp_path.glob(f"fig{n:02d}_*.png"))
        assert len(png) == 1 and png[0].stat().st_size > 10_000
    text = (tmp_path / "reproduction.md").read_text()
    assert "220" in text and "Table 3" in text
    assert TABLE3_STUDY_PARAGRAPH in text  # the link to the Table 3 study survives regeneration
    for mass, gap, paper in PAPER_TABLE3[::2]:
        assert f"| {mass / 1e3:.0f} | {gap * 1e3:.0f} | {paper:.3f} |" in text


def test_demo_prints_table3s_case_with_its_spread():
    """Like with like (issue 13, item 5): the demo's friction figure is Table 3's 28 t / 10 mm
    case (ship along X only, averaged over the ship phases), the value the report tabulates,
    not the 28 t reference lift's X+Y motion at one phase."""
    from crane_env.reproduction import PAPER_TABLE3, headline, summary_lines, table3

    cfg = crane_env.load_config("paper")
    h = headline(cfg)
    row = next(r for r in PAPER_TABLE3 if r[0] == 28000.0 and r[1] == 0.010)
    mean, std = table3(cfg, rows=[row])[0].ours_kw["independent"]
    assert h["table3_28t"][:2] == (mean, std)
    assert h["table3_28t"][2] <= mean <= h["table3_28t"][3]
    text = "\n".join(summary_lines(h))
    assert f"{mean:7.3f} kW" in text and f"sd {std:.3f} kW" in text and "along X" in text
    assert f"{h['friction_28t'] / 1e3:7.3f} kW" not in text  # the X+Y single-phase figure
