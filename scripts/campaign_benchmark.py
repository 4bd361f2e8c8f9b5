"""Campaign throughput, measured side by side in one run: run-steps per second of a campaign on each
engine against one serial ``simulate`` process, Dask on one machine against the local engine (1 and 2
workers), the projected wall time of 10,000 runs x 10 s per plant, and a sweep's peak memory.

    .venv/bin/python scripts/campaign_benchmark.py [--runs 256] [--duration 10]

Issue 13's targets for the batched engine (mujoco.batch lockstep, a vectorised analytic RK4) are printed
beside the figures; that engine does not exist yet, so those lines say what the process-parallel engines
reach instead.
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
from smpid_mujoco.loop import simulate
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


def batch_rate(duration: float, lanes: int = 256) -> float:
    """Run-steps per second of one run_batch of ``lanes`` analytic runs, in this process (one core)."""
    from smpid_mujoco.batch import run_batch

    c = campaign("analytic", lanes, duration, lanes)
    scenarios = [c.scenario(k, 0)[0] for k in range(lanes)]
    run_batch(scenarios[:1])  # numba's compiled kernel loaded (or compiled, once per machine) first
    t0 = time.perf_counter()
    run_batch(scenarios)
    return lanes * scenarios[0].run.n_steps / (time.perf_counter() - t0)


def physics_floor(nsim: int = 256, steps: int = 2000) -> float:
    """Run-steps per second of bare open-loop mujoco.batch.Batch stepping of models/trms.xml, one thread
    per core: what no closed loop on MuJoCo can beat (the issue's physics floor)."""
    from mujoco.batch import Batch

    from smpid_mujoco.model import compile_model
    from smpid_mujoco.params import TRMSParams

    batch = Batch(compile_model(TRMSParams()), nsim, nthread=os.cpu_count() or 1, persistent=True)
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=256)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    print(f"{args.runs} runs of {args.duration:g} s at 1 ms per engine; {cores} cores")
    for kind in ("mujoco", "analytic"):
        one = serial_rate(kind, args.duration)
        local = engine_rate(kind, args.runs, args.duration, "local", None, 64)
        print(
            f"{kind:<8} serial simulate {one / 1e3:7.1f} k run-steps/s; local engine ({cores} workers) "
            f"{local / 1e3:7.1f} k run-steps/s = {local / one:.2f} x one serial process "
            f"(batch target: mujoco >= 2 x, analytic >= 100 x)"
        )
        steps = 10_000 * 10_000
        print(f"{kind:<8} 10,000 runs x 10 s on the local engine: {steps / local / 60:.1f} min (projected)")
        if kind == "mujoco":
            lanes = engine_rate(kind, args.runs, args.duration, "batch", None, 64)
            print(f"mujoco   batch engine (MuJoCo lanes, {cores} workers): {lanes / 1e3:7.1f} k run-steps/s = "
                  f"{lanes / one:.2f} x one serial process")  # fmt: skip
            floor = physics_floor()
            print(
                f"mujoco   physics floor (bare mujoco.batch.Batch, {cores} threads): {floor / 1e3:7.1f} k run-steps/s; "
                f"the local engine is {local / floor:.2f} x it, the batch engine {lanes / floor:.2f} x "
                "(target >= 0.9 x); 10,000 x 10 s at the floor: "
                f"{steps / floor / 60:.1f} min"
            )
    one = serial_rate("analytic", args.duration)
    lane = batch_rate(args.duration)
    print(
        f"analytic run_batch of 256 lanes, one core: {lane / 1e3:7.1f} k run-steps/s = {lane / one:.1f} x one serial "
        "simulate (target >= 100 x)"
    )
    batched = engine_rate("analytic", args.runs, args.duration, "batch", None, 128)
    print(
        f"analytic, batch engine ({cores} workers): {batched / 1e3:7.1f} k run-steps/s = "
        f"{batched / one:.1f} x one serial"
    )
    print(f"analytic 10,000 runs x 10 s on the batch engine: {10_000 * 10_000 / batched / 60:.1f} min (projected)")
    rates = {}
    for engine, workers in (("local", 1), ("local", 2), ("dask", 1), ("dask", 2)):
        rates[(engine, workers)] = engine_rate("analytic", args.runs, args.duration, engine, workers, 64)
        print(f"analytic, {engine} engine, {workers} worker(s): {rates[(engine, workers)] / 1e3:7.1f} k run-steps/s")
    for w in (1, 2):
        print(f"dask / local with {w} worker(s): {rates[('dask', w)] / rates[('local', w)]:.2f} x (target >= 0.9 x)")
    t0 = time.perf_counter()
    rss = peak_rss(10_000, 0.5)
    print(f"a 10,000-run sweep of 0.5 s analytic runs, batch engine: {time.perf_counter() - t0:.0f} s, "
          f"peak RSS {rss:.0f} MB (largest process; target <= 1 GB)")  # fmt: skip


if __name__ == "__main__":
    main()
