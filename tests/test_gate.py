"""The lift-off gate on a distilled student (agents.gate, scripts/gate_student.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
STUDENT = ROOT / "docs" / "agents_v1" / "friction" / "own_flights" / "r10_elite_stake"


def _fly(policy, n=4, steps=60, seed=30_000):
    """Actions of ``policy`` and whether the lift-off reading was there, over ``steps`` steps
    of ``n`` drawn training lifts; the env is stepped with the policy's actions."""
    from baselines.scenario_sets import get_scenario_set
    from crane_env.envs.vector import CraneLiftV1VectorEnv

    env = CraneLiftV1VectorEnv(num_envs=n, reward_preset="friction")
    obs, _ = env.reset(seed=seed, options={"scenario": get_scenario_set("train", n, seed=seed)})
    policy.set_observation_spec(env.observation_spec(0))
    policy.reset(n)
    acts, observations = [], []
    for _ in range(steps):
        a = policy.act(obs)
        acts.append(a[:, 0].copy())
        observations.append(obs.copy())
        obs, *_ = env.step(a)
    _fly.spec = env.observation_spec(0)
    return np.array(acts), np.array(observations)


def test_fixed_scales_fly_the_student_and_its_base_from_the_reading_on():
    from agents.distill import DistilledPolicy
    from agents.gate import GatedStudent

    student = DistilledPolicy.load(STUDENT)
    a_student, obs = _fly(student)
    a_one, obs_one = _fly(GatedStudent(DistilledPolicy.load(STUDENT), fixed=1.0))
    assert np.array_equal(a_one, a_student) and np.array_equal(obs_one, obs)

    gated = GatedStudent(DistilledPolicy.load(STUDENT), fixed=0.0, record=True)
    a_zero, obs_zero = _fly(gated)
    # the reading's step per row: the first step whose memory says there is a reading
    reader = DistilledPolicy.load(STUDENT).memory
    reader.reset(4)
    flags = np.array([reader.features(o)[:, 0] > 0.5 for o in obs_zero])
    first = flags.argmax(axis=0)
    assert flags.any(axis=0).all() and (first > 0).all()
    for i in range(4):
        k = first[i]
        # before the reading the two flights are the student's
        assert np.array_equal(a_zero[:k, i], a_student[:k, i])
        # from it on, the base profile's action on the observation flown
        base = DistilledPolicy.load(STUDENT).base
        base.set_observation_spec(_fly.spec)
        base.reset(1)
        want = [np.clip(base.act(o[i][None].astype(np.float64))[0, 0], -1, 1) for o in obs_zero]
        assert np.allclose(a_zero[k:, i], np.array(want, dtype=np.float32)[k:], atol=0)
        assert not np.array_equal(a_zero[k:, i], a_student[k:, i])  # the correction is gone
        # the inputs at the decision are the student's inputs on that step
        assert np.array_equal(gated.decisions[i][:obs.shape[2]], obs_zero[k, i])
        assert gated.decisions[i][obs.shape[2]] == 1.0
    assert sorted(gated.decisions) == [0, 1, 2, 3]


def test_the_gate_picks_the_scale_predicted_to_cost_least(tmp_path):
    import agents  # noqa: F401  (registers the loader)
    from agents.distill import DistilledPolicy, fit
    from agents.gate import GatedStudent
    from baselines.base import as_policy

    student = DistilledPolicy.load(STUDENT)
    n_in = int(student.model["n_in"])
    rng = np.random.default_rng(0)
    x = rng.normal(size=(512, n_in))
    # scale 0 costs x0 kJ more than the student, scale 0.5 half of -x1
    models = {"0.0": fit(x, x[:, 0], limit=5.0, hidden=32, epochs=300),
              "0.5": fit(x, -0.5 * x[:, 1], limit=5.0, hidden=32, epochs=300)}
    gate = {"scales": [0.0, 0.5, 1.0], "models": models, "margin": 0.25}
    g = GatedStudent(student, gate)
    probe = np.zeros((4, n_in))
    probe[0, 0] = -2.0  # scale 0 saves 2 kJ
    probe[1, 1] = 2.0  # scale 0.5 saves 1 kJ
    probe[2, 0], probe[2, 1] = -1.0, 3.0  # both save; 0.5 saves more (1.5 against 1)
    probe[3, 0], probe[3, 1] = 0.1, -0.1  # neither saves more than the margin: the student
    assert list(g.choose(probe)) == [0.0, 0.5, 0.5, 1.0]

    g.save(tmp_path / "gated")
    back = as_policy(str(tmp_path / "gated"))
    assert isinstance(back, GatedStudent) and back.name == "gated"
    assert list(back.choose(probe)) == [0.0, 0.5, 0.5, 1.0]
    from agents.envs import student_path
    with pytest.raises(ValueError, match="is a gated student"):  # not silently the student
        student_path(str(tmp_path / "gated"))
    a, _ = _fly(back, n=2, steps=30)
    b, _ = _fly(GatedStudent(DistilledPolicy.load(STUDENT), gate), n=2, steps=30)
    assert np.array_equal(a, b)
    # the gate belongs to its student: another student's weights are refused by name
    (tmp_path / "gated" / "distilled.pt").write_bytes(
        (tmp_path / "gated" / "distilled.pt").read_bytes() + b"\0")
    with pytest.raises(ValueError, match="fitted on the student of digest"):
        GatedStudent.load(tmp_path / "gated")
    # a fixed scale saves and loads as one
    GatedStudent(DistilledPolicy.load(STUDENT), fixed=1.25).save(tmp_path / "x125")
    back = as_policy(str(tmp_path / "x125"))
    assert back.fixed == 1.25 and back.gate is None and list(back.choose(probe)) == [1.25] * 4


def test_bad_gates_and_scales_are_refused_by_name():
    from agents.distill import DistilledPolicy
    from agents.gate import GatedStudent, check_scales

    student = DistilledPolicy.load(STUDENT)
    for bad in ([1.0], [0.0, 0.5], [0.0, 1.0, 1.0], [-0.5, 1.0], [1.0, 2.5], [float("nan"), 1.0],
                ["a", 1.0]):
        with pytest.raises(ValueError, match="gate scales must"):
            check_scales(bad)
    with pytest.raises(ValueError, match="either a gate or a fixed scale"):
        GatedStudent(student)
    with pytest.raises(ValueError, match="no regression for scale"):
        GatedStudent(student, {"scales": [0.0, 1.0], "models": {}, "margin": 0.0})
    with pytest.raises(ValueError, match="fixed scale must be in"):
        GatedStudent(student, fixed=3.0)
    from agents.distill import fit

    plain = DistilledPolicy(fit(np.zeros((8, 40)), np.zeros(8), epochs=1), student.base_family,
                            student.base_params)
    with pytest.raises(ValueError, match="lift-off reading as memory"):
        GatedStudent(plain, fixed=0.0)


def test_gate_script_flies_fits_and_refuses(tmp_path, capsys):
    import agents  # noqa: F401
    from agents.gate import GatedStudent
    from baselines.base import as_policy
    from scripts.gate_student import main

    out = {}
    for s in ("0", "1"):
        out[s] = tmp_path / f"x{s}.npz"
        assert main(["fly", "--student", str(STUDENT), "--scale", s, "--seed", "40000",
                     "--n", "12", "--out", str(out[s])]) == 0
    text = capsys.readouterr().out
    assert "12 succeeded, 12 decided" in text
    f1 = np.load(out["1"])
    assert np.isfinite(f1["x"]).all() and f1["fc"].shape == (12,)
    with pytest.raises(SystemExit, match="exists"):
        main(["fly", "--student", str(STUDENT), "--scale", "0", "--n", "2", "--out",
              str(out["0"])])
    with pytest.raises(SystemExit, match="overlap the reserved lifts"):
        main(["fly", "--student", str(STUDENT), "--scale", "0", "--seed", "9990", "--n", "20",
              "--out", str(tmp_path / "r.npz")])
    with pytest.raises(SystemExit, match="gate scales must"):
        main(["fly", "--student", str(STUDENT), "--scale", "5", "--out", str(tmp_path / "s.npz")])
    save = tmp_path / "gated"
    assert main(["fit", "--student", str(STUDENT), "--flights", str(out["0"]), str(out["1"]),
                 "--save", str(save), "--check", "4", "--epochs", "5", "--hidden", "8",
                 "--batch-size", "4"]) == 0
    text = capsys.readouterr().out
    assert "12 lifts" in text and "the gate (margin 0 kJ) on them" in text
    assert isinstance(as_policy(str(save)), GatedStudent)
    with pytest.raises(SystemExit, match="exists"):
        main(["fit", "--student", str(STUDENT), "--flights", str(out["0"]), str(out["1"]),
              "--save", str(save), "--check", "0", "--epochs", "1"])
    with pytest.raises(SystemExit, match="gate scales must"):  # no flight of scale 1
        main(["fit", "--student", str(STUDENT), "--flights", str(out["0"]),
              "--save", str(tmp_path / "g2"), "--check", "0", "--epochs", "1"])
