"""The plant interface that the simulation loop sees, and a fixed-step RK4.

Every plant (second-order, analytic, and the MuJoCo model of a later issue)
offers the same small surface, so the loop in :mod:`smpid_mujoco.engines.loop` never
asks which backend it drives:

- ``reset(initial)`` puts it at an :class:`InitialState`, time zero;
- ``step(u_tail, u_main, dt)`` advances by ``dt`` with both inputs held
  constant (zero-order hold), integrating with the plant's own physics step;
  it raises :class:`PlantFailure` when the plant cannot go on (MuJoCo's
  warnings, a math domain error) instead of returning a state it did not reach;
- ``disturb(yaw_moment, pitch_moment)`` sets external axis moments [N*m], added to the axis equations
  from the next ``step`` on until set again (zero at construction; smpid_mujoco/control/conditions.py);
- ``observe()`` returns ``(yaw, pitch, yaw_rate, pitch_rate)`` as floats;
- ``internal()`` returns the values named by ``internal_names``;
- ``describe()`` is what goes into a result's ``meta``.

Yaw comes first in every pair. ``u_tail`` drives yaw and ``u_main`` drives pitch, in the unit given by
``input_unit`` (the actuation's unit: N*m for ideal rotors, V for motors,
rad/s^2 for the paper's second-order plant). ``nominal_inertia`` maps a
controller's angular acceleration to an axis moment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

from ..schema import InitialState

__all__ = ["InitialState", "Plant", "PlantFailure", "rk4_step", "substeps"]


class PlantFailure(Exception):
    """The plant could not take the step it was asked for; the message says why (MuJoCo's own words)."""


class Plant(Protocol):
    name: str
    input_unit: str
    physics_step: float
    nominal_inertia_yaw: float
    nominal_inertia_pitch: float
    internal_names: tuple[str, ...]

    def reset(self, initial: InitialState) -> None: ...
    def step(self, u_tail: float, u_main: float, dt: float) -> None: ...
    def disturb(self, yaw_moment: float, pitch_moment: float) -> None: ...
    def observe(self) -> tuple[float, float, float, float]: ...
    def internal(self) -> tuple[float, ...]: ...
    def describe(self) -> dict: ...


def substeps(dt: float, physics_step: float) -> int:
    """How many physics steps make ``dt``; ``dt`` must be a whole multiple."""
    n = round(dt / physics_step)
    if n < 1 or abs(n * physics_step - dt) > 1e-9 * dt:
        raise ValueError(f"dt = {dt} is not a whole multiple of the physics step {physics_step}")
    return n


def rk4_step(f: Callable[[Sequence[float]], Sequence[float]], x: Sequence[float], h: float) -> list[float]:
    """One classical fourth-order Runge-Kutta step of x' = f(x)."""
    k1 = f(x)
    k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)])
    k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)])
    k4 = f([xi + h * ki for xi, ki in zip(x, k3)])
    h6 = h / 6.0
    return [xi + h6 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
