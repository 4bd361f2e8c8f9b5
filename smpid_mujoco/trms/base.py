"""What a TRMS model offers, and the characteristics computed from it — never typed.

A model gives its right-hand side in voltage (``rotor``) actuation, the state
in which it rests at a pitch with held voltages (rates zero, rotors and every
other internal state settled), where yaw and pitch sit in its state, and its
nominal inertias. Everything :func:`characteristics` reports is then computed
from those equations alone, the same way for every model:

- rest pitch: the root of the pitch acceleration with both motors off;
- pitch natural frequency and damping ratio at rest: from the eigenvalues of the
  pitch subsystem linearised there (central differences);
- static main / tail moment at 1 V: the nominal inertia times the change of the
  axis's acceleration when that motor holds 1 V (its rotor settled);
- settled cross-reaction on yaw at 1 V main: the yaw moment (nominal yaw inertia
  times yaw acceleration) once the main rotor has settled at 1 V and the beam at
  the pitch where it then rests, tail off;
- the tail voltage that holds the beam 10°, 20° and 26° above rest: both
  accelerations zero, solved by Newton's method on (u_tail, u_main), or none
  within the motor limit.

Pitch is reported from the model's own rest position (the project's convention
for every model's outputs), the rest angle above horizontal alongside.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..kernels.rotor import settled_speed  # noqa: F401 - re-exported: the models' motors' steady state

State = Sequence[float]


@dataclass(frozen=True)
class Model:
    """One TRMS model: its name, source, parameter set and equations (voltage inputs, yaw first)."""

    name: str
    citation: str
    params_class: type
    # params -> f(x, u_tail, u_main[, q_yaw, q_pitch]): voltages, and external axis moments [N*m] (default 0)
    derivatives: Callable[[object], Callable[..., Sequence[float]]]
    rest_state: Callable[[object, float, float, float], list[float]]  # (params, pitch, u_tail, u_main) -> x
    index: dict[str, int]  # positions of yaw, yaw_rate, pitch, pitch_rate in the state
    inertias: Callable[[object, float], tuple[float, float]]  # (params, pitch) -> (yaw, pitch) inertia
    voltage_limits: Callable[[object], tuple[float, float]]  # params -> (|u_tail|, |u_main|) limits [V]
    rest_pitch: Callable[[object], float] | None = None  # params -> rest above horizontal, where known in closed form
    rotors: tuple[tuple[str, int], ...] = ()  # (internal name, index in the state) of the rotor states
    voltages_for: Callable[[object, float, float], tuple[float, float]] | None = None  # (p, m_tail, m_main) -> V
    thrusts: Callable[[object, float, float], tuple[float, float]] | None = None  # (p, tail, main rotor) -> N
    rotor_unit: str = ""  # the unit of the rotor states, where the model has one ("" -> "<name> rotor unit")
    # params -> (main, tail) thrust lever arms [m]: where the machine is drawn with its rotors
    lever_arms: Callable[[object], tuple[float, float]] = lambda p: (p.l_m, p.l_t)
    kernel: int = 0  # kernels.identified.CODES: the model's equations as kernels (0: the standard model's own)
    constants: Callable[[object], tuple[float, ...]] | None = None  # params -> the kernel's constants
    # the parameters that differ from machine to machine of this model (identified, not measured: inertias,
    # motor gains, thrust and drag coefficients, frictions, gravity and coupling moments) — what a campaign of
    # an uncertain machine draws (smpid_mujoco/bench/tasks.py: +-20 %, each keeping its sign); not the geometry
    uncertain: tuple[str, ...] = ()

    @property
    def rotor_state_unit(self) -> str:
        return self.rotor_unit or f"{self.name} rotor unit"


def _accelerations(model: Model, params, pitch: float, u_tail: float, u_main: float) -> tuple[float, float]:
    f = model.derivatives(params)
    dx = f(model.rest_state(params, pitch, u_tail, u_main), u_tail, u_main)
    return dx[model.index["yaw_rate"]], dx[model.index["pitch_rate"]]


def _root(g: Callable[[float], float], x0: float, step: float = 1e-6, tol: float = 1e-13) -> float:
    """Newton's method with a central-difference slope (the functions here are smooth near their roots)."""
    x = x0
    for _ in range(100):
        gx = g(x)
        slope = (g(x + step) - g(x - step)) / (2 * step)
        if slope == 0.0:
            break
        dx = gx / slope
        x -= dx
        if abs(dx) < tol:
            return x
    raise ArithmeticError("no root found")


def gravity_moment(model: Model, params, pitch: float) -> float:
    """The pitch moment that holds the beam still at ``pitch`` (above horizontal) with the motors off [N*m]:
    minus the nominal pitch inertia times the pitch acceleration of the model's rest state there."""
    return -model.inertias(params, pitch)[1] * _accelerations(model, params, pitch, 0.0, 0.0)[1]


def rest_pitch(model: Model, params) -> float:
    """The pitch at which the beam rests with both motors off [rad above horizontal]."""
    return _root(lambda psi: _accelerations(model, params, psi, 0.0, 0.0)[1], 0.0)


def pitch_oscillation(model: Model, params, pitch: float) -> tuple[float, float]:
    """(natural frequency [rad/s], damping ratio) of the pitch subsystem linearised at rest at ``pitch``."""
    f = model.derivatives(params)
    i, iv = model.index["pitch"], model.index["pitch_rate"]
    x0 = model.rest_state(params, pitch, 0.0, 0.0)
    h = 1e-6

    def dpitch_rate(k: int, d: float) -> float:
        x = list(x0)
        x[k] += d
        return f(x, 0.0, 0.0)[iv]

    a = (dpitch_rate(i, h) - dpitch_rate(i, -h)) / (2 * h)  # d(psi'')/d(psi)
    b = (dpitch_rate(iv, h) - dpitch_rate(iv, -h)) / (2 * h)  # d(psi'')/d(psi')
    # psi'' = a psi + b psi': s^2 - b s - a = 0, s^2 + 2 zeta w s + w^2
    w = math.sqrt(-a)
    return w, -b / (2 * w)


def hold_voltages(model: Model, params, pitch: float) -> tuple[float, float] | None:
    """(u_tail, u_main) that hold the beam at rest at ``pitch``, or None if beyond the motor limit."""
    u = [0.0, 0.5]
    h = 1e-7
    for _ in range(100):
        r = _accelerations(model, params, pitch, *u)
        jac = []
        for k in range(2):
            up, dn = list(u), list(u)
            up[k] += h
            dn[k] -= h
            rp, rn = _accelerations(model, params, pitch, *up), _accelerations(model, params, pitch, *dn)
            jac.append([(rp[j] - rn[j]) / (2 * h) for j in range(2)])
        (a, c), (b, d) = jac  # columns: d r / d u_tail, d r / d u_main
        det = a * d - b * c
        du_tail = (r[0] * d - b * r[1]) / det
        du_main = (a * r[1] - c * r[0]) / det
        u = [u[0] - du_tail, u[1] - du_main]
        if abs(du_tail) + abs(du_main) < 1e-13:
            break
    tail_limit, main_limit = model.voltage_limits(params)
    return (u[0], u[1]) if abs(u[0]) <= tail_limit and abs(u[1]) <= main_limit else None


def characteristics(model: Model, params=None) -> dict:
    """The equivalent characteristics of ``model`` (module docstring), computed from its equations."""
    p = params if params is not None else model.params_class()
    rest = rest_pitch(model, p)
    w, zeta = pitch_oscillation(model, p, rest)
    i_yaw, i_pitch = model.inertias(p, rest)
    acc0 = _accelerations(model, p, rest, 0.0, 0.0)
    main = _accelerations(model, p, rest, 0.0, 1.0)
    tail = _accelerations(model, p, rest, 1.0, 0.0)
    lifted = _root(lambda psi: _accelerations(model, p, psi, 0.0, 1.0)[1], rest)  # where 1 V main holds the beam
    cross = model.inertias(p, lifted)[0] * _accelerations(model, p, lifted, 0.0, 1.0)[0]
    holds = {}
    for deg in (10, 20, 26):
        v = hold_voltages(model, p, rest + math.radians(deg))
        holds[f"hold_{deg}deg"] = None if v is None else {"u_tail": v[0], "u_main": v[1]}
    return {
        "model": model.name,
        "rest_pitch": rest,
        "pitch_frequency": w,
        "pitch_damping_ratio": zeta,
        "main_moment_1V": i_pitch * (main[1] - acc0[1]),
        "tail_moment_1V": i_yaw * (tail[0] - acc0[0]),
        "cross_reaction_1V": cross,
        "yaw_inertia": i_yaw,
        **holds,
    }


def format_characteristics(rows: list[dict], models: dict[str, Model]) -> str:
    """The characteristics as a text table, one column per model."""

    def signed(x: float, digits: int) -> str:
        text = f"{x:+.{digits}f}"
        return text[1:] if float(text) == 0.0 else text  # no "-0.000" for a figure that rounds to zero

    def hold(v) -> str:
        return "none within the limit" if v is None else f"{signed(v['u_tail'], 3)} V (main {v['u_main']:.3f} V)"

    lines = [
        ("rest pitch above horizontal [rad]", lambda r: f"{r['rest_pitch']:.4f}"),
        ("pitch natural frequency at rest [rad/s]", lambda r: f"{r['pitch_frequency']:.4f}"),
        ("pitch damping ratio at rest", lambda r: f"{r['pitch_damping_ratio']:.4f}"),
        ("static main moment at 1 V [N*m]", lambda r: f"{r['main_moment_1V']:.4f}"),
        ("static tail moment at 1 V [N*m]", lambda r: f"{r['tail_moment_1V']:.4f}"),
        ("settled cross-reaction on yaw, 1 V main [N*m]", lambda r: signed(r["cross_reaction_1V"], 4)),
        ("yaw inertia at rest [kg*m^2]", lambda r: f"{r['yaw_inertia']:.4f}"),
        *(
            (f"tail voltage holding {deg} deg above rest", lambda r, d=deg: hold(r[f"hold_{d}deg"]))
            for deg in (10, 20, 26)
        ),
    ]
    head = [("", *(r["model"] for r in rows))]
    body = [(label, *(fmt(r) for r in rows)) for label, fmt in lines]
    table = head + body
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    text = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in table]
    text += [f"{name}: {m.citation}" for name, m in models.items()]
    return "\n".join(text)
