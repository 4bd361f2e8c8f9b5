"""The batch engine's compiled kernel: the lanes of smpid_mujoco.engines.batch one after another in numba.

The serial loop per lane, calling the serial code's own kernels: the law (kernels/law.py), the actuation
(kernels/actuation.py; an identified model's: kernels/identified.py), the references
(kernels/reference.py), the conditions (kernels/conditions.py), the models' right-hand sides
(kernels/standard.py, kernels/identified.py) — with scalars, compiled by numba (the ``batch`` extra)
where it is installed. Lane-major: each lane runs its whole loop before the
next, so no lane waits on another. numba compiles without fast-math, so every operation rounds as
CPython's does, and math.sin/cos/tanh call the same C library: tests/test_batch.py holds it to the serial
runs. Without numba, ``lanes`` and ``mujoco_controls`` are the same functions, uncompiled.
"""

from __future__ import annotations

import types

# the law's row per axis and lane (controller.law_row, batch._law_table) and the law itself: kernels/law.py,
# the serial controller's, compiled below
from ..kernels import jit
from ..kernels.actuation import ROW as ACTUATION_ROW
from ..kernels.bounds import within as _within
from ..kernels.conditions import SENSORS
from ..kernels.conditions import axis_moment as _axis_moment
from ..kernels.conditions import motor_inputs as _motor_inputs
from ..kernels.identified import advance as _model_advance
from ..kernels.identified import index as _index
from ..kernels.identified import rk4 as identified_rk4
from ..kernels.law import E0, KD, KI, KP, LAW, LM, RI  # noqa: F401 - LAW: the table's columns, re-exported
from ..kernels.law import gains as _gains
from ..kernels.law import start as _start
from ..kernels.mujoco_inputs import STEP
from ..kernels.mujoco_inputs import inputs as _inputs
from ..kernels.reference import sample as _sample
from ..kernels.standard import PARAMS
from ..kernels.standard import advance as _advance
from ..kernels.standard import rk4 as _rk4
from ..kernels.standard import torque_inputs as _torque_inputs
from ..kernels.step import control as _control
from ..kernels.unpack import unpacker

_step_control = _control  # the plain function (lanes_for's copies without numba)

try:
    from numba import njit
except ImportError:  # the same functions run as plain Python
    njit = None

# a lane's reference on one axis (AxisReference.kernel_row): kernels.reference.sample's constants (code -1: a
# set-point held from t = 0, read from the refs table), the prefilter's initial output, the rate and
# acceleration limits and the sample time; its held values (set-points, csv) in the times/values tables
REF = ("code", "offset", "amplitude", "period", "omega", "w", "a", "b", "c", "x0", "max_rate", "max_accel", "h")


# a lane's real-machine conditions (batch._conditions makes the table from the lane's own objects): encoder
# resolutions (0: none) and zeros, noise on (its samples: the noise table), the rate estimator (code,
# constants: kernels/conditions.py), the delay in samples, each disturbance's step, time, sine amplitude and
# angular frequency (its noise: the dist table), and whether any disturbance is on
# the motors' DAC and dead zone (conditions.MotorInputs.row: kernels.conditions.motor_inputs's M)
MOTORS = ("dac_step_tail", "dac_step_main", "limit_tail", "limit_main", "dead_zone")
COND = SENSORS + (
    "delay", "dy_step", "dy_time", "dy_amp", "dy_omega", "dp_step", "dp_time", "dp_amp", "dp_omega", "disturbed",
) + MOTORS  # fmt: skip
DELAY, DISTURBED, MOTOR = COND.index("delay"), COND.index("disturbed"), COND.index(MOTORS[0])  # numba: constants

# a lane's rows read by name, once, as tuples (kernels.unpack): the conditions' parts, the law's row of
# constants, the actuation's row, the MuJoCo step's row, the standard model's parameters
_sensors = unpacker(SENSORS, COND, "sensors")
_disturbance = unpacker(COND[DELAY + 1 : DISTURBED + 1], COND, "disturbance")  # as kernels.step.control takes it
_motors = unpacker(MOTORS, COND, "motors")
_constants = unpacker(LAW, name="law_row")
_row = unpacker(ACTUATION_ROW, name="actuation_row")
_step_row = unpacker(STEP, name="step_row")
_params = unpacker(PARAMS, name="standard_params")


def _law_start(law, i):
    """Lane i's controller: its constants c and its state x at the start (the paper's law on both axes: each
    axis's row of the law's table, law (axis, lane, LAW); another controller's lanes bind their own)."""
    cy, cp = _constants(law[0, i]), _constants(law[1, i])
    return (cy, cp), _start(cy, cp)


_law_final = _gains  # what a lane keeps of its last row: the gains it used (another controller: its traces)


def _reference(R, times, values, n, t, x1, x2, x3):
    """A lane's reference on one axis at time t (kernels.reference.sample with its row R of REF and its
    first n held times): (xd1, xd1', xd1'', x1, x2, x3)."""
    return _sample(int(R[0]), R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8], R[10], R[11], R[12], times[:n],
                   values[: n + 1], t, x1, x2, x3)  # fmt: skip


def _lanes(n_steps, dt, h, substeps, rotor, friction, vs, P, law, x0, refs, bounds, rec, last, rows, status, at,
           act, act_state, cond, noise, dist, line, conditioned, ref_table, times, values, held_n,
           referenced, model, Km, xm0, belief, Kb, mact, stops):  # fmt: skip
    """Every lane's loop. P: (lane, 21) parameters in batch._PARAMS order; law: (axis, lane, LAW);
    x0: (lane, 7) the state [psi, psi', phi, phi', tau1, tau2, MR]; refs: (axis, lane, 3); bounds: (lane, 2)
    = max angle, rate; act: (lane, kernels.actuation.ROW) each lane's actuation row and act_state (lane, 4)
    its initial state (_Actuation.row, .state). Out: rec (lane, 8, step) = yaw, pitch, u_tail, u_main,
    sat_tail, sat_main, yaw_ref, pitch_ref; last (lane, 6) the gains of
    the last kept row (kp, kd, ki yaw, then pitch); rows (lane) kept; status (lane) 0 ended, 1 left its
    bounds, 2 plant failed, 3 the law's output not finite; at (lane, 4) the state where it left them (3:
    the two outputs). cond: (lane, COND) the real-machine conditions, noise (lane, 2, step + 1) the measurement
    noise, dist (lane, 2, step) the disturbances' noise, line (lane, 2 max delay) the delay lines, used where
    ``conditioned``. ref_table (axis, lane, REF), times/values (axis, lane, n) the held values and held_n
    (axis, lane) their counts: the references that are not constant, used where ``referenced``.
    model (lane) the plant's TRMS model (0 the standard model, else kernels.identified.CODES), for an identified
    one Km (lane, n) its constants, xm0[:, :6] its initial state and mact[:, 5] its rest pitch: the model's
    analytic plant (plants.model_plant.ModelPlant) in place of the standard model's. belief (lane) the
    controller's model, for an identified one (actuation.ModelVoltages in place of the standard model's
    actuation) Kb (lane, n) its constants, xm0[:, 6:] its initial rotor estimate and mact[:, :5] its
    inertia_yaw, inertia_pitch, gravity, cross-reaction and lag compensation, mact[:, 6:8] the voltage limits
    of a controller that commands voltages (0: it commands accelerations). stops (lane, 2): the beam's
    mechanical pitch stops (kernels.bounds.stop after every substep, as the plants)."""
    n = P.shape[0]
    for i in range(n):
        p = P[i]
        pp = _params(p)
        c, x_law = _law_start(law, i)  # the controller's constants and its state at the start
        psi, dpsi, phi, dphi, tau1, tau2, mr = x0[i, 0], x0[i, 1], x0[i, 2], x0[i, 3], x0[i, 4], x0[i, 5], x0[i, 6]
        max_angle, max_rate = bounds[i, 0], bounds[i, 1]
        ry, ry_d, ry_dd = refs[0, i, 0], refs[0, i, 1], refs[0, i, 2]
        rp, rp_d, rp_dd = refs[1, i, 0], refs[1, i, 1], refs[1, i, 2]
        R = _row(act[i])
        a_s = (act_state[i, 0], act_state[i, 1], act_state[i, 2], act_state[i, 3])
        Ry, Rp = ref_table[0, i], ref_table[1, i]
        yx1 = yx2 = yx3 = Ry[9]
        px1 = px2 = px3 = Rp[9]
        ny, npi = held_n[0, i], held_n[1, i]
        u1 = 0.0
        u2 = 0.0
        d_yaw = d_pitch = 0.0
        code = model[i]
        Kl = Km[i]
        believed, Kbl = belief[i], Kb[i]
        xm = (xm0[i, 0], xm0[i, 1], xm0[i, 2], xm0[i, 3], xm0[i, 4], xm0[i, 5])
        est = (xm0[i, 6], xm0[i, 7], xm0[i, 8], xm0[i, 9], xm0[i, 10], xm0[i, 11])
        m_act = (mact[i, 0], mact[i, 1], mact[i, 2], mact[i, 3], mact[i, 4])
        m_rest = mact[i, 5]
        volts = (mact[i, 6], mact[i, 7])  # a controller that commands voltages: its limits (else 0)
        iy_, iyr_, ip_, ipr_, _, _ = _index(code)
        k = cond[i]
        sensors = _sensors(k)
        y_rs = p_rs = (0.0, 0.0, 0.0)  # the rate estimators' states
        head = 0
        delay = int(k[DELAY])
        delay_line = line[i, : 2 * delay]
        disturbance = _disturbance(k)
        disturbed = conditioned and k[DISTURBED] != 0.0
        motors = _motors(k)
        low, high = stops[i, 0], stops[i, 1]
        rows[i] = n_steps
        status[i] = 0
        kept = _law_final(c, x_law)  # (replaced at the first row: a lane of no row keeps nothing)
        for step in range(n_steps + 1):
            if code == 0:
                yaw, pitch, yaw_rate, pitch_rate = phi, psi, dphi, dpsi
            else:  # ModelPlant.observe
                yaw, pitch, yaw_rate, pitch_rate = xm[iy_], xm[ip_] - m_rest, xm[iyr_], xm[ipr_]
            if not _within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
                rows[i] = step
                status[i] = 1
                at[i, 0], at[i, 1], at[i, 2], at[i, 3] = yaw, pitch, yaw_rate, pitch_rate
                break
            if step == n_steps:
                break
            if referenced and Ry[0] >= 0.0:
                ry, ry_d, ry_dd, yx1, yx2, yx3 = _reference(Ry, times[0, i], values[0, i], ny, step * dt, yx1, yx2, yx3)
            if referenced and Rp[0] >= 0.0:
                rp, rp_d, rp_dd, px1, px2, px3 = _reference(
                    Rp, times[1, i], values[1, i], npi, step * dt, px1, px2, px3
                )
            noise_yp = (noise[i, 0, step], noise[i, 1, step]) if conditioned else (0.0, 0.0)
            dist_yp = (dist[i, 0, step], dist[i, 1, step]) if disturbed else (0.0, 0.0)
            out = _control(c, x_law, (ry, ry_d, ry_dd), (rp, rp_d, rp_dd), conditioned, sensors, noise_yp, y_rs, p_rs,
                           believed, Kbl, m_act, est, R, a_s, dt, delay, delay_line, head, disturbance, step * dt,
                           dist_yp, (yaw, pitch, yaw_rate, pitch_rate), motors, volts)  # fmt: skip
            finite, v_yaw, v_pitch, ut, um, sat_tail, sat_main, d_yaw, d_pitch = out[:9]
            x_used, x_law, y_rs, p_rs, est, a_s, head = out[9:]
            used = _law_final(c, x_used)  # what this row used (the gains), kept below once the row is
            if not finite:  # loop._loop's check: the controller's state left the numbers
                rows[i] = step
                status[i] = 3
                at[i, 0], at[i, 1] = v_yaw, v_pitch
                break
            _record(rec[i], step, yaw, pitch, ut, um, sat_tail, sat_main, ry, rp)
            if code != 0:  # ModelPlant.step
                xm, failed = _model_advance(code, Kl, xm, ut, um, d_yaw, d_pitch, h, substeps, low, high)
            else:  # AnalyticPlant.step
                if rotor:
                    u1, u2 = um, ut
                else:
                    psi, dpsi, phi, dphi, tau1, tau2, mr = _torque_inputs(
                        pp, um, ut, (psi, dpsi, phi, dphi, tau1, tau2, mr)
                    )
                x, failed = _advance(pp, rotor, friction, vs, u1, u2, d_yaw, d_pitch,
                                     (psi, dpsi, phi, dphi, tau1, tau2, mr), h, substeps, low, high)  # fmt: skip
                psi, dpsi, phi, dphi, tau1, tau2, mr = x
            if failed:
                rows[i] = step
                status[i] = 2
                break
            kept = used
        if rows[i] > 0:  # (no row: last stays NaN)
            for j in range(len(kept)):
                last[i, j] = kept[j]


# a MuJoCo lane's bounds and constant references, as mujoco_controls reads them (batch.run_mujoco_batch)
LANE = ("max_angle", "max_rate", "ry", "ry_d", "ry_dd", "rp", "rp_d", "rp_dd")
# the model's indices it writes and reads (MujocoPlant.layout's): qpos, qvel, act, ctrl, in this order
INDICES = ("qyaw", "qpitch", "vyaw", "vpitch", "a_main", "a_tail", "u_lead", "u_lag", "u_main_thrust",
           "u_tail_thrust", "u_main_motor", "u_tail_motor")  # fmt: skip


def _mujoco_controls(
    step, half, rotor, qpos, qvel, act, yaw_acc, alive, law, K, S, ix, ctrl, qfrc, rec, last, rows, status, at,
    ext, xs, ref_table, times, values, held_n, referenced, dt, cond, noise, dist, line, head, rate_state,
    conditioned, replay, u_in,
):  # fmt: skip
    """One control step of every live MuJoCo lane, everything before ``Batch.step``: the loop's bound
    check, the references, what the sensors see, the law on both axes and the actuation (ClosedLoop), the
    row and the gains it used, the law's update, the delay line and the disturbances, then MujocoPlant.step's
    inputs (kernels.mujoco_inputs: ``ctrl`` and ``qfrc_applied``). ``law``: (axis, lane, LAW), its state
    columns updated in place; K: (lane, LANE); S: (lane, kernels.mujoco_inputs.STEP) each lane's step row;
    ix: INDICES; rec, last, rows, status, at as in _lanes; ext: (lane, kernels.actuation.ROW) the actuation
    rows and xs: (lane, 10) the motors', the cross-reaction model's and the prefilters' states (updated in
    place); the references and the conditions as in _lanes, with head (lane) the delay lines' heads and
    rate_state (lane, 2, 3) the rate estimators' states (updated in place). ``replay``: open loop (loop.Replay),
    u_in (lane, 2, step) the inputs held at each step (u_tail, u_main); no controller, no delay (it is the
    controller's), the disturbances push as in closed loop."""
    qy, qp, vy, vp, a_main, a_tail = ix[0], ix[1], ix[2], ix[3], ix[4], ix[5]
    u_lead, u_lag, u_mth, u_tth, u_mm, u_tm = ix[6], ix[7], ix[8], ix[9], ix[10], ix[11]
    n_steps = rec.shape[2]
    none, no_model, no_estimate = xs[0, :0], (0.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(qpos.shape[0]):
        if not alive[i]:
            continue
        k = K[i]
        yaw, pitch, yaw_rate, pitch_rate = qpos[i, qy], qpos[i, qp], qvel[i, vy], qvel[i, vp]
        max_angle, max_rate = k[0], k[1]
        if not _within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
            rows[i] = step
            status[i] = 1
            at[i, 0], at[i, 1], at[i, 2], at[i, 3] = yaw, pitch, yaw_rate, pitch_rate
            alive[i] = False
            continue
        if step == n_steps:
            continue
        c_i = cond[i]
        if replay:  # loop.Replay: the given inputs, zero-order held
            ut, um = u_in[i, 0, step], u_in[i, 1, step]
            if conditioned:  # the DAC and the motors' dead zone act on given inputs too
                ut, um = _motor_inputs(_motors(c_i), ut, um)
            d_yaw = d_pitch = 0.0
            if conditioned and c_i[DISTURBED] != 0.0:
                t, d = step * dt, _disturbance(c_i)
                d_yaw = _axis_moment(d[0], d[1], d[2], d[3], t, dist[i, 0, step])
                d_pitch = _axis_moment(d[4], d[5], d[6], d[7], t, dist[i, 1, step])
            _record(rec[i], step, yaw, pitch, ut, um, False, False, k[2], k[5])
            _write_inputs(i, rotor, S, ut, um, act, a_main, a_tail, pitch, yaw_rate, pitch_rate, yaw_acc, d_yaw,
                          d_pitch, half, ctrl, qfrc, vy, vp, u_lead, u_lag, u_mth, u_tth, u_mm, u_tm)  # fmt: skip
            continue
        cy, cp = law[0, i], law[1, i]
        ry, ry_d, ry_dd = k[2], k[3], k[4]
        rp, rp_d, rp_dd = k[5], k[6], k[7]
        x = xs[i]
        Ry, Rp = ref_table[0, i], ref_table[1, i]
        if referenced and Ry[0] >= 0.0:
            ry, ry_d, ry_dd, x[4], x[5], x[6] = _reference(
                Ry, times[0, i], values[0, i], held_n[0, i], step * dt, x[4], x[5], x[6]
            )
        if referenced and Rp[0] >= 0.0:
            rp, rp_d, rp_dd, x[7], x[8], x[9] = _reference(
                Rp, times[1, i], values[1, i], held_n[1, i], step * dt, x[7], x[8], x[9]
            )
        rs = rate_state[i]
        sensors = _sensors(c_i)
        disturbance = _disturbance(c_i)
        noise_yp = (noise[i, 0, step], noise[i, 1, step]) if conditioned else (0.0, 0.0)
        disturbed = conditioned and c_i[DISTURBED] != 0.0
        dist_yp = (dist[i, 0, step], dist[i, 1, step]) if disturbed else (0.0, 0.0)
        delay = int(c_i[DELAY])
        out = _control(
            (cy, cp), _start(cy, cp), (ry, ry_d, ry_dd), (rp, rp_d, rp_dd), conditioned, sensors, noise_yp,
            (rs[0, 0], rs[0, 1], rs[0, 2]), (rs[1, 0], rs[1, 1], rs[1, 2]), 0, none, no_model, no_estimate,
            _row(ext[i]), (x[0], x[1], x[2], x[3]), dt, delay, line[i, : 2 * delay], head[i], disturbance, step * dt,
            dist_yp, (yaw, pitch, yaw_rate, pitch_rate), _motors(c_i), (0.0, 0.0),
        )  # fmt: skip
        finite, v_yaw, v_pitch, ut, um, sat_tail, sat_main, d_yaw, d_pitch = out[:9]
        x_used, x_next, y_rs, p_rs, _, a_s, hd = out[9:]
        if not finite:  # loop._loop's check: the controller's state left the numbers
            rows[i] = step
            status[i] = 3
            at[i, 0], at[i, 1] = v_yaw, v_pitch
            alive[i] = False
            continue
        rs[0, 0], rs[0, 1], rs[0, 2] = y_rs
        rs[1, 0], rs[1, 1], rs[1, 2] = p_rs
        x[0], x[1], x[2], x[3] = a_s
        head[i] = hd
        _record(rec[i], step, yaw, pitch, ut, um, sat_tail, sat_main, ry, rp)
        last[i, 0], last[i, 1], last[i, 2], last[i, 3], last[i, 4], last[i, 5] = _gains((cy, cp), x_used)
        (cy[KP], cy[KD], cy[KI], cy[E0], cy[RI], cy[LM]), (cp[KP], cp[KD], cp[KI], cp[E0], cp[RI], cp[LM]) = (
            x_next[0][:6],
            x_next[1][:6],
        )  # the law's state, kept in its rows between the MuJoCo steps
        _write_inputs(i, rotor, S, ut, um, act, a_main, a_tail, pitch, yaw_rate, pitch_rate, yaw_acc, d_yaw, d_pitch,
                      half, ctrl, qfrc, vy, vp, u_lead, u_lag, u_mth, u_tth, u_mm, u_tm)  # fmt: skip


def _record(r, step, yaw, pitch, u_tail, u_main, sat_tail, sat_main, yaw_ref, pitch_ref):
    """A lane's row of the recording (rec's eight columns, _lanes' docstring) at ``step``."""
    r[0, step], r[1, step], r[2, step], r[3, step] = yaw, pitch, u_tail, u_main
    r[4, step] = 1.0 if sat_tail else 0.0
    r[5, step] = 1.0 if sat_main else 0.0
    r[6, step], r[7, step] = yaw_ref, pitch_ref


def _write_inputs(i, rotor, S, ut, um, act, a_main, a_tail, pitch, yaw_rate, pitch_rate, yaw_acc, d_yaw, d_pitch,
                  half, ctrl, qfrc, vy, vp, u_lead, u_lag, u_mth, u_tth, u_mm, u_tm):  # fmt: skip
    """MujocoPlant.step up to mj_step for lane i (kernels.mujoco_inputs): its ``ctrl`` and ``qfrc_applied``."""
    a_m, a_t = (act[i, a_main], act[i, a_tail]) if rotor else (0.0, 0.0)
    thrust_main, thrust_tail, filters, _, _, f_yaw, f_pitch = _inputs(
        _step_row(S[i]), ut, um, a_m, a_t, pitch, yaw_rate, pitch_rate, yaw_acc[i], d_yaw, d_pitch, half
    )
    c = ctrl[i]
    if rotor:
        c[u_mm] = um
        c[u_tm] = ut
    c[u_lead] = filters
    c[u_lag] = filters
    c[u_mth] = thrust_main
    c[u_tth] = thrust_tail
    qfrc[i, vy] = f_yaw
    qfrc[i, vp] = f_pitch


def _user_compiled(f, home: str):
    """``f`` (a controller's static function) compiled, the functions of its own module that it calls
    compiled with it; without numba, ``f``. Not cached on disk: the lanes compiled around it are copies
    of this module's functions (the same names and file), which numba's cache would confuse."""
    f = getattr(f, "__func__", f)
    if njit is None:
        return f
    names = dict(f.__globals__)
    for name in f.__code__.co_names:
        callee = names.get(name)
        if isinstance(callee, types.FunctionType) and callee.__module__ == home and callee is not f:
            names[name] = _user_compiled(callee, home)
    clone = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, f.__closure__)
    return njit(cache=False)(clone)


def _rebound(f, replacements: dict, inline: bool = False):
    """A copy of this module's (or kernels.step's) function ``f`` whose globals name ``replacements``,
    compiled (numba, not cached) where numba is installed."""
    f = getattr(f, "py_func", f)
    clone = types.FunctionType(f.__code__, {**f.__globals__, **replacements}, f.__name__, f.__defaults__,
                               f.__closure__)  # fmt: skip
    if njit is None:
        return clone
    return njit(cache=False, inline="always" if inline else "never")(clone)


_FOR: dict = {}


def lanes_for(cls: type, n_constants: int, compiled: bool = True):
    """The analytic lanes (``_lanes``) with the kernel-form controller ``cls`` (control/interface.py's
    KernelController) in place of the paper's law: copies of kernels.step.control and of ``_lanes`` whose
    globals name its functions (its ``output`` and ``update`` for the law's, its constants' row unpacked and
    its ``initial`` state for ``_law_start``, its ``traces`` for what a lane keeps of its last row) — the
    same loop, one text. ``compiled`` False: the same copies as plain Python (kernel="python")."""
    key = (cls, n_constants, compiled and njit is not None)
    if key not in _FOR:
        home = cls.__module__
        user = (lambda f: _user_compiled(f, home)) if compiled else (lambda f: getattr(f, "__func__", f))
        out, upd, tr, init = (user(vars(_owner(cls, n))[n]) for n in ("output", "update", "traces", "initial"))
        namespace = {"initial": init}
        source = "def start(law, i):\n    c = (" + "".join(f"law[i, {k}], " for k in range(n_constants)) + ")\n"
        exec(source + "    return c, initial(c)\n", namespace)  # noqa: S102 - the row's unpacking, n_constants wide
        start = namespace["start"]
        if compiled and njit is not None:
            start = njit(cache=False)(start)
        rebind = _rebound if compiled else (lambda f, r, inline=False: types.FunctionType(
            getattr(f, "py_func", f).__code__, {**getattr(f, "py_func", f).__globals__, **r}))  # fmt: skip
        control = rebind(_control if compiled else _step_control, {"law_output": out, "law_update": upd},
                         inline=True)  # fmt: skip
        _FOR[key] = rebind(_lanes, {"_control": control, "_law_start": start, "_law_final": tr})
    return _FOR[key]


def _owner(cls: type, name: str) -> type:
    """The class of ``cls``'s MRO that defines ``name`` (a KernelController's default update / traces)."""
    return next(k for k in cls.__mro__ if name in vars(k))


COMPILED = njit is not None
# the kernel's loops as plain Python (kernel="python"): without numba all of it is plain Python; with numba
# the loops are, and the functions they call are the compiled ones bound below (the same functions)
python_lanes, python_mujoco_controls = _lanes, _mujoco_controls
if COMPILED:
    _inputs = jit(_inputs)
    _write_inputs = njit(cache=True)(_write_inputs)
    # kernels/standard.py's (their callees compiled with them); the RK4 step inlined: 15 % faster lanes
    _rk4, _torque_inputs = jit(_rk4, inline=True), jit(_torque_inputs)
    _record = njit(cache=True)(_record)
    _sensors, _disturbance, _motors, _constants, _row, _step_row, _params = (
        jit(f) for f in (_sensors, _disturbance, _motors, _constants, _row, _step_row, _params)
    )
    _gains, _start = jit(_gains), jit(_start)
    _law_final = _gains
    _law_start = njit(cache=True)(_law_start)
    _motor_inputs = jit(_motor_inputs)
    _axis_moment, _within, _sample, _index = (jit(f) for f in (_axis_moment, _within, _sample, _index))
    # each model's control period (kernels.standard.advance, kernels.identified.advance), inlined, their RK4
    # steps inlined into them (compiled first, above and here)
    _advance = jit(_advance, inline=True)
    jit(identified_rk4, inline=True)
    _model_advance = jit(_model_advance, inline=True)
    _control = jit(_control, inline=True)  # kernels/step.py's control step and its callees, inlined
    _reference = njit(cache=True)(_reference)
    lanes = njit(cache=True)(_lanes)
    mujoco_controls = njit(cache=True)(_mujoco_controls)
else:
    lanes, mujoco_controls = _lanes, _mujoco_controls
