"""The exponential step for the sheaves (crane_env.kernel.integrator, ETDRK4 on the stiff
inter-sheave damping) and the classical sub-steps that replace it where a segment changes
between slack and taut within a step."""

import numpy as np
import pytest

from crane_env import Scenario, closure_error, simulate
from crane_env import kernel as K
from crane_env.kernel import layout as L
from crane_env.numerics import etd_limit, linearised, rk4_limit, stability_limit
from crane_env.packing import default_dt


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


def test_rope_take_up_is_resolved(paper):
    """A 2 t box hanging on 0.2 m of slack rope, hoisted at full speed from 2 s: the ropes snatch
    taut at ~2.6 s, the segments between the sheaves go from slack to taut within a step,
    and such steps are redone as classical RK4 sub-steps of 1e-5 s. An earlier version that only
    predicted such changes from the step's start missed 36 J of the snatch (closure 8e-4)."""
    sc = Scenario(cargo_mass=2000.0, gap_y=0.0023, initial_slack=0.2,
                  ship_amplitude=(0.0, 0.0, 0.0))
    levels = (0.0, 0.0, 1.0)

    def lift(dt=None):
        return simulate(paper, sc, lambda t: levels[min(int(t), 2)], t_end=3.0, dt=dt)

    tr = lift()
    assert tr.status == K.STATUS_OK
    late = tr.t > 2.7
    assert tr.fall_tension[late].min() > 0.0  # taut after the snatch
    # 1.2e-6 (classical RK4 at its old default step of 5e-5 s: 1.0e-5; at 1e-5 s: 1.6e-7)
    assert closure_error(tr) < 2e-5
    fine = lift(2e-5)
    assert closure_error(fine) < 1e-6
    assert abs(tr.position[-1, 2] - fine.position[-1, 2]) < 1e-4  # height after the snatch
    # the snatch rings the falls at the sheave modes (130-230 Hz): the peak tension of the
    # state is resolved at 0.1 ms (0.25 ms: within 4 %, since the walls' damping follows each
    # contact's impact speed, issue 13; 1 % before); the 1 ms step's samples (step ends) miss
    # part of the ring
    peak = fine.peak_fall_tension.max()
    assert lift(1e-4).peak_fall_tension.max() == pytest.approx(peak, rel=0.01)
    assert lift(2.5e-4).peak_fall_tension.max() == pytest.approx(peak, rel=0.05)
    assert 0.85 * peak < tr.peak_fall_tension.max() < 1.01 * peak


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


def test_slack_rope_snatch_from_the_floor_keeps_the_ledger(paper):
    """A 56 t box with 0.2 m of slack, lowered onto the floor and hoisted again, back and forth
    (a case found by a random search): a fall snatching taut kicks the sheaves into a free
    transient of their stiff modes that decays in ~0.1 ms. The split integrates the state
    exactly, but RK4's quadrature of the damping's dissipation rate over a 1 ms step would
    count 4 J too much; such steps are redone as classical sub-steps."""
    sc = Scenario(cargo_mass=56227.846695400105, gap_x=0.08298573069446843,
                  gap_y=0.019184001971269682,
                  com_offset=(-0.11722842035739661, 0.038326903005950985, 0.25459149355930494),
                  ship_amplitude=(0.016570060675638047, 0.011007321613068263,
                                  0.007534295148363235),
                  ship_frequency=(0.7520876220555058, 0.8862217066058444, 0.9591771594618529),
                  ship_phase=(1.2759653550418282, 0.1238940514394451, -0.7348976633398365),
                  initial_slack=0.20226175035387478)
    levels = (-0.07, -0.738, 0.899, -0.995, 0.958, 0.934, 0.221)

    def lift(dt=None):
        return simulate(paper, sc, lambda t: levels[min(int(t), 6)], t_end=7.0, dt=dt)

    tr, fine = lift(), lift(1e-5)
    assert tr.fall_tension.min() == 0.0  # the ropes do go slack
    assert closure_error(tr) < 1e-5  # 4.7e-5 without the transient check
    assert abs(tr.energy["rope_damping"][-1] - fine.energy["rope_damping"][-1]) < 0.5
    assert np.abs(tr.position[-1] - fine.position[-1]).max() < 1e-6


@pytest.mark.parametrize("model", ["full", "fast"])
def test_step_error_falls_with_the_step(paper, model):
    """0.2 s of smooth hoisting (no contact), container state against a 1e-5 s reference.
    Classical RK4 (fast) is fourth order: ~16x per halving. The exponential step is fourth
    order in the limit but, with the stiff part frozen over each step, loses order where
    h |lambda| >> 1 (3-7x per halving between 2 and 0.25 ms, as expected of ETDRK4 on a stiff
    problem); at the default step its error is 1.4e-7 (m, rad, m/s, rad/s)."""
    from crane_env.numerics import hoisting_state

    cfg = paper if model == "full" else paper.replace(
        model={"sheaves": "massless", "drum_support": "rigid"})
    sc = Scenario(cargo_mass=25000.0, gap_x=0.05, gap_y=0.05, ship_amplitude=(0.0, 0.0, 0.0))
    y0, p, t0 = hoisting_state(cfg, sc, t_probe=1.0)

    def run(h, t_span=0.2):
        y, work, aux = y0.copy(), K.new_work(), np.zeros(L.N_AUX)
        for s in range(int(round(t_span / h))):
            K.rk4_step(t0 + s * h, y, p, p[L.P_W0], h, work, aux)
        return y[L.S_POS:L.N_DYN]

    ref = run(1e-5)
    err = [np.abs(run(h) - ref).max() for h in (2e-3, 1e-3, 5e-4, 2.5e-4)]
    ratios = [err[i] / err[i + 1] for i in range(3)]
    if model == "fast":
        assert min(ratios) > 12.0
        assert err[1] < 1e-9
    else:
        assert min(ratios) > 2.5 and ratios[-1] > 6.0  # recovering order as h |lambda| falls
        assert err[1] < 5e-7
