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


def test_memoryless_planner_starts_every_plan_afresh():
    """memoryless=True: the first plan is the usual one (it starts from no correction with
    the same draws), the later ones differ from the warm-started planner's, which starts from
    the rest of its last plan; the lift repeats exactly; a non-bool setting is refused."""
    import dataclasses

    warm = Planner(horizon=1.0, replan=0.5, knots=2, candidates=4, elite=2, iterations=2,
                   base="two_phase", sigma=0.15)
    fresh = dataclasses.replace(warm, memoryless=True)
    a, b = plan_lift(LIGHT, warm), plan_lift(LIGHT, fresh)
    np.testing.assert_array_equal(a["actions"][:5], b["actions"][:5])  # the first 0.5 s
    n = min(len(a["actions"]), len(b["actions"]))
    assert np.abs(a["actions"][5:n] - b["actions"][5:n]).max() > 1e-6
    np.testing.assert_array_equal(plan_lift(LIGHT, fresh)["actions"], b["actions"])
    assert b["info"]["is_success"]
    with pytest.raises(ValueError, match="memoryless"):
        Planner(memoryless=1)


def test_planner_follows_its_best_plan_or_its_elites_mean():
    """Both plans' actions are recorded on every observation; the planner flies the one it
    follows (the best, by default); a one-member elite of a one-iteration plan is its best
    plan, a larger one's mean is not; the first plan is the same whichever is followed; an
    unknown choice is refused by name."""
    import dataclasses

    warm = Planner(horizon=1.0, replan=0.5, knots=2, candidates=4, elite=2, iterations=2,
                   base="two_phase", sigma=0.15)
    a = plan_lift(LIGHT, warm)
    np.testing.assert_array_equal(a["teacher_actions"], a["best_actions"])
    np.testing.assert_array_equal(a["actions"], a["best_actions"])
    assert a["elite_actions"].shape == a["actions"].shape
    assert np.abs(a["elite_actions"] - a["best_actions"]).max() > 1e-3
    assert (np.abs(a["elite_actions"] - a["base_actions"]) <= warm.delta_max + 1e-12).all()
    b = plan_lift(LIGHT, dataclasses.replace(warm, follow="elite"))
    np.testing.assert_array_equal(b["actions"], b["elite_actions"])
    np.testing.assert_array_equal(b["elite_actions"][:5], a["elite_actions"][:5])
    assert b["info"]["is_success"]
    one = plan_lift(LIGHT, dataclasses.replace(warm, elite=1, iterations=1))
    np.testing.assert_allclose(one["elite_actions"], one["best_actions"], rtol=0, atol=1e-12)
    # the stakes: the best plan's return over its start's, none with no other candidate
    st = a["stakes"][np.isfinite(a["stakes"])]
    assert len(st) > 0.9 * len(a["stakes"]) and (st >= 0).all() and st.max() > 0
    lone = plan_lift(LIGHT, dataclasses.replace(warm, candidates=1, elite=1))
    assert np.nanmax(np.abs(lone["stakes"])) == 0.0
    with pytest.raises(ValueError, match="follow must be one of best, elite, got 'mean'"):
        Planner(follow="mean")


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


def _lift_under(policy_name, sc, steps, **env_kwargs):
    """A v1 env after ``steps`` control steps of a profile, with the observations seen."""
    from baselines.base import as_policy
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(**env_kwargs)
    obs, _ = env.reset(seed=0, options={"scenario": sc})
    pol = as_policy(policy_name)
    pol.reset(1)
    pol.set_observation_spec(env.observation_spec())
    seen = [obs]
    for _ in range(steps):
        obs, *_ = env.step(pol.act(obs[None])[0].astype(np.float32))
        seen.append(obs)
    return env, seen


ESTIMATOR_CASES = [
    Scenario(cargo_mass=28000.0, gap_x=0.03, gap_y=0.015, com_offset=(-0.1, 0.03, 0.0),
             ship_amplitude=(0.008, 0.012, 0.0), ship_frequency=(0.35, 0.25, 0.3),
             ship_phase=(-1.2, 2.4, 0.0), initial_offset=(-0.007, 0.004)),
    Scenario(cargo_mass=3300.0, gap_x=0.024, gap_y=0.045, com_offset=(0.06, -0.02, 0.0),
             ship_amplitude=(0.001, 0.007, 0.0), ship_frequency=(0.21, 0.39, 0.3),
             ship_phase=(2.7, -0.9, 0.0), initial_offset=(0.008, -0.01)),
]


@pytest.mark.parametrize("sc", ESTIMATOR_CASES)
def test_scenario_estimator_reads_the_scenario_from_the_observation(sc):
    from baselines.planner import ScenarioEstimator

    env, seen = _lift_under("two_phase", sc, 30)
    est = ScenarioEstimator(env.observation_spec(), env.task.ps[0],
                            env.task.config.container.spreader_mass)
    est.start(seen[0])
    assert est.scenario().cargo_mass == pytest.approx(est.prior_mass)  # before lift-off
    for o in seen[1:]:
        est.update(o)
    e = est.scenario()
    # read directly at the reset (float32 observations)
    for k in ("gap_x", "gap_y"):
        assert getattr(e, k) == pytest.approx(getattr(sc, k), abs=2e-6)
    np.testing.assert_allclose(e.initial_offset, sc.initial_offset, atol=2e-6)
    np.testing.assert_allclose(e.ship_amplitude, sc.ship_amplitude, atol=2e-6)
    np.testing.assert_allclose(e.ship_frequency[:2], sc.ship_frequency[:2], atol=2e-6)
    np.testing.assert_allclose(e.ship_phase[:2], sc.ship_phase[:2], atol=2e-5)
    # from the force and moment balances of the hanging load
    assert e.cargo_mass == pytest.approx(sc.cargo_mass, rel=0.02)
    assert e.com_offset[0] == pytest.approx(sc.com_offset[0], abs=0.01)
    # the Y offset from the roll alone (the falls' inclination is neglected): low, same sign
    assert 0.3 < e.com_offset[1] / sc.com_offset[1] < 1.2
    # a hidden ship motion is not guessed
    env, seen = _lift_under("two_phase", sc, 0, observe_ship="none")
    est = ScenarioEstimator(env.observation_spec(), env.task.ps[0],
                            env.task.config.container.spreader_mass)
    est.start(seen[0])
    assert est.scenario().ship_amplitude == (0.0, 0.0, 0.0)


def test_load_reading_averages_its_window_of_samples():
    from baselines.planner import ScenarioEstimator

    env, seen = _lift_under("two_phase", ESTIMATOR_CASES[0], 50)
    readings = {}
    for w in (1, 3, 20):
        est = ScenarioEstimator(env.observation_spec(), env.task.ps[0],
                                env.task.config.container.spreader_mass, window=w)
        est.start(seen[0])
        for o in seen[1:]:
            est.update(o)
        assert len(est._samples) > 20  # the load hangs: enough samples for every window
        np.testing.assert_array_equal(est.load(), np.mean(est._samples[-w:], axis=0))
        readings[w] = est.load()
    assert not np.array_equal(readings[3], readings[20])
    with pytest.raises(ValueError, match="load_window"):
        Planner(oracle=False, load_window=0)


@pytest.mark.parametrize("sc", ESTIMATOR_CASES)
def test_observing_planner_matches_its_model_to_the_load_reading(sc):
    """The raw reading of the Y offset is biased low (above: 0.3-1.2 of it); the observing
    planner moves its model's load until the model, read the same way, reads as the lift does:
    the bias goes and the offset comes out to about 1 %."""
    obs_planner = Planner(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2,
                          iterations=1, base="two_phase", sigma=0.1, oracle=False)
    e = plan_lift(sc, obs_planner)["estimate"]
    assert e.cargo_mass == pytest.approx(sc.cargo_mass, rel=2e-3)
    assert e.com_offset[0] == pytest.approx(sc.com_offset[0], abs=1e-3)
    assert e.com_offset[1] == pytest.approx(sc.com_offset[1], rel=0.03)


def test_observing_planner_given_the_whole_scenario_plans_as_the_oracle():
    """Its model state (the nominal model replayed, the observed lateral state put in) is the
    lift's to the observation's float32: given the true scenario, it applies the oracle's
    actions; given part of it, it differs (the estimate of the rest is not exact)."""
    import dataclasses

    sc = dataclasses.replace(ESTIMATOR_CASES[1], gap_x=0.012, gap_y=0.012,
                             ship_amplitude=(0.01, 0.01, 0.0))
    kw = dict(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2, iterations=1,
              base="two_phase", sigma=0.1)
    every = tuple(f.name for f in dataclasses.fields(Scenario))
    oracle = plan_lift(sc, Planner(**kw))
    given = plan_lift(sc, Planner(**kw, oracle=False, given=every))
    np.testing.assert_array_equal(given["actions"], oracle["actions"])
    assert given["estimate"] == sc
    part = plan_lift(sc, Planner(**kw, oracle=False, given=("com_offset",)))
    assert part["estimate"].com_offset == sc.com_offset
    assert part["estimate"].cargo_mass != sc.cargo_mass
    late = plan_lift(sc, Planner(**kw, oracle=False, given=every, given_from=1.0))
    early = plan_lift(sc, Planner(**kw, oracle=False))
    # the first plan (the first second) from the estimate, as without `given`; then the truth
    np.testing.assert_array_equal(late["actions"][:10], early["actions"][:10])
    assert late["estimate"] == sc
    never = plan_lift(sc, Planner(**kw, oracle=False, given=every, given_from=1e6))
    np.testing.assert_array_equal(never["actions"], early["actions"])
    with pytest.raises(ValueError, match="given_from"):
        Planner(oracle=False, given=every, given_from=-1.0)
    with pytest.raises(ValueError, match="not a Scenario field"):
        Planner(oracle=False, given=("com",))
    with pytest.raises(ValueError, match="observing planner"):
        Planner(given=("com_offset",))


def test_planner_told_a_wrong_load_plans_for_it_and_lifts_the_true_one():
    """``told``: the given fields are read from it, not from the lift; the lift runs the true
    scenario (its F+C differs from the oracle's, and the estimate is what it was told)."""
    import dataclasses

    from baselines.sensitivity import shift_load

    sc = dataclasses.replace(ESTIMATOR_CASES[1], gap_x=0.012, gap_y=0.012)
    kw = dict(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2, iterations=1,
              base="two_phase", sigma=0.1)
    every = tuple(f.name for f in dataclasses.fields(Scenario))
    oracle = plan_lift(sc, Planner(**kw))
    truth = plan_lift(sc, Planner(**kw, oracle=False, given=every), told=sc)
    np.testing.assert_array_equal(truth["actions"], oracle["actions"])  # told the truth
    wrong = shift_load(sc, com_shift=0.2, direction=1.0, mass_factor=1.3)  # (a small error
    # leaves this tiny planner's choice alone)
    out = plan_lift(sc, Planner(**kw, oracle=False, given=every), told=wrong)
    assert out["estimate"] == wrong
    assert not np.array_equal(out["actions"], oracle["actions"])
    rows = evaluate_planner([sc], Planner(**kw, oracle=False, given=every), told=[wrong])
    assert rows[0]["cargo_mass_t"] == pytest.approx(sc.cargo_mass / 1e3)
    assert rows[0]["fc_energy"] == pytest.approx(out["info"]["ep_fc_energy"] / 1e3)
    with pytest.raises(ValueError, match="given"):
        plan_lift(sc, Planner(**kw), told=wrong)  # the oracle is never told
    with pytest.raises(ValueError, match="told has 2 scenarios for 1 lifts"):
        evaluate_planner([sc], Planner(**kw, oracle=False, given=every), told=[sc, sc])


def test_observing_planner_ensemble_scores_candidates_over_nearby_loads():
    """``ensemble``: each candidate rolled out on every model (its estimate and the estimate
    with the centre of mass moved), scored by the mean; models a nanometre apart plan as the
    single model does, models 30 cm apart otherwise (this tiny planner's choice moves only for
    a large spread)."""
    kw = dict(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2, iterations=1,
              base="two_phase", sigma=0.1, oracle=False)
    sc = ESTIMATOR_CASES[1]
    one = plan_lift(sc, Planner(**kw))
    near = plan_lift(sc, Planner(**kw, ensemble=3, ensemble_com=1e-9))
    far = plan_lift(sc, Planner(**kw, ensemble=3, ensemble_com=0.3))
    np.testing.assert_array_equal(near["actions"], one["actions"])
    assert near["rollout_steps"] == pytest.approx(3 * one["rollout_steps"], rel=0.05)
    assert not np.array_equal(far["actions"], one["actions"])
    assert far["info"]["is_success"]
    with pytest.raises(ValueError, match="ensemble is for the observing planner"):
        Planner(ensemble=2)
    with pytest.raises(ValueError, match="ensemble must be a positive integer"):
        Planner(oracle=False, ensemble=0)
    with pytest.raises(ValueError, match="ensemble_com"):
        Planner(oracle=False, ensemble=2, ensemble_com=0.0)


def test_observed_lateral_state_is_put_into_a_model_exactly():
    """A model of the same lift whose container is elsewhere gets the observed lateral state:
    afterwards its measurements of it equal the lift's (to the observation's float32)."""
    from baselines.planner import inject_observed_state
    from crane_env.envs.lift_v1 import LiftTaskV1
    from crane_env.kernel import layout as L

    sc = Scenario(cargo_mass=20000.0, com_offset=(0.08, -0.03, 0.0),
                  ship_amplitude=(0.01, 0.01, 0.0))
    env, seen = _lift_under("two_phase", sc, 40)
    model = LiftTaskV1(1)
    model.set_state(0, env.task.get_state(0))
    y_true = model.ys[0].copy()
    lateral = np.r_[L.S_POS, L.S_POS + 1, L.S_VEL, L.S_VEL + 1, np.arange(L.S_ANG, L.S_ANG + 3),
                    np.arange(L.S_ANGD, L.S_ANGD + 3)]
    model.ys[0, lateral] += 0.01
    inject_observed_state(model, 0, seen[-1], env.observation_spec())
    np.testing.assert_allclose(model.ys[0, lateral], y_true[lateral], rtol=1e-6, atol=1e-8)
    others = np.setdiff1d(np.arange(L.N_STATE), lateral)
    np.testing.assert_array_equal(model.ys[0, others], y_true[others])


def test_observing_planner_never_reads_the_lifts_state(monkeypatch):
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    def forbidden(self):
        raise AssertionError("the observing planner read the env's state")

    obs_planner = Planner(horizon=1.0, replan=1.0, knots=2, candidates=4, elite=2,
                          iterations=1, base="two_phase", sigma=0.1, oracle=False)
    a = plan_lift(LIGHT, obs_planner)
    monkeypatch.setattr(CraneLiftV1Env, "get_state", forbidden)
    b = plan_lift(LIGHT, obs_planner)
    assert a["info"]["is_success"]
    np.testing.assert_array_equal(a["actions"], b["actions"])  # deterministic
    assert a["estimate"].cargo_mass == pytest.approx(LIGHT.cargo_mass, rel=0.02)
    with pytest.raises(AssertionError, match="read the env's state"):
        plan_lift(LIGHT, SMALL)  # the oracle does
    with pytest.raises(ValueError, match="oracle"):
        Planner(oracle=1)


def test_plan_command_runs_the_observing_planner(tmp_path, capsys):
    import csv

    from crane_env.cli import main

    argv = ["plan", "--n", "1", "--candidates", "3", "--iterations", "1", "--horizon", "1",
            "--replan", "1", "--no-progress", "--observing", "--out", str(tmp_path / "p")]
    assert main(argv) == 0
    rows = list(csv.DictReader((tmp_path / "p" / "episodes.csv").open()))
    assert [r["policy"] for r in rows] == ["planner_observing"]
    assert rows[0]["success"] == "True"


def test_planner_ablation_script_checks_its_arguments_and_keeps_earlier_output(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "planner_ablation.py"
    spec = importlib.util.spec_from_file_location("planner_ablation", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert set(mod.GROUPS) >= {"oracle", "observing", "given all"}
    every = {f.name for f in __import__("dataclasses").fields(Scenario)}
    assert set(mod.GROUPS["given all"].given) == every  # "all" really is the whole scenario
    told = mod.told_scenarios([LIGHT, LIGHT], mod.GROUPS["told com 2 mm off"])
    for t in told:  # the whole scenario but the centre of mass, moved by exactly 2 mm
        assert math.hypot(*np.subtract(t.com_offset, LIGHT.com_offset)[:2]) == pytest.approx(
            0.002)
        assert t.cargo_mass == LIGHT.cargo_mass
    assert told[0].com_offset != told[1].com_offset  # each lift its own direction
    assert mod.told_scenarios([LIGHT], mod.GROUPS["given all"]) is None
    assert mod.main(["--n", "4", "--variants", "oracle,psychic", "--out",
                     str(tmp_path / "a")]) == 2
    assert "psychic" in capsys.readouterr().err
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "ablation.md").write_text("an earlier run")
    assert mod.main(["--n", "4", "--out", str(tmp_path / "b")]) == 2
    assert (tmp_path / "b" / "ablation.md").read_text() == "an earlier run"
    # each variant that follows its elite is another variant but for the plan it applies
    elite = [n for n, v in mod.GROUPS.items() if v.follow == "elite"]
    assert elite and all(mod.GROUPS[n]._replace(follow="best") in mod.GROUPS.values()
                         for n in elite)
    continued = [n for n, v in mod.GROUPS.items() if v.continued]
    assert continued and all(mod.GROUPS[n].extra for n in continued)
    assert mod.main(["--n", "4", "--variants", continued[0], "--out",
                     str(tmp_path / "c")]) == 2
    assert "needs --continue-with" in capsys.readouterr().err
    for bad, word in (('{"speed": 1}', "unknown reward term 'speed'"), ("[2]", "JSON object"),
                      ('{"progress": "fast"}', "finite number"), ("{x", "not JSON")):
        assert mod.main(["--n", "4", "--variants", "observing", "--weights", bad, "--out",
                         str(tmp_path / "d")]) == 2
        assert word in capsys.readouterr().err
    assert not (tmp_path / "d").exists()
