"""What the MuJoCo plant of the standard model writes into MuJoCo before each ``mj_step``.

plants/mujoco_plant.py's docstring derives it (and models/trms.xml is the model): in rotor actuation the
voltages drive the motor actuators, and each thrust actuator gets the mean over the step of its motor's
moment curve (Simpson's rule on the exactly known first-order lag); in torque actuation the thrusts are
the commanded moments and the cross-reaction's lead and lag filters take the rotor value that gives the
main moment. The gyroscopic moment -Kgy M1 phi' cos(psi), held over the step, is taken at mid-step
(extrapolated with the last yaw acceleration: an O(dt^2) error instead of O(dt)), smooth Coulomb friction
where MuJoCo's own is off, and the external moments go to ``qfrc_applied``. ``S`` is the plant's row of
constants for one control period (MujocoPlant.step_row, in STEP order). The serial plant, the fused loop
and the MuJoCo lanes call these functions.
"""

from __future__ import annotations

import math

from .rotor import inverse_moment_curve

STEP = (
    "rotor", "a1", "b1", "a2", "b2", "g1", "g2", "inv_lm", "inv_lt", "kgy", "main_half", "main_full",
    "tail_half", "tail_full", "smooth", "B2_pitch", "B2_yaw", "vs",
)  # fmt: skip


def mean_moment(act0, u, half, full, gain, a, b):
    """Mean over a step of M(gain*act(t)), act(t) = u + (act0 - u)*decay(t), by Simpson's rule."""
    t0 = gain * act0
    th = gain * (u + (act0 - u) * half)
    t1 = gain * (u + (act0 - u) * full)
    return ((a * abs(t0) + b) * t0 + 4.0 * (a * abs(th) + b) * th + (a * abs(t1) + b) * t1) / 6.0


def inputs(S, u_tail, u_main, act_main, act_tail, pitch, yaw_rate, pitch_rate, yaw_acc, d_yaw, d_pitch, half):
    """The step's inputs: (main thrust, tail thrust [N], the cross-reaction filters' input, tau1, tau2,
    qfrc_applied on yaw, on pitch [N*m]). act_main, act_tail: the motor actuators' states (rotor
    actuation); pitch, yaw_rate, pitch_rate, yaw_acc: the plant's state now; half: half the step [s]."""
    (rotor, a1, b1, a2, b2, g1, g2, inv_lm, inv_lt, kgy, main_half, main_full, tail_half, tail_full, smooth,
     B2_pitch, B2_yaw, vs) = S  # fmt: skip
    if rotor != 0.0:
        m1 = mean_moment(act_main, u_main, main_half, main_full, g1, a1, b1)
        m2 = mean_moment(act_tail, u_tail, tail_half, tail_full, g2, a2, b2)
        filters, tau1, tau2 = u_main, 0.0, 0.0
    else:  # the rotor values that give the commanded moments
        m1, m2 = u_main, u_tail
        tau1 = inverse_moment_curve(m1, a1, b1)
        tau2 = inverse_moment_curve(m2, a2, b2)
        filters = tau1
    gyro = -kgy * m1 * (yaw_rate + half * yaw_acc) * math.cos(pitch + half * pitch_rate)
    f_yaw = d_yaw
    if smooth != 0.0:
        gyro -= B2_pitch * math.tanh(pitch_rate / vs)
        f_yaw = -B2_yaw * math.tanh(yaw_rate / vs) + d_yaw
    return m1 * inv_lm, m2 * inv_lt, filters, tau1, tau2, f_yaw, gyro + d_pitch
