"""Packaging: the wheel carries its data files, a non-editable install works, the layers do not
import each other in a cycle, ``crane-env --version``."""

import ast
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _build_wheel(dest: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps",
                    "--no-build-isolation", "-q", "-w", str(dest)], check=True,
                   capture_output=True, text=True)
    (wheel,) = dest.glob("crane_env-*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    return _build_wheel(tmp_path_factory.mktemp("wheel"))


def test_wheel_contains_configs_tuned_json_and_trained_agents(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {"crane_env/configs/paper.yaml", "crane_env/configs/sts.yaml",
                "crane_env/configs/agents/ppo.yaml", "crane_env/configs/agents/sac.yaml",
                "crane_env/configs/agents/td3.yaml", "baselines/tuned.json",
                "baselines/tuned_v1.json", "baselines/load_estimator.npz"}
    for algo in ("ppo", "sac"):
        expected |= {f"agents/trained/{algo}/{f}" for f in
                     ("model.zip", "vecnormalize.pkl", "config.yaml", "expected.json")}
    assert expected <= names, sorted(expected - names)
    # every committed file of the data directories is in the wheel
    shipped = {str(p.relative_to(ROOT)) for d in ("crane_env/configs", "agents/trained")
               for p in (ROOT / d).rglob("*") if p.is_file()}
    assert shipped <= names, sorted(shipped - names)
    entry = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("entry_points.txt")))
    assert b"crane-env = crane_env.cli:main" in entry
    # saved agents reach baselines.base.as_policy through this entry point, not an import
    assert b"[crane_env.policy_loaders]" in entry
    assert b"sb3 = agents.policy:load_saved_agent" in entry


def test_config_dir_is_inside_the_package():
    from agents import CONFIG_DIR as AGENT_CONFIGS
    from crane_env.config import CONFIG_DIR

    pkg = ROOT / "crane_env"
    assert CONFIG_DIR.resolve().is_relative_to(pkg)
    assert (CONFIG_DIR / "paper.yaml").is_file() and (CONFIG_DIR / "sts.yaml").is_file()
    assert AGENT_CONFIGS.resolve().is_relative_to(pkg) and (AGENT_CONFIGS / "ppo.yaml").is_file()
    # the repository's top-level configs/ is the same directory
    assert (ROOT / "configs").resolve() == CONFIG_DIR.resolve()


def test_version_flag():
    from crane_env import __version__
    from crane_env.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    out = subprocess.run([sys.executable, "-m", "crane_env.cli", "--version"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == f"crane-env {__version__}"


def _imports(path: Path) -> set[str]:
    mods: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods.add(node.module)
    return mods


def test_baselines_never_import_agents():
    for f in (ROOT / "baselines").glob("*.py"):
        bad = {m for m in _imports(f) if m == "agents" or m.startswith("agents.")}
        assert not bad, f"{f.name} imports {sorted(bad)}"
    code = ("import sys, baselines, baselines.base, baselines.profiles, baselines.evaluate, "
            "baselines.tuning, baselines.cli, baselines.demo\n"
            "assert not [m for m in sys.modules if m.split('.')[0] == 'agents'], "
            "sorted(m for m in sys.modules if m.startswith('agents'))")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_saved_agent_resolves_through_the_agents_side():
    pytest.importorskip("stable_baselines3")
    import agents.policy
    from baselines.base import HoistPolicy, as_policy

    pol = as_policy(str(ROOT / "agents" / "trained" / "ppo"))
    assert isinstance(pol, agents.policy.SB3Policy) and isinstance(pol, HoistPolicy)


@pytest.mark.slow
def test_non_editable_install_runs_demo_and_loads_profiles(tmp_path):
    """Install the wheel (no editable finder) into a fresh venv; its dependencies come from
    this environment's site-packages on PYTHONPATH (which does not process .pth files, so the
    development checkout's editable finder stays out)."""
    wheel = _build_wheel(tmp_path / "dist")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    vpy = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(vpy), "install", "--no-deps",
                    "-q", str(wheel)], check=True)
    run_dir = tmp_path / "elsewhere"
    run_dir.mkdir()
    env = {**os.environ, "PYTHONPATH": sysconfig.get_paths()["purelib"], "MPLBACKEND": "Agg"}
    env.pop("PYTHONSAFEPATH", None)
    code = (f"VENV = {str(venv)!r}\n"
            "import crane_env, gymnasium, agents, baselines.profiles as bp\n"
            "assert 'site-packages' in crane_env.__file__, crane_env.__file__\n"
            "assert str(crane_env.__file__).startswith(VENV), crane_env.__file__\n"
            "for n in ('paper', 'sts'): crane_env.load_config(n)\n"
            "env = gymnasium.make('CraneLift-v0'); env.reset(seed=0)\n"
            "bp.make_baseline('tuned'); from baselines.base import as_policy; as_policy('tuned_v1_friction')\n"
            "env = gymnasium.make('CraneLift-v1'); env.reset(seed=0)\n"
            "assert (agents.TRAINED_DIR / 'ppo' / 'model.zip').is_file()\n"
            "assert (agents.CONFIG_DIR / 'ppo.yaml').is_file()\n")
    subprocess.run([str(vpy), "-c", code], cwd=run_dir, env=env, check=True)
    res = subprocess.run([str(venv / "bin" / "crane-env"), "demo", "--out", str(tmp_path / "o")],
                         cwd=run_dir, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert (tmp_path / "o" / "lift.rrd").is_file()


def test_a_distilled_student_loads_by_path_without_importing_agents_first():
    """baselines.base.as_policy reads a saved student in a fresh interpreter: the entry
    point's package registers the loader that reads it while it is imported."""
    root = Path(__file__).resolve().parent.parent
    student = root / "docs" / "agents_v1" / "friction" / "dagger_liftoff" / "student"
    code = ("from baselines.base import as_policy; "
            f"p = as_policy({str(student)!r}); print(type(p).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "DistilledPolicy"
