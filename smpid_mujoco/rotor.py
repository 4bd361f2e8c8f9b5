"""Rotor moment curves, their inverses and the motor lag of the standard model.

Pure functions of :class:`~smpid_mujoco.params.TRMSParams` used by the actuation
step, the MuJoCo model, the comparison profiles and the tests; the curves and their
inverse are kernels/rotor.py's, which the plants and the lanes call on their hot paths
too (docs/trms-model.md, standard nonlinear model):

    M1 = a1*tau1*|tau1| + b1*tau1       main rotor moment on pitch
    M2 = a2*tau2*|tau2| + b2*tau2       tail rotor moment on yaw
    tau1' = (k1*u1 - T10*tau1) / T11    main motor (first-order lag)
    tau2' = (k2*u2 - T20*tau2) / T21    tail motor

The tau*|tau| form keeps the sign of the moment for reverse spin, so each curve
is odd and strictly increasing and has a unique inverse.
"""

from __future__ import annotations

import math

from .kernels.rotor import inverse_moment_curve, moment_curve
from .params import TRMSParams

__all__ = ["inverse_moment_curve", "moment_curve", "main_rotor_for_moment", "tail_rotor_for_moment", "trim"]


def main_rotor_for_moment(p: TRMSParams, moment: float) -> float:
    """tau1 with M1(tau1) = moment (inverse main moment curve)."""
    return inverse_moment_curve(moment, p.a1, p.b1)


def tail_rotor_for_moment(p: TRMSParams, moment: float) -> float:
    """tau2 with M2(tau2) = moment (inverse tail moment curve)."""
    return inverse_moment_curve(moment, p.a2, p.b2)


def trim(p: TRMSParams, pitch: float) -> tuple[float, float]:
    """Motor voltages (u_tail, u_main) that hold the beam at rest at ``pitch`` [rad] (yaw first).

    Pitch: M1 = Mg*sin(pitch). Yaw: the tail moment must cancel the settled
    cross-reaction MR = kc*tau1, so M2 = kc*tau1. Each voltage is the rotor
    value divided by the motor's static gain. The result may exceed u_max (the
    tail motor saturates near 26 deg); it is returned unclipped.
    """
    tau1 = main_rotor_for_moment(p, p.Mg * math.sin(pitch))
    tau2 = tail_rotor_for_moment(p, p.kc * tau1)
    return tau2 / p.tail_motor_gain, tau1 / p.main_motor_gain


def cross_reaction_split(p: TRMSParams, actuation: str) -> dict[str, tuple[float, float | None]]:
    """Gains and time constants of the two yaw actuators that together apply -MR.

    torque: the input is tau1 itself (held by the command), and
        MR = kc*T0/Tp * tau1 + kc*(1 - T0/Tp) * lag_Tp(tau1).
    rotor: the input is the voltage u1, and tau1 = (k1/T10) * lag_T(u1) with
        T = T11/T10, so by partial fractions
        MR = kc*(k1/T10) * [A * lag_Tp(u1) + B * lag_T(u1)],
        A = (T0 - Tp)/(T - Tp),  B = (T - T0)/(T - Tp).
    Returns {"lead": (gain, tau or None), "lag": (gain, Tp)}; each gain carries
    the minus sign of -MR in the yaw equation.
    """
    if actuation == "torque":
        return {"lead": (-p.kc * p.T0 / p.Tp, None), "lag": (-p.kc * (1.0 - p.T0 / p.Tp), p.Tp)}
    t = p.main_motor_lag  # differs from Tp: Scenario.check requires it for the MuJoCo plant in rotor actuation
    a = (p.T0 - p.Tp) / (t - p.Tp)
    b = (t - p.T0) / (t - p.Tp)
    g = p.kc * p.main_motor_gain
    return {"lead": (-g * b, t), "lag": (-g * a, p.Tp)}
