"""Campaign throughput, measured side by side in one run: run-steps per second of each engine against
one serial ``simulate`` process, the batch engine's MuJoCo lanes against the physics floor (bare
open-loop ``mujoco.batch.Batch`` stepping of the same model with the same threads), the analytic lanes
against serial runs, 10,000 runs x 10 s per plant (analytic measured, MuJoCo projected from the
measured rate), Dask on one machine against the batch engine with 1 and 2 workers (both run shards of
lanes), and a 10,000-run sweep's peak memory. Issue 13's targets are printed beside the figures.

    .venv/bin/python scripts/campaign_benchmark.py [--runs 256] [--duration 10]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from smpid_mujoco.campaign import sweep
from smpid_mujoco.campaign.spec import from_dict
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load

ROOT = Path(__file__).resolve().parents[1]


def campaign(kind: str, runs: int, duration: float, shard: int):
    return from_dict(
        {
            "name": f"bench-{kind}",
            "base": "paper",
            "cases": runs,
            "seed": 1,
            "shard_size": shard,
            "worst": 0,
            "set": {"plant": {"kind": kind}, "run": {"duration": duration}},
            "vary": {"params": {"I1": {"relative": 0.2}, "I2": {"relative": 0.2}}},
        }
    )


def serial_rate(kind: str, duration: float, repeats: int = 5) -> float:
    """Run-steps per second of one serial simulate (the median of repeats)."""
    s = load("paper", [{"plant": {"kind": kind}, "run": {"duration": duration}}])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(s)
        times.append(time.perf_counter() - t0)
    return s.run.n_steps / statistics.median(times)


def batch_rate(duration: float, lanes: int = 256, repeats: int = 3) -> float:
    """Run-steps per second of one run_batch of ``lanes`` analytic runs, in this process (one core)."""
    from smpid_mujoco.engines.batch import run_batch

    c = campaign("analytic", lanes, duration, lanes)
    scenarios = [c.scenario(k, 0)[0] for k in range(lanes)]
    run_batch(scenarios[:1])  # numba's compiled kernel loaded (or compiled, once per machine) first
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_batch(scenarios)
        times.append(time.perf_counter() - t0)
    return lanes * scenarios[0].run.n_steps / statistics.median(times)


def physics_floor(nsim: int = 256, steps: int = 2000, moving: bool = False) -> float:
    """Run-steps per second of bare open-loop mujoco.batch.Batch stepping of models/trms.xml, one thread
    per core: what no closed loop on MuJoCo can beat (the issue's physics floor). ``moving``: with
    constant non-zero inputs, so the beam moves as in a closed-loop run (at rest, stepping is cheaper)."""
    import numpy as np
    from mujoco.batch import Batch

    from smpid_mujoco.model import compile_model
    from smpid_mujoco.params import TRMSParams

    batch = Batch(compile_model(TRMSParams()), nsim, nthread=os.cpu_count() or 1, persistent=True)
    if moving:
        ctrl = batch.bind("ctrl")
        ctrl[:] = 0.05 * np.random.default_rng(0).uniform(-1.0, 1.0, ctrl.shape)
    batch.step(nstep=1)
    t0 = time.perf_counter()
    for _ in range(steps):
        batch.step(nstep=1)
    return nsim * steps / (time.perf_counter() - t0)


def engine_rate(kind: str, runs: int, duration: float, engine: str, workers: int | None, shard: int) -> float:
    c = campaign(kind, runs, duration, shard)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        sweep(c, Path(tmp) / "out", engine_name=engine, workers=workers, quiet=True, report=False)
        wall = time.perf_counter() - t0
    return runs * round(duration / 0.001) / wall


def peak_rss(runs: int, duration: float, engine: str = "batch") -> float:
    """Peak RSS [MB] of a whole sweep command's processes (the largest one, as /usr/bin/time reports)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_text(
            f'base = "paper"\ncases = {runs}\nworst = 0\n[set]\nplant.kind = "analytic"\nrun.duration = {duration}\n'
            "[vary]\nparams.I1 = {relative = 0.2}\n"
        )
        code = (
            "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True); "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
        )
        cmd = [sys.executable, "-m", "smpid_mujoco", "sweep", str(path), "--out", str(Path(tmp) / "o"), "--quiet"]
        cmd += ["--engine", engine]
        out = subprocess.run([sys.executable, "-c", code, *cmd], capture_output=True, text=True, check=True)
        return int(out.stdout.split()[-1]) / 1024


def task_lanes(runs: int, duration: float, repeats: int = 3, kind: str = "analytic") -> None:
    """The batch engine's throughput with tasks of at most engines.TASK_LANES lanes (the progress bar moves per
    task) against whole shards of 256, side by side, medians of ``repeats``."""
    from smpid_mujoco.campaign import engines

    c = campaign(kind, runs, duration, 256)
    times: dict[int, list[float]] = {}
    shipped = engines.TASK_LANES
    for _ in range(repeats):
        for lanes in (256, 64, shipped):
            engines.TASK_LANES = lanes
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                sweep(c, d, engine_name="batch", quiet=True, report=False)
                times.setdefault(lanes, []).append(time.perf_counter() - t0)
    engines.TASK_LANES = shipped
    whole = statistics.median(times[256])
    for lanes, ts in times.items():
        took = statistics.median(ts)
        print(f"{kind:8s} batch engine, tasks of <= {lanes:3d} lanes: {took:6.2f} s for {runs} runs of {duration:g} s "
              f"= {whole / took:.2f} x the speed of whole shards")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=256)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--task-lanes", action="store_true", help="only the batch engine's task size against shards")
    args = ap.parse_args()
    if args.task_lanes:
        for kind in ("analytic", "mujoco"):
            task_lanes(args.runs, args.duration, kind=kind)
        return
    cores = os.cpu_count() or 1
    steps_10k = 10_000 * round(10.0 / 0.001)
    print(f"{args.runs} runs of {args.duration:g} s at 1 ms per engine; {cores} cores")
    # ---- MuJoCo ----
    one = serial_rate("mujoco", args.duration)
    local = engine_rate("mujoco", args.runs, args.duration, "local", None, 64)
    floors = [physics_floor()]
    lanes = engine_rate("mujoco", max(args.runs, 512), args.duration, "batch", None, 256)
    floors.append(physics_floor())
    moving = physics_floor(moving=True)
    floor = statistics.median(floors)
    print(f"mujoco   serial simulate {one / 1e3:7.1f} k run-steps/s")
    print(f"mujoco   local engine ({cores} workers, runs one by one): {local / 1e3:7.1f} k run-steps/s = "
          f"{local / one:.2f} x serial")  # fmt: skip
    print(
        f"mujoco   batch engine ({cores} workers, lanes): {lanes / 1e3:7.1f} k run-steps/s = "
        f"{lanes / one:.2f} x serial (target >= 2 x)"
    )
    print(
        f"mujoco   physics floor, bare mujoco.batch.Batch at rest, {cores} threads: {floor / 1e3:7.1f} k run-steps/s "
        f"(before and after: {floors[0] / 1e3:.0f}, {floors[1] / 1e3:.0f}); moving (constant inputs): "
        f"{moving / 1e3:.0f} k = {moving / floor:.2f} x at rest"
    )
    print(
        f"mujoco   batch engine = {lanes / floor:.2f} x the floor at rest (target >= 0.9 x), "
        f"{lanes / moving:.2f} x the moving floor; the local engine {local / floor:.2f} x"
    )
    print(
        f"mujoco   10,000 runs x 10 s: batch engine {steps_10k / lanes / 60:.1f} min (projected from its rate), "
        f"at the floor {steps_10k / floor / 60:.1f} min -> {floor / lanes:.2f} x it (target <= 1.2 x)"
    )
    # ---- analytic ----
    one = serial_rate("analytic", args.duration)
    local = engine_rate("analytic", args.runs, args.duration, "local", None, 64)
    lane = batch_rate(args.duration)
    print(f"analytic serial simulate {one / 1e3:7.1f} k run-steps/s; local engine {local / one:.1f} x serial")
    print(f"analytic run_batch of 256 lanes, one core: {lane / 1e3:7.1f} k run-steps/s = {lane / one:.1f} x serial")
    t0 = time.perf_counter()
    batched = engine_rate("analytic", 10_000, 10.0, "batch", None, 256)
    wall = time.perf_counter() - t0
    print(
        f"analytic 10,000 runs x 10 s, batch engine ({cores} workers): {wall:.1f} s wall, "
        f"{batched / 1e3:7.1f} k run-steps/s = {batched / one:.1f} x serial (target >= 100 x; well under a minute)"
    )
    # ---- Dask on this machine against the batch engine: the same shards of lanes ----
    rates = {}
    for engine, workers in (("batch", 1), ("dask", 1), ("batch", 2), ("dask", 2)):
        rates[(engine, workers)] = engine_rate("analytic", 10_000, 10.0, engine, workers, 256)
        rate = rates[(engine, workers)]
        print(f"analytic 10,000 runs, {engine} engine, {workers} worker(s): {rate / 1e3:7.1f} k run-steps/s")
    for w in (1, 2):
        ratio = rates[("dask", w)] / rates[("batch", w)]
        print(f"dask / batch engine with {w} worker(s): {ratio:.2f} x (target >= 0.9 x the local engine)")
    print(f"dask (lanes) / local engine (runs one by one, {cores} workers): {rates[('dask', 2)] / local:.1f} x")
    t0 = time.perf_counter()
    rss = peak_rss(10_000, 0.5)
    print(f"a 10,000-run sweep of 0.5 s analytic runs, batch engine: {time.perf_counter() - t0:.0f} s, "
          f"peak RSS {rss:.0f} MB (largest process; target <= 1 GB)")  # fmt: skip


if __name__ == "__main__":
    main()
