"""What a fit fits: experiments (open-loop voltages and the angles measured), the parameters chosen and
their bounds, and the one residual both solvers minimise.

An experiment is a pair of CSV files in the conventions of ``simulate --inputs`` and ``compare
--measured``: ``t, u_main, u_tail`` (held between rows, in the actuation's unit: volts for ``rotor``)
and ``t, yaw, pitch`` [s, rad] (pitch from the model's rest, the project's convention). Both clocks
start at 0 and must end together (within one sample). Each experiment starts at rest, rotors off, at
angles that are fitted with the parameters (two per experiment, starting from the mean of its first
samples): the first sample is as noisy as any other, and on the standard model nothing pulls yaw back,
so an error in the start offsets the whole trace.

The residual of theta = (parameters, each experiment's initial yaw and pitch) is, per experiment and
axis, the simulated angle minus the measured one at every measured time (the simulation at 1 control
period, linearly interpolated), in rad, concatenated experiment after experiment, yaw before pitch.
Nothing is weighted or normalised, so the residual's RMS is the fit's RMS angle error and both plants'
fits are judged on the same numbers. A theta the model refuses (a parameter rule, a run that cannot
start) gets the residual of a run as far off as a run can be (1e3 rad): the solver steps back inside,
the fit does not stop halfway.

Friction: on the analytic plant the model's sgn(v) makes the residual jump with the parameters wherever
a rate crosses zero at another sample, and a finite-difference Jacobian across such a jump is garbage
(early stops, intervals a thousand times too narrow); the fit therefore uses the smooth friction
tanh(v / 3e-4 rad/s) in place of sgn unless told otherwise (fit.FIT_FRICTION_VELOCITY says why that
scale). The MuJoCo plant's frictionloss is a soft constraint already, smooth in the parameters, and stays.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..config import override, to_dict
from ..engines.loop import simulate
from ..errors import InputError
from ..inputs import InputSequence, read_columns, read_inputs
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
    for axis in ("yaw", "pitch"):  # (its noise, from its third differences, would be 0: nothing to weigh by)
        if np.ptp(getattr(exp, axis)) == 0.0:
            raise InputError(
                option, f"{measured_path}: {axis} is the same value in every sample: an encoder unplugged or a log "
                "of nothing; a fit needs both angles measured as the beam moves",
            )  # fmt: skip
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


VOLTAGE_LIMITS = ("u_max", "u_tail_max", "u_main_max")  # limits on the controller's command, not dynamics


def fit_parameters(scenario: Scenario, names: list[str]) -> list[str]:
    """The names checked against the model's parameter set: each once, each a number."""
    fields = {f.name: f for f in dataclasses.fields(scenario.params)}
    if not names:
        raise InputError("--params", "name at least one parameter")
    if len(set(names)) != len(names):
        raise InputError("--params", "name each parameter once")
    numbers = [n for n, f in fields.items() if isinstance(getattr(scenario.params, n), float)]
    for n in names:
        if n in VOLTAGE_LIMITS and n in numbers:
            raise InputError(
                "--params", f"{n} has no effect on an open-loop fit: the voltages are given, not limited by it "
                "(a log whose voltages exceed it is refused as it is read)",
            )  # fmt: skip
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


AT_REST = 5  # samples averaged for an experiment's initial angles (the fit then refines them)
INITIAL_RANGE = 0.2  # rad: how far the fitted initial angles may move from that mean


def initial_guess(exp: Experiment) -> tuple[float, float]:
    """The experiment's start (yaw, pitch): the mean of its first AT_REST samples (the beam at rest)."""
    k = min(AT_REST, len(exp.t))
    return float(np.mean(exp.yaw[:k])), float(np.mean(exp.pitch[:k]))


def noise_rms(experiments: list[Experiment]) -> dict[str, float]:
    """Each axis's measurement noise [rad RMS], from the data alone: third differences of a smooth signal
    sampled fast are nearly zero, those of white noise of variance s^2 have variance 20 s^2
    (1 + 9 + 9 + 1), so s^2 = mean((d^3 y)^2) / 20, pooled over the experiments."""
    out = {}
    for axis in ("yaw", "pitch"):
        d3 = np.concatenate([np.diff(getattr(e, axis), 3) for e in experiments])
        out[axis] = float(np.sqrt(np.mean(d3 * d3) / 20.0)) if len(d3) else math.nan
    return out


@dataclass
class Problem:
    """A fit: the base scenario (model, plant, actuation, everything else), the parameters fitted, their
    bounds and the experiments. theta = (parameters, then each experiment's initial yaw and pitch);
    ``residual(theta)`` is the module docstring's residual."""

    scenario: Scenario
    names: list[str]
    bounds: dict[str, tuple[float, float]]
    experiments: list[Experiment]
    base_friction: str = "sign"  # the base scenario's own friction (the fitted scenario keeps it)
    simulations: int = 0  # how many runs the fit has made
    progress: object = None  # called with the number of runs made so far (a progress bar), or None

    @property
    def labels(self) -> list[str]:
        """theta's entries by name: the parameters, then ``EXPERIMENT: yaw(0)``, ``EXPERIMENT: pitch(0)``."""
        return self.names + [f"{e.name}: {axis}(0)" for e in self.experiments for axis in ("yaw", "pitch")]

    @property
    def start(self) -> np.ndarray:
        guesses = [v for e in self.experiments for v in initial_guess(e)]
        return np.array([getattr(self.scenario.params, n) for n in self.names] + guesses)

    @property
    def lower(self) -> np.ndarray:
        own = self.start[len(self.names) :] - INITIAL_RANGE
        return np.array([self.bounds[n][0] for n in self.names] + own.tolist())

    @property
    def upper(self) -> np.ndarray:
        own = self.start[len(self.names) :] + INITIAL_RANGE
        return np.array([self.bounds[n][1] for n in self.names] + own.tolist())

    @property
    def scale(self) -> np.ndarray:
        """Each entry's typical size: a parameter's start, 0.01 rad for an initial angle."""
        n = len(self.names)
        return np.array([abs(v) for v in self.start[:n]] + [0.01] * (len(self.start) - n))

    def with_values(self, theta) -> Scenario:
        """The base scenario with the fitted parameters at ``theta`` (its first len(names) entries)."""
        return override(self.scenario, {"params": {n: float(v) for n, v in zip(self.names, theta)}})

    def initial_of(self, theta, exp: Experiment) -> tuple[float, float]:
        """The experiment's initial (yaw, pitch) in theta, or its guess if it is not fitted (validation)."""
        for i, e in enumerate(self.experiments):
            if e is exp:
                at = len(self.names) + 2 * i
                return float(theta[at]), float(theta[at + 1])
        return initial_guess(exp)

    def run_scenario(self, theta, exp: Experiment) -> Scenario:
        """The open-loop run that predicts ``exp`` at ``theta`` (InputError: a rule of the parameter set)."""
        yaw0, pitch0 = self.initial_of(theta, exp)
        s = self.with_values(theta)
        dt = s.run.control_period
        changes = {
            "run": {
                "duration": (math.ceil(exp.duration / dt - 1e-9) + 1) * dt,
                "max_abs_angle": 1e3,
                "max_abs_rate": 1e4,
            },
            "initial": {
                **to_dict(s.initial),
                "yaw": yaw0,
                "pitch": pitch0,
                "yaw_rate": 0.0,
                "pitch_rate": 0.0,
                "main_rotor": 0.0,
                "tail_rotor": 0.0,
                "cross_reaction": 0.0,
            },
        }
        return override(s, changes)

    def _count(self, runs: int) -> None:
        self.simulations += runs
        if self.progress is not None:
            self.progress(self.simulations)

    @staticmethod
    def _at_samples(tr, exp: Experiment) -> tuple[np.ndarray, np.ndarray, dict | None]:
        t = tr["t"]
        if len(t) == 0:
            return np.full(len(exp.t), np.nan), np.full(len(exp.t), np.nan), tr.diverged
        return np.interp(exp.t, t, tr["yaw"]), np.interp(exp.t, t, tr["pitch"]), tr.diverged

    def predict(self, theta, exp: Experiment) -> tuple[np.ndarray, np.ndarray, dict | None]:
        """The model's yaw and pitch at the experiment's measured times, and its divergence record if it
        stopped early (the angles then hold their last value: a large residual, not a failure)."""
        nan = np.full(len(exp.t), np.nan)
        try:
            s = self.run_scenario(theta, exp)
        except InputError as exc:  # a rule of the parameter set (module docstring): as far off as can be
            return nan, nan, {"time": 0.0, "reason": str(exc)}
        try:
            tr = simulate(s, inputs=exp.inputs)
        except InputError as exc:  # a start the plant refuses (MuJoCo's compiler, a rule of the model)
            return nan, nan, {"time": 0.0, "reason": str(exc)}
        finally:
            self._count(1)
        return self._at_samples(tr, exp)

    def predict_lanes(self, thetas, exp: Experiment) -> list[tuple[np.ndarray, np.ndarray, dict | None]]:
        """:meth:`predict` of every theta at once: the runs MuJoCo's batch engine can take as open-loop lanes
        in lockstep (batch.run_mujoco_batch, every core; the same numbers as one by one: tests), the rest one
        by one."""
        from ..engines.batch import mujoco_batchable, run_mujoco_batch

        out: list = [None] * len(thetas)
        lanes = []
        for k, theta in enumerate(thetas):
            try:
                s = self.run_scenario(theta, exp)
            except InputError:
                out[k] = self.predict(theta, exp)
                continue
            if mujoco_batchable(s):
                lanes.append((k, s))
            else:
                out[k] = self.predict(theta, exp)
        if len(lanes) > 1:
            try:
                done = run_mujoco_batch([s for _, s in lanes], inputs=exp.inputs)
            except (InputError, ValueError):  # a lane the compiler or the checks refuse: one by one, as predict
                done = None
            if done is not None:
                self._count(len(lanes))
                for (k, _), tr in zip(lanes, done):
                    out[k] = self._at_samples(tr, exp)
                lanes = []
        for k, _ in lanes:
            out[k] = self.predict(thetas[k], exp)
        return out

    def residuals(self, theta, experiments: list[Experiment] | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per experiment: (yaw residual, pitch residual) at every measured time [rad]."""
        out = []
        for exp in self.experiments if experiments is None else experiments:
            yaw, pitch, _ = self.predict(theta, exp)
            out.append((yaw - exp.yaw, pitch - exp.pitch))
        return out

    def residual(self, theta) -> np.ndarray:
        r = np.concatenate([part for pair in self.residuals(theta) for part in pair])
        return np.where(np.isfinite(r), r, 1e3)  # a run that failed at once: as far off as a run can be

    def residual_columns(self, X: np.ndarray) -> np.ndarray:
        """:meth:`residual` of every column of X (one theta each), the runs of each experiment as lanes."""
        thetas = [X[:, k] for k in range(X.shape[1])]
        parts: list[list[np.ndarray]] = [[] for _ in thetas]
        for exp in self.experiments:
            for k, (yaw, pitch, _) in enumerate(self.predict_lanes(thetas, exp)):
                parts[k] += [yaw - exp.yaw, pitch - exp.pitch]
        R = np.column_stack([np.concatenate(p) for p in parts])
        return np.where(np.isfinite(R), R, 1e3)

    def rms(self, theta, experiments: list[Experiment] | None = None) -> list[dict]:
        """Per experiment: the residual's RMS per axis [rad]."""
        out = []
        for exp in self.experiments if experiments is None else experiments:
            yaw, pitch, diverged = self.predict(theta, exp)
            out.append(
                {
                    "experiment": exp.name,
                    "yaw": float(np.sqrt(np.mean((yaw - exp.yaw) ** 2))),
                    "pitch": float(np.sqrt(np.mean((pitch - exp.pitch) ** 2))),
                    "diverged": diverged,
                }
            )
        return out
