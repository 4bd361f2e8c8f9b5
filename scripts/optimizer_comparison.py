"""The bench's optimiser measured against another on the same budget (issue 32, item 2): scipy's
differential evolution against CMA-ES (the `cmaes` package, Hansen's algorithm with box bounds: what `tune`
and `bench` use since this measured it the better), both as `tune` runs them (``optimizer=``), each from no
start over a controller's declared tuning space, the same number of closed-loop runs, several seeds;
reported: the best training objective reached and the held-out success of the values each chose
(bench.judge: fresh draws), median and range over the seeds.

    .venv/bin/python scripts/optimizer_comparison.py [--tasks steps,tracking] [--controllers pid,smpid] \\
        [--budget 1500] [--seeds 3] [--held-out-cases 8]      # make optimizers: docs/bench.md's table
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from smpid_mujoco.bench import HELD_OUT_OFFSET, fields_of, judge, task_campaigns
from smpid_mujoco.campaign.tune import OPTIMIZERS, tune


def tuned_by(optimizer: str, task: str, kind: str, budget: int, seed: int, out: Path) -> tuple[float, dict]:
    """The best training objective and the chosen values of one tuning by ``optimizer``, from no start."""
    pooled = task_campaigns(task, kind)
    r = tune(pooled[0], fields_of(kind), budget, out, seed=seed, held_out_seed=pooled[0].seed + HELD_OUT_OFFSET,
             quiet=True, also=tuple(pooled[1:]), start=False, optimizer=optimizer)  # fmt: skip
    return min(e["objective"] for e in r.evaluations), r.tuned


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="steps", help="comma-separated (bench.tasks.TASKS)")
    parser.add_argument("--controllers", default="pid,super-twisting")
    parser.add_argument("--budget", type=int, default=1500)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--held-out-cases", type=int, default=8)
    args = parser.parse_args()
    print(f"{args.budget} runs per tuning, {args.seeds} seeds, {args.held_out_cases} fresh draws per model; median "
          "[range] over the seeds\n")  # fmt: skip
    print("| task | controller | optimiser | best training objective | held-out success [%] |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for task, kind in ((t, k) for t in args.tasks.split(",") for k in args.controllers.split(",")):
            for optimizer in ("differential-evolution", "cma-es"):
                objectives, successes = [], []
                for seed in range(args.seeds):
                    out = Path(tmp) / f"{optimizer}-{task}-{kind}-{seed}"
                    best, values = tuned_by(optimizer, task, kind, args.budget, seed, out)
                    objectives.append(best)
                    successes.append(judge(task, kind, values, args.held_out_cases)["success"])

                def cell(v, fmt):
                    return f"{statistics.median(v):{fmt}} [{min(v):{fmt}}–{max(v):{fmt}}]"

                row = f"| {task} | `{kind}` | {OPTIMIZERS[optimizer]} | {cell(objectives, '.3f')} |"
                print(f"{row} {cell(successes, '.0f')} |", flush=True)


if __name__ == "__main__":
    main()
