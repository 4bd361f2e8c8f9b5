"""The standard model's actuation at one control step: the controllers' outputs to axis moments or motor
voltages, with the gravity, friction and cross-reaction feed-forwards and motor-lag compensation.

The formulas and why are smpid_mujoco/control/actuation.py's docstring (its classes are checked wrappers over
these functions; the fused MuJoCo loop and the lanes call them too). ``R`` is one actuation's row of
constants in ROW order (actuation._Actuation.row builds it); the state — the main and tail motors' rotor
values and the cross-reaction model's (tau1, L) — goes in and comes out.
"""

from __future__ import annotations

from .rotor import inverse_moment_curve
from .standard import coulomb, gravity_moment

ROW = (
    "rotor", "iy", "ip", "gravity", "Mg", "a1", "b1", "a2", "b2", "main_gain", "tail_gain", "u_max", "tc",
    "main_lag", "main_decay", "tail_lag", "tail_decay", "cross", "kc", "T0", "Tp", "cr_motor_decay",
    "cr_lag_decay", "cr_motor_mean", "cr_lag_mean", "friction", "B1_yaw", "B2_yaw", "B1_pitch", "B2_pitch",
)  # fmt: skip


def held_voltages(v_tail, v_main, tail_limit, main_limit):
    """A controller's own voltages (one that commands them) held to the motors' limits: (u_tail, u_main,
    sat_tail, sat_main) — saturated where held at a limit."""
    u_tail = min(max(v_tail, -tail_limit), tail_limit)
    u_main = min(max(v_main, -main_limit), main_limit)
    return u_tail, u_main, abs(u_tail) >= tail_limit, abs(u_main) >= main_limit


def motor_voltage(tau, lag, tc, tau_wanted, gain, u_max):
    """The voltage that drives a motor's rotor from tau toward ``tau_wanted`` — as a lag of time constant
    tc would (motor-lag compensation, tc > 0), or the static inversion tau_wanted / gain — clipped to
    +-u_max: (u, saturated)."""
    u = (tau + lag / tc * (tau_wanted - tau)) / gain if tc > 0.0 else tau_wanted / gain
    if -u_max <= u <= u_max:
        return u, False
    return (u_max if u > 0.0 else -u_max), True


def motor_advance(tau, gain, decay, u):
    """The motor's rotor value one control step on with u held: tau' = (k u - T0 tau)/T1, exactly."""
    target = gain * u
    return target + (tau - target) * decay


def cross_reaction(kc, T0, Tp, tau1, lag):
    """MR = kc T0/Tp tau1 + kc (1 - T0/Tp) L: the lead-lag kc (T0 s + 1)/(Tp s + 1) split in two parts."""
    return kc * T0 / Tp * tau1 + kc * (1.0 - T0 / Tp) * lag


def cross_targets(rotor, a1, b1, gain, t_m, Tp, tau1, u_main):
    """(c, d, A): tau1 tends to c; in rotor actuation tau1 and L are two cascaded lags toward c, tau1 - c
    = d e^{-t/T}, A = d T/(T - Tp); in torque actuation tau1 = c at once (the inverse moment curve)."""
    if not rotor:
        return inverse_moment_curve(u_main, a1, b1), 0.0, 0.0
    c = gain * u_main
    d = tau1 - c
    return c, d, (d * t_m / (t_m - Tp) if t_m != Tp else 0.0)


def cross_mean(kc, T0, Tp, motor_mean, lag_mean, c, d, a, lag):
    """The mean of MR over a step toward (c, d, A) (cross_targets) from the lag L, inputs held: with
    tau1(t) = c + d e^{-t/T} and L(t) = c + A e^{-t/T} + (L - c - A) e^{-t/Tp}, each exponential's mean weight
    (motor_mean, lag_mean: actuation._lag_mean) in the cross-reaction."""
    return cross_reaction(kc, T0, Tp, c + d * motor_mean, c + a * motor_mean + (lag - c - a) * lag_mean)


def cross_next(motor_decay, lag_decay, c, d, a, lag):
    """The cross-reaction model's (tau1, L) one step on toward (c, d, A), exactly for held inputs."""
    return c + d * motor_decay, c + a * motor_decay + (lag - c - a) * lag_decay


def friction_moment(B1, B2, rate):
    """The standard model's friction moment at an axis rate: B1 w + B2 sgn(w), sgn(0) = 0 (kernels/standard.py's
    viscous and Coulomb terms, its sgn law) — fed forward at the reference's rate, which is 0 exactly where
    the reference holds."""
    return B1 * rate + B2 * coulomb(0, 1.0, rate)


def actuate(R, v_yaw, v_pitch, pitch, rate_yaw, rate_pitch, main_tau, tail_tau, cr_tau1, cr_lag):
    """The plant's inputs for the controllers' outputs at the measured pitch and the references' rates
    (rate_yaw, rate_pitch: the friction feed-forward's): (u_tail, u_main, tail
    saturated, main saturated) and the state one step on (main_tau, tail_tau, cr_tau1, cr_lag). Pitch
    first: the cross-reaction feed-forward needs the main input of this step; the tail is asked for the
    mean of MR over the step (exact for held inputs), then the cross-reaction model advances; the motors'
    models advance where motor-lag compensation reads them."""
    (
        rotor,
        iy,
        ip,
        gravity,
        Mg,
        a1,
        b1,
        a2,
        b2,
        main_gain,
        tail_gain,
        u_max,
        tc,
        main_lag,
        main_decay,
        tail_lag,
        tail_decay,
        cross,
        kc,
        T0,
        Tp,
        cr_motor_decay,
        cr_lag_decay,
        cr_motor_mean,
        cr_lag_mean,
        friction,
        B1_yaw,
        B2_yaw,
        B1_pitch,
        B2_pitch,
    ) = R  # ROW
    m_pitch = ip * v_pitch
    if gravity != 0.0:
        m_pitch = m_pitch + gravity_moment(Mg, pitch)
    m_yaw = iy * v_yaw
    if friction != 0.0:  # the believed friction the reference's motion meets, a fraction of it
        m_yaw = m_yaw + friction * friction_moment(B1_yaw, B2_yaw, rate_yaw)
        m_pitch = m_pitch + friction * friction_moment(B1_pitch, B2_pitch, rate_pitch)
    u_main, sat_main = m_pitch, False
    if rotor != 0.0:
        tau = inverse_moment_curve(m_pitch, a1, b1)
        u_main, sat_main = motor_voltage(main_tau, main_lag, tc, tau, main_gain, u_max)
    if cross != 0.0:
        c, d, a = cross_targets(rotor != 0.0, a1, b1, main_gain, main_lag, Tp, cr_tau1, u_main)
        m_yaw += cross_mean(kc, T0, Tp, cr_motor_mean, cr_lag_mean, c, d, a, cr_lag)
        cr_tau1, cr_lag = cross_next(cr_motor_decay, cr_lag_decay, c, d, a, cr_lag)
    if rotor == 0.0:
        return m_yaw, m_pitch, False, False, main_tau, tail_tau, cr_tau1, cr_lag
    tau = inverse_moment_curve(m_yaw, a2, b2)
    u_tail, sat_tail = motor_voltage(tail_tau, tail_lag, tc, tau, tail_gain, u_max)
    if tc > 0.0:  # the motors' models: only motor-lag compensation reads them
        main_tau = motor_advance(main_tau, main_gain, main_decay, u_main)
        tail_tau = motor_advance(tail_tau, tail_gain, tail_decay, u_tail)
    return u_tail, u_main, sat_tail, sat_main, main_tau, tail_tau, cr_tau1, cr_lag
