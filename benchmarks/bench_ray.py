"""Speed-up of ``--ray`` on this machine: evaluate, tune and the planner, local against Ray.

    .venv/bin/python benchmarks/bench_ray.py [--cpus 2] [--out /tmp/bench_ray] [--jobs evaluate,tune,plan]

Each job runs as the command line does (a subprocess of ``crane-env``), first locally, then
with ``--ray --num-cpus CPUS`` (a local cluster started by the command: its start-up and the
warm-up are inside the timing), then the two output directories are compared file by file
(every file but ``timing.json`` must be byte-identical). A second figure times the same Ray
work inside one driver whose cluster is already up and warm: what a long job on a running
cluster sees. The numba cache is warm for both (run once before). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

JOBS = {
    # 7 baselines x 128 held-out lifts: 14 tasks of 64 lifts
    "evaluate": ["evaluate", "--policy", "all", "--n", "128", "--episodes", "--no-progress"],
    # 48 train lifts, population 8 (+ 4 seeds in generation 1), 3 generations
    "tune": ["tune", "--n-train", "48", "--popsize", "8", "--generations", "3",
             "--n-heldout", "16"],
    # the reports' planner (corrections to tuned_v1_friction) on 8 held-out lifts
    "plan": ["plan", "--n", "8", "--no-progress"],
}


def run(argv: list[str], out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "crane_env.cli", *argv, "--out", str(out)],
                   check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def same(a: Path, b: Path) -> bool:
    names = sorted(f.name for f in a.iterdir() if f.is_file() and f.name != "timing.json")
    return names == sorted(f.name for f in b.iterdir() if f.is_file()
                           and f.name != "timing.json") and all(
        (a / n).read_bytes() == (b / n).read_bytes() for n in names)


def warm_driver(cpus: int, jobs: list[str], root: Path) -> dict[str, float]:
    """The Ray part of each job in one driver whose cluster is already up and warm; also the
    start-up (``ray.init``) and the warm-up of the cluster it starts."""
    import ray

    from crane_env import distributed
    from crane_env.cli import main

    t0 = time.perf_counter()
    cluster = distributed.connect(num_cpus=cpus, log=None, warm=False)
    t1 = time.perf_counter()
    distributed.warm_up(cluster, log=None)
    t2 = time.perf_counter()
    distributed.warm_up(cluster, log=None)
    out = {"start": t1 - t0, "warm-up": t2 - t1, "warm-up again": time.perf_counter() - t2}
    assert ray.is_initialized()
    try:
        for job in jobs:
            d = root / f"{job}_warm"
            t0 = time.perf_counter()
            assert main([*JOBS[job], "--out", str(d), "--ray"]) == 0
            out[job] = time.perf_counter() - t0
    finally:
        distributed.close(cluster)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpus", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_ray"))
    ap.add_argument("--jobs", default=",".join(JOBS))
    args = ap.parse_args()
    jobs = [j for j in args.jobs.split(",") if j]
    shutil.rmtree(args.out, ignore_errors=True)
    args.out.mkdir(parents=True)
    rows = []
    for job in jobs:
        t_local = run(JOBS[job], args.out / f"{job}_local")
        t_ray = run([*JOBS[job], "--ray", "--num-cpus", str(args.cpus)], args.out / f"{job}_ray")
        ok = same(args.out / f"{job}_local", args.out / f"{job}_ray")
        rows.append([job, t_local, t_ray, ok])
        print(f"{job}: local {t_local:.1f} s, ray {t_ray:.1f} s, identical {ok}", flush=True)
    warm = warm_driver(args.cpus, jobs, args.out)
    print(f"\nload average: {os.getloadavg()[0]:.1f} (1 min); local cluster of {args.cpus} "
          f"CPUs: ray.init {warm['start']:.1f} s, first warm-up {warm['warm-up']:.1f} s (new "
          f"worker, numba cache warm), a second one {warm['warm-up again']:.2f} s\n")
    print("| job | local (s) | `--ray`, cold cluster (s) | speed-up | `--ray`, warm cluster "
          "(s) | speed-up | outputs identical |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for job, t_local, t_ray, ok in rows:
        print(f"| {job} | {t_local:.1f} | {t_ray:.1f} | {t_local / t_ray:.2f}x | {warm[job]:.1f} "
              f"| {t_local / warm[job]:.2f}x | {'yes' if ok else 'NO'} |")


if __name__ == "__main__":
    main()
