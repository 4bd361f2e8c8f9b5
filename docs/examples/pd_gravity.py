"""A PD with gravity compensation on both axes, as plain functions: docs/controllers.md's example."""

from dataclasses import dataclass

from smpid_mujoco.config import setting
from smpid_mujoco.control.interface import KernelController


@dataclass(frozen=True)
class Options:
    bandwidth: float = setting(2.0, "rad/s", "each axis's closed-loop natural frequency", gt=0.0, le=100.0)
    damping: float = setting(1.0, "1", "each axis's closed-loop damping ratio", gt=0.0, le=10.0)


class PDGravity(KernelController):
    """v = r'' + kd (r' - y') + kp (r - y) per axis (kp = w^2, kd = 2 zeta w), pitch + gravity at the set-point."""

    Options = Options
    signals = (("gravity_term", "rad/s^2"),)
    tuning = {"controller.options.bandwidth": (0.2, 10.0), "controller.options.damping": (0.2, 3.0)}  # for bench

    @staticmethod
    def constants(options, context):
        w, g = options.bandwidth, context.gravity(context.reference.pitch.setpoint) / context.inertias[1]
        return (w * w, 2.0 * options.damping * w, g)

    @staticmethod
    def initial(c):  # the state: the gravity term it adds (constant here)
        return (c[2],)

    @staticmethod
    def output(c, x, t, y, r, d):
        kp, kd, g = c
        v_yaw = r[2] + kd * (r[1] - y[2]) + kp * (r[0] - y[0])
        v_pitch = r[5] + kd * (r[4] - y[3]) + kp * (r[3] - y[1]) + g
        return v_yaw, v_pitch, x

    @staticmethod
    def traces(c, x):
        return x
