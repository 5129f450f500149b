r"""The hoist's holding brake (issue 13; docs/model.md, "Holding brake").

Reference values. Holding torque at the motor shaft ``T = m g r10 / (2 u_R)`` (2:1 reeving);
without the brake the drive's slip law holds it only at the slip speed ``w1 = -T / beta``,
so the hook sinks at ``v = (T / beta) r10 / (2 u_R)`` (9.1 mm/s at 28.3 t). The set brake is a
Dahl element of capacity ``C`` and presliding stiffness ``k_b`` (``z_max = C / k_b``): loaded
from zero to ``T < C`` it deflects ``z_max ln(C / (C - T))`` at the motor shaft, and it does
not creep under a constant torque, so the hook moves at most that deflection's share
``r10 / (2 u_R)`` once the brake has set. Loaded beyond ``C`` it slips at the torque ``C``,
dissipating ``C |w1|``.
"""

import math

import numpy as np
import pytest

import crane_env
from crane_env import Scenario, closure_error, simulate
from crane_env.kernel import layout as L
from crane_env.params import GRAVITY

STILL = dict(ship_amplitude=(0.0, 0.0, 0.0), com_offset=(0.0, 0.0, 0.0))


def holding_torque(cfg, cargo):
    return (cargo + cfg.container.spreader_mass) * GRAVITY * cfg.drum.radius / (
        2.0 * cfg.gearbox.ratio)


def hook_per_motor_rad(cfg):
    return cfg.drum.radius / (2.0 * cfg.gearbox.ratio)


def hoist_stop(cfg, cargo, t_stop=4.0, t_end=10.0, after=None, **sc):
    """Hoist at full speed, then speed reference 0 from ``t_stop``; ``after`` (a speed
    reference) from 10 s if given."""
    def ref(t):
        if t < t_stop:
            return 1.0
        return 0.0 if (after is None or t < 10.0) else after
    return simulate(cfg, Scenario(cargo_mass=cargo, **{**STILL, **sc}), ref, t_end=t_end)


def _switch_times(tr):
    b = tr.states[:, L.S_BRAKE_SET]
    return (tr.t[np.flatnonzero(np.diff(b) > 0.5) + 1],
            tr.t[np.flatnonzero(np.diff(b) < -0.5) + 1])


@pytest.mark.parametrize("variant", ["fast", "paper"])
@pytest.mark.parametrize("cargo", [4000.0, 28000.0])
def test_stopped_load_holds_within_the_brakes_presliding_travel(variant, cargo, request):
    cfg = request.getfixturevalue(variant)
    tr = hoist_stop(cfg, cargo)
    sets, _ = _switch_times(tr)
    # the ramp reaches the dead band 0.7 s x (1 - 1 %) after the stop: the brake sets then
    assert len(sets) == 1 and 4.6 < sets[0] < 4.85
    t_set = sets[0]
    c, kb = cfg.brake.torque_capacity, cfg.brake.stiffness
    torque = holding_torque(cfg, cargo)
    # once the rotor has stopped (0.2 s), it moves less than the presliding deflection at the
    # load: it would have to slide to move more
    presliding = (c / kb) * math.log(c / (c - torque))
    sel = tr.t >= t_set + 0.2
    phi1 = tr.states[sel, L.S_PHI1]
    assert np.ptp(phi1) < presliding
    assert presliding * hook_per_motor_rad(cfg) < 2.0e-4  # m: 0.19 mm at the hook at 28 t
    assert np.abs(tr.states[:, L.S_BRAKE_Z]).max() < 0.9 * c / kb  # never near sliding
    late = tr.t > t_set + 1.0
    sink = abs(np.polyfit(tr.t[late], tr.hoist_position[late], 1)[0])
    v_slip = torque / cfg.motor.slip_gain * hook_per_motor_rad(cfg)
    assert sink < 1e-3 * v_slip  # held: < 9 um/s at 28 t, against 9.1 mm/s unbraked
    assert abs(tr.motor_torque[late]).max() < 0.05 * torque  # the brake, not the motor, holds
    assert closure_error(tr) < 1e-6
    assert tr.energy["brake_friction"][-1] > 0.0


def test_without_the_brake_the_load_sinks_at_the_drives_slip_speed(fast):
    """The former behaviour (brake.enabled: false): the slip law's droop, analytically."""
    cfg = fast.replace(brake={"enabled": False})
    tr = hoist_stop(cfg, 28000.0)
    assert np.all(tr.states[:, L.S_BRAKE_SET] == 0.0)
    assert tr.energy["brake_friction"][-1] == 0.0
    late = tr.t > 6.0
    sink = -np.polyfit(tr.t[late], tr.hoist_position[late], 1)[0]
    v_slip = holding_torque(cfg, 28000.0) / cfg.motor.slip_gain * hook_per_motor_rad(cfg)
    assert v_slip == pytest.approx(9.1e-3, abs=1e-4)  # m/s: issue 13's "about 9 mm/s"
    assert sink == pytest.approx(v_slip, rel=0.02)


@pytest.mark.parametrize("after", [1.0, -0.5])
def test_brake_releases_once_the_motor_carries_the_load_and_the_lift_proceeds(fast, after):
    cfg = fast
    tr = hoist_stop(cfg, 28000.0, t_end=14.0, after=after)
    sets, releases = _switch_times(tr)
    assert len(sets) == 1
    late = releases[releases > 9.0]
    assert len(late) == 1 and late[0] <= 10.2  # torque proving takes < 0.2 s
    torque = holding_torque(cfg, 28000.0)
    # ... and the lift goes on at the commanded speed (hook speed at the motor's slip)
    v = tr.hoist_speed[tr.t > 13.0].mean()
    w1 = after * cfg.motor.synchronous_speed - torque / cfg.motor.slip_gain
    assert v == pytest.approx(w1 * hook_per_motor_rad(cfg), rel=0.01)
    # the hook did not drop while the drive took over from the brake
    hold = (tr.t > 9.0) & (tr.t < late[0])
    assert np.ptp(tr.hoist_position[hold]) < 2e-4
    assert closure_error(tr) < 1e-6


def test_an_overload_slips_the_brake_at_its_capacity(fast):
    """60 t needs 5282 N m at the motor shaft, more than the brake's 5074: it slips, and the
    brake's friction power is C |w1| (the Dahl element at its capacity)."""
    cfg = fast
    torque = holding_torque(cfg, 60000.0)
    assert torque > cfg.brake.torque_capacity
    tr = hoist_stop(cfg, 60000.0, t_end=9.0)
    late = tr.t > 6.5
    w1 = tr.motor_speed[late]
    assert np.all(w1 < 0.0)  # sinking
    e = tr.energy["brake_friction"]
    power = np.gradient(e, tr.t)[late]
    np.testing.assert_allclose(power, cfg.brake.torque_capacity * np.abs(w1), rtol=0.01)
    assert closure_error(tr) < 1e-6


def test_brake_switch_is_a_boolean(paper):
    data = crane_env.params.to_dict(paper)
    data["brake"]["enabled"] = "yes"
    with pytest.raises(crane_env.ConfigError, match="brake.enabled.*true or false"):
        crane_env.params.config_from_dict(data)
    data["brake"]["enabled"] = False
    assert crane_env.params.config_from_dict(data).brake.enabled is False
