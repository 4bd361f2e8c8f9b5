"""A fit's outputs: ``fitted.toml`` (a scenario: the base with the fitted parameters), ``fit.md`` (residual
RMS per experiment and axis before and after, each parameter's value, 95 % interval and change, the
correlation matrix with a warning for pairs the data cannot separate, the validation experiment) and
its figure (measured against the model before and after, per experiment)."""

from __future__ import annotations

import io
import math
from pathlib import Path

from ..config import dict_to_toml, to_dict
from .problem import Experiment, Problem
from .solve import CORRELATED, Fit, correlated_pairs


def fitted_scenario_toml(problem: Problem, fit: Fit, plant: str) -> str:
    s = problem.with_values(fit.x)
    data = to_dict(s)
    data["name"] = f"{s.name}-fitted"
    data["plant"]["kind"] = plant
    data["plant"]["friction"] = problem.base_friction  # the fit's smooth stand-in for sgn is the fit's alone
    # no [controller.model]: loaded, the controller's model is then the fitted [params] (scenarios.controller_model)
    del data["controller"]["model"]
    head = (
        f"# {problem.scenario.plant.model} model fitted on the {plant} plant to "
        f"{', '.join(e.name for e in problem.experiments)} (smpid-mujoco fit): {', '.join(problem.names)}\n"
    )
    return head + dict_to_toml(data)


def _g(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"


def markdown(result, figure: str | None) -> str:
    """fit.md: the verdict first, then the residuals, the parameters, their correlations, the log."""
    problem, fit, before, after, validation = result.problem, result.fit, result.before, result.after, result.validation
    j = result.judged
    m = problem.scenario.plant.model
    lines = [f"# Fit of the {m} model ({fit.solver} plant)", ""]
    noise = j["noise_rms"]
    lines.append(
        f"**Converged: {'yes' if j['converged'] else 'no'}. Adequate: {'yes' if j['adequate'] else 'no'}.** "
        + (
            "The solver stopped at an optimum, and what is left is white noise of the size the data show: "
            "the intervals below can be trusted."
            if j["converged"] and j["adequate"]
            else "Read the warnings before trusting a value: the intervals assume an optimum of a model that "
            "explains the data."
        )
    )
    lines += [""] + [f"- **Warning:** {w}" for w in j["warnings"]]
    lines += [
        "",
        "| axis | residual RMS [rad] | noise RMS [rad] (from the data) | ratio | whiteness (Ljung-Box p) |",
        "|---|---|---|---|---|",
    ]
    for axis in ("yaw", "pitch"):
        r, n = j["residual_rms"][axis], noise[axis]
        lines.append(f"| {axis} | {r:.4g} | {n:.4g} | {r / n if n else math.inf:.3g} | {j['whiteness_p'][axis]:.3g} |")
    lines += [
        "",
        f"{len(problem.experiments)} experiment(s), {problem.simulations} simulations, {fit.starts} start(s); solver: "
        + ("scipy.optimize.least_squares" if fit.solver == "analytic" else "mujoco.sysid (mujoco.minimize)")
        + f" — {fit.message.rstrip('.')}. Cost (half the sum of squared residuals, rad²): "
        + f"{fit.cost_start:.6g} → {fit.cost:.6g}. Friction during the fit: {problem.scenario.plant.friction}.",
    ]
    lines += [
        "",
        "## Residual RMS [rad]",
        "",
        "| experiment | axis | before | after | change |",
        "|---|---|---|---|---|",
    ]
    rows = [(b, a, "") for b, a in zip(before, after)]
    if validation is not None:
        rows.append((validation["before"], validation["after"], " (validation)"))
    for b, a, note in rows:
        for axis in ("yaw", "pitch"):
            change = f"{(a[axis] / b[axis] - 1.0) * 100.0:+.1f} %" if b[axis] > 0 else "-"
            lines.append(f"| {b['experiment']}{note} | {axis} | {_g(b[axis])} | {_g(a[axis])} | {change} |")
    lines += [
        "",
        "## Parameters",
        "",
        "| parameter | start | fitted | 95 % interval | change | bounds |",
        "|---|---|---|---|---|---|",
    ]
    for n, x0, x, h, lo, hi in zip(problem.names, problem.start, fit.x, fit.interval, problem.lower, problem.upper):
        at = " **(at a bound)**" if result.at_bound(n) else ""
        lines.append(
            f"| {n} | {x0:.8g} | {x:.8g} | [{x - h:.8g}, {x + h:.8g}] (± {_g(h / abs(x) * 100 if x else math.nan)} %)"
            f" | {(x / x0 - 1) * 100:+.2f} % | [{lo:.6g}, {hi:.6g}]{at} |"
        )
    lines += ["", "Initial angles (fitted with the parameters):", ""]
    for e in problem.experiments:
        y0, p0 = problem.initial_of(fit.x, e)
        lines.append(f"- {e.name}: yaw(0) = {y0:.6g} rad, pitch(0) = {p0:.6g} rad")
    k = len(problem.names)
    lines += [
        "",
        "## Correlation of the estimates",
        "",
        "| | " + " | ".join(problem.names) + " |",
        "|---" * (k + 1) + "|",
    ]
    for n, row in zip(problem.names, fit.correlation[:k, :k]):
        lines.append(f"| {n} | " + " | ".join(f"{v:+.3f}" for v in row) + " |")
    pairs = correlated_pairs(problem.names, fit.correlation)
    lines.append("")
    if pairs:
        for a, b, r in pairs:
            lines.append(
                f"**Warning:** {a} and {b} are correlated (r = {r:+.3f}, |r| > {CORRELATED}): these experiments "
                "cannot tell them apart — their intervals are wide, and only a combination of them is identified. "
                "Fix one, or add an experiment that moves them differently."
            )
    else:
        lines.append(f"No pair is correlated beyond |r| = {CORRELATED}.")
    if figure:
        lines += ["", f"![fit]({figure})"]
    lines += [
        "",
        "Intervals: s² (JᵀJ)⁻¹ at the optimum (the initial angles fitted too), Student t with m − p degrees of "
        "freedom; they hold when the fit converged and is adequate (docs/fit.md).",
    ]
    if fit.log:
        lines += ["", "## Optimiser log", "", "```", fit.log.strip(), "```"]
    return "\n".join(lines) + "\n"


def figure(problem: Problem, fit: Fit, experiments: list[Experiment]) -> bytes:
    """The figure as PNG bytes (made before any file is written)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(experiments), 2, figsize=(11, 3.2 * len(experiments)), squeeze=False)
    for row, exp in zip(axes, experiments):
        y0, p0, _ = problem.predict(problem.start, exp)
        y1, p1, _ = problem.predict(fit.x, exp)
        for ax, axis, before, after in ((row[0], "yaw", y0, y1), (row[1], "pitch", p0, p1)):
            ax.plot(exp.t, getattr(exp, axis), "k.", ms=2, label="measured")
            ax.plot(exp.t, before, "C1", lw=1, label="start")
            ax.plot(exp.t, after, "C0", lw=1.2, label="fitted")
            ax.set_title(f"{Path(exp.name).name}: {axis}", fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(f"{axis} [rad]")
        row[0].legend(fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, metadata={"Software": FIGURE_MARK})
    plt.close(fig)
    return buffer.getvalue()


FIGURE_MARK = "smpid-mujoco fit"  # the PNG's Software text: a figure fit may replace (cli.cmd_fit)


def is_fit_figure(path: str) -> bool:
    """Whether the PNG at ``path`` is a figure of ``fit`` (its Software text chunk says so): the only kind
    of file beside a report that ``fit --report`` replaces."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    return head.startswith(b"\x89PNG") and b"Software\x00" + FIGURE_MARK.encode() in head
