"""Fitting a model to a machine: ``smpid-mujoco fit`` and ``excite`` (README, *Identify your own TRMS*).

- problem.py: experiments, the parameters and bounds, the one residual;
- solve.py: scipy on the analytic plant, mujoco.sysid on the MuJoCo plant, intervals and correlations;
- report.py: fitted.toml, fit.md and its figure;
- excite.py: an excitation designed for identification.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..scenarios import load
from .problem import Experiment, Problem, fit_parameters, read_bounds, read_experiment
from .solve import Fit, check_identifiable, solve

PLANTS = ("analytic", "mujoco")


@dataclass
class FitResult:
    problem: Problem
    fit: Fit
    before: list[dict]
    after: list[dict]
    validation: dict | None
    plant: str

    @property
    def values(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.problem.names, self.fit.x)}

    @property
    def intervals(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.problem.names, self.fit.interval)}


def setup(
    experiments,
    *,
    model: str = "standard",
    plant: str = "analytic",
    params=(),
    bounds=None,
    scenario: str = "paper-rotor",
) -> Problem:
    """The fit's problem, every input checked (InputError) before anything runs. ``experiments``:
    Experiment objects or (inputs.csv, measured.csv) pairs; ``bounds``: {name: [low, high]} or a TOML path."""
    if plant not in PLANTS:
        raise InputError("--plant", f"must be one of {', '.join(PLANTS)}; got {plant!r}")
    try:
        import scipy.optimize  # noqa: F401 - the fit extra, checked before anything runs
    except ImportError:
        raise InputError("fit", "needs the fit extra: pip install 'smpid-mujoco[fit]'") from None
    base = load(scenario, [{"plant": {"model": model, "kind": plant}}])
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
    return Problem(base, names, read_bounds(data, base, names), exps)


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
) -> FitResult:
    """Fit ``params`` of ``model`` on ``plant`` to the experiments (module docstring); ``validate``: an
    experiment (or a pair of files) judged before and after but not fitted."""
    problem = setup(experiments, model=model, plant=plant, params=params, bounds=bounds, scenario=scenario)
    held_out = None
    if validate is not None:
        held_out = validate if isinstance(validate, Experiment) else read_experiment(*validate, option="--validate")
    check_identifiable(problem)
    before = problem.rms(problem.start)
    result = solve(problem, plant, max_iterations)
    after = problem.rms(result.x)
    validation = None
    if held_out is not None:
        validation = {
            "before": problem.rms(problem.start, [held_out])[0],
            "after": problem.rms(result.x, [held_out])[0],
        }
        validation["experiment"] = held_out
    return FitResult(problem, result, before, after, validation, plant)
