"""Every script under scripts/ with a ``main(argv)`` answers ``--help`` (argparse formats the
help text with ``%``: a literal percent sign in a help string breaks it, as it once did in
planner_ablation's list of variants)."""

import importlib
from pathlib import Path

import pytest

SCRIPTS = sorted(p.stem for p in (Path(__file__).resolve().parent.parent / "scripts").glob("*.py")
                 if "def main(argv" in p.read_text())


def test_there_are_scripts_to_check():
    assert {"dagger_planner", "planner_ablation", "v1_report"} <= set(SCRIPTS)


@pytest.mark.parametrize("name", SCRIPTS)
def test_script_help(name, capsys):
    mod = importlib.import_module(f"scripts.{name}")
    with pytest.raises(SystemExit) as exc:
        mod.main(["--help"])
    assert exc.value.code == 0
    assert "usage:" in capsys.readouterr().out
