"""The standard nonlinear TRMS model, integrated by fixed-step RK4.

Equations (docs/trms-model.md, "The standard nonlinear model"),
state x = [psi, psi', phi, phi', tau1, tau2, MR] (pitch, yaw, rotors, cross-reaction):

    tau1' = (k1*u1 - T10*tau1)/T11,   tau2' = (k2*u2 - T20*tau2)/T21
    M1 = a1*tau1*|tau1| + b1*tau1,    M2 = a2*tau2*|tau2| + b2*tau2
    I1*psi'' = M1 - Mg*sin(psi) - B1_pitch*psi' - B2_pitch*sgn(psi') - Kgy*M1*phi'*cos(psi)
    Tp*MR'   = -MR + kc*tau1 + kc*T0*tau1'
    I2*phi'' = M2 - B1_yaw*phi' - B2_yaw*sgn(phi') - MR

Two actuation modes:

- ``rotor``: the inputs are the motor voltages u1 (u_main), u2 (u_tail) and the
  equations above hold as written. The +-u_max limit belongs to the actuation
  step (:mod:`smpid_mujoco.control.actuation`), which applies it before the plant.
- ``torque``: ideal rotors, as the paper's analysis assumes. The inputs are the
  axis moments M1, M2 [N*m], acting at once. The rotor values are those that
  give the commanded moments (inverse moment curves), so the gyroscopic and
  cross-reaction terms stay in the model. They are held with the input over a
  step (tau' = 0 within it) and jump at each new input; the lead term
  kc*T0*tau1' of the cross-reaction then contributes its impulse exactly:
  MR jumps by kc*T0/Tp * (change of tau1), the step response of
  kc*(T0*s + 1)/(Tp*s + 1).

Coulomb friction: ``sign`` is the model's sgn (sgn(0) = 0), ``smooth`` replaces
sgn(v) by tanh(v/v_s) (a smooth right-hand side, for comparisons with
high-order ODE solvers), ``none`` drops it.
"""

from __future__ import annotations

import functools
from dataclasses import asdict

from ..kernels import standard
from ..params import TRMSParams
from ..schema import ACTUATIONS, FRICTIONS, INPUT_UNITS
from .base import InitialState, substeps


def friction_law(kind: str, velocity_scale: float):
    """The function that stands for sgn(v) in the Coulomb friction terms: kernels.standard.coulomb."""
    if kind not in standard.FRICTION_CODES:
        raise ValueError(f"friction must be one of {FRICTIONS}, not {kind!r}")
    return functools.partial(standard.coulomb, standard.FRICTION_CODES[kind], velocity_scale)


class AnalyticPlant:
    """Standard nonlinear TRMS model (7 states), RK4 at ``physics_step``."""

    name = "analytic"
    internal_names = ("tail_rotor", "main_rotor", "cross_reaction")

    def __init__(
        self,
        params: TRMSParams,
        actuation: str,
        physics_step: float,
        friction: str = "sign",
        friction_velocity: float = 1e-3,
    ):
        if actuation not in ACTUATIONS:
            raise ValueError(f"actuation must be one of {ACTUATIONS}, not {actuation!r}")
        self.params = params
        self.actuation = actuation
        self.physics_step = physics_step
        self.friction = friction
        self.friction_velocity = friction_velocity
        self._sgn = friction_law(friction, friction_velocity)
        self._friction_code = standard.FRICTION_CODES[friction]
        self._P = tuple(float(getattr(params, k)) for k in standard.PARAMS)  # the kernel's parameters, in order
        self.pitch_stops = tuple(float(v) for v in params.pitch_range)  # the beam's mechanical range (bounds.stop)
        self._rotor_mode = actuation == "rotor"
        self.input_unit = INPUT_UNITS[actuation]
        self.nominal_inertia_yaw = params.I2
        self.nominal_inertia_pitch = params.I1
        self._u1 = 0.0
        self._u2 = 0.0
        self._d_yaw = self._d_pitch = 0.0  # external moments (disturb)
        self.reset(InitialState())

    def reset(self, initial: InitialState) -> None:
        self._x = [
            initial.pitch,
            initial.pitch_rate,
            initial.yaw,
            initial.yaw_rate,
            initial.main_rotor,
            initial.tail_rotor,
            initial.cross_reaction,
        ]

    def derivatives(self, x, u1: float, u2: float) -> tuple[float, ...]:
        """Right-hand side of the standard model at state x (kernels/standard.py, its state order).

        In ``torque`` mode the rotor values in x are held, so tau1' = tau2' = 0.
        """
        return standard.derivatives(
            self._P, self._rotor_mode, self._friction_code, self.friction_velocity, u1, u2, self._d_yaw,
            self._d_pitch, x,
        )  # fmt: skip

    def rotor_terms(self, tau1: float, tau2: float, mr: float, u1: float, u2: float) -> tuple[float, ...]:
        """M1, M2, tau1', tau2', MR': the rotors, motors and cross-reaction (shared with the rigid plant)."""
        return standard.rotor_terms(self._P, self._rotor_mode, u1, u2, tau1, tau2, mr)

    def step(self, u_tail: float, u_main: float, dt: float) -> None:
        x = self._x
        if self._rotor_mode:
            self._u1, self._u2 = u_main, u_tail
        else:  # the rotors give the moments at once; MR takes the lead term's impulse
            x = standard.torque_inputs(self._P, u_main, u_tail, x)
        self._x = list(self._integrate(x, substeps(dt, self.physics_step)))

    def _integrate(self, x, n: int):
        """n RK4 steps of the model with the inputs held (kernels/standard.py's step)."""
        P, rotor, friction, vs = self._P, self._rotor_mode, self._friction_code, self.friction_velocity
        u1, u2, d_yaw, d_pitch, h = self._u1, self._u2, self._d_yaw, self._d_pitch, self.physics_step
        low, high = self.pitch_stops
        return standard.advance(P, rotor, friction, vs, u1, u2, d_yaw, d_pitch, tuple(x), h, n, low, high)[0]

    def disturb(self, yaw_moment: float, pitch_moment: float) -> None:
        self._d_yaw, self._d_pitch = yaw_moment, pitch_moment

    def observe(self) -> tuple[float, float, float, float]:
        x = self._x
        return x[2], x[0], x[3], x[1]

    def internal(self) -> tuple[float, ...]:
        x = self._x
        return x[5], x[4], x[6]

    @property
    def state(self) -> tuple[float, ...]:
        """[psi, psi', phi, phi', tau1, tau2, MR], the order of the equations."""
        return tuple(self._x)

    def describe(self) -> dict:
        return {
            "plant": self.name,
            "actuation": self.actuation,
            "integrator": "RK4",
            "physics_step": self.physics_step,
            "input_unit": self.input_unit,
            "friction": self.friction,
            "friction_velocity": self.friction_velocity,
            "params": asdict(self.params),
        }
