"""DAgger of the observing planner: the student flies, the planner labels; the load-reading
memory of the distilled policy; the collect / fit script."""

import json

import numpy as np
import pytest

from baselines.planner import Planner, ScenarioEstimator, plan_lift
from crane_env.scenario import Scenario

MEDIUM = Scenario(cargo_mass=12000.0, gap_x=0.03, gap_y=0.03, com_offset=(0.05, -0.02, 0.0))
TINY = Planner(horizon=1.0, replan=0.5, knots=2, candidates=3, elite=1, iterations=1,
               base="two_phase", oracle=False, sigma=0.15)
TINY_JSON = json.dumps({"horizon": 1.0, "knots": 2, "candidates": 3, "elite": 1,
                        "iterations": 1})


def test_student_flies_and_the_planner_labels():
    """beta 0: the applied actions are the student's (the profile's own lift, exactly), while
    the planner's actions on the same observations are recorded; beta 1: the planner flies,
    as without a student."""
    from baselines.evaluate import evaluate

    alone = plan_lift(MEDIUM, TINY)
    flown = plan_lift(MEDIUM, TINY, act_with="two_phase", beta=0.0)
    ref = evaluate("two_phase", [MEDIUM], env_id="CraneLift-v1", progress=False)[0]
    assert flown["info"]["ep_lift_time"] == pytest.approx(ref["lift_time"])
    np.testing.assert_allclose(flown["actions"], flown["base_actions"])
    assert flown["teacher_actions"].shape == flown["actions"].shape
    assert np.abs(flown["teacher_actions"] - flown["actions"]).max() > 1e-3
    own = plan_lift(MEDIUM, TINY, act_with="two_phase", beta=1.0)
    np.testing.assert_array_equal(own["actions"], alone["actions"])
    np.testing.assert_array_equal(own["teacher_actions"], alone["actions"])
    half = plan_lift(MEDIUM, TINY, act_with="two_phase", beta=0.5, mix_seed=3)
    # (the student is the planner's base: where it flew, the actions are the base's)
    periods = len(half["actions"]) // 5  # 0.5 s of 0.1 s steps
    seg = lambda a: np.abs(a[:periods * 5]).reshape(periods, 5).max(axis=1)  # noqa: E731
    student_flew = seg(half["actions"] - half["teacher_actions"]) > 1e-9
    planner_flew = seg(half["actions"] - half["base_actions"]) > 1e-9
    assert student_flew.any() and planner_flew.any()
    assert not (student_flew & planner_flew).any()
    with pytest.raises(ValueError, match="beta"):
        plan_lift(MEDIUM, TINY, act_with="two_phase", beta=1.5)


def test_load_memory_reads_the_load_as_the_planner_does_and_restarts_per_lift():
    """The memory's reading over a lift equals the planner's estimator fed the same
    observations; it reads the mass to a few per cent once the load hangs; in a batch, each
    row restarts at its own lift's start."""
    from agents.distill import LoadMemory, inputs
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    out = plan_lift(MEDIUM, TINY)
    obs = out["observations"]
    env = CraneLiftV1Env()
    env.reset(seed=0)
    mem = LoadMemory.of_env(env)
    mem.set_observation_spec(env.observation_spec())
    x = inputs(obs, mem)
    assert x.shape == (len(obs), obs.shape[1] + LoadMemory.DIM)
    est = ScenarioEstimator(env.observation_spec(), env.task.ps[0],
                            env.task.config.container.spreader_mass)
    est.start(obs[0])
    for o in obs[1:]:
        est.update(o)
    load = est.load()
    assert x[-1, -4] == 1.0 and x[0, -4] == 0.0
    assert x[-1, -3] == pytest.approx(load[0] / est.prior_mass - 1.0)
    assert x[-1, -3] == pytest.approx(MEDIUM.cargo_mass / est.prior_mass - 1.0, rel=0.05)
    # two rows, the second starting its lift (time 0) half way through the first
    mem.reset(2)
    k = len(obs) // 2
    both = [mem.features(np.stack([obs[i], obs[max(0, i - k)]])) for i in range(len(obs))]
    np.testing.assert_allclose([b[0] for b in both], x[:, -4:])
    np.testing.assert_allclose([b[1] for b in both[k:]], x[:len(obs) - k, -4:])
    with pytest.raises(RuntimeError, match="observation spec"):
        LoadMemory.of_env(env).features(obs[:1])


def test_dagger_script_collects_resumes_fits_and_flies_the_student(tmp_path, capsys):
    """Round 0 (the planner flies), a fit with the memory, round 1 (the saved student flies),
    resuming, the refusals, and the saved student read back by as_policy from its path."""
    import agents  # noqa: F401
    from baselines.base import as_policy
    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set
    from scripts.dagger_planner import main

    cache, save = tmp_path / "cache", tmp_path / "student"
    base = ["--cache", str(cache), "--planner", TINY_JSON]
    assert main(["collect", *base, "--round", "0", "--first", "0", "--count", "1"]) == 0
    rec = np.load(cache / "round0" / "lift_00000.npz")
    np.testing.assert_allclose(rec["actions"], np.clip(rec["base_actions"]
                                                       + rec["corrections"], -1, 1))
    assert main(["collect", *base, "--round", "0", "--first", "0", "--count", "1"]) == 0
    assert "0 lifts collected, 1 were there" in capsys.readouterr().out
    assert main(["collect", *base, "--round", "1", "--first", "1", "--count", "1"]) == 2
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(save),
                 "--epochs", "20", "--weight-decay", "1e-3"]) == 0
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(save),
                 "--epochs", "20"]) == 2
    assert "not empty" in capsys.readouterr().err
    # the elite's labels: kept beside the best plan's, fitted with --labels elite; records
    # kept before them are refused for it and fitted on their best plan's as before
    np.testing.assert_array_equal(rec["best_corrections"], rec["corrections"])
    # (TINY's one-member elite of one iteration is its best plan)
    np.testing.assert_allclose(rec["elite_corrections"], rec["corrections"], rtol=0, atol=1e-12)
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "e"),
                 "--epochs", "5", "--labels", "elite"]) == 0
    assert as_policy(str(tmp_path / "e")).model["training"]["labels"] == "elite"
    old = tmp_path / "old" / "round0"
    old.mkdir(parents=True)
    np.savez(old / "lift_00000.npz", **{k: rec[k] for k in rec.files if k not in (
        "best_corrections", "elite_corrections", "stakes")})
    assert main(["fit", "--cache", str(old.parent), "--rounds", "0", "--save",
                 str(tmp_path / "e2"), "--epochs", "5", "--labels", "elite"]) == 2
    assert "1 of 1 lift records were collected before" in capsys.readouterr().err
    assert main(["fit", "--cache", str(old.parent), "--rounds", "0", "--save",
                 str(tmp_path / "e3"), "--epochs", "5", "--weight", "stake"]) == 2
    assert "before their stakes were kept" in capsys.readouterr().err
    assert main(["fit", "--cache", str(old.parent), "--rounds", "0", "--save",
                 str(tmp_path / "e2"), "--epochs", "5"]) == 0
    capsys.readouterr()
    assert np.nanmin(rec["stakes"]) >= 0 and np.nanmax(rec["stakes"]) > 0
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "e4"),
                 "--epochs", "5", "--weight", "stake"]) == 0
    assert as_policy(str(tmp_path / "e4")).model["training"]["weight"] == "stake"
    assert main(["fit", "--cache", str(cache), "--rounds", "5", "--save",
                 str(tmp_path / "s2")]) == 2
    assert "round5 holds no lift records" in capsys.readouterr().err
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save",
                 str(tmp_path / "s3"), "--members", "0"]) == 2
    assert "--members must be >= 1" in capsys.readouterr().err
    for bad, word in ((["--layers", "0"], "layers"), (["--lr", "0"], "lr"),
                      (["--batch-size", "0"], "batch_size")):
        assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save",
                     str(tmp_path / "s3"), *bad]) == 2
        assert f"fit: {word} must be" in capsys.readouterr().err
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "s4"),
                 "--epochs", "5", "--members", "2", "--val-every", "1"]) == 0
    assert "2 network(s)" in capsys.readouterr().out
    two = as_policy(str(tmp_path / "s4"))
    assert len(two.nets) == 2 and two.memory is not None
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "s5"),
                 "--epochs", "5", "--weight", "reference"]) == 0
    assert as_policy(str(tmp_path / "s5")).model["training"]["weight"] == "reference"
    # a residual student: the saved student's corrections plus a network fitted to the
    # labels' departure from them, closer to the labels than the prior alone
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "s6"),
                 "--epochs", "300", "--residual-of", str(save)]) == 0
    res = as_policy(str(tmp_path / "s6"))
    assert res.prior is not None and res.model["training"]["residual_of"] == str(save)
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "s7"),
                 "--residual-of", str(save), "--memory", "liftoff"]) == 2
    assert "reads another memory" in capsys.readouterr().err
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--save", str(tmp_path / "s7"),
                 "--residual-of", str(cache)]) == 2
    assert "not a saved student" in capsys.readouterr().err
    pol = as_policy(str(save))
    assert pol.memory is not None and pol.model["training"]["lifts"] == 1
    # the policy's action is its base's plus the network's prediction on its inputs
    from agents.distill import inputs, predict
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(reward_preset="friction")
    env.reset(seed=0)
    pol.set_observation_spec(env.observation_spec())
    pol.reset(1)
    obs = rec["observations"].astype(np.float64)
    acts = np.concatenate([pol.act(o[None])[:, 0] for o in obs])
    pol.reset(1)
    x = inputs(obs, pol.memory)
    np.testing.assert_allclose(acts, np.clip(rec["base_actions"] + predict(pol.model, x), -1, 1),
                               atol=1e-6)
    y = rec["corrections"]
    res.reset(1)
    np.testing.assert_allclose(res.correction(x), predict(res.model, x))
    np.testing.assert_allclose(predict(res.model, x), predict(pol.model, x)
                               + predict({k: v for k, v in res.model.items() if k != "prior"}, x))
    assert np.mean((predict(res.model, x) - y) ** 2) < 0.5 * np.mean((predict(pol.model, x)
                                                                      - y) ** 2)
    sc = get_scenario_set("train", 2)[1]
    alone = evaluate(pol, [sc], env_id="CraneLift-v1",
                     env_kwargs={"reward_preset": "friction"}, progress=False)[0]
    assert alone["success"] and np.isfinite(alone["fc_energy"])
    assert main(["collect", *base, "--round", "1", "--first", "1", "--count", "1",
                 "--student", str(save), "--beta", "0"]) == 0
    rec1 = np.load(cache / "round1" / "lift_00001.npz")
    # the student flew the whole lift: its lift is the evaluation's
    assert float(rec1["lift_time"]) == pytest.approx(alone["lift_time"])
    assert float(rec1["fc_energy"]) == pytest.approx(alone["fc_energy"], rel=1e-9)
    # what flew each round, against the fixed profile on the same lifts
    assert main(["rounds", "--cache", str(cache), "--rounds", "0,1", "--out",
                 str(tmp_path / "rounds")]) == 0
    with open(tmp_path / "rounds" / "rounds.csv") as fh:
        rows = list(__import__("csv").DictReader(fh))
    assert [r["flown_by"] for r in rows] == ["planner", "student, the planner at beta 0.0"]
    assert float(rows[1]["policy_mean"]) == pytest.approx(alone["fc_energy"])
    # the selection on the evaluation set
    sel = tmp_path / "sel"
    assert main(["select", "--students", str(save), "--n", "2", "--out", str(sel)]) == 0
    with open(sel / "selection.csv") as fh:
        row = next(__import__("csv").DictReader(fh))
    assert row["policy"] == str(save) and row["lifts"] == "2" and row["lost"] == "0"
    assert float(row["lift_time_ratio"]) > 0.9 and row["memory"] == "reading"
    assert main(["select", "--students", str(save), "--n", "2", "--out", str(sel)]) == 2
    assert "holds a selection" in capsys.readouterr().err
    assert main(["select", "--students", str(cache), "--n", "2", "--out",
                 str(tmp_path / "sel2")]) == 2
    assert "saved students" in capsys.readouterr().err
    assert main(["collect", *base, "--round", "0", "--count", "1", "--beta", "2"]) == 2
    assert main(["collect", "--cache", str(cache), "--round", "0", "--planner", "{x"]) == 2
    assert "not JSON" in capsys.readouterr().err
    assert main(["collect", "--cache", str(cache), "--round", "0", "--planner",
                 '{"horizn": 1}']) == 2
    assert "horizn" in capsys.readouterr().err
    for bad, word in (('{"speed": 1}', "unknown reward term 'speed'"), ("[2]", "JSON object"),
                      ("{x", "Expecting")):
        assert main(["collect", *base, "--round", "0", "--count", "1", "--weights", bad]) == 2
        assert word in capsys.readouterr().err
    # the planner maximises the reward with the weights given: progress worth 50 times more
    # makes it hoist no slower, and the round records them
    fast = tmp_path / "fast"
    assert main(["collect", "--cache", str(fast), "--planner", TINY_JSON, "--round", "0",
                 "--count", "1", "--weights", '{"progress": 50.0}']) == 0
    quick = np.load(fast / "round0" / "lift_00000.npz")
    assert json.loads((fast / "round0" / "collect.json").read_text())["weights"] == (
        '{"progress": 50.0}')
    k = min(len(quick["actions"]), len(rec["actions"]))
    assert np.abs(quick["actions"][:k] - rec["actions"][:k]).max() > 1e-3
    assert float(quick["lift_time"]) <= float(rec["lift_time"])


def test_ensemble_applies_the_mean_correction_and_the_script_combines_students(tmp_path, capsys):
    """An ensemble's correction is the mean of its members' (predict and the policy alike);
    members taking other inputs or correcting another base are refused by name; `fit
    --members` and `combine` save ensembles that load back through as_policy."""
    import agents  # noqa: F401
    from agents.distill import DistilledPolicy, ensemble, fit, predict
    from baselines.base import as_policy
    from baselines.tuning_v1 import load_tuned_v1
    from crane_env.envs.lift_v1 import CraneLiftV1Env
    from scripts.dagger_planner import main

    rng = np.random.default_rng(3)
    x = rng.normal(size=(200, 40))
    y = 0.1 * np.tanh(x[:, 0] - 0.5 * x[:, 3])
    a, b = fit(x, y, hidden=8, epochs=30, seed=0), fit(x, y, hidden=4, epochs=30, seed=1)
    both = ensemble([a, b])
    pa, pb = predict(a, x), predict(b, x)
    assert np.abs(pa - pb).max() > 1e-4  # two different members
    np.testing.assert_allclose(predict(both, x), 0.5 * (pa + pb), rtol=1e-12)
    # nested ensembles flatten into their members
    np.testing.assert_allclose(predict(ensemble([both, a]), x), (2 * pa + pb) / 3, rtol=1e-12)
    with pytest.raises(ValueError, match="same inputs"):
        ensemble([a, fit(x[:, :39], y, hidden=4, epochs=2)])
    with pytest.raises(ValueError, match="same inputs"):
        ensemble([a, {**b, "memory": {"kind": "liftoff"}}])
    base = load_tuned_v1("friction")
    env = CraneLiftV1Env(reward_preset="friction")
    obs, _ = env.reset(seed=0)
    pols = []
    for k, m in enumerate((a, b)):
        pols.append(DistilledPolicy(m, base.NAME, dict(base.params)))
        pols[-1].save(tmp_path / f"m{k}")
    # the policy: base + mean correction, clipped
    ens = DistilledPolicy(both, base.NAME, dict(base.params))
    seen = [obs]
    for p in (ens, *pols):
        p.set_observation_spec(env.observation_spec())
        p.reset(1)
    for _ in range(30):
        obs, *_ = env.step(ens.act(obs[None])[0])
        seen.append(obs)
    o = np.array(seen, dtype=np.float64)
    ens.reset(1)
    for p in pols:
        p.reset(1)
    got = np.concatenate([ens.act(r[None])[:, 0] for r in o])
    ma = np.concatenate([pols[0].act(r[None])[:, 0] for r in o])
    mb = np.concatenate([pols[1].act(r[None])[:, 0] for r in o])
    # each member's act is clip(base + its own correction): where neither is clipped (the
    # acceleration from rest) the ensemble's is their mean
    free = (np.abs(ma) < 0.999) & (np.abs(mb) < 0.999)
    assert free.sum() >= 10
    np.testing.assert_allclose(got[free], 0.5 * (ma + mb)[free], atol=2e-6)
    # combine: from saved students, read back by path
    assert main(["combine", "--students", f"{tmp_path / 'm0'},{tmp_path / 'm1'}", "--save",
                 str(tmp_path / "ens")]) == 0
    back = as_policy(str(tmp_path / "ens"))
    assert len(back.nets) == 2
    np.testing.assert_allclose(predict(back.model, x), predict(both, x), rtol=1e-12)
    assert main(["combine", "--students", f"{tmp_path / 'm0'},{tmp_path / 'm1'}", "--save",
                 str(tmp_path / "ens")]) == 2
    assert "not empty" in capsys.readouterr().err
    assert main(["combine", "--students", str(tmp_path / "m0"), "--save",
                 str(tmp_path / "e1")]) == 2
    assert "two or more" in capsys.readouterr().err
    from baselines.profiles import TwoPhase

    other = DistilledPolicy(b, "two_phase", dict(TwoPhase().params))
    other.save(tmp_path / "m2")
    assert main(["combine", "--students", f"{tmp_path / 'm0'},{tmp_path / 'm2'}", "--save",
                 str(tmp_path / "e2")]) == 2
    assert "different base profiles" in capsys.readouterr().err


def test_sample_weights_decide_between_contradicting_labels():
    """Two labels for the same inputs: the uniform fit lands between them, a fit weighing
    only the first set reproduces it; bad weights are refused by name."""
    from agents.distill import fit, predict

    rng = np.random.default_rng(5)
    x = np.tile(rng.normal(size=(100, 6)), (2, 1))
    y = np.concatenate([np.full(100, 0.1), np.full(100, -0.1)])
    w = np.concatenate([np.ones(100), np.zeros(100)])
    even = predict(fit(x, y, hidden=8, epochs=300), x[:100])
    first = fit(x, y, hidden=8, epochs=300, sample_weight=w)
    assert np.abs(even).max() < 0.03
    np.testing.assert_allclose(predict(first, x[:100]), 0.1, atol=0.02)
    assert first["target_var"] == pytest.approx(0.0, abs=1e-12)  # (the weighted labels agree)
    for bad in (w[:10], -w, 0 * w, np.full(200, np.nan)):
        with pytest.raises(ValueError, match="sample_weight"):
            fit(x, y, epochs=1, sample_weight=bad)


def test_deeper_silu_minibatch_student_learns_and_round_trips(tmp_path):
    """Three SiLU layers fitted in seeded minibatches learn a smooth map a linear fit cannot
    (explained variance on unseen inputs), repeat exactly from the seed, survive save/load,
    and bad settings are refused by name. A model saved without the new keys loads as the
    two tanh layers it was."""
    from agents.distill import DistilledPolicy, _load_net, fit, predict
    from baselines.tuning_v1 import load_tuned_v1

    rng = np.random.default_rng(2)
    x = rng.normal(size=(4000, 5))
    y = 0.2 * np.sin(2.0 * x[:, 0]) * np.tanh(x[:, 1])
    kw = dict(hidden=32, layers=3, activation="silu", batch_size=256, epochs=30, lr=3e-3)
    m = fit(x[:3000], y[:3000], **kw)
    err = predict(m, x[3000:]) - y[3000:]
    assert 1.0 - err.var() / y[3000:].var() > 0.9
    lin = np.linalg.lstsq(np.c_[x[:3000], np.ones(3000)], y[:3000], rcond=None)[0]
    lin_err = np.c_[x[3000:], np.ones(1000)] @ lin - y[3000:]
    assert 1.0 - lin_err.var() / y[3000:].var() < 0.2
    np.testing.assert_array_equal(predict(fit(x[:3000], y[:3000], **kw), x[3000:3010]),
                                  predict(m, x[3000:3010]))
    assert (m["layers"], m["activation"]) == (3, "silu")
    base = load_tuned_v1("friction")
    d = DistilledPolicy(m, base.NAME, dict(base.params)).save(tmp_path / "s")
    np.testing.assert_array_equal(predict(DistilledPolicy.load(d).model, x[:5]),
                                  predict(m, x[:5]))
    old = fit(x[:200], y[:200], hidden=4, epochs=2)
    legacy = {k: v for k, v in old.items() if k not in ("layers", "activation")}
    assert len(list(_load_net(legacy).parameters())) == 6  # two hidden layers and the output
    for bad, match in (({"layers": 0}, "layers"), ({"activation": "relu"}, "activation"),
                       ({"batch_size": 0}, "batch_size"), ({"hidden": 0}, "hidden")):
        with pytest.raises(ValueError, match=match):
            fit(x[:10], y[:10], epochs=1, **bad)


def test_ppo_residual_on_a_distilled_student(tmp_path):
    """A residual agent on a saved student: the run records the student's digest, the
    harness applies clip(student + scale * agent) as training did, and a changed student
    file is refused by name when the agent is loaded."""
    import yaml
    from conftest import normalised_as_in_training, tiny_v1_ppo

    from agents.distill import DistilledPolicy, fit
    from agents.envs import make_fixed_vec_env, wrap_residual
    from agents.policy import SB3Policy
    from agents.train import load_train_config, train
    from baselines.scenario_sets import get_scenario_set
    from baselines.tuning_v1 import load_tuned_v1
    from crane_env.errors import ConfigError
    from crane_env.io import file_sha256

    rng = np.random.default_rng(1)
    base = load_tuned_v1("friction")
    student = DistilledPolicy(fit(rng.normal(size=(64, 40)), rng.uniform(-0.1, 0.1, 64),
                                  hidden=4, epochs=3), base.NAME, dict(base.params))
    sdir = student.save(tmp_path / "student")
    cfg = tiny_v1_ppo(residual={"baseline": str(sdir), "scale": 0.15})
    run = train(load_train_config(None, "ppo", cfg), seed=0, out=tmp_path / "run", verbose=0)
    spec = yaml.safe_load((run / "config.yaml").read_text())["config"]["residual"]
    assert spec["family"] == "distilled"
    assert spec["student_sha256"] == file_sha256(sdir / "distilled.pt")
    pol = SB3Policy(run)
    assert isinstance(pol.base, DistilledPolicy) and pol.residual_scale == 0.15
    scen = get_scenario_set("heldout", 2)
    venv = wrap_residual(make_fixed_vec_env(scen, id="CraneLift-v1", reward_preset="friction",
                                            max_episode_steps=200), spec)
    vn = normalised_as_in_training(run, venv, pol, 2)
    ref = DistilledPolicy.load(sdir)
    ref.set_observation_spec(venv.unwrapped.task.observation_spec(0))
    ref.reset(2)
    for _ in range(10):
        raw = vn.get_original_obs()
        agent, _ = pol.model.predict(pol.normalize(raw), deterministic=True)
        expect = np.clip(ref.act(raw)[:, 0].astype(np.float64)
                         + 0.15 * np.clip(agent[:, 0], -1, 1), -1, 1)
        np.testing.assert_allclose(pol.act(raw)[:, 0], expect, atol=1e-6)
        vn.step(agent)
    # another student under the same name: the agent corrects the one it was trained on
    DistilledPolicy(fit(rng.normal(size=(64, 40)), rng.uniform(-0.1, 0.1, 64), hidden=4,
                        epochs=3), base.NAME, dict(base.params)).save(sdir)
    with pytest.raises(ConfigError, match="restore the student it was trained on"):
        SB3Policy(run)


def test_replayed_teacher_is_its_lift_again_and_the_replay_script(tmp_path, capsys):
    """ReplayPolicy flies recorded actions open loop: on the recorded lift it gives that
    lift's F+C to the last digit, the fallback after the sequence; replay_teacher.py tabulates
    the saving on the lift and on copies with the centre of mass moved, and refuses a round a
    student flew."""
    import csv

    from baselines.scenario_sets import get_scenario_set
    from baselines.sensitivity import ReplayPolicy, perturbed_runs
    from scripts.dagger_planner import main as dagger
    from scripts.replay_teacher import main

    cache = tmp_path / "cache"
    assert dagger(["collect", "--cache", str(cache), "--planner", TINY_JSON, "--round", "0",
                   "--first", "0", "--count", "1"]) == 0
    rec = np.load(cache / "round0" / "lift_00000.npz")
    sc = get_scenario_set("train", 1)[0]
    kw = {"reward_preset": "friction"}
    rows = perturbed_runs(ReplayPolicy(rec["actions"], "tuned_v1_friction"), sc, kind="com",
                          size=0.002, k=3, env_kwargs=kw)
    assert rows[0]["fc_energy"] == pytest.approx(float(rec["fc_energy"]), rel=1e-12)
    assert rows[0]["lift_time"] == pytest.approx(float(rec["lift_time"]), abs=1e-9)
    assert rows[1]["fc_energy"] != rows[0]["fc_energy"]  # another lift
    prof = perturbed_runs("tuned_v1_friction", sc, kind="com", size=0.002, k=3, env_kwargs=kw)
    # step by step: the sequence, then the fallback's action; a lift start restarts it
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(reward_preset="friction")
    env.reset(seed=0)
    spec = env.observation_spec()
    pol = ReplayPolicy([0.1, 0.2, 0.3], "full_speed")
    pol.set_observation_spec(spec)
    pol.reset(2)
    obs = np.zeros((2, len(spec.names)))
    ti = spec.names.index("time_fraction")
    got = []
    for t in (0.0, 0.01, 0.02, 0.03, 0.04):
        obs[:, ti] = t
        got.append(pol.act(obs)[:, 0])
    obs[1, ti] = 0.0  # row 1's next lift
    got.append(pol.act(obs)[:, 0])
    np.testing.assert_allclose(np.array(got), [[0.1, 0.1], [0.2, 0.2], [0.3, 0.3], [1, 1],
                                               [1, 1], [1, 0.1]], rtol=1e-6)
    with pytest.raises(ValueError, match="non-empty"):
        ReplayPolicy([], "tuned_v1_friction")
    out = tmp_path / "replay"
    assert main(["--cache", str(cache), "--round", "0", "--sizes", "0.002", "--k", "3",
                 "--out", str(out)]) == 0
    table = list(csv.DictReader(open(out / "replay.csv")))
    assert [float(r["com_shift_mm"]) for r in table] == [0.0, 2.0]
    assert float(table[0]["saving_kJ"]) == pytest.approx(rows[0]["fc_energy"]
                                                         - prof[0]["fc_energy"], rel=1e-5)
    assert float(table[0]["kept"]) == 1.0
    assert main(["--cache", str(cache), "--round", "0", "--out", str(out)]) == 2
    assert "holds a table" in capsys.readouterr().err
    assert main(["--cache", str(cache), "--round", "0", "--sizes", "-1", "--out",
                 str(tmp_path / "r2")]) == 2
    assert main(["--cache", str(cache), "--round", "3", "--out", str(tmp_path / "r3")]) == 2
    assert "holds no lift records" in capsys.readouterr().err


def test_correction_replay_adds_each_rows_sequence_and_the_transfer_script(tmp_path):
    """CorrectionReplayPolicy: a row given the planner's recorded corrections flies the
    planner's lift again, a row given zeros the profile's own lift, in the same batch; a
    batch of another size is refused. transfer_teacher.py: the nearest scenario of a
    library's own member is itself, and its table's rows are the means of its per-lift
    rows."""
    import csv

    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set
    from baselines.sensitivity import CorrectionReplayPolicy
    from scripts.dagger_planner import main as dagger
    from scripts.transfer_teacher import main, nearest

    cache = tmp_path / "cache"
    assert dagger(["collect", "--cache", str(cache), "--planner", TINY_JSON, "--round", "0",
                   "--first", "0", "--count", "2"]) == 0
    rec = np.load(cache / "round0" / "lift_00000.npz")
    train = get_scenario_set("train", 2)
    kw = {"env_id": "CraneLift-v1", "env_kwargs": {"reward_preset": "friction"},
          "progress": False}
    pol = CorrectionReplayPolicy([rec["corrections"], np.zeros(3)], "tuned_v1_friction")
    rows = evaluate(pol, [train[0], train[0]], batch=2, **kw)
    fc = [r["friction_energy"] + r["contact_energy"] for r in rows]
    assert fc[0] == pytest.approx(float(rec["fc_energy"]), rel=1e-9)
    prof = evaluate("tuned_v1_friction", [train[0]], **kw)[0]
    assert fc[1] == pytest.approx(prof["friction_energy"] + prof["contact_energy"], rel=1e-12)
    assert fc[0] != pytest.approx(fc[1], rel=1e-6)
    with pytest.raises(ValueError, match="2 sequences"):
        evaluate(pol, [train[0]] * 3, batch=3, **kw)
    with pytest.raises(ValueError, match="non-empty"):
        CorrectionReplayPolicy([[]], "tuned_v1_friction")
    heldout = get_scenario_set("heldout", 5)
    np.testing.assert_array_equal(nearest(heldout, heldout[::-1]), [4, 3, 2, 1, 0])
    out = tmp_path / "transfer"
    assert main(["--cache", str(cache), "--n", "3", "--out", str(out)]) == 0
    table = list(csv.DictReader(open(out / "transfer.csv")))
    lifts = list(csv.DictReader(open(out / "lifts.csv")))
    assert [r["corrections_from"] for r in table] == ["nearest", "random", "mean"]
    for row in table:
        d = [float(x["dFC_kJ"]) for x in lifts if x["corrections_from"] == row["corrections_from"]]
        assert len(d) == 3 and float(row["dFC_kJ"]) == pytest.approx(np.mean(d), abs=1e-3)
    assert main(["--cache", str(cache), "--n", "3", "--out", str(out)]) == 2
    assert main(["--cache", str(cache), "--n", "1", "--out", str(tmp_path / "o")]) == 2


def test_saving_timeline_accumulates_to_the_lifts_saving(tmp_path):
    """saving_timeline.py: the profile against itself saves nothing at any time; the planner's
    saving after the lift's end is its recorded F+C minus the profile's on the lift; the
    saving is accumulated (0 before the first step); bad times and a round a student flew
    are refused, an existing table kept."""
    import csv

    from baselines.evaluate import evaluate
    from baselines.scenario_sets import get_scenario_set
    from scripts.dagger_planner import main as dagger
    from scripts.saving_timeline import main

    cache = tmp_path / "cache"
    assert dagger(["collect", "--cache", str(cache), "--planner", TINY_JSON, "--round", "0",
                   "--first", "0", "--count", "1"]) == 0
    out = tmp_path / "timeline"
    assert main(["--cache", str(cache), "--policy", "tuned_v1_friction", "--times",
                 "0.05,1,5,40", "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "timeline.csv")))
    assert [float(r["time_s"]) for r in rows] == [0.05, 1.0, 5.0, 40.0]
    assert all(float(r["tuned_v1_friction_kJ"]) == 0.0 for r in rows)
    assert float(rows[0]["planner_kJ"]) == 0.0  # (no contact energy before the first step)
    rec = np.load(cache / "round0" / "lift_00000.npz")
    prof = evaluate("tuned_v1_friction", get_scenario_set("train", 1), env_id="CraneLift-v1",
                    env_kwargs={"reward_preset": "friction"}, progress=False)[0]
    assert float(rows[-1]["planner_kJ"]) == pytest.approx(
        float(rec["fc_energy"]) - (prof["friction_energy"] + prof["contact_energy"]),
        abs=1e-5)
    assert main(["--cache", str(cache), "--out", str(out)]) == 2
    assert main(["--cache", str(cache), "--times", "0,-1", "--out", str(tmp_path / "o")]) == 2


def fly_alone(pol, scenario, steps: int) -> list[float]:
    """The actions of ``pol`` flying the first ``steps`` control steps of ``scenario`` alone
    (a friction-preset CraneLift-v1 env)."""
    from crane_env.envs.lift_v1 import CraneLiftV1Env

    env = CraneLiftV1Env(reward_preset="friction")
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    pol.set_observation_spec(env.observation_spec())
    pol.reset(1)
    out = []
    for _ in range(steps):
        a = pol.act(obs[None])
        out.append(float(a[0, 0]))
        obs, *_ = env.step(a[0])
    return out


def test_policy_improvement_teacher_starts_from_the_student():
    """Planner(continue_with=student): the student flies every rollout, the candidates add
    their change over the first `window` s. With no change allowed the teacher's actions are
    the student's own (those of the student flying the lift alone); with room to change it
    departs from them. Settings that cannot work are refused."""
    from pathlib import Path

    from agents.distill import DistilledPolicy

    student = str(Path(__file__).parents[1] / "docs/agents_v1/friction/dagger_liftoff/student")
    kw = dict(horizon=1.0, replan=0.5, knots=2, candidates=3, elite=1, iterations=1,
              base="tuned_v1_friction", oracle=False, sigma=0.15, load_estimator="default",
              continue_with=student, window=0.5)
    steps = 25
    alone = fly_alone(DistilledPolicy.load(student), MEDIUM, steps)
    same = plan_lift(MEDIUM, Planner(**kw, delta_max=1e-9), {"reward_preset": "friction"},
                     max_steps=steps)
    np.testing.assert_allclose(same["actions"], alone, atol=1e-5)
    free = plan_lift(MEDIUM, Planner(**kw), {"reward_preset": "friction"}, max_steps=steps)
    assert np.abs(free["actions"] - np.array(alone)).max() > 1e-3
    with pytest.raises(ValueError, match="needs a base profile"):
        Planner(continue_with=student)
    with pytest.raises(ValueError, match=r"window must lie in \[replan, horizon\)"):
        Planner(**{**kw, "window": 1.0})


def test_shipped_student_configs_fine_tune_committed_students():
    """The PPO configs that fine-tune a distilled student load and name a student that is
    committed (a saved DistilledPolicy of the doc tables), with the same settings otherwise."""
    from pathlib import Path

    from agents.distill import DistilledPolicy
    from agents.train import load_train_config

    root = Path(__file__).resolve().parent.parent
    cfgs = {}
    for name in ("ppo_v1_friction_student", "ppo_v1_friction_own_flights"):
        cfg = load_train_config(root / "configs" / "agents" / f"{name}.yaml", "ppo")
        base = root / cfg["residual"]["baseline"]
        assert DistilledPolicy.looks_like(base), base
        assert DistilledPolicy.load(base).model["memory"]["kind"] == "liftoff"
        cfgs[name] = cfg
    a, b = (cfgs[n] for n in cfgs)
    assert a["residual"]["scale"] == b["residual"]["scale"] == 0.15
    assert a["residual"]["baseline"] != b["residual"]["baseline"]
    assert {k: v for k, v in a.items() if k != "residual"} == {
        k: v for k, v in b.items() if k != "residual"}


def test_ship_lookahead_foretells_the_cells_motion_and_a_residual_reads_its_prior(tmp_path):
    """ShipLookahead's look-aheads are where the cell will be: the observed ship offset and
    velocity tau seconds later (sinusoidal motion, exactly but for the observation's float32);
    its time to the rim at the full-speed hoist is the time the lift then takes to end, within
    a tenth. A residual fitted with it on a lift-off student reads the student on the leading
    inputs; a student of another memory is refused as its prior."""
    from pathlib import Path

    from agents.distill import (
        DistilledPolicy,
        LiftoffMemory,
        ShipLookahead,
        inputs,
        memory_from_dict,
        predict,
    )
    from baselines.planner import _cont_inputs
    from crane_env.envs.lift_v1 import CraneLiftV1Env
    from scripts.dagger_planner import main

    sc = Scenario(cargo_mass=12000.0, ship_amplitude=(0.03, 0.02, 0.0),
                  ship_frequency=(0.2, 0.35, 0.3), ship_phase=(0.4, -1.1, 0.0))
    env = CraneLiftV1Env(reward_preset="friction")
    obs, _ = env.reset(seed=0, options={"scenario": sc})
    spec = env.observation_spec()
    seen = [obs]
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(np.array([1.0], dtype=np.float32))
        seen.append(obs)
        done = term or trunc
    seen = np.array(seen, dtype=np.float64)
    mem = ShipLookahead()
    mem.set_observation_spec(spec)
    f = mem.ship_features(seen)
    assert f.shape == (len(seen), ShipLookahead.DIM - LiftoffMemory.DIM)
    dt = env.task.control_period
    x, y = spec.physical(seen, "ship_x"), spec.physical(seen, "ship_y")
    vx, vy = spec.physical(seen, "ship_vx"), spec.physical(seen, "ship_vy")
    n_tau = len(ShipLookahead.TAUS) + 1
    for j, tau in enumerate(ShipLookahead.TAUS):
        k = round(tau / dt)
        for a, (pos, vel) in enumerate(((x, vx), (y, vy))):
            col = 2 * (a * n_tau + j)
            np.testing.assert_allclose(f[:-k, col], pos[k:] - pos[:-k], rtol=0, atol=2e-6)
            np.testing.assert_allclose(f[:-k, col + 1], vel[k:], rtol=0, atol=2e-6)
    assert np.abs(f[:, 0]).max() > 0.01  # (the cell does move that much in half a second)
    to_rim = f[:, -1]
    mid = len(seen) // 2  # (the hoist at full speed by then)
    assert to_rim[mid] == pytest.approx((len(seen) - 1 - mid) * dt, rel=0.1)
    assert (np.diff(to_rim[mid:]) <= 1e-9).all() and to_rim[-1] < 0.5
    # a residual with the look-ahead on the lift-off student: prior(x[:, :44]) + residual(x)
    student = Path(__file__).parents[1] / "docs/agents_v1/friction/dagger_liftoff/student"
    prior = DistilledPolicy.load(student)
    rec = {"observations": seen[:-1].astype(np.float32),
           "corrections": np.linspace(-0.1, 0.2, len(seen) - 1),
           "actions": np.ones(len(seen) - 1), "base_actions": np.ones(len(seen) - 1),
           "fc_energy": np.float64(1.0), "lift_time": np.float64(15.0),
           "success": np.bool_(True), "wall_time": np.float64(1.0),
           "train_index": np.int64(0)}
    cache = tmp_path
    (cache / "round0").mkdir()
    np.savez(cache / "round0" / "lift_00000.npz", **rec)
    out = cache / "ship"
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--memory", "liftoff_ship",
                 "--residual-of", str(student), "--epochs", "30", "--save", str(out)]) == 0
    res = DistilledPolicy.load(out)
    assert isinstance(res.memory, ShipLookahead) and res.model["n_in"] == 40 + mem.DIM
    res.set_observation_spec(spec)
    xin = inputs(seen[:-1], res.memory)
    lift = inputs(seen[:-1], LiftoffMemory())
    np.testing.assert_allclose(xin[:, :lift.shape[1]], lift)
    own = {k: v for k, v in res.model.items() if k != "prior"}
    np.testing.assert_allclose(predict(res.model, xin),
                               predict(own, xin) + predict(prior.model, lift), atol=1e-12)
    res.reset(1)
    np.testing.assert_allclose(res.correction(xin), predict(res.model, xin), atol=1e-6)
    # the planner's continuing student computes the look-ahead on each rollout's observation
    rows = _cont_inputs(seen[5:8], xin[:1, 40:], res.memory)
    np.testing.assert_allclose(rows[:, 40:40 + LiftoffMemory.DIM],
                               np.repeat(xin[:1, 40:40 + LiftoffMemory.DIM], 3, axis=0))
    np.testing.assert_allclose(rows[:, 40 + LiftoffMemory.DIM:], f[5:8])
    assert main(["fit", "--cache", str(cache), "--rounds", "0", "--memory", "reading",
                 "--residual-of", str(out), "--epochs", "5", "--save",
                 str(cache / "bad")]) == 2
    with pytest.raises(ValueError, match="look-aheads"):
        memory_from_dict({**res.model["memory"], "taus": [1.0]})


def test_agree_correlates_two_teachers_changes_on_the_same_flights(tmp_path, capsys):
    """dagger_planner.py agree: the correlation of the two rounds' label minus the flown
    correction, per label kind, against numpy on hand-made records; other flights refused."""
    from scripts.dagger_planner import main

    rng = np.random.default_rng(3)
    obs = [rng.normal(size=(n, 40)) for n in (30, 50)]
    act = [rng.uniform(-1, 1, size=(n, 1)).astype(np.float32) for n in (30, 50)]
    base = [a[:, 0] - 0.1 for a in act]
    common = [rng.normal(size=n) for n in (30, 50)]
    changes = {}
    for name, rnd in (("a", 2), ("b", 5)):
        d = tmp_path / name / f"round{rnd}"
        d.mkdir(parents=True)
        changes[name] = []
        for k, (o, a, b, c) in enumerate(zip(obs, act, base, common, strict=True)):
            best = c + rng.normal(size=len(c))
            elite = c + 0.3 * rng.normal(size=len(c))
            changes[name].append((best, elite))
            flown = a[:, 0] - b
            np.savez(d / f"lift_{10 + k:05d}.npz", observations=o, actions=a, base_actions=b,
                     best_corrections=flown + best, elite_corrections=flown + elite,
                     train_index=10 + k)
    a, b = f"{tmp_path / 'a'}:2", f"{tmp_path / 'b'}:5"
    assert main(["agree", a, b]) == 0
    out = capsys.readouterr().out
    assert "2 lifts (10-11), 80 states, flown the same way" in out
    for j, name in ((0, "best plan"), (1, "elite")):
        x, y = (np.concatenate([c[j] for c in changes[s]]) for s in ("a", "b"))
        r = np.corrcoef(x, y)[0, 1]
        assert f"{name} labels: the teachers' changes to the flown correction correlate {r:.3f}" in out
    assert 0.4 < np.corrcoef(*(np.concatenate([c[1] for c in changes[s]]) for s in "ab"))[0, 1]
    # refusals: not CACHE:ROUND, another round number, other flights
    assert main(["agree", str(tmp_path / "a"), b]) == 2
    assert "CACHE:ROUND" in capsys.readouterr().err
    assert main(["agree", f"{tmp_path / 'a'}:3", b]) == 2
    assert "holds no lift records" in capsys.readouterr().err
    f = tmp_path / "b" / "round5" / "lift_00011.npz"
    z = dict(np.load(f))
    z["actions"] = z["actions"] + np.float32(0.01)
    np.savez(f, **z)
    assert main(["agree", a, b]) == 2
    assert "lift 11 was not flown the same way" in capsys.readouterr().err
