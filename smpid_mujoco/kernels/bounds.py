"""The run's bounds (run.max_abs_angle, run.max_abs_rate): whether a state is still inside them; and the
machine's own: the beam's mechanical pitch stops.

Every loop checks the plant's true state at every sample with :func:`within` — the readable and the fused
loop, both lane kernels, the Gymnasium environment and its lanes; divergence.py says in words which bound
was broken. Every analytic form stops the beam at its pitch range with :func:`stop` after each
integration step (the MuJoCo forms have the same range as their pitch joint's limits).
"""

from __future__ import annotations


def stop(angle, rate, low, high):
    """A hard mechanical stop at ``low`` and ``high``: beyond one the angle is put back on it and the rate
    into it is lost (a perfectly inelastic impact); the rate away from it is kept. (angle, rate)."""
    if angle > high:
        return high, min(rate, 0.0)
    if angle < low:
        return low, max(rate, 0.0)
    return angle, rate


def within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
    """Both angles and both rates within their bounds (one chained comparison each: False for NaN too)."""
    return (
        abs(yaw) <= max_angle and abs(pitch) <= max_angle and abs(yaw_rate) <= max_rate and abs(pitch_rate) <= max_rate
    )
