"""``crane-env demo``: the showcase run by ``make demo``."""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="the showcase: reference lift, baselines, recording")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory")
    p.set_defaults(func=run)


def run(args) -> int:
    import crane_env
    from crane_env.io import check_writable
    from crane_env.packing import default_dt
    from crane_env.reproduction import headline, summary_lines

    out = check_writable(Path(args.out))
    cfg = crane_env.load_config("paper")
    print("crane_env demo: the paper's reference crane (full model: drum in its bearing,")
    print(f"inertial sheaves, {default_dt(cfg) * 1e3:g} ms steps), full-speed lift out of a "
          "10 m cell guide\n")
    t0 = time.time()
    h = headline(cfg)
    for line in summary_lines(h):
        print("  " + line)
    print(f"  ({time.time() - t0:.1f} s wall for two lifts of 18-22 s and Table 3's 28 t case "
          "at 8 ship phases)\n")
    print("  paper vs model for every figure and Table 3: docs/reproduction/reproduction.md")
    print("  regenerate with: crane-env reproduce --out docs/reproduction\n")

    import warnings

    with warnings.catch_warnings():
        # the v0 sections run CraneLift-v0 on purpose (its committed agents): Gymnasium's
        # "out of date, consider v1" warning is not news to the demo's reader
        warnings.filterwarnings("ignore", message=r".*CraneLift-v0 is out of date")
        for section in _SECTIONS:
            section(out)
    return 0


def _section(module: str):
    """A demo section contributed by another part of the toolkit, if it is installed."""

    def run_section(out: Path) -> None:
        if importlib.util.find_spec(module.split(".")[0]) is None:
            return
        if importlib.util.find_spec(module) is None:
            return
        fn = getattr(importlib.import_module(module), "demo_section", None)
        if fn is not None:
            fn(out)

    return run_section


_SECTIONS = (_section("baselines.demo"), _section("agents.demo"),
             _section("agents.demo_v1"), _section("crane_env.recording"))
