"""The bench's optimiser measured against another on the same budget (issue 32, item 2): scipy's
differential evolution (what `tune` and `bench` use) against CMA-ES (the `cmaes` package, Hansen's
algorithm with box bounds), each from no start over a controller's declared tuning space, the same number of
closed-loop runs, several seeds; reported: the best training objective reached and the held-out success
of the values each chose (bench.judge: fresh draws), median and range over the seeds.

    .venv/bin/pip install cmaes
    .venv/bin/python scripts/optimizer_comparison.py [--task steps] [--controllers pid,super-twisting] \\
        [--budget 1500] [--seeds 3] [--held-out-cases 8]
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
from pathlib import Path

import numpy as np

from smpid_mujoco.bench import HELD_OUT_OFFSET, fields_of, judge, task_campaigns
from smpid_mujoco.campaign.tune import evaluate, objective, parse_fields, tune


def by_de(task: str, kind: str, budget: int, seed: int, out: Path) -> tuple[float, dict]:
    pooled = task_campaigns(task, kind)
    r = tune(pooled[0], fields_of(kind), budget, out, seed=seed, held_out_seed=pooled[0].seed + HELD_OUT_OFFSET,
             quiet=True, also=tuple(pooled[1:]), start=False)  # fmt: skip
    return min(e["objective"] for e in r.evaluations), r.tuned


def by_cma(task: str, kind: str, budget: int, seed: int) -> tuple[float, dict]:
    from cmaes import CMA

    pooled = task_campaigns(task, kind)
    fields = parse_fields(fields_of(kind), pooled[0])
    d, runs = len(fields), sum(c.runs for c in pooled)
    per_generation = max(5, 3 * d)  # tune's, so that both take the same runs per generation
    generations = budget // runs // per_generation
    opt = CMA(mean=np.full(d, 0.5), sigma=0.3, bounds=np.array([[0.0, 1.0]] * d), seed=seed,
              population_size=per_generation)  # fmt: skip
    best, chosen = math.inf, None
    for _ in range(generations):
        xs = [opt.ask() for _ in range(opt.population_size)]
        values = [{f.name: f.value(float(u)) for f, u in zip(fields, x)} for x in xs]
        scores = [objective(s, c, runs) for s, c in evaluate(pooled, values)]
        opt.tell(list(zip(xs, scores)))
        for v, s in zip(values, scores):
            if s < best:
                best, chosen = s, v
    return best, chosen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="steps")
    parser.add_argument("--controllers", default="pid,super-twisting")
    parser.add_argument("--budget", type=int, default=1500)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--held-out-cases", type=int, default=8)
    args = parser.parse_args()
    print(f"task {args.task}, {args.budget} runs per tuning, {args.seeds} seeds; median [range] over the seeds\n")
    print("| controller | optimiser | best training objective | held-out success [%] |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.controllers.split(","):
            for name in ("differential evolution", "CMA-ES"):
                objectives, successes = [], []
                for seed in range(args.seeds):
                    if name == "CMA-ES":
                        best, values = by_cma(args.task, kind, args.budget, seed)
                    else:
                        best, values = by_de(args.task, kind, args.budget, seed, Path(tmp) / f"{kind}-{seed}")
                    objectives.append(best)
                    successes.append(judge(args.task, kind, values, args.held_out_cases)["success"])

                def cell(v, fmt):
                    return f"{statistics.median(v):{fmt}} [{min(v):{fmt}}–{max(v):{fmt}}]"

                print(f"| `{kind}` | {name} | {cell(objectives, '.3f')} | {cell(successes, '.0f')} |", flush=True)


if __name__ == "__main__":
    main()
