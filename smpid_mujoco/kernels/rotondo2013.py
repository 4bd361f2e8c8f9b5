"""Rotondo, Nejjari & Puig (2013)'s TRMS model: its right-hand side, rotor steady states and inversion.

The equations, their source (arielmb94/CHRONOS-MPC ``examples/TRMS/TRMS_sim_lpv.m``) and the points to
check against the paper are smpid_mujoco/trms/rotondo2013.py's docstring; that module computes the
constants ``K`` (indexed by the names below, trms.rotondo2013.constants) from the parameter set once.
State x = (w_h, W_h, th_h, w_v, W_v, th_v): tail rotor speed, yaw rate, yaw, main rotor speed, pitch rate,
pitch above horizontal.
"""

from __future__ import annotations

import math

from .rotor import settled_speed

# the constants' order in K (trms.rotondo2013.constants); numba reads these ints as constants
NAMES = (
    "tail_in", "tail_loss", "J_tr", "main_torque_in", "main_torque_loss", "J_mr", "KA_KB", "KC", "KD", "KE",
    "KF", "KH", "Jv", "rest", "k_fhp", "k_fhn", "k_fvp", "k_fvn", "k_chp", "k_chn", "k_cvp", "k_cvn", "k_thp",
    "k_thn", "k_tvp", "k_tvn", "l_t", "l_m", "k_oh", "k_ov", "k_m", "k_g", "g", "tail_drive", "tail_rest_loss",
    "main_drive", "main_rest_loss", "u_tail_max", "u_main_max",
)  # fmt: skip
(TAIL_IN, TAIL_LOSS, J_TR, MAIN_TORQUE_IN, MAIN_TORQUE_LOSS, J_MR, KA_KB, KC, KD, KE, KF, KH, JV, REST, K_FHP,
 K_FHN, K_FVP, K_FVN, K_CHP, K_CHN, K_CVP, K_CVN, K_THP, K_THN, K_TVP, K_TVN, L_T, L_M, K_OH, K_OV, K_M, K_G, G,
 TAIL_DRIVE, TAIL_REST_LOSS, MAIN_DRIVE, MAIN_REST_LOSS, U_TAIL_MAX, U_MAIN_MAX) = range(len(NAMES))  # fmt: skip


def two_sided(forward, reverse, w):
    """The implementation's w|w|-type parabola: k+ w^2 for w >= 0, -k- w^2 below."""
    return forward * w * w if w >= 0.0 else -reverse * w * w


def rotor_rates(K, w_h, w_v, u_tail, u_main):
    """The rotor ODEs (they do not depend on the body): (w_h', w_v', the main shaft's torque)."""
    main_torque = K[MAIN_TORQUE_IN] * u_main - K[MAIN_TORQUE_LOSS] * w_v - two_sided(K[K_TVP], K[K_TVN], w_v)
    dw_h = K[TAIL_IN] * u_tail - K[TAIL_LOSS] * w_h - two_sided(K[K_THP], K[K_THN], w_h) / K[J_TR]
    return dw_h, main_torque / K[J_MR], main_torque


def cable_moments(K, th_h, th_v):
    """(f3, f6): the yaw cable's piecewise-linear moment and the pitch-dependent yaw moment."""
    f3 = (K[K_CHP] if th_h >= 0.0 else K[K_CHN]) * th_h
    rest = K[REST]
    d = th_v - rest
    return f3, (K[K_CVP] if th_v >= rest else K[K_CVN]) * d * d


def coupling(K, w_v, W_v, c, s):
    """k_m w_v sin W_v (K_D cos^2 - K_E sin^2 - K_F - 2 K_E cos^2): the main rotor's spin coupling on yaw
    (over J_h^2 in the yaw acceleration)."""
    kd, ke, kf = K[KD], K[KE], K[KF]
    return K[K_M] * w_v * s * W_v * (kd * c * c - ke * s * s - kf - 2.0 * ke * c * c)


def derivatives(K, x, u_tail, u_main, q_yaw, q_pitch):
    """x' at state x, voltages u_tail, u_main [V] and external axis moments q_yaw, q_pitch [N*m]."""
    w_h, W_h, th_h, w_v, W_v, th_v = x
    c, s = math.cos(th_v), math.sin(th_v)
    j_h = yaw_inertia(K, th_v)
    f2, f5 = two_sided(K[K_FHP], K[K_FHN], w_h), two_sided(K[K_FVP], K[K_FVN], w_v)
    f3, f6 = cable_moments(K, th_h, th_v)
    dw_h, dw_v, main_torque = rotor_rates(K, w_h, w_v, u_tail, u_main)
    dW_h = (
        (K[L_T] * f2 * c - K[K_OH] * W_h - f3 + f6 + q_yaw) / j_h
        + coupling(K, w_v, W_v, c, s) / (j_h * j_h)
        + K[K_M] * c * main_torque / (K[J_MR] * j_h)
    )
    dW_v = (
        K[L_M] * f5
        + K[K_G] * W_h * f5 * c
        - K[K_OV] * W_v
        + K[G] * (K[KA_KB] * c - K[KC] * s)
        - W_h * W_h * K[KH] * s * c
        + q_pitch
    ) / K[JV]
    return dw_h, dW_h, W_h, dw_v, dW_v, W_v


def speed_for_thrust(thrust, forward, reverse):
    """The rotor speed whose thrust is ``thrust`` (the inverse of the two-sided parabola)."""
    return math.sqrt(thrust / forward) if thrust >= 0.0 else -math.sqrt(-thrust / reverse)


def voltages_for(K, m_tail, m_main):
    """The held voltages whose settled rotors give the axis moments l_t f2 and l_m f5 (a static inversion)."""
    w_h = speed_for_thrust(m_tail / K[L_T], K[K_FHP], K[K_FHN])
    w_v = speed_for_thrust(m_main / K[L_M], K[K_FVP], K[K_FVN])
    u_tail = (K[TAIL_REST_LOSS] * w_h + two_sided(K[K_THP], K[K_THN], w_h)) / K[TAIL_DRIVE]
    u_main = (K[MAIN_REST_LOSS] * w_v + two_sided(K[K_TVP], K[K_TVN], w_v)) / K[MAIN_DRIVE]
    return u_tail, u_main


def yaw_inertia(K, pitch):
    """J_h at ``pitch`` above horizontal."""
    c, s = math.cos(pitch), math.sin(pitch)
    return K[KD] * c * c + K[KE] * s * s + K[KF]


# ---- the identified models' interface (kernels/identified.py dispatches on the model's code to these) ----


def index():
    """Where (yaw, yaw rate, pitch, pitch rate, tail rotor, main rotor) sit in the state."""
    return 2, 1, 5, 4, 0, 3


def rest(K):
    """The pitch at which the beam rests with the motors off [rad above horizontal]."""
    return K[REST]


def limits(K):
    """(|u_tail|, |u_main|) limits [V]."""
    return K[U_TAIL_MAX], K[U_MAIN_MAX]


def settled_speeds(K, u_tail, u_main):
    """(tail, main) rotor speeds settled under held voltages."""
    return (settled_speed(K[TAIL_DRIVE], K[TAIL_REST_LOSS], K[K_THP], K[K_THN], u_tail),
            settled_speed(K[MAIN_DRIVE], K[MAIN_REST_LOSS], K[K_TVP], K[K_TVN], u_main))  # fmt: skip


def rest_state(K, pitch, u_tail, u_main):
    """The state resting at ``pitch`` (above horizontal) with held voltages: rates zero, rotors settled."""
    w_tail, w_main = settled_speeds(K, u_tail, u_main)
    return w_tail, 0.0, 0.0, w_main, 0.0, pitch


def inertias(K, pitch):
    """(yaw, pitch) nominal inertias at ``pitch`` above horizontal [kg*m^2]."""
    return yaw_inertia(K, pitch), K[JV]
