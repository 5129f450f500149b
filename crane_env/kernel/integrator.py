"""Fixed-step RK4 over the model's right-hand side, single and batched, allocation-free.

Work buffers are passed in: ``work`` has shape (5, N_STATE) per system (k1..k4 and the stage
state). ``aux`` receives the outputs at the final state of each call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from crane_env.kernel.layout import (
    A_CORNER_FN,
    A_FALL_T,
    A_PEAK_CORNER_FN,
    A_PEAK_FALL_T,
    N_DYN,
    N_STATE,
)
from crane_env.kernel.physics import rhs, rhs_ship, ship_motion

STATUS_OK = 0
STATUS_NONFINITE = 1


@njit(cache=True, _nrt=False)
def rk4_step(t, y, p, w_cmd, h, work, aux):
    """One classical RK4 step of size ``h`` (s), in place on ``y``."""
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    yt = work[4]
    n = y.shape[0]
    rhs(t, y, p, w_cmd, k1, aux)
    hh = 0.5 * h
    for i in range(n):
        yt[i] = y[i] + hh * k1[i]
    # stages 2 and 3 share their time: the hold's motion is evaluated once for both
    sx, sy, sz, svx, svy, svz = ship_motion(t + hh, p)
    rhs_ship(yt, p, w_cmd, k2, aux, sx, sy, sz, svx, svy, svz)
    for i in range(n):
        yt[i] = y[i] + hh * k2[i]
    rhs_ship(yt, p, w_cmd, k3, aux, sx, sy, sz, svx, svy, svz)
    for i in range(n):
        yt[i] = y[i] + h * k3[i]
    rhs(t + h, yt, p, w_cmd, k4, aux)
    h6 = h / 6.0
    for i in range(n):
        y[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, _nrt=False)
def _peaks(aux, peak_fn, peak_t):
    for k in range(8):
        if aux[A_CORNER_FN + k] > peak_fn:
            peak_fn = aux[A_CORNER_FN + k]
    for k in range(4):
        if aux[A_FALL_T + k] > peak_t:
            peak_t = aux[A_FALL_T + k]
    return peak_fn, peak_t


@njit(cache=True, _nrt=False)
def advance(t, y, p, w_cmd, h, nsub, work, aux):
    """``nsub`` RK4 steps from ``t``; refreshes ``aux`` at the end. Returns a status code.

    ``aux[A_PEAK_CORNER_FN]`` and ``aux[A_PEAK_FALL_T]`` receive the largest corner wall force
    and fall tension seen at any step of the call (each step's last stage is evaluated at
    ``t + h``), so impacts shorter than the call are not missed.
    """
    peak_fn = 0.0
    peak_t = 0.0
    for s in range(nsub):
        rk4_step(t + s * h, y, p, w_cmd, h, work, aux)
        peak_fn, peak_t = _peaks(aux, peak_fn, peak_t)
    for i in range(N_STATE):
        if not math.isfinite(y[i]):
            return STATUS_NONFINITE
    rhs(t + nsub * h, y, p, w_cmd, work[0], aux)
    peak_fn, peak_t = _peaks(aux, peak_fn, peak_t)
    aux[A_PEAK_CORNER_FN] = peak_fn
    aux[A_PEAK_FALL_T] = peak_t
    for i in range(aux.shape[0]):
        if not math.isfinite(aux[i]):
            return STATUS_NONFINITE
    return STATUS_OK


@njit(cache=True, _nrt=False)
def evaluate(t, y, p, w_cmd, dy, aux):
    """Derivatives and outputs at one state (no integration)."""
    rhs(t, y, p, w_cmd, dy, aux)


@njit(cache=True, _nrt=False)
def batch_advance(t, ys, ps, w_cmd, h, nsub, work, aux, status):
    """Advance ``n`` independent systems (rows of ``ys``) serially; fastest below ~64."""
    for e in range(ys.shape[0]):
        status[e] = advance(t[e], ys[e], ps[e], w_cmd[e], h, nsub, work[e], aux[e])


@njit(cache=True, parallel=True)
def batch_advance_parallel(t, ys, ps, w_cmd, h, nsub, work, aux, status):
    """As :func:`batch_advance`, one thread per block of systems."""
    for e in prange(ys.shape[0]):
        status[e] = advance(t[e], ys[e], ps[e], w_cmd[e], h, nsub, work[e], aux[e])


@njit(cache=True)
def record(t0, y, p, w_cmds, h, nsub, work, aux, ys_out, aux_out, dys_out):
    """Integrate a whole lift with a piecewise-constant command; store every control period.

    ``w_cmds[i]`` (rad/s) is held over control period ``i`` (``nsub`` steps of ``h``). Row 0 of
    the outputs is the initial state. Returns the number of rows written (stops early on a
    non-finite state).
    """
    n = w_cmds.shape[0]
    rhs(t0, y, p, w_cmds[0] if n > 0 else 0.0, dys_out[0], aux_out[0])
    ys_out[0, :] = y
    for i in range(n):
        st = advance(t0 + i * nsub * h, y, p, w_cmds[i], h, nsub, work, aux)
        if st != STATUS_OK:
            return i + 1
        ys_out[i + 1, :] = y
        aux_out[i + 1, :] = aux
        dys_out[i + 1, :] = work[0]
    return n + 1


def new_work(n: int | None = None) -> np.ndarray:
    """Work buffer for one system (5, N_STATE) or ``n`` systems (n, 5, N_STATE)."""
    shape = (5, N_STATE) if n is None else (n, 5, N_STATE)
    return np.zeros(shape)


__all__ = ["N_DYN", "STATUS_NONFINITE", "STATUS_OK", "advance", "batch_advance",
           "batch_advance_parallel", "evaluate", "new_work", "record", "rk4_step"]
