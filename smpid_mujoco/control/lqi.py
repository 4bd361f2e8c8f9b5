"""LQI: the linear-quadratic regulator with integral action on both axes, the cross-coupling included.

Source: the LQ servo with integral action (Anderson & Moore, Optimal Control: Linear Quadratic Methods,
1990, ch. 4; Franklin, Powell & Workman, Digital Control of Dynamic Systems, 1998, 9.5), the gains from
python-control's ``dlqr`` on the believed model linearised at the reference's set-point, discretised at the
control period (control/linear.py: the design model, Bryson's weights, the unmeasured states' prediction):

    u[n] = u0 - K [x[n] - x_ref[n]; z[n]],   z[n+1] = z[n] + (y[n] - r[n])      (the two angles)

with u the motor voltages (it models the actuator itself: ``commands = "voltage"``, rotor actuation), held
to the motors' limits; each integrator waits while its motor saturates (yaw's the tail, pitch's the main).
Because both axes and the rotors are one state vector, the cross-reaction of the main rotor on yaw and the
tail's on pitch are in K. Runs serially (an ordinary class: the lanes say so in one line).
"""

from __future__ import annotations

import numpy as np

from .interface import Controller
from .linear import LinearDesign, LinearOptions


class LQI(Controller):
    """The LQ servo of the module docstring."""

    Options = LinearOptions
    commands = "voltage"
    signals = (("E_yaw", "rad*s"), ("E_pitch", "rad*s"))
    # Bryson's four largest acceptable values (control/linear.py), each over two decades about its default
    tuning = {"controller.options.angle": (0.005, 0.5), "controller.options.rate": (0.1, 10.0),
              "controller.options.integral": (0.005, 0.5), "controller.options.voltage": (0.1, 10.0)}  # fmt: skip

    def __init__(self, options, context):
        super().__init__(options, context)
        self.design = LinearDesign(options, context)
        self.reset()

    def reset(self) -> None:
        d = self.design
        self.internal = d.x0[d.internal].copy()
        self.z = np.zeros(2)
        self.error = np.zeros(2)

    def move(self, xi: np.ndarray) -> np.ndarray:
        """The voltages' deviation from the trim at augmented state xi: the LQR's -K xi."""
        return -self.design.K @ xi

    def output(self, t, y, r, d):
        g = self.design
        dx = g.deviation(self.internal, y, r)
        u = g.clip(g.u0 + self.move(np.concatenate([dx, self.z])))  # (clip: the motors' limits)
        self.internal = g.predict(dx, u)
        self.error = np.array((y[0] - r[0], y[1] - r[3]))
        return float(u[0]), float(u[1])

    def update(self, saturated_tail, saturated_main):
        # conditional integration per channel: yaw's integrator waits while the tail saturates, pitch's the main
        self.z = self.z + self.error * np.array((not saturated_tail, not saturated_main), dtype=float)

    def traces(self):
        dt = self.design.dt
        return (-dt * float(self.z[0]), -dt * float(self.z[1]))  # E = int (r - y) dt, as the law's
