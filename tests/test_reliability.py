"""Reliability: loud errors for bad actions, local recovery from numerical faults, flat memory."""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401
from crane_env import Scenario
from crane_env import kernel as K
from crane_env.envs import task_kernel as TK
from crane_env.envs.lift import FAILURES
from crane_env.envs.sb3 import CraneLiftSB3VecEnv
from crane_env.envs.vector import CraneLiftVectorEnv
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("bad, words", [
    (np.array([[np.nan], [0.0]], dtype=np.float32), "nan"),
    (np.array([[np.inf], [0.0]], dtype=np.float32), "inf"),
    (np.zeros((2, 2), dtype=np.float32), "shape"),
    (np.zeros((3, 1), dtype=np.float32), "shape"),
])
def test_vector_and_sb3_reject_bad_actions(bad, words):
    venv = CraneLiftVectorEnv(num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=words):
        venv.step(bad)
    sb3 = CraneLiftSB3VecEnv(num_envs=2)
    sb3.seed(0)
    sb3.reset()
    with pytest.raises(ValueError, match=words):
        sb3.step(bad)


def test_out_of_range_actions_are_clipped_and_counted_in_every_env():
    venv = CraneLiftVectorEnv(num_envs=2)
    venv.reset(seed=0)
    _, _, _, _, info = venv.step(np.array([[3.0], [0.5]], dtype=np.float32))
    assert list(info["action_clipped"]) == [1, 0]
    env = gym.make("CraneLift-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-7.0], dtype=np.float32))
    assert info["action_clipped"] == 1


def _twins():
    """Two identical 3-env vector envs after 5 steps at 0.8, and that action."""
    a = CraneLiftVectorEnv(num_envs=3)
    b = CraneLiftVectorEnv(num_envs=3)
    a.reset(seed=11)
    b.reset(seed=11)
    act = np.full((3, 1), 0.8, dtype=np.float32)
    for _ in range(5):
        a.step(act)
        b.step(act)
    return a, b, act


def test_fault_in_one_sub_env_ends_only_that_episode():
    """A NaN injected into sub-env 1's state ends its episode ('numerical') with a finite
    observation; sub-envs 0 and 2 continue exactly as in an unfaulted twin."""
    a, b, act = _twins()
    a.task.ys[1, L.S_VEL] = np.nan
    oa, ra, ta, tra, ia = a.step(act)
    ob, rb, tb, trb, ib = b.step(act)
    assert np.isfinite(oa).all()
    assert ta[1] and FAILURES[ia["failure"][1]] == "numerical"
    assert not ta[0] and not ta[2]
    np.testing.assert_array_equal(oa[[0, 2]], ob[[0, 2]])
    np.testing.assert_array_equal(ra[[0, 2]], rb[[0, 2]])
    # next step: sub-env 1 auto-resets to a fresh, finite episode; the others still agree
    oa, *_ = a.step(act)
    ob, *_ = b.step(act)
    assert np.isfinite(oa).all()
    np.testing.assert_array_equal(oa[[0, 2]], ob[[0, 2]])
    assert np.isfinite(a.task.ys).all()


def test_ledger_that_stops_closing_ends_only_that_episode():
    """Sub-env 1 is forced to a step above its fidelity's RK4 stability limit (1e-2 s against
    7.1e-3 s; the config check forbids this, so it is injected into the task's buffers). Its
    integration goes wrong while the state is still finite: the episode ends with failure
    'energy_ledger' and a finite observation; sub-envs 0 and 2 are untouched."""
    a, b, act = _twins()
    a.task._fs[1, TK.F_DT] = 0.01
    a.task._fs[1, TK.F_NSUB] = 10  # the control period stays 0.1 s
    for _ in range(10):
        oa, ra, ta, _, ia = a.step(act)
        ob, rb, tb, _, ib = b.step(act)
        assert np.isfinite(oa).all() and np.isfinite(ra).all()
        np.testing.assert_array_equal(oa[[0, 2]], ob[[0, 2]])
        np.testing.assert_array_equal(ra[[0, 2]], rb[[0, 2]])
        if ta[1]:
            break
    assert ta[1] and FAILURES[ia["failure"][1]] == "energy_ledger"
    assert not ta[0] and not ta[2]
    assert np.isfinite(a.task.ys).all()


def test_kernel_reports_a_ledger_that_stops_closing(fast):
    """advance() at the default step: STATUS_OK; above the stability limit: STATUS_LEDGER
    while the state is finite (before it would become non-finite)."""
    sc = Scenario(cargo_mass=28000.0, ship_amplitude=(0.01, 0.01, 0.0))
    p = pack_params(fast, sc)
    statuses = {}
    for h, nsub in ((1e-3, 100), (1e-2, 10)):
        y = initial_state(fast, sc, p)
        work, aux = K.new_work(), np.zeros(L.N_AUX)
        for i in range(40):
            st = K.advance(0.1 * i, y, p, p[L.P_W0], h, nsub, work, aux)
            if st != K.STATUS_OK:
                break
        statuses[h] = st
        if st == K.STATUS_LEDGER:
            assert np.isfinite(y).all()
    assert statuses == {1e-3: K.STATUS_OK, 1e-2: K.STATUS_LEDGER}


def test_short_soak_memory_stays_flat():
    spec = importlib.util.spec_from_file_location("soak", ROOT / "scripts" / "soak.py")
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    samples = soak.soak(steps=40_000, envs=16, reports=8, quiet=True)
    base = samples[1][1]
    assert max(s[1] for s in samples) - base < 8.0  # MB
