"""The super-twisting sliding-mode controller on each axis, with the gains of the published rule.

Source: Levant, "Sliding order and sliding accuracy in sliding mode control", Int. J. Control 58 (1993);
the gains k1 = 1.5 sqrt(C), k2 = 1.1 C of Levant, "Robust exact differentiation via sliding mode
technique", Automatica 34 (1998), for a perturbation whose derivative is bounded by C; the convergence and
its time bound by the strict Lyapunov function of Moreno & Osorio, "Strict Lyapunov functions for the
super-twisting algorithm", IEEE TAC 57 (2012) (docs/controllers.md derives the bound the tests hold).

Per axis, with e1 = r - y, e2 = r' - y' (the law's errors), the sliding variable s = e2 + c e1 and

    v = r'' + c e2 + k1 |s|^(1/2) sgn(s) + w,      w' = k2 sgn(s)        (w: forward Euler at the sample)

so that on y'' = v + D the sliding variable obeys the super-twisting dynamics s' = -k1 |s|^(1/2) sgn(s) +
x2, x2' = -k2 sgn(s) - D', with x2 = -(w + D): s and s' reach zero in finite time for |D'| <= C. v is a
commanded acceleration (the actuation adds the configured feed-forwards); with
``disturbance_feedforward`` the observers' estimate is subtracted (sensors.rate = kalman or eso), and w
does not advance while the axis's motor saturates (conditional integration). Written as plain functions
(a KernelController): the same functions run serially and compiled in the lanes.

On the voltage-limited TRMS the motors' lags (about 1 s for the main motor) are dynamics the sliding
variable does not see, and the loop settles into a limit cycle rather than at zero (the chattering of
continuous sliding modes with actuator dynamics: Boiko & Fridman, IEEE TAC 50, 2005); with the defaults
(C = 0.5 rad/s^3, c = 1.5 1/s, chosen by hand on trms-rotor) both angles end within 0.1 rad of their
set-points after 20 s on the three models and both plants (tests/test_standard_controllers.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import setting
from .interface import KernelController


@dataclass(frozen=True)
class SuperTwistingOptions:
    yaw_slope: float = setting(1.5, "1/s", "c of the yaw sliding variable s = e2 + c e1", gt=0.0, le=1e3)
    pitch_slope: float = setting(1.5, "1/s", "c of the pitch sliding variable", gt=0.0, le=1e3)
    yaw_bound: float = setting(
        0.5, "rad/s^3", "C, the bound of the yaw perturbation's derivative: k1 = 1.5 sqrt(C), k2 = 1.1 C", gt=0.0,
        le=1e6,
    )  # fmt: skip
    pitch_bound: float = setting(0.5, "rad/s^3", "C of the pitch axis", gt=0.0, le=1e6)
    disturbance_feedforward: bool = setting(False, doc="subtract the observers' disturbance estimates (kalman, eso)")


def gains(bound: float) -> tuple[float, float]:
    """(k1, k2) for a perturbation whose derivative is bounded by ``bound`` (Levant 1998)."""
    return 1.5 * math.sqrt(bound), 1.1 * bound


def _axis(c_slope, k1, k2, dff, e1, e2, r_dd, w, d):
    s = e2 + c_slope * e1
    sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    v = r_dd + c_slope * e2 + k1 * math.sqrt(abs(s)) * sgn + w
    if dff != 0.0:
        v -= d
    return v, s


class SuperTwisting(KernelController):
    """The super-twisting controller of the module docstring, on both axes."""

    Options = SuperTwistingOptions
    signals = (("s_yaw", "rad/s"), ("s_pitch", "rad/s"), ("w_yaw", "rad/s^2"), ("w_pitch", "rad/s^2"))
    tuning = {f"controller.options.{axis}_{n}": b for axis in ("yaw", "pitch")
              for n, b in (("slope", (0.1, 10.0)), ("bound", (0.01, 10.0)))}  # fmt: skip

    @staticmethod
    def constants(options, context):
        o = options
        return (o.yaw_slope, *gains(o.yaw_bound), o.pitch_slope, *gains(o.pitch_bound), context.dt,
                float(o.disturbance_feedforward))  # fmt: skip

    @staticmethod
    def initial(c):
        return (0.0, 0.0, 0.0, 0.0)  # w_yaw, w_pitch, s_yaw, s_pitch

    @staticmethod
    def output(c, x, t, y, r, d):
        v_yaw, s_yaw = _axis(c[0], c[1], c[2], c[7], r[0] - y[0], r[1] - y[2], r[2], x[0], d[0])
        v_pitch, s_pitch = _axis(c[3], c[4], c[5], c[7], r[3] - y[1], r[4] - y[3], r[5], x[1], d[1])
        return v_yaw, v_pitch, (x[0], x[1], s_yaw, s_pitch)

    @staticmethod
    def update(c, x, saturated_tail, saturated_main):
        w_yaw, w_pitch, s_yaw, s_pitch = x
        dt = c[6]
        if not saturated_tail:
            w_yaw += dt * c[2] * (1.0 if s_yaw > 0.0 else (-1.0 if s_yaw < 0.0 else 0.0))
        if not saturated_main:
            w_pitch += dt * c[5] * (1.0 if s_pitch > 0.0 else (-1.0 if s_pitch < 0.0 else 0.0))
        return (w_yaw, w_pitch, s_yaw, s_pitch)

    @staticmethod
    def traces(c, x):
        return (x[2], x[3], x[0], x[1])
