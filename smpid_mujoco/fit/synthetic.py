"""A machine whose truth is known: what it would log for given voltages (to test a fit, and fit itself)."""

from __future__ import annotations

import numpy as np

from ..config import override
from ..engines.loop import simulate
from ..inputs import InputSequence
from ..schema import Scenario
from .problem import Experiment


def synthetic_experiment(
    inputs: InputSequence,
    scenario: Scenario,
    factors: dict[str, float],
    *,
    noise: float = 1e-3,
    every: int = 10,
    seed: int = 0,
    start: tuple[float, float] = (-0.2, 0.1),
    name: str = "synthetic.csv",
) -> tuple[Experiment, dict[str, float]]:
    """(the experiment, the true parameters): ``scenario``'s model with each parameter of ``factors``
    scaled by its factor, started at rest at ``start`` (yaw, pitch), run open loop on ``inputs``, logged
    every ``every``-th control period with seeded white noise of ``noise`` rad on every angle, the first
    sample included — as a machine's log is."""
    truth = {k: getattr(scenario.params, k) * f for k, f in factors.items()}
    dt = scenario.run.control_period
    s = override(scenario, {"params": truth, "initial": {"yaw": start[0], "pitch": start[1]},
                            "run": {"duration": float(inputs.t[-1]) + dt, "max_abs_angle": 1e3,
                                    "max_abs_rate": 1e4}})  # fmt: skip
    tr = simulate(s, inputs=inputs)
    keep = np.arange(0, len(tr), every)
    keep = keep[tr["t"][keep] <= float(inputs.t[-1]) + 1e-9]  # the log ends with the voltages (one clock)
    rng = np.random.default_rng(seed)
    yaw = tr["yaw"][keep] + rng.normal(0.0, noise, len(keep))
    pitch = tr["pitch"][keep] + rng.normal(0.0, noise, len(keep))
    return Experiment(inputs, tr["t"][keep], yaw, pitch, name), truth
