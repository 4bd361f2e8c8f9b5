"""The bench's report: per task, every controller's criteria on the held-out draws (the median over the
optimiser's seeds, with their range), its tuning's runs and how it stopped, and an overall ranking."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..campaign.tune import OPTIMIZERS
from . import CRITERIA, HIGHER_IS_BETTER, PLATEAU_AFTER, PLATEAU_EPS, PLATEAU_GENERATIONS
from .tasks import TASKS, campaigns

# how each optimiser begins without a start (campaign/tune.py)
START = {
    "cma-es": "the search begins at the bounds' centre",
    "differential-evolution": "a Latin-hypercube first generation",
}


def value(judged: dict, criterion: str) -> float:
    """A criterion of one judged tuning (None, as JSON writes a run that never settles: inf)."""
    v = judged["held_out"][criterion]
    return math.inf if v is None else float(v)


def spread(judged: list[dict], criterion: str) -> tuple[float, float, float]:
    """(median, min, max) of a criterion over the seeds."""
    v = [value(j, criterion) for j in judged]
    return float(np.median(v)), min(v), max(v)


def cell(m: float, lo: float, hi: float, unit: str) -> str:
    def fmt(x: float) -> str:
        return "∞" if math.isinf(x) else (f"{x:.0f}" if unit == "%" else f"{x:.3g}")

    return fmt(m) if lo == hi else f"{fmt(m)} [{fmt(lo)}–{fmt(hi)}]"


def overall(results: dict) -> list[tuple[str, float, float]]:
    """(controller, mean over tasks of its median held-out success, mean rank by IAE), best first."""
    controllers = list(next(iter(results.values())))
    score = {}
    for k in controllers:
        successes = [spread(results[t][k], "success")[0] for t in results]
        ranks = []
        for t in results:
            iae = sorted(controllers, key=lambda c: spread(results[t][c], "iae")[0])
            ranks.append(iae.index(k) + 1)
        score[k] = (float(np.mean(successes)), float(np.mean(ranks)))
    return sorted(((k, *v) for k, v in score.items()), key=lambda x: (-x[1], x[2]))


def leaderboard(results: dict, asked: dict, mujoco: dict | None = None) -> str:
    """The leaderboard's markdown; ``mujoco``: {task: {controller: its MuJoCo record}} (bench.rejudge_on_mujoco)
    for the final column, none without it."""
    seeds = asked["seeds"]
    optimizer = asked.get("optimizer", "differential-evolution")  # (a bench.json from before it was recorded)
    cases = asked.get("mujoco_cases", 0) if mujoco else 0
    training = asked.get("cases") or campaigns(next(iter(results)))[0].cases
    lines = [
        "# Leaderboard",
        "",
        f"Every controller tuned by one protocol (smpid_mujoco/bench, docs/bench.md): over its own declared "
        f"settings, from no start ({START[optimizer]}), by {OPTIMIZERS[optimizer]} with {seeds} "
        f"seed{'s' if seeds > 1 else ''}, at most {asked['budget']} closed-loop runs per tuning, "
        f"stopped once the best objective improved by less than {PLATEAU_EPS:g} over {PLATEAU_GENERATIONS} "
        f"generations (from {PLATEAU_AFTER:.0%} of the budget on); trained on {training} training draws per "
        f"model, judged on {asked['held_out_cases']} fresh draws per model (the three published models, analytic "
        "plants, the lab's sensors, every uncertain parameter +-20 %). Each cell: the median over the seeds "
        "[their range]."
        + (
            f" The last column, MuJoCo: the seed with the lowest final training objective judged again on "
            f"each model's MuJoCo form, on the first {cases} of those fresh draws per model (success [%]; "
            "the seed in parentheses)."
            if cases
            else ""
        ),
        "",
        "## Overall",
        "",
        "| rank | controller | mean held-out success over the tasks [%] | mean rank by IAE |",
        "|---|---|---|---|",
    ]
    for i, (k, s, r) in enumerate(overall(results), 1):
        lines.append(f"| {i} | `{k}` | {s:.1f} | {r:.2f} |")
    for t, by_controller in results.items():
        lines += ["", f"## {t}", "", TASKS[t].doc + ".", ""]
        head = [f"{c} [{CRITERIA[c][0]}]" for c in CRITERIA]
        tail = " | MuJoCo success [%] |" if cases else " |"
        lines.append("| controller | " + " | ".join(head) + " | tuning runs | stopped" + tail)
        lines.append("|---|" + "---|" * (len(head) + 2 + bool(cases)))
        ranked = sorted(by_controller, key=lambda k: (-spread(by_controller[k], "success")[0],
                                                      spread(by_controller[k], "iae")[0]))  # fmt: skip
        for k in ranked:
            judged = by_controller[k]
            cells = [cell(*spread(judged, c), CRITERIA[c][0]) for c in CRITERIA]
            runs = cell(*(lambda v: (float(np.median(v)), min(v), max(v)))([j["runs"] for j in judged]), "")
            stops = ", ".join(sorted({j["stopped"] for j in judged}))
            again = ""
            if cases:
                m = mujoco[t][k]
                again = f" {m['held_out']['success']:.0f} (seed {m['seed']}) |"
            lines.append(f"| `{k}` | " + " | ".join(cells) + f" | {runs} | {stops} |" + again)
    lines += ["", "Criteria:", ""]
    lines += [f"- {c} [{u}]: {doc}" + (" (higher is better)" if c in HIGHER_IS_BETTER else "")
              for c, (u, doc) in CRITERIA.items()]  # fmt: skip
    return "\n".join(lines) + "\n"


def figure(results: dict, path: Path) -> None:
    """Held-out success per task and controller (bars: the median over seeds; whiskers: their range), and
    each tuning's best objective against runs. Nothing without matplotlib (the plots extra)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    from ..outputs import Output

    tasks = list(results)
    controllers = list(results[tasks[0]])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    width = 0.8 / len(controllers)
    for i, k in enumerate(controllers):
        m = [spread(results[t][k], "success") for t in tasks]
        x = np.arange(len(tasks)) + i * width
        ax.bar(x, [v[0] for v in m], width, label=k)
        ax.errorbar(x, [v[0] for v in m], yerr=[[v[0] - v[1] for v in m], [v[2] - v[0] for v in m]], fmt="none",
                    ecolor="k", capsize=2)  # fmt: skip
        for t in tasks:
            for j in results[t][k]:
                per = j["runs_per_evaluation"]
                curve = j["best_objective"]
                bx.plot(np.arange(1, len(curve) + 1) * per, curve, color=f"C{i}", lw=0.8, alpha=0.6)
    ax.set_xticks(np.arange(len(tasks)) + 0.4 - width / 2, tasks)
    ax.set_ylabel("held-out success [%]")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=7)
    bx.set_xlabel("closed-loop runs")
    bx.set_ylabel("best objective so far (failure rate + IAE tie-break)")
    bx.set_yscale("symlog", linthresh=0.01)
    fig.tight_layout()
    try:
        Output(path, "--out").write(lambda f: fig.savefig(f, format="png", dpi=110), binary=True)
    finally:
        plt.close(fig)
