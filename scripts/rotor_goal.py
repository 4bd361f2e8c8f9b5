"""The rotor goal on every TRMS model and plant: the table "The rotor goal on the identified models" of docs/results.md.

Goal: both axes within 0.01 rad of the set-points in under 15 s, saturated less than 5 % of the time after
15 s. Each case is a built-in scenario run on each model's MuJoCo and analytic form (≈ 20 s in all):

    .venv/bin/python scripts/rotor_goal.py
"""

from __future__ import annotations

from smpid_mujoco import load_scenario, simulate
from smpid_mujoco.paper import saturated_fraction, settle_within

CASES = {
    "paper's law as published (`paper-rotor`)": "paper-rotor",
    "`trms-rotor` (tuned on the standard model)": "trms-rotor",
    "`trms-rotor-models` (tuned on the identified models)": "trms-rotor-models",
}
MODELS = ("standard", "rotondo2013", "tastemirov2017")


def _seconds(v) -> str:
    return "never" if v is None else f"{v:.1f}"


def _share(v) -> str:
    return "—" if v is None else f"{v:.0%}"


def row(label: str, scenario: str, model: str, plant: str) -> str:
    tr = simulate(load_scenario(scenario, overrides={"plant.kind": plant, "plant.model": model}))
    if tr.diverged:
        return f"| {label} | {model} | {plant} | diverged at {tr.diverged['time']:.3g} s | | | | no |"
    settle, sat = settle_within(tr, band=0.01), saturated_fraction(tr, after=15.0)
    met = all(settle[a] is not None and settle[a] < 15.0 and (sat[a] or 0.0) < 0.05 for a in ("yaw", "pitch"))
    final = f"{tr['yaw_ref'][-1] - tr['yaw'][-1]:.2g}, {tr['pitch_ref'][-1] - tr['pitch'][-1]:.2g}"
    return (
        f"| {label} | {model} | {plant} | {_seconds(settle['yaw'])} | {_seconds(settle['pitch'])} | "
        f"{_share(sat['yaw'])}, {_share(sat['pitch'])} | {final} | {'**yes**' if met else 'no'} |"
    )


def main() -> None:
    print(
        "| case | model | plant | yaw within 0.01 rad after [s] | pitch within 0.01 rad after [s] | "
        "saturated after 15 s: tail, main | final error yaw, pitch [rad] | goal met |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, scenario in CASES.items():
        for model in MODELS:
            for plant in ("mujoco", "analytic"):
                print(row(label, scenario, model, plant), flush=True)


if __name__ == "__main__":
    main()
