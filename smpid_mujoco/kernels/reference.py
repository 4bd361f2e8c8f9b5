"""A reference at one sample: the waveform and its derivatives, and the C^2 prefilter's exact step.

The formulas and their derivation are smpid_mujoco/control/reference.py's docstring (AxisReference wraps these
functions for the serial loop; the batch engine's lanes call them compiled). Waveform codes: WAVEFORMS.
"""

from __future__ import annotations

import math

import numpy as np

WAVEFORMS = {"setpoints": 0, "csv": 0, "sine": 1, "square": 2, "triangle": 3}  # csv: held values, as set-points


def held(times, values, t):
    """The value held at time t: values[i] from times[i - 1] on (values[0] before times[0])."""
    return values[np.searchsorted(times, t, side="right")] if len(times) else values[0]


def waveform(code, offset, amplitude, period, omega, t):
    """A periodic waveform and its own first two derivatives at time t (code 1 sine, 2 square, 3 triangle)."""
    a = amplitude
    if code == 1:
        phase = omega * t
        return offset + a * math.sin(phase), a * omega * math.cos(phase), -a * omega * omega * math.sin(phase)
    cycle = (t / period) % 1.0
    if code == 2:
        return offset + (a if cycle < 0.5 else -a), 0.0, 0.0
    # triangle: rising on [0, 1/4) and [3/4, 1), falling on [1/4, 3/4)
    slope = 4.0 * a / period
    if cycle < 0.25:
        return offset + 4.0 * a * cycle, slope, 0.0
    if cycle < 0.75:
        return offset + a * (2.0 - 4.0 * cycle), -slope, 0.0
    return offset + a * (4.0 * cycle - 4.0), slope, 0.0


def prefiltered(w, a, b, c, r, x1, x2, x3):
    """The prefilter w^3/(s + w)^3 at a sample, input r held over it: (xd1, xd1', xd1'') and its next
    state (x1, x2, x3), propagated exactly (a, b, c: reference.py's exp(A h) coefficients)."""
    out0, out1, out2 = x3, w * (x2 - x3), w * w * (x1 - 2.0 * x2 + x3)
    d1, d2, d3 = x1 - r, x2 - r, x3 - r
    return out0, out1, out2, r + a * d1, r + a * d2 + b * d1, r + a * d3 + b * d2 + c * d1


def braking_speed(a, h, distance):
    """The fastest speed s over the coming sample from which the reference can still stop within
    ``distance`` (>= 0) slowing by at most a h a sample: the speeds s, s - a h, ..., s - n a h (the last in
    (0, a h]), then 0, cover D(s) = h (n + 1) s - a h^2 n (n + 1) / 2, and s is the root of D(s) = distance.
    With the knots D(k a h) = a h^2 k (k + 1) / 2, n is the largest whole number with a h^2 n (n + 1) / 2 <
    distance, and s = (distance + a h^2 n (n + 1) / 2) / (h (n + 1)). D is the discrete braking distance
    exactly (the parabola s^2 / (2 a) + s h / 2 through its knots lies below it between them: a speed from
    that bound cannot stop in time and passes the target)."""
    if distance <= 0.0:
        return 0.0
    step = a * h * h
    n = math.ceil(0.5 * (math.sqrt(1.0 + 8.0 * distance / step) - 1.0)) - 1
    n = max(n, 0)
    while n > 0 and 0.5 * step * n * (n + 1) >= distance:  # (a root a rounding above a whole number)
        n -= 1
    return (distance + 0.5 * step * n * (n + 1)) / (h * (n + 1))


def limited(max_rate, max_accel, h, target, r, r_last):
    """The reference moved toward ``target`` with its rate within +-max_rate and its acceleration within
    +-max_accel (0: no limit), time-optimally: the fastest speed from which it can still stop at the target
    slowing by max_accel h a sample (:func:`braking_speed`), never passing it within a sample, reached
    within one sample's change of speed.
    The state is this sample's value r and the last one: (xd1, xd1', xd1'', r next, r) — xd1' the speed
    over the coming sample, xd1'' its change from the last, over h (control/reference.py's docstring)."""
    v = (r - r_last) / h
    e = target - r
    speed = abs(e) / h
    if max_rate > 0.0:
        speed = min(speed, max_rate)
    if max_accel > 0.0:  # slowing by max_accel h a sample from this speed must stop at the target
        speed = min(speed, braking_speed(max_accel, h, abs(e)))
    v_next = speed if e > 0.0 else -speed
    if max_accel > 0.0:
        # the speed v is (r - r_last) / h of rounded values: within ``slack`` of the one planned. A braking
        # plan a rounding short of v - a h takes it (the acceleration a rounding above max_accel) rather
        # than be forced past the target, an excess each later sample would carry and grow
        slack = 8.0 * 2.220446049250313e-16 * (abs(r) + abs(target) + h * abs(v)) / h
        v_next = min(max(v_next, v - max_accel * h - slack), v + max_accel * h + slack)
    return r, v_next, (v_next - v) / h, r + h * v_next, r


def sample(code, offset, amplitude, period, omega, w, a, b, c, max_rate, max_accel, h, times, values, t, x1, x2, x3):
    """The reference at sample time t — the waveform (code 0: the held values), through the rate and
    acceleration limits where either is set (its state (r, r_last) in x1, x2), else through the prefilter
    where w > 0 — and the filter's next state: (xd1, xd1', xd1'', x1, x2, x3)."""
    if code == 0:
        r, r_d, r_dd = held(times, values, t), 0.0, 0.0
    else:
        r, r_d, r_dd = waveform(code, offset, amplitude, period, omega, t)
    if max_rate > 0.0 or max_accel > 0.0:
        out0, out1, out2, r_next, r_now = limited(max_rate, max_accel, h, r, x1, x2)
        return out0, out1, out2, r_next, r_now, x3
    if w == 0.0:
        return r, r_d, r_dd, x1, x2, x3
    return prefiltered(w, a, b, c, r, x1, x2, x3)
