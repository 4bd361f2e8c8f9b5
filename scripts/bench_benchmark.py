"""What the benchmark's tunings cost (docs/speed.md): the lane-step of each controller on the benchmark's
tasks (the lab's sensors, the three models; the whole of run_batch: the lanes and their setup), and one
generation of a tuning evaluated as one batch of lanes against candidate by candidate (what tune does),
side by side in one process, medians of --repeat.

    .venv/bin/python scripts/bench_benchmark.py [--repeat 3] [--controllers pid,smpid,super-twisting,lqi]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from smpid_mujoco.bench import fields_of, task_campaigns
from smpid_mujoco.campaign.tune import evaluate, parse_fields
from smpid_mujoco.engines.batch import run_batch


def lane_step(task: str, kind: str, lanes: int, repeat: int) -> float:
    """µs per lane-step of ``lanes`` lanes of the task (its models in turn), compiled (warmed first)."""
    scenarios = []
    campaigns = task_campaigns(task, kind, cases=-(-lanes // 3))
    for c in campaigns:
        scenarios += [c.scenario(k, 0)[0] for k in range(c.runs)]
    run_batch(scenarios[:3])  # compile
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run_batch(scenarios)
        times.append(time.perf_counter() - t0)
    steps = sum(len(tr) for tr in out)
    return statistics.median(times) / steps * 1e6


def generation(task: str, kind: str, candidates: int, repeat: int) -> tuple[float, float]:
    """Seconds for one generation of ``candidates`` (random points of the kind's tuning space) on the task's
    training draws: (one batch, candidate by candidate)."""
    pooled = task_campaigns(task, kind)
    fields = parse_fields(fields_of(kind), pooled[0])
    rng = np.random.default_rng(0)
    values = [{f.name: f.value(float(rng.random())) for f in fields} for _ in range(candidates)]
    evaluate(pooled, values[:1])  # compile
    together, apart = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        a = evaluate(pooled, values)
        together.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        b = [evaluate(pooled, [v])[0] for v in values]
        apart.append(time.perf_counter() - t0)
        assert a == b  # the same numbers either way (lanes are independent)
    return statistics.median(together), statistics.median(apart)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--controllers", default="pid,smpid,super-twisting,lqi")
    args = parser.parse_args()
    kinds = args.controllers.split(",")
    print(
        "| controller | lane-step on steps, 48 lanes [µs] | a generation of 12 as one batch [s] | candidate by "
        "candidate [s] | ratio |"
    )
    print("|---|---|---|---|---|")
    for kind in kinds:
        us = lane_step("steps", kind, 48, args.repeat)
        together, apart = generation("steps", kind, 12, args.repeat)
        print(f"| `{kind}` | {us:.3f} | {together:.2f} | {apart:.2f} | {apart / together:.2f} |", flush=True)


if __name__ == "__main__":
    main()
