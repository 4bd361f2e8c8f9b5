"""Tastemirov, Lecchini-Visintini & Morales-Viviescas (2017)'s TRMS model: right-hand side and inversion.

The equations, their source (oelisei/TRMS, the pitch denominator corrected) and the choices made are
smpid_mujoco/trms/tastemirov2017.py's docstring; ``K`` holds the parameters in NAMES order
(trms.tastemirov2017.constants). State x = (psi, psi', phi, phi', w_m, w_t): pitch above horizontal, its
rate, yaw, its rate, main and tail rotor speeds.
"""

from __future__ import annotations

import math

from .rotor import settled_speed

NAMES = (
    "lm", "lt", "Rm", "Rt", "kvm", "kvt", "ktm", "ktt", "kum", "kut", "Im1", "It1", "Ipsi", "Iphi", "Ic",
    "fvpsi", "fcpsi", "fvphi", "fcphi", "fvm", "fvt", "Ctm", "Ctt", "Crm", "Crt", "Cc", "Gz", "Gy", "Hz",
    "Hy", "phi_zero", "u_max", "rest", "main_drive", "main_loss", "tail_drive", "tail_loss",
)  # fmt: skip
(LM, LT, RM, RT, KVM, KVT, KTM, KTT, KUM, KUT, IM1, IT1, IPSI, IPHI, IC, FVPSI, FCPSI, FVPHI, FCPHI, FVM, FVT,
 CTM, CTT, CRM, CRT, CC, GZ, GY, HZ, HY, PHI_ZERO, U_MAX, REST, MAIN_DRIVE, MAIN_LOSS, TAIL_DRIVE,
 TAIL_LOSS) = range(len(NAMES))  # fmt: skip


def sq(w):
    return w * abs(w)


def derivatives(K, x, u_tail, u_main, q_yaw, q_pitch):
    """x' at state x, voltages u_tail, u_main [V] and external axis moments q_yaw, q_pitch [N*m]."""
    psi, dpsi, phi, dphi, wm, wt = x
    c, s = math.cos(psi), math.sin(psi)
    s2 = math.sin(2.0 * psi)
    im1, it1, ic, hy, hz, crm = K[IM1], K[IT1], K[IC], K[HY], K[HZ], K[CRM]
    i_m = (K[KUM] * u_main - K[KVM] * wm) / K[RM]
    i_t = (K[KUT] * u_tail - K[KVT] * wt) / K[RT]
    j = K[IPHI] + (ic - im1) * c * c
    h = hy * s + hz * c
    t_m = -crm * sq(wm) + im1 * dpsi * dphi * s - K[FVM] * wm + K[KTM] * i_m
    q_phi = (
        -K[CC] * (phi - K[PHI_ZERO])
        + K[CTT] * K[LT] * sq(wt) * c
        + ic * dpsi * dphi * s2
        + im1 * dpsi * wm * s
        + dpsi * dpsi * (hy * c - hz * s)
        - K[FVPHI] * dphi
        - K[FCPHI] * math.tanh(20.0 * dphi)
        - (t_m + crm * sq(wm)) * c
        + q_yaw
    )
    q_psi = (
        K[CTM] * K[LM] * sq(wm)
        - K[GY] * c
        + K[GZ] * s
        - 0.5 * ic * dphi * dphi * s2
        - im1 * dphi * wm * s
        - K[FVPSI] * dpsi
        + K[FVT] * wt
        - K[FCPSI] * math.tanh(20.0 * dpsi)
        - K[KTT] * i_t
        + q_pitch
    )
    ddpsi = (q_psi + h * q_phi / j) / (K[IPSI] - it1 - h * h / j)
    ddphi = (q_phi + h * ddpsi) / j
    dwm = (t_m - im1 * ddphi * c) / im1
    dwt = (-K[CRT] * sq(wt) - it1 * ddpsi - K[FVT] * wt + K[KTT] * i_t) / it1
    return dpsi, ddpsi, dphi, ddphi, dwm, dwt


def voltages_for(K, m_tail, m_main):
    """The held voltages whose settled rotors give the thrust moments C_tt l_t w|w| and C_tm l_m w|w|."""
    w_t = math.copysign(math.sqrt(abs(m_tail) / (K[CTT] * K[LT])), m_tail)
    w_m = math.copysign(math.sqrt(abs(m_main) / (K[CTM] * K[LM])), m_main)
    return (K[TAIL_LOSS] * w_t + K[CRT] * sq(w_t)) / K[TAIL_DRIVE], (K[MAIN_LOSS] * w_m + K[CRM] * sq(w_m)) / K[
        MAIN_DRIVE
    ]


def yaw_inertia(K, psi):
    """J(psi) = I_phi + (I_c - I_m1) cos^2 psi."""
    return K[IPHI] + (K[IC] - K[IM1]) * math.cos(psi) ** 2


def pitch_inertia(K, psi):
    """I_psi - I_t1 - H(psi)^2 / J(psi), the pitch axis's effective inertia with yaw free."""
    h = K[HY] * math.sin(psi) + K[HZ] * math.cos(psi)
    return K[IPSI] - K[IT1] - h**2 / yaw_inertia(K, psi)


# ---- the identified models' interface (kernels/identified.py dispatches on the model's code to these) ----


def index():
    """Where (yaw, yaw rate, pitch, pitch rate, tail rotor, main rotor) sit in the state."""
    return 2, 3, 0, 1, 5, 4


def rest(K):
    """The pitch at which the beam rests with the motors off [rad above horizontal]."""
    return K[REST]


def limits(K):
    """(|u_tail|, |u_main|) limits [V]."""
    return K[U_MAX], K[U_MAX]


def settled_speeds(K, u_tail, u_main):
    """(tail, main) rotor speeds settled under held voltages."""
    return (settled_speed(K[TAIL_DRIVE], K[TAIL_LOSS], K[CRT], K[CRT], u_tail),
            settled_speed(K[MAIN_DRIVE], K[MAIN_LOSS], K[CRM], K[CRM], u_main))  # fmt: skip


def rest_state(K, pitch, u_tail, u_main):
    """The state resting at ``pitch`` (above horizontal) with held voltages: rates zero, rotors settled."""
    w_tail, w_main = settled_speeds(K, u_tail, u_main)
    return pitch, 0.0, K[PHI_ZERO], 0.0, w_main, w_tail


def inertias(K, pitch):
    """(yaw, pitch) nominal inertias at ``pitch`` above horizontal [kg*m^2]."""
    return yaw_inertia(K, pitch), pitch_inertia(K, pitch)
