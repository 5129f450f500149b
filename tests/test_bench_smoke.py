"""Smoke test of benchmarks/bench_kernel.py: it runs and returns finite, positive figures.

No timing is asserted (figures depend on the machine); the cold-compile start-up is skipped
(it compiles the kernel in a fresh cache, several seconds).
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_kernel.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_kernel", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_kernel"] = mod  # dataclasses look their module up here
    try:
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.modules.pop("bench_kernel", None)


def _check(figures: dict, where: str = "") -> None:
    """Every number finite; errors and differences >= 0, everything else > 0."""
    for key, value in figures.items():
        name = f"{where}.{key}" if where else key
        if isinstance(value, dict):
            _check(value, name)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            assert math.isfinite(value), name
            if key.startswith(("err", "jit_vs", "closure")):
                assert value >= 0.0, name
            else:
                assert value > 0.0, name


def test_functions_tiny(bench):
    fast = bench.make_case("fast")
    full = bench.make_case("full", hoist_time=0.2)
    for case in (fast, full):
        assert bench.bench_rhs(case, n=500, repeats=1) > 0.0
        assert bench.bench_step(case, nsteps=50, repeats=1) > 0.0
        assert bench.bench_throughput(case, t_sim=20 * case.h, repeats=1) > 0.0
    _check(bench.bench_solve_ivp(fast, t_span=0.02, repeats=1))
    _check(bench.bench_nojit(fast, nsteps=3, repeats=1))
    fd = bench.fidelity(bench.fast_config(), t_end=18.0)
    _check(fd)
    info = bench.machine_info(fast)
    assert info["cores"] >= 1 and info["numba"]


def test_main_quick(bench, capsys):
    res = bench.main(["--quick", "--no-cold", "--repeats", "1"])
    out = capsys.readouterr().out
    for label in ("machine:", "1. RHS", "2. RK4", "3. simulated", "4. cached", "5. vs solve_ivp",
                  "NUMBA_DISABLE_JIT", "6. fidelity"):
        assert label in out
    assert "MET" in out or "MISSED" in out
    figures = {k: v for k, v in res.items() if k not in ("machine", "quick", "repeats")}
    _check(figures)
    assert set(res["rhs_ns"]) == {"full", "fast"}


def test_bench_v1_and_planner_scripts_run():
    """benchmarks/bench_v1.py and bench_planner.py run to the end and print their figures."""
    import subprocess

    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, str(root / "benchmarks" / "bench_v1.py"), "--steps",
                          "60", "--rounds", "1"], capture_output=True, text=True, check=True,
                         cwd=root).stdout
    assert "single env" in out and "ms per frame" in out
    out = subprocess.run([sys.executable, str(root / "benchmarks" / "bench_planner.py"), "--n",
                          "1"], capture_output=True, text=True, check=True, cwd=root).stdout
    assert "rollout env steps/s" in out
