"""The sliding-mode self-tuning PID on one axis, at one sample: its output, then its update.

Source: the paper (Proc. ISMMS 2017), eqs. (5)-(26), signs re-derived in docs/controller.md; the
discretisation of controller.py's docstring (zero-order hold on u; forward Euler on the integrals and
gains with the sample-n values). With e1 = xd1 - x1, e2 = xd2 - x2, E = int e1:

    s     = e2 + 2 lam e1 + lam^2 E                                   eq. (7)
    u     = kp e1 + kd e2 + ki E                                       eq. (10)
          + xd2' + 2 lam e2 + lam^2 e1 + (k + rho + Lm) sw(s)          eqs. (17), (18), (20), (26)
    kp'   = gamma_p (sign s e1 - sigma (kp - kp0)), likewise kd (e2), ki (E)   eq. (15), Lyapunov sign

With disturbance feed-forward (``dff``, active disturbance rejection: Z. Gao, Proc. ACC 2003) u is less
the lumped disturbance acceleration d an extended state observer estimates (kernels/conditions.py).

sw(s) = sgn(s), or sat(s/phi) with a boundary layer phi > 0 (Slotine & Li 1991, 7.2); Lm constant or
eq. (23)'s bound from the known intervals; no adaptation while |s| < dead zone; projection onto the
known intervals; nothing advances while the actuator saturates under conditional integration. The
conventional PID baseline is this law with lam = k = rho = Lm = 0 and no adaptation (controller.pid_row).

``c`` is an axis's row of constants, in LAW order (controller.law_row builds it from the config; the
batch engine holds one per lane); the state (kp, kd, ki, E, ref integral, Lm) goes in and comes out.
"""

from __future__ import annotations

# the row of an axis's constants and initial state (controller.law_row); numba reads these ints as constants
LAW = (
    "lam", "lam2", "k_sum", "phi", "eq23", "mp", "md", "mi", "dt", "adapt", "sign", "dz", "sigma",
    "gp", "gd", "gi", "kp0", "kd0", "ki0", "proj", "plo", "phi_hi", "dlo", "dhi", "ilo", "ihi", "freeze",
    "dff", "kp", "kd", "ki", "E", "ri", "lm",
)  # fmt: skip
(LAM, LAM2, K_SUM, PHI, EQ23, MP, MD, MI, DT, ADAPT, SIGN, DZ, SIGMA, GP, GD, GI, KP0, KD0, KI0, PROJ, PLO,
 PHI_HI, DLO, DHI, ILO, IHI, FREEZE, DFF, KP, KD, KI, E0, RI, LM) = range(len(LAW))  # fmt: skip


def output(c, kp, kd, ki, E, ri, lm, xd1, xd2, xd2_dot, x1, x2, d):
    """u at this sample [rad/s^2] from the reference (xd1, xd1', xd1''), the state (x1, x2) and the
    estimated disturbance d (used where the row's ``dff`` is on): (u, e1, e2, s, Lm) — the errors and s
    the update needs, Lm as eq. (23) has it now."""
    e1 = xd1 - x1
    e2 = xd2 - x2
    lam = c[LAM]
    s = e2 + 2.0 * lam * e1 + c[LAM2] * E
    if c[EQ23] != 0.0:
        lm = c[MP] * abs(xd1) + c[MD] * abs(xd2) + c[MI] * abs(ri)
    ph = c[PHI]
    if ph > 0.0:
        switch = s / ph if -ph < s < ph else (1.0 if s > 0.0 else -1.0)
    else:
        switch = 0.0 if s == 0.0 else (1.0 if s > 0.0 else -1.0)
    u_pid = kp * e1 + kd * e2 + ki * E
    u_r = xd2_dot + 2.0 * lam * e2 + c[LAM2] * e1 + (c[K_SUM] + lm) * switch
    if c[DFF] != 0.0:
        return u_pid + u_r - d, e1, e2, s, lm
    return u_pid + u_r, e1, e2, s, lm


def update(c, kp, kd, ki, E, ri, e1, e2, s, xd1, saturated):
    """The integrals and gains one sample on, from this sample's values: (kp, kd, ki, E, ref integral)."""
    dt = c[DT]
    ri += dt * xd1
    if saturated and c[FREEZE] != 0.0:
        return kp, kd, ki, E, ri
    if c[ADAPT] == 0.0:
        return kp, kd, ki, E + dt * e1, ri
    se = c[SIGN] * s if abs(s) >= c[DZ] else 0.0
    sigma = c[SIGMA]
    if sigma > 0.0:
        kp += dt * c[GP] * (se * e1 - sigma * (kp - c[KP0]))
        kd += dt * c[GD] * (se * e2 - sigma * (kd - c[KD0]))
        ki += dt * c[GI] * (se * E - sigma * (ki - c[KI0]))
    else:
        kp += dt * c[GP] * se * e1
        kd += dt * c[GD] * se * e2
        ki += dt * c[GI] * se * E
    if c[PROJ] != 0.0:
        kp = min(max(kp, c[PLO]), c[PHI_HI])
        kd = min(max(kd, c[DLO]), c[DHI])
        ki = min(max(ki, c[ILO]), c[IHI])
    return kp, kd, ki, E + dt * e1, ri


# ---- the law on both axes as a controller of the interface's kernel form (control/interface.py) ----
# c = (yaw row, pitch row) of LAW; x = (yaw state, pitch state), each (kp, kd, ki, E, ref integral, Lm, e1, e2,
# s, xd1): the state the update needs from the output (kernels/step.py's law_output, law_update, law_final)


def start(cy, cp):
    """The state at the start, from each axis's row (its state columns: the controller's state as it stands)."""
    return ((cy[KP], cy[KD], cy[KI], cy[E0], cy[RI], cy[LM], 0.0, 0.0, 0.0, 0.0),
            (cp[KP], cp[KD], cp[KI], cp[E0], cp[RI], cp[LM], 0.0, 0.0, 0.0, 0.0))  # fmt: skip


def both_output(c, x, t, y, r, d):
    """(v_yaw, v_pitch, x): :func:`output` on yaw (the tail) then pitch (the main rotor)."""
    cy, cp = c
    (ykp, ykd, yki, yE, yri, ylm, _, _, _, _), (pkp, pkd, pki, pE, pri, plm, _, _, _, _) = x
    v_yaw, ye1, ye2, ys, ylm = output(cy, ykp, ykd, yki, yE, yri, ylm, r[0], r[1], r[2], y[0], y[2], d[0])
    v_pitch, pe1, pe2, ps, plm = output(cp, pkp, pkd, pki, pE, pri, plm, r[3], r[4], r[5], y[1], y[3], d[1])
    return v_yaw, v_pitch, ((ykp, ykd, yki, yE, yri, ylm, ye1, ye2, ys, r[0]),
                            (pkp, pkd, pki, pE, pri, plm, pe1, pe2, ps, r[3]))  # fmt: skip


def both_update(c, x, saturated_tail, saturated_main):
    """x one sample on: :func:`update` on each axis (yaw frozen by the tail's saturation, pitch by the main's)."""
    cy, cp = c
    (ykp, ykd, yki, yE, yri, ylm, ye1, ye2, ys, yr), (pkp, pkd, pki, pE, pri, plm, pe1, pe2, ps, pr) = x
    ykp, ykd, yki, yE, yri = update(cy, ykp, ykd, yki, yE, yri, ye1, ye2, ys, yr, saturated_tail)
    pkp, pkd, pki, pE, pri = update(cp, pkp, pkd, pki, pE, pri, pe1, pe2, ps, pr, saturated_main)
    return ((ykp, ykd, yki, yE, yri, ylm, ye1, ye2, ys, yr), (pkp, pkd, pki, pE, pri, plm, pe1, pe2, ps, pr))


def gains(c, x):
    """The gains this sample uses (kp, kd, ki of yaw, then pitch): what a lane keeps of its last row."""
    return (x[0][0], x[0][1], x[0][2], x[1][0], x[1][1], x[1][2])
