"""``crane-env``: one command line with subcommands.

Subcommands are contributed by the packages that own them: each provides
``add_parser(subparsers)`` that registers its parser and sets ``func`` (a callable taking the
parsed arguments and returning an exit code).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

PLUGINS = ("crane_env.cli_demo", "baselines.cli", "agents.cli", "crane_env.recording_cli")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="crane-env", description="Energy-efficient hoisting of ship-to-shore cranes: "
        "simulate lifts, reproduce the seed paper, evaluate and train hoist policies.")
    from crane_env._version import __version__

    parser.add_argument("--version", action="version", version=f"crane-env {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_simulate(sub)
    _add_reproduce(sub)
    for name in PLUGINS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and (exc.name == name or name.startswith(exc.name + ".")):
                continue  # that part of the toolkit is not installed
            raise
        module.add_parser(sub)
    return parser


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="simulate one full-speed lift and print its figures")
    p.add_argument("--config", default="paper", help="profile name or YAML path")
    p.add_argument("--mass", type=float, default=28000.0, help="cargo mass (kg)")
    p.add_argument("--gap", type=float, default=0.010, help="gap per side (m)")
    p.add_argument("--speed", type=float, default=1.0, help="speed reference in [-1, 1]")
    p.add_argument("--t-end", type=float, default=18.0, help="duration (s)")
    p.set_defaults(func=_simulate)


def _simulate(args) -> int:
    import crane_env

    t0 = time.time()
    sc = crane_env.Scenario(cargo_mass=args.mass, gap_x=args.gap, gap_y=args.gap)
    tr = crane_env.simulate(args.config, sc, args.speed, t_end=args.t_end)
    wall = time.time() - t0
    print(f"{tr.config.name}: {args.mass / 1e3:.1f} t, gap {args.gap * 1e3:.0f} mm, "
          f"speed reference {args.speed:g}, {args.t_end:g} s in {wall:.2f} s wall")
    print(f"  lift-off            {tr.lift_off_time():8.2f} s")
    print(f"  top clears the rim  {tr.rim_clear_time():8.2f} s")
    print(f"  leaves the hold     {tr.hold_exit_time():8.2f} s")
    print(f"  lifting power       {tr.lifting_power() / 1e3:8.1f} kW")
    print(f"  wall friction power {tr.mean_wall_friction_power() / 1e3:8.3f} kW (mean in hold)")
    print(f"  peak contact force  {tr.peak_corner_force.max() / 1e3:8.1f} kN")
    print(f"  peak fall tension   {tr.peak_fall_tension.max() / 1e3:8.1f} kN")
    print(f"  motor energy        {tr.energy['motor_work'][-1] / 1e6:8.3f} MJ")
    print(f"  ledger closure      {crane_env.closure_error(tr):8.1e}")
    return 0


def _add_reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce the paper's Figs. 9-13 and Table 3")
    p.add_argument("--out", type=Path, default=Path("docs/reproduction"))
    p.add_argument("--config", default="paper")
    p.add_argument("--phases", type=int, default=8, help="ship phases averaged in Table 3")
    p.add_argument("--quick", action="store_true", help="reduced grid (for tests)")
    p.set_defaults(func=_reproduce)


def _reproduce(args) -> int:
    from crane_env.reproduction import write_report

    report = write_report(args.out, config=args.config, phases=args.phases, quick=args.quick)
    print(f"wrote {report} and the figures beside it")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from crane_env.errors import ConfigError

    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"crane-env: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
