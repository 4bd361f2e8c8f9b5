"""What a fit fits: experiments (open-loop voltages and the angles measured), the parameters chosen and
their bounds, and the one residual both solvers minimise.

An experiment is a pair of CSV files in the conventions of ``simulate --inputs`` and ``compare
--measured``: ``t, u_main, u_tail`` (held between rows, in the actuation's unit: volts for ``rotor``)
and ``t, yaw, pitch`` [s, rad] (pitch from the model's rest, the project's convention). Both clocks
start at 0 and must end together (within one sample). Each experiment starts at rest at its first
measured angles, rotors off.

The residual of parameters x is, per experiment and axis, the simulated angle minus the measured one at
every measured time after 0 (the simulation at 1 control period, linearly interpolated), in rad,
concatenated experiment after experiment, yaw before pitch. Nothing is weighted or normalised, so the
residual's RMS is the fit's RMS angle error and both plants' fits are judged on the same numbers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..config import override, to_dict
from ..errors import InputError
from ..inputs import InputSequence, read_columns, read_inputs
from ..loop import simulate
from ..schema import Scenario


@dataclass(frozen=True)
class Experiment:
    """One open-loop experiment: the voltages applied and the angles measured."""

    inputs: InputSequence
    t: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    name: str

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def read_experiment(inputs_path: str, measured_path: str, option: str = "--measured") -> Experiment:
    """An experiment from its two files; logs of different lengths or clocks are an InputError."""
    inputs = read_inputs(inputs_path)
    c = read_columns(measured_path, ("t", "yaw", "pitch"), option)
    t = np.array(c["t"])
    if len(t) < 3:
        raise InputError(option, f"{measured_path} has {len(t)} samples; a fit needs at least 3")
    exp = Experiment(inputs, t, np.array(c["yaw"]), np.array(c["pitch"]), measured_path)
    _check_clocks(exp, inputs_path, measured_path, option)
    return exp


def _check_clocks(exp: Experiment, inputs_path: str, measured_path: str, option: str) -> None:
    """The two logs of one experiment cover the same time: they end within one sample of each other."""
    u_t = np.asarray(exp.inputs.t)
    step = max(float(np.max(np.diff(exp.t))), float(np.max(np.diff(u_t))) if len(u_t) > 1 else 0.0)
    if abs(float(u_t[-1]) - exp.duration) > step + 1e-9:
        raise InputError(
            option,
            f"{inputs_path} ends at t = {u_t[-1]:g} s and {measured_path} at t = {exp.duration:g} s: the "
            "inputs and the angles of one experiment must be logged over the same time (one clock)",
        )


def fit_parameters(scenario: Scenario, names: list[str]) -> list[str]:
    """The names checked against the model's parameter set: each once, each a number."""
    fields = {f.name: f for f in dataclasses.fields(scenario.params)}
    if not names:
        raise InputError("--params", "name at least one parameter")
    if len(set(names)) != len(names):
        raise InputError("--params", "name each parameter once")
    numbers = [n for n, f in fields.items() if isinstance(getattr(scenario.params, n), float)]
    for n in names:
        if n not in fields or n not in numbers:
            raise InputError(
                "--params", f"the {scenario.plant.model} model has no parameter {n!r}; allowed: {', '.join(numbers)}"
            )
    return names


def default_bounds(scenario: Scenario, name: str) -> tuple[float, float]:
    """A fifth to five times the start (its sign kept), inside the field's own bounds."""
    start = getattr(scenario.params, name)
    if start == 0.0:
        raise InputError("--bounds", f"{name} starts at 0: give its bounds in the --bounds file ({name} = [low, high])")
    lo, hi = sorted((start / 5.0, start * 5.0))
    meta = next(f.metadata for f in dataclasses.fields(scenario.params) if f.name == name)
    for key in ("gt", "ge"):
        if meta.get(key) is not None:
            lo = max(lo, float(meta[key]) + (1e-12 if key == "gt" else 0.0))
    if meta.get("le") is not None:
        hi = min(hi, float(meta["le"]))
    return lo, hi


def read_bounds(data: dict, scenario: Scenario, names: list[str]) -> dict[str, tuple[float, float]]:
    """The bounds file (``NAME = [low, high]`` per parameter; parsed TOML) with defaults for the rest;
    bounds that exclude the start, or name a parameter not fitted, are an InputError."""
    out = {}
    for key in data:
        if key not in names:
            raise InputError(f"--bounds {key}", f"is not one of the fitted parameters ({', '.join(names)})")
    for n in names:
        start = getattr(scenario.params, n)
        if n in data:
            v = data[n]
            ok = (
                isinstance(v, list)
                and len(v) == 2
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
            )
            if not ok or not all(math.isfinite(x) for x in v) or not v[0] < v[1]:
                raise InputError(f"--bounds {n}", f"must be [low, high] with low < high, finite; got {v!r}")
            lo, hi = float(v[0]), float(v[1])
        else:
            lo, hi = default_bounds(scenario, n)
        if not lo <= start <= hi:
            raise InputError(
                f"--bounds {n}", f"[{lo:g}, {hi:g}] excludes the start {start:g} (the model's value): widen them"
            )
        out[n] = (lo, hi)
    return out


@dataclass
class Problem:
    """A fit: the base scenario (model, plant, actuation, everything else), the parameters fitted, their
    bounds and the experiments. ``residual(x)`` is the module docstring's residual."""

    scenario: Scenario
    names: list[str]
    bounds: dict[str, tuple[float, float]]
    experiments: list[Experiment]
    simulations: int = 0  # how many runs the fit has made

    @property
    def start(self) -> np.ndarray:
        return np.array([getattr(self.scenario.params, n) for n in self.names])

    @property
    def lower(self) -> np.ndarray:
        return np.array([self.bounds[n][0] for n in self.names])

    @property
    def upper(self) -> np.ndarray:
        return np.array([self.bounds[n][1] for n in self.names])

    def with_values(self, x) -> Scenario:
        """The base scenario with the fitted parameters at ``x``."""
        return override(self.scenario, {"params": {n: float(v) for n, v in zip(self.names, x)}})

    def predict(self, x, exp: Experiment) -> tuple[np.ndarray, np.ndarray, dict | None]:
        """The model's yaw and pitch at the experiment's measured times, and its divergence record if it
        stopped early (the angles then hold their last value: a large residual, not a failure)."""
        s = self.with_values(x)
        dt = s.run.control_period
        changes = {
            "run": {
                "duration": (math.ceil(exp.duration / dt - 1e-9) + 1) * dt,
                "max_abs_angle": 1e3,
                "max_abs_rate": 1e4,
            },
            "initial": {
                **to_dict(s.initial),
                "yaw": float(exp.yaw[0]),
                "pitch": float(exp.pitch[0]),
                "yaw_rate": 0.0,
                "pitch_rate": 0.0,
                "main_rotor": 0.0,
                "tail_rotor": 0.0,
                "cross_reaction": 0.0,
            },
        }
        tr = simulate(override(s, changes), inputs=exp.inputs)
        self.simulations += 1
        t = tr["t"]
        if len(t) == 0:
            return np.full(len(exp.t), np.nan), np.full(len(exp.t), np.nan), tr.diverged
        return np.interp(exp.t, t, tr["yaw"]), np.interp(exp.t, t, tr["pitch"]), tr.diverged

    def residual(self, x) -> np.ndarray:
        parts = []
        for exp in self.experiments:
            yaw, pitch, _ = self.predict(x, exp)
            parts += [yaw[1:] - exp.yaw[1:], pitch[1:] - exp.pitch[1:]]
        r = np.concatenate(parts)
        return np.where(np.isfinite(r), r, 1e3)  # a run that failed at once: as far off as a run can be

    def rms(self, x, experiments: list[Experiment] | None = None) -> list[dict]:
        """Per experiment: the residual's RMS per axis [rad]."""
        out = []
        for exp in self.experiments if experiments is None else experiments:
            yaw, pitch, diverged = self.predict(x, exp)
            out.append(
                {
                    "experiment": exp.name,
                    "yaw": float(np.sqrt(np.mean((yaw[1:] - exp.yaw[1:]) ** 2))),
                    "pitch": float(np.sqrt(np.mean((pitch[1:] - exp.pitch[1:]) ** 2))),
                    "diverged": diverged,
                }
            )
        return out
