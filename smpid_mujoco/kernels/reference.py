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


def sample(code, offset, amplitude, period, omega, w, a, b, c, times, values, t, x1, x2, x3):
    """The reference at sample time t — the waveform (code 0: the held values), through the prefilter
    where w > 0 — and the prefilter's next state: (xd1, xd1', xd1'', x1, x2, x3)."""
    if code == 0:
        r, r_d, r_dd = held(times, values, t), 0.0, 0.0
    else:
        r, r_d, r_dd = waveform(code, offset, amplitude, period, omega, t)
    if w == 0.0:
        return r, r_d, r_dd, x1, x2, x3
    return prefiltered(w, a, b, c, r, x1, x2, x3)
