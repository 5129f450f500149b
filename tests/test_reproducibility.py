"""Reproducibility: per seed, across processes, after pickling and against a golden rollout."""

import copy
import importlib.util
import pickle
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("regenerate_golden",
                                              ROOT / "scripts" / "regenerate_golden.py")
golden = importlib.util.module_from_spec(spec)
spec.loader.exec_module(golden)


def test_golden_rollout_matches():
    """Written by scripts/regenerate_golden.py; float32 observations, float64 energies."""
    ref = np.load(golden.GOLDEN)
    now = golden.rollout(int(ref["seed"]))
    assert len(now["reward"]) == len(ref["reward"])
    np.testing.assert_allclose(now["obs"], ref["obs"], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(now["reward"], ref["reward"], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(now["friction"], ref["friction"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(now["motor"], ref["motor"], rtol=1e-9)


def test_golden_anti_test_other_seed_differs():
    ref = np.load(golden.GOLDEN)
    other = golden.rollout(int(ref["seed"]) + 1, steps=30)
    n = len(other["reward"])
    assert not np.allclose(other["obs"][:n], ref["obs"][:n], rtol=1e-3, atol=1e-4)


def _digest(seed: int) -> str:
    data = golden.rollout(seed, steps=40)
    return np.concatenate([data["obs"].ravel(), data["reward"]]).tobytes().hex()[:4000]


def test_identical_across_processes():
    code = (f"import sys, importlib.util; sys.path.insert(0, {str(ROOT)!r}); "
            f"spec = importlib.util.spec_from_file_location('t', {str(Path(__file__))!r}); "
            "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m); "
            "print(m._digest(7))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == _digest(7)


@pytest.mark.parametrize("clone", [pickle.loads, copy.deepcopy])
def test_pickled_or_copied_env_continues_identically(clone):
    env = gym.make("CraneLift-v0")
    env.reset(seed=3)
    for _ in range(20):
        env.step(np.array([1.0], dtype=np.float32))
    twin = clone(pickle.dumps(env)) if clone is pickle.loads else clone(env)
    for _ in range(30):
        a = np.array([0.6], dtype=np.float32)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = twin.step(a)
        assert np.array_equal(o1, o2) and r1 == r2
    # the twin's random stream is a copy too: the next scenario draws agree
    o1, _ = env.reset()
    o2, _ = twin.reset()
    assert np.array_equal(o1, o2)
