"""The MuJoCo closed loop as one tight loop: controllers, actuation and the MuJoCo step with their state in locals.

The readable loop (``loop._loop``) calls, per control step, each axis's controller (``output`` then
``update``), the actuation and the plant's ``step``: method calls and attribute look-ups that cost as much
as a third of ``mj_step`` itself. For the cases most runs are — the MuJoCo plant of the standard model
(every friction law), in ``torque`` or ``rotor`` actuation with or without the feed-forwards and
motor-lag compensation, the sliding-mode law (or its variants ``fixed-gains``, ``smc``,
``boundary-layer``) on both axes, no real-machine conditions — :func:`fused_loop` returns a loop that does
the same arithmetic in the same order with everything in local variables.

It calls the kernels the readable loop's objects call — the law (kernels/law.py), the actuation
(kernels/actuation.py; the paper's case u = I v inline, as ``_Actuation.apply`` has it), the rotor
curves, MuJoCo's per-step inputs (kernels/mujoco_inputs.py) — and repeats what :meth:`MujocoPlant.step
<smpid_mujoco.plants.mujoco_plant.MujocoPlant.step>` and ``internal`` write and read, through the plant's
public ``layout``, ``step_row`` and ``hot_state``: tests/test_fused.py pins it to the
readable loop bit for bit on every option, and ``simulate(..., fuse=False)`` runs the readable one. When it
ends, the controllers, the actuation and the plant hold the state the readable loop would have left.
"""

from __future__ import annotations

import math

import mujoco

from ..control.actuation import RotorActuation, TorqueActuation
from ..control.controller import SlidingModePID
from ..divergence import failure as _failure
from ..divergence import left_bounds as _left_bounds
from ..divergence import not_finite as _not_finite
from ..kernels import law, mujoco_inputs
from ..kernels.actuation import actuate
from ..kernels.bounds import within
from ..plants import mujoco_plant
from ..plants.base import PlantFailure
from ..plants.mujoco_plant import MujocoPlant


def fused_loop(plant, policy):
    """The fused loop for this plant and policy, or None where the readable loop must run."""
    if type(plant) is not MujocoPlant:
        return None
    act = getattr(policy, "actuation", None)
    kind = {"torque": TorqueActuation, "rotor": RotorActuation}[plant.actuation]
    if type(act) is not kind:
        return None
    axes = (getattr(policy.controller, "yaw", None), getattr(policy.controller, "pitch", None))
    if any(type(a) is not SlidingModePID for a in axes):  # the law's family but the PID (whose s is NaN)
        return None
    return _fused


def _fused(plant, policy, ref_yaw, ref_pitch, rows, run, n_steps, conditions):
    """loop._loop for the fused case (module docstring): the same rows, the same divergence records."""
    dt = run.control_period
    max_angle, max_rate = run.max_abs_angle, run.max_abs_rate
    record, pack = rows.buffer.extend, rows.pack
    every = due = rows.every
    diverged = None

    p = plant
    L = p.layout  # the plant's indices, constants and MjData views (no private attribute read here)
    cy, cp = policy.controller.yaw, policy.controller.pitch
    actuation = policy.actuation
    iy, ip = actuation.inertia_yaw, actuation.inertia_pitch
    rotor = L.rotor
    # the actuation (kernels.actuation.actuate on its row and state; the paper's case u = I v inline)
    plain, act_row = actuation.plain, actuation.row
    m_tau, t_tau, c_tau, c_lag = actuation.state
    a_main, a_tail, a_lead, a_lag = L.a_main, L.a_tail, L.a_lead, L.a_lag
    g1, g2, g_lead, g_lag = L.g1, L.g2, L.g_lead, L.g_lag
    u_main_motor, u_tail_motor = L.u_main_motor, L.u_tail_motor
    yc, pc = cy.row, cp.row  # each axis's row of the law's constants (controller.law_row)
    law_output, law_update = law.output, law.update
    # controller state
    y_kp, y_kd, y_ki, y_E, y_ri, y_lm = cy.kp, cy.kd, cy.ki, cy.E, cy.ref_integral, cy.lm
    p_kp, p_kd, p_ki, p_E, p_ri, p_lm = cp.kp, cp.kd, cp.ki, cp.E, cp.ref_integral, cp.lm
    y_e1, y_e2, y_s, y_xd1 = cy.e1, cy.e2, cy.s, cy.xd1
    p_e1, p_e2, p_s, p_xd1 = cp.e1, cp.e2, cp.s, cp.xd1
    # plant constants and state (MujocoPlant.step)
    nstep, S = p.step_row(dt)
    m_, d_ = p.model, p.data
    qpos, qvel, qacc, act, ctrl, qfrc = L.qpos, L.qvel, L.qacc, L.act, L.ctrl, L.qfrc
    u_lead, u_lag, u_mth, u_tth = L.u_lead, L.u_lag, L.u_main_thrust, L.u_tail_thrust
    qy, qp, vy, vp = L.qyaw, L.qpitch, L.vyaw, L.vpitch
    tau1, tau2, yaw_acc, d_yaw, d_pitch, seen = p.hot_state
    half = 0.5 * dt
    step, isfinite, inputs = mujoco.mj_step, math.isfinite, mujoco_inputs.inputs
    warnings = mujoco_plant.WARNINGS
    fail = (PlantFailure, ArithmeticError, ValueError)
    yaw_ref, pitch_ref = ref_yaw.constant, ref_pitch.constant  # a set-point held from t = 0: no call per step

    for n in range(n_steps + 1):
        t = n * dt
        q, v = seen if seen is not None else (qpos.tolist(), qvel.tolist())  # MujocoPlant.observe
        seen = None
        yaw, pitch, yaw_rate, pitch_rate = q[qy], q[qp], v[vy], v[vp]
        if not within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
            diverged = _left_bounds(run, t, n, yaw, pitch, yaw_rate, pitch_rate)
            seen = (q, v)
            break
        if n == n_steps:
            seen = (q, v)
            break
        ry, ry_d, ry_dd = ref_yaw(t) if yaw_ref is None else yaw_ref
        rp, rp_d, rp_dd = ref_pitch(t) if pitch_ref is None else pitch_ref

        # ---- the law on both axes (kernels.law.output), yaw then pitch ----
        v_yaw, y_e1, y_e2, y_s, y_lm = law_output(
            yc, y_kp, y_kd, y_ki, y_E, y_ri, y_lm, ry, ry_d, ry_dd, yaw, yaw_rate, 0.0
        )  # no observer here: no estimated disturbance
        v_pitch, p_e1, p_e2, p_s, p_lm = law_output(
            pc, p_kp, p_kd, p_ki, p_E, p_ri, p_lm, rp, rp_d, rp_dd, pitch, pitch_rate, 0.0
        )
        y_xd1, p_xd1 = ry, rp
        if not isfinite(v_yaw + v_pitch):  # loop._loop's check: the controller's state is no longer a number
            diverged = _not_finite(t, n, v_yaw, v_pitch)
            seen = (q, v)
            break
        if plain:  # TorqueActuation.apply, the paper's case
            u_tail, u_main, sat_tail, sat_main = iy * v_yaw, ip * v_pitch, False, False
        else:
            u_tail, u_main, sat_tail, sat_main, m_tau, t_tau, c_tau, c_lag = actuate(
                act_row, v_yaw, v_pitch, pitch, ry_d, rp_d, m_tau, t_tau, c_tau, c_lag
            )
        if rotor:
            a = act.tolist()  # MujocoPlant.internal, rotor actuation
            in_main, in_tail = g1 * a[a_main], g2 * a[a_tail]
            mr = -(g_lead * a[a_lead] + g_lag * a[a_lag])
            packed = pack(
                t, yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, u_tail, u_main, v_yaw, v_pitch, y_s, p_s,
                y_kp, y_kd, y_ki, p_kp, p_kd, p_ki, y_E, p_E, y_lm, p_lm, float(sat_tail), float(sat_main),
                in_tail, in_main, mr,
            )  # fmt: skip
            y_sat, p_sat = sat_tail, sat_main  # conditional integration, in the law's update
        else:
            # the row as the readable loop packs it (the gains and E used in the step, MujocoPlant.internal
            # before it), kept only once the step has succeeded
            mr = -(g_lead * tau1 + g_lag * act[a_lag])
            packed = pack(
                t, yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, u_tail, u_main, v_yaw, v_pitch, y_s, p_s,
                y_kp, y_kd, y_ki, p_kp, p_kd, p_ki, y_E, p_E, y_lm, p_lm, 0.0, 0.0, tau2, tau1, mr,
            )  # fmt: skip
            y_sat = p_sat = False  # torque actuation never saturates

        # ---- the law's update (kernels.law.update), yaw then pitch ----
        y_kp, y_kd, y_ki, y_E, y_ri = law_update(yc, y_kp, y_kd, y_ki, y_E, y_ri, y_e1, y_e2, y_s, y_xd1, y_sat)
        p_kp, p_kd, p_ki, p_E, p_ri = law_update(pc, p_kp, p_kd, p_ki, p_E, p_ri, p_e1, p_e2, p_s, p_xd1, p_sat)

        # ---- MujocoPlant.step (kernels.mujoco_inputs) ----
        try:
            a_m, a_t = (a[a_main], a[a_tail]) if rotor else (0.0, 0.0)
            thrust_main, thrust_tail, filters, tau1_now, tau2_now, f_yaw, f_pitch = inputs(
                S, u_tail, u_main, a_m, a_t, q[qp], v[vy], v[vp], yaw_acc, d_yaw, d_pitch, half
            )
            if rotor:
                ctrl[u_main_motor] = u_main
                ctrl[u_tail_motor] = u_tail
            else:
                tau1, tau2 = tau1_now, tau2_now
            ctrl[u_lead] = ctrl[u_lag] = filters
            ctrl[u_mth] = thrust_main
            ctrl[u_tth] = thrust_tail
            qfrc[vy] = f_yaw
            qfrc[vp] = f_pitch
            step(m_, d_, nstep)
            if warnings:
                p.check_warnings()
            yaw_acc = qacc[vy]
        except fail as exc:  # MuJoCo's warnings; math domain errors
            diverged = _failure(t, n, f"the plant failed at t = {t:.6g} s: {exc}")
            seen = None
            break
        record(packed)
        if n + 1 == due:
            rows.block_done()
            due += every

    # the objects keep the state the readable loop would have left
    cy.kp, cy.kd, cy.ki, cy.E, cy.ref_integral, cy.lm = y_kp, y_kd, y_ki, y_E, y_ri, y_lm
    cp.kp, cp.kd, cp.ki, cp.E, cp.ref_integral, cp.lm = p_kp, p_kd, p_ki, p_E, p_ri, p_lm
    cy.e1, cy.e2, cy.s, cy.xd1 = y_e1, y_e2, y_s, y_xd1
    cp.e1, cp.e2, cp.s, cp.xd1 = p_e1, p_e2, p_s, p_xd1
    p.restore(tau1, tau2, yaw_acc, seen)
    actuation.state = (m_tau, t_tau, c_tau, c_lag)
    return diverged
