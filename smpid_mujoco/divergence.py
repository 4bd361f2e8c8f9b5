"""A run's divergence record (``Trajectory.diverged``): when a run stopped early, at which step and why.

Every loop — the readable one, the fused one, the lanes, the Gymnasium environment — writes the same
records through these functions: ``{"time", "step", "reason", "state"}``.
"""

from __future__ import annotations

import math


def bound_violation(run, yaw, pitch, yaw_rate, pitch_rate) -> str:
    """Which bound the state broke, in words (the first in yaw, pitch, their rates; a NaN says so)."""
    for name, v, lim, field in (
        ("yaw", yaw, run.max_abs_angle, "run.max_abs_angle"),
        ("pitch", pitch, run.max_abs_angle, "run.max_abs_angle"),
        ("yaw_rate", yaw_rate, run.max_abs_rate, "run.max_abs_rate"),
        ("pitch_rate", pitch_rate, run.max_abs_rate, "run.max_abs_rate"),
    ):
        if not math.isfinite(v):
            return f"{name} is {v}"
        if abs(v) > lim:
            return f"|{name}| = {abs(v):.6g} exceeds {field} = {lim:g}"
    return "the state left its bounds"


def failure(t: float, n: int, reason: str, state=None) -> dict:
    """The record of a run that stopped at time t, step n, for ``reason`` (the state where, if known)."""
    return {"time": t, "step": n, "reason": reason, "state": state}


def not_finite(t: float, n: int, v_yaw: float, v_pitch: float) -> dict:
    """The divergence record of a controller whose output (and so its state) is no longer a number."""
    return failure(t, n, f"the controller's output is not finite at t = {t:.6g} s (yaw {v_yaw}, pitch {v_pitch})")


def left_bounds(run, t: float, n: int, yaw: float, pitch: float, yaw_rate: float, pitch_rate: float) -> dict:
    """The divergence record of a state that left the run's bounds at step n (every loop's, and each lane's)."""
    state = dict(zip(("yaw", "pitch", "yaw_rate", "pitch_rate"), (yaw, pitch, yaw_rate, pitch_rate)))
    return failure(t, n, bound_violation(run, yaw, pitch, yaw_rate, pitch_rate), state)
