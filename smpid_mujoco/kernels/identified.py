"""The identified TRMS models behind one interface, and their voltage actuation (ModelVoltages).

``code`` names the model (CODES: 1 rotondo2013, 2 tastemirov2017, in MODELS order); each model's kernel
module (kernels/rotondo2013.py, kernels/tastemirov2017.py) holds its equations and the functions of
INTERFACE, ``K`` its constants; every state is a 6-tuple in the model's own order (``index`` says where
yaw, pitch, their rates and the two rotors sit). INTERFACE's functions here take the code first and call
that model's own: one dispatch, generated once for every operation (a new model adds no branch). The actuation
is actuation.ModelVoltages's arithmetic (its docstring gives the three model-based additions); its
estimate of the model's state, the body measured and the rotors integrated, goes in and comes out.
"""

from __future__ import annotations

import math
from importlib import import_module

from .bounds import stop

# the identified models' kernels, by module name, in code order (1, 2, ...): a new identified model is its
# kernel module of this package, with the interface below, and its name in this line
NAMES = ("rotondo2013", "tastemirov2017")
MODELS = tuple(import_module(f".{n}", __package__) for n in NAMES)
globals().update(zip(NAMES, MODELS))  # (the dispatch below calls each by its module's name)
CODES = {n: code for code, n in enumerate(NAMES, start=1)}

# the interface every identified model's kernel has: name -> (its arguments after the code, what it gives)
INTERFACE = {
    "index": ("", "where (yaw, yaw rate, pitch, pitch rate, tail rotor, main rotor) sit in the model's state"),
    "rest": ("K", "the pitch at which the beam rests with the motors off [rad above horizontal]"),
    "limits": ("K", "(|u_tail|, |u_main|) limits [V]"),
    "derivatives": ("K, x, u_tail, u_main, q_yaw, q_pitch", "the model's x' (voltages [V], external moments [N*m])"),
    "voltages_for": ("K, m_tail, m_main", "the held voltages whose settled rotors give the thrust moments"),
    "settled_speeds": ("K, u_tail, u_main", "(tail, main) rotor speeds settled under held voltages"),
    "rest_state": ("K, pitch, u_tail, u_main", "the state resting at pitch (above horizontal) with held voltages"),
    "inertias": ("K, pitch", "(yaw, pitch) nominal inertias at pitch above horizontal [kg*m^2]"),
}


def _dispatch(name: str, args: str, doc: str):
    """``name(code, *args)``: model ``code``'s own ``name`` — the one dispatch, written here once for every
    operation and every model of MODELS (compiled from this file's text: numba compiles and caches it as a
    function of this module)."""
    lines = [f"def {name}(code{', ' if args else ''}{args}):"]
    for code, model in enumerate(MODELS, start=1):
        call = f"{model.__name__.rsplit('.', 1)[1]}.{name}({args})"
        lines.append(f"    if code == {code}:\n        return {call}" if code < len(MODELS) else f"    return {call}")
    namespace = {}
    exec(compile("\n".join(lines) + "\n", __file__, "exec"), globals(), namespace)  # noqa: S102
    f = namespace[name]
    f.__doc__ = f"{doc[0].upper()}{doc[1:]} (of the model ``code`` names: CODES)."
    return f


index, rest, limits, derivatives, voltages_for, settled_speeds, rest_state, inertias = (
    _dispatch(name, args, doc) for name, (args, doc) in INTERFACE.items()
)


def rk4(code, K, x, u_tail, u_main, q_yaw, q_pitch, h):
    """One classical fourth-order Runge-Kutta step of the model, inputs held: (x one step on, failed) —
    failed: a stage's pitch reached the model's trigonometry infinite (kernels.standard.rk4 says why)."""
    half = 0.5 * h
    a = derivatives(code, K, x, u_tail, u_main, q_yaw, q_pitch)
    x2 = (x[0] + half * a[0], x[1] + half * a[1], x[2] + half * a[2], x[3] + half * a[3], x[4] + half * a[4],
          x[5] + half * a[5])  # fmt: skip
    b = derivatives(code, K, x2, u_tail, u_main, q_yaw, q_pitch)
    x3 = (x[0] + half * b[0], x[1] + half * b[1], x[2] + half * b[2], x[3] + half * b[3], x[4] + half * b[4],
          x[5] + half * b[5])  # fmt: skip
    c = derivatives(code, K, x3, u_tail, u_main, q_yaw, q_pitch)
    x4 = (x[0] + h * c[0], x[1] + h * c[1], x[2] + h * c[2], x[3] + h * c[3], x[4] + h * c[4], x[5] + h * c[5])
    d = derivatives(code, K, x4, u_tail, u_main, q_yaw, q_pitch)
    ip = index(code)[2]
    failed = math.isinf(x[ip]) or math.isinf(x2[ip]) or math.isinf(x3[ip]) or math.isinf(x4[ip])
    h6 = h / 6.0
    return (
        x[0] + h6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]),
        x[1] + h6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]),
        x[2] + h6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2]),
        x[3] + h6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3]),
        x[4] + h6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4]),
        x[5] + h6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5]),
    ), failed


def advance(code, K, x, u_tail, u_main, q_yaw, q_pitch, h, n, low, high):
    """The model over one control period: ``n`` RK4 steps of ``h`` with the inputs held, the beam stopped at
    its mechanical pitch stops [low, high] after each: (x, failed). The identified plant, the lanes and the
    vector environment advance through this."""
    failed = False
    ip = index(code)[2]
    for _ in range(n):
        x, failed_now = rk4(code, K, x, u_tail, u_main, q_yaw, q_pitch, h)
        failed = failed or failed_now
        if not low <= x[ip] <= high:  # the beam at a stop
            x = stopped(code, x, low, high)
    return x, failed


def replaced(x, i, v):
    """x with x[i] = v (a 6-tuple)."""
    return (v if i == 0 else x[0], v if i == 1 else x[1], v if i == 2 else x[2], v if i == 3 else x[3],
            v if i == 4 else x[4], v if i == 5 else x[5])  # fmt: skip


def stopped(code, x, low, high):
    """x with the beam at its mechanical pitch stops (kernels.bounds.stop on the pitch and its rate)."""
    _, _, ip, ipr, _, _ = index(code)
    angle, rate = stop(x[ip], x[ipr], low, high)
    return replaced(replaced(x, ip, angle), ipr, rate)


def gravity_moment(code, K, pitch):
    """The pitch moment that holds the beam still at ``pitch`` (above horizontal), motors off [N*m]: minus
    the nominal pitch inertia times the pitch acceleration of the rest state there."""
    i_pitch = index(code)[3]
    return -inertias(code, K, pitch)[1] * derivatives(code, K, rest_state(code, K, pitch, 0.0, 0.0), 0.0, 0.0, 0.0,
                                                      0.0)[i_pitch]  # fmt: skip


def measured(code, K, x, yaw, pitch, yaw_rate, pitch_rate):
    """The estimate x with the body state measured this step (pitch from rest)."""
    iy, iyr, ip, ipr, _, _ = index(code)
    x = replaced(x, iy, yaw)
    x = replaced(x, ip, rest(code, K) + pitch)
    x = replaced(x, iyr, yaw_rate)
    return replaced(x, ipr, pitch_rate)


def _yaw_acceleration(code, K, x, u_main, w_tail):
    iy, iyr, ip, ipr, it, im = index(code)
    return derivatives(code, K, replaced(x, it, w_tail), 0.0, u_main, 0.0, 0.0)[iyr]


def tail_for(code, K, x, inertia_yaw, m_yaw, u_main, pitch):
    """The tail thrust moment that gives the yaw moment m_yaw on top of everything else the model predicts.

    Everything else: the yaw acceleration at the estimate with the tail rotor stopped, times the nominal yaw
    inertia. The tail's own moment reaches yaw through the model's lever (l_t cos psi in both identified
    models), measured as the yaw moment of a probe thrust moment over that moment."""
    rest_acceleration = _yaw_acceleration(code, K, x, u_main, 0.0)
    probe = 0.01  # N*m: a thrust moment well inside every model's range
    u_tail, u_main_probe = voltages_for(code, K, probe, 0.0)
    w_probe = rest_state(code, K, rest(code, K) + pitch, u_tail, u_main_probe)
    w_tail = w_probe[index(code)[4]]
    lever = inertia_yaw * (_yaw_acceleration(code, K, x, u_main, w_tail) - rest_acceleration) / probe
    if lever == 0.0:  # the tail has no lever on yaw here (the beam upright: cos psi = 0): no thrust can help
        return 0.0
    return (m_yaw - inertia_yaw * rest_acceleration) / lever


def lead(code, K, x, u_tail, u_main, target_tail, target_main, lag):
    """Voltages that ask each rotor for w' = (w* - w)/Tc (the rotor equations are affine in the voltage)."""
    it, im = index(code)[4], index(code)[5]
    base = derivatives(code, K, x, u_tail, u_main, 0.0, 0.0)
    out_tail, out_main = u_tail, u_main
    slope = derivatives(code, K, x, u_tail + 1.0, u_main, 0.0, 0.0)[it] - base[it]
    if slope != 0.0:
        out_tail = u_tail + ((target_tail - x[it]) / lag - base[it]) / slope
    slope = derivatives(code, K, x, u_tail, u_main + 1.0, 0.0, 0.0)[im] - base[im]
    if slope != 0.0:
        out_main = u_main + ((target_main - x[im]) / lag - base[im]) / slope
    return out_tail, out_main


def actuate(code, K, inertia_yaw, inertia_pitch, gravity, cross, lag, dt, x, v_yaw, v_pitch, pitch):
    """The voltages for the controllers' outputs v_yaw, v_pitch at the measured pitch (from rest), and the
    estimate one step on: (u_tail, u_main, tail saturated, main saturated, x)."""
    tail_limit, main_limit = limits(code, K)
    r = rest(code, K)
    m_pitch = inertia_pitch * v_pitch
    if gravity:  # the model's own gravity moment at the measured pitch
        m_pitch += gravity_moment(code, K, r + pitch)
    m_yaw = inertia_yaw * v_yaw
    if cross:
        u_main = voltages_for(code, K, 0.0, m_pitch)[1]
        u_main = max(-main_limit, min(main_limit, u_main))
        m_yaw = tail_for(code, K, x, inertia_yaw, m_yaw, u_main, pitch)
    u_tail, u_main = voltages_for(code, K, m_yaw, m_pitch)
    if lag > 0.0:
        settled = rest_state(code, K, r + pitch, u_tail, u_main)
        i = index(code)
        u_tail, u_main = lead(code, K, x, u_tail, u_main, settled[i[4]], settled[i[5]], lag)
    tail_sat, main_sat = abs(u_tail) > tail_limit, abs(u_main) > main_limit
    if tail_sat:
        u_tail = math.copysign(tail_limit, u_tail)
    if main_sat:
        u_main = math.copysign(main_limit, u_main)
    if cross or lag > 0.0:  # advance the rotor estimate over the step
        x = rk4(code, K, x, u_tail, u_main, 0.0, 0.0, dt)[0]
    return u_tail, u_main, tail_sat, main_sat, x
