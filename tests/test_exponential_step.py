"""The exponential step for the sheaves (crane_env.kernel.integrator, ETDRK4 on the stiff
inter-sheave damping) and the sub-steps it takes while a segment changes between slack and
taut."""

import numpy as np
import pytest

from crane_env import Scenario, closure_error, simulate
from crane_env import kernel as K
from crane_env.kernel import layout as L
from crane_env.kernel.integrator import SHEAVE_TRANSITION_STEP, sheave_refinement
from crane_env.numerics import etd_limit, linearised, rk4_limit, stability_limit
from crane_env.packing import default_dt, initial_state, pack_params


def test_the_split_takes_the_sheave_modes_out_of_the_stability_limit(paper):
    """Classical RK4 on the full model is capped by the overdamped sheave modes at ~9.4e-5 s;
    the exponential step is stable up to the drum bearing's limit (that of the massless
    variant), 35 times more."""
    jac, stiff = linearised(paper, 32000.0)
    keep = np.flatnonzero(np.abs(jac).sum(axis=1) > 0)
    lam = np.linalg.eigvals(jac[np.ix_(keep, keep)])
    classical = min(rk4_limit(complex(v)) for v in lam)
    assert 8e-5 < classical < 1.1e-4
    assert np.sort(np.linalg.eigvalsh(stiff))[0] == pytest.approx(lam.real.min(), rel=0.02)
    split = etd_limit(jac, stiff)
    massless = stability_limit(paper.replace(model={"sheaves": "massless"}))
    assert split > 30 * classical
    assert split == pytest.approx(massless, rel=0.05)
    assert default_dt(paper) < 0.5 * stability_limit(paper)


def test_sub_steps_only_while_a_segment_changes_between_slack_and_taut(paper):
    sc = Scenario(cargo_mass=20000.0)
    p = pack_params(paper, sc)
    y = initial_state(paper, sc, p)
    h = default_dt(paper)
    work, aux = K.new_work(), np.zeros(L.N_AUX)
    counts = []
    t = 0.0
    for _ in range(1500):  # 1.5 s from rest: the ropes take up the load, then steady hoisting
        K.evaluate(t, y, p, p[L.P_W0], work[0], aux)
        counts.append(sheave_refinement(y, work[0], p, h))
        assert K.advance(t, y, p, p[L.P_W0], h, 1, work, aux) == K.STATUS_OK
        t += h
    counts = np.array(counts)
    assert counts.max() == round(h / SHEAVE_TRANSITION_STEP)  # the take-up is sub-stepped
    assert (counts > 1).sum() < 100  # ... and it is brief
    assert (counts[-500:] == 1).all()  # hoisting: every segment taut, one step
    massless = paper.replace(model={"sheaves": "massless"})
    pm = pack_params(massless, sc)
    assert sheave_refinement(initial_state(massless, sc, pm), work[0], pm, h) == 1


@pytest.mark.parametrize("mass", [4000.0, 32000.0])
def test_full_model_lift_at_its_default_step_closes_the_ledger(paper, mass):
    tr = simulate(paper, Scenario(cargo_mass=mass), 1.0, t_end=18.0)
    assert tr.status == K.STATUS_OK and tr.dt == default_dt(paper) == 1e-3
    assert closure_error(tr) < 1e-7
    assert np.isfinite(tr.states).all()
    # each rope's segments between its sheaves carry its falls' tension (one rope over
    # loss-free sheaves of small inertia): within 1 % of the mean of its two falls
    late = tr.t > 5.0
    seg = tr.aux[late, L.A_SEG_T:L.A_SEG_T + 4].mean(axis=0)
    falls = tr.aux[late, L.A_FALL_T:L.A_FALL_T + 4].mean(axis=0)
    for r in range(2):
        rope = 0.5 * (falls[2 * r] + falls[2 * r + 1])
        np.testing.assert_allclose(seg[2 * r:2 * r + 2], rope, rtol=0.01)
    # the CoM offset loads the ropes unequally, and the sheaves do not hide it
    assert abs(falls[0] + falls[1] - falls[2] - falls[3]) > 0.05 * falls.sum()
