"""A campaign's report: summary.md, summary.png and worst.rrd, from its table.

Per grid point: the success rate with its 95 % Wilson score interval (a run whose drawn scenario the
plant refused — MuJoCo builds no rigid body from some inertias — counts as a failure and is listed as
refused); the median and 90th percentile of
each axis's 2 % settling time and |final error| with distribution-free 95 % intervals (the order
statistics whose ranks bracket n·q ± 1.96·√(n·q·(1−q)), the normal approximation of the binomial
count; a run that never settles counts as settling after the run's end). The figure: success rates with
their intervals, the CDFs of settling time and final error per grid point, and the sensitivity of success
to each varied field (success rate per quintile of a numeric field, per value of a choice). worst.rrd: the
k worst runs (failures first, then the largest error after ``settle_by``) replayed, one recording each,
merged into one file with ``rerun rrd merge``.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..outputs import Output
from .spec import Campaign

Z = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson(successes: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a binomial proportion."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    half = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / (1 + Z * Z / n)
    # exactly 0 and 1 at the ends (centre - half rounds to a few ulps there)
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return (low, high)


def rate_text(success: float, n: int) -> str:
    """A success rate of n runs with its 95 % Wilson interval, as the tables print it: "42.6 % (39.6–45.7)"."""
    lo, hi = wilson(round(success * n), n)
    return f"{100 * success:.1f} % ({100 * lo:.1f}–{100 * hi:.1f})"


def quantile_with_interval(values: np.ndarray, q: float) -> tuple[float, float, float]:
    """(estimate, low, high): the q-quantile of ``values`` and its distribution-free 95 % interval."""
    x = np.sort(np.asarray(values, dtype=float))
    n = len(x)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    spread = Z * math.sqrt(n * q * (1 - q))
    lo = int(min(max(math.floor(n * q - spread), 0), n - 1))
    hi = int(min(max(math.ceil(n * q + spread), 0), n - 1))
    return (float(np.quantile(x, q, method="inverted_cdf")), float(x[lo]), float(x[hi]))


def _label(campaign: Campaign, point: int) -> str:
    values = campaign.grid_points[point]
    return ", ".join(f"{k} = {v}" for k, v in values.items()) if values else "all runs"


def _fmt(v: float, unit: str = "") -> str:
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "never"
    return f"{v:.3g}{unit}"


def summarise(campaign: Campaign, table) -> list[dict]:
    """Per grid point: runs, successes, the rate and its interval, divergences, the percentiles."""
    data = table.to_pydict()
    grid = np.asarray(data["grid"])
    out = []
    for g in range(len(campaign.grid_points)):
        rows = grid == g
        n = int(rows.sum())
        ok = int(np.asarray(data["success"])[rows].sum())
        reasons = [r for r, on in zip(data["diverged_reason"], rows) if on]
        entry = {
            "grid": g,
            "label": _label(campaign, g),
            "runs": n,
            "successes": ok,
            "success_rate": ok / n if n else math.nan,
            "success_interval": wilson(ok, n),
            "diverged": sum(1 for r in reasons if r and not r.startswith("refused")),
            "refused": sum(1 for r in reasons if r.startswith("refused")),
        }
        for axis in ("yaw", "pitch"):
            settling = np.asarray(data[f"{axis}.settling_time_2pct"], dtype=float)[rows]
            settling = np.where(np.isnan(settling), math.inf, settling)  # never settled
            final = np.abs(np.asarray(data[f"{axis}.final_error"], dtype=float)[rows])
            final = np.where(np.isnan(final), math.inf, final)  # a run that diverged before its end
            for name, values in (("settling", settling), ("final_error", final)):
                for q in (0.5, 0.9):
                    entry[f"{axis}.{name}.p{int(q * 100)}"] = quantile_with_interval(values, q)
        out.append(entry)
    return out


def markdown(campaign: Campaign, summary: list[dict]) -> str:
    lines = [
        f"# Campaign {campaign.name}",
        "",
        f"Base scenario `{Path(campaign.base).name}`, {campaign.cases} draws per grid point (seed {campaign.seed}), "
        f"{len(campaign.grid_points)} grid point(s), {campaign.runs} runs. Success: both axes within "
        f"{campaign.success.tolerance:g} rad of the reference from "
        + (f"{campaign.success.settle_by:g} s" if campaign.success.settle_by is not None else "half the run")
        + " on, "
        f"no saturation over the last {campaign.success.unsaturated_last:g} s, not diverged.",
        "",
        "Varied: " + (", ".join(f"`{n}` {d.text()}" for n, d in campaign.vary.items()) or "nothing") + ".",
        "",
        "| grid point | runs | success (95 % CI) | diverged | refused |",
        "|---|---|---|---|---|",
    ]
    for e in summary:
        lo, hi = e["success_interval"]
        lines.append(
            f"| {e['label']} | {e['runs']} | {100 * e['success_rate']:.1f} % ({100 * lo:.1f}–{100 * hi:.1f}) "
            f"| {e['diverged']} | {e['refused']} |"
        )
    lines += [
        "",
        "Percentiles with distribution-free 95 % intervals (settling: 2 % band; 'never': did not settle in the run).",
        "",
        "| grid point | axis | settling p50 | settling p90 | \\|final error\\| p50 [rad] | "
        "\\|final error\\| p90 [rad] |",
        "|---|---|---|---|---|---|",
    ]
    for e in summary:
        for axis in ("yaw", "pitch"):
            cells = []
            for name, unit in (("settling", " s"), ("final_error", "")):
                for q in (50, 90):
                    v, lo, hi = e[f"{axis}.{name}.p{q}"]
                    cells.append(f"{_fmt(v, unit)} ({_fmt(lo)}–{_fmt(hi)})")
            lines.append(f"| {e['label']} | {axis} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _bins(campaign: Campaign, name: str, values: list) -> tuple[np.ndarray, np.ndarray, list[str] | None]:
    """Each run's bin of a varied field — its choice's index, or its quintile — the bins' positions on
    the figure's axis, and their labels (the choices; None for numbers)."""
    dist = campaign.vary[name]
    if dist.kind == "choice":
        keys = list(dict.fromkeys(dist.args))
        return np.array([keys.index(v) for v in values]), np.arange(len(keys)), [str(k) for k in keys]
    x = np.asarray(values, dtype=float)
    edges = np.quantile(x, np.linspace(0, 1, 6))
    return np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 4), 0.5 * (edges[:-1] + edges[1:]), None


def _telling_fields(campaign: Campaign, data: dict) -> list[str]:
    """The varied fields, those whose bins' success rates differ most first (what the figure shows)."""
    ok = np.asarray(data["success"], dtype=float)

    def spread(name: str) -> float:
        bins = _bins(campaign, name, data[name])[0]
        rates = [ok[bins == b].mean() for b in np.unique(bins)]
        return max(rates) - min(rates) if rates else 0.0

    return sorted(campaign.vary, key=lambda n: -spread(n))


def figure(campaign: Campaign, table, summary: list[dict], path: Output) -> bool:
    """summary.png; False (and nothing written) without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    data = table.to_pydict()
    grid = np.asarray(data["grid"])
    fields = _telling_fields(campaign, data)[:4]
    cols = max(3, len(fields))
    fig, axes = plt.subplots(2, cols, figsize=(4.2 * cols, 7.5), squeeze=False)
    labels = [e["label"] for e in summary]
    rates = np.array([e["success_rate"] for e in summary])
    # the interval's distances from the rate (never below 0: Wilson's bounds may round past p = 0 or 1)
    lo = np.maximum(rates - np.array([e["success_interval"][0] for e in summary]), 0.0)
    hi = np.maximum(np.array([e["success_interval"][1] for e in summary]) - rates, 0.0)
    ax = axes[0, 0]
    ax.bar(range(len(rates)), 100 * rates, yerr=100 * np.vstack([lo, hi]), capsize=4, color="#1f77b4")
    ax.set_xticks(range(len(rates)), labels, rotation=30, ha="right", fontsize=7)
    ax.set_ylabel("success [%] (95 % CI)")
    ax.set_ylim(0, 100)
    for col, (metric, title) in enumerate(
        (("settling_time_2pct", "2 % settling time [s]"), ("final_error", "|final error| [rad]")), start=1
    ):
        ax = axes[0, col]
        for g, label in enumerate(labels):
            for axis, style in (("yaw", "-"), ("pitch", "--")):
                v = np.abs(np.asarray(data[f"{axis}.{metric}"], dtype=float)[grid == g])
                v = np.sort(v[np.isfinite(v)])
                if len(v):
                    ax.step(v, np.arange(1, len(v) + 1) / (grid == g).sum(), style, where="post", color=f"C{g}",
                            label=f"{label} ({axis})")  # fmt: skip
        ax.set_xlabel(title)
        ax.set_ylabel("fraction of runs")
        if metric == "final_error":
            ax.set_xscale("log")
        if ax.get_lines():  # none where no run has a value (every run refused or diverged)
            ax.legend(fontsize=6)
    for col in range(3, cols):
        axes[0, col].axis("off")
    for col in range(cols):
        ax = axes[1, col]
        if col >= len(fields):
            ax.axis("off")
            continue
        name = fields[col]
        bins, xs, ticks = _bins(campaign, name, data[name])
        ok = np.asarray(data["success"], dtype=float)
        for g, label in enumerate(labels):
            rows = grid == g
            ys = [100 * ok[rows & (bins == b)].mean() if (rows & (bins == b)).any() else np.nan for b in range(len(xs))]
            ax.plot(xs, ys, "o-", color=f"C{g}", label=label)
        if ticks is not None:
            ax.set_xticks(xs, ticks, fontsize=7)
        ax.set_xlabel(name)
        ax.set_ylabel("success [%]")
        ax.set_ylim(-5, 105)
        ax.legend(fontsize=6)
    fig.suptitle(f"{campaign.name}: {campaign.runs} runs")
    fig.tight_layout()
    path.write(lambda f: fig.savefig(f, format="png", dpi=110), binary=True)
    plt.close(fig)
    return True


def worst_runs(table, k: int) -> list[int]:
    """The k worst runs: failures first, then by the largest error after settle_by (NaN: the worst)."""
    data = table.to_pydict()
    err = np.array([math.nan if v is None else v for v in data["max_error_after_settle"]], dtype=float)
    err = np.where(np.isnan(err), math.inf, err)
    order = sorted(range(len(err)), key=lambda i: (bool(data["success"][i]), -err[i], data["run"][i]))
    return [int(data["run"][i]) for i in order[:k]]


def replay_worst(campaign: Campaign, table, out: Path) -> list[int]:
    """worst.rrd: each of the k worst runs replayed into a recording of its own, merged into one file."""
    from ..engines.loop import simulate
    from ..recording import RerunRecorder
    from ..sinks import find_viewer

    runs = worst_runs(table, campaign.worst)
    if not runs:
        return runs
    target = Output(out / "worst.rrd", "--out")
    with tempfile.TemporaryDirectory(dir=out, prefix=".worst-") as tmp:
        parts = []
        for k in runs:
            case, point = campaign.run_index(k)
            scenario, _ = campaign.scenario(case, point)
            named = dataclasses.replace(
                scenario, name=f"{campaign.name}: run {k} (case {case}, {_label(campaign, point)})"
            )
            parts.append(str(Path(tmp) / f"run-{k}.rrd"))
            # each part is a file of --out's (a full disk while writing one names --out, not a --rrd sweep lacks)
            simulate(named, recorder=RerunRecorder(rrd=Output(parts[-1], "--out")))
        f = target.open(binary=True)
        f.close()
        merged = subprocess.run(
            [find_viewer(), "rrd", "merge", *parts, "-o", target.tmp], capture_output=True, text=True
        )
        if merged.returncode != 0:
            target.discard()
            raise OutputError("--out", f"cannot merge the worst runs' recordings: {merged.stderr.strip()[-300:]}")
        target.commit(open(target.tmp, "ab"))
    return runs


def write_report(campaign: Campaign, table, out: Path, *, quiet: bool = False) -> list[dict]:
    summary = summarise(campaign, table)
    Output(out / "summary.md", "--out").write_text(markdown(campaign, summary))
    if not figure(campaign, table, summary, Output(out / "summary.png", "--out")) and not quiet:
        print(
            "summary.png not written: matplotlib is not installed (pip install 'smpid-mujoco[plots]')", file=sys.stderr
        )
    if campaign.worst:
        replay_worst(campaign, table, out)
    else:  # worst = 0: a recording left by an earlier report of the same runs is not this one's
        (out / "worst.rrd").unlink(missing_ok=True)
    return summary
