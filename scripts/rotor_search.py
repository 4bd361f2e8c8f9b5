"""A seeded random search for one configuration meeting the rotor goal on every TRMS model (docs/results.md).

Each draw changes the fields below of ``trms-rotor-models`` and runs it on the three models' analytic forms;
the line printed per draw gives the worst settling time over models and axes (99 = never or diverged), the
worst saturated share after 15 s and the (yaw, pitch) settling times per model. About 3 s per draw:

    .venv/bin/python scripts/rotor_search.py SEED DRAWS | sort -n -k2 | head
"""

from __future__ import annotations

import json
import random
import sys

from smpid_mujoco import load_scenario, simulate
from smpid_mujoco.errors import InputError
from smpid_mujoco.paper import saturated_fraction, settle_within

MODELS = ("tastemirov2017", "rotondo2013", "standard")
CHOICES = {
    "controller.yaw.lam": [1.0, 1.25, 1.5],
    "controller.pitch.lam": [1.0, 1.5, 2.0],
    "controller.yaw.boundary_layer": [0.3, 0.4, 0.5, 0.6],  # the dead zone follows the layer
    "controller.pitch.boundary_layer": [0.2, 0.3, 0.4, 0.5],
    "controller.yaw.kd0": [0.0, -0.5, -1.0],
    "controller.yaw.k": [0.3, 0.5],
    "controller.motor_lag_compensation": [0.2, 0.3, 0.5],
    "reference.pitch.prefilter": [1.0, 2.0, 5.0],
    "reference.yaw.prefilter": [0.5, 1.0],
}


def outcome(model: str, overrides: dict) -> tuple[float, float, float]:
    """(yaw settling, pitch settling, worst saturated share): 99 for a run that never settles or diverges."""
    try:
        tr = simulate(
            load_scenario("trms-rotor-models", overrides={"plant.kind": "analytic", "plant.model": model, **overrides})
        )
    except InputError:
        return 99.0, 99.0, 1.0
    if tr.diverged:
        return 99.0, 99.0, 1.0
    settle, sat = settle_within(tr, band=0.01), saturated_fraction(tr, after=15.0)
    return (
        99.0 if settle["yaw"] is None else settle["yaw"],
        99.0 if settle["pitch"] is None else settle["pitch"],
        max(sat["yaw"] or 0.0, sat["pitch"] or 0.0),
    )


def main(seed: int, draws: int) -> None:
    rng = random.Random(seed)
    for _ in range(draws):
        draw = {field: rng.choice(values) for field, values in CHOICES.items()}
        for axis in ("yaw", "pitch"):
            draw[f"controller.{axis}.dead_zone"] = draw[f"controller.{axis}.boundary_layer"]
        results = [outcome(m, draw) for m in MODELS]
        worst = max(max(y, p) for y, p, _ in results)
        saturated = max(s for _, _, s in results)
        settled = [(round(y, 1), round(p, 1)) for y, p, _ in results]
        print(f"worst {worst:5.1f} sat {saturated:4.0%}", json.dumps(draw), settled, flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]))
