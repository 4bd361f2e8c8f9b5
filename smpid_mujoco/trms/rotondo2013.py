"""Rotondo, Nejjari & Puig (2013): the physical TRMS model with rotor-speed dynamics, as a :class:`~.base.Model`.

Source: D. Rotondo, F. Nejjari, V. Puig, "Quasi-LPV modeling, identification and control of a twin rotor
MIMO system", Control Engineering Practice 21(6), 2013. Every constant and every equation below is that of
the public implementation, arielmb94/CHRONOS-MPC, ``examples/TRMS/TRMS_sim_lpv.m`` (function ``TRMS``; the
paper itself was not at hand here: where the two could differ is said beside the term).

State, in the implementation's order: x = [w_h, W_h, th_h, w_v, W_v, th_v] — tail rotor speed, yaw rate, yaw,
main rotor speed, pitch rate, pitch (above horizontal). Inputs u_h (tail) and u_v (main) [V]:

    w_h' = k_a k_1/(J_tr R_a) u_h - (B_tr/J_tr + k_a^2/(J_tr R_a)) w_h - f1(w_h)/J_tr          tail motor and rotor
    w_v' = k_a k_2/(J_mr R_a) u_v - (B_mr/J_mr + k_a^2/(J_mr R_a)) w_v - f4(w_v)/J_mr          main motor and rotor
    J_h(th_v) = K_D cos^2 th_v + K_E sin^2 th_v + K_F                                        yaw inertia
    W_h' = (l_t f2(w_h) cos th_v - k_oh W_h - f3(th_h) + f6(th_v)) / J_h
           + k_m w_v sin th_v W_v (K_D cos^2 - K_E sin^2 - K_F - 2 K_E cos^2) / J_h^2
           + k_m cos th_v J_mr w_v' / J_h                                                      main rotor's reaction
    W_v' = (l_m f5(w_v) + k_g W_h f5(w_v) cos th_v - k_ov W_v
            + g ((K_A - K_B) cos th_v - K_C sin th_v) - W_h^2 K_H sin th_v cos th_v) / J_v

with f1, f4 (rotor drag), f2, f5 (thrusts) a w|w|-type parabola with one coefficient per direction, f3 the
yaw cable's piecewise-linear moment, f6 = k_cv+- (th_v - th_v0)^2 a yaw moment that grows with pitch away from
its rest th_v0. The beam rests where gravity vanishes, tan th_v0 = (K_A - K_B)/K_C (th_v0 = -0.6194 rad).
Points to check against the paper: K_H's last term m_cb l_cb has the unit kg m among kg m^2 terms (a missing
square, by dimensions; kept as implemented), and the yaw equation has no -J_h' W_v W_h / J_h term although
J_h varies with pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import setting
from ..kernels import identified
from ..kernels import rotondo2013 as kernel
from .base import Model

CODE = identified.CODES["rotondo2013"]
_SRC = "Rotondo, Nejjari & Puig 2013, as in arielmb94/CHRONOS-MPC examples/TRMS/TRMS_sim_lpv.m (function TRMS)"
_LIM = "arielmb94/CHRONOS-MPC examples/TRMS/TRMS_basic/TRMS_init.m (u_min, u_max)"


def _r(value: float, unit: str, doc: str, *, ge: float = 0.0, le: float = 100.0, source: str = _SRC):
    return setting(value, unit, doc, ge=ge, le=le, source=source)


@dataclass(frozen=True)
class Rotondo2013Params:
    """The parameter set of Rotondo et al. (2013), SI, as in the public implementation."""

    l_t: float = _r(0.282, "m", "tail arm", ge=0.01)
    l_m: float = _r(0.246, "m", "main arm", ge=0.01)
    l_b: float = _r(0.29, "m", "counterweight beam", ge=0.01)
    l_cb: float = _r(0.276, "m", "counterweight distance", ge=0.01)
    r_ts: float = _r(0.1, "m", "tail shield radius")
    r_ms: float = _r(0.155, "m", "main shield radius")
    m_t: float = _r(0.015, "kg", "tail beam mass")
    m_tr: float = _r(0.221, "kg", "tail motor and rotor mass")
    m_ts: float = _r(0.119, "kg", "tail shield mass")
    m_m: float = _r(0.014, "kg", "main beam mass")
    m_mr: float = _r(0.236, "kg", "main motor and rotor mass")
    m_ms: float = _r(0.219, "kg", "main shield mass")
    m_b: float = _r(0.022, "kg", "counterweight beam mass")
    m_cb: float = _r(0.068, "kg", "counterweight mass")
    g: float = _r(9.81, "m/s^2", "gravitational acceleration", ge=0.01)
    k_a: float = _r(0.0202, "N*m/A", "motor torque and EMF constant", ge=1e-6)
    R_a: float = _r(8.0, "ohm", "motor armature resistance", ge=1e-3)
    k_1: float = _r(6.5, "1", "tail motor input gain", ge=1e-6)
    k_2: float = _r(8.5, "1", "main motor input gain", ge=1e-6)
    J_tr: float = _r(0.0059, "kg*m^2", "tail rotor inertia (in the model's speed unit)", ge=1e-9)
    J_mr: float = _r(0.0254, "kg*m^2", "main rotor inertia (in the model's speed unit)", ge=1e-9)
    B_tr: float = _r(0.0086, "N*m*s", "tail rotor viscous friction")
    B_mr: float = _r(0.0026, "N*m*s", "main rotor viscous friction")
    k_thp: float = _r(0.0027, "N*m*s^2", "tail rotor drag, forward")
    k_thn: float = _r(0.0028, "N*m*s^2", "tail rotor drag, reverse")
    k_tvp: float = _r(0.0168, "N*m*s^2", "main rotor drag, forward")
    k_tvn: float = _r(0.0155, "N*m*s^2", "main rotor drag, reverse")
    k_fhp: float = _r(0.0566, "N*s^2", "tail thrust, forward", ge=1e-9)
    k_fhn: float = _r(0.0660, "N*s^2", "tail thrust, reverse", ge=1e-9)
    k_fvp: float = _r(0.3819, "N*s^2", "main thrust, forward", ge=1e-9)
    k_fvn: float = _r(0.2197, "N*s^2", "main thrust, reverse", ge=1e-9)
    k_chp: float = _r(0.0158, "N*m/rad", "yaw cable moment, positive yaw")
    k_chn: float = _r(0.0111, "N*m/rad", "yaw cable moment, negative yaw")
    k_cvp: float = _r(0.0623, "N*m/rad^2", "pitch-dependent yaw moment f6, above rest")
    k_cvn: float = _r(0.0563, "N*m/rad^2", "pitch-dependent yaw moment f6, below rest")
    k_oh: float = _r(0.0185, "N*m*s/rad", "yaw viscous friction")
    k_ov: float = _r(0.1026, "N*m*s/rad", "pitch viscous friction")
    k_m: float = _r(0.0017, "1", "main rotor reaction on yaw", ge=-100.0)
    k_g: float = _r(0.2, "1", "gyroscopic coefficient (yaw rate on pitch)", ge=-100.0)
    u_tail_max: float = _r(2.5, "V", "tail motor input limit", ge=1e-3, source=_LIM)
    u_main_max: float = _r(2.0, "V", "main motor input limit", ge=1e-3, source=_LIM)
    pitch_range: tuple[float, float] = setting(
        (-1.5, 1.2), "rad", "the beam's mechanical pitch stops above horizontal (both forms; the model's rest "
        "-0.62 rad inside)", ge=-3.14, le=3.14, source=_LIM,
    )  # fmt: skip

    def check(self, where: str) -> None:
        """The beam these masses and lengths describe must be a rigid body (its MuJoCo form is built from it)."""
        from ..errors import InputError

        if not self.pitch_range[0] < self.pitch_range[1]:
            raise InputError(f"{where}.pitch_range" if where else "pitch_range", "must be [low, high] with low < high")

        principal = self.beam_principal_inertias()
        a, b, c = sorted(principal)
        if not (a > 0.0 and a + b >= c * (1.0 - 1e-12)):
            raise InputError(
                f"{where}.J_v" if where else "J_v",
                f"the parts' masses and lengths give a beam that is no rigid body (principal inertias at its centre "
                f"of mass {a:.4g}, {b:.4g}, {c:.4g} kg*m^2 break the triangle inequality)",
            )

    @property
    def moving_mass(self) -> float:
        return self.m_t + self.m_tr + self.m_ts + self.m_m + self.m_mr + self.m_ms + self.m_b + self.m_cb

    @property
    def centre_of_mass(self) -> tuple[float, float]:
        """(x_c, z_c) in the beam frame: m x_c = K_B - K_A, m z_c = -K_C, so gravity's moment is the model's."""
        m = self.moving_mass
        return (self.K_B - self.K_A) / m, -self.K_C / m

    def beam_inertia_at_com(self, token: float = 1e-7) -> tuple[tuple[float, ...], ...]:
        """The beam's inertia at its centre of mass (x_c, 0, z_c), from the pivot inertia
        diag(K_E + K_F, J_v, K_D + K_F) less the yaw link's token (parallel axes; the product m x_c z_c)."""
        m = self.moving_mass
        xc, zc = self.centre_of_mass
        ixx, iyy, izz = self.K_E + self.K_F - token, self.J_v, self.K_D + self.K_F - token
        return (
            (ixx - m * zc * zc, 0.0, m * xc * zc),
            (0.0, iyy - m * (xc * xc + zc * zc), 0.0),
            (m * xc * zc, 0.0, izz - m * xc * xc),
        )

    def beam_principal_inertias(self) -> tuple[float, float, float]:
        (a, _, b), (_, y, _), (_, _, c) = self.beam_inertia_at_com()
        mean, half = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
        return mean - half, y, mean + half

    # ---- the lumped constants of the paper (computed, never typed) ----
    @property
    def K_A(self) -> float:
        return (0.5 * self.m_t + self.m_tr + self.m_ts) * self.l_t

    @property
    def K_B(self) -> float:
        return (0.5 * self.m_m + self.m_mr + self.m_ms) * self.l_m

    @property
    def K_C(self) -> float:
        return 0.5 * self.m_b * self.l_b + self.m_cb * self.l_cb

    @property
    def K_D(self) -> float:
        return (self.m_m / 3 + self.m_mr + self.m_ms) * self.l_m**2 + (
            self.m_t / 3 + self.m_tr + self.m_ts
        ) * self.l_t**2

    @property
    def K_E(self) -> float:
        return self.m_b * self.l_b**2 / 3 + self.m_cb * self.l_cb**2

    @property
    def K_F(self) -> float:
        return self.m_ms * self.r_ms**2 + 0.5 * self.m_ts * self.r_ts**2

    @property
    def K_H(self) -> float:
        # as implemented: the last term is m_cb*l_cb, not m_cb*l_cb^2 (module docstring)
        return self.K_A * self.l_t + self.K_B * self.l_m + 0.5 * self.m_b * self.l_b**2 + self.m_cb * self.l_cb

    @property
    def J_v(self) -> float:
        """Pitch inertia."""
        return (
            self.m_mr * self.l_m**2
            + self.m_m * self.l_m**2 / 3
            + self.m_cb * self.l_cb**2
            + self.m_b * self.l_b**2 / 3
            + self.m_tr * self.l_t**2
            + self.m_t * self.l_t**2 / 3
            + 0.5 * self.m_ms * self.r_ms**2
            + self.m_ms * self.l_m**2
            + 0.5 * self.m_ts * self.r_ts**2
            + self.m_ts * self.l_t**2
        )

    @property
    def rest_pitch(self) -> float:
        """th_v0: gravity's moment vanishes, tan th_v0 = (K_A - K_B)/K_C [rad above horizontal]."""
        return math.atan2(self.K_A - self.K_B, self.K_C)

    def J_h(self, pitch: float) -> float:
        """Yaw inertia at ``pitch`` (above horizontal): kernels/rotondo2013.py's yaw_inertia."""
        return kernel.yaw_inertia(constants(self), pitch)


def constants(p: Rotondo2013Params) -> tuple[float, ...]:
    """The kernel's constants (kernels/rotondo2013.py, NAMES order), computed from the parameter set once."""
    ka, ra = p.k_a, p.R_a
    values = dict(
        tail_in=ka * p.k_1 / (p.J_tr * ra), tail_loss=p.B_tr / p.J_tr + ka * ka / (p.J_tr * ra), J_tr=p.J_tr,
        main_torque_in=ka * p.k_2 / ra, main_torque_loss=p.B_mr + ka * ka / ra, J_mr=p.J_mr, KA_KB=p.K_A - p.K_B,
        KC=p.K_C, KD=p.K_D, KE=p.K_E, KF=p.K_F, KH=p.K_H, Jv=p.J_v, rest=p.rest_pitch,
        tail_drive=ka * p.k_1 / ra, tail_rest_loss=p.B_tr + ka * ka / ra, main_drive=ka * p.k_2 / ra,
        main_rest_loss=p.B_mr + ka * ka / ra,
    )  # fmt: skip
    return tuple(float(values[n]) if n in values else float(getattr(p, n)) for n in kernel.NAMES)


def thrusts(p: Rotondo2013Params, w_h: float, w_v: float) -> tuple[float, float]:
    """Tail and main thrust [N] at the rotor speeds (f2, f5)."""
    return kernel.two_sided(p.k_fhp, p.k_fhn, w_h), kernel.two_sided(p.k_fvp, p.k_fvn, w_v)


def derivatives(p: Rotondo2013Params):
    """The right-hand side f(x, u_tail, u_main) of the module docstring (kernels/rotondo2013.py), x in the
    implementation's order; q_yaw, q_pitch: external axis moments [N*m] (added to the axis moment sums)."""
    K = constants(p)
    f = kernel.derivatives
    return lambda x, u_tail, u_main, q_yaw=0.0, q_pitch=0.0: f(K, x, u_tail, u_main, q_yaw, q_pitch)


def settled_speeds(p: Rotondo2013Params, u_tail: float, u_main: float) -> tuple[float, float]:
    return identified.settled_speeds(CODE, constants(p), u_tail, u_main)


def voltages_for(p: Rotondo2013Params, m_tail: float, m_main: float) -> tuple[float, float]:
    """The held voltages whose settled rotors give the axis moments l_t f2 and l_m f5 (a static inversion)."""
    return kernel.voltages_for(constants(p), m_tail, m_main)


def rest_state(p: Rotondo2013Params, pitch: float, u_tail: float, u_main: float) -> list[float]:
    return list(identified.rest_state(CODE, constants(p), pitch, u_tail, u_main))


# what differs from machine to machine (Model.uncertain): the identified coefficients, not the geometry or masses
UNCERTAIN = ("k_1", "k_2", "J_tr", "J_mr", "B_tr", "B_mr", "k_fhp", "k_fhn", "k_fvp", "k_fvn", "k_oh", "k_ov",
             "k_chp", "k_chn", "k_m", "k_g")  # fmt: skip

ROTONDO2013 = Model(
    name="rotondo2013",
    citation="Rotondo, Nejjari & Puig, Control Engineering Practice 21(6), 2013 "
    "(as implemented in arielmb94/CHRONOS-MPC)",
    params_class=Rotondo2013Params,
    derivatives=derivatives,
    rest_state=rest_state,
    index={"yaw_rate": 1, "yaw": 2, "pitch_rate": 4, "pitch": 5},
    inertias=lambda p, pitch: identified.inertias(CODE, constants(p), pitch),
    voltage_limits=lambda p: (p.u_tail_max, p.u_main_max),
    rest_pitch=lambda p: p.rest_pitch,
    rotors=(("tail_rotor", 0), ("main_rotor", 3)),
    voltages_for=voltages_for,
    thrusts=thrusts,
    kernel=CODE,
    constants=constants,
    uncertain=UNCERTAIN,
)

MODEL = ROTONDO2013  # (trms.NAMES: the registry reads each module's MODEL)
