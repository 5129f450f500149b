"""The shared geometry module (kernel/geometry.py), the fall layout setting and the Cardan
singularity's named failure (issue 13, items A, D and E)."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import crane_env
from crane_env import ConfigError, Scenario
from crane_env import kernel as K
from crane_env.kernel import geometry as G
from crane_env.kernel import layout as L
from crane_env.packing import fall_lengths, initial_state, pack_params
from crane_env.simulation import rotation_matrices


def _state(fall_layout="geometric_centre", com=(0.09, 0.05, 0.0)):
    cfg = crane_env.load_config("paper").replace(model={"fall_layout": fall_layout})
    sc = Scenario(com_offset=com)
    p = pack_params(cfg, sc)
    return cfg, sc, p, initial_state(cfg, sc, p)


def test_the_kernel_and_its_mirrors_share_one_rotation():
    rng = np.random.default_rng(1)
    ang = rng.normal(0.0, 0.4, (50, 3))
    a = rotation_matrices(ang)
    for i in range(50):
        assert np.array_equal(a[i].ravel(), np.array(G.rot_matrix(*ang[i])))
        # orthonormal, det +1: a wrong sign in one entry fails here
        np.testing.assert_allclose(a[i] @ a[i].T, np.eye(3), atol=1e-14)
        assert np.linalg.det(a[i]) == pytest.approx(1.0)
    # A = Rx Ry Rz, checked against the elementary rotations
    c, s = math.cos, math.sin
    t1, t2, t3 = ang[0]
    rx = np.array([[1, 0, 0], [0, c(t1), -s(t1)], [0, s(t1), c(t1)]])
    ry = np.array([[c(t2), 0, s(t2)], [0, 1, 0], [-s(t2), 0, c(t2)]])
    rz = np.array([[c(t3), -s(t3), 0], [s(t3), c(t3), 0], [0, 0, 1]])
    np.testing.assert_allclose(a[0], rx @ ry @ rz, atol=1e-15)


def test_angular_velocity_is_g2_times_the_rates():
    th2, th3 = 0.3, -0.7
    td = np.array([0.2, -0.1, 0.4])
    g2 = np.array([[math.cos(th2) * math.cos(th3), math.sin(th3), 0.0],
                   [-math.cos(th2) * math.sin(th3), math.cos(th3), 0.0],
                   [math.sin(th2), 0.0, 1.0]])  # the paper's eq. 34
    w = G.angular_velocity(math.cos(th2), math.sin(th2), math.cos(th3), math.sin(th3), *td)
    np.testing.assert_allclose(w, g2 @ td, rtol=1e-15)


def test_unstretched_lengths_are_the_kernels_fall_lengths_at_rest():
    """pack_params sets the falls just taut with the shared fall geometry: the kernel, which
    uses the same geometry, sees no stretch and no tension at the rest state."""
    _, _, p, y = _state()
    np.testing.assert_allclose(p[L.P_L0:L.P_L0 + 4], fall_lengths(p, y), rtol=0, atol=1e-12)
    aux = np.zeros(L.N_AUX)
    K.evaluate(0.0, y, p, 0.0, np.zeros(L.N_STATE), aux)
    assert np.all(np.abs(aux[L.A_FALL_T:L.A_FALL_T + 4]) < 1e-3)


def test_contact_law_is_hunt_crossley_clipped():
    f_el, fn = G.normal_force(2.0e9, 1.5, 10.0, 1e-4, 0.01)
    assert f_el == pytest.approx(2.0e9 * 1e-6)
    assert fn == pytest.approx(f_el * 1.1)
    assert G.normal_force(2.0e9, 1.5, 10.0, 1e-4, -0.2)[1] == 0.0  # separating fast: no pull
    assert G.wall_penetration(0.7, 0.6) == pytest.approx((0.1, -1.0))
    assert G.wall_penetration(-0.7, 0.6) == pytest.approx((0.1, 1.0))


# ------------------------------------------------------------------ D: fall layout
def test_fall_layout_default_is_the_geometric_centre():
    cfg = crane_env.load_config("paper")
    assert cfg.model.fall_layout == "geometric_centre"
    _, _, p, _ = _state()
    assert p[L.P_FALL_DX] == 0.0 and p[L.P_FALL_DY] == 0.0
    ends = G.fall_attachments(p)
    # about the geometric centre: x = -a1 / +a2, y = -b / +b, less the CoM offset
    np.testing.assert_allclose(ends[:, 0, 0], [-1.0 - 0.09, -1.0 - 0.09, 1.0 - 0.09, 1.0 - 0.09])
    np.testing.assert_allclose(ends[:, 0, 1], [-0.719 - 0.05, 0.719 - 0.05] * 2)
    np.testing.assert_allclose(ends[:, 1, 0], [-1.0, -1.0, 1.0, 1.0])


def test_mass_centre_layout_centres_the_falls_on_the_centre_of_mass():
    _, _, p, y = _state("mass_centre")
    assert (p[L.P_FALL_DX], p[L.P_FALL_DY]) == (0.09, 0.05)
    ends = G.fall_attachments(p)
    # from the CoM the pattern is symmetric, and each upper end is above its attachment
    np.testing.assert_allclose(ends[:, 0, 0], [-1.0, -1.0, 1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(ends[:, 0, 1], [-0.719, 0.719] * 2, atol=1e-15)
    np.testing.assert_allclose(ends[:, 1, 0], [-0.91, -0.91, 1.09, 1.09], atol=1e-15)
    np.testing.assert_allclose(ends[:, 1, 1], [-0.669, 0.769] * 2, atol=1e-15)
    # hanging level from four equally stretched falls: with the pattern on the CoM the falls'
    # moment about it vanishes (no pitch or roll acceleration); about the geometric centre the
    # offset makes a moment that tilts the box
    acc = {}
    for layout in ("mass_centre", "geometric_centre"):
        _, _, q, z = _state(layout)
        z = z.copy()
        z[L.S_ANG:L.S_ANG + 3] = 0.0
        z[L.S_POS + 2] += 0.3  # off the floor
        q[L.P_L0:L.P_L0 + 4] = fall_lengths(q, z) - 0.01
        dy = np.zeros(L.N_STATE)
        K.evaluate(0.0, z, q, 0.0, dy, np.zeros(L.N_AUX))
        acc[layout] = np.abs(dy[L.S_ANGD:L.S_ANGD + 2]).max()
    assert acc["mass_centre"] < 1e-3 * acc["geometric_centre"], acc


def test_fall_layout_is_validated():
    with pytest.raises(ConfigError, match="model.fall_layout"):
        crane_env.load_config("paper").replace(model={"fall_layout": "com"})


# ------------------------------------------------------------------ E: Cardan singularity
def _hanging(pitch, rate):
    cfg, sc, p, y = _state(com=(0.09, 0.0, 0.0))
    y = y.copy()
    y[L.S_POS + 2] += 1.0
    y[L.S_ANG + 1] = pitch
    y[L.S_ANGD + 1] = rate
    return p, y


def test_pitch_beyond_the_limit_is_a_named_kernel_status():
    assert K.STATUS_CARDAN not in (K.STATUS_OK, K.STATUS_NONFINITE, K.STATUS_LEDGER)
    p, y = _hanging(G.PITCH_LIMIT - 0.02, 2.0)  # crosses 80 degrees within the call
    st = K.advance(0.0, y, p, 0.0, 1e-3, 50, K.new_work(), np.zeros(L.N_AUX))
    assert st == K.STATUS_CARDAN
    assert abs(y[L.S_ANG + 1]) > G.PITCH_LIMIT and np.all(np.isfinite(y))
    from crane_env.cli import STOP_REASONS
    from crane_env.recording import _status_text

    assert "Cardan" in STOP_REASONS[K.STATUS_CARDAN] and "Cardan" in _status_text(st)
    # tipping fast through the singularity: formerly a non-finite state, now named, finite
    p, y = _hanging(1.2, 20.0)
    assert K.advance(0.0, y, p, 0.0, 1e-3, 100, K.new_work(), np.zeros(L.N_AUX)) == \
        K.STATUS_CARDAN
    assert np.all(np.isfinite(y))
    p, y = _hanging(0.5, 0.0)  # well inside the range: no such status
    assert K.advance(0.0, y, p, 0.0, 1e-3, 50, K.new_work(), np.zeros(L.N_AUX)) != \
        K.STATUS_CARDAN


@pytest.mark.parametrize("env_id", ["CraneLift-v0", "CraneLift-v1"])
def test_forced_large_pitch_ends_the_episode_as_cardan_singularity(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(env_id)
    env.reset(seed=0)
    task = env.unwrapped.task
    task.ys[0, L.S_ANG + 1] = 1.45  # 83 degrees: past the documented range
    _, _, terminated, _, info = env.step(np.array([0.0], dtype=np.float32))
    assert terminated
    assert info["failure"] in ("cardan_singularity", 5)
    env.close()
