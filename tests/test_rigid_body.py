"""The container's rigid-body dynamics against conservation of angular momentum.

The energy ledger cannot detect a wrong sign of the gyroscopic term (w . (w x I w) = 0), nor
an error in the Cardan-rate kinematics that keeps |w| right. A torque-free box tumbling about a
non-principal axis keeps its world angular momentum A I w constant: gravity acts at the centre
of mass, the ropes are slack and nothing touches.
"""

import numpy as np

from crane_env import Scenario
from crane_env import kernel as K
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.simulation import rotation_matrices


def angular_rates(y):
    """Body angular velocity w = G2(th) th_dot (the paper's eq. 34)."""
    _, th2, th3 = y[L.S_ANG:L.S_ANG + 3]
    td = y[L.S_ANGD:L.S_ANGD + 3]
    g2 = np.array([[np.cos(th2) * np.cos(th3), np.sin(th3), 0.0],
                   [-np.cos(th2) * np.sin(th3), np.cos(th3), 0.0],
                   [np.sin(th2), 0.0, 1.0]])
    return g2 @ td


def test_free_tumbling_box_conserves_world_angular_momentum(fast):
    sc = Scenario(cargo_mass=20000, ship_amplitude=(0, 0, 0), initial_slack=2.0)
    p = pack_params(fast, sc)
    y = initial_state(fast, sc, p)
    y[L.S_POS + 2] += 12.0  # above the hold, ropes slack
    p[L.P_G] = 0.0  # weightless, so it floats there (gravity exerts no torque anyway)
    y[L.S_ANGD:L.S_ANGD + 3] = (0.3, -0.2, 0.5)  # rad/s about all three axes
    inertia = np.diag(p[[L.P_IXX, L.P_IYY, L.P_IZZ]])

    def momentum(state):
        a = rotation_matrices(state[None, L.S_ANG:L.S_ANG + 3])[0]
        return a @ inertia @ angular_rates(state)

    l0 = momentum(y)
    work = K.new_work()
    aux = np.zeros(L.N_AUX)
    h = 1e-4
    for _ in range(20):
        assert K.advance(0.0, y, p, 0.0, h, 1000, work, aux) == K.STATUS_OK
        assert aux[L.A_FALL_T:L.A_FALL_T + 4].max() == 0.0  # slack: no rope torque
        assert aux[L.A_N_WALL_CONTACTS] == 0.0
        np.testing.assert_allclose(momentum(y), l0, rtol=1e-8, atol=1e-6 * np.abs(l0).max())
    # it really tumbled: the orientation changed by a large angle
    assert np.abs(y[L.S_ANG:L.S_ANG + 3]).max() > 0.6
    # and a flipped gyroscopic term would not conserve it (anti-check on the oracle)
    w = angular_rates(y)
    assert np.linalg.norm(np.cross(w, inertia @ w)) > 1e3
