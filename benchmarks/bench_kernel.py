"""Kernel benchmark: cost of the right-hand side, the RK4 step, throughput, start-up, and the
speed-up over scipy's solve_ivp and over the un-jitted kernel. Prints figures; asserts nothing.

    python benchmarks/bench_kernel.py            # full run, ~30 s on 2 cores
    python benchmarks/bench_kernel.py --quick    # fewer repeats and smaller sizes

Every figure is the median over ``--repeats`` runs (5 by default), for the paper profile (full
model: drum bearing + inertial sheaves) and the fast variant (rigid drum, massless sheaves), at
a realistic hoisting state: the initial state advanced 2 s at full speed, ropes loaded and the
container in the hold. The targets are those of the project's performance issue (2-core
machine); each line says MET or MISSED.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from numba import njit

import crane_env
from crane_env import kernel as K
from crane_env.kernel import layout as L
from crane_env.kernel import rhs
from crane_env.packing import default_dt, initial_state, pack_params

ROOT = Path(__file__).resolve().parents[1]
HOIST_TIME = 2.0  # s of full-speed hoisting before the measurements
CARGO = 32000.0  # kg

# targets of the performance issue (2-core machine)
TARGET_RHS_NS = {"full": 500.0, "fast": 300.0}  # <=
TARGET_SIM_RATE = {"full": 300.0, "fast": 1000.0}  # >= simulated s per wall s per core
TARGET_CACHED_S = 1.5  # <= import + first simulate, warm cache
TARGET_COLD_S = 10.0  # <= the same with an empty numba cache
TARGET_VS_SOLVE_IVP = 10.0  # >= wall-time ratio
TARGET_VS_NOJIT = 50.0  # >= wall-time ratio


# ---------------------------------------------------------------- setup


@dataclass
class Case:
    """One fidelity at its hoisting state."""
    name: str
    cfg: object
    p: np.ndarray
    y: np.ndarray  # state at t0 (do not modify: copy it)
    t0: float
    h: float  # default RK4 step (s)

    @property
    def w_cmd(self) -> float:
        return float(self.p[L.P_W0])


def fast_config(cfg=None):
    cfg = crane_env.load_config("paper") if cfg is None else cfg
    return cfg.replace(model={"sheaves": "massless", "drum_support": "rigid"})


def make_case(name: str, hoist_time: float = HOIST_TIME) -> Case:
    """``name`` 'full' (paper profile) or 'fast'; state after ``hoist_time`` s at full speed."""
    cfg = crane_env.load_config("paper")
    if name == "fast":
        cfg = fast_config(cfg)
    sc = crane_env.Scenario(cargo_mass=CARGO)
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    h = default_dt(cfg)
    nsteps = int(round(hoist_time / h))
    st = K.advance(0.0, y, p, p[L.P_W0], h, nsteps, K.new_work(), np.zeros(L.N_AUX))
    if st != K.STATUS_OK:
        raise RuntimeError(f"{name}: non-finite state while hoisting to the benchmark state")
    return Case(name, cfg, p, y, nsteps * h, h)


def machine_info(case: Case | None = None) -> dict:
    """CPU, cores, numba threading layer (found by running the parallel batch kernel on two
    copies of ``case``'s state) and library versions."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    # the threading layer is only known once a parallel function has run
    try:
        case = make_case("fast", hoist_time=0.0) if case is None else case
        n = 2
        K.batch_advance_parallel(np.full(n, case.t0), np.tile(case.y, (n, 1)),
                                 np.tile(case.p, (n, 1)), np.full(n, case.w_cmd), case.h, 1,
                                 K.new_work(n), np.zeros((n, L.N_AUX)),
                                 np.zeros(n, dtype=np.int64))
        layer = numba.threading_layer()
    except Exception as exc:  # noqa: BLE001 - informational only
        layer = f"unknown ({type(exc).__name__})"
    return {
        "cpu": cpu, "cores": os.cpu_count(), "usable_cores": usable,
        "numba_threads": numba.config.NUMBA_NUM_THREADS, "threading_layer": layer,
        "python": platform.python_version(), "numba": numba.__version__,
        "numpy": np.__version__, "load_avg_1min": os.getloadavg()[0],
        "kernel_hash": K.KERNEL_HASH,
    }


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# ---------------------------------------------------------------- 1. RHS evaluation


@njit
def _rhs_loop(t, y, p, w_cmd, dy, aux, n):
    """``n`` evaluations of the right-hand side inside compiled code (no call overhead)."""
    acc = 0.0
    for i in range(n):
        # a time that moves by 1 fs per call keeps the calls from being folded together
        rhs(t + i * 1e-15, y, p, w_cmd, dy, aux)
        acc += dy[L.S_VEL + 2]
    return acc


def bench_rhs(case: Case, n: int = 200_000, repeats: int = 5) -> float:
    """Nanoseconds per right-hand-side evaluation."""
    y = case.y.copy()
    dy = np.zeros(L.N_STATE)
    aux = np.zeros(L.N_AUX)
    _rhs_loop(case.t0, y, case.p, case.w_cmd, dy, aux, 10)  # compile
    sec = _median_time(lambda: _rhs_loop(case.t0, y, case.p, case.w_cmd, dy, aux, n), repeats)
    return sec / n * 1e9


# ---------------------------------------------------------------- 2. RK4 step


def bench_step(case: Case, nsteps: int = 20_000, repeats: int = 5) -> float:
    """Microseconds per RK4 step (K.advance over ``nsteps`` steps, at most 1 s simulated per
    call so the container stays in the realistic range; repeated from the same state)."""
    per_call = max(1, min(nsteps, int(round(1.0 / case.h))))
    calls = max(1, nsteps // per_call)
    y = case.y.copy()
    work = K.new_work()
    aux = np.zeros(L.N_AUX)

    def run():
        for _ in range(calls):
            y[:] = case.y
            K.advance(case.t0, y, case.p, case.w_cmd, case.h, per_call, work, aux)

    run()  # warm
    return _median_time(run, repeats) / (calls * per_call) * 1e6


# ---------------------------------------------------------------- 3. throughput


def bench_throughput(case: Case, t_sim: float = 10.0, repeats: int = 5) -> float:
    """Simulated seconds per wall second, one core, at the default step of the fidelity."""
    nsteps = int(round(t_sim / case.h))
    y = case.y.copy()
    work = K.new_work()
    aux = np.zeros(L.N_AUX)

    def run():
        y[:] = case.y
        st = K.advance(case.t0, y, case.p, case.w_cmd, case.h, nsteps, work, aux)
        if st != K.STATUS_OK:
            raise RuntimeError(f"{case.name}: non-finite state in the throughput run")

    K.advance(case.t0, y.copy(), case.p, case.w_cmd, case.h, 1, work, aux)  # warm
    return nsteps * case.h / _median_time(run, repeats)


# ---------------------------------------------------------------- 4. start-up

_STARTUP = """
import time
t0 = time.perf_counter()
import crane_env
cfg = crane_env.load_config("paper")
traj = crane_env.simulate(cfg, crane_env.Scenario(cargo_mass=32000), 1.0, t_end=0.1)
assert traj.status == 0
print(time.perf_counter() - t0)
"""


def _run_startup(cache_dir: str | None, snippet: str | None = None) -> float:
    """Seconds of the start-up ``snippet`` (default: this benchmark's) in a fresh interpreter;
    ``cache_dir`` None: the user's numba cache (whatever NUMBA_CACHE_DIR says now). The
    snippet prints the seconds as its last line."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, "-c", snippet or _STARTUP], env=env,
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return float(out.stdout.strip().splitlines()[-1])


def bench_startup(repeats: int = 3, cold_repeats: int = 1, cold: bool = True) -> dict:
    """Seconds for ``import crane_env`` + load_config + a first 0.1 s simulate (paper profile)
    in a fresh interpreter (interpreter start-up itself not included). ``cold``: with an empty
    NUMBA_CACHE_DIR (includes compiling the kernel), then ``cached`` with that cache
    populated; without ``cold``, ``cached`` uses the user's own cache (warmed first)."""
    res = {}
    colds = []
    with tempfile.TemporaryDirectory(prefix="crane_bench_numba_") as d:
        cache = None
        if cold:
            for i in range(cold_repeats):
                colds.append(_run_startup(os.path.join(d, f"cold{i}")))
            cache = os.path.join(d, "cold0")
        else:
            _run_startup(None)  # make sure the user's cache holds the kernel
        res["cached"] = statistics.median(_run_startup(cache) for _ in range(repeats))
    if colds:
        res["cold"] = statistics.median(colds)
        res["compile"] = res["cold"] - res["cached"]
    return res


# ---------------------------------------------------------------- 5. vs solve_ivp / un-jitted


def _container_error(y: np.ndarray, ref: np.ndarray) -> float:
    """Max abs error over the container's position, angles and their rates (m, rad, m/s,
    rad/s): dynamic states S_POS..N_DYN."""
    return float(np.max(np.abs(y[L.S_POS:L.N_DYN] - ref[L.S_POS:L.N_DYN])))


def _rk4(case: Case, h: float, t_span: float) -> np.ndarray:
    """Our jitted RK4 over ``t_span`` from the case's state, ``round(t_span / h)`` steps."""
    n = int(round(t_span / h))
    h = t_span / n
    y = case.y.copy()
    st = K.advance(case.t0, y, case.p, case.w_cmd, h, n, K.new_work(), np.zeros(L.N_AUX))
    if st != K.STATUS_OK:
        raise RuntimeError("non-finite state")
    return y


def reference(case: Case, t_span: float, refine: int = 50) -> np.ndarray:
    """Fine reference: our RK4 at h / ``refine``."""
    return _rk4(case, case.h / refine, t_span)


def bench_solve_ivp(case: Case, t_span: float = 0.5, repeats: int = 3,
                    ref: np.ndarray | None = None) -> dict:
    """scipy RK45 (rtol 1e-6, atol 1e-9) on the same right-hand side vs our jitted RK4 at
    matched accuracy: the largest step (within 90 % of the RK4 stability limit) whose error is
    no larger than solve_ivp's. Also the ratio at the default step, whose error may be smaller.
    Returns errors, our step and the wall-time ratios (scipy / ours)."""
    from scipy.integrate import solve_ivp

    ref = reference(case, t_span) if ref is None else ref
    p, w = case.p, case.w_cmd
    dy = np.zeros(L.N_STATE)
    aux = np.zeros(L.N_AUX)

    def fun(t, y):
        K.evaluate(t, np.ascontiguousarray(y, dtype=np.float64), p, w, dy, aux)
        return dy.copy()

    def run_ivp():
        return solve_ivp(fun, (case.t0, case.t0 + t_span), case.y.copy(), method="RK45",
                         rtol=1e-6, atol=1e-9)

    sol = run_ivp()
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    err_ivp = _container_error(sol.y[:, -1], ref)
    t_ivp = _median_time(run_ivp, repeats)

    n0 = int(round(t_span / case.h))
    err = err_default = _container_error(_rk4(case, case.h, t_span), ref)
    t_default = _median_time(lambda: _rk4(case, case.h, t_span), max(repeats, 5))
    # matched accuracy: the fewest steps with our error no larger than solve_ivp's, the step
    # kept within 90 % of the RK4 stability limit of the fidelity; RK4's error ~ h^4 gives the
    # first guess when the default step is not accurate enough
    n = n0
    if err > err_ivp:
        n = math.ceil(n0 * (err_default / err_ivp) ** 0.25)
        err = _container_error(_rk4(case, t_span / n, t_span), ref)
        while err > err_ivp and n < 64 * n0:
            n = math.ceil(n * 1.05)
            err = _container_error(_rk4(case, t_span / n, t_span), ref)
    else:
        from crane_env.numerics import stability_limit

        n_min = math.ceil(t_span / (0.9 * stability_limit(case.cfg)))
        while n > n_min:
            m = max(n_min, int(n / 1.05))
            e = _container_error(_rk4(case, t_span / m, t_span), ref)
            if e > err_ivp:
                break
            n, err = m, e
    h = t_span / n
    t_ours = _median_time(lambda: _rk4(case, h, t_span), max(repeats, 5))
    return {"t_span": t_span, "err_ivp": err_ivp, "nfev": int(sol.nfev), "t_ivp": t_ivp,
            "err_ours": err, "h_ours": h, "t_ours": t_ours, "ratio": t_ivp / t_ours,
            "err_default": err_default, "t_default": t_default,
            "ratio_default": t_ivp / t_default}


_NOJIT = """
import json, sys, time
import numpy as np
from crane_env import kernel as K
from crane_env.kernel import layout as L
d = np.load(sys.argv[1])
y, p = d["y"].copy(), d["p"]
t0, h, n = float(d["t0"]), float(d["h"]), int(d["n"])
work, aux = K.new_work(), np.zeros(L.N_AUX)
K.rk4_step(t0, y.copy(), p, p[L.P_W0], h, work, aux)  # warm the interpreter's caches
y = d["y"].copy()
start = time.perf_counter()
st = K.advance(t0, y, p, p[L.P_W0], h, n, work, aux)
sec = time.perf_counter() - start
np.save(sys.argv[2], y)
print(json.dumps({"sec": sec, "status": int(st)}))
"""


def bench_nojit(case: Case, nsteps: int = 200, repeats: int = 5,
                ref: np.ndarray | None = None) -> dict:
    """The same kernel with NUMBA_DISABLE_JIT=1 (a subprocess, ``nsteps`` RK4 steps at the
    default step) vs jitted, same steps: errors against the fine reference and the wall-time
    ratio (un-jitted / jitted)."""
    t_span = nsteps * case.h
    ref = reference(case, t_span) if ref is None else ref
    with tempfile.TemporaryDirectory(prefix="crane_bench_nojit_") as d:
        inp, outp = os.path.join(d, "in.npz"), os.path.join(d, "out.npy")
        np.savez(inp, y=case.y, p=case.p, t0=case.t0, h=case.h, n=nsteps)
        env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
        out = subprocess.run([sys.executable, "-c", _NOJIT, inp, outp], env=env,
                             capture_output=True, text=True, check=True, cwd=ROOT)
        info = json.loads(out.stdout.strip().splitlines()[-1])
        y_nojit = np.load(outp)
    if info["status"] != K.STATUS_OK:
        raise RuntimeError("un-jitted kernel: non-finite state")
    y_jit = _rk4(case, case.h, t_span)
    t_jit = _median_time(lambda: _rk4(case, case.h, t_span), repeats)
    return {"nsteps": nsteps, "t_nojit": info["sec"], "t_jit": t_jit,
            "us_per_step_nojit": info["sec"] / nsteps * 1e6,
            "err_nojit": _container_error(y_nojit, ref), "err_jit": _container_error(y_jit, ref),
            "jit_vs_nojit": _container_error(y_nojit, y_jit), "ratio": info["sec"] / t_jit}


# ---------------------------------------------------------------- 6. fidelity


def fidelity(cfg=None, cargo_mass: float = 28000.0, t_end: float = 18.0) -> dict:
    """The reference lift: friction energy and lift power, to see a faster build drift."""
    cfg = crane_env.load_config("paper") if cfg is None else cfg
    t0 = time.perf_counter()
    traj = crane_env.simulate(cfg, crane_env.Scenario(cargo_mass=cargo_mass), 1.0, t_end=t_end)
    sec = time.perf_counter() - t0
    return {"wall_friction_J": float(traj.energy["wall_friction"][-1]),
            "mean_wall_friction_W": traj.mean_wall_friction_power(),
            "lifting_power_W": traj.lifting_power(), "closure_error": crane_env.closure_error(traj),
            "hold_exit_s": traj.hold_exit_time(), "dt": traj.dt, "wall_s": sec}


# ---------------------------------------------------------------- report

COL = 20  # width of the full / fast columns


def _verdict(value: float, target: float, at_least: bool) -> str:
    ok = value >= target if at_least else value <= target
    return "MET" if ok else "MISSED"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, smaller sizes")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile start-up")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    quick = args.quick
    reps = args.repeats or (2 if quick else 5)
    n_rhs = 20_000 if quick else 200_000
    n_step = 2_000 if quick else 20_000
    t_sim = 1.0 if quick else 10.0

    W, W1 = COL, COL - 1
    wall0 = time.perf_counter()
    cases = {n: make_case(n) for n in ("full", "fast")}
    info = machine_info(cases["fast"])
    print(f"machine: {info['cpu']}, {info['cores']} cores ({info['usable_cores']} usable), "
          f"numba {info['numba']} ({info['numba_threads']} threads, layer "
          f"{info['threading_layer']}), numpy {info['numpy']}, python {info['python']}, "
          f"load {info['load_avg_1min']:.2f}, kernel {info['kernel_hash']}")
    print(f"median of {reps} repeats; state: {CARGO / 1000:.0f} t container after "
          f"{HOIST_TIME:g} s of full-speed hoisting\n")

    res: dict = {"machine": info, "quick": quick, "repeats": reps}
    hdr = f"{'':38s}{'full (paper)':>{W}s}{'fast':>{W}s}   target"
    print(hdr)
    print(f"{'default RK4 step (s)':38s}{cases['full'].h:{W}.2e}{cases['fast'].h:{W}.2e}")

    r = {n: bench_rhs(c, n_rhs, reps) for n, c in cases.items()}
    res["rhs_ns"] = r
    v = [_verdict(r[n], TARGET_RHS_NS[n], False) for n in cases]
    print(f"{'1. RHS evaluation (ns)':38s}{r['full']:{W}.0f}{r['fast']:{W}.0f}   "
          f"<= {TARGET_RHS_NS['full']:.0f} / {TARGET_RHS_NS['fast']:.0f}: {v[0]} / {v[1]}")

    s = {n: bench_step(c, n_step, reps) for n, c in cases.items()}
    res["step_us"] = s
    print(f"{'2. RK4 step (us)':38s}{s['full']:{W}.2f}{s['fast']:{W}.2f}   "
          f"(4 RHS + updates)")

    tp = {n: bench_throughput(c, t_sim, reps) for n, c in cases.items()}
    res["sim_s_per_wall_s"] = tp
    v = [_verdict(tp[n], TARGET_SIM_RATE[n], True) for n in cases]
    print(f"{'3. simulated s / wall s / core':38s}{tp['full']:{W}.1f}{tp['fast']:{W}.1f}   "
          f">= {TARGET_SIM_RATE['full']:.0f} / {TARGET_SIM_RATE['fast']:.0f}: {v[0]} / {v[1]}")

    su = bench_startup(repeats=2 if quick else 3, cold_repeats=1 if quick else 2,
                       cold=not args.no_cold)
    res["startup_s"] = su
    print(f"{'4. cached start-up (s)':38s}{su['cached']:{W}.2f}{'':{W}s}   "
          f"<= {TARGET_CACHED_S:g}: {_verdict(su['cached'], TARGET_CACHED_S, False)}")
    if "cold" in su:
        print(f"{'   cold start-up, empty cache (s)':38s}{su['cold']:{W}.2f}{'':{W}s}   "
              f"<= {TARGET_COLD_S:g}: {_verdict(su['cold'], TARGET_COLD_S, False)}"
              f"  (compile ~ {su['compile']:.2f} s)")
    print(f"{'':38s}(import + load_config + simulate 0.1 s, paper profile, fresh process)")

    t_ivp = 0.1 if quick else 0.5
    n_nojit = 20 if quick else 200
    iv, nj = {}, {}
    for n, c in cases.items():
        ref = reference(c, t_ivp)
        iv[n] = bench_solve_ivp(c, t_ivp, repeats=2 if quick else 5, ref=ref)
        nj[n] = bench_nojit(c, n_nojit, reps)
    res["vs_solve_ivp"] = iv
    res["vs_nojit"] = nj
    v = _verdict(min(iv[n]["ratio"] for n in cases), TARGET_VS_SOLVE_IVP, True)
    print(f"{'5. vs solve_ivp RK45, matched error':38s}{iv['full']['ratio']:{W1}.1f}x"
          f"{iv['fast']['ratio']:{W1}.1f}x   >= {TARGET_VS_SOLVE_IVP:g}x: {v}")
    label = f"   ({t_ivp:.1f} s of hoisting) solve_ivp error"
    print(f"{label:38s}"
          f"{iv['full']['err_ivp']:{W}.1e}{iv['fast']['err_ivp']:{W}.1e}   "
          "max |container pos/ang/vel| error vs our RK4 at dt/50")
    def row(label, cell, note=""):
        print(f"{label:38s}" + "".join(f"{cell(iv[n], nj[n]):>{W}s}" for n in cases) + note)

    row("   solve_ivp RHS calls / wall (ms)", lambda a, b: f"{a['nfev']} / {a['t_ivp'] * 1e3:.1f}")
    row("   ours matched: step (s) / error", lambda a, b: f"{a['h_ours']:.3g} / {a['err_ours']:.1e}")
    row("   ours at default dt: error / ratio",
        lambda a, b: f"{a['err_default']:.1e} / {a['ratio_default']:.1f}x")
    v = _verdict(min(nj[n]["ratio"] for n in cases), TARGET_VS_NOJIT, True)
    label = f"   vs NUMBA_DISABLE_JIT ({n_nojit} steps)"
    print(f"{label:38s}{nj['full']['ratio']:{W1}.0f}x"
          f"{nj['fast']['ratio']:{W1}.0f}x   >= {TARGET_VS_NOJIT:g}x: {v}")
    row("   un-jitted us/step / |jit - no jit|",
        lambda a, b: f"{b['us_per_step_nojit']:.0f} / {b['jit_vs_nojit']:.0e}",
        "   same RK4, same step")

    fd = fidelity()
    res["fidelity"] = fd
    print(f"\n6. fidelity, reference lift (paper, 28 t, speed 1.0, 18 s, dt {fd['dt']:g} s, "
          f"{fd['wall_s']:.1f} s wall): wall friction {fd['wall_friction_J'] / 1e3:.3f} kJ, "
          f"mean wall friction {fd['mean_wall_friction_W']:.1f} W, lifting power "
          f"{fd['lifting_power_W'] / 1e3:.2f} kW, hold exit {fd['hold_exit_s']:.2f} s, "
          f"closure {fd['closure_error']:.1e}")
    res["total_s"] = time.perf_counter() - wall0
    print(f"\n(benchmark took {res['total_s']:.0f} s)")
    if args.json:
        from crane_env.io import atomic_write_text

        atomic_write_text(args.json, json.dumps(res, indent=2, default=float))
    return res


if __name__ == "__main__":
    main()
