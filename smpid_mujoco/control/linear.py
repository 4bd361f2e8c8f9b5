"""What LQI and linear MPC share: the believed model linearised at the reference's set-point, augmented
with the angles' integrators, the quadratic weights, and the prediction of the states no sensor measures.

The design model (linearization.linearize of [controller.model], never the plant's [params]) is the
discretised x[n+1] = A x[n] + B u[n] in deviations from the trim that holds the beam at the reference's
set-points at t = 0 (a periodic waveform's centre), with u the motor voltages; python-control's integral action appends
z[n+1] = z[n] + (y[n] - r[n]) for the two angles (control.dlqr(..., integral_action=C)). The weights follow
Bryson's rule (Bryson & Ho 1975, 5.2): each state's weight is one over the square of its largest acceptable
value, each input's one over its largest acceptable deviation from the trim. The motors' and rotors'
states, which the lab's TRMS does not measure, are predicted by the same linear model from the voltages
applied (control/lqi.py: they are driven by the voltages alone and are stable, so the prediction does not drift); the
angles and rates are the measured ones. A set-point away from the design's is tracked through the
integrators (the gains are those of the design point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import setting
from ..errors import InputError


@dataclass(frozen=True)
class LinearOptions:
    """Bryson's rule for LQI and MPC: the largest acceptable value of each weighted quantity."""

    angle: float = setting(0.05, "rad", "largest acceptable angle error (weight 1/angle^2)", gt=0.0, le=10.0)
    rate: float = setting(1.0, "rad/s", "largest acceptable rate error (weight 1/rate^2)", gt=0.0, le=1e3)
    integral: float = setting(
        0.05, "rad*s", "largest acceptable integral of an angle error (weight 1/integral^2)", gt=0.0, le=1e3
    )
    voltage: float = setting(
        1.0, "V", "largest acceptable voltage deviation from the trim (weight 1/voltage^2)", gt=0.0, le=100.0
    )


def design_point(axis) -> float:
    """Where an axis's design is made: its set-point at t = 0, or a periodic waveform's centre."""
    return axis.offset if axis.waveform in ("sine", "square", "triangle") else axis.setpoint


class LinearDesign:
    """The augmented design model, its weights and its LQR (module docstring)."""

    def __init__(self, options: LinearOptions, context):
        import control

        from ..linearization import OUTPUTS, linearize

        belief, ref = context.controller.model, context.reference
        yaw, pitch = design_point(ref.yaw), design_point(ref.pitch)
        lin = linearize(belief.name, belief.params, pitch=pitch, yaw=yaw, dt=context.dt)
        self.lin, self.dt = lin, context.dt
        d = lin.discrete
        self.A, self.B = np.asarray(d.A), np.asarray(d.B)
        n = self.A.shape[0]
        index = [lin.states.index(name) for name in OUTPUTS]  # yaw, pitch, yaw_rate, pitch_rate
        self.measured = index
        self.internal = [i for i in range(n) if i not in index]
        self.x0, self.u0 = np.array(lin.x0), np.array(lin.u0)
        self.C_int = np.zeros((2, n))
        self.C_int[0, index[0]] = self.C_int[1, index[1]] = 1.0
        o = options
        q = np.zeros(n)
        q[index[0]] = q[index[1]] = 1.0 / o.angle**2
        q[index[2]] = q[index[3]] = 1.0 / o.rate**2
        z = o.integral / self.dt  # z sums the error once per sample: E = dt z
        self.Q = np.diag(np.concatenate([q, [1.0 / z**2, 1.0 / z**2]]))
        self.R = np.eye(2) / o.voltage**2
        try:
            self.K, self.S, self.E = control.dlqr(d, self.Q, self.R, integral_action=self.C_int)
        except (np.linalg.LinAlgError, ValueError) as exc:  # e.g. a model whose rotors have no thrust gain at rest
            raise InputError(
                "controller.kind",
                f"= {context.controller.kind}: no LQR at the design point (yaw {yaw:g}, pitch {pitch:g} rad) of "
                f"the {belief.name} model: {exc}",
            ) from None
        self.Aa = np.block([[self.A, np.zeros((n, 2))], [self.C_int, np.eye(2)]])
        self.Ba = np.vstack([self.B, np.zeros((2, 2))])
        self.limits = np.array(context.limits)  # (|u_tail|, |u_main|)
