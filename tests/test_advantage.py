"""The value-based student (agents.advantage, scripts/advantage_student.py) and the planner's
record of its candidates that it is fitted on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
STUDENT = ROOT / "docs" / "agents_v1" / "friction" / "dagger_liftoff" / "student"


def test_the_planner_keeps_every_candidate_and_its_stake_is_their_best():
    """plan_lift's plan_levels / plan_returns: every candidate of every plan, the first the
    plan it started from, so that the stake on a plan's observation is its best candidate's
    return less the first's; plan_at indexes the observation each plan was made on."""
    from baselines.planner import Planner, plan_lift
    from tests.test_dagger import MEDIUM

    planner = Planner(horizon=1.0, replan=0.5, knots=2, candidates=3, elite=1, iterations=2,
                      base="tuned_v1_friction", oracle=False, sigma=0.15,
                      load_estimator="default", memoryless=True)
    out = plan_lift(MEDIUM, planner, {"reward_preset": "friction"}, max_steps=30)
    at, lev, ret = out["plan_at"], out["plan_levels"], out["plan_returns"]
    assert lev.shape == (len(at), 6, 2) and ret.shape == (len(at), 6)
    assert at[0] == 0 and np.all(np.diff(at) == 5) and at[-1] < len(out["observations"])
    assert np.all(np.isfinite(ret))
    np.testing.assert_array_equal(lev[:, 0], 0.0)  # (memoryless: each plan starts from none)
    np.testing.assert_allclose(out["stakes"][at], ret.max(axis=1) - ret[:, 0])
    assert np.all(np.abs(lev) <= planner.delta_max)


def _record(at, lev, ret, n_obs):
    return {"plan_at": np.array(at), "plan_levels": np.array(lev, dtype=float),
            "plan_returns": np.array(ret, dtype=float), "observations": np.zeros((n_obs, 2))}


def test_plan_samples_and_per_plan_spread():
    from agents.advantage import per_plan, plan_samples

    r0 = _record([0, 2], [[[0.0], [0.1], [0.2]], [[0.0], [0.1], [0.2]]],
                 [[1.0, 1.5, 0.5], [np.nan, np.nan, np.nan]], 4)
    r1 = _record([1], [[[0.0], [-0.1], [0.3]]], [[2.0, 2.0, 2.0]], 3)
    xs = [np.arange(8.0).reshape(4, 2), 10 + np.arange(6.0).reshape(3, 2)]
    x, lev, adv, lift = plan_samples([r0, r1], xs)
    np.testing.assert_array_equal(x, [[0.0, 1.0], [12.0, 13.0]])  # (the NaN plan left out)
    np.testing.assert_array_equal(adv, [[0.0, 0.5, -0.5], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(lift, [0, 1])
    assert lev.shape == (2, 3, 1)
    norm, ok = per_plan(adv)
    np.testing.assert_array_equal(ok, [True, False])  # (all candidates equal: no spread)
    np.testing.assert_allclose(norm[0], adv[0] / adv[0].std())
    np.testing.assert_allclose(per_plan(adv, 0.75)[0][0], adv[0] / adv[0].std() ** 0.75)
    np.testing.assert_array_equal(per_plan(adv, 0)[0], adv)  # (power 0: the raw values)
    with pytest.raises(ValueError, match=r"power must lie in \[0, 1\], got 2"):
        per_plan(adv, 2)
    with pytest.raises(ValueError, match="plan_levels.*collect the round again"):
        plan_samples([{"plan_at": np.array([0]), "path": "old.npz"}], [np.zeros((1, 2))])


def test_the_fit_recovers_a_known_quadratic_advantage_and_its_maximiser():
    """Advantages drawn from A = g(x).l - l'Hl/2 with g linear in x and H fixed: the fit on
    candidates around no change gives the maximiser H^-1 g on new inputs, and the scores say
    so (nearly all the variance explained, nearly all the stake kept)."""
    import torch

    from agents.advantage import _Fitted, fit_advantage, held_back_scores

    rng = np.random.default_rng(0)
    h = np.array([[2.0, 0.5], [0.5, 1.0]])
    w = 0.5 * np.array([[0.3, -0.2], [0.1, 0.4], [0.0, 0.2]])

    def draw(n):
        x = rng.normal(size=(n, 3))
        g = x @ w
        lev = rng.uniform(-0.3, 0.3, size=(n, 16, 2))
        lev[:, 0] = 0.0
        adv = np.einsum("nk,nck->nc", g, lev) - 0.5 * np.einsum("nck,kj,ncj->nc", lev, h, lev)
        return x, lev, adv, np.linalg.solve(h, g.T).T

    x, lev, adv, _ = draw(2048)
    model = fit_advantage(x, lev, adv, hidden=32, layers=2, epochs=60, batch_size=128, lr=3e-3)
    xv, lv, av, best = draw(256)
    scores = held_back_scores(model, xv, lv, av)
    assert scores["explained"] > 0.95 and scores["stake_kept"] > 0.9
    got = _Fitted(model).best(xv)
    inside = np.all(np.abs(best) < 0.25, axis=1)
    assert inside.sum() > 100
    assert np.abs(got[inside] - best[inside]).max() < 0.03
    outside = np.abs(best) > 0.3
    assert np.all(np.abs(got) <= 0.3 + 1e-12) and np.all(np.abs(got[outside]) > 0.29)
    with pytest.raises(ValueError, match="must agree"):
        fit_advantage(x, lev[:10], adv, epochs=1)
    with pytest.raises(ValueError, match="NaN or infinite"):
        fit_advantage(x, lev, np.where(adv > 0.1, np.nan, adv), epochs=1)
    # input noise: seeded (the same fit twice), a different fit from none, and bounded
    kw = dict(hidden=8, layers=1, epochs=2, batch_size=256)
    a, b, c = (fit_advantage(x, lev, adv, input_noise=s, **kw) for s in (0.5, 0.5, 0.0))
    assert all(torch.equal(a["state"][k], b["state"][k]) for k in a["state"])
    assert not all(torch.equal(a["state"][k], c["state"][k]) for k in a["state"])
    with pytest.raises(ValueError, match=r"input_noise must lie in \[0, 10\].*got -1"):
        fit_advantage(x, lev, adv, input_noise=-1, epochs=1)


def test_an_ensemble_flies_the_maximiser_of_its_members_mean_advantage():
    """The ensemble's advantages are its members' mean, its maximiser solves the mean
    quadratic (where the gradient of the mean vanishes, not the mean of the maximisers), an
    ensemble of a fit with itself is that fit, and members that disagree are refused."""
    import torch

    from agents.advantage import _Fitted, _quadratic, advantage_ensemble, fit_advantage

    rng = np.random.default_rng(3)
    x = rng.normal(size=(256, 3))
    lev = rng.uniform(-0.3, 0.3, size=(256, 12, 2))
    adv = lev[..., 0] * x[:, :1] - 2.0 * (lev ** 2).sum(axis=2) + 0.3 * lev[..., 1] * x[:, 1:2]
    kw = dict(hidden=16, layers=2, epochs=5, batch_size=64)
    a, b = fit_advantage(x, lev, adv, seed=0, **kw), fit_advantage(x, lev, 2 * adv, seed=1, **kw)
    ens = _Fitted(advantage_ensemble([a, b]))
    fa, fb = _Fitted(a), _Fitted(b)
    xv, lv = x[:40], lev[:40]
    np.testing.assert_allclose(ens.advantages(xv, lv),
                               0.5 * (fa.advantages(xv, lv) + fb.advantages(xv, lv)),
                               rtol=1e-6, atol=1e-9)
    # the gradient of the mean advantage (in the box's units u = l / limit) at the maximiser
    best = ens.best(xv)
    lim = a["limit"]
    grad = 0.0
    for f, m in ((fa, a), (fb, b)):
        with torch.no_grad():
            g, mm = _quadratic(f._outs(xv)[0], 2)
        g, mm = g.double().numpy(), mm.double().numpy()
        h = np.einsum("nij,nkj->nik", mm, mm)
        grad = grad + 0.5 * m["scale"] * (g - np.einsum("nij,nj->ni", h, best / lim))
    inside = np.all(np.abs(best) < 0.999 * lim, axis=1)
    assert inside.sum() > 10
    assert np.abs(grad[inside]).max() < 1e-6 * max(1.0, np.abs(grad).max())
    mean_of_best = 0.5 * (fa.best(xv) + fb.best(xv))
    assert np.abs(best - mean_of_best).max() > 1e-4  # (the members disagree in scale)
    np.testing.assert_allclose(_Fitted(advantage_ensemble([a, a])).best(xv), fa.best(xv),
                               rtol=1e-6, atol=1e-9)
    three = advantage_ensemble([advantage_ensemble([a, b]), a])  # (flattened)
    assert len(three["members"]) == 3 and len(three["members_training"]) == 2
    with pytest.raises(ValueError, match="at least two member models, got 1"):
        advantage_ensemble([a])
    other = fit_advantage(x, lev, adv, limit=0.2, **kw)
    with pytest.raises(ValueError, match=r"same inputs, levels and range of changes"):
        advantage_ensemble([a, other])


def _fly(policy, n=3, steps=40, seed=30_000):
    from baselines.scenario_sets import get_scenario_set
    from crane_env.envs.vector import CraneLiftV1VectorEnv

    env = CraneLiftV1VectorEnv(num_envs=n, reward_preset="friction")
    obs, _ = env.reset(seed=seed, options={"scenario": get_scenario_set("train", n, seed=seed)})
    policy.set_observation_spec(env.observation_spec(0))
    policy.reset(n)
    acts = []
    for _ in range(steps):
        a = policy.act(obs)
        acts.append(a[:, 0].copy())
        obs, *_ = env.step(a)
    return np.array(acts)


def _model(n_in, seed=0):
    from agents.advantage import fit_advantage

    rng = np.random.default_rng(seed)
    x = rng.normal(size=(64, n_in))
    lev = rng.uniform(-0.3, 0.3, size=(64, 8, 4))
    adv = lev[..., 0] * x[:, :1] - (lev ** 2).sum(axis=2)
    return fit_advantage(x, lev, adv, hidden=16, layers=1, epochs=3, batch_size=32)


def test_advantage_student_flies_the_student_plus_its_change_and_round_trips(tmp_path):
    import agents  # noqa: F401  (registers the loader)
    from agents.advantage import ADVANTAGE_FILE, AdvantageStudent
    from agents.distill import DistilledPolicy
    from agents.envs import student_path
    from baselines.base import as_policy

    student = DistilledPolicy.load(STUDENT)
    model = _model(int(student.model["n_in"]))
    a_student = _fly(DistilledPolicy.load(STUDENT))
    zero = AdvantageStudent(DistilledPolicy.load(STUDENT), [{"model": model, "scale": 0.0}])
    np.testing.assert_array_equal(_fly(zero), a_student)
    adv = AdvantageStudent(DistilledPolicy.load(STUDENT), [{"model": model}])
    a_adv = _fly(adv)
    assert np.abs(a_adv - a_student).max() > 1e-3
    # on one batch of observations: the student's action plus the change, within the
    # teacher's range of changes
    from baselines.scenario_sets import get_scenario_set
    from crane_env.envs.vector import CraneLiftV1VectorEnv

    env = CraneLiftV1VectorEnv(num_envs=3, reward_preset="friction")
    obs, _ = env.reset(seed=1, options={"scenario": get_scenario_set("train", 3, seed=1)})
    fresh = AdvantageStudent(DistilledPolicy.load(STUDENT), [{"model": model}])
    for p in (fresh, adv):
        p.set_observation_spec(env.observation_spec(0))
        p.reset(3)
    b, x = fresh.student.parts(obs)
    change = fresh.change(x)
    assert np.all(np.abs(change) <= 0.3 + 1e-12) and np.abs(change).max() > 1e-3
    want = np.clip(b + fresh.student.correction(x) + change, -1, 1).astype(np.float32)
    np.testing.assert_array_equal(adv.act(obs)[:, 0], want)

    adv.save(tmp_path / "adv")
    assert (tmp_path / "adv" / ADVANTAGE_FILE).is_file()
    loaded = as_policy(str(tmp_path / "adv"))
    assert isinstance(loaded, AdvantageStudent)
    np.testing.assert_array_equal(_fly(loaded), a_adv)
    with pytest.raises(ValueError, match="an advantage student"):
        student_path(str(tmp_path / "adv"))
    # another student's files under the advantage: refused by digest
    other = ROOT / "docs" / "agents_v1" / "friction" / "own_flights" / "r10_elite_stake"
    (tmp_path / "adv" / "distilled.pt").write_bytes((other / "distilled.pt").read_bytes())
    with pytest.raises(ValueError, match="fitted on the student of digest"):
        AdvantageStudent.load(tmp_path / "adv")
    with pytest.raises(ValueError, match="scale must lie in"):
        AdvantageStudent(student, [{"model": model, "scale": 3.0}])
    with pytest.raises(ValueError, match="inputs"):
        AdvantageStudent(student, [{"model": _model(5)}])
    with pytest.raises(ValueError, match="at least one stage"):
        AdvantageStudent(student, [])


def test_advantage_script_fits_scores_and_refuses(tmp_path, capsys):
    """On a round the teacher collected improving on the student: held-back scores printed,
    the student saved; an existing --save, a round of another teacher and records without
    candidates are refused."""
    import json
    import shutil

    from agents.advantage import AdvantageStudent
    from agents.distill import DistilledPolicy, inputs
    from crane_env.envs.lift_v1 import CraneLiftV1Env
    from scripts import advantage_student

    student = DistilledPolicy.load(STUDENT)
    env = CraneLiftV1Env(reward_preset="friction")
    obs, _ = env.reset(seed=0)
    student.memory.set_observation_spec(env.observation_spec())
    rng = np.random.default_rng(1)
    cache = tmp_path / "cache"
    (cache / "round3").mkdir(parents=True)
    rel = str(STUDENT.relative_to(ROOT))
    meta = {"planner": json.dumps({"continue_with": str(STUDENT)})}
    (cache / "round3" / "collect.json").write_text(json.dumps(meta))
    n_obs = 12
    for i in range(4):
        ob = np.repeat(obs[None], n_obs, axis=0) + 0.01 * rng.normal(size=(n_obs, len(obs)))
        lev = rng.uniform(-0.3, 0.3, size=(3, 8, 4))
        lev[:, 0] = 0.0
        np.savez(cache / "round3" / f"lift_{i:05d}.npz", observations=ob.astype(np.float32),
                 plan_at=np.array([0, 5, 10]), plan_levels=lev,
                 plan_returns=-(lev ** 2).sum(axis=2) + lev[..., 0])
    args = ["fit", "--cache", str(cache), "--rounds", "3", "--student", str(STUDENT),
            "--val-every", "2", "--hidden", "16", "--layers", "1", "--epochs", "2",
            "--batch-size", "2"]
    assert advantage_student.main(args + ["--save", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "on 4 lifts of rounds [3] (12 plans, 96 candidates)" in out
    assert "held-back lifts (2, 6 plans): explained" in out and "stake kept" in out
    loaded = AdvantageStudent.load(tmp_path / "a")
    assert loaded.stages[0]["model"]["training"]["lifts"] == 4
    assert (np.asarray(inputs(np.zeros((1, len(obs))), student.memory)).shape[1]
            == loaded.stages[0]["model"]["n_in"])
    assert advantage_student.main(args + ["--save", str(tmp_path / "a")]) == 2
    assert "exists" in capsys.readouterr().err
    # with the plans' mirror images: four times the candidates fitted, the same held-back
    # plans scored, another fit
    assert advantage_student.main(args + ["--mirror", "--save", str(tmp_path / "m")]) == 0
    out = capsys.readouterr().out
    assert "(12 plans, 384 candidates)" in out and "held-back lifts (2, 6 plans)" in out
    mirrored = AdvantageStudent.load(tmp_path / "m").stages[0]["model"]
    assert mirrored["training"]["mirror"] is True
    assert loaded.stages[0]["model"]["training"]["mirror"] is False
    x = inputs(obs[None], student.memory)
    assert not np.allclose(AdvantageStudent.load(tmp_path / "m").fitted[0].best(x),
                           loaded.fitted[0].best(x))
    # an ensemble of two seeds: each seed's held-back scores and the ensemble's printed, one
    # stage of two members; a member alone is the fit of its seed
    assert advantage_student.main(args + ["--seeds", "0,1", "--save", str(tmp_path / "e")]) == 0
    out = capsys.readouterr().out
    assert "seed 0: held-back lifts (2, 6 plans): explained" in out
    assert "seed 1: held-back lifts (2, 6 plans): explained" in out
    assert "an ensemble of 2 fits (seeds [0, 1]) on 4 lifts" in out
    assert "held-back lifts (2, 6 plans): the ensemble's explained" in out
    ens = AdvantageStudent.load(tmp_path / "e")
    stage = ens.stages[0]["model"]
    assert len(stage["members"]) == 2 and stage["training"]["seeds"] == [0, 1]
    assert [t["seed"] for t in stage["members_training"]] == [0, 1]
    assert advantage_student.main(["member", str(tmp_path / "e"), "0",
                                   str(tmp_path / "e0")]) == 0
    capsys.readouterr()
    np.testing.assert_array_equal(AdvantageStudent.load(tmp_path / "e0").fitted[0].best(x),
                                  loaded.fitted[0].best(x))  # (seed 0 is the default)
    assert AdvantageStudent.load(tmp_path / "e0").stages[0]["model"]["training"]["seed"] == 0
    assert advantage_student.main(["member", str(tmp_path / "e"), "1",
                                   str(tmp_path / "e1")]) == 0
    capsys.readouterr()
    e1 = AdvantageStudent.load(tmp_path / "e1").fitted[0].best(x)
    assert not np.allclose(e1, loaded.fitted[0].best(x))
    for bad_args, says in (
            (["member", str(tmp_path / "e"), "2", str(tmp_path / "e2")],
             "2 ensemble members; INDEX must lie in [0, 1], got 2"),
            (["member", str(tmp_path / "a"), "0", str(tmp_path / "e2")], "a single fit"),
            (["member", str(tmp_path / "e"), "0", str(tmp_path / "e1")], "exists"),
            (args + ["--seeds", "1", "--save", str(tmp_path / "e2")], "at least two different"),
            (args + ["--seeds", "1,1", "--save", str(tmp_path / "e2")], "at least two"),
            (args + ["--seeds", "0,b", "--save", str(tmp_path / "e2")],
             "--seeds must be comma-separated integers, got '0,b'")):
        assert advantage_student.main(bad_args) == 2
        assert says in capsys.readouterr().err and not (tmp_path / "e2").exists()
    for bad, says in ((["--input-noise", "11"], "--input-noise must lie in [0, 10]"),
                      (["--spread-power", "-1"], "--spread-power must lie in [0, 1]")):
        assert advantage_student.main(args + bad + ["--save", str(tmp_path / "bad")]) == 2
        assert says in capsys.readouterr().err and not (tmp_path / "bad").exists()
    # the learning curve: fits on 1 and 2 of the lifts not held back, scored on the others
    curve = ["curve"] + args[1:args.index("--val-every")] + args[args.index("--hidden"):]
    assert advantage_student.main(curve + ["--val-every", "2", "--sizes", "1,2"]) == 0
    out = capsys.readouterr().out
    assert "4 lifts of rounds [3]; held back: 2 lifts, 6 plans" in out
    assert "fitted on 1 lifts (3 plans): held-back explained" in out
    assert "fitted on 2 lifts (6 plans): held-back explained" in out
    assert advantage_student.main(curve + ["--val-every", "2", "--sizes", "3"]) == 2
    assert "--sizes [3] out of range: 2 of the 4 lifts are not held back" in (
        capsys.readouterr().err)
    # the records' returns are a quadratic of the levels: the form fits each plan exactly
    assert advantage_student.main(["form", "--cache", str(cache), "--rounds", "3"]) == 0
    assert ("4 lifts of rounds [3], 12 plans of 8 candidates: a quadratic of each plan's own "
            "candidates explains 100.0% of their variance at the median plan (100.0% on "
            "average), and its best candidate keeps 100.0% of the stake"
            in capsys.readouterr().out)
    # a teacher improving on the advantage student: the fit is its second stage
    (cache / "round3" / "collect.json").write_text(json.dumps(
        {"planner": json.dumps({"continue_with": str(tmp_path / "a")})}))
    args2 = [a if a != str(STUDENT) else str(tmp_path / "a") for a in args]
    assert advantage_student.main(args2 + ["--save", str(tmp_path / "a2")]) == 0
    assert "(stage 2)" in capsys.readouterr().out
    assert len(AdvantageStudent.load(tmp_path / "a2").stages) == 2
    assert advantage_student.main(["scale", str(tmp_path / "a2"), "0.25",
                                   str(tmp_path / "a2q")]) == 0
    assert [st["scale"] for st in AdvantageStudent.load(tmp_path / "a2q").stages] == [1.0, 0.25]
    assert advantage_student.main(["scale", str(tmp_path / "a2"), "0.5",
                                   str(tmp_path / "a2q")]) == 2
    assert "exists" in capsys.readouterr().err
    assert advantage_student.main(["scale", str(STUDENT), "0.5", str(tmp_path / "s")]) == 2
    assert "not an advantage student" in capsys.readouterr().err
    (cache / "round3" / "collect.json").write_text(json.dumps(meta))
    shutil.copytree(cache, tmp_path / "other")
    (tmp_path / "other" / "round3" / "collect.json").write_text(json.dumps(
        {"planner": json.dumps({"continue_with": rel + "_other"})}))
    assert advantage_student.main(
        [*args[:2], str(tmp_path / "other"), *args[3:], "--save", str(tmp_path / "b")]) == 2
    assert "its advantages are over another policy" in capsys.readouterr().err
    with np.load(cache / "round3" / "lift_00000.npz") as z:
        np.savez(cache / "round3" / "lift_00000.npz", observations=z["observations"])
    assert advantage_student.main(args + ["--save", str(tmp_path / "c")]) == 2
    assert "collect the round again" in capsys.readouterr().err
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


def test_stages_add_their_changes_and_a_planner_flies_an_advantage_student(tmp_path):
    """Two stages: the student's correction plus each stage's scaled change; the planner
    continuing an advantage student with no room to change flies that student's own lift."""
    from agents.advantage import AdvantageStudent, load_student
    from agents.distill import DistilledPolicy
    from baselines.planner import Planner, plan_lift
    from tests.test_dagger import MEDIUM, fly_alone

    student = DistilledPolicy.load(STUDENT)
    n_in = int(student.model["n_in"])
    m1, m2 = _model(n_in, seed=1), _model(n_in, seed=2)
    one = AdvantageStudent(student, [{"model": m1, "scale": 0.5}])
    two = one.with_stage(m2, 0.25)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(16, n_in))
    ch1 = AdvantageStudent(student, [{"model": m1}]).change(x)
    ch2 = AdvantageStudent(student, [{"model": m2}]).change(x)
    np.testing.assert_allclose(two.change(x), 0.5 * ch1 + 0.25 * ch2)
    np.testing.assert_allclose(two.correction(x), student.correction(x) + 0.5 * ch1 + 0.25 * ch2)
    np.testing.assert_allclose(two.with_scale(0.0).change(x), 0.5 * ch1)
    two.save(tmp_path / "two")
    back = load_student(tmp_path / "two")
    assert [st["scale"] for st in back.stages] == [0.5, 0.25]
    np.testing.assert_allclose(back.change(x), two.change(x))
    assert isinstance(load_student(STUDENT), DistilledPolicy)
    with pytest.raises(ValueError, match="is not a saved student"):
        load_student(tmp_path)

    steps = 20
    alone = fly_alone(load_student(tmp_path / "two"), MEDIUM, steps)
    kw = dict(horizon=1.0, replan=0.5, knots=2, candidates=3, elite=1, iterations=1,
              base="tuned_v1_friction", oracle=False, sigma=0.15, load_estimator="default",
              continue_with=str(tmp_path / "two"), window=0.5, delta_max=1e-9)
    same = plan_lift(MEDIUM, Planner(**kw), {"reward_preset": "friction"}, max_steps=steps)
    np.testing.assert_allclose(same["actions"], alone, atol=1e-5)


def test_mirror_inputs_reflect_the_observation_and_the_reading():
    from agents.distill import mirror_inputs
    from crane_env.envs import spec as S

    x = np.random.default_rng(3).normal(size=(5, S.OBS_DIM + 4))
    for axis, com in (("x", S.OBS_DIM + 2), ("y", S.OBS_DIM + 3)):
        m = mirror_inputs(x, axis)
        np.testing.assert_array_equal(m[:, :S.OBS_DIM], S.mirror_observations(x[:, :S.OBS_DIM],
                                                                               axis))
        np.testing.assert_array_equal(m[:, com], -x[:, com])
        keep = [S.OBS_DIM, S.OBS_DIM + 1, S.OBS_DIM + 5 - (com - S.OBS_DIM)]
        np.testing.assert_array_equal(m[:, keep], x[:, keep])  # (flag, mass, the other com)
        np.testing.assert_array_equal(mirror_inputs(m, axis), x)
    np.testing.assert_array_equal(mirror_inputs(x, "xy"), mirror_inputs(mirror_inputs(x, "x"),
                                                                        "y"))
    with pytest.raises(ValueError, match=r"expected inputs \(n, 44\)"):
        mirror_inputs(x[:, :40], "x")
