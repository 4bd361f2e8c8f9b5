"""Fitting a model to a machine: ``smpid-mujoco fit`` and ``excite`` (README, *Identify your own TRMS*).

- problem.py: experiments, the parameters and bounds, the one residual;
- solve.py: scipy on the analytic plant, mujoco.sysid on the MuJoCo plant, intervals and correlations;
- report.py: fitted.toml, fit.md and its figure;
- excite.py: an excitation designed for identification.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..config import override
from ..errors import InputError
from ..scenarios import load
from .problem import Experiment, Problem, fit_parameters, read_bounds, read_experiment
from .solve import Fit, check_identifiable, polish, solve, verdict

PLANTS = ("analytic", "mujoco")
FRICTIONS = ("auto", "sign", "smooth", "none")
# tanh(v / v_s) for sgn(v) during an analytic fit (problem.py): the smallest v_s at which the standard model's
# steepest friction slope B2_yaw / (I2 v_s) = 1667 /s stays inside RK4's stability at the 1 ms step (1.7 < 2.8);
# at the plants' 1e-3 the smooth law is far enough from sgn to bias kc and B1_yaw (docs/fit.md)
FIT_FRICTION_VELOCITY = 3e-4
AT_BOUND = 1e-3  # of the bounds' span: closer than this (or than its own interval) is at the bound


@dataclass
class FitResult:
    problem: Problem
    fit: Fit
    before: list[dict]
    after: list[dict]
    validation: dict | None
    plant: str
    judged: dict  # solve.verdict: converged, adequate, residual and noise RMS, whiteness, warnings

    @property
    def values(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.problem.names, self.fit.x)}

    @property
    def intervals(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.problem.names, self.fit.interval)}

    @property
    def converged(self) -> bool:
        return self.judged["converged"]

    @property
    def adequate(self) -> bool:
        return self.judged["adequate"]

    def at_bound(self, name: str) -> bool:
        """The value within its own 95 % interval (or AT_BOUND of the span) of a bound: the bound holds it."""
        lo, hi = self.problem.bounds[name]
        x, half = self.values[name], self.intervals[name]
        near = max(AT_BOUND * (hi - lo), half if math.isfinite(half) else 0.0)
        return bool(x - lo <= near or hi - x <= near)

    def to_json(self) -> dict:
        """The fit's verdict and numbers (``fit --json``; docs/fit.md)."""
        j = self.judged
        return {
            "converged": j["converged"],
            "adequate": j["adequate"],
            "parameters": {
                n: {"value": v, "interval": [v - h, v + h], "at_bound": self.at_bound(n)}
                for (n, v), h in zip(self.values.items(), self.intervals.values())
            },
            "residual_rms": j["residual_rms"],
            "noise_rms": j["noise_rms"],
            "whiteness_p": j["whiteness_p"],
            "initial": {
                e.name: dict(zip(("yaw", "pitch"), self.problem.initial_of(self.fit.x, e)))
                for e in self.problem.experiments
            },
            "warnings": j["warnings"],
            "plant": self.plant,
            "friction": self.problem.scenario.plant.friction,
            "solver": {
                "message": self.fit.message,
                "iterations": self.fit.iterations,
                "starts": self.fit.starts,
                "simulations": self.problem.simulations,
            },  # fmt: skip
        }


def setup(
    experiments,
    *,
    model: str = "standard",
    plant: str = "analytic",
    params=(),
    bounds=None,
    scenario: str = "paper-rotor",
    friction: str = "auto",
) -> Problem:
    """The fit's problem, every input checked (InputError) before anything runs. ``experiments``:
    Experiment objects or (inputs.csv, measured.csv) pairs; ``bounds``: {name: [low, high]} or a TOML path;
    ``friction``: the model's Coulomb friction during the fit (auto: the smooth law in place of sgn on the
    analytic plant, problem.py's docstring says why; MuJoCo's own frictionloss otherwise)."""
    if plant not in PLANTS:
        raise InputError("--plant", f"must be one of {', '.join(PLANTS)}; got {plant!r}")
    if friction not in FRICTIONS:
        raise InputError("--friction", f"must be one of {', '.join(FRICTIONS)}; got {friction!r}")
    try:
        import scipy.optimize  # noqa: F401 - the fit extra, checked before anything runs
    except ImportError:
        raise InputError("fit", "needs the fit extra: pip install 'smpid-mujoco[fit]'") from None
    if isinstance(scenario, Path):
        scenario = str(scenario)
    base = load(scenario, [{"plant": {"model": model, "kind": plant}}])
    own_friction = base.plant.friction
    changes = {"friction": friction}
    if friction == "auto":
        changes["friction"] = base.plant.friction
        if plant == "analytic" and base.plant.friction == "sign":
            changes = {"friction": "smooth", "friction_velocity": FIT_FRICTION_VELOCITY}
    base = override(base, {"plant": changes})
    if base.plant.actuation != "rotor":
        raise InputError("--scenario", "a fit takes motor voltages: the scenario's plant.actuation must be rotor")
    names = fit_parameters(
        base,
        [p.strip() for p in params]
        if not isinstance(params, str)
        else [p.strip() for p in params.split(",") if p.strip()],
    )
    if isinstance(bounds, str | Path):
        try:
            data = tomllib.loads(Path(bounds).read_text(encoding="utf-8-sig"))
        except FileNotFoundError:
            raise InputError("--bounds", f"no such file: {bounds}") from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError("--bounds", f"cannot read {bounds}: {exc}") from None
    else:
        data = dict(bounds or {})
    exps = [e if isinstance(e, Experiment) else read_experiment(*e) for e in experiments]
    if not exps:
        raise InputError("--inputs", "give at least one experiment (--inputs U.csv --measured Y.csv)")
    from ..engines.loop import validate

    for e in exps:
        check_units(e, base)
        validate(base, e.inputs)  # voltages beyond the model's limits: said now, naming the file
    return Problem(base, names, read_bounds(data, base, names), exps, base_friction=own_friction)


def check_units(exp: Experiment, scenario) -> None:
    """Angles beyond the machine's range are not radians: say so before the model refuses them."""
    lo, hi = getattr(scenario.params, "pitch_range", (-math.pi / 2, math.pi / 2))
    worst = float(max(abs(exp.pitch.min()), abs(exp.pitch.max())))
    if worst > max(abs(lo), abs(hi)) + 0.5:
        raise InputError(
            "--measured",
            f"{exp.name}: pitch reaches {worst:g}, beyond the machine's range [{lo:g}, {hi:g}] rad: log angles in "
            f"radians (were they degrees? {worst:g} deg = {math.radians(worst):.4g} rad)",
        )


def fit(
    experiments,
    *,
    model: str = "standard",
    plant: str = "analytic",
    params=(),
    bounds=None,
    validate=None,
    scenario: str = "paper-rotor",
    max_iterations: int = 50,
    starts: int = 3,
    friction: str = "auto",
    progress=None,
) -> FitResult:
    """Fit ``params`` of ``model`` on ``plant`` to the experiments (module docstring); ``validate``: an
    experiment (or a pair of files) judged before and after but not fitted; ``starts``: how many starts
    at most when a fit is not adequate (solve.py); ``progress``: called with the runs made so far."""
    for name, v in (("--max-iterations", max_iterations), ("--starts", starts)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(name, f"must be a whole number >= 1; got {v!r}")
    problem = setup(
        experiments, model=model, plant=plant, params=params, bounds=bounds, scenario=scenario, friction=friction
    )
    held_out = None
    if validate is not None:
        held_out = validate if isinstance(validate, Experiment) else read_experiment(*validate, option="--validate")
    check_identifiable(problem)
    problem.progress = progress
    result = solve(problem, plant, max_iterations, starts)
    if problem.scenario.plant.friction != problem.base_friction and friction == "auto":
        # the smooth law stood in for sgn while solving: the fit is then the declared model's (solve.polish)
        # and judged on it, as its fitted.toml will run
        problem = dataclasses.replace(
            problem, scenario=override(problem.scenario, {"plant": {"friction": problem.base_friction}})
        )
        result = polish(problem, result)
    before = problem.rms(problem.start)
    after = problem.rms(result.x)
    validation = None
    if held_out is not None:
        validation = {
            "before": problem.rms(problem.start, [held_out])[0],
            "after": problem.rms(result.x, [held_out])[0],
        }
        validation["experiment"] = held_out
    return FitResult(problem, result, before, after, validation, plant, verdict(problem, result))
