"""CraneLift-v1: spec-derived observation, margins, reward terms against the ledger and the
kernel, interpolated and ramped references, presets, state save/restore, checkers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crane_env  # noqa: F401  (registers the envs)
from crane_env import kernel as K
from crane_env.envs import spec as S
from crane_env.envs import task_kernel_v1 as TK
from crane_env.envs.lift import CraneLiftEnv
from crane_env.envs.lift_v1 import CraneLiftV1Env
from crane_env.kernel import layout as L

FULL = np.array([1.0], dtype=np.float32)


def _rollout(env, actions, seed=3):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(np.array([a], dtype=np.float32))
        out.append((obs, r, info))
        if term or trunc:
            break
    return out


@pytest.fixture(scope="module")
def full_speed_lift():
    env = CraneLiftV1Env()
    return env, _rollout(env, [1.0] * 400)


def test_observation_derives_from_the_spec(full_speed_lift):
    env, steps = full_speed_lift
    assert env.observation_space.shape == (S.OBS_DIM,)
    assert TK._SRC == tuple(S.M[o.source] for o in S.OBSERVATION)
    struct = env.observation_structure
    assert [struct[n] for n in S.OBS_NAMES] == list(range(S.OBS_DIM))
    assert struct["margin"] == slice(S.OBS_INDEX["margin_px"], S.OBS_INDEX["margin_my"] + 1)
    div = env.task.divisors[0]
    for obs, _, info in steps:
        meas = np.array([info[o.source] for o in S.OBSERVATION])
        expect = np.clip(meas / div, S.OBS_LOW, S.OBS_HIGH).astype(np.float32)
        np.testing.assert_array_equal(obs, expect)
        assert np.isfinite(obs).all()
    for name in S.OBS_NAMES + S.REWARD_TERMS + S.MEASUREMENT_NAMES:
        assert name in CraneLiftV1Env.__doc__


def test_margins_count_no_corner_above_the_rim(full_speed_lift):
    """A negative margin is a contact with that wall; above the rim a wall has no margin."""
    _, steps = full_speed_lift
    walls = ("px", "mx", "py", "my")
    seen_above = False
    for _, _, info in steps:
        for w in walls:
            if info[f"margin_{w}"] < -1e-6:
                assert info[f"wall_force_{w}"] > 0.0, (info["time"], w, info[f"margin_{w}"])
        if info["clearance"] > 0.0:
            seen_above = True
            assert all(info[f"margin_{w}"] == TK.MARGIN_FAR for w in walls)
    assert seen_above


def test_v0_margins_had_phantom_contacts():
    """The defect v1 fixes: v0's margins go negative without any wall contact on some lifts
    (seed 3's did until issue 13 changed the walls' damping; the first of these seeds with
    one is taken)."""
    env = CraneLiftEnv()
    phantom = 0
    for seed in range(3, 13):
        env.reset(seed=seed)
        for _ in range(400):
            obs, _, term, _, info = env.step(FULL)
            if obs[20:24].min() < 0 and info["n_wall_contacts"] == 0:
                phantom += 1
            if term:
                break
        if phantom:
            break
    assert phantom > 0


@pytest.mark.parametrize("preset", S.PRESETS)
def test_reward_terms_sum_exactly_and_match_the_ledger(preset):
    env = CraneLiftV1Env(reward_preset=preset)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=11)
    y0 = env.task.ys[0].copy()
    w = env.task.reward_weights
    fric = cont = 0.0
    peaks = {"peak_motor_power": 0.0, "tension": 0.0, "peak_acc_z": 0.0}
    sums = dict.fromkeys(S.REWARD_TERMS, 0.0)
    for _ in range(400):
        obs, r, term, trunc, info = env.step(rng.uniform(0.3, 1.0, 1).astype(np.float32))
        assert r == sum(info[f"reward_{k}"] for k in S.REWARD_TERMS)
        for k in S.REWARD_TERMS:
            sums[k] += info[f"reward_{k}"]
        fric += info["friction_energy"]
        cont += info["contact_energy"]
        assert info["reward_friction"] == pytest.approx(-w["friction"] * info["friction_energy"]
                                                        / 1e3, abs=1e-15)
        peaks["peak_motor_power"] = max(peaks["peak_motor_power"], info["peak_motor_power"])
        peaks["tension"] = max(peaks["tension"], info["tension_factor"])
        peaks["peak_acc_z"] = max(peaks["peak_acc_z"], info["peak_acc_z"])
        if term:
            break
    assert info["is_success"]
    y = env.task.ys[0]
    assert fric == pytest.approx(y[L.S_D_WALL_FRICTION] - y0[L.S_D_WALL_FRICTION], rel=1e-12)
    assert cont == pytest.approx(y[L.S_D_WALL_CONTACT] - y0[L.S_D_WALL_CONTACT], rel=1e-12)
    assert info["ep_fc_energy"] == pytest.approx(fric + cont, rel=1e-12)
    assert fric > 0.0
    # the peak terms sum to minus the weight times the episode's peak
    assert info["ep_peak_motor_power"] == peaks["peak_motor_power"]
    assert sums["peak_power"] == pytest.approx(-w["peak_power"] * peaks["peak_motor_power"]
                                               / 1e5, rel=1e-12, abs=1e-15)
    assert sums["tension"] == pytest.approx(-w["tension"] * peaks["tension"], rel=1e-12,
                                            abs=1e-15)
    assert sums["acceleration"] == pytest.approx(-w["acceleration"] * peaks["peak_acc_z"],
                                                 rel=1e-12, abs=1e-15)
    assert sums["exit_sway"] == pytest.approx(-w["exit_sway"] * info["ep_exit_sway_speed"])
    assert info["ep_exit_sway_speed"] > 0.0
    cost = sum(-sums[k] for k in S.COST_TERMS[preset])
    assert info["ep_cost"] == pytest.approx(cost, rel=1e-12)


def test_peaks_are_the_maximum_over_the_rk4_steps():
    """Peak motor power and |a_z| of a step equal the maxima over its RK4 steps, computed
    here by stepping the kernel's RK4 step one by one from the same state."""
    env = CraneLiftV1Env(interpolate=False)
    env.reset(seed=5)
    for _ in range(8):
        env.step(FULL)
    task = env.task
    y, p = task.ys[0].copy(), task.ps[0]
    t0 = task.t[0]
    h, n = task.dt, task.substeps
    _, _, _, _, info = env.step(np.array([0.8], dtype=np.float32))
    work, aux = K.new_work(), np.zeros(L.N_AUX)
    w = 0.8 * p[L.P_W0]
    powers, accs = [], []
    for s in range(n):
        K.rk4_step(t0 + s * h, y, p, w, h, work, aux)
        powers.append(aux[L.A_MOTOR_POWER])
        accs.append(abs(work[3][L.S_VEL + 2]))
    dy = np.zeros(L.N_STATE)
    K.evaluate(t0 + n * h, y, p, w, dy, aux)
    powers.append(aux[L.A_MOTOR_POWER])
    accs.append(abs(dy[L.S_VEL + 2]))
    np.testing.assert_array_equal(y, task.ys[0])
    assert info["peak_motor_power"] == max(powers)
    assert info["peak_acc_z"] == max(accs)
    assert info["peak_motor_power"] > info["motor_power"]  # the peak is not the end sample


def test_interpolated_reference_is_continuous():
    """advance_ramp's command is a continuous function of time: a period integrated as two
    halves (the second starting at the command reached) matches the whole period; and a
    staircase of actions makes smaller torque peaks interpolated than held."""
    env = CraneLiftV1Env()
    env.reset(seed=2)
    task = env.task
    y, p = task.ys[0].copy(), task.ps[0]
    w0, rate, h, n = 0.0, 0.6 * p[L.P_W0] / 0.1, task.dt, task.substeps
    ya, aux = y.copy(), np.zeros(L.N_AUX)
    K.advance_ramp(0.0, ya, p, w0, rate, h, n, K.new_work(), aux)
    yb = y.copy()
    K.advance_ramp(0.0, yb, p, w0, rate, h, n // 2, K.new_work(), aux)
    K.advance_ramp(n // 2 * h, yb, p, w0 + rate * (n // 2 * h), rate, h, n - n // 2,
                   K.new_work(), aux)
    np.testing.assert_allclose(yb[:L.N_DYN], ya[:L.N_DYN], rtol=1e-12, atol=1e-12)
    # held (no rate) differs: the command is not a constant
    yc = y.copy()
    K.advance(0.0, yc, p, w0, h, n, K.new_work(), aux)
    assert abs(yc[L.S_WREF] - ya[L.S_WREF]) > 1e-3
    # staircase: peak torque pulses
    stairs = list(np.linspace(0.1, 1.0, 10))
    peak = {}
    for interp in (True, False):
        e = CraneLiftV1Env(interpolate=interp)
        steps = _rollout(e, stairs, seed=2)
        peak[interp] = max(i["peak_motor_power"] for _, _, i in steps[1:])
    assert peak[True] < peak[False]


def test_ramp_mode_limits_the_reference():
    env = CraneLiftV1Env(action_mode="ramp", ramp_rate=0.5)
    steps = _rollout(env, [1.0] * 25 + [-1.0] * 5)
    refs = [i["reference"] for _, _, i in steps]
    d = np.diff(refs)
    # 0.5 /s x 0.1 s per step, up to the clip at 1.0, then down
    assert np.allclose(d[:20], 0.05) and np.allclose(d[20:25], 0.0)
    assert np.allclose(d[25:], -0.05) and max(refs) == 1.0
    assert steps[-1][0][S.OBS_INDEX["prev_action"]] == pytest.approx(refs[-1])


def test_observe_ship_modes():
    full = _rollout(CraneLiftV1Env(observe_ship="full"), [1.0] * 5)
    pos = _rollout(CraneLiftV1Env(observe_ship="position"), [1.0] * 5)
    none = _rollout(CraneLiftV1Env(observe_ship="none"), [1.0] * 5)
    st = S.observation_structure()
    for (of, _, _), (op, _, _), (on, _, _) in zip(full, pos, none, strict=True):
        assert np.any(of[st["ship_motion"]] != 0)
        assert np.all(op[st["ship_motion"]] == 0) and np.all(on[st["ship_motion"]] == 0)
        np.testing.assert_array_equal(op[st["ship_pos"]], of[st["ship_pos"]])
        assert np.all(on[st["ship_pos"]] == 0) and np.all(on[st["ship_vel"]] == 0)
        np.testing.assert_array_equal(on[st["margin"]], of[st["margin"]])


def test_ship_phase_observation_reproduces_the_ship_position(full_speed_lift):
    _, steps = full_speed_lift
    for _, _, i in steps:
        assert i["ship_x"] == pytest.approx(i["ship_amp_x"] * i["ship_phase_sin_x"], abs=1e-12)
        assert i["ship_vx"] == pytest.approx(i["ship_amp_x"] * 2 * np.pi * i["ship_freq_x"]
                                             * i["ship_phase_cos_x"], abs=1e-12)


def test_state_save_restore_is_bit_exact():
    env = CraneLiftV1Env()
    env.reset(seed=7)
    for _ in range(40):
        env.step(FULL)
    state = env.get_state()
    rng = np.random.default_rng(1)
    acts = rng.uniform(-0.2, 1.0, (40, 1)).astype(np.float32)
    first = [env.step(a) for a in acts]
    env.set_state(state)
    second = [env.step(a) for a in acts]
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1] and a[2] == b[2] and a[4] == b[4]


def test_sts_profile_scales_from_its_config():
    env = CraneLiftV1Env(config="sts")
    steps = _rollout(env, [1.0] * 400)
    spec = env.observation_spec()
    p = env.task.ps[0]
    assert spec.divisors[S.OBS_INDEX["hoist_position"]] == p[L.P_DEPTH]
    assert p[L.P_DEPTH] == pytest.approx(14.0)
    assert spec.divisors[S.OBS_INDEX["hoist_speed"]] == pytest.approx(
        0.5 * p[L.P_R10] * p[L.P_W0] / p[L.P_U])
    paper_env = CraneLiftV1Env()
    with pytest.raises(RuntimeError, match="reset"):
        paper_env.observation_spec()
    paper_env.reset(seed=0)
    paper = paper_env.observation_spec().divisors[S.OBS_INDEX["hoist_speed"]]
    assert spec.divisors[S.OBS_INDEX["hoist_speed"]] > 1.2 * paper
    obs, _, info = steps[-1]
    assert info["is_success"]
    f = spec.features(obs[None])
    assert f["h"][0] == pytest.approx(info["hoist_position"], rel=1e-6)
    assert f["h"][0] > 10.0  # a 14 m hold: beyond the paper's depth


def test_vector_and_sb3_match_the_single_env():
    from crane_env.envs.sb3 import CraneLiftV1SB3VecEnv

    n, seed = 3, 20
    acts = np.linspace(0.4, 1.0, n).astype(np.float32)[:, None]
    singles = []
    for i in range(n):
        e = CraneLiftV1Env()
        e.reset(seed=seed + i)
        singles.append([e.step(acts[i])[0] for _ in range(12)])
    v = gym.make_vec("CraneLift-v1", num_envs=n, vectorization_mode="vector_entry_point")
    v.reset(seed=seed)
    sb = CraneLiftV1SB3VecEnv(n, seed=seed)
    sb.reset()
    for k in range(12):
        ov = v.step(acts)[0]
        os_ = sb.step(acts)[0]
        for i in range(n):
            np.testing.assert_array_equal(ov[i], singles[i][k])
            np.testing.assert_array_equal(os_[i], singles[i][k])
    infos = v.step(acts)[4]
    assert all(np.asarray(infos[k]).shape == (n,) for k in S.INFO_KEYS)
    assert all(np.asarray(infos[k]).dtype.kind in "fbi" for k in S.INFO_KEYS)


@pytest.mark.filterwarnings("ignore:render_mode='human'")  # check_env renders every mode
def test_checkers_and_sb3_make_vec_env():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env.util import obs_space_info  # noqa: F401

    check_env(gym.make("CraneLift-v1", render_mode="rgb_array").unwrapped,
              skip_render_check=False)
    sb3_check(gym.make("CraneLift-v1").unwrapped)
    venv = make_vec_env("CraneLift-v1", n_envs=2, seed=0)
    assert venv.reset().shape == (2, S.OBS_DIM)
    frame = gym.make("CraneLift-v1", render_mode="rgb_array")
    frame.reset(seed=0)
    img = frame.render()
    assert img.shape == (360, 480, 3) and img.dtype == np.uint8 and img.std() > 10


def test_bad_arguments_are_named():
    for kw, word in ((dict(reward_preset="fast"), "friction"), (dict(observe_ship="imu"), "full"),
                     (dict(action_mode="torque"), "ramp"), (dict(render_mode="video"), "human"),
                     (dict(reward_weights={"speed": 1.0}), "terms"),
                     (dict(reward_weights={"time": float("nan")}), "finite"),
                     (dict(ramp_rate=-1.0), "positive")):
        with pytest.raises(ValueError, match=word):
            CraneLiftV1Env(**kw)
    env = CraneLiftV1Env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], dtype=np.float32))


def test_random_actions_never_give_nan():
    env = CraneLiftV1Env()
    rng = np.random.default_rng(3)
    for ep in range(3):
        env.reset(seed=ep)
        for _ in range(150):
            obs, r, term, _, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
            assert np.isfinite(obs).all() and np.isfinite(r)
            assert all(np.isfinite(v) for k, v in info.items() if isinstance(v, float))
            if term:
                break


def test_harness_on_v1_and_paired_comparison():
    from baselines.evaluate import evaluate, paired
    from baselines.scenario_sets import get_scenario_set

    scen = get_scenario_set("heldout", 4)
    res = (evaluate("full_speed", scen, env_id="CraneLift-v1", progress=False)
           + evaluate("two_phase", scen, env_id="CraneLift-v1", progress=False))
    for r in res:
        assert r["success"] and r["fc_energy"] == pytest.approx(
            r["friction_energy"] + r["contact_energy"], rel=1e-9)
        assert r["peak_power_1ms"] >= r["peak_motor_power"] - 1e-9
    rows = paired(res, "full_speed", ("fc_energy", "lift_time"))
    by = {r["metric"]: r for r in rows}
    d = [b["fc_energy"] - a["fc_energy"] for a, b in zip(res[:4], res[4:], strict=True)]
    assert by["fc_energy"]["difference"] == pytest.approx(np.mean(d))
    assert by["fc_energy"]["se"] == pytest.approx(np.std(d, ddof=1) / 2.0)
    lo, hi = by["fc_energy"]["ci95_low"], by["fc_energy"]["ci95_high"]
    assert lo < np.mean(d) < hi
    assert hi - lo == pytest.approx(2 * 3.182446 * np.std(d, ddof=1) / 2.0, rel=1e-5)
    assert by["lift_time"]["difference"] > 0  # the two-phase creep start is slower
    with pytest.raises(ValueError, match="reference"):
        paired(res, "tuned")


def test_threaded_and_serial_batches_are_bit_identical():
    """The threaded kernel runs every env in its own buffers (the work buffer's output row is as
    wide as the outputs: a narrower one wrote into the next env's row, a race when threaded)."""
    from crane_env.envs.distribution import DEFAULT_DISTRIBUTION
    from crane_env.envs.lift import LiftTask
    from crane_env.envs.lift_v1 import LiftTaskV1

    rng = np.random.default_rng(0)
    scen = [DEFAULT_DISTRIBUTION.sample(rng) for _ in range(6)]
    for cls in (LiftTask, LiftTaskV1):
        out = []
        for par in (False, True, True):
            t = cls(6, parallel=par)
            t.reset(range(6), scen)
            for _ in range(60):
                t.step(np.full(6, 0.9))
            out.append(t.ys.copy())
        np.testing.assert_array_equal(out[0], out[1])
        np.testing.assert_array_equal(out[1], out[2])


@pytest.mark.parametrize("env_id", ["CraneLift-v0", "CraneLift-v1"])
def test_vector_env_names_a_bad_seed(env_id):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        v = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    for bad, word in ((1.5, "float"), ("7", "str"), (-1, ">= 0"), ([1, 2.5], "2.5"),
                      ([1], "entries"), (True, "bool")):
        with pytest.raises(ValueError, match=word):
            v.reset(seed=bad)
    v.reset(seed=[3, None])
