"""The lift-off load estimator (baselines/load_estimator.py) and the planner that uses it."""

import numpy as np
import pytest

from baselines.load_estimator import (
    DEFAULT_PATH,
    LiftoffLoadEstimator,
    fit_step,
    from_targets,
    lift_traces,
    save,
    setting,
    step_features,
    targets,
)
from baselines.planner import Planner, plan_lift
from baselines.scenario_sets import drawn
from crane_env.envs.lift_v1 import LiftTaskV1


def test_step_features_are_the_observation_and_the_tension_splits():
    obs = np.zeros((2, 40))
    obs[:, 2:6] = [[1.0, 1.0, 1.0, 1.0], [1.5, 0.5, 1.0, 1.0]]
    f = step_features(obs)
    assert f.shape == (2, 44)
    np.testing.assert_array_equal(f[:, :40], obs)
    # rope 0 minus rope 1 over the total, -y falls minus +y falls over the total, then raw
    np.testing.assert_allclose(f[0, 40:], [0.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(f[1, 40:], [0.0, 1.0 / 4.0, 0.0, 1.0], atol=1e-6)
    with pytest.raises(ValueError, match="40"):
        step_features(np.zeros((3, 25)))


def test_targets_round_trip():
    truth = np.array([[28000.0, 0.09, -0.03], [2500.0, -0.15, 0.05]])
    np.testing.assert_allclose(from_targets(targets(truth)), truth, rtol=1e-12)
    assert from_targets(np.array([[-10.0, 0.0, 0.0]]))[0, 0] == 500.0  # mass clipped


def test_fitted_estimator_learns_the_centre_of_mass(tmp_path):
    """A small fit on 400 simulated lifts reads the offset's X at 1 s far better than the
    prior (its standard deviation: 0.15 / sqrt(3) = 87 mm), on 100 other lifts; saved and
    loaded, it gives the same numbers as the arrays it was fitted to."""
    obs, truth = lift_traces(400, 3_100_000, 10)
    assert obs.shape == (400, 11, 40) and truth.shape == (400, 3)
    vobs, vtruth = lift_traces(100, 3_200_000, 10)
    nets = {10: fit_step(obs, truth, 10, hidden=16, epochs=40, seed=0)}
    task = LiftTaskV1(1, parallel=False)
    path = save(tmp_path / "est.npz", nets, {"control_period": task.control_period,
                                             "fidelity": str(task.fidelity),
                                             "params": setting(task)})
    est = LiftoffLoadEstimator(path)
    est.check(task)
    assert est.estimate(vobs[0, :10]) is None  # before its first step
    loads = est.estimate_batch(vobs)
    rmse_x = np.sqrt(np.mean((loads[:, 1] - vtruth[:, 1]) ** 2))
    assert rmse_x < 0.3 * 0.15 / np.sqrt(3.0)
    # later observations change nothing: its last step's estimate holds
    one = est.estimate(vobs[3])
    np.testing.assert_allclose(one, loads[3], rtol=1e-12)  # (one lift or a batch)
    longer = np.concatenate([vobs[3], vobs[3, -3:]])
    np.testing.assert_array_equal(est.estimate(longer), one)


def test_estimator_refuses_another_setting(tmp_path):
    task = LiftTaskV1(1, parallel=False)
    obs, truth = lift_traces(100, 3_300_000, 4)
    path = save(tmp_path / "est.npz", {4: fit_step(obs, truth, 4, hidden=4, epochs=1)},
                {"control_period": task.control_period, "fidelity": str(task.fidelity),
                 "params": setting(task)})
    est = LiftoffLoadEstimator(path)
    with pytest.raises(ValueError, match="control period"):
        est.check(LiftTaskV1(1, parallel=False, control_period=0.05))
    with pytest.raises(ValueError, match="another config"):
        est.check(LiftTaskV1(1, parallel=False, config="sts"))
    with pytest.raises(FileNotFoundError, match="fit_load_estimator"):
        LiftoffLoadEstimator(tmp_path / "missing.npz")


def test_shipped_estimator_reads_the_load_at_lift_off():
    """The shipped fit, on 64 lifts none of its training or validation lifts (seeds 3 000 000
    on), flown as it was trained (the best fixed profile with random corrections): the
    centre of mass to a few millimetres by 0.8 s, the mass to a few per cent by 1 s; and its
    stored validation errors fall from 0.3 s to 1.5 s."""
    est = LiftoffLoadEstimator()
    assert est.path == DEFAULT_PATH
    est.check(LiftTaskV1(1, parallel=False))
    obs, truth = lift_traces(64, 3_000_000, 15)
    err = {k: est.estimate_batch(obs[:, :k + 1]) - truth for k in (3, 8, 10)}
    com = {k: np.sqrt(np.mean(np.sum(e[:, 1:] ** 2, axis=1))) for k, e in err.items()}
    assert com[8] < 0.006 and com[10] < 0.004
    assert com[3] > 2.0 * com[10]  # before the lift-off it knows less
    assert np.sqrt(np.mean((err[10][:, 0] / truth[:, 0]) ** 2)) < 0.05
    stored = est.meta["val_rmse_com_x"]
    assert stored[0] > 3.0 * stored[-1]
    assert int(est.meta["n_train"]) >= 10000


def test_planner_with_the_estimator_and_fine_replanning():
    with pytest.raises(ValueError, match="observing planner"):
        Planner(load_estimator="default")
    with pytest.raises(ValueError, match="fine_replan"):
        Planner(oracle=False, replan=0.5, fine_replan=1.0)
    with pytest.raises(ValueError, match="fine_until"):
        Planner(oracle=False, fine_until=-1.0)
    sc = drawn(1, 3_400_000)[0]
    kw = {"reward_preset": "friction"}
    quick = {"base": "tuned_v1_friction", "sigma": 0.15, "oracle": False, "replan": 0.5,
             "candidates": 4, "elite": 2, "iterations": 1}
    coarse = plan_lift(sc, Planner(**quick), kw, max_steps=20)
    fine = plan_lift(sc, Planner(**quick, fine_replan=0.1, fine_until=1.5,
                                 load_estimator="default"), kw, max_steps=20)
    assert coarse["plans"] == 4  # at 0, 0.5, 1 and 1.5 s
    assert fine["plans"] == 15 + 1  # every 0.1 s to 1.5 s, then at 1.5 s
    # its model's load is the estimator's reading of the lift's observations
    est = LiftoffLoadEstimator()
    load = est.estimate(fine["observations"][:16])  # the last plan's: 1.5 s, step 15
    assert fine["estimate"].cargo_mass == pytest.approx(load[0])
    assert fine["estimate"].com_offset[:2] == pytest.approx(tuple(load[1:]))
    # the symmetric reading: the mean over the lift's mirror images
    with pytest.raises(ValueError, match="load_symmetric .* needs load_estimator"):
        Planner(oracle=False, load_symmetric=True)
    with pytest.raises(ValueError, match="load_symmetric must be True or False"):
        Planner(oracle=False, load_estimator="default", load_symmetric="yes")
    sym = plan_lift(sc, Planner(**quick, fine_replan=0.1, fine_until=1.5,
                                load_estimator="default", load_symmetric=True), kw, max_steps=20)
    load = est.estimate(sym["observations"][:16], symmetric=True)
    assert sym["estimate"].com_offset[:2] == pytest.approx(tuple(load[1:]))
    assert sym["estimate"].com_offset[:2] != pytest.approx(tuple(est.estimate(
        sym["observations"][:16])[1:]), abs=1e-6)


def test_load_features_follow_each_rows_lift():
    from baselines.load_estimator import LoadFeatures

    est = LiftoffLoadEstimator()
    obs, _ = lift_traces(3, 3_500_000, 12)
    f = LoadFeatures(est, 3)
    f.start(np.arange(3), obs[:, 0])
    assert np.all(f.features() == 0.0)  # no estimate before its first step
    for k in range(1, 12):
        f.push(obs[:, k])
    out = f.features()
    np.testing.assert_allclose(out[:, 0], 1.0)
    np.testing.assert_allclose(out[:, 1:], targets(est.estimate_batch(obs[:, :12])),
                               rtol=1e-12)
    # row 1 starts a new lift: its reading goes; the others' stay
    f.start(np.array([False, True, False]), obs[1:2, 0])
    again = f.features()
    assert np.all(again[1] == 0.0)
    np.testing.assert_array_equal(again[[0, 2]], out[[0, 2]])


@pytest.fixture(scope="module", params=[False, True], ids=["plain", "symmetric"])
def load_run(request, tmp_path_factory):
    from conftest import tiny_v1_ppo

    from agents.train import load_train_config, train

    cfg = tiny_v1_ppo(residual={"baseline": "tuned_v1_friction", "scale": 0.3},
                      load_estimate="default", load_estimate_symmetric=request.param)
    return train(load_train_config(None, "ppo", cfg), seed=0,
                 out=tmp_path_factory.mktemp("load") / "run", verbose=0)


def test_agent_with_the_load_estimate_acts_on_what_it_was_trained_on(load_run):
    """The agent's observation is the env's plus the estimator's reading of the lift so far
    (with ``load_estimate_symmetric``, the mean over the lift's mirror images), in training
    (the VecEnv wrapper) as in the harness (SB3Policy): the same model inputs step for
    step."""
    from conftest import normalised_as_in_training

    from agents.envs import make_fixed_vec_env, wrap_load_estimate, wrap_residual
    from agents.policy import SB3Policy
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set

    pol = SB3Policy(load_run)
    assert pol.load_estimator is not None
    symmetric = pol.record["config"]["load_estimate_symmetric"]
    assert pol._load.symmetric is symmetric
    assert pol.model.observation_space.shape == (44,)
    assert pol.observation_space.shape == (40,)  # what the harness feeds it
    scen = get_scenario_set("heldout", 2)
    venv = wrap_load_estimate(wrap_residual(make_fixed_vec_env(
        scen, id="CraneLift-v1", reward_preset="friction", max_episode_steps=200),
        pol.record["config"]["residual"]), "default", symmetric)
    vn = normalised_as_in_training(load_run, venv, pol, 2)
    est = LiftoffLoadEstimator()
    history = []
    for k in range(14):
        wrapped = vn.get_original_obs()
        raw = wrapped[:, :40]
        history.append(raw)
        if k >= est.steps[0]:  # the appended reading is the estimator's on the lift so far
            reading = targets(est.estimate_batch(np.stack(history, axis=1), symmetric))
            np.testing.assert_allclose(wrapped[:, 41:], reading, rtol=1e-5, atol=1e-6)
            other = targets(est.estimate_batch(np.stack(history, axis=1), not symmetric))
            assert np.abs(wrapped[:, 41:] - other).max() > 1e-4  # the two readings differ
        model_in = pol.normalize(pol._stacked(pol._with_load(raw)))
        np.testing.assert_allclose(model_in, vn.normalize_obs(wrapped), rtol=1e-5, atol=1e-5)
        action, _ = pol.model.predict(model_in, deterministic=True)
        vn.step(action)
    assert np.all(vn.get_original_obs()[:, 40] == 1.0)
    res = evaluate(str(load_run), scen, env_id="CraneLift-v1", progress=False, name="l")
    assert len(res) == 2 and all(np.isfinite(r["fc_energy"]) for r in res)


def test_symmetric_reading_needs_an_estimator():
    from conftest import tiny_v1_ppo

    from agents.train import load_train_config
    from crane_env.errors import ConfigError

    with pytest.raises(ConfigError, match="load_estimate_symmetric: true needs load_estimate"):
        load_train_config(None, "ppo", tiny_v1_ppo(load_estimate_symmetric=True))
    with pytest.raises(ConfigError, match="load_estimate_symmetric"):
        load_train_config(None, "ppo", tiny_v1_ppo(load_estimate="default",
                                                   load_estimate_symmetric="yes"))


def test_agent_refuses_another_estimator_than_it_was_trained_with(load_run):
    import yaml

    from agents.envs import load_estimator
    from crane_env.errors import ConfigError

    record = yaml.safe_load((load_run / "config.yaml").read_text())
    assert record["load_estimate_sha256"] == LiftoffLoadEstimator().sha256
    with pytest.raises(ConfigError, match="restore the file it was trained with"):
        load_estimator("default", "0" * 64)


def test_distilled_student_with_the_lift_off_reading(tmp_path):
    """LiftoffMemory gives a distilled policy the estimator's reading of each row's lift so
    far (restarting where a row's time goes back); saved and loaded, the policy reads it the
    same way and adds the network's correction to its base."""
    from agents.distill import DistilledPolicy, LiftoffMemory, fit, inputs, predict
    from baselines.load_estimator import LoadFeatures
    from baselines.tuning_v1 import load_tuned_v1

    obs, _ = lift_traces(2, 3_600_000, 12)
    mem = LiftoffMemory()
    x = inputs(obs[0], mem)
    ref = LoadFeatures(mem.est, 1)
    ref.start([0], obs[0, :1])
    expect = [ref.features()[0]]
    for o in obs[0, 1:]:
        ref.push(o[None])
        expect.append(ref.features()[0])
    np.testing.assert_allclose(x[:, 40:], np.array(expect), rtol=1e-12)
    assert np.all(x[:3, 40:] == 0.0) and np.all(x[3:, 40] == 1.0)
    model = fit(x, np.linspace(-0.1, 0.1, len(x)), hidden=4, epochs=5)
    model["memory"] = mem.to_dict()
    base = load_tuned_v1("friction")
    DistilledPolicy(model, base.NAME, dict(base.params)).save(tmp_path / "s")
    pol = DistilledPolicy.load(tmp_path / "s")
    assert isinstance(pol.memory, LiftoffMemory)
    env_obs = obs[1]
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(reward_preset="friction")
    env.reset(seed=0)
    pol.set_observation_spec(env.observation_spec())
    pol.reset(1)
    acts = np.concatenate([pol.act(o[None])[:, 0] for o in env_obs])
    pol.base.reset(1)
    b = np.concatenate([pol.base.act(o[None])[:, 0] for o in env_obs])
    np.testing.assert_allclose(acts, np.clip(b + predict(model, inputs(env_obs, LiftoffMemory())),
                                             -1, 1), atol=1e-6)


def test_symmetric_estimate_is_equivariant_and_closer_to_the_load():
    """The mean over a lift's mirror images: the mirrored lift's estimate is the estimate
    reflected (exactly), where the plain networks' estimates of a lift and of its image
    differ; and on 200 lifts none of the shipped fit's lifts (seeds 3 600 000 on) it is
    closer to the true centre of mass at 0.5, 0.7 and 1.0 s."""
    from baselines.load_estimator import LoadFeatures, LoadReader
    from crane_env.envs.spec import mirror_observations

    est = LiftoffLoadEstimator()
    obs, truth = lift_traces(200, 3_600_000, 10)
    for k in (5, 7, 10):
        o = obs[:, :k + 1]
        ox = mirror_observations(o, "x")
        sym, sym_x = est.estimate_batch(o, symmetric=True), est.estimate_batch(ox, symmetric=True)
        np.testing.assert_allclose(sym_x, sym * (1.0, -1.0, 1.0), rtol=1e-9, atol=1e-12)
        sym_y = est.estimate_batch(mirror_observations(o, "y"), symmetric=True)
        np.testing.assert_allclose(sym_y, sym * (1.0, 1.0, -1.0), rtol=1e-9, atol=1e-12)
        plain, plain_x = est.estimate_batch(o), est.estimate_batch(ox)
        assert np.max(np.abs(plain_x[:, 1] + plain[:, 1])) > 1e-4  # (0.1 mm apart at least)
        rms = [np.sqrt(np.mean(np.sum((e[:, 1:] - truth[:, 1:]) ** 2, axis=1)))
               for e in (plain, sym)]
        assert rms[1] < rms[0], (k, rms)
    assert est.estimate(obs[4, :8], symmetric=True) == pytest.approx(
        est.estimate_batch(obs[4:5, :8], symmetric=True)[0], rel=1e-12)
    # the policies' readers pass it on; the plain reading is unchanged by the option's default
    f, g = LoadFeatures(est, 200, symmetric=True), LoadReader(est)
    f.start(np.arange(200), obs[:, 0])
    g.read(obs[:, 0])
    for k in range(1, 8):
        f.push(obs[:, k])
        plain_features = g.read(obs[:, k])
    np.testing.assert_allclose(f.features()[:, 1:],
                               targets(est.estimate_batch(obs[:, :8], symmetric=True)),
                               rtol=1e-12)
    np.testing.assert_allclose(plain_features[:, 1:], targets(est.estimate_batch(obs[:, :8])),
                               rtol=1e-12)


def test_mirror_script_writes_its_table_and_keeps_an_existing_one(tmp_path, capsys):
    from scripts import load_estimator_mirror

    out = tmp_path / "mirror.md"
    assert load_estimator_mirror.main(["--out", str(out), "--n", "12", "--seed",
                                       "3800000"]) == 0
    text = out.read_text()
    assert text.startswith("12 lifts (seeds 3800000 + i)")
    rows = [line for line in text.splitlines() if line.startswith("| 0.") or
            line.startswith("| 1.")]
    assert [r.split("|")[1].strip() for r in rows] == [f"{k / 10:.1f}" for k in range(3, 16)]
    assert "symmetric" in capsys.readouterr().out
    assert load_estimator_mirror.main(["--out", str(out), "--n", "12"]) == 2
    assert "exists" in capsys.readouterr().err and out.read_text() == text
    assert load_estimator_mirror.main(["--out", str(tmp_path / "b.md"), "--n", "3"]) == 2
    assert "--n must be at least 10" in capsys.readouterr().err
    assert not (tmp_path / "b.md").exists()
