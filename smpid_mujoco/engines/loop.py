"""The simulation loop: measure -> reference -> controller -> actuation -> record -> plant.step.

The simulation clock (t_n = n * control_period) is the only clock. Each control
step, the loop reads the plant's angles and rates, asks the policy (the two
per-axis controllers and the actuation step, or an open-loop replay) for the
plant inputs, records one row, and advances the plant by one control period
with the inputs held. It knows plants, policies and recorders only by their
interfaces, so a new backend slots in without touching it.

A run stops early when the state leaves the scenario's bounds
(run.max_abs_angle, run.max_abs_rate) or stops being finite, or when the plant
cannot take a step (MuJoCo's warnings, a math domain error). The rows computed
until then are kept — every kept row's inputs were applied — and
``meta["diverged"]`` says when and why.

:func:`simulate` is the library's entry: it validates the scenario and the
inputs together (the same rules as the command line) before anything runs.
"""

from __future__ import annotations

import math
import os
from typing import Protocol

import numpy as np

from .. import __version__
from ..config import from_dict, to_dict
from ..control.actuation import believed_actuation
from ..control.interface import LAW_SIGNALS, arrange, extra_signals, make_controller, policy_layout
from ..control.reference import AxisReference
from ..divergence import failure as _failure
from ..divergence import left_bounds as _left_bounds
from ..divergence import not_finite as _not_finite
from ..errors import InputError
from ..inputs import InputSequence, read_inputs
from ..kernels.actuation import held_voltages
from ..kernels.bounds import within
from ..plants import Plant, PlantFailure, make_plant  # noqa: F401 - make_plant: loop's name for it too
from ..rows import Rows
from ..schema import INPUT_UNITS, Scenario
from ..trajectory import POLICY_COLUMNS, Trajectory, column_names, column_units


class ClosedLoop:
    """The scenario's controller (control.interface: the paper's law, a baseline, any registered or user
    controller), then the actuation step (none for a controller that commands voltages)."""

    mode = "closed-loop"

    def __init__(self, scenario: Scenario, plant: Plant):
        self.controller = make_controller(scenario)
        self.signals = self.controller.signals
        self._layout = policy_layout(self.signals)
        self.voltages = self.controller.commands == "voltage"
        # what the controller believes the plant is ([controller.model]), never the plant's own parameters
        self.actuation = None if self.voltages else believed_actuation(scenario)
        if self.voltages:
            self.limits = self.controller.context.limits
        # an identified model's actuation takes the body state (ModelVoltages.measure)
        self._measure = getattr(self.actuation, "measure", None)

    def __call__(self, t, yaw, pitch, yaw_rate, pitch_rate, ry, ry_d, ry_dd, rp, rp_d, rp_dd, d_yaw=0.0, d_pitch=0.0):
        """The plant's inputs for this sample and the row's policy columns; d_yaw, d_pitch: the lumped
        disturbances an observer (kalman, eso) estimates (the controller reads them where told to)."""
        c = self.controller
        v_yaw, v_pitch = c.output(t, (yaw, pitch, yaw_rate, pitch_rate), (ry, ry_d, ry_dd, rp, rp_d, rp_dd),
                                  (d_yaw, d_pitch))  # fmt: skip
        if self.voltages:  # the controller's own voltages, held to the motors' limits
            v_yaw, v_pitch = float(v_yaw), float(v_pitch)
            u_tail, u_main, sat_tail, sat_main = held_voltages(v_yaw, v_pitch, *self.limits)
        else:
            if self._measure is not None:  # an identified model's actuation estimates its rotors from the body
                self._measure(yaw, pitch, yaw_rate, pitch_rate)
            u_tail, u_main, sat_tail, sat_main = self.actuation.apply(v_yaw, v_pitch, pitch, ry_d, rp_d)
        traces = c.traces()
        if self._layout is None:  # POLICY_COLUMNS, in order: the law's columns are the traces
            row = (u_tail, u_main, v_yaw, v_pitch, *traces, float(sat_tail), float(sat_main))
        else:  # the law's columns a controller fills (NaN where none), then its own signals
            law_part = arrange(self._layout, traces)
            n = len(LAW_SIGNALS)
            row = (u_tail, u_main, v_yaw, v_pitch, *law_part[:n], float(sat_tail), float(sat_main), *law_part[n:])
        c.update(sat_tail, sat_main)
        return row


class Replay:
    """An open-loop input sequence, zero-order held; no controller."""

    mode = "open-loop"
    _nan = (math.nan,) * (len(POLICY_COLUMNS) - 4)

    def __init__(self, inputs: InputSequence):
        self.inputs = inputs

    def __call__(self, t, *_):
        u_tail, u_main = self.inputs.at(t)
        return (u_tail, u_main) + self._nan + (0.0, 0.0)


class Recorder(Protocol):
    """What the loop knows of a recorder (smpid_mujoco.recording.RerunRecorder is one)."""

    chunk_steps: int | None  # rows per chunk while running; None: all rows once, at the end

    def start(self, scenario: Scenario, plant: Plant, columns: tuple[str, ...]) -> None: ...
    def chunk(self, arrays: dict[str, np.ndarray], first_step: int) -> None: ...
    def finish(self, trajectory: Trajectory) -> None: ...


def validate(scenario: Scenario, inputs: InputSequence | None = None) -> Scenario:
    """The scenario re-checked field by field (a hand-built one too), and the inputs against its actuation."""
    if not isinstance(scenario, Scenario):
        raise InputError("scenario", f"must be a Scenario (see load_scenario), got {type(scenario).__name__}")
    checked = from_dict(Scenario, to_dict(scenario))
    run, initial = checked.run, checked.initial
    for name, bound, key in (("yaw", run.max_abs_angle, "max_abs_angle"), ("pitch", run.max_abs_angle, "max_abs_angle"),
                             ("yaw_rate", run.max_abs_rate, "max_abs_rate"),
                             ("pitch_rate", run.max_abs_rate, "max_abs_rate")):  # fmt: skip
        v = getattr(initial, name)
        if not abs(v) <= bound:  # the run would end at t = 0: say so before it starts
            raise InputError(f"initial.{name}", f"= {v:g} is outside the run's bound run.{key} = {bound:g}")
    if inputs is not None:
        if not isinstance(inputs, InputSequence):
            raise InputError("inputs", f"must be an InputSequence or a CSV path, got {type(inputs).__name__}")
        if scenario.plant.actuation == "rotor" and scenario.plant.kind != "second-order":
            from ..trms import MODELS

            tail_limit, main_limit = MODELS[scenario.plant.model].voltage_limits(scenario.params)
            inputs.check_limit(tail_limit, INPUT_UNITS["rotor"], main_limit)
    return checked


def make_conditions(scenario: Scenario, yaw0: float, pitch0: float, closed_loop: bool):
    """(sensors, delay, disturbance, motors) of smpid_mujoco.control.conditions, each None where the
    scenario has it off.

    Open loop (a replay) the sensors still measure (what a machine would log), the disturbances push and
    the motors' DAC and dead zone act; the delay is the controller's and does not apply to given inputs.
    """
    s, run = scenario.sensors, scenario.run
    measuring = s.measuring
    if not scenario.conditioned:
        return None, None, None, None  # the ideal loop: nothing of conditions is built (bit-identical runs)
    from ..control.conditions import Delay, Disturbance, MotorInputs, Sensors

    sensors = Sensors(s, yaw0, pitch0, run.control_period, run.n_steps + 1) if measuring else None
    delay = Delay(s.delay) if s.delay and closed_loop else None
    disturbance = (
        Disturbance(scenario.disturbance, s.seed, run.control_period, run.n_steps)
        if scenario.disturbance.active
        else None
    )
    pc, motors = scenario.plant, None
    if pc.dac_bits or pc.motor_dead_zone:
        from ..trms import MODELS

        motors = MotorInputs(pc.dac_bits, pc.motor_dead_zone, *MODELS[pc.model].voltage_limits(scenario.params))
    return sensors, delay, disturbance, motors


def _loop(plant, policy, ref_yaw, ref_pitch, rows, run, n_steps, conditions):
    """The readable loop: observe, check the bounds, reference, policy (conditions between), step, record.

    Returns the divergence record, or None.
    """
    sensors, delay, disturbance, motors = conditions
    ideal = sensors is None and delay is None and disturbance is None and motors is None
    closed = policy.mode == "closed-loop"  # a controller's outputs, checked finite (a replay has none)
    dt = run.control_period
    max_angle, max_rate = run.max_abs_angle, run.max_abs_rate
    record, pack = rows.buffer.extend, rows.pack
    observe, internal, step = plant.observe, plant.internal, plant.step
    every = due = rows.every  # rows.block_done: into the table, to the recorder, to the spill file
    diverged = None
    for n in range(n_steps + 1):
        t = n * dt
        yaw, pitch, yaw_rate, pitch_rate = observe()
        if not within(max_angle, max_rate, yaw, pitch, yaw_rate, pitch_rate):
            diverged = _left_bounds(run, t, n, yaw, pitch, yaw_rate, pitch_rate)
            break
        if n == n_steps:
            break
        ry, ry_d, ry_dd = ref_yaw(t)
        rp, rp_d, rp_dd = ref_pitch(t)
        if ideal:  # the common case: the controller sees the true state at once, nothing pushes the plant
            out = policy(t, yaw, pitch, yaw_rate, pitch_rate, ry, ry_d, ry_dd, rp, rp_d, rp_dd)
            u_tail, u_main = out[0], out[1]
            if closed and not math.isfinite(out[2] + out[3]):
                diverged = _not_finite(t, n, out[2], out[3])
                break
        else:
            seen = (yaw, pitch, yaw_rate, pitch_rate)
            estimated = (0.0, 0.0)
            if sensors is not None:  # what the controller sees (conditions.Sensors)
                seen = sensors.measure(n, yaw, pitch, yaw_rate, pitch_rate)
                estimated = sensors.disturbances
            out = policy(t, *seen, ry, ry_d, ry_dd, rp, rp_d, rp_dd, *estimated)
            u_tail, u_main = out[0], out[1]
            if closed and not math.isfinite(out[2] + out[3]):
                diverged = _not_finite(t, n, out[2], out[3])
                break
            if sensors is not None:  # an observer takes the commanded accelerations (open loop: none known)
                sensors.advance(*((out[2], out[3]) if closed else (0.0, 0.0)))
            if delay is not None:
                u_tail, u_main = delay(u_tail, u_main)
            if motors is not None:  # the DAC and the motors' dead zone
                u_tail, u_main = motors(u_tail, u_main)
            moments = (0.0, 0.0)
            if disturbance is not None:
                moments = disturbance(n)
                plant.disturb(*moments)
        inner = internal()  # at the sample, before the step
        try:
            step(u_tail, u_main, dt)
        except (PlantFailure, ArithmeticError, ValueError) as exc:  # MuJoCo's warnings; math.sin(inf) and friends
            # this step's inputs were never applied: the row is not kept
            diverged = _failure(t, n, f"the plant failed at t = {t:.6g} s: {exc}")
            break
        if ideal:  # the condition columns of the ideal loop are aliases (rows.IDEAL_ALIASES), not packed
            record(pack(t, yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, *out, *inner))
        else:
            row = (t, yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, u_tail, u_main, *out[2:], *seen)
            record(pack(*row, *moments, out[0], out[1], *inner))
        if n + 1 == due:
            rows.block_done()
            due += every
    return diverged


def simulate(
    scenario: Scenario,
    inputs: InputSequence | str | os.PathLike | None = None,
    *,
    plant: Plant | None = None,
    recorder: Recorder | None = None,
    fuse: bool = True,
    spill_dir: str | os.PathLike | None = None,
) -> Trajectory:
    """Run ``scenario`` (closed loop, or open loop on ``inputs``: an InputSequence or a CSV path).

    Validates the scenario and the inputs first (InputError). A ``recorder`` is given
    the rows in chunks as the run goes (or all at the end) and the finished trajectory;
    without one nothing is logged. ``fuse=False`` runs the readable loop where the fused one
    (smpid_mujoco.engines.fused) would run: the same arrays, bit for bit (tests/test_fused.py).
    With ``spill_dir`` a long run keeps at most rows.SPILL_ROWS rows in memory: the rest go to an
    unnamed temporary file in that directory, and the trajectory's columns are read back from it
    one at a time (rows.SpilledColumns; the same values).
    """
    if isinstance(inputs, str | os.PathLike):
        inputs = read_inputs(inputs)
    if recorder is not None and not all(hasattr(recorder, a) for a in ("start", "chunk", "finish", "chunk_steps")):
        raise InputError(
            "recorder",
            f"must be a Recorder (start, chunk, finish, chunk_steps: recording.RerunRecorder) or None; "
            f"got {type(recorder).__name__} (to write a .rrd file: smpid-mujoco simulate --rrd FILE)",
        )
    validate(scenario, inputs)
    plant = plant if plant is not None else make_plant(scenario)
    run = scenario.run
    dt = run.control_period
    n_steps = run.n_steps
    policy = ClosedLoop(scenario, plant) if inputs is None else Replay(inputs)
    signals = extra_signals(policy.signals) if inputs is None else ()  # a controller's own columns
    names = column_names(plant.internal_names, signals=signals)
    diverged = None
    try:
        plant.reset(scenario.initial)
    except PlantFailure as exc:
        diverged = _failure(0.0, 0, f"the plant failed at t = 0: {exc}")
        n_steps = -1
    yaw0, pitch0, _, _ = plant.observe()
    ref_yaw = AxisReference(scenario.reference.yaw, yaw0, dt, "yaw")
    ref_pitch = AxisReference(scenario.reference.pitch, pitch0, dt, "pitch")
    conditions = make_conditions(scenario, yaw0, pitch0, inputs is None)
    ideal = all(c is None for c in conditions)

    packed = column_names(plant.internal_names, conditions=not ideal, signals=signals)
    chunk = recorder.chunk_steps if recorder is not None else None
    rows = Rows(names, packed, n_steps, recorder=recorder, chunk=chunk, spill_dir=spill_dir)
    if recorder is not None:
        recorder.start(scenario, plant, names)
    fused = None
    if ideal and fuse and plant.name == "mujoco":  # (importing fused imports mujoco)
        from .fused import fused_loop

        fused = fused_loop(plant, policy)
    run_rows = fused if fused is not None else _loop
    diverged = run_rows(plant, policy, ref_yaw, ref_pitch, rows, run, n_steps, conditions) or diverged
    arrays = rows.finish()  # the recorder has had every row
    meta = {
        "package": "smpid-mujoco",
        "version": __version__,
        "mode": policy.mode,
        "inputs": getattr(inputs, "source", None),
        "scenario": to_dict(scenario),
        "plant": plant.describe(),
        "units": {
            **column_units(plant.input_unit, plant.internal_names, signals),
            **getattr(plant, "internal_units", {}),
            **({"v_yaw": "V", "v_pitch": "V"} if getattr(policy, "voltages", False) else {}),  # its own command
        },
        "diverged": diverged,
    }
    trajectory = Trajectory(arrays, meta)
    if recorder is not None:
        recorder.finish(trajectory)
    return trajectory
