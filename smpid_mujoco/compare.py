"""Physics model against analytic models: the same inputs through several plants, and how far apart they end.

Three plants separate the two kinds of difference (docs/comparison.md):

- ``mujoco`` vs ``rigid``: *engine error*. The rigid-body plant integrates the
  Euler-Lagrange equations of the very mass distribution MuJoCo compiles, with
  the same non-multibody terms, so what remains is how each integrates.
- ``rigid`` vs ``analytic``: *model difference*. The standard model leaves out
  the rigid-body terms (pitch-dependent yaw inertia, centrifugal and Coriolis
  coupling, the tail thrust's cos(pitch) lever).
- ``mujoco`` vs ``analytic``: both at once.

Open-loop profiles start at rest at a pitch trim (0.2 rad) with the rotors spun
up, excite pitch through the main rotor and yaw through the tail rotor, and
feed the tail the moment that cancels the main rotor's cross-reaction, so the
beam stays inside the MuJoCo model's joint ranges. All stay within the
actuation's limits. A closed-loop scenario (default ``paper``) and a user's
inputs CSV can be compared the same way, and a measured CSV (t, yaw, pitch)
joins as one more trace.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .config import override, to_dict
from .engines.loop import simulate
from .errors import InputError
from .inputs import InputSequence, read_columns
from .plants.base import InitialState
from .rotor import cross_reaction_split, main_rotor_for_moment, tail_rotor_for_moment
from .scenarios import Scenario
from .trajectory import Trajectory

PROFILES = ("steps", "chirp", "prbs")
DEFAULT_PLANTS = ("mujoco", "rigid", "analytic")
IDENTIFIED_MODEL_PLANTS = ("mujoco", "analytic")  # an identified model's forms (its rigid-body form is MuJoCo's)
TRIM_PITCH = 0.2  # rad
AXES = ("yaw", "pitch")


# ---- excitation shapes in [-1, 1] ----
def _steps(t: np.ndarray, _T: float) -> tuple[np.ndarray, np.ndarray]:
    p = np.select([t < 1, t < 4, t < 7], [0.0, 1.0, -1.0], 0.5)
    q = np.select([t < 2, t < 5, t < 8], [0.0, 1.0, -1.0], 0.0)
    return p, q


def _chirp(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    f0, f1 = 0.05, 1.0  # Hz, swept linearly over the run
    p = np.sin(2 * np.pi * (f0 * t + (f1 - f0) * t * t / (2 * T)))
    q = np.sin(2 * np.pi * (0.1 * t + 0.4 * t * t / (2 * T)))
    return p, q


def _prbs_bits(n: int, seed: int) -> np.ndarray:
    """n bits of the maximal-length 7-bit LFSR x^7 + x^6 + 1, from a non-zero seed."""
    state, bits = seed & 0x7F or 1, []
    for _ in range(n):
        bit = ((state >> 6) ^ (state >> 5)) & 1
        state = ((state << 1) | bit) & 0x7F
        bits.append(bit)
    return np.array(bits, dtype=float)


def _prbs(t: np.ndarray, _T: float) -> tuple[np.ndarray, np.ndarray]:
    hold = 0.5  # s per bit
    k = (t / hold).astype(int)
    n = int(k.max()) + 1
    return 2 * _prbs_bits(n, 0x5B)[k] - 1, 2 * _prbs_bits(n, 0x2D)[k] - 1


SHAPES = {"steps": _steps, "chirp": _chirp, "prbs": _prbs}


def _lag(u: np.ndarray, x0: float, decay: float) -> np.ndarray:
    """Exact samples of a unit first-order lag x' = (u - x)/T under zero-order-held u (decay = exp(-h/T))."""
    x = np.empty_like(u)
    xi = x0
    for i, ui in enumerate(u):
        x[i] = xi
        xi = ui + (xi - ui) * decay
    return x


def profile(name: str, scenario: Scenario) -> tuple[InputSequence, InitialState]:
    """Inputs (one row per control step, actuation units) and the trim state they start from."""
    p, run, actuation = scenario.params, scenario.run, scenario.plant.actuation
    h, n = run.control_period, run.n_steps
    t = np.arange(n) * h
    shape_p, shape_q = SHAPES[name](t, n * h)
    m1_trim = p.Mg * math.sin(TRIM_PITCH)
    tau1_trim = main_rotor_for_moment(p, m1_trim)
    mr_trim = p.kc * tau1_trim
    tau2_trim = tail_rotor_for_moment(p, mr_trim)
    initial = InitialState(
        yaw=0.0, pitch=TRIM_PITCH, main_rotor=tau1_trim, tail_rotor=tau2_trim, cross_reaction=mr_trim
    )
    if actuation == "torque":
        u_main = m1_trim + 0.025 * shape_p  # N*m
        tau1 = np.array([main_rotor_for_moment(p, m) for m in u_main])
        # MR = kc*T0/Tp*tau1 + kc*(1 - T0/Tp)*lag_Tp(tau1): the tail moment that cancels it, sample by sample
        mr = p.kc * p.T0 / p.Tp * tau1 + p.kc * (1 - p.T0 / p.Tp) * _lag(tau1, tau1_trim, math.exp(-h / p.Tp))
        u_tail = mr + 0.03 * shape_q
    else:
        g1, g2, t1 = p.main_motor_gain, p.tail_motor_gain, p.main_motor_lag
        u_main = tau1_trim / g1 + 0.2 * shape_p  # V
        volts0 = tau1_trim / g1
        lag_t = _lag(u_main, volts0, math.exp(-h / t1))
        lag_p = _lag(u_main, volts0, math.exp(-h / p.Tp))
        split = cross_reaction_split(p, "rotor")  # gains of -MR on the two lags of u_main
        mr = -(split["lag"][0] * lag_p + split["lead"][0] * lag_t)
        # The tail rotor value that gives M2 = MR, and the voltage that puts the lagging motor
        # there at the next sample: the exact inverse of its zero-order-hold step.
        tau2 = np.array([tail_rotor_for_moment(p, m) for m in mr])
        decay = math.exp(-h / p.tail_motor_lag)
        nxt = np.append(tau2[1:], tau2[-1])
        u_tail = (nxt - tau2 * decay) / (g2 * (1 - decay)) + 0.15 * shape_q
        u_main, u_tail = np.clip(u_main, -p.u_max, p.u_max), np.clip(u_tail, -p.u_max, p.u_max)
    seq = InputSequence(
        t=tuple(t.tolist()),
        u_tail=tuple(np.asarray(u_tail).tolist()),
        u_main=tuple(np.asarray(u_main).tolist()),
        source=f"profile:{name}",
    )
    return seq, initial


MODEL_PROFILE_MAIN = (0.7, 0.3)  # V: the main voltage of a cross-model profile, offset and amplitude
MODEL_PROFILE_TAIL = 0.4  # V: the tail voltage's amplitude about zero


def model_profile(name: str, scenario: Scenario) -> InputSequence:
    """Voltages for a comparison across models: the same for every model, each starting at its own rest.

    No model's trim can be used (each has its own); the main motor holds 0.7 +- 0.3 V, which lifts every
    model's beam, and the tail swings +-0.4 V about zero, within every model's limits.
    """
    run = scenario.run
    h, n = run.control_period, run.n_steps
    t = np.arange(n) * h
    shape_p, shape_q = SHAPES[name](t, n * h)
    offset, amplitude = MODEL_PROFILE_MAIN
    return InputSequence(
        t=tuple(t.tolist()),
        u_tail=tuple((MODEL_PROFILE_TAIL * shape_q).tolist()),
        u_main=tuple((offset + amplitude * shape_p).tolist()),
        source=f"profile:{name}",
    )


def compare_models(
    scenario: Scenario,
    models: tuple[str, ...],
    *,
    profiles: tuple[str, ...] = PROFILES,
    closed_loop: bool = True,
    tolerance: float = 1e-3,
    plants: tuple[str, ...] = ("analytic",),
    inputs: InputSequence | None = None,
    measured: Trace | None = None,
) -> Comparison:
    """The same voltages (and the same closed loop) through several models' forms, every pair measured.

    ``inputs``: the user's own voltages (rotor actuation: volts), run through every form as the profiles
    are; ``measured``: the machine's trace of that run (else of the closed loop), compared with each form.

    Each model starts at its own rest with its rotors off; pitch is measured from that rest (the project's
    convention), so the traces are comparable although the machines hang at different angles. With one
    plant the traces are named by model, with several by ``model/plant``; every model must have every plant
    (an identified model has IDENTIFIED_MODEL_PLANTS).
    """
    from .trms import MODELS

    for m in models:
        if m not in MODELS:
            raise InputError("--models", f"unknown model {m!r}; allowed: {', '.join(MODELS)}")
    if len(set(models)) != len(models) or len(models) < 2:
        raise InputError("--models", "name two or more models, each once")
    if not plants or len(set(plants)) != len(plants):
        raise InputError("--plants", "name each plant once")
    if "second-order" in plants:
        raise InputError(
            "--plants", "the second-order plant has no TRMS model; allowed with --models: mujoco, rigid, analytic"
        )
    for m in models:
        _check_forms(m, plants)
    forms = [(m, kind) for m in models for kind in plants]

    def label(m: str, kind: str) -> str:
        return m if len(plants) == 1 else f"{m}/{kind}"

    # open loop nothing holds yaw (the standard model's cross-reaction turns it by several radians in 10 s):
    # the widest angle bound lets every profile run its full length
    base = {"initial": to_dict(InitialState(yaw=0.0, pitch=0.0)), "run": {"max_abs_angle": 1e3}}

    def open_loop(name: str, seq: InputSequence) -> Case:
        runs = [simulate(override(scenario, {**base, "plant": _model_plant(m, kind)}), inputs=seq) for m, kind in forms]
        return Case(name, [_trace(label(m, kind), tr) for (m, kind), tr in zip(forms, runs)])

    cases = [open_loop(name, model_profile(name, scenario)) for name in profiles]
    if inputs is not None:
        cases.append(open_loop(f"inputs:{inputs.source}", inputs))
    if closed_loop:
        traces = [
            _trace(label(m, kind), simulate(override(scenario, {"plant": _model_plant(m, kind)}))) for m, kind in forms
        ]
        cases.append(Case(f"closed-loop:{scenario.name}", traces))
    _attach_measured(cases, measured)
    return Comparison(cases, tolerance, _pairs(cases, tolerance), "rotor")


def _attach_measured(cases: list[Case], measured: Trace | None) -> None:
    """The measurement joins the user's own run: their inputs, else the closed loop (the last case)."""
    if measured is None:
        return
    if not cases:
        raise InputError("--measured", "needs something to compare with: --inputs, a profile or a closed loop")
    own = next((c for c in cases if c.name.startswith("inputs:")), cases[-1])
    own.traces.append(measured)


def _pairs(cases: list[Case], tolerance: float) -> list[dict]:
    """Every pair of traces of every case, per axis: how far apart they end (:func:`deviation`)."""
    pairs = []
    for case in cases:
        for a, b in itertools.combinations(case.traces, 2):
            for axis, d in deviation(a, b, tolerance).items():
                pairs.append({"a": a.label, "b": b.label, "profile": case.name, "axis": axis, **d})
    return pairs


def _check_forms(model: str, plants: tuple[str, ...]) -> None:
    """Every plant named is a form the model has (an identified model: IDENTIFIED_MODEL_PLANTS)."""
    if model == "standard":
        return
    wrong = [p for p in plants if p not in IDENTIFIED_MODEL_PLANTS]
    if wrong:
        allowed = ", ".join(IDENTIFIED_MODEL_PLANTS)
        raise InputError("--plants", f"the {model} model has no {wrong[0]} form; allowed: {allowed}")


def _model_plant(model: str, kind: str) -> dict:
    return {"kind": kind, "actuation": "rotor", "model": model}


# ---- traces and their deviations ----
@dataclass
class Trace:
    label: str
    t: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    info: dict = field(default_factory=dict)
    trajectory: Trajectory | None = None


@dataclass
class Case:
    """One set of identical inputs (a profile, a user's inputs, or a closed-loop scenario) and its traces."""

    name: str
    traces: list[Trace]


def read_measured(path: str) -> Trace:
    c = read_columns(path, ("t", "yaw", "pitch"), "--measured")
    return Trace("measured", np.array(c["t"]), np.array(c["yaw"]), np.array(c["pitch"]), {"source": path})


def deviation(a: Trace, b: Trace, tolerance: float) -> dict[str, dict]:
    """Per axis: RMS, max |a - b|, final a - b, first time |a - b| > tolerance, over the common time span.

    Where the traces share no sample (one of them diverged at once) every figure is None.
    """
    t = a.t
    if len(a.t) == 0 or len(b.t) == 0:
        inside = np.zeros(len(t), dtype=bool)
    else:
        inside = (t >= max(a.t[0], b.t[0])) & (t <= min(a.t[-1], b.t[-1]))
    t = t[inside]
    if len(t) == 0:
        return {axis: dict.fromkeys(("rms", "max_abs", "final", "t_exceed")) for axis in AXES}
    out = {}
    for axis in AXES:
        va = getattr(a, axis)[inside]
        vb = np.interp(t, b.t, getattr(b, axis)) if b.t is not a.t else getattr(b, axis)[inside]
        d = va - vb
        over = np.nonzero(np.abs(d) > tolerance)[0]
        out[axis] = {
            "rms": float(np.sqrt(np.mean(d * d))),
            "max_abs": float(np.max(np.abs(d))),
            "final": float(d[-1]),
            "t_exceed": float(t[over[0]]) if len(over) else None,
        }
    return out


def _trace(label: str, tr: Trajectory) -> Trace:
    plant = tr.meta["plant"]
    info = {
        "integrator": plant["integrator"],
        "physics_step": plant["physics_step"],
        "steps": len(tr),
        "diverged": tr.diverged,
    }
    return Trace(label, tr["t"], tr["yaw"], tr["pitch"], info, tr)


def run_case(
    name: str, scenario: Scenario, plants: tuple[str, ...], inputs: InputSequence | None, initial: InitialState | None
) -> Case:
    traces = []
    for kind in plants:
        changes: dict = {"plant": {"kind": kind}}
        if initial is not None:
            changes["initial"] = to_dict(initial)
        traces.append(_trace(kind, simulate(override(scenario, changes), inputs=inputs)))
    return Case(name, traces)


@dataclass
class Comparison:
    cases: list[Case]
    tolerance: float
    pairs: list[dict]
    actuation: str

    def plants(self) -> dict[str, dict]:
        out = {}
        for case in self.cases:
            for tr in case.traces:
                out.setdefault(tr.label, {k: tr.info[k] for k in ("integrator", "physics_step") if k in tr.info})
        return out

    def diverged(self) -> list[tuple[str, str, dict]]:
        """(case, plant, meta["diverged"]) of every trace whose run did not finish."""
        return [
            (c.name, tr.label, tr.info["diverged"]) for c in self.cases for tr in c.traces if tr.info.get("diverged")
        ]

    def to_json(self) -> dict:
        return {
            "actuation": self.actuation,
            "tolerance": self.tolerance,
            "plants": self.plants(),
            "pairs": self.pairs,
            "diverged": [{"case": c, "plant": p, **d} for c, p, d in self.diverged()],
        }


def compare(
    scenario: Scenario,
    *,
    plants: tuple[str, ...] | None = None,
    profiles: tuple[str, ...] = PROFILES,
    inputs: InputSequence | None = None,
    closed_loop: bool = True,
    measured: Trace | None = None,
    tolerance: float = 1e-3,
) -> Comparison:
    """Run every case through every plant and measure every pair (module docstring).

    ``plants`` defaults to DEFAULT_PLANTS on the standard model and to both forms of an identified one."""
    if plants is None:
        plants = DEFAULT_PLANTS if scenario.plant.model == "standard" else IDENTIFIED_MODEL_PLANTS
    if not plants:
        raise InputError("--plants", "name at least one plant")
    model = scenario.plant.model
    _check_forms(model, plants)
    cases = []
    for name in profiles:
        if model == "standard":  # from the standard model's trim, with inputs that keep it there on average
            seq, initial = profile(name, scenario)
        else:  # an identified model: the cross-model voltages, from its rest
            seq, initial = model_profile(name, scenario), None
        cases.append(run_case(name, scenario, plants, seq, initial))
    if inputs is not None:
        cases.append(run_case(f"inputs:{inputs.source}", scenario, plants, inputs, None))
    if closed_loop:
        cases.append(run_case(f"closed-loop:{scenario.name}", scenario, plants, None, None))
    _attach_measured(cases, measured)
    pairs = _pairs(cases, tolerance)
    return Comparison(cases, tolerance, pairs, scenario.plant.actuation)


# ---- reports ----
def _fmt(v) -> str:
    return "-" if v is None else f"{v:.3g}"


def format_table(c: Comparison) -> str:
    head = ("profile", "a", "b", "axis", "rms [rad]", "max [rad]", "final [rad]", f"t > {c.tolerance:g} [s]")
    rows = [head] + [
        (
            p["profile"],
            p["a"],
            p["b"],
            p["axis"],
            _fmt(p["rms"]),
            _fmt(p["max_abs"]),
            _fmt(p["final"]),
            _fmt(p["t_exceed"]),
        )
        for p in c.pairs
    ]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = [
        "  ".join(cell.ljust(w) if i < 4 else cell.rjust(w) for i, (cell, w) in enumerate(zip(r, widths))) for r in rows
    ]
    plants = ", ".join(
        f"{k}: {v.get('integrator')} at {v.get('physics_step'):g} s" for k, v in c.plants().items() if "integrator" in v
    )
    return "\n".join([f"actuation {c.actuation}; {plants}"] + lines)


def format_markdown(c: Comparison, scenario: Scenario) -> str:
    out = [
        f"# Model comparison ({c.actuation} actuation)",
        "",
        f"Scenario `{scenario.name}`, {scenario.run.duration:g} s, control period "
        f"{scenario.run.control_period:g} s. Tolerance for the first-exceedance time: {c.tolerance:g} rad.",
        "",
        "| plant | integrator | physics step [s] |",
        "|---|---|---|",
    ]
    out += [f"| {k} | {v['integrator']} | {v['physics_step']:g} |" for k, v in c.plants().items() if "integrator" in v]
    for case in c.cases:
        out += [
            "",
            f"## {case.name}",
            "",
            "| a | b | axis | rms [rad] | max [rad] | final [rad] | first > tol [s] |",
            "|---|---|---|---|---|---|---|",
        ]
        out += [
            f"| {p['a']} | {p['b']} | {p['axis']} | {_fmt(p['rms'])} | {_fmt(p['max_abs'])} | "
            f"{_fmt(p['final'])} | {_fmt(p['t_exceed'])} |"
            for p in c.pairs
            if p["profile"] == case.name
        ]
    return "\n".join(out) + "\n"


def replace_terms(scenario: Scenario, **terms: bool) -> Scenario:
    """The scenario with some rigid-body terms switched (for the ablation)."""
    return dataclasses.replace(scenario, rigid=dataclasses.replace(scenario.rigid, **terms))


# ---- the convergence study (scripts/convergence.py prints it) ----
CONVERGENCE_CONTROL = 0.01  # s: a control period that timesteps from 10 ms to 0.25 ms divide


def convergence_study(integrators, steps, duration: float = 10.0) -> dict:
    """MuJoCo's engine error against timestep: max |yaw, pitch deviation| from DOP853 on the rigid-body equations.

    The chirp profile in torque actuation at a 10 ms control period; Coulomb friction and Kgy off, so that
    what is measured is MuJoCo integrating the equations it shares with the rigid-body plant.
    """
    import time

    from scipy.integrate import solve_ivp

    from .plants.mujoco_plant import MujocoPlant
    from .plants.rigid import RigidBodyPlant
    from .scenarios import load

    h_c = CONVERGENCE_CONTROL
    sc = load(
        "paper",
        [
            {
                "plant": {"friction": "none"},
                "params": {"Kgy": 0.0},
                "run": {"duration": duration, "control_period": h_c, "physics_step": h_c},
            }
        ],
    )
    p = sc.params
    inputs, initial = profile("chirp", sc)

    plant = RigidBodyPlant(p, "torque", h_c, friction="none")
    plant.reset(initial)
    x = list(plant.state)
    ref = []
    for u1, u2 in zip(inputs.u_main, inputs.u_tail):
        ref.append((x[2], x[0]))
        # torque mode: held rotor values, and the lead term's jump with tau1 (plants/analytic.py)
        tau1 = main_rotor_for_moment(p, u1)
        x[6] += p.kc * p.T0 / p.Tp * (tau1 - x[4])
        x[4], x[5] = tau1, tail_rotor_for_moment(p, u2)
        sol = solve_ivp(
            lambda _t, y, a, b: plant.derivatives(y, a, b),
            (0.0, h_c),
            x,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            args=(u1, u2),
        )
        x = list(sol.y[:, -1])
    ref = np.array(ref)

    rows = []
    for integrator in integrators:
        for h in steps:
            m = MujocoPlant(p, "torque", h, friction="none", integrator=integrator)
            m.reset(initial)
            got = []
            t0 = time.perf_counter()
            for u1, u2 in zip(inputs.u_main, inputs.u_tail):
                got.append(m.observe()[:2])
                m.step(u2, u1, h_c)
            wall = time.perf_counter() - t0
            dev = np.abs(np.array(got) - ref).max(axis=0)
            rows.append(
                {
                    "integrator": integrator,
                    "step": h,
                    "yaw": float(dev[0]),
                    "pitch": float(dev[1]),
                    "wall_per_s": wall / duration,
                }
            )
    return {"rows": rows, "yaw_span": float(np.ptp(ref[:, 0])), "pitch_span": float(np.ptp(ref[:, 1]))}
