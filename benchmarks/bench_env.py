"""Environment benchmark: control steps per second of CraneLift-v0 and the Python overhead
per step beyond the physics. Prints figures; asserts nothing.

    python benchmarks/bench_env.py                # full run, ~1-2 min on 2 cores
    python benchmarks/bench_env.py --quick        # fewer steps and repeats

Measured, side by side in one run (default fast fidelity, control period 0.1 s = 100 RK4
steps of 1e-3 s):

* the single env through ``gymnasium.make`` (TimeLimit, OrderEnforcing, PassiveEnvChecker);
  the same env unwrapped; the physics kernel call alone on the same control periods
  (``advance``, 100 RK4 steps each, replayed); and the difference, the Python + task overhead
  per step (resets included); and the same at a control period of one RK4 step, where the
  physics is ~1 us and the overhead is measured directly rather than as a small difference;
* the Gymnasium vector env at N = 1, 4, 16, 64, 256 with the serial and the parallel task
  kernel, the latter at 1 and 2 threads (``numba.set_num_threads``): sub-env steps per second
  and the 2-thread / 1-thread scaling;
* the SB3 VecEnv at 16 and 256 envs;
* start-up in a fresh process: ``import crane_env`` + ``gymnasium.make`` + first reset + first
  step, with the numba cache warm and with an empty cache (cold compile).

Each figure is the median over ``--repeats`` timed runs after a warm-up; actions are uniform
random in [-1, 1]; episodes reset as they end, so resets are included. The targets are those of
the project's performance issue (2-core machine); each line says MET or MISSED.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

from crane_env.envs import ENV_ID, register_envs
from crane_env.kernel import layout as L

ROOT = Path(__file__).resolve().parents[1]
TARGET_OVERHEAD_US = 10.0  # <= per single-env step beyond the kernel call
TARGET_SCALING = 1.8  # >= 2-thread / 1-thread, N >= 16
TARGET_CACHED_S = 1.5
TARGET_COLD_S = 10.0
VECTOR_SIZES = (1, 4, 16, 64, 256)


def _median_rate(step, items_per_call: int, n_calls: int, repeats: int,
                 max_s: float = 1.5) -> float:
    """Median over ``repeats`` of items/s of ``n_calls`` calls of ``step(k)``; a repeat stops
    early after ``max_s`` seconds (at least 3 calls), so a slow configuration (threads
    oversubscribed on a loaded machine) cannot stall the run."""
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        done = 0
        while done < n_calls:
            step(done)
            done += 1
            if done >= 3 and time.perf_counter() - t0 > max_s:
                break
        rates.append(done * items_per_call / (time.perf_counter() - t0))
    return statistics.median(rates)


# ---------------------------------------------------------------- single env


def bench_single(steps: int, repeats: int, kwargs: dict) -> dict:
    """Steps/s of the wrapped and unwrapped single env, the kernel call alone and the
    overhead (us per step), interleaved in the same run.

    Every timed run starts with ``reset(seed=0)`` and plays the same actions, so each run
    integrates the same lifts. The kernel-alone figure replays exactly those control periods
    (the state, parameters and action before each step, recorded once) through
    ``crane_env.kernel.advance``: the same physics without the task and the Python around it.
    """
    from crane_env.kernel import advance

    env = gym.make(ENV_ID, **kwargs)
    raw = env.unwrapped
    task = raw.task
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 1)).astype(np.float32)

    limit = env.spec.max_episode_steps  # the unwrapped env is truncated by hand, alike

    def run(e, record=None):
        e.reset(seed=0)
        length = 0
        for k in range(steps):
            if record is not None:
                record.append((task.ys[0].copy(), task.ps[0].copy(), float(task.t[0])))
            _, _, term, trunc, _ = e.step(actions[k])
            length += 1
            if term or trunc or length >= limit:
                e.reset()
                length = 0

    rec: list = []
    run(raw, rec)
    work = np.zeros((5, L.N_STATE))
    aux = np.zeros(L.N_AUX)
    y = np.zeros(L.N_STATE)
    dt, nsub = task.dt, task.substeps
    w_cmds = [float(np.clip(actions[k, 0], -1, 1)) * rec[k][1][L.P_W0] for k in range(steps)]

    def kernel_only():
        for k in range(steps):
            y0, p, t = rec[k]
            y[:] = y0
            advance(t, y, p, w_cmds[k], dt, nsub, work, aux)

    run(env)
    kernel_only()
    wrapped, unwrapped, kern = [], [], []
    for _ in range(repeats):
        for e, out in ((env, wrapped), (raw, unwrapped)):
            t0 = time.perf_counter()
            run(e)
            out.append((time.perf_counter() - t0) / steps)
        t0 = time.perf_counter()
        kernel_only()
        kern.append((time.perf_counter() - t0) / steps)
    w, u, k = (statistics.median(v) * 1e6 for v in (wrapped, unwrapped, kern))
    return {"steps_per_s": 1e6 / w, "unwrapped_steps_per_s": 1e6 / u, "step_us": w,
            "unwrapped_step_us": u, "kernel_us": k, "overhead_us": w - k,
            "overhead_unwrapped_us": u - k, "wrappers_us": w - u,
            "overhead_min_us": min(wrapped) * 1e6 - min(kern) * 1e6}


# ---------------------------------------------------------------- vector envs


def bench_vector(num_envs: int, steps: int, repeats: int, kwargs: dict,
                 parallel: bool | None = None) -> float:
    """Sub-env steps per second of the Gymnasium vector env (num_envs x vector steps)."""
    envs = gym.make_vec(ENV_ID, num_envs=num_envs, parallel=parallel, **kwargs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    n = max(10, steps // num_envs)
    actions = rng.uniform(-1, 1, (n, num_envs, 1)).astype(np.float32)

    def step(k):
        envs.step(actions[k])

    for k in range(min(n, 5)):
        step(k)
    return _median_rate(step, num_envs, n, repeats)


def bench_vector_threads(steps: int, repeats: int, kwargs: dict,
                         sizes=VECTOR_SIZES) -> dict:
    """Per N: serial task kernel, and the parallel one at 1 and 2 threads."""
    out = {}
    threads = numba.config.NUMBA_NUM_THREADS
    for n in sizes:
        row = {"serial": bench_vector(n, steps, repeats, kwargs, parallel=False)}
        for t in sorted({1, min(2, threads)}):
            numba.set_num_threads(t)
            try:
                row[f"parallel_{t}t"] = bench_vector(n, steps, repeats, kwargs, parallel=True)
            finally:
                numba.set_num_threads(threads)
        row["scaling"] = row.get("parallel_2t", row["parallel_1t"]) / row["parallel_1t"]
        row["default"] = "parallel" if _default_parallel(n) else "serial"
        out[n] = row
    return out


def _default_parallel(n: int) -> bool:
    from crane_env.envs.lift import PARALLEL_THRESHOLD

    return n >= PARALLEL_THRESHOLD


def bench_sb3(num_envs: int, steps: int, repeats: int, kwargs: dict) -> float:
    from crane_env.envs.sb3 import CraneLiftSB3VecEnv

    venv = CraneLiftSB3VecEnv(num_envs=num_envs, seed=0, **kwargs)
    venv.reset()
    rng = np.random.default_rng(0)
    n = max(10, steps // num_envs)
    actions = rng.uniform(-1, 1, (n, num_envs, 1)).astype(np.float32)

    def step(k):
        venv.step(actions[k])

    for k in range(min(n, 5)):
        step(k)
    return _median_rate(step, num_envs, n, repeats)


# ---------------------------------------------------------------- start-up

_STARTUP = """
import time
t0 = time.perf_counter()
import gymnasium as gym
import crane_env
from crane_env.envs import ENV_ID, register_envs
from crane_env.kernel import layout as L
register_envs()
env = gym.make(ENV_ID)
env.reset(seed=0)
env.step(env.action_space.sample())
print(time.perf_counter() - t0)
"""


def _run_startup(cache_dir: str | None) -> float:
    """Seconds of this benchmark's start-up snippet in a fresh interpreter (bench_kernel's
    runner)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_kernel import _run_startup as run_snippet

    return run_snippet(cache_dir, _STARTUP)


def bench_startup(repeats: int = 3, cold: bool = True) -> dict:
    """Seconds for import + gymnasium.make + first reset + first step in a fresh process:
    ``cold`` with an empty NUMBA_CACHE_DIR (compiles what the env needs), ``cached`` with it
    populated (or the user's cache when ``cold`` is off)."""
    res = {}
    with tempfile.TemporaryDirectory(prefix="crane_bench_env_numba_") as d:
        cache = None
        if cold:
            res["cold"] = _run_startup(os.path.join(d, "cold"))
            cache = os.path.join(d, "cold")
        else:
            _run_startup(None)
        res["cached"] = statistics.median(_run_startup(cache) for _ in range(repeats))
    if "cold" in res:
        res["compile"] = res["cold"] - res["cached"]
    return res


# ---------------------------------------------------------------- report


def _verdict(value: float, target: float, at_least: bool) -> str:
    ok = value >= target if at_least else value <= target
    return "MET" if ok else "MISSED"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=None, help="control steps per timed run")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--fidelity", choices=("fast", "full"), default="fast")
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile start-up")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    steps = args.steps or (300 if args.quick else 2000)
    reps = args.repeats or (2 if args.quick else 5)
    register_envs()
    kwargs = {"fidelity": args.fidelity}
    wall0 = time.perf_counter()
    res: dict = {"fidelity": args.fidelity, "steps": steps, "repeats": reps,
                 "load_avg_1min": os.getloadavg()[0]}
    print(f"CraneLift-v0, fidelity={args.fidelity}, control period 0.1 s; {os.cpu_count()} "
          f"CPUs, numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads), load "
          f"{os.getloadavg()[0]:.2f}; median of {reps} runs of ~{steps} steps\n")

    s = bench_single(steps, reps, kwargs)
    res["single"] = s
    # the same with one RK4 step per env step (control period = the default RK4 step): the
    # physics shrinks to ~1 us, so the overhead is no longer a small difference of two large,
    # noisy times
    from crane_env.envs.lift import resolve_config
    from crane_env.packing import default_dt

    dt = default_dt(resolve_config(None, args.fidelity))
    s1 = bench_single(2 * steps, 2 * reps + 1, {**kwargs, "control_period": dt})
    res["single_one_substep"] = s1
    print(f"  single env (gymnasium.make)        {s['steps_per_s']:9.0f} steps/s  "
          f"({s['step_us']:.1f} us/step)")
    print(f"  single env, unwrapped              {s['unwrapped_steps_per_s']:9.0f} steps/s  "
          f"({s['unwrapped_step_us']:.1f} us/step)")
    print(f"  kernel call alone (advance)        {1e6 / s['kernel_us']:9.0f} calls/s  "
          f"({s['kernel_us']:.1f} us)")
    print(f"  overhead per step beyond the kernel: {s['overhead_us']:.1f} us through "
          f"gymnasium.make (target <= {TARGET_OVERHEAD_US:g}: "
          f"{_verdict(s['overhead_us'], TARGET_OVERHEAD_US, False)}); "
          f"{s['overhead_unwrapped_us']:.1f} us unwrapped; wrappers {s['wrappers_us']:.1f} us")
    print(f"  same, control period = RK4 step ({dt:g} s, 1 substep): step {s1['step_us']:.1f} us,"
          f" kernel call {s1['kernel_us']:.1f} us -> overhead {s1['overhead_us']:.1f} us "
          f"(target <= {TARGET_OVERHEAD_US:g}: "
          f"{_verdict(s1['overhead_us'], TARGET_OVERHEAD_US, False)}); unwrapped "
          f"{s1['overhead_unwrapped_us']:.1f} us; wrappers {s1['wrappers_us']:.1f} us")

    v = bench_vector_threads(steps * 2, reps, kwargs)
    res["vector"] = v
    print("\n  vector env, sub-env steps/s:   N   serial  parallel 1t  parallel 2t  scaling"
          "  (default)")
    for n, row in v.items():
        verdict = (f"  >= {TARGET_SCALING:g}: {_verdict(row['scaling'], TARGET_SCALING, True)}"
                   if n >= 16 else "")
        print(f"  {'':30s}{n:3d} {row['serial']:8.0f} {row['parallel_1t']:12.0f} "
              f"{row.get('parallel_2t', float('nan')):12.0f} {row['scaling']:7.2f}x"
              f"  ({row['default']}){verdict}")

    res["sb3"] = {}
    for n in (16, 256):
        rate = bench_sb3(n, steps * 2, reps, kwargs)
        res["sb3"][n] = rate
        print(f"  SB3 VecEnv, {n:4d} envs               {rate:9.0f} steps/s")

    su = bench_startup(repeats=2 if args.quick else 3, cold=not args.no_cold)
    res["startup_s"] = su
    print(f"\n  start-up, warm cache (import + make + reset + step)  {su['cached']:.2f} s   "
          f"<= {TARGET_CACHED_S:g}: {_verdict(su['cached'], TARGET_CACHED_S, False)}")
    if "cold" in su:
        print(f"  start-up, empty numba cache                          {su['cold']:.2f} s   "
              f"<= {TARGET_COLD_S:g}: {_verdict(su['cold'], TARGET_COLD_S, False)}  "
              f"(compile ~ {su['compile']:.2f} s)")
    res["total_s"] = time.perf_counter() - wall0
    print(f"\n(benchmark took {res['total_s']:.0f} s, load {os.getloadavg()[0]:.2f})")
    if args.json:
        from crane_env.io import atomic_write_text

        atomic_write_text(args.json, json.dumps(res, indent=2, default=float))
    return res


if __name__ == "__main__":
    main()
