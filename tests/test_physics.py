"""Validation of the physics core against analytic results (docs/design.md, "Worked numbers").

Reference values: fall tension m g / 4 and holding torque m g r10 / (2 u_R) from statics of the
2:1 reeving; slip M / (beta w0) from eq. 4; sag m g / K_z with K_z = 2 i_r^2 EA / l_line
(i_r = 2 falls per rope, 2 ropes); vertical frequency sqrt(K_z / m) / 2 pi; pendulum period
2 pi sqrt(L / g) for parallel falls; Hertz impact depth (5 m v0^2 / (4 K))^(2/5) per corner.
"""

import math

import numpy as np
import pytest

import crane_env
from crane_env import Scenario, closure_error, simulate
from crane_env import kernel as K
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.params import GRAVITY

STILL = dict(ship_amplitude=(0.0, 0.0, 0.0), com_offset=(0.0, 0.0, 0.0))


def hanging(cfg, sc, lift, dx=0.0, vx=0.0, drum_locked=False):
    """Kernel arrays with the container hanging ``lift`` m above its resting place, ropes
    statically stretched (near equilibrium), optionally displaced/moving along X."""
    p = pack_params(cfg, sc)
    if drum_locked:
        p[L.P_I10] = 1e15  # kg m^2: the drum does not turn
    y = initial_state(cfg, sc, p)
    mass = p[L.P_MASS]
    fall = (p[L.P_L0] - lift)  # geometric fall length once lifted
    k_fall = p[L.P_EA] / fall
    stretch = mass * GRAVITY / 4 / k_fall
    p[L.P_L0:L.P_L0 + 4] -= lift + stretch
    y[L.S_POS + 2] += lift
    y[L.S_POS] += dx
    y[L.S_VEL] += vx
    y[L.S_ANG:L.S_ANG + 3] = 0.0
    return cfg, p, y


def run(p, y, t_end, dt, w_cmd=0.0, every=1):
    """Integrate with a constant command; returns t, states, aux (sampled every ``every``)."""
    work = K.new_work()
    aux = np.zeros(L.N_AUX)
    n = int(round(t_end / (dt * every)))
    ts, ys, auxs = [], [], []
    t = 0.0
    for _ in range(n):
        st = K.advance(t, y, p, w_cmd, dt, every, work, aux)
        assert st == K.STATUS_OK
        t += dt * every
        ts.append(t)
        ys.append(y.copy())
        auxs.append(aux.copy())
    return np.array(ts), np.array(ys), np.array(auxs)


def zero_crossing_period(t, x):
    x = x - x.mean()
    idx = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return float(np.diff(tc).mean())


@pytest.mark.parametrize("variant", ["fast", "paper"])
def test_static_fall_tension_is_weight_over_four(variant, request):
    cfg = request.getfixturevalue(variant)
    sc = Scenario(cargo_mass=20000, **STILL)
    cfg, p, y = hanging(cfg, sc, lift=3.0)
    dt = crane_env.packing.default_dt(cfg)
    _, _, aux = run(p, y, 4.0, dt, every=int(0.05 / dt))
    tension = aux[-20:, L.A_FALL_T:L.A_FALL_T + 4].mean(axis=0)
    weight = p[L.P_MASS] * GRAVITY
    np.testing.assert_allclose(tension, weight / 4, rtol=2e-3)


def test_holding_torque_and_slip_at_steady_hoisting(fast):
    sc = Scenario(cargo_mass=32000, **STILL)
    tr = simulate(fast, sc, 1.0, t_end=8.0)
    sel = (tr.t > 5.0) & (tr.t < 8.0)
    m = 32300.0
    torque = m * GRAVITY * 0.5 / (2 * 28.0)  # 2829 N m (docs/design.md, "Worked numbers")
    assert torque == pytest.approx(2829, abs=1)
    assert tr.motor_torque[sel].mean() == pytest.approx(torque, rel=5e-3)
    slip = torque / (2440.0 * 78.83)  # 1.47 %
    w1 = tr.motor_speed[sel].mean()
    assert 1 - w1 / 78.83 == pytest.approx(slip, rel=1e-2)
    assert tr.hoist_speed[sel].mean() == pytest.approx(0.6935, rel=2e-3)


def test_vertical_frequency_with_drum_locked(fast):
    sc = Scenario(cargo_mass=32000, **STILL)
    cfg, p, y = hanging(fast, sc, lift=3.0, drum_locked=True)
    y[L.S_POS + 2] += 0.01  # 1 cm from equilibrium
    t, ys, _ = run(p, y, 3.0, 2.5e-4, every=4)
    z = ys[:, L.S_POS + 2]
    l_line = 2 * p[L.P_L0] + 2 * p[L.P_LSEG]  # unstretched rope per rope (m)
    kz = 2 * 2**2 * p[L.P_EA] / l_line
    f_expected = math.sqrt(kz / p[L.P_MASS]) / (2 * math.pi)
    f30 = math.sqrt(8 * p[L.P_EA] / (60 + 2 * p[L.P_LSEG]) / p[L.P_MASS]) / (2 * math.pi)
    assert f30 == pytest.approx(2.0, abs=0.1)  # 2.00 Hz: docs/design.md, "Worked numbers"
    # stiffness-proportional rope damping: zeta = omega tau / 2, damped frequency
    zeta = 2 * math.pi * f_expected * p[L.P_TAU_ROPE] / 2
    f_damped = f_expected * math.sqrt(1 - zeta**2)
    assert 1.0 / zero_crossing_period(t, z) == pytest.approx(f_damped, rel=0.01)
    assert abs(z.mean() - (ys[0, L.S_POS + 2] - 0.01)) < 2e-3  # oscillates about equilibrium


def test_pendulum_period_of_parallel_falls(fast):
    sc = Scenario(cargo_mass=20000, **STILL)
    cfg = fast.replace(hold={"depth": 2.7})
    lift = 3.0  # above the rim of a shallow cell, so nothing touches
    cfg, p, y = hanging(cfg, sc, lift, dx=0.05)
    t, ys, _ = run(p, y, 24.0, 2.5e-3, every=4)
    length = (p[L.P_L0] + 0.0)  # fall length (m)
    period = zero_crossing_period(t, ys[:, L.S_POS])
    assert period == pytest.approx(2 * math.pi * math.sqrt(length / GRAVITY), rel=0.01)
    assert 2 * math.pi * math.sqrt(30 / GRAVITY) == pytest.approx(10.99, abs=0.01)


def test_hertz_impact_depth_of_four_corners(fast):
    """Elastic (e = 1), frictionless impact of the X face on a wall: each of the 4 corners
    carries a quarter of the mass; max penetration (5 (m/4) v0^2 / (4 K))^(2/5)."""
    cfg = fast.replace(hold={"wall_restitution": 1.0, "wall_friction_static": 0.0,
                             "wall_friction_kinetic": 0.0})
    sc = Scenario(cargo_mass=20000, gap_x=0.005, **STILL)
    v0 = 0.05
    cfg, p, y = hanging(cfg, sc, lift=2.0, vx=v0)
    t, ys, aux = run(p, y, 0.3, 2e-5, every=5)
    corner_x = ys[:, L.S_POS] + p[L.P_LX]  # CoM centred, no rotation
    pen = corner_x - (p[L.P_LX] + p[L.P_GAPX])
    m = p[L.P_MASS]
    expected = (5 * (m / 4) * v0**2 / (4 * p[L.P_KW])) ** 0.4
    assert pen.max() == pytest.approx(expected, rel=0.02)
    assert ys[-1, L.S_VEL] == pytest.approx(-v0, rel=0.02)  # rebounds at the impact speed


def test_steady_sliding_dissipation(fast):
    """Container pressed against the -X wall (cell offset 40 mm beyond the gap) while it is
    hoisted: friction power = mu1 F_N v, F_N = m g d / L from the pendulum."""
    offset = 0.05
    sc = Scenario(cargo_mass=20000, gap_x=0.01, com_offset=(0, 0, 0),
                  ship_amplitude=(offset, 0, 0), ship_frequency=(1e-6, 0, 0),
                  ship_phase=(math.pi / 2, 0, 0), initial_offset=(-0.01, 0))
    tr = simulate(fast, sc, 1.0, t_end=8.0)
    sel = (tr.t > 3.0) & (tr.t < 8.0)
    fn = tr.corner_normal_force[sel].sum(axis=1)
    v = tr.hoist_speed[sel]
    power = tr.wall_friction_power[sel]
    mu1 = fast.hold.wall_friction_kinetic
    np.testing.assert_allclose(power, mu1 * fn * v, rtol=0.03)
    fall = fast.rope.initial_fall_length - tr.hoist_position[sel]
    fn_pendulum = tr.params[L.P_MASS] * GRAVITY * (offset - 0.01) / fall
    assert fn.mean() == pytest.approx(fn_pendulum.mean(), rel=0.1)
    assert power.mean() > 10.0


def test_rope_tension_never_negative_and_slack_rope_carries_nothing(fast):
    sc = Scenario(cargo_mass=28000, initial_slack=0.3)
    tr = simulate(fast, sc, lambda t: 1.0 if t < 3 else (-1.0 if t < 4 else 1.0), t_end=8.0)
    assert tr.fall_tension.min() >= 0.0
    early = tr.t < 0.5
    assert np.all(tr.fall_tension[early] == 0.0)  # 0.3 m of slack is not yet taken up
    assert tr.fall_tension.max() > 28000 * GRAVITY / 4


@pytest.mark.parametrize("gap", [0.01, 0.03])
def test_x_displacement_bounded_by_gap_plus_penetration(fast, gap):
    sc = Scenario(cargo_mass=28000, gap_x=gap, gap_y=gap, ship_amplitude=(0.02, 0.02, 0))
    tr = simulate(fast, sc, 1.0, t_end=18.0)
    inside = tr.top_height() < -0.1
    rel = tr.relative_position[inside]
    pen_max = (tr.corner_normal_force.max() / fast.hold.wall_stiffness) ** (1 / 1.5)
    assert np.abs(rel[:, 0]).max() <= gap + pen_max + 1e-9
    assert np.abs(rel[:, 1]).max() <= gap + pen_max + 1e-9
    assert tr.corner_normal_force.max() > 0  # it does touch


def test_symmetry_centred_mass_still_ship_no_lateral_motion(fast):
    sc = Scenario(cargo_mass=28000, **STILL)
    tr = simulate(fast, sc, 1.0, t_end=16.0)
    assert np.abs(tr.position[:, :2]).max() < 1e-9
    assert np.abs(tr.orientation).max() < 1e-9
    assert tr.corner_normal_force.max() == 0.0
    assert tr.energy["wall_friction"][-1] == 0.0


def test_com_offset_makes_right_rope_carry_more(fast):
    """Lever rule on the tilted box: F_R / F_L = (a1 + x_C - h th2) / (a2 - x_C + h th2), with
    h the height of the attachments above the centre of mass (wide gap: no wall contact)."""
    sc = Scenario(cargo_mass=28000, com_offset=(0.09, 0, 0), ship_amplitude=(0, 0, 0),
                  gap_x=0.1, gap_y=0.1)
    tr = simulate(fast, sc, 1.0, t_end=6.0)
    sel = tr.t > 3.0
    assert tr.corner_normal_force[sel].max() == 0.0
    ratio = tr.fall_tension[sel, 2].mean() / tr.fall_tension[sel, 0].mean()
    th2 = tr.orientation[sel, 1].mean()
    h = 2.6 / 2 + 0.3
    assert th2 > 0  # pitched towards the heavy side
    assert ratio == pytest.approx((1.09 - h * th2) / (0.91 + h * th2), rel=5e-3)
    assert ratio == pytest.approx(1.09 / 0.91, rel=0.02)


def test_static_sag_is_weight_over_rope_stiffness(fast):
    """At steady hoisting the container lags the rigid-rope hook path by m g / K_z,
    K_z = 2 i_r^2 EA / l_line (l_line: unstretched rope per rope at that instant)."""
    sc = Scenario(cargo_mass=32000, **STILL)
    tr = simulate(fast, sc, 1.0, t_end=8.0)
    sel = (tr.t > 5.0) & (tr.t < 8.0)
    p = tr.params
    # the falls were unstretched at rest (floor penetration included), so the lag is the sag
    sag = tr.hoist_position[sel] - (tr.position[sel, 2] - tr.position[0, 2])
    # the drum has wound in twice the hook travel of each rope
    l_line = 2 * p[L.P_L0] + 2 * p[L.P_LSEG] - 2 * tr.hoist_position[sel]
    kz = 2 * 2**2 * p[L.P_EA] / l_line
    np.testing.assert_allclose(sag, p[L.P_MASS] * GRAVITY / kz, rtol=0.02)
    assert sag.mean() == pytest.approx(0.05, abs=0.01)


@pytest.mark.parametrize("model", [
    {"sheaves": "massless", "drum_support": "rigid"},
    {"sheaves": "massless", "drum_support": "bearing"},
    {},
])
@pytest.mark.parametrize("mass", [4000, 28000])
def test_energy_ledger_closes_at_default_step(paper, model, mass):
    cfg = paper.replace(model=model)
    tr = simulate(cfg, Scenario(cargo_mass=mass), 1.0, t_end=16.0 if model else 6.0)
    assert closure_error(tr) < 1e-6
    e = tr.energy
    assert e["wall_friction"][-1] > 0 and e["rope_damping"][-1] > 0
    assert e["potential"][-1] > 0.9 * e["motor_work"][-1] * (mass / (mass + 300)) * 0.95


def test_ledger_detects_a_broken_model(fast):
    """Anti-test: the closure is a real check. Dropping a term (the rope damping) breaks it."""
    tr = simulate(fast, Scenario(cargo_mass=28000), 1.0, t_end=10.0)
    e = tr.energy
    broken = e["residual"] + e["rope_damping"]
    assert np.abs(broken).max() / np.abs(e["motor_work"]).max() > 1e-4


def test_sts_profile_hoists_at_rated_speed():
    cfg = crane_env.load_config("sts").replace(model={"sheaves": "massless",
                                                       "drum_support": "rigid"})
    tr = simulate(cfg, Scenario(cargo_mass=40000, gap_x=0.02, gap_y=0.02), 1.0, t_end=8.0)
    v = tr.hoist_speed[(tr.t > 5) & (tr.t < 8)].mean() * 60
    assert 70 <= v <= 90  # m/min at rated load
    assert closure_error(tr) < 1e-6


def test_nonfinite_state_is_reported_not_hidden(fast):
    p = pack_params(fast, Scenario())
    y = initial_state(fast, Scenario(), p)
    y[L.S_VEL] = np.nan
    st = K.advance(0.0, y, p, 0.0, 1e-3, 2, K.new_work(), np.zeros(L.N_AUX))
    assert st == K.STATUS_NONFINITE


def test_equalised_reeving_shares_one_tension_and_tilts_to_the_geometric_limit(fast):
    """With a left-right equaliser all four falls carry m g / 4 and a CoM offset tilts the box
    until the CoM lies under the attachments' centre: th2 ~ x_C / h (h above the CoM)."""
    cfg = fast.replace(model={"reeving": "equalised"})
    sc = Scenario(cargo_mass=20000, com_offset=(0.03, 0, 0), ship_amplitude=(0, 0, 0),
                  gap_x=0.1, gap_y=0.1)
    tr = simulate(cfg, sc, 1.0, t_end=8.0)
    sel = tr.t > 5.0
    tension = tr.fall_tension[sel]
    np.testing.assert_allclose(tension, tension[:, :1].repeat(4, axis=1), rtol=1e-12)
    np.testing.assert_allclose(tension.mean(), tr.params[L.P_MASS] * GRAVITY / 4, rtol=2e-3)
    h = 2.6 / 2 + 0.3
    assert tr.orientation[sel, 1].mean() == pytest.approx(math.atan(0.03 / h), rel=0.05)
    assert closure_error(tr) < 1e-6


def test_equalised_reeving_needs_massless_sheaves(paper):
    with pytest.raises(crane_env.ConfigError, match="model.reeving"):
        paper.replace(model={"reeving": "equalised"})
