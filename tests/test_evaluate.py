"""The evaluation harness, the scenario sets and the evaluate CLI."""

import csv
import math

import numpy as np
import pytest

from baselines.cli import policy_list
from baselines.evaluate import METRICS, SUMMARY_COLUMNS, evaluate, summarize, write_table
from baselines.profiles import BASELINES
from baselines.scenario_sets import get_scenario_set
from crane_env.cli import main


def test_scenario_sets():
    t3 = get_scenario_set("table3")
    assert [(s.cargo_mass, s.gap_x) for s in t3] == [
        (4000, 0.01), (8000, 0.01), (24000, 0.01), (28000, 0.01), (28000, 0.03), (28000, 0.05)]
    assert all(s.ship_amplitude == (0.01, 0.0, 0.0) and s.com_offset[0] == 0.09 for s in t3)
    assert len(get_scenario_set("table3", phases=4)) == 24
    held, train = get_scenario_set("heldout"), get_scenario_set("train")
    assert len(held) == 64 and len(train) == 48
    assert not set(held) & set(train)
    assert get_scenario_set("heldout", 3) == held[:3]
    with pytest.raises(ValueError):
        get_scenario_set("nope")


def test_results_have_every_metric():
    res = evaluate("full_speed", get_scenario_set("table3", 2), progress=False)
    assert len(res) == 2
    for r in res:
        for k in METRICS:
            assert k in r and (k == "success" or math.isfinite(r[k]))
        assert r["success"] and 14.0 < r["lift_time"] < 16.0
        assert r["friction_energy"] > 0 and r["motor_energy"] > 100
        assert r["peak_rope_tension"] > 10 and r["peak_motor_power"] > 50
    rows = summarize(res)
    assert list(rows[0]) == list(SUMMARY_COLUMNS) and rows[0]["success_rate"] == 1.0


def test_identical_seeds_give_identical_tables_other_seeds_differ(tmp_path):
    def table(seed):
        sc = get_scenario_set("heldout", 3, seed=seed)
        return summarize(evaluate("s_curve", sc, progress=False)
                         + evaluate("two_phase", sc, progress=False))

    a, b, c = table(1), table(1), table(2)
    assert a == b
    assert a != c
    # the env's own draws (None entries) follow the seed as well
    d1 = evaluate("full_speed", 2, seed=5, progress=False)
    d2 = evaluate("full_speed", 2, seed=5, progress=False)
    d3 = evaluate("full_speed", 2, seed=6, progress=False)
    assert d1 == d2 and d1 != d3
    # chunking into several vector envs does not change the episodes
    sc = get_scenario_set("heldout", 3, seed=1)
    whole = evaluate("s_curve", sc, progress=False)
    parts = evaluate("s_curve", sc, progress=False, batch=2)
    assert whole == parts
    csv_path, md_path = write_table(a, tmp_path / "t")
    assert md_path.read_text().count("\n") == 4 and csv_path.exists()


def test_time_limit_failure_is_reported():
    res = evaluate(lambda o: np.zeros(len(o)), get_scenario_set("table3", 1), progress=False,
                   env_kwargs={"max_episode_steps": 20}, name="idle")
    r = res[0]
    assert not r["success"] and r["failure"] == "time_limit" and math.isnan(r["lift_time"])
    assert r["policy"] == "idle" and r["objective"] >= 50


def test_policy_list():
    assert policy_list("all") == list(BASELINES)
    assert policy_list("full_speed, tuned") == ["full_speed", "tuned"]


def test_cli_evaluate_smoke(tmp_path, capsys):
    out = tmp_path / "eval"
    rc = main(["evaluate", "--policy", "full_speed,tuned", "--scenarios", "train", "--n", "2",
               "--out", str(out), "--no-progress"])
    assert rc == 0
    with (out / "evaluation.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["policy"] for r in rows] == ["full_speed", "tuned"]
    assert all(r["episodes"] == "2" for r in rows)
    md = (out / "evaluation.md").read_text()
    assert "| full_speed |" in md and "crane-env evaluate" in md
    assert "wrote" in capsys.readouterr().out


def test_cli_evaluate_unknown_policy(tmp_path, capsys):
    rc = main(["evaluate", "--policy", "warp_speed", "--scenarios", "table3", "--n", "1",
               "--out", str(tmp_path)])
    assert rc == 2
    assert "unknown policy" in capsys.readouterr().err


def test_policies_with_one_directory_name_keep_their_own_rows(tmp_path, capsys):
    """Two saved policies whose directories share a name are labelled by as much of their
    paths as tells them apart (not pooled into one row); one policy given twice is refused."""
    from agents.distill import DistilledPolicy, fit
    from baselines.cli import policy_labels
    from baselines.tuning_v1 import load_tuned_v1

    rng = np.random.default_rng(0)
    base = load_tuned_v1("friction")
    for k, d in enumerate(("s3", "s4")):
        DistilledPolicy(fit(rng.normal(size=(32, 40)), np.full(32, 0.1 * k - 0.05), hidden=4,
                            epochs=20), base.NAME, dict(base.params)).save(tmp_path / d / "best")
    a, b = str(tmp_path / "s3" / "best"), str(tmp_path / "s4" / "best")
    assert policy_labels([a, b, "full_speed"]) == ["s3/best", "s4/best", "full_speed"]
    assert policy_labels([a, "full_speed"]) == ["best", "full_speed"]
    out = tmp_path / "eval"
    assert main(["evaluate", "--policy", f"{a},{b}", "--env", "CraneLift-v1", "--scenarios",
                 "heldout", "--n", "2", "--out", str(out), "--no-progress"]) == 0
    with (out / "evaluation.csv").open() as fh:
        rows = {r["policy"]: r for r in csv.DictReader(fh)}
    assert set(rows) == {"s3/best", "s4/best"}
    assert all(r["episodes"] == "2" for r in rows.values())
    assert rows["s3/best"]["fc_energy"] != rows["s4/best"]["fc_energy"]
    capsys.readouterr()
    again = str(tmp_path / "s3" / "." / "best")
    assert main(["evaluate", "--policy", f"{a},{again}", "--env", "CraneLift-v1",
                 "--scenarios", "heldout", "--n", "2", "--out", str(tmp_path / "e2")]) == 2
    assert "given more than once" in capsys.readouterr().err
    assert main(["evaluate", "--policy", "tuned,tuned", "--scenarios", "table3", "--n", "1",
                 "--out", str(tmp_path / "e3")]) == 2


def test_v1_report_refuses_an_agent_given_twice(tmp_path, capsys):
    from scripts.v1_report import main as report

    assert report(["--preset", "friction", "--n", "2", "--agents", "tuned", "--planner-n", "0",
                   "--out", str(tmp_path / "r")]) == 2
    assert "given more than once" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
