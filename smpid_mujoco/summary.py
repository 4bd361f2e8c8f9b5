"""Summary metrics of a trajectory, per axis.

With e = ref - angle over the recorded rows (t_n = n*dt, rectangle rule):

- final_error: e at the last row [rad]
- max_error_last_1s: max |e| over the last second [rad]
- settling_time_2pct: first time after which |e| stays within 2 % of the step
  size |ref_final - angle(0)| [s]; None if it never settles in the run
- overshoot_pct: the largest excursion past the final reference, in the
  direction of travel, as a percentage of the step size (0 if none)
- iae = sum |e| dt [rad*s], ise = sum e^2 dt [rad^2*s]
- rms_control, peak_control: of the plant input actually applied to the axis
  (u_tail for yaw, u_main for pitch), in the actuation's unit
- chattering: sign changes of that input per second of run
- total_variation: sum |u[n+1] - u[n]| of that input per second of run (the input's total variation rate:
  chattering's size, not only its count)
- saturated_fraction: the fraction of rows in which that axis's actuator saturated (sat_tail, sat_main)
- final gains kp, kd, ki (None in an open-loop replay)
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError
from .trajectory import Trajectory

AXES = (("yaw", "u_tail"), ("pitch", "u_main"))
SATURATION = {"u_tail": "sat_tail", "u_main": "sat_main"}  # the column that says an input saturated
METRICS = (
    "final_error",
    "max_error_last_1s",
    "settling_time_2pct",
    "overshoot_pct",
    "iae",
    "ise",
    "rms_control",
    "peak_control",
    "chattering",
    "total_variation",
    "saturated_fraction",
    "kp",
    "kd",
    "ki",
)


def _none_if_nan(v: float):
    v = float(v)
    return None if math.isnan(v) else v


def axis_metrics(tr: Trajectory, axis: str, control: str) -> dict:
    t = tr["t"]
    if len(t) == 0:
        return dict.fromkeys(METRICS)
    dt = float(tr.meta["scenario"]["run"]["control_period"])
    y, r, u = tr[axis], tr[f"{axis}_ref"], tr[control]
    e = r - y
    step = abs(r[-1] - y[0])
    band = 0.02 * step
    outside = np.nonzero(np.abs(e) > band)[0]
    if len(outside) == 0:
        settling = 0.0
    elif outside[-1] == len(e) - 1:
        settling = None
    else:
        settling = float(t[outside[-1] + 1])
    direction = math.copysign(1.0, r[-1] - y[0]) if step > 0 else 0.0
    overshoot = max(0.0, float(np.max((y - r[-1]) * direction))) / step * 100.0 if step > 0 else 0.0
    last = t >= t[-1] - 1.0 + 0.5 * dt
    signs = np.sign(u[u != 0.0])
    duration = len(t) * dt
    return {
        "final_error": float(e[-1]),
        "max_error_last_1s": float(np.max(np.abs(e[last]))),
        "settling_time_2pct": settling,
        "overshoot_pct": overshoot,
        "iae": float(np.sum(np.abs(e)) * dt),
        "ise": float(np.sum(e * e) * dt),
        "rms_control": float(np.sqrt(np.mean(u * u))),
        "peak_control": float(np.max(np.abs(u))),
        "chattering": float(np.count_nonzero(signs[1:] != signs[:-1]) / duration),
        "total_variation": float(np.sum(np.abs(np.diff(u))) / duration),
        "saturated_fraction": float(np.mean(tr[SATURATION[control]] != 0)),
        "kp": _none_if_nan(tr[f"kp_{axis}"][-1]),
        "kd": _none_if_nan(tr[f"kd_{axis}"][-1]),
        "ki": _none_if_nan(tr[f"ki_{axis}"][-1]),
    }


def summary(tr: Trajectory) -> dict[str, dict]:
    """{"yaw": {...}, "pitch": {...}} with the metrics of the module docstring.

    A diverged run's rows may hold huge values; numpy's overflow warnings are kept off
    stderr (the result is then inf or NaN, which JSON output shows as null).
    """
    from .trajectory import Trajectory

    if not isinstance(tr, Trajectory):
        raise InputError("trajectory", f"must be a Trajectory (what simulate returns); got {type(tr).__name__}")
    with np.errstate(all="ignore"):
        return {axis: axis_metrics(tr, axis, control) for axis, control in AXES}


def format_table(metrics: dict[str, dict], input_unit: str) -> str:
    """The metrics as an aligned text table, one row per metric, one column per axis."""
    units = {
        "final_error": "rad",
        "max_error_last_1s": "rad",
        "settling_time_2pct": "s",
        "overshoot_pct": "%",
        "iae": "rad*s",
        "ise": "rad^2*s",
        "rms_control": input_unit,
        "peak_control": input_unit,
        "chattering": "1/s",
        "total_variation": f"{input_unit}/s",
        "saturated_fraction": "",
        "kp": "",
        "kd": "",
        "ki": "",
    }
    rows = [("metric", "yaw", "pitch")]
    for m in METRICS:
        label = f"{m} [{units[m]}]" if units[m] else m
        cells = []
        for axis in ("yaw", "pitch"):
            v = metrics[axis][m]
            cells.append("-" if v is None else f"{v:.6g}")
        rows.append((label, *cells))
    w0 = max(len(r[0]) for r in rows)
    w = max(len(c) for r in rows for c in r[1:])
    return "\n".join(f"{r[0]:<{w0}}  {r[1]:>{w}}  {r[2]:>{w}}" for r in rows)
