"""The rate estimators on the lab scenario: each estimate's RMS error against the plant's true rate, per
axis, over several noise seeds, beside the 50 rad/s filtered difference's (issue 23's target: the Kalman
filter's at most a third of it), and the tracking error it leaves.

The observers' defaults (sensors.kalman_acceleration_noise, kalman_disturbance_drift, eso_bandwidth) are
the best of the grid printed with ``--grid``, measured on seed 1 only; the table is over seeds 1..5, so
seeds 2..5 are draws the defaults were not chosen on.

    .venv/bin/python scripts/estimators.py [--duration 40] [--seeds 5] [--grid] [--out results/estimators.md]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
from pathlib import Path

import numpy as np

from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.outputs import Output
from smpid_mujoco.scenarios import load

ESTIMATORS = {
    "filtered (50 rad/s)": {"rate": "filtered"},
    "levant (L = 200)": {"rate": "levant"},
    "kalman (defaults)": {"rate": "kalman"},
    "eso (defaults)": {"rate": "eso"},
}


def errors(sensors: dict, seed: int, duration: float) -> tuple[float, float, float, float]:
    """(yaw rate RMS, pitch rate RMS, yaw tracking RMS over the second half, pitch's) on lab; inf if diverged.
    The first second (the estimators' start) is left out of the rate errors."""
    trajectory = simulate(load("lab", [{"run": {"duration": duration}, "sensors": {**sensors, "seed": seed}}]))
    if trajectory.diverged:
        return (np.inf,) * 4
    t = trajectory["t"]
    m, late = t >= 1.0, t >= duration / 2
    rate = [float(np.sqrt(np.mean((trajectory[f"{a}_rate_est"][m] - trajectory[f"{a}_rate"][m]) ** 2))) for a in AX]
    track = [float(np.sqrt(np.mean((trajectory[f"{a}_ref"][late] - trajectory[a][late]) ** 2))) for a in AX]
    return (*rate, *track)


AX = ("yaw", "pitch")


def table(duration: float, seeds: int) -> list[str]:
    rows = {name: [errors(s, seed, duration) for seed in range(1, seeds + 1)] for name, s in ESTIMATORS.items()}
    med = {name: [statistics.median(r[i] for r in runs) for i in range(4)] for name, runs in rows.items()}
    base = med["filtered (50 rad/s)"]
    lines = [
        f"# Rate estimators on `lab` ({duration:g} s, noise seeds 1-{seeds}; medians)",
        "",
        "| estimator | yaw rate RMS [rad/s] | ratio to filtered | pitch rate RMS [rad/s] | ratio to filtered | "
        "yaw tracking RMS, 2nd half [rad] | pitch tracking RMS [rad] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, (y, p, ty, tp) in med.items():
        lines.append(f"| {name} | {y:.4g} | {y / base[0]:.3f} | {p:.4g} | {p / base[1]:.3f} | {ty:.3g} | {tp:.3g} |")
    return lines


def grid(duration: float) -> list[str]:
    """The observers' constants tried on seed 1: ratios of rate RMS to the filtered difference's."""
    base = errors(ESTIMATORS["filtered (50 rad/s)"], 1, duration)
    lines = ["", f"Grid (seed 1, {duration:g} s): rate RMS / the filtered difference's, yaw and pitch", ""]
    for sa, sd in itertools.product((0.02, 0.1, 0.5, 2.0, 20.0), (0.05, 0.2, 1.0, 20.0)):
        e = errors({"rate": "kalman", "kalman_acceleration_noise": sa, "kalman_disturbance_drift": sd}, 1, duration)
        lines.append(f"- kalman sigma_a = {sa:g}, drift = {sd:g}: {e[0] / base[0]:.3f}, {e[1] / base[1]:.3f}")
    for w in (5.0, 10.0, 20.0, 50.0, 100.0):
        e = errors({"rate": "eso", "eso_bandwidth": w}, 1, duration)
        lines.append(f"- eso bandwidth = {w:g} rad/s: {e[0] / base[0]:.3f}, {e[1] / base[1]:.3f}")
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--grid", action="store_true", help="also the grid the observers' defaults were chosen on")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    lines = table(args.duration, args.seeds) + (grid(args.duration / 2) if args.grid else [])
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out is not None:
        Output(args.out, "--out").write_text(text)  # atomic: the old file or the new one


if __name__ == "__main__":
    main()
