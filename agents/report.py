"""The agents' evaluation table against the baselines on the held-out set, and the regression
figures of the committed agents (``agents/trained/<algo>/expected.json``).

    python -m agents.report [--n 64] [--out out/agents] [--write-expected]

The table comes from ``baselines.evaluate`` (the project's harness) when it is importable,
otherwise from :mod:`agents.evaluate` (the same figures: success rate, lift time, energies).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents import TRAINED_DIR
from agents.demo import committed_agents

#: held-out scenarios of the regression guard (tests/test_agents.py)
EXPECTED_N = 16


def write_expected(run: Path, n: int = EXPECTED_N) -> dict:
    """Evaluate a committed agent and the full-speed baseline on the first ``n`` held-out
    scenarios with :mod:`agents.evaluate` and store the figures in ``expected.json``."""
    from agents.envs import heldout_scenarios
    from agents.evaluate import FullSpeed, run_episodes, summarize
    from agents.policy import SB3Policy

    sc = heldout_scenarios(n)
    agent = summarize(run_episodes(SB3Policy(run), sc))
    ref = summarize(run_episodes(FullSpeed(), sc))
    data = {"n_scenarios": n, "scenarios": "heldout (seeds 10000 + i)", "agent": agent,
            "full_speed": ref,
            "ratio_friction_plus_contact": agent["friction_plus_contact"]
            / ref["friction_plus_contact"],
            "ratio_lift_time": agent["lift_time"] / ref["lift_time"]}
    from crane_env.io import atomic_write_text

    atomic_write_text(run / "expected.json", json.dumps(data, indent=2) + "\n")
    return data


def table(n: int = 64, out: Path | None = None) -> str:
    """Markdown table of every baseline and committed agent on the first ``n`` held-out
    scenarios."""
    runs = committed_agents()
    try:
        from baselines.evaluate import evaluate, format_markdown, summarize, write_table
        from baselines.profiles import BASELINES
        from baselines.scenario_sets import get_scenario_set
    except ImportError:
        from agents.evaluate import FullSpeed, evaluate_policies, format_table
        from agents.policy import SB3Policy

        pols = [FullSpeed()]
        for r in runs:
            p = SB3Policy(r)
            p.name = f"{p.algo}_agent"
            pols.append(p)
        return format_table(evaluate_policies(pols, n=n), reference="full_speed")
    from agents.policy import SB3Policy

    sc = get_scenario_set("heldout", n)
    results = []
    for name in BASELINES:
        try:
            results += evaluate(name, sc, progress=False)
        except FileNotFoundError:  # tuned.json missing
            continue
    for r in runs:
        pol = SB3Policy(r)
        results += evaluate(pol, sc, progress=False, name=f"{pol.algo}_agent")
    rows = summarize(results)
    if out is not None:
        from crane_env.io import atomic_dir

        with atomic_dir(out) as tmp:
            write_table(rows, tmp / "heldout_table",
                        preamble=f"Baselines and agents on the first {n} held-out scenarios")
    return format_markdown(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--out", type=Path, default=Path("out/agents"))
    ap.add_argument("--write-expected", action="store_true",
                    help="(re)write agents/trained/<algo>/expected.json")
    args = ap.parse_args(argv)
    if args.write_expected:
        for run in committed_agents():
            d = write_expected(run)
            print(f"{run.relative_to(TRAINED_DIR.parent.parent)}: {json.dumps(d['agent'])}")
    print(table(args.n, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
