"""Rerun recordings (crane_env.recording): files verify, read back with the expected entities,
rows and values; several policies give several entity trees; interruptions leave readable files.
"""

import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

import crane_env
from crane_env import recording as R

rr = pytest.importorskip("rerun", minversion="0.41")
from rerun.chunk import RrdReader  # noqa: E402


# ------------------------------------------------------------------ helpers
def verify(path):
    """`rerun rrd verify FILE`: the CLI's own check that a recording loads."""
    res = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr


def chunks(path):
    return RrdReader(path).stream().to_chunks()


def temporal_rows(path) -> Counter:
    rows: Counter = Counter()
    for ch in chunks(path):
        if not ch.is_static:
            rows[ch.entity_path] += ch.num_rows
    return rows


def static_entities(path) -> set:
    return {ch.entity_path for ch in chunks(path) if ch.is_static}


def scalars(path, entity):
    """(t in s, values (n, k)) of a time-series entity, sorted by time."""
    ts, vals = [], []
    for ch in chunks(path):
        if ch.entity_path != entity or ch.is_static:
            continue
        batch = ch.to_record_batch()
        ts.append(batch.column("t").cast("int64").to_numpy() * 1e-9)
        vals.append(np.array(batch.column("Scalars:scalars").to_pylist(), dtype=float))
    t = np.concatenate(ts)
    v = np.concatenate(vals)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def cfg_fast():
    return crane_env.load_config("paper").replace(
        model={"sheaves": "massless", "drum_support": "rigid"})


@pytest.fixture(scope="module")
def traj(cfg_fast):
    return crane_env.simulate(cfg_fast, crane_env.Scenario(), 1.0, t_end=4.0)


@pytest.fixture(scope="module")
def lift_file(traj, tmp_path_factory):
    return R.record_trajectory(traj, tmp_path_factory.mktemp("rec") / "lift.rrd", name="lift")


# ------------------------------------------------------------------ import and helpers
def test_import_does_not_load_rerun():
    code = ("import sys, crane_env.recording; "
            "assert 'rerun' not in sys.modules, 'rerun imported eagerly'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_missing_rerun_gives_the_install_hint(monkeypatch, traj, tmp_path):
    monkeypatch.setitem(sys.modules, "rerun", None)
    monkeypatch.setitem(sys.modules, "rerun.blueprint", None)
    with pytest.raises(ImportError, match=r"crane_env\[viz\]"):
        R.record_trajectory(traj, tmp_path / "x.rrd")


def test_quaternions_match_scipy():
    rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    rot = rotation.random(500, random_state=0)
    expect = rot.as_quat()  # x, y, z, w
    expect *= np.sign(expect[:, 3:4])
    np.testing.assert_allclose(R.quaternions_xyzw(rot.as_matrix()), expect, atol=1e-12)
    # the trajectory's own rotations: round trip
    np.testing.assert_allclose(R.quaternions_xyzw(np.eye(3)[None]), [[0, 0, 0, 1]])


def test_contact_arrows_point_into_the_cell(traj):
    counts, origins, vectors, forces = R.contact_arrows(traj, force_scale=50e3)
    fn = traj.corner_normal_force
    np.testing.assert_array_equal(counts, (fn > 0).sum(axis=1))
    np.testing.assert_allclose(forces, fn[fn > 0])
    assert counts.sum() > 0, "the reference lift touches the walls"
    np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), forces / 50e3, rtol=1e-9)
    ship = np.repeat(traj.ship_position, counts, axis=0)
    outward = (origins - ship)[:, :2]
    assert (np.einsum("ij,ij->i", vectors[:, :2], outward) < 0).all()


def test_policy_names():
    assert R.policy_name(1.0) == "constant_1"
    assert R.policy_name(lambda t: 1.0) == "policy"
    assert R.entity_name("best baseline (ramp)") == "best_baseline_ramp"
    assert R.entity_name("__properties").startswith("p")


# ------------------------------------------------------------------ one trajectory
def test_recording_verifies(lift_file):
    assert lift_file.stat().st_size > 0
    verify(lift_file)


def test_recording_has_the_entities_and_a_row_per_sample(lift_file, traj):
    n = len(traj.t)
    rows = temporal_rows(lift_file)
    paths = R.entity_paths("lift")
    for entity in paths["series"]:
        if "/reward/" in entity:
            continue
        assert rows[entity] == n, entity
    temporal_scene = ["hold", "container", "falls", "drum", "contacts/walls"]
    for e in temporal_scene:
        assert rows[f"/lift/scene/{e}"] == n, e
    static = static_entities(lift_file)
    for e in set(paths["scene"]) - {f"/lift/scene/{e}" for e in temporal_scene}:
        assert e in static, e
    assert "/lift/summary" in static
    assert all(p.startswith("/lift/") for p in rows)
    reader = RrdReader(lift_file)
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) == 1, "the default blueprint travels with the file"


def test_series_values_read_back(lift_file, traj):
    t, tension = scalars(lift_file, "/lift/series/fall_tension")
    np.testing.assert_allclose(t, traj.t, atol=1e-9)
    np.testing.assert_allclose(tension, traj.fall_tension * 1e-3, rtol=1e-12)
    _, speed = scalars(lift_file, "/lift/series/hoist_speed")
    np.testing.assert_allclose(speed[:, 1], traj.hoist_speed)
    full = traj.params[crane_env.kernel.layout.P_W0] * traj.params[
        crane_env.kernel.layout.P_R10] / (2 * traj.params[crane_env.kernel.layout.P_U])
    np.testing.assert_allclose(speed[:, 0], traj.speed_reference * full)
    _, walls = scalars(lift_file, "/lift/series/wall_force")
    np.testing.assert_allclose(walls, traj.wall_force * 1e-3)


# ------------------------------------------------------------------ several policies
def test_two_policies_give_two_entity_trees(cfg_fast, traj, tmp_path):
    ramp = crane_env.simulate(cfg_fast, crane_env.Scenario(), lambda t: min(1.0, 0.2 + t / 4),
                              t_end=3.0)
    path = R.record_trajectories({"full_speed": traj, "ramp": ramp}, tmp_path / "two.rrd")
    verify(path)
    rows = temporal_rows(path)
    roots = {p.split("/")[1] for p in rows}
    assert roots == {"full_speed", "ramp"}
    assert rows["/full_speed/series/motor/power"] == len(traj.t)
    assert rows["/ramp/series/motor/power"] == len(ramp.t)
    assert rows["/ramp/scene/container"] == len(ramp.t)


def test_record_policy_simulates_and_records(cfg_fast, tmp_path):
    path = R.record_policy(0.8, {"cargo_mass": 20000.0}, tmp_path / "p.rrd", config=cfg_fast,
                           t_end=1.0)
    rows = temporal_rows(path)
    assert rows["/constant_0_8/series/hoist_speed"] == 21  # 1 s / 0.05 s + the initial sample


def test_bad_input(traj, tmp_path):
    with pytest.raises(ValueError):
        R.record_trajectories({}, tmp_path / "x.rrd")
    with pytest.raises(TypeError):
        R.record_trajectories({"a": np.zeros(3)}, tmp_path / "x.rrd")


# ------------------------------------------------------------------ interruptions
def test_interrupted_logging_leaves_a_readable_file(monkeypatch, traj, tmp_path):
    def boom(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(R, "_log_temporal_scene", boom)
    path = tmp_path / "cut.rrd"
    with pytest.raises(RuntimeError, match="interrupted"):
        R.record_trajectory(traj, path)
    verify(path)
    assert temporal_rows(path)["/lift/series/fall_tension"] == len(traj.t)


# ------------------------------------------------------------------ environment episodes
@pytest.fixture(scope="module")
def env():
    try:
        e = R.make_env("CraneLift-v0")
    except (ImportError, AttributeError) as exc:  # the environment is not there (yet)
        pytest.skip(f"CraneLift-v0 unavailable: {exc}")
    yield e
    e.close()


def test_env_episode_recording(env, tmp_path):
    path = R.record_env_episode(env, 1.0, seed=0, path=tmp_path / "env.rrd", name="agent",
                                max_steps=20)
    verify(path)
    rows = temporal_rows(path)
    for entity in R.entity_paths("agent", env=True)["series"]:
        assert rows[entity] == 21, entity
    _, terms = scalars(path, "/agent/series/reward/terms")
    _, total = scalars(path, "/agent/series/reward/total")
    np.testing.assert_allclose(terms.sum(axis=1), total[:, 0], atol=1e-12)


def test_env_episode_matches_the_env(env):
    ep = R.run_env_episode(env, 0.7, seed=1, max_steps=15)
    tr = ep.trajectory
    assert len(tr.t) == 16 and len(ep.infos) == 16
    np.testing.assert_allclose(tr.motor_power, [i["motor_power"] for i in ep.infos])
    np.testing.assert_allclose(tr.hoist_position, [i["hoist_height"] for i in ep.infos])
    np.testing.assert_allclose(tr.t, [i["time"] for i in ep.infos])
    # the rebuilt lift is simulate()'s with the env's control period and step
    task = env.unwrapped.task
    cfg = task.config.replace(numerics={"control_period": task.control_period})
    a = float(np.float32(0.7))  # the action travels as float32
    ref = crane_env.simulate(cfg, task.scenarios[0], a, t_end=tr.t[-1], dt=task.dt)
    np.testing.assert_allclose(tr.states, ref.states, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(tr.acceleration, ref.acceleration, rtol=1e-9, atol=1e-9)


def test_interrupted_env_episode_leaves_a_readable_file(env, tmp_path):
    calls = []

    def policy(obs):
        calls.append(1)
        if len(calls) == 6:
            raise RuntimeError("stop")
        return np.array([1.0], dtype=np.float32)

    path = tmp_path / "cut_env.rrd"
    with pytest.raises(RuntimeError, match="stop"):
        R.record_env_episode(env, policy, seed=0, path=path)
    verify(path)
    assert temporal_rows(path)["/agent/series/reward/total"] == 6  # reset + 5 steps


# ------------------------------------------------------------------ viewer
def test_view_says_why_it_cannot_open(monkeypatch, lift_file, tmp_path):
    monkeypatch.setattr(R, "has_display", lambda: False)
    with pytest.raises(R.ViewerUnavailable, match="web-viewer"):
        R.view(lift_file)
    with pytest.raises(FileNotFoundError):
        R.view(tmp_path / "missing.rrd")


# ------------------------------------------------------------------ command line
def test_cli_record_and_view(tmp_path, capsys):
    import argparse

    parser = argparse.ArgumentParser()
    R.add_parser(parser.add_subparsers())
    out = tmp_path / "cli.rrd"
    args = parser.parse_args(["record", "--policy", "full=1.0", "--policy",
                              "soft=crane_env.recording:soft_start", "--mass", "20000",
                              "--fast", "--t-end", "1.0", "--out", str(out)])
    assert args.func(args) == 0
    assert {p.split("/")[1] for p in temporal_rows(out)} == {"full", "soft"}
    assert "crane-env view" in capsys.readouterr().out
    args = parser.parse_args(["view", str(tmp_path / "missing.rrd")])
    assert args.func(args) == 1


def test_resolve_policy():
    assert R.resolve_policy("0.5") == (None, 0.5)
    assert R.resolve_policy("slow=0.3") == ("slow", 0.3)
    assert R.resolve_policy("crane_env.recording:soft_start") == ("soft_start", R.soft_start)
    with pytest.raises(ValueError):
        R.resolve_policy("fast")
