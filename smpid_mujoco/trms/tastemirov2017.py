"""Tastemirov, Lecchini-Visintini & Morales-Viviescas (2017): the Euler-Lagrange TRMS with DC-motor electrics.

Source: A. Tastemirov, A. Lecchini-Visintini, R. M. Morales-Viviescas, "Complete dynamic model of the Twin
Rotor MIMO System (TRMS) with experimental validation", Control Engineering Practice 66, 2017. Constants:
the public implementation oelisei/TRMS, ``Model/load_TRMS_Model_Parameters.m``; equations: its Simulink
library ``Model/lib_Lagrangian_Model_Nonlinear.slx`` (the same block diagram as the text file
``Model/old/lib_Lagrangian_Model_Nonlinear_R2012a.mdl``, reduced to the formulas below by reading its
blocks and lines; the paper itself was not at hand here).

State x = [psi, psi', phi, phi', w_m, w_t] — pitch (above horizontal), its rate, yaw, its rate, main and
tail rotor speeds [rad/s]. Inputs U_m (main), U_t (tail) [V]; motor currents
I_m = (k_um U_m - k_vm w_m)/R_m, I_t = (k_ut U_t - k_vt w_t)/R_t. With J(psi) = I_phi + (I_c - I_m1) cos^2 psi
and H(psi) = H_y sin psi + H_z cos psi (the inertia coupling of the two axes):

    T_m = -C_rm w_m|w_m| + I_m1 psi' phi' sin psi - f_vm w_m + k_tm I_m
    Q_phi = -C_c (phi - phi_0) + C_tt l_t w_t|w_t| cos psi + I_c psi' phi' sin 2psi + I_m1 psi' w_m sin psi
            + psi'^2 (H_y cos psi - H_z sin psi) - f_vphi phi' - f_cphi tanh(20 phi')
            - (T_m + C_rm w_m|w_m|) cos psi
    Q_psi = C_tm l_m w_m|w_m| - G_y cos psi + G_z sin psi - I_c phi'^2 sin(2 psi)/2 - I_m1 phi' w_m sin psi
            - f_vpsi psi' + f_vt w_t - f_cpsi tanh(20 psi') - k_tt I_t
    psi'' = (Q_psi + H Q_phi / J) / (I_psi - I_t1 - H^2 / J)
    phi'' = (Q_phi + H psi'') / J
    w_m'  = (T_m - I_m1 phi'' cos psi) / I_m1
    w_t'  = (-C_rt w_t|w_t| - I_t1 psi'' - f_vt w_t + k_tt I_t) / I_t1

The yaw row's -(T_m + C_rm w_m|w_m|) cos psi is the implementation's (its yaw sum has the drag term once more
than T_m carries): the main motor's shaft torque k_tm I_m - f_vm w_m, and the gyroscopic part of T_m, react on
the beam, while the air's drag on the rotor does not — the drag is external, as for the tail rotor, whose
C_rt term reaches neither axis.

**What differs from the implementation**: (1) its pitch denominator is I_psi - I_t1 - H/J, a kg m^2 minus a
pure number. Eliminating phi'' from the two axis equations — its own yaw equation, J phi'' - H psi'' = Q_phi,
and the symmetric pitch row, (I_psi - I_t1) psi'' - H phi'' = Q_psi, which is what its numerator
Q_psi + H Q_phi / J implies — gives I_psi - I_t1 - H^2/J. This module implements the square. (2) Its pitch
numerator eliminates phi'' with a Q_phi that lacks the yaw row's -C_rm w_m|w_m| cos psi; an elimination is
valid only with the yaw row's own Q_phi, which this module uses in both rows. (1) and (2) are what make the
equations the Euler-Lagrange equations of one kinetic energy (docs/trms-model.md; the MuJoCo form computes
that energy's equations independently and agrees to 1e-9 rad).
Coulomb friction is tanh(20 v), as implemented; phi_0 is the yaw cable's rest (the implementation sets it
to the initial yaw). The motor limit is not in the implementation: the machine's ±2.5 V is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import setting
from ..kernels import identified
from ..kernels import tastemirov2017 as kernel
from .base import Model

CODE = identified.CODES["tastemirov2017"]
_PAR = "Tastemirov et al. 2017, as in oelisei/TRMS Model/load_TRMS_Model_Parameters.m"
_EQ = "oelisei/TRMS Model/lib_Lagrangian_Model_Nonlinear.slx (a mask parameter: the initial yaw)"
_LIM = "the Feedback 33-220 motor input limit (docs/trms-model.md); not in the implementation"


def _t(value: float, unit: str, doc: str, *, ge: float = 0.0, le: float = 100.0, source: str = _PAR):
    return setting(value, unit, doc, ge=ge, le=le, source=source)


@dataclass(frozen=True)
class Tastemirov2017Params:
    """The parameter set of Tastemirov et al. (2017), SI, as in the public implementation."""

    lm: float = _t(0.254, "m", "main beam length", ge=0.01)
    lt: float = _t(0.275, "m", "tail beam length", ge=0.01)
    Rm: float = _t(8.0, "ohm", "main motor resistance", ge=1e-3)
    Rt: float = _t(8.0, "ohm", "tail motor resistance", ge=1e-3)
    kvm: float = _t(0.0202, "V*s/rad", "main motor EMF constant", ge=1e-6)
    kvt: float = _t(0.0202, "V*s/rad", "tail motor EMF constant", ge=1e-6)
    ktm: float = _t(0.0202, "N*m/A", "main motor torque constant", ge=1e-6)
    ktt: float = _t(0.0202, "N*m/A", "tail motor torque constant", ge=1e-6)
    kum: float = _t(8.5, "1", "main motor input gain", ge=1e-6)
    kut: float = _t(6.5, "1", "tail motor input gain", ge=1e-6)
    Im1: float = _t(1.7249e-4, "kg*m^2", "main rotor inertia", ge=1e-9)
    It1: float = _t(3.2170e-5, "kg*m^2", "tail rotor inertia", ge=1e-9)
    Ipsi: float = _t(6.1644e-2, "kg*m^2", "pitch inertia", ge=1e-4)
    Iphi: float = _t(2.1117e-2, "kg*m^2", "yaw inertia with the beam vertical", ge=1e-4)
    Ic: float = _t(8.3286e-2, "kg*m^2", "pitch-dependent part of the yaw inertia")
    fvpsi: float = _t(4.2150e-4, "N*m*s/rad", "pitch viscous friction")
    fcpsi: float = _t(4.0548e-4, "N*m", "pitch Coulomb friction")
    fvphi: float = _t(1.1243e-4, "N*m*s/rad", "yaw viscous friction")
    fcphi: float = _t(1.1758e-5, "N*m", "yaw Coulomb friction")
    fvm: float = _t(4.1993e-6, "N*m*s/rad", "main rotor viscous friction")
    fvt: float = _t(3.2498e-6, "N*m*s/rad", "tail rotor viscous friction")
    Ctm: float = _t((1.4971e-5 + 8.9974e-6) / 2, "N*s^2/rad^2", "main thrust coefficient", ge=1e-12)
    Ctt: float = _t((3.7755e-6 + 2.3046e-6) / 2, "N*s^2/rad^2", "tail thrust coefficient", ge=1e-12)
    Crm: float = _t((5.0582e-7 + 4.5047e-7) / 2, "N*m*s^2/rad^2", "main rotor drag coefficient")
    Crt: float = _t((9.7031e-8 + 9.9176e-8) / 2, "N*m*s^2/rad^2", "tail rotor drag coefficient")
    Cc: float = _t(9.8664e-3, "N*m/rad", "yaw cable stiffness")
    Gz: float = _t(-0.25254, "N*m", "gravity moment, sin(psi) part", ge=-100.0)
    Gy: float = _t(0.15032, "N*m", "gravity moment, cos(psi) part", ge=-100.0)
    Hz: float = _t(-1.9525e-3, "kg*m^2", "axis coupling inertia, cos(psi) part", ge=-100.0)
    Hy: float = _t(6.6120e-3, "kg*m^2", "axis coupling inertia, sin(psi) part", ge=-100.0)
    phi_zero: float = _t(0.0, "rad", "yaw where the cable exerts no moment", ge=-100.0, source=_EQ)
    u_max: float = _t(2.5, "V", "motor input limit, both motors", ge=1e-3, le=1000.0, source=_LIM)
    pitch_range: tuple[float, float] = setting(
        (-1.5, 1.2), "rad", "the beam's mechanical pitch stops above horizontal (both forms; the model's rest "
        "-0.54 rad inside)", ge=-3.14, le=3.14, source=_LIM,
    )  # fmt: skip

    def check(self, where: str) -> None:
        """One cross-field rule: the pitch stops in order."""
        from ..errors import InputError

        if not self.pitch_range[0] < self.pitch_range[1]:
            raise InputError(f"{where}.pitch_range" if where else "pitch_range", "must be [low, high] with low < high")

    @property
    def rest_pitch(self) -> float:
        """Where gravity vanishes and is restoring: G_z sin psi = G_y cos psi [rad above horizontal]."""
        return math.atan2(-self.Gy, -self.Gz)  # the branch where dQ/dpsi = G_y sin + G_z cos < 0 (Gz < 0)


def constants(p: Tastemirov2017Params) -> tuple[float, ...]:
    """The kernel's constants (kernels/tastemirov2017.py, NAMES order): the parameters, the rest pitch and
    the motors' (drive, loss) at rest: k_t k_u/R per volt, f_v + k_t k_v/R per rad/s."""
    values = dict(
        rest=p.rest_pitch, main_drive=p.ktm * p.kum / p.Rm, main_loss=p.fvm + p.ktm * p.kvm / p.Rm,
        tail_drive=p.ktt * p.kut / p.Rt, tail_loss=p.fvt + p.ktt * p.kvt / p.Rt,
    )  # fmt: skip
    return tuple(float(values[n]) if n in values else float(getattr(p, n)) for n in kernel.NAMES)


def derivatives(p: Tastemirov2017Params):
    """The right-hand side f(x, u_tail, u_main) of the module docstring (kernels/tastemirov2017.py);
    q_yaw, q_pitch: external moments."""
    K = constants(p)
    f = kernel.derivatives
    return lambda x, u_tail, u_main, q_yaw=0.0, q_pitch=0.0: f(K, x, u_tail, u_main, q_yaw, q_pitch)


def settled_speeds(p: Tastemirov2017Params, u_tail: float, u_main: float) -> tuple[float, float]:
    return identified.settled_speeds(CODE, constants(p), u_tail, u_main)


def thrusts(p: Tastemirov2017Params, w_t: float, w_m: float) -> tuple[float, float]:
    """Tail and main thrust [N] at the rotor speeds."""
    return p.Ctt * kernel.sq(w_t), p.Ctm * kernel.sq(w_m)


def voltages_for(p: Tastemirov2017Params, m_tail: float, m_main: float) -> tuple[float, float]:
    """The held voltages whose settled rotors give the thrust moments C_tt l_t w|w| and C_tm l_m w|w|."""
    return kernel.voltages_for(constants(p), m_tail, m_main)


def rest_state(p: Tastemirov2017Params, pitch: float, u_tail: float, u_main: float) -> list[float]:
    return list(identified.rest_state(CODE, constants(p), pitch, u_tail, u_main))


# what differs from machine to machine (Model.uncertain): the identified coefficients, not the geometry or masses
UNCERTAIN = ("kum", "kut", "Ipsi", "Iphi", "Ic", "fvpsi", "fcpsi", "fvphi", "fcphi", "Ctm", "Ctt", "Crm", "Crt", "Cc",
             "Gz", "Gy", "Hz", "Hy")  # fmt: skip

TASTEMIROV2017 = Model(
    name="tastemirov2017",
    citation="Tastemirov, Lecchini-Visintini & Morales-Viviescas, Control Engineering Practice 66, 2017 "
    "(as implemented in oelisei/TRMS, pitch denominator corrected)",
    params_class=Tastemirov2017Params,
    derivatives=derivatives,
    rest_state=rest_state,
    index={"pitch": 0, "pitch_rate": 1, "yaw": 2, "yaw_rate": 3},
    # the inertias are the kernel's (kernels/tastemirov2017.py: J(psi) and I_psi - I_t1 - H^2/J), once
    inertias=lambda p, pitch: (lambda K: (kernel.yaw_inertia(K, pitch), kernel.pitch_inertia(K, pitch)))(constants(p)),
    voltage_limits=lambda p: (p.u_max, p.u_max),
    rest_pitch=lambda p: p.rest_pitch,
    rotors=(("tail_rotor", 5), ("main_rotor", 4)),
    voltages_for=voltages_for,
    thrusts=thrusts,
    rotor_unit="rad/s",
    kernel=CODE,
    constants=constants,
    lever_arms=lambda p: (p.lm, p.lt),
    uncertain=UNCERTAIN,
)

MODEL = TASTEMIROV2017  # (trms.NAMES: the registry reads each module's MODEL)
