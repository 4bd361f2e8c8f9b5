"""One control step of a closed-loop lane, written once for every lane engine: what the sensors give,
the law's output on both axes, the check that it is a number, the observers' prediction, the actuation,
the delay line, the disturbances, and the law's update — in the order smpid_mujoco.engines.loop runs them through its
objects (ClosedLoop, conditions.Sensors / Delay / Disturbance).

The analytic lanes (engines/batch_kernel.py ``_lanes``) and the MuJoCo lanes (``_mujoco_controls``) call
:func:`control` between their own plant steps, so a new term of the loop is written here once. The
states go in and come out as tuples (the law's (kp, kd, ki, E, ref integral, Lm) per axis, the rate
estimators', the actuation's, an identified model's rotor estimate), which numba keeps in registers.
"""

from __future__ import annotations

import math

from .actuation import actuate, held_voltages
from .conditions import advance, axis_moment, delayed, disturbance_estimate, measure, motor_inputs
from .identified import actuate as model_actuate
from .identified import measured
from .law import both_output as law_output
from .law import both_update as law_update


def control(
    c, x, ref_yaw, ref_pitch, conditioned, sensors, noise, y_rate, p_rate, code, K, model_act,
    estimate, R, act_state, dt, delay, line, head, disturbance, t, dist, state, motors, volts,
):  # fmt: skip  # at most 30 arguments: numba inlines no call of more (CPython packs them as *args)
    """One step at the true ``state`` (yaw, pitch, yaw_rate, pitch_rate), the references (xd, xd', xd'') of
    each axis held.

    c, x: the controller's constants and state, which ``law_output`` and ``law_update`` take (a controller of
    control/interface.py's kernel form: here the paper's law on both axes, kernels/law.py's both_output and
    both_update; engines/batch_kernel.py binds another's in a copy of this function). ``conditioned``: the
    sensors (kernels.conditions.SENSORS row ``sensors``, this sample's ``noise`` on yaw and pitch, the rate
    estimators' states), the delay (``delay`` samples on ``line`` from ``head``) and the disturbances
    (``disturbance``: kernels.conditions.axis_moment's constants for yaw then pitch, then whether any is on;
    their noise ``dist`` this step, at time ``t``) and the motors' DAC and dead zone (``motors``:
    kernels.conditions.motor_inputs's row) apply.
    ``code``: 0 the standard model's actuation (its ROW ``R``, state ``act_state``), else an identified
    model's (kernels/identified.py: constants K, ``model_act`` = (inertia_yaw, inertia_pitch, gravity,
    cross-reaction, lag compensation), its rotor ``estimate``). ``volts``: (tail, main) limits of a controller
    that commands the voltages itself (held to them: no actuation step), (0, 0) for one that commands
    accelerations.

    Returns (finite, v_yaw, v_pitch, u_tail, u_main, sat_tail, sat_main, d_yaw, d_pitch, x (after the
    output), x (after the update), y_rate, p_rate, estimate, act_state, head): ``finite`` False when the
    law's outputs are not numbers (loop._loop's check: nothing after it ran, the states are the ones given)."""
    yaw, pitch, yaw_rate, pitch_rate = state
    ry, ry_d, ry_dd = ref_yaw
    rp, rp_d, rp_dd = ref_pitch
    seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate = state
    d_yaw_hat = d_pitch_hat = 0.0
    if conditioned:  # what the controller sees (conditions.Sensors.measure), an observer's disturbances
        seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate, y_rate, p_rate = measure(
            sensors, noise[0], noise[1], y_rate, p_rate, yaw, pitch, yaw_rate, pitch_rate
        )
        d_yaw_hat, d_pitch_hat = disturbance_estimate(sensors, y_rate), disturbance_estimate(sensors, p_rate)
    v_yaw, v_pitch, x_out = law_output(c, x, t, (seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate),
                                       (ry, ry_d, ry_dd, rp, rp_d, rp_dd), (d_yaw_hat, d_pitch_hat))  # fmt: skip
    if not math.isfinite(v_yaw + v_pitch):  # the controller's state left the numbers
        return (False, v_yaw, v_pitch, 0.0, 0.0, False, False, 0.0, 0.0, x, x, y_rate, p_rate, estimate,
                act_state, head)  # fmt: skip
    if conditioned:  # an observer takes the commanded accelerations (conditions.Sensors.advance)
        y_rate, p_rate = advance(sensors, y_rate, p_rate, v_yaw, v_pitch)
    if volts[0] > 0.0:  # the controller's own voltages (ClosedLoop: held to the motors' limits)
        ut, um, sat_tail, sat_main = held_voltages(v_yaw, v_pitch, volts[0], volts[1])
    elif code != 0:  # ModelVoltages.measure, then .apply
        m_iy, m_ip, m_gravity, m_cross, m_lag = model_act
        estimate = measured(code, K, estimate, seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate)
        ut, um, sat_tail, sat_main, estimate = model_actuate(
            code, K, m_iy, m_ip, m_gravity != 0.0, m_cross != 0.0, m_lag, dt, estimate, v_yaw, v_pitch, seen_pitch
        )
    else:  # TorqueActuation / RotorActuation.apply
        mt, tt, ct, cl = act_state
        ut, um, sat_tail, sat_main, mt, tt, ct, cl = actuate(R, v_yaw, v_pitch, seen_pitch, ry_d, rp_d, mt, tt, ct, cl)
        act_state = (mt, tt, ct, cl)
    d_yaw = d_pitch = 0.0
    if conditioned and delay > 0:  # the command of d steps ago (conditions.Delay)
        ut, um, head = delayed(line, head, ut, um)
    if conditioned:  # the DAC and the motors' dead zone (conditions.MotorInputs; zeros: the commands)
        ut, um = motor_inputs(motors, ut, um)
    if conditioned and disturbance[8] != 0.0:  # the disturbances (conditions.Disturbance)
        d = disturbance
        d_yaw = axis_moment(d[0], d[1], d[2], d[3], t, dist[0])
        d_pitch = axis_moment(d[4], d[5], d[6], d[7], t, dist[1])
    x_next = law_update(c, x_out, sat_tail, sat_main)
    return (True, v_yaw, v_pitch, ut, um, sat_tail, sat_main, d_yaw, d_pitch, x_out, x_next, y_rate, p_rate,
            estimate, act_state, head)  # fmt: skip
