"""Hoist-profile baselines: the policy interface, the simulate adapter, limits, the tuned profile."""

import gymnasium
import numpy as np
import pytest

import crane_env
from baselines import BASELINES, FIXED_BASELINES, HoistPolicy, as_controller, make_baseline
from baselines.base import PAPER_FULL_SPEED, CallablePolicy, as_policy
from baselines.evaluate import evaluate, objective
from baselines.profiles import TUNED_PATH, Tuned
from baselines.scenario_sets import get_scenario_set
from crane_env.envs.lift import resolve_config
from crane_env.envs.vector import CraneLiftVectorEnv

PERIOD = 0.1
#: slack of the actual hoist acceleration over the profile's limit (1/s): the drive's slip,
#: the rope's elasticity and the load torque act between the reference and the drum
DRIVE_TOL = 0.2


@pytest.fixture(scope="module")
def cfg():
    """The environment's fast model, controlled at its 0.1 s period."""
    return resolve_config("paper", "fast").replace(numerics={"control_period": PERIOD})


@pytest.fixture(scope="module")
def runs(cfg):
    out = {}
    for name in BASELINES:
        pol = make_baseline(name)
        tr = crane_env.simulate(cfg, crane_env.Scenario(), as_controller(pol), t_end=24.0)
        out[name] = (pol, tr)
    return out


def test_every_baseline_is_a_hoist_policy():
    for name in BASELINES:
        pol = make_baseline(name)
        assert isinstance(pol, HoistPolicy) and pol.name == name
        pol.reset(3)
        a = pol.act(np.zeros((3, 25), np.float32))
        assert a.shape == (3, 1) and a.dtype == np.float32
        assert np.all(np.abs(a) <= 1.0)


@pytest.mark.parametrize("name", BASELINES)
def test_profile_respects_its_limits(runs, name):
    pol, tr = runs[name]
    p = pol.params
    u = tr.speed_reference[:-1]
    v = tr.hoist_speed / PAPER_FULL_SPEED
    assert tr.hold_exit_time() < 24.0
    v_max = max(float(np.max(p.get(k, 0.0))) for k in ("v_max", "v_fast", "v_slow", "v_exit")
                if k in p and np.isfinite(p[k]))
    assert u.max() <= v_max + 1e-6
    assert v.max() <= v_max + 0.02  # the drum never runs faster than commanded (slip)
    du = np.diff(u) / PERIOD
    acc = np.diff(v) / PERIOD
    if "accel" in p:
        lim = max(p["accel"], p.get("decel", 0.0))
        assert np.abs(du).max() <= lim + 1e-4
        assert acc.max() <= p["accel"] + DRIVE_TOL
        assert acc.min() >= -lim - DRIVE_TOL
    if "t_ramp" in p:
        assert np.abs(du).max() <= p["v_max"] / p["t_ramp"] + 1e-4
        assert acc.max() <= p["v_max"] / p["t_ramp"] + DRIVE_TOL
    if np.isfinite(p.get("jerk", np.inf)):
        jerk = np.diff(u, 2) / PERIOD ** 2
        assert np.abs(jerk).max() <= p["jerk"] + 1e-3
    if name == "full_speed":
        assert np.all(u == 1.0)
        assert acc.max() <= 1.0 / 0.7 + DRIVE_TOL  # only the drive's own 0.7 s ramp


def test_two_phase_creeps_then_runs(runs):
    pol, tr = runs["two_phase"]
    h, u = tr.hoist_position, tr.speed_reference
    creep = h < pol.params["h_switch"] - 0.05
    assert np.all(u[creep] <= pol.params["v_slow"] + 1e-6)
    assert u[h > pol.params["h_switch"] + 0.5].min() == pytest.approx(pol.params["v_fast"])


def test_observation_adapter_matches_the_env(cfg):
    """as_controller rebuilds the env's observation from a Measurement (tilt rates aside)."""
    sc = crane_env.Scenario(cargo_mass=20000.0, gap_x=0.02, ship_phase=(0.4, 1.0, 0.0))
    env = gymnasium.make("CraneLift-v0")
    obs, _ = env.reset(seed=0, options={"scenario": sc})
    seen_env = [obs]
    for _ in range(40):
        obs, *_ = env.step(np.array([0.8], np.float32))
        seen_env.append(obs)
    seen_sim = []
    ctl = as_controller(CallablePolicy(lambda o: (seen_sim.append(o[0].copy()), 0.8)[1]))
    crane_env.simulate(cfg, sc, ctl, t_end=4.1)
    a, b = np.array(seen_env[:40]), np.array(seen_sim[:40])
    cols = [i for i in range(25) if i not in (13, 14, 15)]
    np.testing.assert_allclose(b[:, cols], a[:, cols], atol=2e-5)


def test_policy_runs_in_single_vector_and_simulate(cfg):
    pol = make_baseline("s_curve")
    env = gymnasium.make("CraneLift-v0")
    obs, _ = env.reset(seed=3)
    pol.reset(1)
    single = []
    for _ in range(20):
        a = pol.act(obs[None])[0]
        single.append(float(a[0]))
        obs, *_ = env.step(a)
    venv = CraneLiftVectorEnv(num_envs=2)
    obs, _ = venv.reset(seed=3)
    pol.reset(2)
    vec = []
    for _ in range(20):
        a = pol.act(obs)
        vec.append(float(a[0, 0]))
        obs, *_ = venv.step(a)
    assert single == vec
    tr = crane_env.simulate(cfg, crane_env.Scenario(), as_controller(pol), t_end=2.0)
    np.testing.assert_allclose(tr.speed_reference[:20], single, atol=1e-6)


def test_as_policy_resolves_names_callables_and_errors(tmp_path):
    assert as_policy("full_speed").name == "full_speed"
    cp = as_policy(lambda o: np.full(len(o), 0.5))
    assert np.allclose(cp.act(np.zeros((2, 25), np.float32)), 0.5)
    with pytest.raises(ValueError, match="unknown policy"):
        as_policy("no_such_profile")
    with pytest.raises(ValueError, match="unknown parameters"):
        make_baseline("s_curve", speed=3)


def test_tuned_loads_from_json():
    assert TUNED_PATH.exists()
    pol = make_baseline("tuned")
    assert isinstance(pol, Tuned)
    assert set(pol.params) == set(Tuned.PARAMS)


def test_tuned_scores_best_on_its_training_objective():
    import json

    data = json.loads(TUNED_PATH.read_text())
    train = get_scenario_set("train", data["settings"]["n_train"])
    scores = {name: objective(evaluate(name, train, progress=False))
              for name in BASELINES}
    # the wall friction is chaotic: the machine code numba generates for the host CPU moves the
    # mean objective by ~2e-4 relative (3.025515 on an AMD EPYC against 3.025012 recorded)
    assert scores["tuned"] == pytest.approx(data["objective"]["train"], rel=2e-3)
    for name in FIXED_BASELINES:
        assert scores["tuned"] <= scores[name] + 1e-9, scores
