"""The per-step task logic of ``CraneLift-v1`` in numba, over the batch.

One call of :func:`task_step` (or :func:`task_step_parallel`) advances every env by one control
period with :func:`crane_env.kernel.integrator.advance_ramp` and computes its measurements,
observation, reward terms, running episode figures and termination into preallocated buffers.
What is measured, observed and rewarded is defined in :mod:`crane_env.envs.spec`; the column
offsets below are generated from ordered name lists, and the observation's sources, bounds and
the measurement indices are the spec's, frozen into the compiled code as constants.

Buffers (rows = envs): ``ys``, ``ps``, ``aux`` (the kernel's state, parameters and outputs);
``work`` ``(n, 7, N_STATE)`` (rows 0-4 RK4 work, 5-6 the state and outputs before the step);
``fs`` ``(n, NF)`` float64 (columns ``F_*``); ``ist`` ``(n, NI)`` int64 (columns ``I_*``);
``meas`` ``(n, N_MEAS)`` float64 (the spec's measurements); ``obs`` ``(n, OBS_DIM)`` float32.

numba's ``cache=True`` keys a cache on this file alone, while these functions freeze constants
of :mod:`crane_env.envs.spec` and call into :mod:`crane_env.kernel` and v0's task kernel (the
rollback): the cache lives in a directory named after a hash of the kernel's sources, the
spec, v0's task kernel and this file, so a change in any of them recompiles.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba
from numba import njit, prange

from crane_env import kernel as _kernel_pkg
from crane_env.envs import spec as S
from crane_env.envs import task_kernel as _v0
from crane_env.kernel.geometry import rot_matrix
from crane_env.kernel.integrator import STATUS_CARDAN, STATUS_LEDGER, STATUS_OK, advance_ramp
from crane_env.kernel.layout import (
    A_FALL_T,
    A_MOTOR_POWER,
    A_MOTOR_TORQUE,
    A_N_WALL_CONTACTS,
    A_PEAK_ACC_Z,
    A_PEAK_CORNER_FN,
    A_PEAK_FALL_T,
    A_PEAK_MOTOR_POWER,
    A_SHIP_POS,
    A_SHIP_VEL,
    A_WALL_FN,
    N_AUX,
    N_STATE,
    P_DEPTH,
    P_R10,
    P_SHIP_A,
    P_SHIP_PH,
    P_SHIP_W,
    P_W0,
    S_ANG,
    S_ANGD,
    S_D_WALL_CONTACT,
    S_D_WALL_FRICTION,
    S_E_MOTOR,
    S_PHI10,
    S_POS,
    S_VEL,
    S_W1,
    S_W10,
)


def _columns(names_sizes):
    """Offsets of consecutive columns: ``({name: offset}, total width)``."""
    out, off = {}, 0
    for name, size in names_sizes:
        out[name] = off
        off += size
    return out, off


_F, NF = _columns((
    ("prev_motor", 1), ("prev_fric", 1), ("prev_cont", 1), ("prev_height", 1), ("reward", 1), ("terms", S.N_TERMS), ("ep", S.N_EP),
    # per-env constants, set at reset
    ("inv", S.OBS_DIM), ("local", 24), ("wall", 2), ("com", 3), ("static_share", 1),
    # task constants (the same in every row)
    ("dt", 1), ("nsub", 1), ("period", 1), ("cperiod", 1), ("tlim", 1), ("maxcf", 1),
    ("clearm", 1), ("w", S.N_TERMS), ("cost", S.N_TERMS), ("interp", 1), ("ramp_mode", 1),
    ("ramp_rate", 1),
    # the step's action and the reference level
    ("action", 1), ("ref", 1), ("t", 1),
))
F_PREV_MOTOR = _F["prev_motor"]
F_PREV_FRIC = _F["prev_fric"]
F_PREV_CONT = _F["prev_cont"]
F_PREV_HEIGHT = _F["prev_height"]
F_REWARD = _F["reward"]
F_TERMS = _F["terms"]
F_EP = _F["ep"]
F_INV = _F["inv"]
F_LOCAL = _F["local"]
F_WALL = _F["wall"]
F_COM = _F["com"]
F_STATIC = _F["static_share"]
F_DT = _F["dt"]
F_NSUB = _F["nsub"]
F_PERIOD = _F["period"]
F_CPERIOD = _F["cperiod"]
F_TLIM = _F["tlim"]
F_MAXCF = _F["maxcf"]
F_CLEARM = _F["clearm"]
F_W = _F["w"]
F_COST = _F["cost"]
F_INTERP = _F["interp"]
F_RAMP_MODE = _F["ramp_mode"]
F_RAMP_RATE = _F["ramp_rate"]
F_ACTION = _F["action"]
F_REF = _F["ref"]
F_T = _F["t"]

_I, NI = _columns((("steps", 1), ("status", 1), ("failure", 1), ("aclip", 1), ("oclip", 1),
                   ("success", 1), ("done", 1), ("exited", 1)))
I_STEPS = _I["steps"]
I_STATUS = _I["status"]
I_FAILURE = _I["failure"]
I_ACLIP = _I["aclip"]
I_OCLIP = _I["oclip"]
I_SUCCESS = _I["success"]
I_DONE = _I["done"]
I_EXITED = _I["exited"]

# the work buffer and its rollback are v0's (rows 5 and 6 hold the state and outputs before
# the step)
W_ROWS, W_COLS, _W_YS, _W_AUX = _v0.W_ROWS, _v0.W_COLS, _v0._W_YS, _v0._W_AUX
_rollback = _v0._rollback

F_NONE, F_NUMERICAL, F_OVERLOAD, F_CONTACT, F_LEDGER, F_CARDAN = range(6)
assert S.FAILURES[F_LEDGER] == "energy_ledger" and S.FAILURES[F_OVERLOAD] == "rope_overload"
assert S.FAILURES[F_CARDAN] == "cardan_singularity"
DIVERGENCE_LIMIT = 1.0e3

# the spec, frozen into the compiled code
OBS_DIM = S.OBS_DIM
N_MEAS = S.N_MEAS
N_TERMS = S.N_TERMS
N_EP = S.N_EP
_SRC = S.OBS_SOURCE
_LOW = tuple(float(v) for v in S.OBS_LOW)
_HIGH = tuple(float(v) for v in S.OBS_HIGH)
_m = S.M
M_HOIST, M_HSPEED, M_T0 = _m["hoist_position"], _m["hoist_speed"], _m["fall_tension_0"]
M_WMOTOR, M_TORQUE = _m["motor_speed"], _m["motor_torque"]
M_OFFX, M_OFFY, M_VELX, M_VELY = _m["offset_x"], _m["offset_y"], _m["vel_x"], _m["vel_y"]
M_ANG, M_ANGD = _m["tilt_x"], _m["tilt_x_rate"]
M_SHX, M_SHY, M_SHVX, M_SHVY = _m["ship_x"], _m["ship_y"], _m["ship_vx"], _m["ship_vy"]
M_AMPX, M_AMPY, M_FRQX, M_FRQY = (_m["ship_amp_x"], _m["ship_amp_y"], _m["ship_freq_x"],
                                  _m["ship_freq_y"])
M_SINX, M_COSX, M_SINY, M_COSY = (_m["ship_phase_sin_x"], _m["ship_phase_cos_x"],
                                  _m["ship_phase_sin_y"], _m["ship_phase_cos_y"])
M_MPX, M_MMX, M_MPY, M_MMY = (_m["margin_px"], _m["margin_mx"], _m["margin_py"],
                              _m["margin_my"])
M_WF = _m["wall_force_px"]
M_REF, M_TIME = _m["reference"], _m["time"]
M_PMOTOR, M_PEAK_P, M_PEAK_T = _m["motor_power"], _m["peak_motor_power"], _m["peak_fall_tension"]
M_PEAK_FN, M_TFACTOR, M_PEAK_A = (_m["peak_corner_force"], _m["tension_factor"],
                                  _m["peak_acc_z"])
M_FRIC, M_CONT, M_WORK = _m["friction_energy"], _m["contact_energy"], _m["motor_work"]
M_CLEAR, M_HEIGHT, M_LAT = _m["clearance"], _m["height"], _m["lateral_speed"]
M_EXIT, M_NWALL = _m["exit_sway_speed"], _m["n_wall_contacts"]
assert [M_T0 + k for k in range(4)] == [_m[f"fall_tension_{k}"] for k in range(4)]
assert [M_WF + k for k in range(4)] == [_m[n] for n in ("wall_force_px", "wall_force_mx",
                                                        "wall_force_py", "wall_force_my")]
assert [M_ANG + k for k in range(3)] == [_m[n] for n in ("tilt_x", "tilt_y", "yaw")]
assert [M_ANGD + k for k in range(3)] == [_m[n] for n in ("tilt_x_rate", "tilt_y_rate",
                                                          "yaw_rate")]
_r = S.R
R_FRIC, R_CONT, R_ENERGY, R_PROGRESS, R_TIME = (_r["friction"], _r["contact"], _r["energy"],
                                                _r["progress"], _r["time"])
R_POWER, R_TENSION, R_ACC, R_EXIT = (_r["peak_power"], _r["tension"], _r["acceleration"],
                                     _r["exit_sway"])
R_SUCCESS, R_FAILURE = _r["success"], _r["failure"]
_e = S.EP
E_FC, E_FRIC, E_CONT, E_MOTOR = (_e["fc_energy"], _e["friction_energy"], _e["contact_energy"],
                                 _e["motor_energy"])
E_PEAK_P, E_PEAK_TF, E_PEAK_A = _e["peak_motor_power"], _e["peak_tension_factor"], _e["peak_acc_z"]
E_EXIT, E_TIME, E_COST = _e["exit_sway_speed"], _e["lift_time"], _e["cost"]
#: the margin of a wall that no corner below the rim faces: the element's high bound (m)
_mi = S.OBS_INDEX["margin_px"]
MARGIN_FAR = float(S.OBSERVATION[_mi].high) * float(S.OBSERVATION[_mi].divisor)
_TWO_PI = 2.0 * math.pi


def _cache_dir() -> Path:
    h = hashlib.sha256(_kernel_pkg.KERNEL_HASH.encode())
    for f in (Path(S.__file__), Path(_v0.__file__), Path(__file__)):
        h.update(f.read_bytes())
    return _kernel_pkg.CACHE_DIR.parent / f"task_v1_{h.hexdigest()[:16]}"


CACHE_DIR = _cache_dir()
_previous_cache_dir = numba.config.CACHE_DIR
numba.config.CACHE_DIR = str(CACHE_DIR)
try:

    @njit(cache=True, _nrt=False)
    def _measure(e, ys, ps, aux, fs, meas):
        """The geometric and state measurements of env ``e`` (everything but the per-step
        energies, peaks and the exit speed, which :func:`_step_env` writes)."""
        y = ys[e]
        f = fs[e]
        m = meas[e]
        ax = aux[e]
        th1 = y[S_ANG]
        th2 = y[S_ANG + 1]
        th3 = y[S_ANG + 2]
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = rot_matrix(th1, th2, th3)
        px = y[S_POS]
        py = y[S_POS + 1]
        pz = y[S_POS + 2]
        shx = ax[A_SHIP_POS]
        shy = ax[A_SHIP_POS + 1]
        shz = ax[A_SHIP_POS + 2]
        rim = shz + ps[e, P_DEPTH]
        # extremes over the corners below the rim (only those face a wall)
        xmax = -math.inf
        xmin = math.inf
        ymax = -math.inf
        ymin = math.inf
        zmin = math.inf
        below = False
        for k in range(8):
            lx = f[F_LOCAL + 3 * k]
            ly = f[F_LOCAL + 3 * k + 1]
            lz = f[F_LOCAL + 3 * k + 2]
            qz = pz + (lx * a20 + ly * a21 + lz * a22)
            if k < 4 and qz < zmin:
                zmin = qz
            if qz < rim:
                below = True
                qx = px + (lx * a00 + ly * a01 + lz * a02)
                qy = py + (lx * a10 + ly * a11 + lz * a12)
                xmax = max(xmax, qx)
                xmin = min(xmin, qx)
                ymax = max(ymax, qy)
                ymin = min(ymin, qy)
        cmx = f[F_COM]
        cmy = f[F_COM + 1]
        cmz = f[F_COM + 2]
        wall_x = f[F_WALL]
        wall_y = f[F_WALL + 1]
        m[M_HOIST] = 0.5 * ps[e, P_R10] * y[S_PHI10]
        m[M_HSPEED] = 0.5 * ps[e, P_R10] * y[S_W10]
        for k in range(4):
            m[M_T0 + k] = ax[A_FALL_T + k]
            m[M_WF + k] = ax[A_WALL_FN + k]
        m[M_WMOTOR] = y[S_W1]
        m[M_TORQUE] = ax[A_MOTOR_TORQUE]
        m[M_OFFX] = px - (cmx * a00 + cmy * a01 + cmz * a02) - shx
        m[M_OFFY] = py - (cmx * a10 + cmy * a11 + cmz * a12) - shy
        vx = y[S_VEL] - ax[A_SHIP_VEL]
        vy = y[S_VEL + 1] - ax[A_SHIP_VEL + 1]
        m[M_VELX] = vx
        m[M_VELY] = vy
        for k in range(3):
            m[M_ANG + k] = y[S_ANG + k]
            m[M_ANGD + k] = y[S_ANGD + k]
        m[M_SHX] = shx
        m[M_SHY] = shy
        m[M_SHVX] = ax[A_SHIP_VEL]
        m[M_SHVY] = ax[A_SHIP_VEL + 1]
        p = ps[e]
        t = f[F_T]
        m[M_AMPX] = p[P_SHIP_A]
        m[M_AMPY] = p[P_SHIP_A + 1]
        m[M_FRQX] = p[P_SHIP_W] / _TWO_PI
        m[M_FRQY] = p[P_SHIP_W + 1] / _TWO_PI
        argx = p[P_SHIP_W] * t + p[P_SHIP_PH]
        argy = p[P_SHIP_W + 1] * t + p[P_SHIP_PH + 1]
        m[M_SINX] = math.sin(argx)
        m[M_COSX] = math.cos(argx)
        m[M_SINY] = math.sin(argy)
        m[M_COSY] = math.cos(argy)
        if below:
            m[M_MPX] = shx + wall_x - xmax
            m[M_MMX] = xmin - (shx - wall_x)
            m[M_MPY] = shy + wall_y - ymax
            m[M_MMY] = ymin - (shy - wall_y)
        else:
            m[M_MPX] = MARGIN_FAR
            m[M_MMX] = MARGIN_FAR
            m[M_MPY] = MARGIN_FAR
            m[M_MMY] = MARGIN_FAR
        m[M_REF] = f[F_REF]
        m[M_TIME] = t
        m[M_PMOTOR] = ax[A_MOTOR_POWER]
        m[M_CLEAR] = zmin - rim
        m[M_HEIGHT] = pz - shz
        m[M_LAT] = math.sqrt(vx * vx + vy * vy)
        m[M_NWALL] = ax[A_N_WALL_CONTACTS]

    @njit(cache=True, _nrt=False)
    def _observe(e, meas, fs, obs):
        """The observation of env ``e`` from its measurements. Returns (number of clipped
        elements, diverged)."""
        m = meas[e]
        f = fs[e]
        o = obs[e]
        nclip = 0
        big = 0.0
        nan = False
        for j in range(OBS_DIM):
            v = m[_SRC[j]] * f[F_INV + j]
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
        return nclip, nan or big > DIVERGENCE_LIMIT

    @njit(cache=True, _nrt=False)
    def _step_env(e, ys, ps, aux, work, fs, ist, meas, obs):
        """One control period of env ``e``; returns 1 if it terminated."""
        f = fs[e]
        for i in range(N_STATE):
            work[e, _W_YS, i] = ys[e, i]
        for i in range(N_AUX):
            work[e, _W_AUX, i] = aux[e, i]
        w0 = ps[e, P_W0]
        r_old = f[F_REF]
        a = f[F_ACTION]
        if f[F_RAMP_MODE] > 0.5:
            r_new = r_old + a * f[F_RAMP_RATE] * f[F_CPERIOD]
            r_new = min(1.0, max(-1.0, r_new))
        else:
            r_new = a
        if f[F_INTERP] > 0.5:
            w_start = r_old * w0
            w_rate = (r_new - r_old) * w0 / f[F_PERIOD]
        else:
            w_start = r_new * w0
            w_rate = 0.0
        st = advance_ramp(f[F_T], ys[e], ps[e], w_start, w_rate, f[F_DT], int(f[F_NSUB]),
                          work[e], aux[e])
        ist[e, I_STATUS] = st
        steps = ist[e, I_STEPS] + 1
        ist[e, I_STEPS] = steps
        f[F_T] = steps * f[F_PERIOD]
        f[F_REF] = r_new
        bad = st != STATUS_OK
        if bad:
            _rollback(e, ys, aux, work)
        _measure(e, ys, ps, aux, fs, meas)
        nclip, diverged = _observe(e, meas, fs, obs)
        if diverged and not bad:
            _rollback(e, ys, aux, work)
            _measure(e, ys, ps, aux, fs, meas)
            nclip, _ = _observe(e, meas, fs, obs)
            bad = True
        ist[e, I_OCLIP] += nclip

        y = ys[e]
        ax = aux[e]
        m = meas[e]
        e_motor = y[S_E_MOTOR]
        fric = y[S_D_WALL_FRICTION]
        cont = y[S_D_WALL_CONTACT]
        work_step = e_motor - f[F_PREV_MOTOR]
        d_fric = fric - f[F_PREV_FRIC]
        d_cont = cont - f[F_PREV_CONT]
        gain = m[M_HEIGHT] - f[F_PREV_HEIGHT]
        f[F_PREV_MOTOR] = e_motor
        f[F_PREV_FRIC] = fric
        f[F_PREV_CONT] = cont
        f[F_PREV_HEIGHT] = m[M_HEIGHT]
        m[M_FRIC] = d_fric
        m[M_CONT] = d_cont
        m[M_WORK] = work_step
        # peaks over the step (every RK4 step); a rolled-back step keeps the old outputs,
        # whose peaks the episode's running peaks already hold
        peak_p = ax[A_PEAK_MOTOR_POWER]
        peak_t = ax[A_PEAK_FALL_T]
        tfac = peak_t / f[F_STATIC] - 1.0
        peak_a = ax[A_PEAK_ACC_Z]
        m[M_PEAK_P] = peak_p
        m[M_PEAK_T] = peak_t
        m[M_PEAK_FN] = ax[A_PEAK_CORNER_FN]
        m[M_TFACTOR] = tfac
        m[M_PEAK_A] = peak_a
        # the rim exit: the lowest bottom corner passes the rim in this step
        exited = m[M_CLEAR] > 0.0 and ist[e, I_EXITED] == 0
        m[M_EXIT] = m[M_LAT] if exited else 0.0
        if exited:
            ist[e, I_EXITED] = 1

        failure = F_NONE
        if ax[A_PEAK_CORNER_FN] > f[F_MAXCF]:
            failure = F_CONTACT
        if peak_t > f[F_TLIM]:
            failure = F_OVERLOAD
        if bad:
            failure = (F_LEDGER if st == STATUS_LEDGER
                       else F_CARDAN if st == STATUS_CARDAN else F_NUMERICAL)
        failed = failure != F_NONE
        success = m[M_CLEAR] > f[F_CLEARM] and not failed
        ist[e, I_FAILURE] = failure
        ist[e, I_SUCCESS] = 1 if success else 0

        ep = F_EP
        rise_p = max(0.0, peak_p - f[ep + E_PEAK_P])
        rise_t = max(0.0, max(tfac, 0.0) - f[ep + E_PEAK_TF])
        rise_a = max(0.0, peak_a - f[ep + E_PEAK_A])
        f[ep + E_PEAK_P] += rise_p
        f[ep + E_PEAK_TF] += rise_t
        f[ep + E_PEAK_A] += rise_a
        f[ep + E_FRIC] += d_fric
        f[ep + E_CONT] += d_cont
        f[ep + E_FC] += d_fric + d_cont
        f[ep + E_MOTOR] += work_step
        if exited:
            f[ep + E_EXIT] = m[M_EXIT]
        if success:
            f[ep + E_TIME] = f[F_T]

        w = F_W
        q = F_TERMS
        f[q + R_FRIC] = -f[w + R_FRIC] * (d_fric * 1e-3)
        f[q + R_CONT] = -f[w + R_CONT] * (d_cont * 1e-3)
        f[q + R_ENERGY] = -f[w + R_ENERGY] * (max(work_step, 0.0) * 1e-6)
        f[q + R_PROGRESS] = f[w + R_PROGRESS] * gain
        f[q + R_TIME] = -f[w + R_TIME] * f[F_CPERIOD]
        f[q + R_POWER] = -f[w + R_POWER] * (rise_p * 1e-5)
        f[q + R_TENSION] = -f[w + R_TENSION] * rise_t
        f[q + R_ACC] = -f[w + R_ACC] * rise_a
        f[q + R_EXIT] = -f[w + R_EXIT] * m[M_EXIT]
        f[q + R_SUCCESS] = f[w + R_SUCCESS] * (1.0 if success else 0.0)
        f[q + R_FAILURE] = -f[w + R_FAILURE] * (1.0 if failed else 0.0)
        total = 0.0
        cost = 0.0
        for k in range(N_TERMS):
            total += f[q + k]
            cost -= f[F_COST + k] * f[q + k]
        f[F_REWARD] = total
        f[ep + E_COST] += cost
        done = 1 if (success or failed) else 0
        ist[e, I_DONE] = done
        return done

    @njit(cache=True, _nrt=False)
    def task_step(ys, ps, aux, work, fs, ist, meas, obs):
        """One control period of every env, serially; returns the number that terminated."""
        ndone = 0
        for e in range(ys.shape[0]):
            ndone += _step_env(e, ys, ps, aux, work, fs, ist, meas, obs)
        return ndone

    @njit(cache=True, parallel=True)
    def task_step_parallel(ys, ps, aux, work, fs, ist, meas, obs):
        """As :func:`task_step`, one thread per block of envs."""
        ndone = 0
        for e in prange(ys.shape[0]):
            ndone += _step_env(e, ys, ps, aux, work, fs, ist, meas, obs)
        return ndone

    @njit(cache=True, _nrt=False)
    def task_reset_rows(rows, ys, ps, aux, fs, ist, meas, obs):
        """After new states and constants were written for ``rows``: their first measurements
        and observation, zero reward terms, episode figures and counters."""
        for r in range(rows.shape[0]):
            e = rows[r]
            f = fs[e]
            f[F_T] = 0.0
            f[F_REF] = 0.0
            ist[e, I_STEPS] = 0
            ist[e, I_ACLIP] = 0
            ist[e, I_FAILURE] = F_NONE
            ist[e, I_SUCCESS] = 0
            ist[e, I_DONE] = 0
            ist[e, I_EXITED] = 0
            ist[e, I_STATUS] = STATUS_OK
            for k in range(N_TERMS):
                f[F_TERMS + k] = 0.0
            for k in range(N_EP):
                f[F_EP + k] = 0.0
            f[F_REWARD] = 0.0
            for k in range(N_MEAS):
                meas[e, k] = 0.0
            _measure(e, ys, ps, aux, fs, meas)
            # the outputs of the initial evaluation (reset fills the peaks of aux with it)
            meas[e, M_PEAK_P] = aux[e, A_MOTOR_POWER]
            meas[e, M_PEAK_T] = aux[e, A_PEAK_FALL_T]
            meas[e, M_PEAK_FN] = aux[e, A_PEAK_CORNER_FN]
            meas[e, M_TFACTOR] = aux[e, A_PEAK_FALL_T] / f[F_STATIC] - 1.0
            meas[e, M_PEAK_A] = aux[e, A_PEAK_ACC_Z]
            nclip, _ = _observe(e, meas, fs, obs)
            ist[e, I_OCLIP] = nclip
            f[F_PREV_MOTOR] = ys[e, S_E_MOTOR]
            f[F_PREV_FRIC] = ys[e, S_D_WALL_FRICTION]
            f[F_PREV_CONT] = ys[e, S_D_WALL_CONTACT]
            f[F_PREV_HEIGHT] = meas[e, M_HEIGHT]

finally:
    numba.config.CACHE_DIR = _previous_cache_dir
