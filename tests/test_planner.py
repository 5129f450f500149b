"""The oracle MPC planner on CraneLift-v1: completes a lift, deterministic, harness rows."""

import math

import numpy as np
import pytest

from baselines.planner import Planner, evaluate_planner, plan_lift
from crane_env.scenario import Scenario

LIGHT = Scenario(cargo_mass=4000.0, gap_x=0.02, gap_y=0.02)
SMALL = Planner(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2, iterations=1)


def test_planner_lifts_and_is_deterministic():
    a = plan_lift(LIGHT, SMALL)
    b = plan_lift(LIGHT, SMALL)
    assert a["info"]["is_success"]
    np.testing.assert_array_equal(a["actions"], b["actions"])
    assert ((a["actions"] >= SMALL.v_min) & (a["actions"] <= SMALL.v_max)).all()
    assert a["rollout_steps"] >= a["steps"] * SMALL.candidates * SMALL.iterations / 1.01


def test_planner_rows_fit_the_paired_comparison():
    from baselines.evaluate import evaluate, paired

    rows = evaluate_planner([LIGHT], SMALL)
    ref = evaluate("full_speed", [LIGHT], env_id="CraneLift-v1", progress=False)
    assert rows[0]["success"] and math.isfinite(rows[0]["fc_energy"])
    assert rows[0]["rollouts_per_s"] > 0
    out = paired(rows + ref, "full_speed", ("fc_energy", "lift_time"))
    assert {r["metric"] for r in out} == {"fc_energy", "lift_time"}


def test_planner_settings_are_checked():
    with pytest.raises(ValueError, match="replan"):
        Planner(horizon=1.0, replan=2.0)
    with pytest.raises(ValueError, match="elite"):
        Planner(candidates=2, elite=3)


def test_planner_around_a_base_profile_keeps_to_its_corrections():
    """With a base, the applied reference is the profile's plus a correction of at most
    delta_max; a planner whose corrections are tiny flies the profile itself."""
    from baselines.evaluate import evaluate

    tiny = Planner(horizon=1.0, replan=1.0, knots=2, candidates=3, elite=1, iterations=1,
                   base="two_phase", delta_max=1e-9, sigma=1e-9)
    out = plan_lift(LIGHT, tiny)
    ref = evaluate("two_phase", [LIGHT], env_id="CraneLift-v1", progress=False)[0]
    assert out["info"]["is_success"]
    assert out["info"]["ep_lift_time"] == pytest.approx(ref["lift_time"])
    assert out["info"]["ep_fc_energy"] / 1e3 == pytest.approx(ref["fc_energy"], rel=1e-3,
                                                              abs=1e-6)
    with pytest.raises(ValueError, match="delta_max"):
        Planner(delta_max=0.0)


def test_distilled_planner_round_trips(tmp_path):
    """Behaviour cloning of the planner: pairs collected, a network fitted, the policy acts
    as its base plus a bounded correction, and saves / loads to the same actions."""
    from agents.distill import DistilledPolicy, collect, fit
    from baselines.evaluate import evaluate
    from baselines.profiles import TwoPhase

    x, y = collect([LIGHT], "two_phase", {"horizon": 1.0, "replan": 1.0, "knots": 2,
                                           "candidates": 3, "elite": 1, "iterations": 1})
    assert x.shape[0] == y.shape[0] > 50 and np.abs(y).max() <= 0.3 + 1e-12
    model = fit(x, y, epochs=50)
    pol = DistilledPolicy(model, "two_phase", dict(TwoPhase().params), name="bc")
    r = evaluate(pol, [LIGHT], env_id="CraneLift-v1", progress=False)[0]
    assert r["success"]
    back = DistilledPolicy.load(pol.save(tmp_path / "bc"))
    r2 = evaluate(back, [LIGHT], env_id="CraneLift-v1", progress=False)[0]
    assert r2["fc_energy"] == r["fc_energy"] and r2["lift_time"] == r["lift_time"]
