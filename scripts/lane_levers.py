"""The levers issue 32 names for the lane-step, measured side by side in one process on ``trms-rotor`` with
the lab's sensors (encoders, noise, filtered rates, one sample of delay: the issue's target case, <= 0.1 us
a lane-step):

- the analytic lane kernel as shipped (``batch_kernel.lanes``: every option a run-time branch);
- the same kernel specialised to the options this campaign uses, the unused branches compiled out: a copy
  of ``_lanes``'s text with the flags fixed (the standard model, rotor actuation, conditions on, references
  through the prefilter, the standard model believed), compiled by numba — its lanes checked equal to the
  shipped kernel's bit for bit;
- the floor that no bit-for-bit lane can go below: the C library's sine and cosine of the four RK4 stages
  of a step (kernels/standard.py), alone in a compiled loop.

The kernels are timed alone (the call run_batch makes, without its setup) and ``run_batch`` whole;
medians of ``--repeat``, the two kernels alternating.

    .venv/bin/python scripts/lane_levers.py [--lanes 128] [--repeat 5]
"""

from __future__ import annotations

import argparse
import inspect
import math
import statistics
import time

import numpy as np

from smpid_mujoco.engines import batch, batch_kernel
from smpid_mujoco.scenarios import load

LAB = {"encoder_counts_yaw": 4096, "encoder_counts_pitch": 4096, "noise_yaw": 1e-3, "noise_pitch": 1e-3,
       "rate": "filtered", "rate_bandwidth": 50.0, "delay": 1}  # fmt: skip


def specialised():
    """``_lanes`` with this campaign's options fixed (module docstring), compiled."""
    from numba import njit

    text = inspect.getsource(getattr(batch_kernel._lanes, "py_func", batch_kernel._lanes))
    text = text.replace("def _lanes(", "def _lanes_specialised(", 1)
    fixed = "    rotor = True\n    conditioned = True\n    referenced = True\n"
    for old, new in (("    n = P.shape[0]\n", "    n = P.shape[0]\n" + fixed), ("code = model[i]", "code = 0"),
                     ("believed, Kbl = belief[i], Kb[i]", "believed, Kbl = 0, Kb[i]")):  # fmt: skip
        assert text.count(old) == 1, old
        text = text.replace(old, new, 1)
    namespace = dict(vars(batch_kernel))
    exec(text, namespace)  # noqa: S102 - the kernel's own text, its flags fixed
    return njit(cache=False)(namespace["_lanes_specialised"])


def floor(repeat: int) -> float:
    from numba import njit

    @njit
    def trig(n, q):
        acc = 0.0
        for _ in range(n):
            for _stage in range(4):
                acc += math.sin(q) + math.cos(q)
                q += 1e-6
        return acc

    trig(10, 0.1)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        trig(2_000_000, 0.1)
        times.append((time.perf_counter() - t) / 2e6 * 1e6)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lanes", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    runs = [load("trms-rotor", [{"plant": {"kind": "analytic"}, "run": {"duration": 5.0},
                                 "sensors": {**LAB, "seed": k}}]) for k in range(args.lanes)]  # fmt: skip
    lane_steps = sum(s.run.n_steps for s in runs)
    kernels = {"as shipped": batch_kernel.lanes, "specialised": specialised()}
    kernel_times: dict = {k: [] for k in kernels}
    whole_times: dict = {k: [] for k in kernels}
    out: dict = {}

    def timed(f, label):
        def call(*a):
            t = time.perf_counter()
            f(*a)
            kernel_times[label].append(time.perf_counter() - t)

        return call

    try:
        for f in kernels.values():  # compiled (or loaded) first
            batch.lanes = f
            batch.run_batch(runs[:2])
        for _ in range(args.repeat):
            for label, f in kernels.items():
                batch.lanes = timed(f, label)
                t = time.perf_counter()
                out[label] = batch.run_batch(runs)
                whole_times[label].append(time.perf_counter() - t)
    finally:
        batch.lanes = kernels["as shipped"]
    a, b = out["as shipped"], out["specialised"]
    same = all(set(x.arrays) == set(y.arrays) and all(np.array_equal(x[k], y[k], equal_nan=True) for k in x.arrays)
               for x, y in zip(a, b))  # fmt: skip
    print(f"trms-rotor, the lab's sensors, {args.lanes} lanes of 5 s, medians of {args.repeat}:")
    print("| kernel | the kernel alone [us per lane-step] | run_batch whole [us per lane-step] |")
    print("|---|---|---|")
    for label in kernels:
        k, w = (statistics.median(t) / lane_steps * 1e6 for t in (kernel_times[label], whole_times[label]))
        print(f"| {label} | {k:.3f} | {w:.3f} |")
    ratio = statistics.median(kernel_times["specialised"]) / statistics.median(kernel_times["as shipped"])
    print(f"specialised / as shipped, the kernel alone: {ratio:.2f} (lanes equal bit for bit: {same})")
    print(f"the floor (four sines and cosines a step, the C library's): {floor(args.repeat):.3f} us per lane-step")


if __name__ == "__main__":
    main()
