"""Configuration and scenario validation: every bad value names key, unit and range."""

import dataclasses

import pytest

import crane_env
from crane_env import ConfigError, Scenario
from crane_env.config import dump_config, load_config
from crane_env.params import GROUPS, parameter_table


def test_profiles_load_and_differ():
    paper, sts = load_config("paper"), load_config("sts")
    assert paper.name == "paper" and sts.name == "sts"
    assert paper.hoist_speed_max == pytest.approx(0.7038, rel=1e-3)  # 78.83/28*0.5/2
    assert 70 / 60 <= sts.hoist_speed_max <= 95 / 60  # synchronous; rated load: test_physics
    assert sts.container.spreader_mass == pytest.approx(10000.0)


def test_every_field_has_unit_meaning_source():
    rows = parameter_table()
    assert len(rows) > 55
    for key, _default, unit, doc, source in rows:
        assert unit and doc and source, key


def test_roundtrip_yaml(tmp_path, paper):
    path = tmp_path / "c.yaml"
    dump_config(paper, path)
    assert load_config(path) == paper


@pytest.mark.parametrize("text, key, words", [
    ("motor:\n  synchronous_sped: 78\n", "motor.synchronous_sped", "unknown key"),
    ("drum:\n  mass: -5\n", "drum.mass", "kg"),
    ("hold:\n  wall_stiffness: -1.0\n", "hold.wall_stiffness", "N/m^1.5"),
    ("rope:\n  youngs_modulus: soft\n", "rope.youngs_modulus", "Pa"),
    ("drum:\n  clearance: -1e-4\n", "drum.clearance", "m"),
    ("numerics:\n  dt: 0.5\n", "numerics.dt", "s"),
    ("model:\n  sheaves: heavy\n", "model.sheaves", "massless"),
    ("trolley:\n  x: 1\n", "trolley", "unknown section"),
])
def test_bad_values_name_key_unit_and_range(tmp_path, text, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert exc.value.key == key
    assert words in str(exc.value)
    assert str(path) in str(exc.value)


def test_timestep_above_stability_limit_is_rejected(tmp_path):
    path = tmp_path / "dt.yaml"
    path.write_text("numerics:\n  dt: 0.005\n")  # full model: the drum bearing's ~3.3e-3 s
    with pytest.raises(ConfigError, match=r"numerics\.dt.*stability limit.*0\.00334"):
        load_config(path)
    # the sheaves' stiff damping is integrated exponentially: a rigid drum support (limit
    # 7.2e-3 s) takes 5 ms with sheave inertia, 50 times classical RK4's 9.4e-5 s limit
    path.write_text("numerics:\n  dt: 0.005\nmodel:\n  drum_support: rigid\n")
    assert load_config(path).numerics.dt == 0.005


def test_unparsable_file_gives_path_and_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("motor:\n  lag_rate: 400\n  bad: [1, 2\n")
    with pytest.raises(ConfigError, match=r"broken\.yaml, line \d"):
        load_config(path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")


def test_yaml_exponent_without_sign_is_a_number(tmp_path):
    path = tmp_path / "e.yaml"
    path.write_text("rope:\n  youngs_modulus: 1.2e11\n")
    assert load_config(path).rope.youngs_modulus == 1.2e11


@pytest.mark.parametrize("kwargs, key", [
    (dict(cargo_mass=0.0), "scenario.cargo_mass"),
    (dict(cargo_mass=1e6), "scenario.cargo_mass"),
    (dict(gap_x=-0.01), "scenario.gap_x"),
    (dict(gap_y=0.5), "scenario.gap_y"),
    (dict(com_offset=(0.1, 0.0)), "scenario.com_offset"),
    (dict(ship_frequency=(0.3, float("nan"), 0.3)), "scenario.ship_frequency[1]"),
    (dict(initial_offset=(0.02, 0.0)), "scenario.initial_offset[0]"),
])
def test_bad_scenarios(kwargs, key):
    with pytest.raises(ConfigError) as exc:
        Scenario(**kwargs)
    assert exc.value.key == key


def test_scenario_dict_roundtrip_and_unknown_key():
    sc = Scenario(cargo_mass=12000, gap_x=0.03)
    assert Scenario.from_dict(sc.to_dict()) == sc
    with pytest.raises(ConfigError, match="scenario.mass"):
        Scenario.from_dict({"mass": 1})


def test_simulate_rejects_bad_reference():
    with pytest.raises(ConfigError, match=r"speed_reference.*\[-1, 1\]"):
        crane_env.simulate("paper", None, 1.5, t_end=0.1)
    with pytest.raises(ConfigError, match="speed_reference"):
        crane_env.simulate("paper", None, lambda t: float("nan"), t_end=0.1)


def test_groups_are_frozen(paper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.motor.lag_rate = 1.0
    assert set(GROUPS) <= {f.name for f in dataclasses.fields(paper)}


def test_env_substeps_above_the_stability_limit_are_rejected():
    import gymnasium as gym

    with pytest.raises(ConfigError, match=r"substeps.*stability limit.*substeps >= 15"):
        gym.make("CraneLift-v0", substeps=1)
    gym.make("CraneLift-v0", substeps=15).close()  # 6.7 ms, below the 7.1 ms limit
