"""The fast paths give the same results as the implementations they replaced.

* the numba task kernel (crane_env/envs/task_kernel.py) against the numpy reference step of
  LiftTask (``_reference = True``): observations, rewards, reward terms, termination, failure,
  counters and every ``info`` value, over random actions with resets, both fidelities and the
  serial and parallel kernels;
* the kernel's right-hand side with the hold's motion evaluated once for RK4 stages 2 and 3
  and without reference counting: bit-identical to the plain four-call RK4 of the original
  formula (recomputed here in Python from ``rhs``).
"""

from __future__ import annotations

import numpy as np
import pytest

from crane_env import kernel as K
from crane_env.envs.distribution import DEFAULT_DISTRIBUTION
from crane_env.envs.lift import F_NUMERICAL, FAILURES, INFO_KEYS, LiftTask
from crane_env.kernel import layout as L
from crane_env.kernel.integrator import latch_memory
from crane_env.packing import initial_state, pack_params
from crane_env.scenario import Scenario


def _pair(n, fidelity, parallel=False, _substeps=None, **kw):
    fast = LiftTask(n, fidelity=fidelity, parallel=parallel, **kw)
    ref = LiftTask(n, fidelity=fidelity, parallel=parallel, **kw)
    ref._reference = True
    if _substeps is not None:  # a step the constructor refuses (above the stability limit)
        for task in (fast, ref):
            task.substeps = _substeps
            task.dt = task._period = task.control_period / _substeps
            task._sync_constants()
    return fast, ref


@pytest.mark.parametrize(("fidelity", "steps", "parallel"),
                         [("fast", 200, False), ("fast", 40, True), ("full", 8, False)])
def test_task_kernel_matches_numpy_reference(fidelity, steps, parallel):
    n = 4
    fast, ref = _pair(n, fidelity, parallel)
    rng = np.random.default_rng(7)
    scs = [DEFAULT_DISTRIBUTION.sample(rng) for _ in range(n)]
    fast.reset(np.arange(n), scs)
    ref.reset(np.arange(n), scs)
    ended = 0
    for _ in range(steps):
        act = np.clip(rng.uniform(0.4, 1.6, n), -1.0, 1.0)  # mostly full hoisting
        da = fast.step(act)
        db = ref.step(act)
        assert np.array_equal(da, db)
        assert np.array_equal(fast.ys, ref.ys) and np.array_equal(fast.aux, ref.aux)
        # the corner geometry: numpy's matmul may round differently from the kernel's
        # explicit sums (~1 ulp of a float64); the float32 observation absorbs it
        np.testing.assert_array_max_ulp(fast.obs, ref.obs, maxulp=1)
        assert np.array_equal(fast.reward, ref.reward)
        for k in fast.terms:
            assert np.array_equal(fast.terms[k], ref.terms[k]), k
        for a, b in zip(fast.info_list(), ref.info_list(), strict=True):
            assert tuple(a) == INFO_KEYS and tuple(b) == INFO_KEYS
            for key in INFO_KEYS:
                assert type(a[key]) is type(b[key]), key
                if key == "clearance":
                    assert a[key] == pytest.approx(b[key], rel=0, abs=1e-12)
                elif isinstance(a[key], np.ndarray):  # a scenario's vector field
                    assert np.array_equal(a[key], b[key]), key
                else:
                    assert a[key] == b[key], key
        cols_a, cols_b = fast.info_columns(), ref.info_columns()
        assert list(cols_a) == list(cols_b) == list(INFO_KEYS)
        for key in INFO_KEYS:
            assert cols_a[key].dtype == cols_b[key].dtype, key
        if da.any():
            rows = np.flatnonzero(da)
            ended += len(rows)
            new = [DEFAULT_DISTRIBUTION.sample(rng) for _ in rows]
            fast.reset(rows, new)
            ref.reset(rows, new)
            assert np.array_equal(fast.obs, ref.obs) or np.testing.assert_array_max_ulp(
                fast.obs, ref.obs, maxulp=1) is None
    if fidelity == "fast" and not parallel:
        assert ended > 0  # the comparison covered episode ends and resets


def test_task_kernel_matches_reference_on_failures():
    # numerical or ledger failure (0.1 s RK4 step), contact-force failure, NaN parameter
    for kw, sc in (({"_substeps": 1}, Scenario(cargo_mass=30000.0)),
                   ({"max_contact_force": 1.0},
                    Scenario(cargo_mass=3000.0, com_offset=(0.15, 0.05, 0.0),
                             ship_amplitude=(0.02, 0.02, 0.0)))):
        fast, ref = _pair(1, "fast", **kw)
        fast.reset([0], [sc])
        ref.reset([0], [sc])
        for _ in range(60):
            da, db = fast.step(np.ones(1)), ref.step(np.ones(1))
            assert np.array_equal(da, db) and np.array_equal(fast.reward, ref.reward)
            assert fast.info_list()[0]["failure"] == ref.info_list()[0]["failure"]
            np.testing.assert_array_max_ulp(fast.obs, ref.obs, maxulp=1)
            if da[0]:
                assert FAILURES[fast.info_list()[0]["failure"]] in ("numerical", "energy_ledger",
                                                                    "contact_force")
                break
        else:
            pytest.fail("no failure")
    fast, ref = _pair(1, "fast")
    sc = Scenario(cargo_mass=20000.0)
    fast.reset([0], [sc])
    ref.reset([0], [sc])
    fast.ps[0, L.P_MASS] = ref.ps[0, L.P_MASS] = np.nan
    assert fast.step(np.ones(1))[0] and ref.step(np.ones(1))[0]
    assert np.array_equal(fast.obs, ref.obs) and np.isfinite(fast.obs).all()
    assert fast.info_row(0)["failure"] == ref.info_row(0)["failure"] == F_NUMERICAL


def _rk4_plain(t, y, p, w, h, n):
    """Classical RK4 with four full right-hand-side calls per step (the original stages)."""
    dy = [np.zeros(L.N_STATE) for _ in range(4)]
    aux = np.zeros(L.N_AUX)
    for s in range(n):
        ts = t + s * h
        hh = 0.5 * h
        K.evaluate(ts, y, p, w, dy[0], aux)
        latch_memory(y, aux)  # the contact memory, before the stages (as the kernel's step)
        K.evaluate(ts + hh, y + hh * dy[0], p, w, dy[1], aux)
        K.evaluate(ts + hh, y + hh * dy[1], p, w, dy[2], aux)
        K.evaluate(ts + h, y + h * dy[2], p, w, dy[3], aux)
        h6 = h / 6.0
        y = y + h6 * (dy[0] + 2.0 * dy[1] + 2.0 * dy[2] + dy[3])
    return y


@pytest.mark.parametrize("ship_z", [0.0, 0.01])
def test_rk4_step_bit_identical_to_plain_stages(fast_cfg_and_full, ship_z):
    """Without sheave inertia the step is classical RK4, bit for bit."""
    cfg = fast_cfg_and_full[0]
    sc = Scenario(cargo_mass=25000.0, ship_amplitude=(0.02, 0.01, ship_z))
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    h = 1e-3
    t0 = 0.37
    y1 = y.copy()
    work, aux = K.new_work(), np.zeros(L.N_AUX)
    for s in range(40):  # rk4_step itself (advance may subdivide a step in an impact)
        K.rk4_step(t0 + s * h, y1, p, p[L.P_W0], h, work, aux)
    y2 = _rk4_plain(t0, y.copy(), p, p[L.P_W0], h, 40)
    assert np.array_equal(y1, y2)


def _etd_plain(t, y, p, w, h, n):
    """ETDRK4 (Cox & Matthews) with dense matrix functions of L from numpy's eigh: an
    independent implementation of the kernel's step with sheave inertia."""
    from crane_env.numerics import _matfun, _phi, stiff_part

    def nl(tt, x, lm, aux=None):
        out = np.zeros(L.N_STATE)
        K.evaluate(tt, x, p, w, out, np.zeros(L.N_AUX) if aux is None else aux)
        return out - lm @ x

    for s in range(n):
        ts = t + s * h
        lm = np.zeros((L.N_STATE, L.N_STATE))
        lm[:L.N_DYN, :L.N_DYN] = stiff_part(y, p)
        lam, vec = np.linalg.eigh(lm)
        e2 = _matfun(lam, vec, lambda x: np.exp(0.5 * h * x))
        q2 = _matfun(lam, vec, lambda x: 0.5 * h * _phi(1, 0.5 * h * x))
        f1 = _matfun(lam, vec, lambda x: h * (_phi(1, h * x) - 3 * _phi(2, h * x)
                                              + 4 * _phi(3, h * x)))
        f2 = _matfun(lam, vec, lambda x: 2 * h * (_phi(2, h * x) - 2 * _phi(3, h * x)))
        f3 = _matfun(lam, vec, lambda x: h * (4 * _phi(3, h * x) - _phi(2, h * x)))
        e = e2 @ e2
        aux = np.zeros(L.N_AUX)
        nu = nl(ts, y, lm, aux)
        latch_memory(y, aux)  # the contact memory, before the stages (as the kernel's step)
        a = e2 @ y + q2 @ nu
        na = nl(ts + 0.5 * h, a, lm)
        b = e2 @ y + q2 @ na
        nb = nl(ts + 0.5 * h, b, lm)
        c = e2 @ a + q2 @ (2 * nb - nu)
        nc = nl(ts + h, c, lm)
        y = e @ y + f1 @ nu + f2 @ (na + nb) + f3 @ nc
    return y


@pytest.mark.parametrize("ship_z", [0.0, 0.01])
def test_exponential_step_matches_a_dense_etdrk4(fast_cfg_and_full, ship_z):
    """With sheave inertia, rk4_step is ETDRK4 on the inter-sheave damping: the kernel's
    closed-form spectral weights agree with dense matrix functions, and the split is the one
    numerics.stiff_part describes (taut segments, two overdamped modes per rope)."""
    from crane_env.numerics import hoisting_state, stiff_part

    cfg = fast_cfg_and_full[1]
    sc = Scenario(cargo_mass=25000.0, ship_amplitude=(0.02, 0.01, ship_z))
    y, p, t0 = hoisting_state(cfg, sc, t_probe=0.8)
    lam = np.linalg.eigvalsh(stiff_part(y, p))
    assert (lam < -5e3).sum() == 4  # -1e4 and -3e4 1/s on each rope: every segment taut
    h = 1e-3  # ~30 times classical RK4's limit on those modes
    y1 = y.copy()
    work, aux = K.new_work(), np.zeros(L.N_AUX)
    for s in range(20):
        K.rk4_step(t0 + s * h, y1, p, p[L.P_W0], h, work, aux)
    y2 = _etd_plain(t0, y.copy(), p, p[L.P_W0], h, 20)
    scale = np.maximum(np.abs(y2), 1e-3)
    np.testing.assert_array_less(np.abs(y1 - y2) / scale, 1e-9)


@pytest.fixture(scope="module")
def fast_cfg_and_full():
    import crane_env

    cfg = crane_env.load_config("paper")
    return (cfg.replace(model={"sheaves": "massless", "drum_support": "rigid"}), cfg)
