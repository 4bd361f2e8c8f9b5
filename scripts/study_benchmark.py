"""Every speed target of the lanes work (issue 22), measured side by side in one run, each printed beside
its target: the analytic lanes against one serial ``simulate`` in run-steps per second (the standard
model ideal, with the lab's sensors and delay, the identified models under them); the MuJoCo lanes against
bare open-loop ``mujoco.batch.Batch`` stepping of the same model with the same threads; single closed-loop
runs against bare ``mj_step``; a second process's first lanes (numba's cache loaded, not compiled); the
vector environment over 64 lanes against a ``SyncVectorEnv``; and the two shipped campaigns on the default
engine (wall time of ``smpid-mujoco sweep``, the report included), and a ``tune`` of four fields with
2,000 runs (issue 23). Medians of 3 where repeated.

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

from smpid_mujoco.engines.batch import run_batch
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))  # the other benchmarks' measurements, reused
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


def mujoco_lanes_against_floor(lanes: int = 128, duration: float = 2.0) -> tuple[float, float]:
    """(the MuJoCo lanes' run-steps per second, / the physics floor with the beam moving), both on every core."""
    import os

    from campaign_benchmark import physics_floor

    from smpid_mujoco.engines.batch import run_mujoco_batch

    s = load("paper", [{"plant": {"kind": "mujoco"}, "run": {"duration": duration}}])
    scenarios = [load("paper", [{"plant": {"kind": "mujoco"}, "run": {"duration": duration},
                                 "initial": {"yaw": 0.5 + 1e-3 * k}}]) for k in range(lanes)]  # fmt: skip
    run_mujoco_batch(scenarios[:2], nthread=os.cpu_count() or 1)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_mujoco_batch(scenarios, nthread=os.cpu_count() or 1)
        times.append(time.perf_counter() - t0)
    rate = lanes * s.run.n_steps / statistics.median(times)
    return rate, rate / physics_floor(lanes, 2000, moving=True)


def single_runs() -> dict[str, float]:
    """Closed loop / bare mj_step per control step (benchmark.py's measurement), MuJoCo torque and rotor."""
    from benchmark import bare_mj_step, closed_loop

    out = {}
    for actuation in ("torque", "rotor"):
        s = load(
            "paper" if actuation == "torque" else "paper-rotor",
            [{"plant": {"kind": "mujoco"}, "run": {"duration": 3.0}}],
        )
        bare = statistics.median(bare_mj_step(s.run.n_steps) for _ in range(5))
        loop = statistics.median(closed_loop(s) for _ in range(5))
        out[actuation] = loop / bare
    return out


def cached_start() -> float:
    """Seconds from a fresh process's import of the batch engine to its first lanes done (median of 3)."""
    code = (
        "import time; t0 = time.perf_counter(); from smpid_mujoco.engines.batch import run_batch; "
        "from smpid_mujoco.scenarios import load; "
        "s = load('trms-rotor-models', [{'plant': {'kind': 'analytic'}, 'run': {'duration': 0.01}, "
        "'sensors': {'noise_yaw': 1e-3, 'delay': 1}}]); run_batch([s, s]); print(time.perf_counter() - t0)"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # the cache written, once
    return statistics.median(
        float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
        for _ in range(3)
    )


def sweep_seconds(name: str) -> float:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "smpid_mujoco", "sweep", str(ROOT / "campaigns" / f"{name}.toml"),
               "--out", str(Path(out) / name), "--quiet"]  # fmt: skip
        subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def tune_seconds(budget: int = 2000, cases: int = 20) -> float:
    """Wall time of ``smpid-mujoco tune`` of four fields with ``budget`` runs on the robustness campaign
    reduced to ``cases`` cases (issue 23's target: <= 2 min on analytic lanes), evaluations included."""
    import dataclasses

    from smpid_mujoco.campaign import load_campaign
    from smpid_mujoco.campaign.tune import tune

    c = dataclasses.replace(load_campaign(ROOT / "campaigns" / "robustness.toml"), cases=cases)
    fields = ",".join(f"controller.{axis}.{name}=0.01:1" for name in ("boundary_layer", "dead_zone")
                      for axis in ("yaw", "pitch"))  # fmt: skip
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        tune(c, fields, budget, Path(out) / "tune", quiet=True)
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
    rate, floor = mujoco_lanes_against_floor()
    print(
        f"MuJoCo lanes (paper, 128 lanes, every core): {rate / 1e3:.0f} k run-steps/s, {floor:.2f} x the physics "
        "floor (bare open-loop mujoco.batch, beam moving; target >= 0.9 x)"
    )
    for actuation, ratio in single_runs().items():
        target = 1.30 if actuation == "torque" else 1.46
        print(f"single MuJoCo run, {actuation}: closed loop {ratio:.2f} x bare mj_step (target <= {target} x)")
    print(f"a second process's first lanes, import included: {cached_start():.2f} s (target <= 1 s)")
    from env_benchmark import lanes_against_sync

    lanes_against_sync(64, 500)
    print(
        "MuJoCo fit of three parameters, 20 s: its Jacobian's columns are lanes, 1.08 x (docs/fit.md, 2 min a fit: "
        "not rerun here); target >= 3 x not met"
    )
    print(f"tune, 4 fields, 2,000 runs (robustness, 20 cases): {tune_seconds():.1f} s (target <= 120 s)")
    if not a.skip_campaigns:
        print("the shipped campaigns on the default engine (wall time, report included):")
        for name, target in (("robustness", 10.0), ("published_models", 60.0)):
            print(f"  {name:40s} {sweep_seconds(name):6.1f} s  (target <= {target:g} s)")


if __name__ == "__main__":
    main()
