"""The run's bounds (run.max_abs_angle, run.max_abs_rate): whether a state is still inside them.

Every loop checks the plant's true state at every sample with this function — the readable and the fused
loop, both lane kernels, the Gymnasium environment and its lanes; divergence.py says in words which bound
was broken.
"""

from __future__ import annotations


def within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
    """Both angles and both rates within their bounds (one chained comparison each: False for NaN too)."""
    return (
        abs(yaw) <= max_angle and abs(pitch) <= max_angle and abs(yaw_rate) <= max_rate and abs(pitch_rate) <= max_rate
    )
