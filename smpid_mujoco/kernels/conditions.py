"""The real-machine conditions at one control sample: encoder, rate estimators, delay line, disturbance.

The formulas and their sources are smpid_mujoco/control/conditions.py's docstring (which wraps these functions in
checked classes for the serial loop); the batch engine's lanes call the same functions compiled. A rate
estimator's state is three floats ``(started, s1, s2)`` — difference: (started, last y, -), filtered:
(started, last y, x), levant: (started, z0, z1); the observers kalman and eso: their estimate (z1, z2, z3)
of the angle from the start pose, its rate and the lumped disturbance, predicted for this sample — and
its constants four floats ``(h, c1, c2, c3)`` — filtered: c1 = exp(-w_c h); levant: c1 = lambda_1
L^(1/2), c2 = lambda_0 L; an observer: its correction gains (c1, c2, c3), the Kalman filter's or the
extended state observer's (control/conditions.py designs both). The observers take the controller's
output (the commanded acceleration) after each sample (:func:`advance`). Random
numbers are not drawn here: the noise streams are drawn up front (conditions.streams) and read by sample
index, so a stream does not depend on which path runs it.
"""

from __future__ import annotations

import math

RATE_CODES = {"exact": 0, "difference": 1, "filtered": 2, "levant": 3, "kalman": 4, "eso": 5}
OBSERVERS = 4  # codes from here on are observers: they filter the angle too and take the commanded acceleration
# the sensors' row of constants (conditions.Sensors.row; the lanes' table starts with it): each encoder's
# resolution (0: none) and each axis's start pose, whether each axis has noise, the rate estimator's code,
# its sample time and its constants (c1, c2, c3) on yaw, then on pitch
SENSORS = ("enc_yaw", "enc_pitch", "start_yaw", "start_pitch", "noise_yaw", "noise_pitch", "rate", "rate_h",
           "rate_c1", "rate_c2", "rate_c3", "rate_pitch_c1", "rate_pitch_c2", "rate_pitch_c3")  # fmt: skip


def encoder(angle, start, resolution):
    """An incremental encoder zeroed at ``start`` read to the nearest count of ``resolution`` [rad]
    (ties to even, as Python's round)."""
    return start + resolution * round((angle - start) / resolution)


def estimate_rate(code, h, c1, c2, c3, started, s1, s2, y):
    """The rate estimate after the measured angle y, and the estimator's next state (module docstring):
    (rate, started, s1, s2). ``code``: RATE_CODES (1 difference, 2 filtered, 3 levant, 4 kalman, 5 eso;
    an observer's y is taken from the start pose, its state (z1, z2, z3) becomes the corrected estimate)."""
    if code >= OBSERVERS:  # the correction by this sample's innovation (current-estimator form)
        r = y - started
        return s1 + c2 * r, started + c1 * r, s1 + c2 * r, s2 + c3 * r
    if code == 3:  # Levant's first-order differentiator, explicit Euler at the sample time
        z0 = s1 if started != 0.0 else y
        e = z0 - y
        sign = 0.0 if e == 0.0 else math.copysign(1.0, e)
        z1 = s2
        z0 = z0 + h * (-c1 * math.sqrt(abs(e)) * sign + z1)
        z1 = z1 - h * c2 * sign
        return z1, 1.0, z0, z1
    d = 0.0 if started == 0.0 else (y - s1) / h  # the backward difference (0 at the first sample)
    if code == 1:
        return d, 1.0, y, s2
    x = c1 * s2 + (1.0 - c1) * d  # the difference through exp(-w_c h) (filtered)
    return x, 1.0, y, x


def measure(S, noise_yaw, noise_pitch, ys, ps, yaw, pitch, yaw_rate, pitch_rate):
    """What the controller sees at a sample: (yaw, pitch, yaw rate, pitch rate) measured, and both rate
    estimators' next states. S: the sensors' row (SENSORS order); noise_*: this sample's noise (read where the
    row says the axis has it); ys, ps: the yaw and pitch estimators' states (started, s1, s2)."""
    seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate = yaw, pitch, yaw_rate, pitch_rate
    if S[0] > 0.0:
        seen_yaw = encoder(yaw, S[2], S[0])
    if S[4] != 0.0:
        seen_yaw += noise_yaw
    if S[1] > 0.0:
        seen_pitch = encoder(pitch, S[3], S[1])
    if S[5] != 0.0:
        seen_pitch += noise_pitch
    code = int(S[6])
    if code == 0:
        return seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate, ys, ps
    observer = code >= OBSERVERS  # the angle filtered too: estimated from the start pose, the start added back
    y_yaw, y_pitch = (seen_yaw - S[2], seen_pitch - S[3]) if observer else (seen_yaw, seen_pitch)
    seen_yaw_rate, y0, y1, y2 = estimate_rate(code, S[7], S[8], S[9], S[10], ys[0], ys[1], ys[2], y_yaw)
    seen_pitch_rate, p0, p1, p2 = estimate_rate(code, S[7], S[11], S[12], S[13], ps[0], ps[1], ps[2], y_pitch)
    ys, ps = (y0, y1, y2), (p0, p1, p2)
    if observer:
        seen_yaw, seen_pitch = S[2] + y0, S[3] + p0
    return seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate, ys, ps


def predict(h, z, v):
    """An observer's estimate one sample on, the commanded acceleration v held over it: the exact
    zero-order hold of z1' = z2, z2' = z3 + v, z3' = 0 (z3 the lumped disturbance acceleration)."""
    z1, z2, z3 = z
    a = v + z3
    return z1 + h * z2 + 0.5 * h * h * a, z2 + h * a, z3


def advance(S, ys, ps, v_yaw, v_pitch):
    """The rate estimators' states after the controller's outputs v_yaw, v_pitch [rad/s^2] of this sample:
    the observers predict the next sample's estimate; the other estimators' states are unchanged."""
    code = int(S[6])
    if code < OBSERVERS:
        return ys, ps
    return predict(S[7], ys, v_yaw), predict(S[7], ps, v_pitch)


def disturbance_estimate(S, state):
    """The lumped disturbance acceleration an observer estimates on one axis (0 for the other estimators)."""
    return state[2] if int(S[6]) >= OBSERVERS else 0.0


def motor_input(u, step, limit, dead_zone):
    """The voltage a motor gets for the command u: the DAC's level nearest u (levels ``step`` apart from
    -limit to limit - step: the 2^bits codes of a bipolar two's-complement DAC, step = 2 limit / 2^bits; 0:
    no DAC), then the motor's dead zone: 0 within it, u - dead_zone sign(u) beyond (the
    symmetric dead zone of G. Tao, P. V. Kokotovic, "Adaptive Control of Systems with Actuator and Sensor
    Nonlinearities", Wiley 1996, ch. 3, of unit slope)."""
    if step > 0.0:
        u = max(-limit, min(limit - step, step * round(u / step)))
    if dead_zone > 0.0:
        if abs(u) <= dead_zone:
            return 0.0
        return u - dead_zone if u > 0.0 else u + dead_zone
    return u


def motor_inputs(M, u_tail, u_main):
    """Both motors' voltages (motor_input) for the row M = (tail step, main step, tail limit, main limit,
    dead zone); M all zeros: the commands themselves."""
    return motor_input(u_tail, M[0], M[2], M[4]), motor_input(u_main, M[1], M[3], M[4])


def delayed(line, head, u_tail, u_main):
    """The command of ``len(line) // 2`` steps ago, the new one stored in its place: (u_tail, u_main, head).
    ``line`` holds d (tail, main) pairs, primed with zeros; ``head`` is the oldest pair's index."""
    k = 2 * head
    out_tail, out_main = line[k], line[k + 1]
    line[k], line[k + 1] = u_tail, u_main
    head += 1
    return out_tail, out_main, (0 if 2 * head >= len(line) else head)


def lowpass_noise(a, w, out):
    """n_k = a n_{k-1} + sqrt(1 - a^2) w_k, n_0 = w_0, into ``out`` (w: sigma times standard normals):
    band-limited noise whose stationary standard deviation is sigma from the first sample."""
    b = math.sqrt(1.0 - a * a)
    x = w[0]
    for k in range(len(w)):
        if k:
            x = a * x + b * w[k]
        out[k] = x


def axis_moment(step_value, step_time, amplitude, omega, t, noise):
    """The disturbance moment on one axis at time t [N*m]: the step, the sine and the noise sample."""
    m = step_value if (step_value != 0.0 and t >= step_time) else 0.0
    if amplitude != 0.0:
        m += amplitude * math.sin(omega * t)
    return m + noise
