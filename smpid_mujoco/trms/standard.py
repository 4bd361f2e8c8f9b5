"""The standard nonlinear TRMS model (docs/trms-model.md) as a :class:`~.base.Model`.

Its equations are kernels/standard.py (the one definition, which the analytic plant and
the lanes run too); here they are seen through the model interface: state
[psi, psi', phi, phi', tau1, tau2, MR], voltage inputs, and the rest state at a
pitch with held voltages, tau = (k/T0) u and MR = kc tau1 settled.
"""

from __future__ import annotations

from ..kernels import standard
from ..params import TRMSParams
from .base import Model


def _derivatives(p: TRMSParams):
    P = tuple(float(getattr(p, k)) for k in standard.PARAMS)
    none = standard.FRICTION_CODES["none"]  # Coulomb friction has no slope at rest
    return lambda x, u_tail, u_main: standard.derivatives(P, True, none, 1e-3, u_main, u_tail, 0.0, 0.0, x)


def _rest_state(p: TRMSParams, pitch: float, u_tail: float, u_main: float) -> list[float]:
    tau1, tau2 = p.main_motor_gain * u_main, p.tail_motor_gain * u_tail
    return [pitch, 0.0, 0.0, 0.0, tau1, tau2, p.kc * tau1]


STANDARD = Model(
    name="standard",
    citation="the standard nonlinear model of the TRMS literature and the manufacturer's manual (docs/trms-model.md)",
    params_class=TRMSParams,
    derivatives=_derivatives,
    rest_state=_rest_state,
    index={"pitch": 0, "pitch_rate": 1, "yaw": 2, "yaw_rate": 3},
    inertias=lambda p, pitch: (p.I2, p.I1),
    voltage_limits=lambda p: (p.u_max, p.u_max),
    uncertain=("I1", "I2", "k1", "k2", "B1_pitch", "B1_yaw", "B2_pitch", "B2_yaw", "Mg", "kc"),  # fmt: skip
)

MODEL = STANDARD  # (trms.NAMES: the registry reads each module's MODEL)
