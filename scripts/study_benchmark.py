"""The study's speed, measured side by side in one run: the two shipped campaigns on the default engine
(wall time of ``smpid-mujoco sweep``, the report included), and the analytic lanes against one serial
``simulate`` in run-steps per second — the standard model ideal, with the lab's sensors and delay, and
the identified models under them. Issue 22's targets are printed beside the figures.

    .venv/bin/python scripts/study_benchmark.py [--lanes 256] [--skip-campaigns]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from smpid_mujoco.batch import run_batch
from smpid_mujoco.loop import simulate
from smpid_mujoco.scenarios import load

ROOT = Path(__file__).resolve().parents[1]
LAB = {
    "sensors": {"encoder_counts_yaw": 4096, "encoder_counts_pitch": 4096, "noise_yaw": 1e-3, "noise_pitch": 1e-3,
                "rate": "filtered", "rate_bandwidth": 50.0, "delay": 1},
}  # fmt: skip
CASES = {  # (base scenario, its changes): the campaigns' kinds of run
    "standard model, ideal (robustness)": ("trms-rotor", {"plant": {"kind": "analytic"}}),
    "standard model, lab sensors + delay": ("trms-rotor", {"plant": {"kind": "analytic"}, **LAB}),
    "tastemirov2017, lab sensors + delay": ("trms-rotor-models", {"plant": {"kind": "analytic"}, **LAB}),
    "rotondo2013, lab sensors + delay": (
        "trms-rotor-models", {"plant": {"kind": "analytic", "model": "rotondo2013"}, **LAB}),
}  # fmt: skip


def lane_ratio(base: str, change: dict, lanes: int, duration: float = 5.0) -> tuple[float, float]:
    """(lane run-steps per second / serial run-steps per second, the lanes' rate)."""
    s = load(base, [change, {"run": {"duration": duration}}])
    steps = s.run.n_steps
    serial = []
    for _ in range(3):
        t0 = time.perf_counter()
        simulate(s)
        serial.append(steps / (time.perf_counter() - t0))
    scenarios = [load(base, [change, {"run": {"duration": duration}, "sensors": {"seed": k}}]) for k in range(lanes)]
    run_batch(scenarios[:2])  # compiled (or loaded from the cache) before timing
    batch = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_batch(scenarios)
        batch.append(lanes * steps / (time.perf_counter() - t0))
    return statistics.median(batch) / statistics.median(serial), statistics.median(batch)


def sweep_seconds(name: str) -> float:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "smpid_mujoco", "sweep", str(ROOT / "campaigns" / f"{name}.toml"),
               "--out", str(Path(out) / name), "--quiet"]  # fmt: skip
        subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lanes", type=int, default=256)
    ap.add_argument("--skip-campaigns", action="store_true")
    a = ap.parse_args()
    print("analytic lanes vs one serial simulate (run-steps/s, medians of 3):")
    for label, (base, change) in CASES.items():
        ratio, rate = lane_ratio(base, change, a.lanes)
        target = "target >= 300x" if "ideal" in label else "target >= 200x"
        print(f"  {label:40s} {ratio:6.0f}x  ({rate / 1e6:.2f} M run-steps/s; {target})")
    if not a.skip_campaigns:
        print("the shipped campaigns on the default engine (wall time, report included):")
        for name, target in (("robustness", 10.0), ("published_models", 60.0)):
            print(f"  {name:40s} {sweep_seconds(name):6.1f} s  (target <= {target:g} s)")


if __name__ == "__main__":
    main()
