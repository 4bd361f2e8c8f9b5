"""The study's figures that docs/campaigns.md quotes beyond the campaigns' own summaries, recomputed from
their cases.parquet: per controller the success rate, how many runs keep a motor saturated over the last
second, the yaw |final error| median and 90th percentile; on the robustness campaign the paired comparison
of the paper's law with its frozen-gain variant on the same draws, and the success rate by fifth of the
pitch inertia and with the cross-reaction gain near +0.2 (its sign reversed).

    .venv/bin/python scripts/study_facts.py [--results results] [--out results/study/facts.md]

Run by ``make study`` after the two campaigns (tests/test_campaign.py runs it on a reduced study).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smpid_mujoco.campaign.report import quantile_with_interval
from smpid_mujoco.outputs import Output

HEAD = "| {} | runs | success | saturated last 1 s | yaw \\|final error\\| p50, p90 [rad] |"


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def controller_rows(table: dict, by: str = "controller.kind") -> list[str]:
    """| controller | runs | success | saturated over the last second | yaw |final error| p50, p90 |"""
    lines = []
    kinds = list(dict.fromkeys(table[by]))
    for kind in kinds:
        m = np.array([k == kind for k in table[by]])
        err = np.array([np.nan if v is None else v for v in np.array(table["yaw.final_error"], dtype=object)[m]])
        err = np.abs(err[np.isfinite(err)])
        # the campaign report's own percentile (inverted CDF: an observed value), so both tables agree
        p50, p90 = (f"{quantile_with_interval(err, q)[0]:.3g}" if err.size else "-" for q in (0.5, 0.9))
        success = np.array(table["success"])[m]
        saturated = np.array(table["saturated_last"])[m]
        lines.append(f"| {kind} | {m.sum()} | {_pct(success.mean())} | {_pct(saturated.mean())} | {p50}, {p90} |")
    return lines


def robustness(table: dict) -> list[str]:
    kind = np.array(table["controller.kind"])
    case = np.array(table["case"])
    success = np.array(table["success"])
    out = ["## Robustness", "", HEAD.format("controller"), "|---|---|---|---|---|", *controller_rows(table), ""]
    law, frozen = (dict(zip(case[kind == k], success[kind == k])) for k in ("smpid", "fixed-gains"))
    both = sorted(set(law) & set(frozen))
    if both:
        only_law = np.mean([law[c] and not frozen[c] for c in both])
        only_frozen = np.mean([frozen[c] and not law[c] for c in both])
        out += [f"Same draws ({len(both)} cases): smpid succeeds where fixed-gains fails in {_pct(only_law)}, the "
                f"reverse in {_pct(only_frozen)}.", ""]  # fmt: skip
    inertia, kc = np.array(table["params.I1"], dtype=float), np.array(table["params.kc"], dtype=float)
    edges = np.quantile(inertia, [0.2, 0.8])
    out += ["| controller | lightest fifth of I1 | heaviest fifth of I1 | kc > 0.16 |", "|---|---|---|---|"]
    for k in dict.fromkeys(kind):
        m = kind == k
        light, heavy, reversed_ = m & (inertia <= edges[0]), m & (inertia >= edges[1]), m & (kc > 0.16)
        cells = [_pct(success[s].mean()) if s.any() else "-" for s in (light, heavy, reversed_)]
        out.append(f"| {k} | {' | '.join(cells)} |")
    return out + [""]


def published_models(table: dict) -> list[str]:
    model = [f"{m} / {k}" for m, k in zip(table["plant.model"], table["controller.kind"])]
    rows = controller_rows({**table, "key": model}, "key")
    return ["## The published models", "", HEAD.format("model / controller"), "|---|---|---|---|---|", *rows, ""]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--out", type=Path, default=Path("results/study/facts.md"))
    args = ap.parse_args(argv)
    text = ["# The study's figures (scripts/study_facts.py, from each campaign's cases.parquet)", ""]
    for name, facts in (("robustness", robustness), ("published_models", published_models)):
        path = args.results / name / "cases.parquet"
        if path.exists():
            text += facts(pq.read_table(path).to_pydict())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Output(args.out, "--out").write_text("\n".join(text))  # atomic: a reader sees the old file or the new one
    print("\n".join(text))


if __name__ == "__main__":
    main()
