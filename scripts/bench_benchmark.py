"""What the benchmark's tunings cost (docs/speed.md): the lane-step of each controller on the benchmark's
tasks (the lab's sensors, the three models; the whole of run_batch: the lanes and their setup), and one
generation of a tuning evaluated as one batch of lanes against candidate by candidate (what tune does),
side by side in one process, medians of --repeat; then where a lane-step goes on each model (``--models``):
the PID's lanes of `steps` as the task runs them, and with the voltage actuation's model-based additions
(controller.motor_lag_compensation, cross_reaction_feedforward, gravity_feedforward) taken off one after
another — other controllers, so other runs: what each addition costs, not a lever.

    .venv/bin/python scripts/bench_benchmark.py [--repeat 3] [--controllers pid,smpid,super-twisting,lqi]
    .venv/bin/python scripts/bench_benchmark.py --models [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from smpid_mujoco.bench import fields_of, task_campaigns
from smpid_mujoco.campaign.tune import evaluate, parse_fields
from smpid_mujoco.engines.batch import run_batch


def lane_step(
    task: str, kind: str, lanes: int, repeat: int, model: int | None = None, off: dict | None = None
) -> float:
    """µs per lane-step of ``lanes`` lanes of the task (its models in turn, or the ``model``-th alone, with
    the fields ``off`` set), compiled (warmed first)."""
    scenarios = []
    campaigns = task_campaigns(task, kind, cases=-(-lanes // 3) if model is None else lanes)
    for c in campaigns if model is None else campaigns[model : model + 1]:
        c = dataclasses.replace(c, fixed={**c.fixed, **(off or {})})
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


# the voltage actuation's model-based additions, taken off one after another (docs/speed.md)
ADDITIONS = (
    ("as the task runs", {}),
    ("without the motor-lag compensation", {"controller.motor_lag_compensation": 0.0}),
    ("and without the cross-reaction feed-forward", {"controller.cross_reaction_feedforward": False}),
    ("and without the gravity feed-forward", {"controller.gravity_feedforward": False}),
)


def models(repeat: int) -> None:
    from smpid_mujoco.bench.tasks import MODEL_NAMES

    print("| the PID's lanes of steps, 16 a model [µs per lane-step] | " + " | ".join(MODEL_NAMES) + " |")
    print("|---|" + "---|" * len(MODEL_NAMES))
    off: dict = {}
    for label, more in ADDITIONS:
        off = {**off, **more}
        cells = [f"{lane_step('steps', 'pid', 16, repeat, m, off):.3f}" for m in range(len(MODEL_NAMES))]
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--controllers", default="pid,smpid,super-twisting,lqi")
    parser.add_argument("--models", action="store_true", help="where a lane-step goes on each model")
    args = parser.parse_args()
    if args.models:
        return models(args.repeat)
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
