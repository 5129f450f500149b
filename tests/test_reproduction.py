"""`crane-env reproduce` on a reduced grid writes its figures and a report with numbers."""

from crane_env.cli import main
from crane_env.reproduction import PAPER_TABLE3


def test_reproduce_quick_writes_figures_and_report(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--quick"]) == 0
    for n in (9, 10, 11, 12, 13):
        png = list(tmp_path.glob(f"fig{n:02d}_*.png"))
        assert len(png) == 1 and png[0].stat().st_size > 10_000
    text = (tmp_path / "reproduction.md").read_text()
    assert "220" in text and "Table 3" in text
    for mass, gap, paper in PAPER_TABLE3[::2]:
        assert f"| {mass / 1e3:.0f} | {gap * 1e3:.0f} | {paper:.3f} |" in text
