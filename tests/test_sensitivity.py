"""The sensitivity study's perturbations: exact sizes, an unperturbed copy 0, checked input."""

import math

import numpy as np
import pytest

from baselines.base import CallablePolicy
from baselines.evaluate import evaluate
from baselines.sensitivity import JitteredPolicy, perturbed_copies, perturbed_runs, shift_load
from crane_env.scenario import Scenario

SC = Scenario(cargo_mass=20000.0, gap_x=0.02, gap_y=0.02, com_offset=(0.05, -0.02, 0.0))
V1 = {"reward_preset": "friction", "time_limit": 3.0}  # a short lift: only the first 3 s


def test_shift_load_moves_the_centre_of_mass_and_scales_the_mass_exactly():
    s = shift_load(SC, com_shift=0.002, direction=math.pi / 2, mass_factor=1.003)
    assert s.com_offset == pytest.approx((0.05, -0.018, 0.0), abs=1e-15)
    assert s.cargo_mass == pytest.approx(20060.0)
    assert (s.gap_x, s.ship_amplitude) == (SC.gap_x, SC.ship_amplitude)  # nothing else
    assert shift_load(SC) == SC
    with pytest.raises(ValueError, match="com_shift"):
        shift_load(SC, com_shift=-0.001)
    with pytest.raises(ValueError, match="mass_factor"):
        shift_load(SC, mass_factor=0.0)


@pytest.mark.parametrize("kind", ["com", "mass", "phase", "gap", "speed"])
def test_perturbed_runs_keep_copy_zero_and_perturb_the_others(kind):
    size = {"com": 0.01, "mass": 0.05, "phase": 0.5, "gap": 0.3, "speed": 0.05}[kind]
    rows = perturbed_runs("two_phase", SC, kind=kind, size=size, k=4, seed=1, env_kwargs=V1)
    alone = evaluate("two_phase", [SC], env_id="CraneLift-v1", env_kwargs=V1, progress=False)
    assert len(rows) == 4
    assert rows[0]["fc_energy"] == alone[0]["fc_energy"]  # copy 0 is the lift as it is
    assert len({r["fc_energy"] for r in rows}) > 1  # the copies differ
    if kind == "mass":
        masses = {round(r["cargo_mass_t"] / (SC.cargo_mass / 1e3), 9) for r in rows[1:]}
        assert masses <= {0.95, 1.05}
    else:
        assert all(r["cargo_mass_t"] == SC.cargo_mass / 1e3 for r in rows)


def test_phase_and_gap_copies_change_that_alone_by_the_size():
    """A phase copy shifts the ship's X and Y phase by exactly +- size (Z and the rest kept);
    a gap copy scales both gaps and the initial offset by 1 +- size; a gap scale of 1 or more
    is refused."""
    import dataclasses

    sc = dataclasses.replace(SC, initial_offset=(0.004, -0.002), ship_phase=(0.3, -1.0, 0.5))
    ph = perturbed_copies(sc, kind="phase", size=0.2, k=9, seed=4)
    assert ph[0] == sc
    for c in ph[1:]:
        d = np.subtract(c.ship_phase, sc.ship_phase)
        np.testing.assert_allclose(np.abs(d), [0.2, 0.2, 0.0], atol=1e-12)
        assert dataclasses.replace(c, ship_phase=sc.ship_phase) == sc
    assert len({c.ship_phase for c in ph[1:]}) > 1  # both signs drawn
    gp = perturbed_copies(sc, kind="gap", size=0.25, k=9, seed=4)
    factors = {round(c.gap_x / sc.gap_x, 12) for c in gp[1:]}
    assert factors == {0.75, 1.25}
    for c in gp[1:]:
        f = c.gap_x / sc.gap_x
        assert c.gap_y == pytest.approx(sc.gap_y * f)
        assert c.initial_offset == pytest.approx((0.004 * f, -0.002 * f))
        assert (c.cargo_mass, c.ship_phase) == (sc.cargo_mass, sc.ship_phase)
    with pytest.raises(ValueError, match="below 1"):
        perturbed_copies(sc, kind="gap", size=1.0)


def test_perturbed_runs_check_their_arguments():
    with pytest.raises(ValueError, match="kind must be one of com, mass, phase, gap, speed"):
        perturbed_runs("two_phase", SC, kind="wind", size=0.1)
    with pytest.raises(ValueError, match="size"):
        perturbed_runs("two_phase", SC, kind="com", size=0.0)
    with pytest.raises(ValueError, match="k must be"):
        perturbed_runs("two_phase", SC, kind="com", size=0.1, k=1)


class _Spec:
    names = ("time_fraction",)


def test_speed_jitter_is_slow_bounded_and_spares_row_zero():
    pol = JitteredPolicy(CallablePolicy(lambda o: 0.5), size=0.02, seed=3)
    pol.set_observation_spec(_Spec())
    pol.reset(5)
    acts = np.array([pol.act(np.full((5, 1), t / 100, np.float32))[:, 0]
                     for t in range(60)])
    np.testing.assert_array_equal(acts[:, 0], 0.5)  # the reference copy
    assert np.abs(acts[:, 1:] - 0.5).max() > 0.005  # the others are jittered
    assert np.abs(acts[:, 1:] - 0.5).max() < 0.02 * 6  # by N(0, size) knots
    # linear between knots 10 steps apart: no step moves by more than a tenth of a knot gap
    assert np.abs(np.diff(acts, axis=0)).max() < 0.02 * 6 / 10
    # a row whose time goes back starts a new jitter from a fresh knot pair
    again = pol.act(np.zeros((5, 1), np.float32))[:, 0]
    assert again[0] == 0.5 and np.isfinite(again).all()


def test_sensitivity_script_checks_its_arguments_and_keeps_earlier_output(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "fc_sensitivity.py"
    spec = importlib.util.spec_from_file_location("fc_sensitivity", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--com", "0", "--out", str(tmp_path / "a")]) == 2
    assert "--com 0" in capsys.readouterr().err
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "lifts.md").write_text("an earlier run")
    assert mod.main(["--n", "1", "--out", str(tmp_path / "b")]) == 2
    assert (tmp_path / "b" / "lifts.md").read_text() == "an earlier run"
    rows = [{"perturbation": "com", "size": 0.002, "lost": 0, "fc_nominal": 2.0,
             "fc_min": 1.0, "fc_p10": 1.5, "fc_median": 2.2, "fc_p90": 2.5, "fc_max": 3.0},
            {"perturbation": "com", "size": 0.002, "lost": 1, "fc_nominal": 1.0,
             "fc_min": 1.0, "fc_p10": 1.0, "fc_median": 1.0, "fc_p90": 1.05, "fc_max": 1.1}]
    (s,) = mod.summary_rows(rows)
    assert s["fc_nominal"] == 1.5 and s["fc_median"] == 1.6 and s["fc_best_of_k"] == 1.0
    assert s["best_relative"] == pytest.approx(-1 / 3)
    assert s["median_spread"] == pytest.approx((0.5 + 0.05) / 2)
    assert (s["lifts_spreading"], s["lost"]) == (1, 1)
