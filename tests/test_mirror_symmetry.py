"""The crane's two mirror symmetries: a lift and its reflection in the plane x = 0 or y = 0
(:meth:`Scenario.mirrored`) run as mirror images, observation for observation
(:func:`crane_env.envs.spec.mirror_observations`) and joule for joule. An analytic oracle for
the lateral dynamics: a sign slip in a corner's contact, a wall's friction, the ship's motion
or a fall's geometry breaks it."""

import math

import numpy as np
import pytest

from baselines.base import as_policy
from baselines.scenario_sets import drawn
from crane_env.config import load_config
from crane_env.envs import spec as S
from crane_env.envs.vector import CraneLiftV1VectorEnv
from crane_env.scenario import MIRROR_AXES, Scenario

N_LIFTS = 6


def _fly(scenarios, config=None, steps=None):
    """The fixed profile's observations ``(steps + 1, n, 40)`` (NaN after a lift's end) and
    F+C (J) on ``scenarios``."""
    env = CraneLiftV1VectorEnv(num_envs=len(scenarios), reward_preset="friction",
                               **({} if config is None else {"config": config}))
    pol = as_policy("tuned_v1_friction")
    obs, info = env.reset(seed=0, options={"scenario": list(scenarios)})
    pol.set_observation_spec(env.observation_spec(0))
    pol.reset(len(scenarios))
    traj, done = [obs.copy()], np.zeros(len(scenarios), dtype=bool)
    fc = np.zeros(len(scenarios))
    for _ in range(steps or env.max_episode_steps):
        obs, _r, term, trunc, info = env.step(pol.act(obs))
        end = (term | trunc) & ~done
        fc[end] = info["ep_fc_energy"][end]
        done |= term | trunc
        traj.append(np.where(done[:, None], np.nan, obs))
        if done.all():
            break
    return np.array(traj), fc


@pytest.fixture(scope="module")
def lifts():
    return drawn(N_LIFTS, 424_242)


@pytest.fixture(scope="module")
def flown(lifts):
    return _fly(lifts)


def test_the_mirror_maps_are_commuting_involutions():
    obs = np.random.default_rng(0).normal(size=(7, S.OBS_DIM))
    for axis in MIRROR_AXES:
        m = S.mirror_observations(obs, axis)
        assert not np.allclose(m, obs)
        np.testing.assert_array_equal(S.mirror_observations(m, axis), obs)
    np.testing.assert_array_equal(S.mirror_observations(S.mirror_observations(obs, "x"), "y"),
                                  S.mirror_observations(S.mirror_observations(obs, "y"), "x"))
    # "xy": the two reflections, an involution too
    both = S.mirror_observations(obs, "xy")
    np.testing.assert_array_equal(both, S.mirror_observations(S.mirror_observations(obs, "x"),
                                                              "y"))
    np.testing.assert_array_equal(S.mirror_observations(both, "xy"), obs)
    # what a reflection leaves alone: the hoist, the motor, the ship's amplitude and frequency
    for axis in MIRROR_AXES:
        index, sign = S.mirror_map(axis)
        for name in ("hoist_position", "hoist_speed", "motor_speed", "motor_torque",
                     "ship_amp_x", "ship_freq_y", "prev_action", "time_fraction"):
            j = S.OBS_INDEX[name]
            assert index[j] == j and sign[j] == 1.0, (axis, name)


def test_mirror_refuses_a_bad_axis_by_name():
    with pytest.raises(ValueError, match="mirror axis must be one of 'x', 'y', got 'z'"):
        Scenario().mirrored("z")
    with pytest.raises(ValueError, match="mirror axis"):
        S.mirror_map("z")
    with pytest.raises(ValueError, match="have 25 elements"):
        S.mirror_observations(np.zeros((2, 25)), "x")


def test_mirrored_scenario_reflects_the_load_the_offset_and_the_ship():
    sc = Scenario(com_offset=(0.05, -0.02, 0.0), initial_offset=(0.004, -0.003),
                  ship_phase=(0.4, -2.0, 0.0), gap_x=0.02, gap_y=0.03)
    mx, my = sc.mirrored("x"), sc.mirrored("y")
    assert mx.com_offset == (-0.05, -0.02, 0.0) and mx.initial_offset == (-0.004, -0.003)
    assert my.com_offset == (0.05, 0.02, 0.0) and my.initial_offset == (0.004, 0.003)
    assert mx.ship_phase[0] == pytest.approx(0.4 - math.pi) and mx.ship_phase[1] == -2.0
    assert my.ship_phase[1] == pytest.approx(-2.0 + math.pi) and my.ship_phase[0] == 0.4
    # the ship's displacement is negated at every moment
    for t in (0.0, 0.7, 3.1):
        w = 2.0 * math.pi * sc.ship_frequency[0]
        assert (sc.ship_amplitude[0] * math.sin(w * t + mx.ship_phase[0])
                == pytest.approx(-sc.ship_amplitude[0] * math.sin(w * t + sc.ship_phase[0])))
    back = mx.mirrored("x")
    assert back.com_offset == sc.com_offset and back.ship_phase[0] == pytest.approx(0.4)
    assert mx.cargo_mass == sc.cargo_mass and mx.gap_x == sc.gap_x


@pytest.mark.parametrize("axis", MIRROR_AXES)
def test_the_crane_runs_as_its_mirror_image(lifts, flown, axis):
    obs, fc = flown
    assert (fc > 100.0).sum() >= N_LIFTS // 2  # (most of these lifts touch the walls)
    m_obs, m_fc = _fly([sc.mirrored(axis) for sc in lifts])
    assert m_obs.shape == obs.shape  # (the same lift times)
    np.testing.assert_allclose(m_obs, S.mirror_observations(obs, axis), atol=1e-3)
    np.testing.assert_allclose(m_fc, fc, rtol=1e-5, atol=1e-3)


def test_an_asymmetric_crane_is_not_its_mirror_image(lifts, flown):
    """The oracle's sensitivity: the ropes attached 5 cm further from the centre on the right
    break the x symmetry, and the test above would see it."""
    cfg = load_config().replace(container={"attach_x_right": 1.05})
    steps = 60
    obs, _ = _fly(lifts, cfg, steps)
    m_obs, _ = _fly([sc.mirrored("x") for sc in lifts], cfg, steps)
    err = np.nanmax(np.abs(m_obs - S.mirror_observations(obs, "x")))
    assert err > 1e-2
