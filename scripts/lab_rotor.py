"""The lab-rotor scenario's study: each controller tuned with the same budget for the voltage-limited TRMS
under the lab's sensors, the controller believing the standard model on every plant, and the best judged.

1. ``smpid-mujoco tune`` (differential evolution, seed 0, the same budget of runs for each) of the PID
   baseline and of the paper's law, each also with the Kalman filter's disturbance estimate subtracted
   (VARIANTS), on ``campaigns/lab_rotor_tuning.toml`` (the three published models as plants, draws of
   noise and initial pose on each; analytic lanes) pooled with ±20 % draws of the standard plant
   (:func:`uncertain_training`: what the goal asks of the scenario on all three models and under
   uncertainty, both seen by the tuning), each over its own constants, the motor-lag compensation, the
   Kalman filter's disturbance drift and the friction feed-forward's fraction. Each is judged on fresh
   draws too (the held-out seeds). The best on the training draws (tune's objective) is the one
   ``lab-rotor`` ships.
2. The shipped ``scenarios/lab_rotor.toml`` against the rotor goal on every model and both plants
   (``--model M --plant P``), and the +-20 % plant-uncertainty campaign ``campaigns/lab_rotor.toml`` on it.

    .venv/bin/python scripts/lab_rotor.py [--budget 16128] [--out results/lab_rotor] [--cases 1000]

``make lab-rotor`` runs it as shipped (≈ 17 min here from scratch, two tunings at a time); tests/test_lab_rotor.py
runs a reduced version.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from smpid_mujoco import load_scenario, simulate
from smpid_mujoco.campaign import load_campaign
from smpid_mujoco.campaign.report import rate_text
from smpid_mujoco.campaign.run import judge
from smpid_mujoco.campaign.spec import Campaign
from smpid_mujoco.campaign.tune import objective, tune, tuned_values
from smpid_mujoco.errors import InputError
from smpid_mujoco.outputs import Output

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("standard", "rotondo2013", "tastemirov2017")
COMMON = (
    "controller.motor_lag_compensation=0.02:0.5,sensors.kalman_disturbance_drift=0.1:10,"
    "controller.friction_feedforward=0:1"
)
PID = (
    "controller.yaw.pid_bandwidth=1:8,controller.pitch.pid_bandwidth=0.5:5,"
    "controller.yaw.pid_plant_damping=0:2,controller.pitch.pid_plant_damping=0:3,"
    + COMMON
    + ",sensors.kalman_acceleration_noise=0.01:1"
)
SMPID = (
    "controller.yaw.lam=1:10,controller.pitch.lam=0.5:5,controller.yaw.k=0.03:1,controller.pitch.k=0.05:2,"
    "controller.yaw.boundary_layer=0.05:1,controller.pitch.boundary_layer=0.05:1," + COMMON
)
# the lumped disturbance the Kalman filter estimates subtracted in the law (active disturbance rejection)
DFF = {"controller.yaw.disturbance_feedforward": True, "controller.pitch.disturbance_feedforward": True}
# each variant: what it sets on the tuning campaign, and the fields it tunes
VARIANTS = {
    "pid": ({"controller.kind": "pid"}, PID),
    "smpid": ({"controller.kind": "smpid"}, SMPID),
    "pid-dff": ({"controller.kind": "pid", **DFF}, PID),
    "smpid-dff": ({"controller.kind": "smpid", **DFF}, SMPID),
}


UNCERTAIN_CASES, UNCERTAIN_SEED = 24, 3100  # the +-20 % draws the tunings see (the judged ones: seed 4000)


# the optimiser results/lab_rotor/ and scenarios/lab_rotor.toml were made with (tune's default is now CMA-ES,
# the bench's: docs/bench.md)
OPTIMIZER = "differential-evolution"


def uncertain_training(tuning: Campaign) -> Campaign:
    """The tuning's scenario on the standard plant under campaigns/lab_rotor.toml's ±20 % draws of its
    parameters (its [vary] of params.*; the tuning's own draws of pose and noise), UNCERTAIN_CASES of them
    at a seed of their own: the training runs of the ±20 % target, pooled with the three models' (the
    controller's model stays the standard model's published values, fixed before any draw)."""
    judged = load_campaign(ROOT / "campaigns" / "lab_rotor.toml")
    plant = {k: v for k, v in judged.vary.items() if k.startswith("params.")}
    return dataclasses.replace(
        tuning, name=f"{tuning.name}-uncertain", grid={}, fixed={**tuning.fixed, "plant.model": "standard"},
        vary={**tuning.vary, **plant}, cases=UNCERTAIN_CASES, seed=UNCERTAIN_SEED,
    )  # fmt: skip


def tunings(campaign_file: Path, budget: int, out: Path, workers: int = 2) -> tuple[list[str], str]:
    """Tune every variant of VARIANTS into out/<name> (``workers`` at once); the table and the best variant
    (by the training objective)."""
    base = load_campaign(campaign_file)
    runs = base.runs + UNCERTAIN_CASES
    lines = [
        f"## Each controller tuned with the same budget ({budget} runs)",
        "",
        f"`smpid-mujoco tune campaigns/{campaign_file.name}` (seed 0; {runs} training runs: the three models × "
        f"{base.cases} draws, seed {base.seed}, and {UNCERTAIN_CASES} ±20 % draws of the standard plant, seed "
        f"{UNCERTAIN_SEED}), then judged on fresh draws (seeds {base.seed + 1}, {UNCERTAIN_SEED + 1}). Success by "
        "the rotor goal, 95 % Wilson intervals; IAE = mean of both axes' ∫|e| dt over the runs [rad·s].",
        "",
        "| controller | tuned values | training success, IAE | held-out success, IAE |",
        "|---|---|---|---|",
    ]
    best, score = "", math.inf
    jobs = [(base, name, budget, out) for name in VARIANTS]
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:  # one tuning per core
        results = list(pool.map(_tune_variant, jobs))
    for name, r in zip(VARIANTS, results):
        values = ", ".join(f"`{k.split('.', 1)[1]}` {v:.4g}" for k, v in r.tuned.items())
        (ts, tc), (hs, hc) = r.training["tuned"], r.held_out["tuned"]
        training, held_out = f"{rate_text(ts, runs)}, {tc:.3g}", f"{rate_text(hs, runs)}, {hc:.3g}"
        lines.append(f"| {name} | {values} | {training} | {held_out} |")
        if objective(ts, tc, runs) < score:
            best, score = name, objective(ts, tc, runs)
    return lines + ["", f"Best on the training draws: **{best}** (`{out.name}/{best}/tuned.toml`).", ""], best


def _tune_variant(job):
    base, name, budget, out = job
    sets, fields = VARIANTS[name]
    t0 = time.perf_counter()
    tuning = dataclasses.replace(base, fixed={**base.fixed, **sets})

    def run():
        return tune(tuning, fields, budget, out / name, seed=0, quiet=True, also=(uncertain_training(tuning),),
                    optimizer=OPTIMIZER)  # fmt: skip

    try:
        r = run()
    except InputError as exc:  # the directory is a tuning by other code, of another base or another budget
        if exc.field != "--out" or "holds another tuning" not in exc.message:
            raise
        print(f"{name}: {exc.message.split(';')[0]}: tuned afresh", flush=True)
        shutil.rmtree(out / name)  # the script's own output
        r = run()
    print(f"{name}: tuned in {time.perf_counter() - t0:.0f} s", flush=True)
    return r


def goal_rows(scenario: Path, plants: tuple[str, ...] = ("mujoco", "analytic")) -> list[str]:
    """The rotor goal of ``scenario`` on every model and ``plants`` (one run each)."""
    success = load_campaign(ROOT / "campaigns" / "lab_rotor.toml").success
    lines = [
        f"## `{scenario.name}` on every model and plant (the controller believes the standard model)",
        "",
        "| model | plant | max \\|error\\| after 15 s: yaw, pitch [rad] | saturated over the last second | goal met |",
        "|---|---|---|---|---|",
    ]
    for model in MODELS:
        for plant in plants:
            s = load_scenario(str(scenario), overrides={"plant.kind": plant, "plant.model": model})
            tr = simulate(s)
            verdict = judge(tr, success, s.run.duration)
            if tr.diverged:
                lines.append(f"| {model} | {plant} | diverged at {tr.diverged['time']:.3g} s | | no |")
                continue
            after = tr["t"] >= success.settle_by
            ey, ep = (float(np.max(np.abs(tr[f"{a}_ref"][after] - tr[a][after]))) for a in ("yaw", "pitch"))
            sat = "yes" if verdict["saturated_last"] else "no"
            lines.append(
                f"| {model} | {plant} | {ey:.3g}, {ep:.3g} | {sat} | {'**yes**' if verdict['success'] else 'no'} |"
            )
    return lines + [""]


def uncertainty(cases: int, work: Path) -> list[str]:
    from smpid_mujoco import sweep

    c = load_campaign(ROOT / "campaigns" / "lab_rotor.toml")
    c = dataclasses.replace(c, cases=cases)
    shutil.rmtree(work, ignore_errors=True)  # the script's own output, of the scenario it has just written
    table = sweep(c, work, quiet=True).table
    # every run's row kept beside the summary (tests/test_lab_rotor.py recomputes the first cases)
    shutil.copyfile(work / "cases.parquet", work.parent / "uncertainty.parquet")
    success = np.array(table["success"], dtype=bool)
    return [
        "## ±20 % plant uncertainty (`campaigns/lab_rotor.toml`, standard model, the controller's model nominal)",
        "",
        f"{cases} fresh draws (seed {c.seed}): success **{rate_text(success.mean(), success.size)}** "
        "(aimed at: ≥ 90 %).",
        "",
    ]


HEADER = """# GENERATED by `make lab-rotor` (scripts/lab_rotor.py) from {source}: edit the tuning, not this file.
#
# lab-rotor: the voltage-limited TRMS (rotor actuation, +-2.5 V, motor lags) under the lab's sensors
# (4096-count encoders, 1e-3 rad noise, one sample of delay; rates and the lumped disturbance by the
# Kalman filter), a feasible yaw square wave (20 s period, 0.4 +- 0.05 rad, 0.02 rad/s and 0.02 rad/s^2 at
# most) with pitch held at 0.15 rad (reached from rest at 0.05 rad/s, 0.05 rad/s^2), the controller
# believing the standard model's published values whatever the plant ([controller.model]). The controller
# and its constants are the best of scripts/lab_rotor.py's tunings (each controller tuned with the same
# budget on the three models' analytic forms and +-20 % draws of the standard one); docs/results.md
# "lab-rotor" gives how it does on every model and plant.
#
#   smpid-mujoco simulate --scenario lab-rotor                       # MuJoCo, the standard model
#   smpid-mujoco simulate --scenario lab-rotor --model rotondo2013 --plant analytic
"""


def write_scenario(variant: str, tuned_dir: Path, campaign_file: Path, path: Path) -> None:
    """scenarios/lab_rotor.toml from the best tuning: the tuning's base, [set] and tuned values, on the
    MuJoCo plant by default, the controller's model named (so that --model moves the plant only)."""
    from smpid_mujoco.config import dict_to_toml, nested
    from smpid_mujoco.scenarios import scenario_data

    c = load_campaign(campaign_file)
    # the tuning's base, [set], controller and tuned values, from the pose the tuning drew about: the yaw
    # reference's centre, pitch at rest
    sets = VARIANTS[variant][0]
    centre = c.fixed["reference.yaw.offset"]
    fixed = {**c.fixed, **sets, "initial.yaw": centre, "initial.pitch": 0.0, **tuned_values(tuned_dir)}
    fixed.pop("plant.kind", None)
    data = scenario_data(c.base, [nested(fixed)], option="lab-rotor")
    data["name"] = "lab-rotor"
    data["description"] = (
        "The voltage-limited TRMS under the lab's sensors, a feasible yaw square wave with pitch held, the controller "
        "believing the standard model: the best of each controller tuned with the same budget on the three "
        "published models and +-20 % draws of the standard one."
    )
    data["controller"]["model"] = {"name": "standard"}
    del data["params"]  # the plant's model's published values, whichever --model names
    text = HEADER.format(source=f"{tuned_dir.parent.name}/{tuned_dir.name}/tune.json") + dict_to_toml(data)
    Output(path, "--scenario").write_text(text)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "lab_rotor_tuning.toml")
    ap.add_argument("--budget", type=int, default=16128)
    ap.add_argument("--cases", type=int, default=1000, help="draws of the +-20 %% campaign")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "lab_rotor")
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "lab_rotor.toml")
    args = ap.parse_args(argv)
    lines = ["# lab-rotor: each controller tuned for the voltage-limited TRMS under the lab's sensors", ""]
    table, best = tunings(args.campaign, args.budget, args.out)
    write_scenario(best, args.out / best, args.campaign, args.scenario)
    lines += table + goal_rows(args.scenario) + uncertainty(args.cases, args.out / "uncertainty")
    text = "\n".join(lines)
    print(text)
    Output(args.out / "summary.md", "--out").write_text(text)  # atomic: the old file or the new one


if __name__ == "__main__":
    main()
