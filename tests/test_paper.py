"""The paper's headline figures with the paper profile (full model), section 5.

Paper values: ~220 kW at 32 t (Fig. 13); the container leaves the hold's walls "at about the
11th second" (Fig. 11); at 28 t Y velocity within +-0.08 m/s (Fig. 9), Z acceleration within
+-2 m/s^2 (Fig. 10), X displacement about +-0.02 m in the hold, growing once out (Fig. 11).
"""

import numpy as np
import pytest

from crane_env import Scenario, simulate


@pytest.fixture(scope="module")
def lift32(paper):
    return simulate(paper, Scenario(cargo_mass=32000), 1.0, t_end=18.0)


@pytest.fixture(scope="module")
def lift28(paper):
    return simulate(paper, Scenario(cargo_mass=28000), 1.0, t_end=22.0)


def test_lifting_power_at_32t(lift32):
    assert lift32.lifting_power() == pytest.approx(220e3, rel=0.10)
    # hook power W v (docs/design.md, "Worked numbers": 219.7 kW) plus drive and rope losses
    assert lift32.lifting_power() > 32300 * 9.81 * 0.6935


def test_top_clears_the_rim_at_eleven_seconds(lift32):
    assert lift32.rim_clear_time() == pytest.approx(11.0, abs=1.5)
    # analytic: 7.4 m at 0.6935 m/s after half the 0.7 s ramp and the rope take-up
    assert lift32.rim_clear_time() == pytest.approx(7.4 / 0.6935 + 0.35 + 0.1, abs=0.2)


def test_y_velocity_in_the_hold_at_28t(lift28):
    vy = lift28.velocity[lift28.in_hold(), 1]
    assert np.abs(vy).max() <= 0.08
    assert np.abs(vy).max() > 0.005  # the ship does move it


def test_z_acceleration_after_lift_off_at_28t(lift28):
    settled = lift28.in_hold() & (lift28.t > lift28.lift_off_time() + 1.0)
    az = lift28.acceleration[settled, 2]
    assert np.abs(az).max() <= 2.0
    assert np.abs(az).max() > 0.05


def test_x_displacement_in_the_hold_and_after_at_28t(lift28):
    hold = lift28.in_hold()
    x = lift28.relative_position[:, 0]
    assert np.abs(x[hold]).max() <= 0.025
    after = lift28.t > lift28.hold_exit_time() + 1.0
    assert np.abs(x[after]).max() > np.abs(x[hold]).max()  # free to swing once out


def test_power_grows_with_mass(fast):
    powers = [simulate(fast, Scenario(cargo_mass=m), 1.0, t_end=14.0).lifting_power()
              for m in (2000, 12000, 22000, 32000)]
    assert np.all(np.diff(powers) > 0)
    assert powers[0] < 0.15 * powers[-1]
