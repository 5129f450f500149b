"""The per-step task logic of :class:`~crane_env.envs.lift.LiftTask` in numba, over the batch.

One call of :func:`task_step` (or :func:`task_step_parallel`, one thread per block of envs)
advances every env by one control period and computes its observation, reward terms,
termination and the numeric part of its ``info``, writing into preallocated buffers. It
replaces vectorised numpy whose per-call overhead dominated the step at small batches (~100 us
per single-env step, against ~2 us here); :meth:`LiftTask._step_reference` keeps the numpy
implementation as the reference that ``tests/test_performance_equivalence.py`` compares with.

Buffers (rows = envs):

* ``ys``, ``ps``, ``aux``: the kernel's state, parameter and output arrays;
* ``work`` ``(n, 7, N_STATE)``: rows 0-4 the RK4 work of :func:`crane_env.kernel.advance`, rows
  5 and 6 the state and outputs before the step (a diverged env is rolled back to them);
* ``fs`` ``(n, NF)`` float64: the task's per-env values, columns ``F_*`` below;
* ``ist`` ``(n, NI)`` int64: step count, kernel status, failure code, counters, flags;
* ``obs`` ``(n, OBS_DIM)`` float32: the clipped observation.

The arguments are few on purpose: numba's dispatcher costs ~0.2 us per array argument. The
serial functions allocate nothing and are compiled without reference counting (``_nrt=False``).

numba's ``cache=True`` keys a cache on its own file, while these functions call into
:mod:`crane_env.kernel`; so, as the kernel does, the cache lives in the kernel's
source-hash directory, and a kernel change recompiles this file too.
"""

from __future__ import annotations

import math

import numba
from numba import njit, prange

from crane_env import kernel as _kernel_pkg
from crane_env.kernel.geometry import rot_matrix
from crane_env.kernel.integrator import STATUS_CARDAN, STATUS_LEDGER, STATUS_OK, advance
from crane_env.kernel.layout import (
    A_CORNER_FN,
    A_FALL_T,
    A_MOTOR_POWER,
    A_MOTOR_TORQUE,
    A_N_WALL_CONTACTS,
    A_PEAK_CORNER_FN,
    A_PEAK_FALL_T,
    A_SHIP_POS,
    A_SHIP_VEL,
    A_WALL_FRICTION_POWER,
    N_AUX,
    N_STATE,
    P_DEPTH,
    P_R10,
    P_W0,
    S_ANG,
    S_ANGD,
    S_D_FLOOR_FRICTION,
    S_D_WALL_CONTACT,
    S_D_WALL_FRICTION,
    S_E_MOTOR,
    S_PHI10,
    S_POS,
    S_W1,
    S_W10,
)

OBS_DIM = 25
DIVERGENCE_LIMIT = 1.0e3  # (same as lift.DIVERGENCE_LIMIT)
# observation bounds (float32 values of lift.OBS_LOW / OBS_HIGH, as float64)
_LOW = (-1.0, -2.0, 0.0, 0.0, 0.0, 0.0, -2.0, -1.5, -2.0, -2.0, -2.0, -2.0, -2.0, -2.0, -2.0,
        -2.0, -2.0, -2.0, -2.0, -2.0, -1.0, -1.0, -1.0, -1.0, 0.0)
_HIGH = (2.0, 2.0, 3.0, 3.0, 3.0, 3.0, 2.0, 1.5, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0,
         2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 1.0)

# failure codes (lift.F_*)
F_NONE, F_NUMERICAL, F_OVERLOAD, F_CONTACT, F_LEDGER, F_CARDAN = 0, 1, 2, 3, 4, 5

# ---------------------------------------------------------------- fs columns (float64)
F_PREV_MOTOR = 0  # ledger motor work at the end of the previous step (J)
F_PREV_FRIC = 1  # ledger wall friction at the end of the previous step (J)
F_PREV_HEIGHT = 2  # container height in the hold frame at the previous step (m)
F_HEIGHT = 3  # container height in the hold frame (m)
F_REWARD = 4  # reward of the last step
# info block, in lift.INFO_KEYS order (the numeric keys): 7 reward terms, then 13 values
F_INFO = 5
F_TERMS = 5  # 7 reward terms, lift.REWARD_TERMS order
F_MOTOR_POWER = 12
F_FRICTION_POWER = 13
F_MOTOR_ENERGY = 14
F_WALL_FRICTION_ENERGY = 15
F_WALL_CONTACT_ENERGY = 16
F_FLOOR_FRICTION_ENERGY = 17
F_HOIST_HEIGHT = 18
F_CLEAR = 19  # clearance: lowest bottom corner above the rim (m)
F_CONTACT_FORCE = 20
F_CONTACT_FORCE_MAX = 21
F_FALL_TENSION_MAX = 22
F_N_WALL_CONTACTS = 23  # (float; info gives it as int)
F_T = 24  # time since the reset (s)
N_INFO = 20
# per-env constants, set at reset
F_INV = 25  # OBS_DIM inverse divisors of the observation
F_LOCAL = 50  # 8 x 3 corners relative to the CoM, body frame
F_WALL = 74  # wall distance from the cell centre, X and Y
F_COM = 76  # centre-of-mass offset, body frame (3)
# task constants (the same in every row)
F_DT = 79
F_NSUB = 80
F_PERIOD = 81  # dt * substeps
F_CPERIOD = 82  # control period (s)
F_RATED_W = 83  # rated weight (N)
F_TLIM = 84  # fall tension limit (N)
F_MAXCF = 85  # corner wall-force limit (N)
F_CLEARM = 86  # clear margin (m)
F_W = 87  # 7 reward weights, lift.REWARD_TERMS order
F_ACTION = 94  # the step's action (fraction of w0, clipped)
NF = 95

# ---------------------------------------------------------------- ist columns (int64)
I_STEPS = 0
I_STATUS = 1
I_FAILURE = 2
I_ACLIP = 3  # actions clipped since the reset
I_OCLIP = 4  # observation elements clipped since the reset
I_SUCCESS = 5
I_DONE = 6  # terminated on the last step
NI = 7

W_ROWS = 7  # rows of the work buffer per env
#: columns of the work buffer: row 6 holds the outputs (N_AUX) and must be as wide as them
W_COLS = max(N_STATE, N_AUX)
_W_YS = 5  # work row with the state before the step
_W_AUX = 6  # work row with the outputs before the step

_previous_cache_dir = numba.config.CACHE_DIR
numba.config.CACHE_DIR = str(_kernel_pkg.CACHE_DIR)
try:

    @njit(cache=True, _nrt=False)
    def _observe(e, ys, ps, aux, fs, obs):
        """Observation of env ``e`` into ``obs[e]``; updates its clearance and height. Returns
        (number of clipped elements, diverged). The same arithmetic as the numpy reference."""
        y = ys[e]
        f = fs[e]
        th1 = y[S_ANG]
        th2 = y[S_ANG + 1]
        th3 = y[S_ANG + 2]
        # rows of A (body -> world); corners = pos + local @ A^T
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = rot_matrix(th1, th2, th3)
        px = y[S_POS]
        py = y[S_POS + 1]
        pz = y[S_POS + 2]
        shx = aux[e, A_SHIP_POS]
        shy = aux[e, A_SHIP_POS + 1]
        shz = aux[e, A_SHIP_POS + 2]
        xmax = -math.inf
        xmin = math.inf
        ymax = -math.inf
        ymin = math.inf
        zmin = math.inf
        for k in range(8):
            lx = f[F_LOCAL + 3 * k]
            ly = f[F_LOCAL + 3 * k + 1]
            lz = f[F_LOCAL + 3 * k + 2]
            qx = px + (lx * a00 + ly * a01 + lz * a02)
            qy = py + (lx * a10 + ly * a11 + lz * a12)
            if qx > xmax or k == 0:
                xmax = qx
            if qx < xmin or k == 0:
                xmin = qx
            if qy > ymax or k == 0:
                ymax = qy
            if qy < ymin or k == 0:
                ymin = qy
            if k < 4:
                qz = pz + (lx * a20 + ly * a21 + lz * a22)
                if qz < zmin or k == 0:
                    zmin = qz
        cmx = f[F_COM]
        cmy = f[F_COM + 1]
        cmz = f[F_COM + 2]
        cen_x = px - (cmx * a00 + cmy * a01 + cmz * a02)
        cen_y = py - (cmx * a10 + cmy * a11 + cmz * a12)
        f[F_CLEAR] = zmin - shz - ps[e, P_DEPTH]
        f[F_HEIGHT] = pz - shz
        wall_x = f[F_WALL]
        wall_y = f[F_WALL + 1]

        nclip = 0
        big = 0.0
        nan = False
        o = obs[e]
        for j in range(OBS_DIM):
            if j == 0:
                v = 0.5 * ps[e, P_R10] * y[S_PHI10]
            elif j == 1:
                v = y[S_W10]
            elif j < 6:
                v = aux[e, A_FALL_T + j - 2]
            elif j == 6:
                v = y[S_W1]
            elif j == 7:
                v = aux[e, A_MOTOR_TORQUE]
            elif j == 8:
                v = cen_x - shx
            elif j == 9:
                v = cen_y - shy
            elif j < 13:
                v = y[S_ANG + j - 10]
            elif j < 16:
                v = y[S_ANGD + j - 13]
            elif j == 16:
                v = shx
            elif j == 17:
                v = shy
            elif j < 20:
                v = aux[e, A_SHIP_VEL + j - 18]
            elif j == 20:
                v = shx + wall_x - xmax
            elif j == 21:
                v = xmin - (shx - wall_x)
            elif j == 22:
                v = shy + wall_y - ymax
            elif j == 23:
                v = ymin - (shy - wall_y)
            else:
                v = f[F_T]
            v = v * f[F_INV + j]
            if math.isnan(v):
                nan = True
            elif abs(v) > big:
                big = abs(v)
            c = v
            if c < _LOW[j]:
                c = _LOW[j]
            elif c > _HIGH[j]:
                c = _HIGH[j]
            if c != v:
                nclip += 1
            o[j] = c
        # numpy's max propagates NaN and NaN > limit is false
        return nclip, (not nan) and big > DIVERGENCE_LIMIT

    @njit(cache=True, _nrt=False)
    def _fill_info(e, ys, ps, aux, fs):
        """The numeric ``info`` values of env ``e`` at its current state."""
        y = ys[e]
        ax = aux[e]
        f = fs[e]
        f[F_MOTOR_POWER] = ax[A_MOTOR_POWER]
        f[F_FRICTION_POWER] = ax[A_WALL_FRICTION_POWER]
        f[F_MOTOR_ENERGY] = y[S_E_MOTOR]
        f[F_WALL_FRICTION_ENERGY] = y[S_D_WALL_FRICTION]
        f[F_WALL_CONTACT_ENERGY] = y[S_D_WALL_CONTACT]
        f[F_FLOOR_FRICTION_ENERGY] = y[S_D_FLOOR_FRICTION]
        f[F_HOIST_HEIGHT] = 0.5 * ps[e, P_R10] * y[S_PHI10]
        f[F_CONTACT_FORCE] = _corner_sum(ax)
        f[F_CONTACT_FORCE_MAX] = ax[A_PEAK_CORNER_FN]
        f[F_FALL_TENSION_MAX] = ax[A_PEAK_FALL_T]
        f[F_N_WALL_CONTACTS] = ax[A_N_WALL_CONTACTS]

    @njit(cache=True, inline="always")
    def _corner_sum(ax):
        """Sum of the 8 corner wall forces in numpy's (pairwise) order for 8 elements."""
        return (((ax[A_CORNER_FN] + ax[A_CORNER_FN + 1])
                 + (ax[A_CORNER_FN + 2] + ax[A_CORNER_FN + 3]))
                + ((ax[A_CORNER_FN + 4] + ax[A_CORNER_FN + 5])
                   + (ax[A_CORNER_FN + 6] + ax[A_CORNER_FN + 7])))

    @njit(cache=True, _nrt=False)
    def _rollback(e, ys, aux, work):
        for i in range(N_STATE):
            ys[e, i] = work[e, _W_YS, i]
        for i in range(N_AUX):
            aux[e, i] = work[e, _W_AUX, i]

    @njit(cache=True, _nrt=False)
    def _step_env(e, ys, ps, aux, work, fs, ist, obs):
        """One control period of env ``e``; returns 1 if it terminated."""
        f = fs[e]
        for i in range(N_STATE):
            work[e, _W_YS, i] = ys[e, i]
        for i in range(N_AUX):
            work[e, _W_AUX, i] = aux[e, i]
        w_cmd = f[F_ACTION] * ps[e, P_W0]
        st = advance(f[F_T], ys[e], ps[e], w_cmd, f[F_DT], int(f[F_NSUB]), work[e], aux[e])
        ist[e, I_STATUS] = st
        steps = ist[e, I_STEPS] + 1
        ist[e, I_STEPS] = steps
        f[F_T] = steps * f[F_PERIOD]
        # a diverged env keeps its state before the step: its observation stays finite
        bad = st != STATUS_OK
        if bad:
            _rollback(e, ys, aux, work)
        nclip, diverged = _observe(e, ys, ps, aux, fs, obs)
        if diverged:
            _rollback(e, ys, aux, work)
            nclip, _ = _observe(e, ys, ps, aux, fs, obs)
            bad = True
        ist[e, I_OCLIP] += nclip

        y = ys[e]
        ax = aux[e]
        e_motor = y[S_E_MOTOR]
        fric = y[S_D_WALL_FRICTION]
        d_motor = e_motor - f[F_PREV_MOTOR]
        if d_motor < 0.0:
            d_motor = 0.0
        d_fric = fric - f[F_PREV_FRIC]
        gain = f[F_HEIGHT] - f[F_PREV_HEIGHT]
        f[F_PREV_MOTOR] = e_motor
        f[F_PREV_FRIC] = fric
        f[F_PREV_HEIGHT] = f[F_HEIGHT]

        # peaks over every RK4 step of the period (the kernel tracks them)
        failure = F_NONE
        if ax[A_PEAK_CORNER_FN] > f[F_MAXCF]:
            failure = F_CONTACT
        if ax[A_PEAK_FALL_T] > f[F_TLIM]:
            failure = F_OVERLOAD
        if bad:
            failure = (F_LEDGER if st == STATUS_LEDGER
                       else F_CARDAN if st == STATUS_CARDAN else F_NUMERICAL)
        failed = failure != F_NONE
        success = f[F_CLEAR] > f[F_CLEARM] and not failed
        ist[e, I_FAILURE] = failure
        ist[e, I_SUCCESS] = 1 if success else 0

        f_sum = _corner_sum(ax)
        t0 = -f[F_W] * (d_fric * 1e-3)
        t1 = -f[F_W + 1] * (f_sum / f[F_RATED_W] * f[F_CPERIOD])
        t2 = -f[F_W + 2] * (d_motor * 1e-6)
        t3 = f[F_W + 3] * gain
        t4 = -f[F_W + 4]
        t5 = f[F_W + 5] * (1.0 if success else 0.0)
        t6 = -f[F_W + 6] * (1.0 if failed else 0.0)
        f[F_TERMS] = t0
        f[F_TERMS + 1] = t1
        f[F_TERMS + 2] = t2
        f[F_TERMS + 3] = t3
        f[F_TERMS + 4] = t4
        f[F_TERMS + 5] = t5
        f[F_TERMS + 6] = t6
        f[F_REWARD] = (((((((0.0 + t0) + t1) + t2) + t3) + t4) + t5) + t6)
        _fill_info(e, ys, ps, aux, fs)
        done = 1 if (success or failed) else 0
        ist[e, I_DONE] = done
        return done

    @njit(cache=True, _nrt=False)
    def task_step(ys, ps, aux, work, fs, ist, obs):
        """One control period of every env, serially; returns the number that terminated."""
        ndone = 0
        for e in range(ys.shape[0]):
            ndone += _step_env(e, ys, ps, aux, work, fs, ist, obs)
        return ndone

    @njit(cache=True, parallel=True)
    def task_step_parallel(ys, ps, aux, work, fs, ist, obs):
        """As :func:`task_step`, one thread per block of envs."""
        ndone = 0
        for e in prange(ys.shape[0]):
            ndone += _step_env(e, ys, ps, aux, work, fs, ist, obs)
        return ndone

    @njit(cache=True, _nrt=False)
    def task_reset_rows(rows, ys, ps, aux, fs, ist, obs):
        """After new states and constants were written for ``rows``: their first observation,
        zero reward terms and counters, and their reset ``info`` values."""
        for r in range(rows.shape[0]):
            e = rows[r]
            f = fs[e]
            f[F_T] = 0.0
            ist[e, I_STEPS] = 0
            ist[e, I_ACLIP] = 0
            ist[e, I_FAILURE] = F_NONE
            ist[e, I_SUCCESS] = 0
            ist[e, I_DONE] = 0
            ist[e, I_STATUS] = STATUS_OK
            for k in range(7):
                f[F_TERMS + k] = 0.0
            f[F_REWARD] = 0.0
            nclip, _ = _observe(e, ys, ps, aux, fs, obs)
            ist[e, I_OCLIP] = nclip
            f[F_PREV_MOTOR] = ys[e, S_E_MOTOR]
            f[F_PREV_FRIC] = ys[e, S_D_WALL_FRICTION]
            f[F_PREV_HEIGHT] = f[F_HEIGHT]
            _fill_info(e, ys, ps, aux, fs)

finally:
    numba.config.CACHE_DIR = _previous_cache_dir
