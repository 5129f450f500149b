"""``crane-env``: one command line with subcommands.

Subcommands are contributed by the packages that own them: each provides
``add_parser(subparsers)`` that registers its parser and sets ``func`` (a callable taking the
parsed arguments and returning an exit code).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time
from pathlib import Path

PLUGINS = ("crane_env.cli_demo", "baselines.cli", "agents.cli", "crane_env.recording_cli")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="crane-env", description="Energy-efficient hoisting of ship-to-shore cranes: "
        "simulate lifts, reproduce the paper, evaluate and train hoist policies.")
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
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write DIR/simulate.md (the figures) and DIR/simulate.png (the "
                        "time series)")
    p.set_defaults(func=_simulate)


#: why simulate() stopped early, by Trajectory.status
STOP_REASONS = {
    1: "the state became non-finite (numerical failure)",
    2: "energy-ledger failure: the work done on the system no longer matches its stored "
       "energy plus dissipation (typically the box reaching the trolley, or a step above the "
       "stability limit)",
    3: "Cardan singularity: the container's pitch passed 80 degrees (the angles are singular "
       "at 90; crane_env.kernel.geometry.PITCH_LIMIT)",
}


def _figure(label: str, value: float, scale: float, unit: str, fmt: str, why: str) -> str:
    """One line of the simulate report; a figure that could not be computed says so."""
    if value is None or not math.isfinite(value):
        return f"  {label:<20}     not computed ({why})"
    return f"  {label:<20}{value / scale:{fmt}} {unit}".rstrip()


def _simulate(args) -> int:
    import warnings

    import crane_env
    from crane_env.kernel import STATUS_OK

    if not (math.isfinite(args.t_end) and args.t_end > 0):
        raise crane_env.ConfigError("--t-end", f"{args.t_end:g} s: a positive duration is "
                                               "required")
    if args.out is not None:
        from crane_env.io import check_writable

        check_writable(args.out)
    t0 = time.time()
    sc = crane_env.Scenario(cargo_mass=args.mass, gap_x=args.gap, gap_y=args.gap)
    tr = crane_env.simulate(args.config, sc, args.speed, t_end=args.t_end)
    wall = time.time() - t0
    t_last = float(tr.t[-1]) if len(tr.t) else 0.0
    stopped = tr.status != STATUS_OK
    span = (f"stopped at {t_last:.2f} s of {args.t_end:g} s" if stopped
            else f"{args.t_end:g} s")
    head = (f"{tr.config.name}: {args.mass / 1e3:.1f} t, gap {args.gap * 1e3:.0f} mm, "
            f"speed reference {args.speed:g}, {span}")
    print(f"{head} in {wall:.2f} s wall")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an empty window's mean: reported
        lift_off, rim, exit_ = tr.lift_off_time(), tr.rim_clear_time(), tr.hold_exit_time()
        power = tr.lifting_power()
        friction = tr.mean_wall_friction_power()
        closure = crane_env.closure_error(tr)
    no_lift = "the box never lifted off the floor"
    lines = [
        _figure("lift-off", lift_off, 1.0, "s", "8.2f", no_lift),
        _figure("top clears the rim", rim, 1.0, "s", "8.2f", "the top never cleared the rim"),
        _figure("leaves the hold", exit_, 1.0, "s", "8.2f", "the box never left the hold"),
        _figure("lifting power", power, 1e3, "kW", "8.1f",
                no_lift if math.isnan(lift_off) else "no samples from 3 s after lift-off "
                "to the hold exit"),
        _figure("wall friction power", friction, 1e3, "kW", "8.3f", "no samples in the hold")
        + (" (mean in hold)" if math.isfinite(friction) else ""),
        _figure("peak contact force", float(tr.peak_corner_force.max()), 1e3, "kN", "8.1f",
                "non-finite forces"),
        _figure("peak fall tension", float(tr.peak_fall_tension.max()), 1e3, "kN", "8.1f",
                "non-finite tensions"),
        _figure("motor energy", float(tr.energy["motor_work"][-1]), 1e6, "MJ", "8.3f",
                "non-finite energy"),
        _figure("ledger closure", closure, 1.0, "", "8.1e", "non-finite energies"),
    ]
    for line in lines:
        print(line)
    if args.out is not None:
        from crane_env.figures import simulation_figure
        from crane_env.io import atomic_write_text

        md = atomic_write_text(Path(args.out) / "simulate.md",
                               "\n".join([f"# {head}", "", "```", *lines, "```", ""]))
        png = simulation_figure(tr, Path(args.out) / "simulate.png", title=head)
        print(f"wrote {md} and {png}")
    if stopped:
        reason = STOP_REASONS.get(int(tr.status), f"kernel status {tr.status}")
        print(f"crane-env simulate: error: the simulation stopped early at {t_last:.2f} s of "
              f"{args.t_end:g} s: {reason}", file=sys.stderr)
        return 1
    return 0


def _add_reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce the paper's Figs. 9-13 and Table 3")
    p.add_argument("--out", type=Path, default=Path("docs/reproduction"))
    p.add_argument("--config", default="paper")
    p.add_argument("--phases", type=int, default=8, help="ship phases averaged in Table 3")
    p.add_argument("--quick", action="store_true", help="reduced grid (for tests)")
    p.add_argument("--force", action="store_true",
                   help="replace a report already in --out (the shipped docs/reproduction too)")
    p.set_defaults(func=_reproduce)


def _reproduce(args) -> int:
    from crane_env.reproduction import write_report

    if (args.out / "reproduction.md").exists() and not args.force:
        print(f"crane-env reproduce: error: {args.out} already holds a report "
              f"({args.out / 'reproduction.md'}); give another --out, or --force to replace it",
              file=sys.stderr)
        return 2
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
    except KeyboardInterrupt:
        print(f"crane-env {args.command}: interrupted (outputs are written atomically: files "
              "already there are whole, the interrupted one was not written)", file=sys.stderr)
        return 130
    except OSError as exc:  # a full disk, a file removed under us...
        print(f"crane-env {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
