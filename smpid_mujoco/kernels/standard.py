"""The standard TRMS model's right-hand side (docs/trms-model.md; Feedback Instruments 33-220 manual):
state x = [psi, psi', phi, phi', tau1, tau2, MR] (pitch, its rate, yaw, its rate, the rotors, the
cross-reaction), inputs u1 (main), u2 (tail):

    M1 = a1 tau1 |tau1| + b1 tau1,  M2 = a2 tau2 |tau2| + b2 tau2          (kernels/rotor.py)
    tau1' = (k1 u1 - T10 tau1) / T11,  tau2' = (k2 u2 - T20 tau2) / T21    (rotor actuation; 0 in torque)
    MR' = (-MR + kc tau1 + kc T0 tau1') / Tp                               the lead-lag cross-reaction
    I1 psi'' = M1 - Mg sin psi - B1p psi' - B2p sgn(psi') - Kgy M1 phi' cos psi + d_pitch
    I2 phi'' = M2 - B1y phi' - B2y sgn(phi') - MR + d_yaw

sgn is the Coulomb friction law: ``friction`` 0 sgn(v) (sgn(0) = 0), 1 tanh(v / vs), 2 none. The 21
parameters arrive as one tuple in PARAMS order (numba keeps a tuple's values in registers).
"""

from __future__ import annotations

import math

from .bounds import stop
from .rotor import inverse_moment_curve, moment_curve

PARAMS = ("I1", "I2", "a1", "b1", "a2", "b2", "Mg", "B1_pitch", "B2_pitch", "B1_yaw", "B2_yaw", "Kgy",
          "k1", "T11", "T10", "k2", "T21", "T20", "kc", "T0", "Tp")  # fmt: skip
FRICTION_CODES = {"sign": 0, "smooth": 1, "none": 2}


def rotor_terms(P, rotor, u1, u2, r1, r2, cr):
    """M1, M2, tau1', tau2', MR': the rotors, the motors (rotor actuation only) and the cross-reaction."""
    I1, I2, a1, b1, a2, b2, Mg, B1p, B2p, B1y, B2y, kg, k1, T11, T10, k2, T21, T20, kc, T0, Tp = P
    m1 = moment_curve(r1, a1, b1)
    m2 = moment_curve(r2, a2, b2)
    if rotor:
        dr1 = (k1 * u1 - T10 * r1) / T11
        dr2 = (k2 * u2 - T20 * r2) / T21
    else:
        dr1 = dr2 = 0.0
    return m1, m2, dr1, dr2, (-cr + kc * r1 + kc * T0 * dr1) / Tp


def coulomb(friction, vs, v):
    """What stands for sgn(v) in the Coulomb terms (module docstring)."""
    if friction == 0:
        return 0.0 if v == 0.0 else math.copysign(1.0, v)
    if friction == 1:
        return math.tanh(v / vs)
    return 0.0


def gravity_moment(Mg, q):
    """The gravity moment on the beam at pitch q [N*m], Mg sin q (the module docstring's pitch equation):
    the one copy the pitch equation and the gravity feed-forward (kernels.actuation) call."""
    return Mg * math.sin(q)


def derivatives(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x):
    """The 7 rates of x = (psi, psi', phi, phi', tau1, tau2, MR); P the parameters in PARAMS order."""
    q, dq, w, dw, r1, r2, cr = x
    I1, I2, a1, b1, a2, b2, Mg, B1p, B2p, B1y, B2y, kg, k1, T11, T10, k2, T21, T20, kc, T0, Tp = P
    m1, m2, dr1, dr2, dcr = rotor_terms(P, rotor, u1, u2, r1, r2, cr)
    fq = coulomb(friction, vs, dq)
    ddq = (m1 - gravity_moment(Mg, q) - B1p * dq - B2p * fq - kg * m1 * dw * math.cos(q) + d_pitch) / I1
    ddw = (m2 - B1y * dw - B2y * coulomb(friction, vs, dw) - cr + d_yaw) / I2
    return dq, ddq, dw, ddw, dr1, dr2, dcr


def rk4(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x, h):
    """One classical fourth-order Runge-Kutta step of the model, inputs held: (x one step on, failed).

    ``failed``: a stage's pitch reached the sine infinite. CPython's math.sin raises there (the serial
    plant fails with a math domain error, before ``failed`` could be returned); compiled, sin(inf) is a NaN
    and the flag says what the serial plant would have raised."""
    half = 0.5 * h
    a = derivatives(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x)
    x2 = (x[0] + half * a[0], x[1] + half * a[1], x[2] + half * a[2], x[3] + half * a[3], x[4] + half * a[4],
          x[5] + half * a[5], x[6] + half * a[6])  # fmt: skip
    b = derivatives(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x2)
    x3 = (x[0] + half * b[0], x[1] + half * b[1], x[2] + half * b[2], x[3] + half * b[3], x[4] + half * b[4],
          x[5] + half * b[5], x[6] + half * b[6])  # fmt: skip
    c = derivatives(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x3)
    x4 = (x[0] + h * c[0], x[1] + h * c[1], x[2] + h * c[2], x[3] + h * c[3], x[4] + h * c[4], x[5] + h * c[5],
          x[6] + h * c[6])  # fmt: skip
    d = derivatives(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x4)
    failed = math.isinf(x[0]) or math.isinf(x2[0]) or math.isinf(x3[0]) or math.isinf(x4[0])
    h6 = h / 6.0
    return (
        x[0] + h6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]),
        x[1] + h6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]),
        x[2] + h6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2]),
        x[3] + h6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3]),
        x[4] + h6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4]),
        x[5] + h6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5]),
        x[6] + h6 * (a[6] + 2.0 * b[6] + 2.0 * c[6] + d[6]),
    ), failed


def advance(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x, h, n, low, high):
    """The plant over one control period: ``n`` RK4 steps of ``h`` with the inputs held, the beam stopped at
    its mechanical pitch stops [low, high] after each (kernels.bounds.stop): (x, failed). The analytic
    plant, the lanes and the vector environment advance through this."""
    failed = False
    for _ in range(n):
        x, failed_now = rk4(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, x, h)
        failed = failed or failed_now
        if not low <= x[0] <= high:  # the beam at a stop
            q, dq = stop(x[0], x[1], low, high)
            x = (q, dq, x[2], x[3], x[4], x[5], x[6])
    return x, failed


def torque_inputs(P, m_main, m_tail, x):
    """Torque actuation's inputs: the rotor values that give the commanded moments (the inverse moment
    curves), held over the step, and MR's jump by kc T0/Tp times tau1's (the lead term's impulse): x with
    tau1, tau2 and MR replaced."""
    I1, I2, a1, b1, a2, b2, Mg, B1p, B2p, B1y, B2y, kg, k1, T11, T10, k2, T21, T20, kc, T0, Tp = P
    tau1 = inverse_moment_curve(m_main, a1, b1)
    return x[0], x[1], x[2], x[3], tau1, inverse_moment_curve(m_tail, a2, b2), x[6] + kc * T0 / Tp * (tau1 - x[4])
