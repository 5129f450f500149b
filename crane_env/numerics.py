"""Stability of the fixed-step RK4 integration, from the eigenvalues of the linearised model.

``stability_limit(cfg)`` lifts a 32 t and a 4 t container out of the floor contact at a safe
step, linearises the right-hand side (central differences over the dynamic states) during
steady hoisting, and returns the largest RK4 step for which every eigenvalue ``h lambda`` lies
in RK4's stability region ``|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1``.
"""

from __future__ import annotations

import functools

import numpy as np

from crane_env import kernel as K
from crane_env.errors import ConfigError
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario

PROBE_DT = 1e-5  # s, far below any limit of the model
SLOW_MODES = 5.0  # 1/s: rigid-body and pendulum modes below this never limit the step


def rk4_amplification(z: complex) -> float:
    return abs(1 + z + z * z / 2 + z**3 / 6 + z**4 / 24)


def rk4_limit(lam: complex) -> float:
    """Largest ``h`` (s) with ``|R(h lam)| <= 1`` along the ray of ``lam`` (bisection)."""
    if abs(lam) < SLOW_MODES:
        return np.inf
    lo, hi = 0.0, 4.0 / abs(lam)
    if rk4_amplification(hi * lam) <= 1.0:
        return np.inf if lam.real < 0 else hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if rk4_amplification(mid * lam) <= 1.0 + 1e-12:
            lo = mid
        else:
            hi = mid
    return lo


def jacobian(y: np.ndarray, p: np.ndarray, t: float, w_cmd: float) -> np.ndarray:
    """Central-difference Jacobian of the dynamic part of the right-hand side (N_DYN^2)."""
    n = L.N_DYN
    jac = np.zeros((n, n))
    f1 = np.zeros(L.N_STATE)
    f2 = np.zeros(L.N_STATE)
    aux = np.zeros(L.N_AUX)
    for j in range(n):
        step = 1e-7 * max(1.0, abs(y[j]))
        yp = y.copy()
        ym = y.copy()
        yp[j] += step
        ym[j] -= step
        K.evaluate(t, yp, p, w_cmd, f1, aux)
        K.evaluate(t, ym, p, w_cmd, f2, aux)
        jac[:, j] = (f1[:n] - f2[:n]) / (2 * step)
    return jac


def hoisting_state(cfg: CraneConfig, sc: Scenario, t_probe: float = 1.5):
    """State after ``t_probe`` s of full-speed hoisting at the probe step."""
    p = pack_params(cfg, sc)
    y = initial_state(cfg, sc, p)
    work = K.new_work()
    aux = np.zeros(L.N_AUX)
    nsteps = int(round(t_probe / PROBE_DT))
    K.advance(0.0, y, p, p[L.P_W0], PROBE_DT, nsteps, work, aux)
    return y, p, nsteps * PROBE_DT


def eigenvalues(cfg: CraneConfig, cargo_mass: float) -> np.ndarray:
    """Eigenvalues (1/s) of the linearised model while hoisting ``cargo_mass`` (kg)."""
    sc = Scenario(cargo_mass=cargo_mass, ship_amplitude=(0.0, 0.0, 0.0))
    y, p, t = hoisting_state(cfg, sc)
    jac = jacobian(y, p, t, p[L.P_W0])
    # frozen states of a simplified fidelity have zero rows: drop them
    keep = np.flatnonzero(np.abs(jac).sum(axis=1) > 0)
    return np.linalg.eigvals(jac[np.ix_(keep, keep)])


@functools.lru_cache(maxsize=32)
def stability_limit(cfg: CraneConfig) -> float:
    """Largest stable RK4 step (s) of the config's fidelity, over 4 t and 32 t loads."""
    limits = []
    for mass in (4000.0, 32000.0):
        lam = eigenvalues(cfg, mass)
        limits.append(min(rk4_limit(complex(v)) for v in lam))
    return float(min(limits))


def check_dt(cfg: CraneConfig, dt: float) -> None:
    """Raise :class:`ConfigError` if ``dt`` exceeds the RK4 stability limit of ``cfg``."""
    limit = stability_limit(cfg)
    if dt > limit:
        raise ConfigError("numerics.dt", f"{dt:g} s exceeds the RK4 stability limit of this "
                          f"fidelity (drum_support={cfg.model.drum_support}, "
                          f"sheaves={cfg.model.sheaves}); allowed (0, {limit:.3g}] s")
