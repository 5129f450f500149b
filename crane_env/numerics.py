"""Stability of the fixed-step integration, from the linearised model.

``stability_limit(cfg)`` lifts a 32 t and a 4 t container out of the floor contact at a safe
step and linearises the right-hand side (central differences over the dynamic states) during
steady hoisting. Without sheave inertia the step is classical RK4, and the limit is the
largest step for which every eigenvalue ``h lambda`` lies in RK4's stability region
``|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1``. With sheave inertia the kernel integrates the stiff
inter-sheave damping exponentially (ETDRK4, :mod:`crane_env.kernel.integrator`); the limit is
then the largest step for which the scheme's amplification matrix on the linearised model
(built from the same split as the kernel's) has no eigenvalue outside the unit circle beyond
the slow physical modes' own growth.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from crane_env import kernel as K
from crane_env.errors import ConfigError
from crane_env.kernel import layout as L
from crane_env.packing import initial_state, pack_params
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario

PROBE_DT = 1e-5  # s, far below any limit of the model
SLOW_MODES = 5.0  # 1/s: rigid-body and pendulum modes below this never limit the step
MAX_PROBE_STEP = 0.05  # s: the limit search of the exponential scheme stops here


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
    jac, _ = linearised(cfg, cargo_mass)
    return _eig_kept(jac)


def _eig_kept(jac: np.ndarray) -> np.ndarray:
    # frozen states of a simplified fidelity have zero rows: drop them
    keep = np.flatnonzero(np.abs(jac).sum(axis=1) > 0)
    return np.linalg.eigvals(jac[np.ix_(keep, keep)])


def linearised(cfg: CraneConfig, cargo_mass: float) -> tuple[np.ndarray, np.ndarray]:
    """The Jacobian of the dynamic states while hoisting ``cargo_mass`` (kg), and the stiff
    linear part L that the kernel's step integrates exponentially there (zero without sheave
    inertia), both (N_DYN, N_DYN) in 1/s."""
    sc = Scenario(cargo_mass=cargo_mass, ship_amplitude=(0.0, 0.0, 0.0))
    y, p, t = hoisting_state(cfg, sc)
    return jacobian(y, p, t, p[L.P_W0]), stiff_part(y, p)


def stiff_part(y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The matrix L (N_DYN^2, 1/s) of the kernel's exponential split at state ``y``."""
    out = np.zeros((L.N_DYN, L.N_DYN))
    if p[L.P_MASSLESS] > 0.5 or p[L.P_EQUALISED] > 0.5:
        return out
    for r in range(2):
        mu0, w1, w2 = K.sheave_damping(y, p, r)
        lap = np.array([[w1, -w1, 0.0], [-w1, w1 + w2, -w2], [0.0, -w2, w2]])
        b = L.S_SHEAVE_W + 3 * r
        out[b:b + 3, b:b + 3] = mu0 * np.eye(3) - lap
    return out


def _phi(k: int, z: float) -> float:
    """phi_k(z) = sum_j z^j / (j + k)! (phi_0 = exp)."""
    if abs(z) < 0.5:
        term, s = 1.0 / math.factorial(k), 0.0
        for j in range(20):
            s += term
            term *= z / (j + k + 1)
        return s
    v = math.exp(z)
    for i in range(k):
        v = (v - 1.0 / math.factorial(i)) / z
    return v


def _matfun(lam: np.ndarray, vec: np.ndarray, g) -> np.ndarray:
    return (vec * np.array([g(x) for x in lam])) @ vec.T


def etd_amplification(jac: np.ndarray, stiff: np.ndarray, h: float) -> np.ndarray:
    """The kernel's step (ETDRK4 on ``stiff``, RK4 on the rest) as a matrix on the linear
    system ``y' = jac y``: ``y_(n+1) = R y_n``. With ``stiff = 0`` it is RK4's polynomial."""
    lam, vec = np.linalg.eigh(stiff)
    e2 = _matfun(lam, vec, lambda x: math.exp(0.5 * h * x))
    q2 = _matfun(lam, vec, lambda x: 0.5 * h * _phi(1, 0.5 * h * x))
    e = e2 @ e2
    c = (e2 - np.eye(len(lam))) @ q2
    f1 = _matfun(lam, vec, lambda x: h * (_phi(1, h * x) - 3 * _phi(2, h * x)
                                          + 4 * _phi(3, h * x)))
    f2 = _matfun(lam, vec, lambda x: 2 * h * (_phi(2, h * x) - 2 * _phi(3, h * x)))
    f3 = _matfun(lam, vec, lambda x: h * (4 * _phi(3, h * x) - _phi(2, h * x)))
    m = jac - stiff
    na = m @ (e2 + q2 @ m)
    nb = m @ (e2 + q2 @ na)
    nc = m @ (e + c @ m + 2 * q2 @ nb)
    return e + f1 @ m + f2 @ (na + nb) + f3 @ nc


def _stable(jac: np.ndarray, stiff: np.ndarray, keep: np.ndarray, h: float) -> bool:
    r = etd_amplification(jac, stiff, h)[np.ix_(keep, keep)]
    return bool(np.abs(np.linalg.eigvals(r)).max() <= math.exp(SLOW_MODES * h) + 1e-9)


def etd_limit(jac: np.ndarray, stiff: np.ndarray) -> float:
    """Largest step (s) for which the kernel's exponential step is stable on ``jac``: the
    first instability on a doubling scan from 1e-5 s, refined by bisection."""
    keep = np.flatnonzero(np.abs(jac).sum(axis=1) > 0)
    lo = 1e-5
    if not _stable(jac, stiff, keep, lo):
        return lo
    hi = 2.0 * lo
    while _stable(jac, stiff, keep, hi):
        lo, hi = hi, 2.0 * hi
        if hi > MAX_PROBE_STEP:
            return MAX_PROBE_STEP
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _stable(jac, stiff, keep, mid):
            lo = mid
        else:
            hi = mid
    return lo


@functools.lru_cache(maxsize=32)
def stability_limit(cfg: CraneConfig) -> float:
    """Largest stable step (s) of the config's fidelity, over 4 t and 32 t loads."""
    limits = []
    for mass in (4000.0, 32000.0):
        jac, stiff = linearised(cfg, mass)
        if np.any(stiff):
            limits.append(etd_limit(jac, stiff))
        else:
            limits.append(min(rk4_limit(complex(v)) for v in _eig_kept(jac)))
    return float(min(limits))


def check_dt(cfg: CraneConfig, dt: float) -> None:
    """Raise :class:`ConfigError` if ``dt`` exceeds the stability limit of ``cfg``'s step."""
    limit = stability_limit(cfg)
    if dt > limit:
        raise ConfigError("numerics.dt", f"{dt:g} s exceeds the stability limit of the step at this "
                          f"fidelity (drum_support={cfg.model.drum_support}, "
                          f"sheaves={cfg.model.sheaves}); allowed (0, {limit:.3g}] s")
