"""The two solvers of one residual (problem.Problem.residual), and what the optimum says.

- The analytic plant: ``scipy.optimize.least_squares`` (trust-region reflective, within the bounds,
  each entry of theta scaled by its typical size).
- The MuJoCo plant: MuJoCo's system-identification toolbox, ``mujoco.sysid`` (the ``fit`` extra,
  ``mujoco[sysid]``): theta as its ``Parameter``s in a ``ParameterDict`` with their bounds, its
  optimiser (``sysid.optimize``, backed by ``mujoco.minimize.least_squares``) and its confidence
  intervals (``sysid.calculate_intervals``). Its rollout is the project's MuJoCo plant — the multibody
  model compiled from the parameters by the project's MjSpec builder plus the non-multibody terms
  (rotor and motor dynamics, thrust curves, the cross-reaction, the gyroscopic moment) that
  plants.mujoco_plant adds around mj_step — through ``simulate``, so the fitted model is the one that
  ``simulate`` and ``sweep`` then run.

Statistics at the optimum theta* (both plants, :func:`statistics`): the residual variance
s^2 = |r|^2 / (m - p), the covariance s^2 (J^T J)^-1 from the Jacobian J of the residual, 95 % intervals
theta* +- t(m - p, 0.975) sqrt(diag), and the correlation matrix (Bates & Watts, *Nonlinear Regression
Analysis*, 1988, ch. 2). They hold only if the model is right and the noise white: :func:`verdict` says
whether the data agree.

The verdict (:func:`verdict`):

- ``converged``: the solver stopped on its own tolerances (not its iteration limit) at a stationary
  point — no relative change of any entry of theta lowers the cost by more than STATIONARY of it
  (|theta_j (J^T r)_j| <= STATIONARY |r|^2) — or with the residual at the noise (within FAR of it).
- ``adequate``: on every axis the residual's RMS is at most ADEQUATE times the noise's and the residual
  is white (Ljung & Box 1978: Q = n (n + 2) sum_k r_k^2 / (n - k) over LAGS lags, chi^2 with LAGS
  degrees of freedom per experiment; p >= WHITE_P). The noise is estimated from the measurements alone
  (problem.noise_rms). A model that does not explain the data, or a fit stuck in a local minimum, fails it.
- Several starts (``starts``): when the first fit is not adequate, up to starts - 1 more from seeded
  draws within the bounds (log-uniform where a bound's sign is kept); the lowest cost wins.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .problem import Problem, noise_rms

IDENTIFIABLE = 1e-8  # a parameter moving the residual by less than this per unit of relative change: none
CORRELATED = 0.95
STATIONARY = 1e-2  # module docstring: converged
FAR = 3.0  # a residual within FAR times the noise is at the noise, wherever the solver stopped
ADEQUATE = 1.3  # module docstring: adequate
WHITE_P = 1e-3
LAGS = 20


@dataclass
class Fit:
    x: np.ndarray  # theta: the parameters, then each experiment's initial yaw and pitch
    interval: np.ndarray  # 95 % half-widths
    correlation: np.ndarray
    cost_start: float
    cost: float
    solver: str
    iterations: int
    message: str
    log: str = ""  # the optimiser's own iteration log (mujoco.minimize's, on the MuJoCo plant)
    by_tolerance: bool = True  # the solver stopped on its tolerances, not on its iteration limit
    stationarity: float = 0.0  # max_j |theta_j (J^T r)_j| / |r|^2 at the end
    starts: int = 1  # how many starts were run
    jac: np.ndarray | None = None  # the residual's Jacobian at x (the solver's)


def jacobian(problem: Problem, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """The residual's Jacobian by central differences (relative steps, inside the bounds)."""
    cols = []
    scale = problem.scale
    for j in range(len(x)):
        h = step * max(abs(x[j]), scale[j], 1e-12)
        up, down = x.copy(), x.copy()
        up[j] = min(x[j] + h, problem.upper[j])
        down[j] = max(x[j] - h, problem.lower[j])
        cols.append((problem.residual(up) - problem.residual(down)) / (up[j] - down[j]))
    return np.column_stack(cols)


def check_identifiable(problem: Problem) -> None:
    """A parameter that does not move the residual at the start cannot be fitted: an InputError."""
    J = jacobian(problem, problem.start)
    n = len(problem.names)
    sensitivity = np.linalg.norm(J[:, :n] * problem.start[:n], axis=0)  # per relative change of each parameter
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


def ljung_box(e: np.ndarray, lags: int = LAGS) -> float:
    """Ljung & Box's Q of a residual over ``lags`` lags (module docstring)."""
    n = len(e)
    d = e - e.mean()
    denom = float(d @ d)
    if n <= lags + 1 or denom == 0.0:
        return 0.0
    r = np.array([float(d[:-k] @ d[k:]) / denom for k in range(1, lags + 1)])
    return float(n * (n + 2) * np.sum(r * r / (n - np.arange(1, lags + 1))))


def verdict(problem: Problem, fit: Fit) -> dict:
    """converged, adequate and what they rest on (module docstring), with a line per failed check."""
    from scipy.stats import chi2

    noise = noise_rms(problem.experiments)
    parts = problem.residuals(fit.x)
    rms, white, warnings = {}, {}, []
    for i, axis in enumerate(("yaw", "pitch")):
        e = [p[i] for p in parts]
        rms[axis] = float(np.sqrt(np.mean(np.concatenate(e) ** 2)))
        q = sum(ljung_box(x) for x in e)
        white[axis] = float(chi2.sf(q, LAGS * len(e)))
    near_noise = all(rms[a] <= FAR * noise[a] for a in rms)
    converged = bool(fit.by_tolerance and (fit.stationarity <= STATIONARY or near_noise))
    if not converged:
        why = "its iteration limit" if not fit.by_tolerance else f"a non-stationary point ({fit.stationarity:.2g})"
        warnings.append(
            f"the solver stopped at {why} with the residual {max(rms[a] / noise[a] for a in rms):.3g} times the "
            "noise: not converged — raise --max-iterations or start elsewhere"
        )
    adequate = True
    for axis in ("yaw", "pitch"):
        if not rms[axis] <= ADEQUATE * noise[axis]:
            adequate = False
            warnings.append(
                f"{axis}: the residual ({rms[axis]:.3g} rad RMS) is {rms[axis] / noise[axis]:.3g} times the noise "
                f"({noise[axis]:.3g} rad): the model does not explain the data (or the fit is in a local minimum)"
            )
        elif white[axis] < WHITE_P:
            adequate = False
            warnings.append(
                f"{axis}: the residual is not white (Ljung-Box p = {white[axis]:.2g}): the model leaves structure "
                "in the data unexplained, and the intervals are too narrow"
            )
    return {
        "converged": converged,
        "adequate": adequate,
        "residual_rms": rms,
        "noise_rms": noise,
        "whiteness_p": white,
        "warnings": warnings,
    }


def solve(problem: Problem, plant: str, max_iterations: int = 50, starts: int = 1) -> Fit:
    """Fit ``problem`` on ``plant`` ("analytic": scipy; "mujoco": mujoco.sysid), from up to ``starts``
    starts (module docstring)."""
    x0 = problem.start
    r0 = problem.residual(x0)
    best = _one(problem, plant, x0, max_iterations, float(r0 @ r0) / 2)
    rng = np.random.default_rng(0)
    tried = 1
    while tried < starts and not verdict(problem, best)["adequate"]:
        tried += 1
        candidate = _one(problem, plant, _draw(problem, rng), max_iterations, float(r0 @ r0) / 2)
        if candidate.cost < best.cost:
            best = candidate
    best.starts = tried
    return best


def _draw(problem: Problem, rng: np.random.Generator) -> np.ndarray:
    """A start within the bounds: log-uniform where both bounds have the start's sign, else uniform;
    the initial angles at their guesses."""
    x = problem.start.copy()
    for j, (lo, hi) in enumerate(zip(problem.lower[: len(problem.names)], problem.upper[: len(problem.names)])):
        if lo * hi > 0:
            a, b = sorted((abs(lo), abs(hi)))
            x[j] = math.copysign(math.exp(rng.uniform(math.log(a), math.log(b))), lo)
        else:
            x[j] = rng.uniform(lo, hi)
    return x


def _one(problem: Problem, plant: str, x0: np.ndarray, max_iterations: int, cost_start: float) -> Fit:
    log = ""
    if plant == "mujoco":
        x, J, iterations, message, interval, log, by_tolerance = _sysid(problem, x0, max_iterations)
    else:
        x, J, iterations, message, by_tolerance = _scipy(problem, x0, max_iterations)
        interval = None
    r = problem.residual(x)
    half, corr = statistics(r, J, x)
    if interval is not None:  # sysid's own intervals for the MuJoCo fit (the same formula: tests)
        half = interval
    rr = float(r @ r)
    return Fit(x, half, corr, cost_start, rr / 2, plant, iterations, message, log, by_tolerance,
               _stationarity(problem, x, J, r), jac=J)  # fmt: skip


def _stationarity(problem: Problem, x: np.ndarray, J: np.ndarray, r: np.ndarray) -> float:
    """max_j |theta_j (J^T r)_j| / |r|^2 (module docstring: converged)."""
    return float(np.max(np.abs(np.maximum(np.abs(x), problem.scale) * (J.T @ r)))) / max(float(r @ r), 1e-300)


POLISH_STEPS = 20  # Gauss-Newton steps on the declared model at most (polish)
POLISH_TOLERANCE = 0.01  # a step below this share of every half-width: polished
POLISH_HALVINGS = 6  # a step halved this often without lowering the cost: the declared model's optimum


def polish(exact: Problem, surrogate: Fit) -> Fit:
    """The fit moved from the smooth-friction surrogate's optimum to the declared model's (sgn friction):
    damped Gauss-Newton steps theta <- theta - a J^+ r_exact(theta), J the surrogate's Jacobian at its
    optimum, held, a halved until the declared model's cost falls (Armijo's backtracking: J. E. Dennis,
    R. B. Schnabel, "Numerical Methods for Unconstrained Optimization and Nonlinear Equations", SIAM 1996,
    sec. 6.3 and 10.2). The surrogate's finite differences are what the sgn law denies a solver (its
    residual jumps with theta); its optimum is not the declared model's (the smooth law is a model error
    the intervals do not carry: on sgn-friction data they missed the truth more often than 5 %, the
    errors on one side). The residual here is the declared model's, so the optimum and the intervals s^2 (J^T J)^-1
    are that model's. Polished when a step is below POLISH_TOLERANCE of every half-width or no step of
    POLISH_HALVINGS halvings lowers the cost (at a jump of the residual: nothing nearer to find); still
    moving after POLISH_STEPS steps, it is not converged."""
    J = surrogate.jac
    x = surrogate.x.copy()
    r = exact.residual(x)
    cost = float(r @ r)
    settled = False
    for _ in range(POLISH_STEPS):
        step = np.linalg.lstsq(J, r, rcond=None)[0]
        for _ in range(POLISH_HALVINGS + 1):
            trial = np.clip(x - step, exact.lower, exact.upper)
            r_trial = exact.residual(trial)
            if float(r_trial @ r_trial) < cost:
                break
            step = 0.5 * step
        else:  # no step along the direction lowers the cost
            settled = True
            break
        x, r, cost = trial, r_trial, float(r_trial @ r_trial)
        if np.all(np.abs(step) <= POLISH_TOLERANCE * np.maximum(surrogate.interval, 1e-300)):
            settled = True
            break
    half, corr = statistics(r, J, x)
    message = f"{surrogate.message}; then polished on the declared model's sgn friction"
    return Fit(x, half, corr, surrogate.cost_start, cost / 2, surrogate.solver, surrogate.iterations, message,
               surrogate.log, surrogate.by_tolerance and settled, _stationarity(exact, x, J, r), surrogate.starts,
               J)  # fmt: skip


def _scipy(problem: Problem, x0: np.ndarray, max_iterations: int):
    from scipy.optimize import least_squares

    out = least_squares(
        problem.residual,
        np.clip(x0, problem.lower, problem.upper),
        bounds=(problem.lower, problem.upper),
        x_scale=problem.scale,
        diff_step=1e-6,
        method="trf",
        max_nfev=max_iterations * (len(x0) + 1),
    )
    return out.x, out.jac, int(out.nfev), str(out.message), bool(out.status > 0)


def _sysid(problem: Problem, x0: np.ndarray, max_iterations: int):
    try:
        from mujoco import sysid
    except ImportError:  # pragma: no cover - the fit extra is part of make test
        sysid = None
    if sysid is None or not hasattr(sysid, "optimize"):
        raise InputError("--plant", "a MuJoCo fit needs mujoco.sysid: pip install 'smpid-mujoco[fit]'")
    params = sysid.ParameterDict()
    for i, (v, lo, hi) in enumerate(zip(x0, problem.lower, problem.upper)):
        params.add(sysid.Parameter(f"theta{i}", float(np.clip(v, lo, hi)), float(lo), float(hi)))

    def residual_fn(x, _params, **_):
        """sysid's residual signature: (x, params) -> (residuals, predictions, records); x may hold
        several candidates as columns (its finite differences)."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            return [problem.residual(x)], None, None
        return [problem.residual_columns(x)], None, None  # the columns' runs as MuJoCo lanes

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
    by_tolerance = "maximum iterations" not in message
    return x, J, iterations, message, np.asarray(interval, dtype=float), text, by_tolerance


def correlated_pairs(names: list[str], corr: np.ndarray) -> list[tuple[str, str, float]]:
    """Pairs of parameters the data cannot tell apart (|r| > CORRELATED)."""
    out = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if math.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATED:
                out.append((names[i], names[j], float(corr[i, j])))
    return out
