"""The paper's law and the baselines under real-machine conditions: docs/results.md "Real-machine conditions".

Every case is a built-in scenario with some [sensors] or [disturbance] fields set, on the standard model's
analytic plant: `paper` (torque actuation, 10 s) and `trms-rotor` (rotor actuation, 20 s), each with the
five controllers. Then, for the paper's law, the delay and the noise at which it stops settling. About a
minute:

    .venv/bin/python scripts/conditions.py [--out results]      # make conditions

writes conditions.md (the tables) and lab.png (the `lab` scenario on MuJoCo: true, measured and reference
angles, true and estimated rates, the inputs) into the folder; without --out it prints the tables.

A case "settles" when the run did not diverge and both axes end within 0.01 rad of their set-points
(max |error| over the last second). Metrics are computed on the true angles.
"""

from __future__ import annotations

import argparse
import contextlib
import io
from pathlib import Path

from smpid_mujoco import load_scenario, metrics, simulate
from smpid_mujoco.errors import InputError
from smpid_mujoco.outputs import Output

CONTROLLERS = ("smpid", "fixed-gains", "smc", "boundary-layer", "pid")
ENCODERS = {"sensors.encoder_counts_yaw": 4096, "sensors.encoder_counts_pitch": 4096}
NOISE = {"sensors.noise_yaw": 1e-3, "sensors.noise_pitch": 1e-3, "sensors.seed": 1}
LAB_SENSORS = {**ENCODERS, **NOISE}
CASES = {
    "ideal (as today)": {},
    "(a) encoders, 4096 counts": ENCODERS,
    "(b) noise, 1e-3 rad": NOISE,
    "(c) encoders + noise, rate = difference": {**LAB_SENSORS, "sensors.rate": "difference"},
    "(c) encoders + noise, rate = filtered 50 rad/s": {**LAB_SENSORS, "sensors.rate": "filtered"},
    "(c) encoders + noise, rate = levant L 200": {**LAB_SENSORS, "sensors.rate": "levant"},
    "(d) one sample of delay": {"sensors.delay": 1},
    "(e) yaw step 0.05 N*m at 3 s": {"disturbance.yaw.step_value": 0.05, "disturbance.yaw.step_time": 3.0},
    "(e) yaw sine 0.05 N*m, 0.5 Hz": {"disturbance.yaw.sine_amplitude": 0.05, "disturbance.yaw.sine_frequency": 0.5},
}
BASES = {"torque (`paper`, 10 s)": "paper", "rotor (`trms-rotor`, 20 s)": "trms-rotor"}
SETTLED = 0.01  # rad


def run(base: str, overrides: dict):
    return simulate(load_scenario(base, overrides={"plant.kind": "analytic", **overrides}))


def settles(tr) -> bool:
    if tr.diverged:
        return False
    m = metrics(tr)
    return all(m[a]["max_error_last_1s"] <= SETTLED for a in ("yaw", "pitch"))


def row(case: str, controller: str, tr) -> str:
    if tr.diverged:
        return f"| {case} | {controller} | diverged at {tr.diverged['time']:.3g} s | | | | no |"
    m = metrics(tr)
    y, p = m["yaw"], m["pitch"]
    unit = tr.meta["units"]["u_tail"]
    return (
        f"| {case} | {controller} | {y['max_error_last_1s']:.2g}, {p['max_error_last_1s']:.2g} | "
        f"{y['chattering']:.0f}, {p['chattering']:.0f} | {y['rms_control']:.3g}, {p['rms_control']:.3g} {unit} | "
        f"{y['peak_control']:.3g}, {p['peak_control']:.3g} | {'yes' if settles(tr) else '**no**'} |"
    )


def tables() -> None:
    for title, base in BASES.items():
        print(f"\n**{title}**, analytic plant, standard model\n")
        print(
            "| condition | controller | max \\|e\\| last 1 s, yaw, pitch [rad] | chattering yaw, pitch [1/s] | "
            "RMS input tail, main | peak input tail, main | settles |"
        )
        print("|---|---|---|---|---|---|---|")
        for case, overrides in CASES.items():
            for controller in CONTROLLERS:
                try:
                    tr = run(base, {**overrides, "controller.kind": controller})
                except InputError as exc:  # a baseline the scenario cannot take
                    print(f"| {case} | {controller} | not runnable: {exc} | | | | |")
                    continue
                print(row(case, controller, tr), flush=True)


def breaking_points() -> None:
    print("\n**Where the paper's law stops settling** (smpid, all else ideal)\n")
    print(
        "| base | delay [samples] (exact rates) | noise on both angles [rad], exact rates | "
        "noise on both angles [rad], rates = filtered difference 50 rad/s |"
    )
    print("|---|---|---|---|")

    def fmt(pairs):
        return ", ".join(f"{v:g}: {'yes' if ok else '**no**'}" for v, ok in pairs)

    def noisy(base, sigma, rate):
        return run(
            base, {"sensors.noise_yaw": sigma, "sensors.noise_pitch": sigma, "sensors.seed": 1, "sensors.rate": rate}
        )

    for title, base in BASES.items():
        delays = [(d, settles(run(base, {"sensors.delay": d}))) for d in (1, 2, 3, 4, 5, 7, 10)]
        exact = [(s, settles(noisy(base, s, "exact"))) for s in (1e-3, 3e-3, 1e-2, 3e-2)]
        filtered = [(s, settles(noisy(base, s, "filtered"))) for s in (1e-5, 3e-5, 1e-4, 3e-4, 1e-3)]
        print(f"| {title} | {fmt(delays)} | {fmt(exact)} | {fmt(filtered)} |", flush=True)


def lab_figure(path: Path) -> None:
    """The `lab` scenario on MuJoCo: what the controller saw beside the truth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = simulate(load_scenario("lab"))
    t = tr["t"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex="row")
    for j, (axis, u) in enumerate((("yaw", "u_tail"), ("pitch", "u_main"))):
        a = axes[0, j]
        a.plot(t, tr[f"{axis}_meas"], color="tab:green", linewidth=0.5, label="measured (encoder + noise)")
        a.plot(t, tr[axis], color="tab:blue", linewidth=1.0, label="true")
        a.plot(t, tr[f"{axis}_ref"], color="grey", linestyle="--", linewidth=0.8, label="reference")
        a.set_ylabel(f"{axis} [rad]")
        zoom = (t >= 20.0) & (t <= 22.0)  # one transition of the square wave
        a = axes[1, j]
        a.plot(t[zoom], tr[f"{axis}_rate_est"][zoom], color="tab:green", linewidth=0.6, label="estimate")
        a.plot(t[zoom], tr[f"{axis}_rate"][zoom], color="tab:blue", linewidth=1.0, label="true")
        a.set_ylabel(f"{axis} rate [rad/s]")
        a = axes[2, j]
        a.plot(t, tr[u], color="tab:purple", linewidth=0.5)
        a.set_ylabel(f"{u} applied [{tr.meta['units'][u]}]")
        a.set_xlabel("time [s]")
        for i in range(3):
            axes[i, j].grid(True, alpha=0.3)
        for i in range(2):
            axes[i, j].legend(loc="best", fontsize=7)
    fig.suptitle("lab: the paper's law with 4096-count encoders, 1e-3 rad noise, filtered rates, one sample late")
    fig.tight_layout()
    Output(path, path.name).write(lambda f: fig.savefig(f, dpi=110, format="png"), binary=True)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="folder for conditions.md and lab.png (default: print the tables)")
    args = ap.parse_args()
    if args.out is None:
        tables()
        breaking_points()
        return
    folder = Path(args.out)
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        tables()
        breaking_points()
    header = "# Real-machine conditions\n\nRegenerate with `make conditions` (scripts/conditions.py).\n"
    Output(folder / "conditions.md", "conditions.md").write_text(header + text.getvalue())
    lab_figure(folder / "lab.png")
    print(f"conditions.md and lab.png written to {folder}/")


if __name__ == "__main__":
    main()
