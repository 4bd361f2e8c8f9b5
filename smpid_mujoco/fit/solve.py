"""The two solvers of one residual (problem.Problem.residual), and what the optimum says.

- The analytic plant: ``scipy.optimize.least_squares`` (trust-region reflective, within the bounds,
  parameters scaled by their start values).
- The MuJoCo plant: MuJoCo's system-identification toolbox, ``mujoco.sysid`` (the ``fit`` extra,
  ``mujoco[sysid]``): the parameters as its ``Parameter``s in a ``ParameterDict`` with their bounds, its
  optimiser (``sysid.optimize``, backed by ``mujoco.minimize.least_squares``) and its confidence
  intervals (``sysid.calculate_intervals``). Its rollout is the project's MuJoCo plant — the multibody
  model compiled from the parameters by the project's MjSpec builder plus the non-multibody terms
  (rotor and motor dynamics, thrust curves, the cross-reaction, the gyroscopic moment) that
  plants.mujoco_plant adds around mj_step — through ``simulate``, so the fitted model is the one that
  ``simulate`` and ``sweep`` then run.

Statistics at the optimum x* (both plants, :func:`statistics`): the residual variance s^2 = |r|^2 / (m - p),
the covariance s^2 (J^T J)^-1 from the Jacobian J of the residual, 95 % intervals x* +- t(m - p, 0.975)
sqrt(diag), and the correlation matrix (Bates & Watts, *Nonlinear Regression Analysis*, 1988, ch. 2).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .problem import Problem

IDENTIFIABLE = 1e-8  # a parameter moving the residual by less than this per unit of relative change: none
CORRELATED = 0.95


@dataclass
class Fit:
    x: np.ndarray
    interval: np.ndarray  # 95 % half-widths
    correlation: np.ndarray
    cost_start: float
    cost: float
    solver: str
    iterations: int
    message: str
    log: str = ""  # the optimiser's own iteration log (mujoco.minimize's, on the MuJoCo plant)


def jacobian(problem: Problem, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """The residual's Jacobian by central differences (relative steps, inside the bounds)."""
    cols = []
    for j in range(len(x)):
        h = step * max(abs(x[j]), 1e-12)
        up, down = x.copy(), x.copy()
        up[j] = min(x[j] + h, problem.upper[j])
        down[j] = max(x[j] - h, problem.lower[j])
        cols.append((problem.residual(up) - problem.residual(down)) / (up[j] - down[j]))
    return np.column_stack(cols)


def check_identifiable(problem: Problem) -> None:
    """A parameter that does not move the residual at the start cannot be fitted: an InputError."""
    J = jacobian(problem, problem.start)
    sensitivity = np.linalg.norm(J * problem.start, axis=0)  # per relative change of each parameter
    for name, s in zip(problem.names, sensitivity):
        if not s > IDENTIFIABLE:
            raise InputError(
                "--params",
                f"{name} has no effect on these experiments (|dr/dln {name}| = {s:.1e} rad): it cannot be "
                "identified from them; drop it or excite the machine so that it matters",
            )


def statistics(r: np.ndarray, J: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(95 % half-widths, correlation matrix) at an optimum (module docstring)."""
    from scipy.stats import t as student

    m, p = J.shape
    s2 = float(r @ r) / max(m - p, 1)
    cov = s2 * np.linalg.pinv(J.T @ J)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    return student.ppf(0.975, max(m - p, 1)) * sd, corr


def solve(problem: Problem, plant: str, max_iterations: int = 50) -> Fit:
    """Fit ``problem`` on ``plant`` ("analytic": scipy; "mujoco": mujoco.sysid)."""
    x0 = problem.start
    r0 = problem.residual(x0)
    log = ""
    if plant == "mujoco":
        x, J, iterations, message, interval, log = _sysid(problem, max_iterations)
    else:
        x, J, iterations, message = _scipy(problem, max_iterations)
        interval = None
    r = problem.residual(x)
    half, corr = statistics(r, J, x)
    if interval is not None:  # sysid's own intervals for the MuJoCo fit (the same formula: tests)
        half = interval
    return Fit(x, half, corr, float(r0 @ r0) / 2, float(r @ r) / 2, plant, iterations, message, log)


def _scipy(problem: Problem, max_iterations: int):
    from scipy.optimize import least_squares

    x0 = problem.start
    out = least_squares(
        problem.residual,
        x0,
        bounds=(problem.lower, problem.upper),
        x_scale=np.abs(x0),
        diff_step=1e-6,
        method="trf",
        max_nfev=max_iterations * (len(x0) + 1),
    )
    return out.x, out.jac, int(out.nfev), str(out.message)


def _sysid(problem: Problem, max_iterations: int):
    try:
        from mujoco import sysid
    except ImportError:  # pragma: no cover - the fit extra is part of make test
        sysid = None
    if sysid is None or not hasattr(sysid, "optimize"):
        raise InputError("--plant", "a MuJoCo fit needs mujoco.sysid: pip install 'smpid-mujoco[fit]'")
    params = sysid.ParameterDict()
    for n, x0, lo, hi in zip(problem.names, problem.start, problem.lower, problem.upper):
        params.add(sysid.Parameter(n, x0, lo, hi))

    def residual_fn(x, _params, **_):
        """sysid's residual signature: (x, params) -> (residuals, predictions, records); x may hold
        several candidates as columns (its finite differences)."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            return [problem.residual(x)], None, None
        return [np.column_stack([problem.residual(x[:, k]) for k in range(x.shape[1])])], None, None

    log = io.StringIO()  # mujoco.minimize prints every iteration: into the report, not onto stdout
    best, result = sysid.optimize(
        params, residual_fn, optimizer="mujoco", verbose=False, max_iters=max_iterations, output=log
    )
    x = best.as_vector()
    J = np.asarray(result.jac, dtype=float)
    r = problem.residual(x)
    _, interval = sysid.calculate_intervals([r], J)
    iterations = len(result.extras.get("objective", [])) if hasattr(result, "extras") else 0
    text = log.getvalue()
    last = [line for line in text.splitlines() if line.startswith("Terminated")]
    message = last[-1] if last else "mujoco.minimize.least_squares"
    return x, J, iterations, message, np.asarray(interval, dtype=float), text


def correlated_pairs(names: list[str], corr: np.ndarray) -> list[tuple[str, str, float]]:
    """Pairs of parameters the data cannot tell apart (|r| > CORRELATED)."""
    out = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if math.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATED:
                out.append((names[i], names[j], float(corr[i, j])))
    return out
