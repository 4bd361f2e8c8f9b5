"""LQI: the linear-quadratic regulator with integral action on both axes, the cross-coupling included.

Source: the LQ servo with integral action (Anderson & Moore, Optimal Control: Linear Quadratic Methods,
1990, ch. 4; Franklin, Powell & Workman, Digital Control of Dynamic Systems, 1998, 9.5), the gains from
python-control's ``dlqr`` on the believed model linearised at the reference's set-point, discretised at the
control period (control/linear.py: the design model, Bryson's weights, the unmeasured states' prediction):

    u[n] = u0 - K [x[n] - x_ref[n]; z[n]],   z[n+1] = z[n] + (y[n] - r[n])      (the two angles)

with u the motor voltages (it models the actuator itself: ``commands = "voltage"``, rotor actuation), held
to the motors' limits; each integrator waits while its motor saturates (yaw's the tail, pitch's the main).
Because both axes and the rotors are one state vector, the cross-reaction of the main rotor on yaw and the
tail's on pitch are in K. Written as plain functions (a KernelController: the design is made once, in
``constants``; each sample is the sums below), so it runs serially and compiled as lanes with the same
numbers. MPC (control/mpc.py) keeps the design and this prediction, and solves a QP for the move.
"""

from __future__ import annotations

import numpy as np

from .interface import KernelController
from .linear import LinearDesign, LinearOptions

NX = 7  # the largest design state (the standard model's; an identified model's has 6)
NI = 3  # the largest number of internal (unmeasured, predicted) states: the standard model's rotors and MR
# the row of constants: u0, the limits, where the measured yaw, pitch and their rates sit in the design state,
# where the internal states sit (-1: none), the trim x0, K (2 x (NX + 2)), the internal rows of A (NI x NX)
# and of B (NI x 2), the control period; zeros pad the smaller models' parts
U0, LIMITS, MEASURED, INTERNAL, X0 = 0, 2, 4, 8, 8 + NI
GAIN = X0 + NX
A_INT = GAIN + 2 * (NX + 2)
B_INT = A_INT + NI * NX
DT = B_INT + NI * 2
N_CONSTANTS = DT + 1


def constants_of(design: LinearDesign) -> tuple[float, ...]:
    """The design (control/linear.py) as the row the kernel functions read (the layout above)."""
    n = design.A.shape[0]
    internal = list(design.internal) + [-1] * (NI - len(design.internal))
    K = np.zeros((2, NX + 2))
    K[:, :n], K[:, NX:] = design.K[:, :n], design.K[:, n:]
    A_int, B_int, x0 = np.zeros((NI, NX)), np.zeros((NI, 2)), np.zeros(NX)
    for k, j in enumerate(design.internal):
        A_int[k, :n], B_int[k] = design.A[j], design.B[j]
    x0[:n] = design.x0
    row = (*design.u0, *design.limits, *design.measured, *internal, *x0, *K.ravel(), *A_int.ravel(), *B_int.ravel(),
           design.dt)  # fmt: skip
    assert len(row) == N_CONSTANTS
    return tuple(float(v) for v in row)


def deviation(c, x, y, r):
    """The deviations this sample's feedback acts on: the measured (yaw, pitch, yaw rate, pitch rate) less
    the reference's, and each internal state's prediction less the trim's (0 where the model has none)."""
    measured = (y[0] - r[0], y[1] - r[3], y[2] - r[1], y[3] - r[4])
    internal = (x[0] - c[X0 + max(int(c[INTERNAL]), 0)], x[1] - c[X0 + max(int(c[INTERNAL + 1]), 0)],
                x[2] - c[X0 + max(int(c[INTERNAL + 2]), 0)])  # fmt: skip
    return measured, internal


def feedback(c, row, measured, internal, z0, z1):
    """-K[row] xi: row 0 the tail's, 1 the main's voltage deviation from the trim."""
    g = GAIN + row * (NX + 2)
    v = -c[g + NX] * z0 - c[g + NX + 1] * z1
    for k in range(4):
        v -= c[g + int(c[MEASURED + k])] * measured[k]
    for k in range(NI):
        if c[INTERNAL + k] >= 0.0:
            v -= c[g + int(c[INTERNAL + k])] * internal[k]
    return v


def predicted(c, k, measured, internal, du_tail, du_main):
    """Internal state k at the next sample: x0 + (A dx + B du) on its row (control/linear.py's prediction;
    0 where the model has no k-th internal state)."""
    j = int(c[INTERNAL + k])
    if j < 0:
        return 0.0
    a = A_INT + k * NX
    v = c[X0 + j] + c[B_INT + 2 * k] * du_tail + c[B_INT + 2 * k + 1] * du_main
    for m in range(4):
        v += c[a + int(c[MEASURED + m])] * measured[m]
    for m in range(NI):
        if c[INTERNAL + m] >= 0.0:
            v += c[a + int(c[INTERNAL + m])] * internal[m]
    return v


def step(c, x, y, r):
    """The LQI's voltages at this sample and its state after them (the class's output)."""
    measured, internal = deviation(c, x, y, r)
    u_tail = c[U0] + feedback(c, 0, measured, internal, x[3], x[4])
    u_main = c[U0 + 1] + feedback(c, 1, measured, internal, x[3], x[4])
    return move_to(c, x, y, r, measured, internal, u_tail, u_main)


def move_to(c, x, y, r, measured, internal, u_tail, u_main):
    """Voltages u held to the motors' limits, and the state after them: the internal states predicted
    with the voltages applied, the integrators as they are, this sample's angle errors (what update sums)."""
    u_tail = min(max(u_tail, -c[LIMITS]), c[LIMITS])
    u_main = min(max(u_main, -c[LIMITS + 1]), c[LIMITS + 1])
    du_tail, du_main = u_tail - c[U0], u_main - c[U0 + 1]
    i0 = predicted(c, 0, measured, internal, du_tail, du_main)
    i1 = predicted(c, 1, measured, internal, du_tail, du_main)
    i2 = predicted(c, 2, measured, internal, du_tail, du_main)
    return u_tail, u_main, (i0, i1, i2, x[3], x[4], y[0] - r[0], y[1] - r[3])


class LQI(KernelController):
    """The LQ servo of the module docstring. State: the internal states' predictions (3, 0 where the model
    has fewer), the integrators z (2), this sample's angle errors (2, what ``update`` sums)."""

    Options = LinearOptions
    commands = "voltage"
    signals = (("E_yaw", "rad*s"), ("E_pitch", "rad*s"))
    # Bryson's four largest acceptable values (control/linear.py), each over two decades about its default
    tuning = {"controller.options.angle": (0.005, 0.5), "controller.options.rate": (0.1, 10.0),
              "controller.options.integral": (0.005, 0.5), "controller.options.voltage": (0.1, 10.0)}  # fmt: skip

    @staticmethod
    def constants(options, context):
        return constants_of(LinearDesign(options, context))

    @staticmethod
    def initial(c):
        i0 = c[X0 + int(c[INTERNAL])] if c[INTERNAL] >= 0.0 else 0.0
        i1 = c[X0 + int(c[INTERNAL + 1])] if c[INTERNAL + 1] >= 0.0 else 0.0
        i2 = c[X0 + int(c[INTERNAL + 2])] if c[INTERNAL + 2] >= 0.0 else 0.0
        return (i0, i1, i2, 0.0, 0.0, 0.0, 0.0)  # the internal states at the trim, z = 0

    @staticmethod
    def output(c, x, t, y, r, d):
        return step(c, x, y, r)

    @staticmethod
    def update(c, x, saturated_tail, saturated_main):
        # conditional integration per channel: yaw's integrator waits while the tail saturates, pitch's the main
        z0 = x[3] if saturated_tail else x[3] + x[5]
        z1 = x[4] if saturated_main else x[4] + x[6]
        return (x[0], x[1], x[2], z0, z1, x[5], x[6])

    @staticmethod
    def traces(c, x):
        return (-c[DT] * x[3], -c[DT] * x[4])  # E = int (r - y) dt, as the law's
