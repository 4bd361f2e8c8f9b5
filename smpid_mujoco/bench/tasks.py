"""The benchmark's tasks: what the controllers are asked to do, on each TRMS model, as campaigns.

A task is a reference (and, for one, external moments), a run length and a success rule; it runs on each
of the three published models (analytic form, rotor actuation, the model's own voltage limits) under the
lab's sensors (4096-count encoders, 1e-3 rad noise, filtered-difference rates at 50 rad/s, one sample of
delay: scenarios/lab.toml says which of these are cited and which assumed) and an uncertain machine: every
parameter the model declares uncertain (``Model.uncertain``: inertias, motor gains, thrust, drag and
friction coefficients, gravity and coupling moments) drawn +-20 % about its published value, each keeping
its sign (a relative draw: a coupling's sign is fixed on a given machine), the start pose drawn
+-0.05 rad about the task's, a noise seed per case. The controller believes the model's published values
(``[controller.model]`` is fixed before the draws: the draws move the plant only).

The tasks (the issue's ranges; the 33-220 manual and the identification papers, Rotondo et al. 2013 and
Tastemirov et al. 2017, show their step responses over these ranges):

- ``steps``: set-point steps from the beam at rest (yaw 0, pitch 0 above rest) to yaw 0.6 rad and pitch
  0.25 rad, through the C^2 prefilter at 1 rad/s; both within 0.02 rad from 20 s of 30 s. (The set-points
  hold from t = 0: a linear design made at the set-points is made where the beam is to be, not at rest,
  where rotondo2013's rotors have no thrust gain.)
- ``tracking``: both axes at once, yaw a 0.05 Hz sine of 0.3 rad, pitch a 0.1 Hz sine of 0.1 rad about
  0.15 rad (the main rotor's speed swings, and its cross-reaction on yaw with it); within 0.05 rad from
  20 s of 40 s.
- ``disturbance``: set-points held (yaw 0.3, pitch 0.15 rad) against a step of external moment on each
  axis (yaw 0.005 N*m at 10 s, pitch 0.02 N*m at 20 s, about 6 % of the standard model's gravity moment)
  and a gust — band-limited random moment, 1 Hz, 0.002 and 0.005 N*m standard deviation — throughout;
  within 0.03 rad from 30 s of 40 s.
- ``slow-regulation``: the lab-rotor task (campaigns/lab_rotor_tuning.toml): yaw a 20 s square wave of
  +-0.05 rad about 0.4 rad, rate- and acceleration-limited (0.02 rad/s, 0.02 rad/s^2), pitch held at
  0.15 rad; within 0.01 rad from 15 s of 40 s.

Each rule also asks for no motor saturated over the last second and no divergence. The shipped files
campaigns/bench/<task>-<model>.toml are :func:`campaign_data` written out (``make bench-tasks``;
tests/test_bench.py holds them equal), so that each runs alone in ``sweep`` and ``tune``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..campaign.spec import Campaign, from_dict
from ..config import _toml_value
from ..trms import MODELS

MODEL_NAMES = tuple(MODELS)
UNCERTAINTY = 0.2  # the relative half-width of each uncertain parameter's draw
START = 0.05  # rad: the start pose's half-width about the task's
LAB_SENSORS = {
    "sensors.encoder_counts_yaw": 4096, "sensors.encoder_counts_pitch": 4096, "sensors.noise_yaw": 1e-3,
    "sensors.noise_pitch": 1e-3, "sensors.rate": "filtered", "sensors.rate_bandwidth": 50.0, "sensors.delay": 1,
}  # fmt: skip


@dataclass(frozen=True)
class Task:
    name: str
    doc: str
    set: dict = field(default_factory=dict)  # the task's fields over the base scenario
    start: tuple[float, float] = (0.0, 0.0)  # (yaw, pitch) the start pose is drawn about [rad]
    tolerance: float = 0.02  # rad
    settle_by: float = 15.0  # s
    cases: int = 4  # training draws per model (the bench judges on fresh draws)
    seed: int = 0


TASKS = {
    t.name: t
    for t in (
        Task(
            "steps", "set-point steps from rest to yaw 0.6 rad and pitch 0.25 rad, prefiltered at 1 rad/s",
            {"run.duration": 30.0, "reference.yaw.waveform": "setpoints", "reference.yaw.setpoint": 0.6,
             "reference.yaw.prefilter": 1.0, "reference.pitch.waveform": "setpoints",
             "reference.pitch.setpoint": 0.25, "reference.pitch.prefilter": 1.0},
            start=(0.0, 0.0), tolerance=0.02, settle_by=20.0, seed=5100,
        ),
        Task(
            "tracking", "yaw a 0.05 Hz sine of 0.3 rad and pitch a 0.1 Hz sine of 0.1 rad about 0.15 rad, at once",
            {"run.duration": 40.0, "reference.yaw.waveform": "sine", "reference.yaw.offset": 0.0,
             "reference.yaw.amplitude": 0.3, "reference.yaw.period": 20.0, "reference.yaw.prefilter": 0.0,
             "reference.pitch.waveform": "sine", "reference.pitch.offset": 0.15,
             "reference.pitch.amplitude": 0.1, "reference.pitch.period": 10.0, "reference.pitch.prefilter": 0.0},
            start=(0.0, 0.15), tolerance=0.05, settle_by=20.0, seed=5200,
        ),
        Task(
            "disturbance", "set-points held against a step and a gust of moment on each axis",
            {"run.duration": 40.0, "reference.yaw.waveform": "setpoints", "reference.yaw.setpoint": 0.3,
             "reference.yaw.prefilter": 0.0, "reference.pitch.waveform": "setpoints",
             "reference.pitch.setpoint": 0.15, "reference.pitch.prefilter": 0.0,
             "disturbance.yaw.step_time": 10.0, "disturbance.yaw.step_value": 0.005,
             "disturbance.yaw.noise_std": 0.002, "disturbance.yaw.noise_bandwidth": 1.0,
             "disturbance.pitch.step_time": 20.0, "disturbance.pitch.step_value": 0.02,
             "disturbance.pitch.noise_std": 0.005, "disturbance.pitch.noise_bandwidth": 1.0},
            start=(0.3, 0.15), tolerance=0.03, settle_by=30.0, seed=5300,
        ),
        Task(
            "slow-regulation", "the lab-rotor task: a slow, rate-limited yaw square wave of +-0.05 rad, pitch held",
            {"run.duration": 40.0, "reference.yaw.waveform": "square", "reference.yaw.offset": 0.4,
             "reference.yaw.amplitude": 0.05, "reference.yaw.period": 20.0, "reference.yaw.prefilter": 0.0,
             "reference.yaw.max_rate": 0.02, "reference.yaw.max_accel": 0.02,
             "reference.pitch.waveform": "setpoints", "reference.pitch.setpoint": 0.15,
             "reference.pitch.prefilter": 0.0, "reference.pitch.max_rate": 0.05, "reference.pitch.max_accel": 0.05},
            start=(0.4, 0.0), tolerance=0.01, settle_by=15.0, seed=5400,
        ),
    )
}  # fmt: skip


def campaign_data(task: Task, model: str) -> dict:
    """The campaign of ``task`` on ``model`` as the TOML tables a campaign file holds (module docstring)."""
    vary = {f"params.{p}": {"relative": UNCERTAINTY} for p in MODELS[model].uncertain}
    vary.update({
        "sensors.seed": {"integer": [1, 1_000_000]},
        "initial.yaw": {"uniform": [task.start[0] - START, task.start[0] + START]},
        "initial.pitch": {"uniform": [task.start[1] - START, task.start[1] + START]},
    })  # fmt: skip
    return {
        "name": f"{task.name}-{model}",
        "base": "trms-rotor-models",
        "cases": task.cases,
        "seed": task.seed + MODEL_NAMES.index(model),
        "worst": 0,
        "set": {
            "plant.kind": "analytic",
            "plant.model": model,
            "plant.actuation": "rotor",
            **LAB_SENSORS,
            **task.set,
        },  # fmt: skip
        "vary": vary,
        "success": {"tolerance": task.tolerance, "settle_by": task.settle_by, "unsaturated_last": 1.0},
    }


def campaigns(task: str | Task) -> list[Campaign]:
    """``task``'s campaigns, one per model (MODEL_NAMES order)."""
    t = TASKS[task] if isinstance(task, str) else task
    return [from_dict(campaign_data(t, m)) for m in MODEL_NAMES]


def campaign_toml(task: Task, model: str) -> str:
    """The shipped campaign file of ``task`` on ``model`` (campaigns/bench/<task>-<model>.toml)."""
    data = campaign_data(task, model)

    def value(v) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        return _toml_value(v)

    lines = [
        f"# The benchmark's {task.name} task on the {model} model: {task.doc}.",
        "# Written by `make bench-tasks` from smpid_mujoco/bench/tasks.py (its docstring: the sources, the lab's",
        "# sensors, the uncertain machine); edit that file, not this one. Alone:",
        f"#   smpid-mujoco sweep campaigns/bench/{task.name}-{model}.toml --set controller.kind=pid --out DIR",
        "",
        *(f"{k} = {value(data[k])}" for k in ("name", "base", "cases", "seed", "worst")),
    ]
    for table in ("set", "vary", "success"):
        lines += ["", f"[{table}]", *(f"{k} = {value(v)}" for k, v in data[table].items())]
    return "\n".join(lines) + "\n"
