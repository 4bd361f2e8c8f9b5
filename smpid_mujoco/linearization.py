"""A TRMS model linearised at an operating point, as python-control's ``StateSpace`` (the ``control`` extra).

    from smpid_mujoco import linearize
    lin = linearize("paper-rotor", pitch=0.2)          # the scenario's believed model, trimmed at 0.2 rad
    lin.continuous, lin.discrete                        # control.StateSpace: x' = A x + B u, and at dt (ZOH)

The operating point is a trim: the beam held still at the given angles, every internal state (motors, rotors,
the cross-reaction's lag) settled, and the voltages (u_tail, u_main) that hold it — every derivative zero
(:func:`trim`: Newton's method with the exact Jacobian). The Jacobians A = df/dx and B = df/du are of the
model's own right-hand side (trms.Model.derivatives: the kernels the plants integrate), computed exactly by
forward-mode automatic differentiation through those kernels (kernels/dual.py) — tests hold them to central
differences and the pitch frequency and damping of ``smpid-mujoco models``.

States in the model's own order, named (yaw, yaw_rate, pitch, pitch_rate; the rotors by their internal
names; the others x<i>); inputs (u_tail, u_main) [V]; outputs (yaw, pitch, yaw_rate, pitch_rate), the
deviations from the trim. Pitch is the angle above horizontal, as the models' states hold it (the
runs report it from rest: lin.rest is the difference).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .kernels.dual import Dual, differentiable

OUTPUTS = ("yaw", "pitch", "yaw_rate", "pitch_rate")
INPUTS = ("u_tail", "u_main")


@dataclass(frozen=True)
class Linearization:
    """The model linearised at its trim (module docstring)."""

    model: str
    x0: tuple[float, ...]  # the trim state, the model's own order
    u0: tuple[float, float]  # (u_tail, u_main) that hold it [V]
    states: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float
    rest: float  # the model's rest pitch above horizontal [rad] (pitch in the runs = state - rest)

    @property
    def continuous(self):
        """python-control's StateSpace x' = A x + B u, y = C x (deviations from the trim)."""
        import control

        return control.ss(self.A, self.B, self.C, np.zeros((len(OUTPUTS), 2)), states=list(self.states),
                          inputs=list(INPUTS), outputs=list(OUTPUTS), name=f"{self.model} linearised")  # fmt: skip

    @property
    def discrete(self):
        """The continuous system discretised at the control period with a zero-order hold on u."""
        return self.continuous.sample(self.dt, method="zoh")


def _state_names(model) -> tuple[str, ...]:
    names = [f"x{i}" for i in range(len(model.rest_state(_params_of(model), 0.0, 0.0, 0.0)))]
    for name, i in model.index.items():
        names[i] = name
    for name, i in model.rotors:
        names[i] = name
    return tuple(names)


def _params_of(model):
    return model.params_class()


def jacobians(model, params, x0, u0) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of ``model``'s right-hand side at (x0, u0), exact to rounding (forward-mode AD, one direction
    per state and input)."""
    f = differentiable(model.derivatives(params))
    n = len(x0)
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    for j in range(n + 2):
        x = [Dual(v, 1.0 if j == i else 0.0) for i, v in enumerate(x0)]
        u = [Dual(u0[0], 1.0 if j == n else 0.0), Dual(u0[1], 1.0 if j == n + 1 else 0.0)]
        dx = f(x, u[0], u[1])
        column = [d.b if isinstance(d, Dual) else 0.0 for d in dx]
        if j < n:
            A[:, j] = column
        else:
            B[:, j - n] = column
    return A, B


def trim(model, params, pitch: float, yaw: float) -> tuple[list[float], tuple[float, float]]:
    """The state and voltages that hold the beam still at (yaw, pitch above horizontal): every derivative
    zero. Newton's method on the internal states and both voltages with the exact Jacobian, from the
    model's rest state with the voltages that hold it at yaw 0 (trms.base.hold_voltages)."""
    from .trms.base import hold_voltages

    start = hold_voltages(model, params, pitch) or (0.0, 0.0)
    x = list(model.rest_state(params, pitch, *start))
    x[model.index["yaw"]] = yaw
    u = list(start)
    n = len(x)
    rates = {model.index["yaw"], model.index["pitch"]}  # their derivatives are the rates: zero already
    free = [i for i in range(n) if i not in {model.index[k] for k in OUTPUTS}]  # the internal states
    rows = [i for i in range(n) if i not in rates]
    f = model.derivatives(params)
    for _ in range(50):
        residual = np.array(f(x, *u))[rows]
        if np.max(np.abs(residual)) < 1e-13:
            break
        A, B = jacobians(model, params, x, u)
        J = np.hstack([A[np.ix_(rows, free)], B[rows]])
        step = np.linalg.solve(J, -residual)
        for k, i in enumerate(free):
            x[i] += step[k]
        u[0] += step[-2]
        u[1] += step[-1]
    else:
        raise ArithmeticError("no trim found")
    return x, (float(u[0]), float(u[1]))


def linearize(source="standard", params=None, *, pitch: float | None = None, yaw: float | None = None,
              dt: float | None = None, belief: bool = True) -> Linearization:  # fmt: skip
    """``source``'s model linearised at the trim of the given angles (module docstring).

    ``source``: a TRMS model's name (standard, rotondo2013, tastemirov2017; ``params`` its parameter set,
    else its published one), or a scenario (a name, a file or a Scenario) whose [controller.model] it takes
    (``belief=False``: its plant's model and [params]). ``pitch``: above the model's rest [rad], as a
    run's pitch, and ``yaw`` (default: the scenario's set-points, else 0; the rotondo2013 model's yaw cable
    has a kink at yaw 0, where the derivative is its positive side's); ``dt``: the period of ``.discrete``
    (default: the scenario's control period, else 1 ms). InputError where the motors cannot hold it."""
    from .trms import MODELS

    scenario = None
    if not (isinstance(source, str) and source in MODELS):
        from .scenarios import load
        from .schema import Scenario

        scenario = source if isinstance(source, Scenario) else load(source)
        name = scenario.controller.model.name if belief else scenario.plant.model
        params = scenario.controller.model.params if belief else scenario.params
        if pitch is None:
            pitch = scenario.reference.pitch.setpoint
        if yaw is None:
            yaw = scenario.reference.yaw.setpoint
        if dt is None:
            dt = scenario.run.control_period
    else:
        name = source
    model = MODELS[name]
    params = model.params_class() if params is None else params
    if not isinstance(params, model.params_class):
        raise InputError("params", f"must be a {model.params_class.__name__} for the {name} model")
    rest = model.rest_pitch(params) if model.rest_pitch is not None else 0.0
    above = rest + (0.0 if pitch is None else float(pitch))  # the state's pitch: above horizontal
    x0, held = trim(model, params, above, 0.0 if yaw is None else float(yaw))
    tail_limit, main_limit = model.voltage_limits(params)
    if not (abs(held[0]) <= tail_limit and abs(held[1]) <= main_limit):
        raise InputError("pitch", f"= {pitch:g} rad: the {name} model's motors cannot hold the beam there")
    A, B = jacobians(model, params, x0, held)
    C = np.zeros((len(OUTPUTS), len(x0)))
    for k, out in enumerate(OUTPUTS):
        C[k, model.index[out]] = 1.0
    return Linearization(name, tuple(x0), (float(held[0]), float(held[1])), _state_names(model), A, B, C,
                         1e-3 if dt is None else float(dt), rest)  # fmt: skip
