"""Many runs in lockstep: the loop over lanes (the analytic part of the batch engine).

One kernel runs the lanes: engines/batch_kernel.py, lane after lane, calling the serial code's own
functions (kernels/: the law, the actuations, each model, the conditions, the references) — compiled by
numba where it is installed (the ``batch`` extra),
else the same functions as plain Python (``kernel="python"`` asks for that: slow, the same numbers).
tests/test_batch.py pins every lane to its serial run.

The lanes of a batch are runs of one shape — the same steps, control period, physics step, actuation and
friction law — that may differ in everything else: the TRMS model and its parameter set, initial state,
references, conditions and every setting of the controller. Each step does what
:func:`smpid_mujoco.engines.loop.simulate` does for one run, on arrays: observe, check the bounds, the
reference, what the sensors see, the two axes' law (controller.SlidingModePID.output), the actuation
(actuation.TorqueActuation / RotorActuation.apply), the law's update, the delay line and the
disturbances, then the model's RK4 substeps (plants.analytic.AnalyticPlant, plants.model_plant.ModelPlant),
every expression in the same order as there, so lane i equals the serial run of its scenario bit for bit
(tests/test_batch.py).
A lane that leaves its bounds (or whose plant fails: MuJoCo-free here, a math domain error on an
infinite angle) stops being recorded at that step; the others go on.

What runs here (:func:`batchable`): the analytic plant of the standard model, the sliding-mode law or any
of its variants (smpid, fixed-gains, smc, boundary-layer) or the PID on both axes, with or without the
feed-forwards, motor-lag compensation and prefilters, every reference waveform (set-points and their
steps, sine, square, triangle, csv), and every real-machine condition (encoders, measurement noise, each
rate estimator, the delay, disturbances: kernels/conditions.py, the serial loop's own functions, the
noise streams drawn by the serial run's own objects), on every TRMS model's analytic plant, with any
kernel-form controller (control/interface.py: batch_kernel.lanes_for) as well as the law's family. On
MuJoCo (:func:`mujoco_batchable`): the standard model and the law's family.
A lane
returns the columns the campaign's metrics and verdict read, as a :class:`~smpid_mujoco.trajectory.Trajectory`:
t, the angles, their references, the inputs applied and the saturation flags per row, and the gains of
the last row only (kp_yaw ... ki_pitch, one value each: a run's final gains); its meta holds only the
control period and the divergence record (what the metrics read).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..control.actuation import ModelVoltages
from ..control.controller import SlidingModePID
from ..control.reference import AxisReference
from ..divergence import failure, left_bounds, not_finite
from ..kernels import standard
from ..kernels.actuation import ROW as ACTUATION_ROW
from ..kernels.conditions import SENSORS
from ..kernels.law import LAW
from ..plants.base import substeps
from ..plants.model_plant import ModelPlant
from ..schema import Scenario
from ..trajectory import Trajectory
from .batch_kernel import (
    COMPILED,
    COND,
    INDICES,
    LANE,
    MOTORS,
    REF,
    lanes,
    mujoco_controls,
    python_lanes,
    python_mujoco_controls,
)
from .loop import ClosedLoop, make_plant, simulate

AXES = ("yaw", "pitch")
_LAW_KINDS = ("smpid", "fixed-gains", "smc", "boundary-layer")
_PARAMS = standard.PARAMS  # the standard model's parameters in the order its kernel takes them


def batchable(scenario: Scenario, kernel: str = "auto") -> bool:
    """Whether this run can be a lane of a batch (module docstring): the kernel takes the law and its
    variants, the PID, the feed-forwards, motor-lag compensation, every reference and every condition, on
    the standard model's analytic plant (``kernel`` is checked, and changes nothing of the answer: every
    kernel is the same functions)."""
    _kernel(kernel)
    p, c = scenario.plant, scenario.controller
    return p.kind == "analytic" and (c.kind in (*_LAW_KINDS, "pid") or kernel_controller(c.kind) is not None)


def kernel_controller(kind: str) -> type | None:
    """The class of ``kind`` where it is a KernelController, commanding accelerations or voltages (its lanes:
    batch_kernel.lanes_for), else None (the law's family has its own rows; the others are no lanes)."""
    from ..registry import load

    cls = load(kind)
    return cls if getattr(cls, "kernel", False) else None


def _references(scenarios: list[Scenario], plants, dt: float) -> tuple:
    """Each lane's references as batch_kernel reads them, from the lane's own AxisReference objects: refs
    (axis, lane, 3) the constant ones, ref_table (axis, lane, REF), times/values (axis, lane, n) the held
    values and held_n (axis, lane) their counts, and whether any reference is not constant."""
    n = len(scenarios)
    objects = [
        [AxisReference(getattr(s.reference, axis), plant.observe()[j], dt, axis) for s, plant in zip(scenarios, plants)]
        for j, axis in enumerate(AXES)
    ]
    refs = np.array([[r.constant or (0.0, 0.0, 0.0) for r in axis] for axis in objects], dtype=float)
    ref_table = np.array([[r.kernel_row for r in axis] for axis in objects], dtype=float).reshape(2, n, len(REF))
    m = max(len(r.held[0]) for axis in objects for r in axis)
    times, values = np.zeros((2, n, max(m, 1))), np.zeros((2, n, m + 1))
    held_n = np.zeros((2, n), dtype=np.int64)
    for j, axis in enumerate(objects):
        for i, r in enumerate(axis):
            t, v = r.held
            times[j, i, : len(t)], values[j, i, : len(v)], held_n[j, i] = t, v, len(t)
    return refs, ref_table, times, values, held_n, bool((ref_table[:, :, 0] >= 0.0).any())


def _actuation_tables(policies) -> tuple[np.ndarray, np.ndarray]:
    """Each lane's actuation row (kernels.actuation.ROW) and state, from its own actuation object (an
    identified model's lane has zeros here: kernels.identified is its actuation)."""
    rows, states = [], []
    for p in policies:
        a = p.actuation
        if a is None:  # a controller that commands the voltages: no actuation step
            rows.append((0.0,) * len(ACTUATION_ROW))
            states.append((0.0,) * 4)
            continue
        standard_model = not isinstance(a, ModelVoltages)
        rows.append(a.row if standard_model else (0.0,) * len(ACTUATION_ROW))
        states.append(a.state if standard_model else (0.0,) * 4)
    return np.array(rows, dtype=float), np.array(states, dtype=float)


def _conditions(scenarios: list[Scenario], plants) -> tuple:
    """The lanes' real-machine conditions as batch_kernel reads them: (cond (lane, COND), noise (lane, 2,
    step + 1), dist (lane, 2, step), line (lane, 2 max delay), whether any lane has any), each lane's read
    from the very objects its serial run builds (loop.make_conditions: the same noise streams)."""
    from .loop import make_conditions as serial_conditions

    n = len(scenarios)
    n_steps = scenarios[0].run.n_steps
    conditioned = any(s.conditioned for s in scenarios)
    cond = np.zeros((n, len(COND)))
    if not conditioned:
        return cond, np.zeros((n, 2, 1)), np.zeros((n, 2, 1)), np.zeros((n, 2)), False
    noise = np.zeros((n, 2, n_steps + 1))
    dist = np.zeros((n, 2, max(n_steps, 1)))
    line = np.zeros((n, 2 * max(max(s.sensors.delay for s in scenarios), 1)))
    for i, (s, plant) in enumerate(zip(scenarios, plants)):
        yaw0, pitch0, _, _ = plant.observe()
        sensors, _, disturbance, motors = serial_conditions(s, yaw0, pitch0, True)
        cond[i] = condition_row(s, sensors, disturbance, noise[i], dist[i], motors)
    return cond, noise, dist, line, True


def condition_row(s: Scenario, sensors, disturbance, noise: np.ndarray, dist: np.ndarray, motors=None) -> list[float]:
    """One lane's row of batch_kernel.COND from its own conditions objects (conditions.Sensors, .Disturbance,
    .MotorInputs; None where off), their noise streams written into noise (2, samples) and dist (2, steps)."""
    row = {"delay": float(s.sensors.delay)}
    if motors is not None:
        row.update(zip(MOTORS, motors.row))
    if sensors is not None:
        row.update(zip(SENSORS, sensors.row))
        for j, stream in enumerate(sensors.noise):
            if stream is not None:
                noise[j, : len(stream)] = stream
    if disturbance is not None:
        row["disturbed"] = 1.0
        for j, (prefix, axis) in enumerate((("dy", disturbance.yaw), ("dp", disturbance.pitch))):
            c = axis.config
            row.update({f"{prefix}_step": c.step_value, f"{prefix}_time": c.step_time,
                        f"{prefix}_amp": c.sine_amplitude, f"{prefix}_omega": axis.omega})  # fmt: skip
            m = min(len(axis.noise), dist.shape[1])
            dist[j, :m] = axis.noise[:m]
    return [float(row.get(name, 0.0)) for name in COND]


def shape(scenario: Scenario) -> tuple:
    """What the lanes of one batch share."""
    p, run, kind = scenario.plant, scenario.run, scenario.controller.kind
    law = kind if kind not in (*_LAW_KINDS, "pid") else "law"  # another controller: lanes of its own
    return (run.n_steps, run.control_period, run.physics_step, p.actuation, p.friction, p.friction_velocity, law)


def _law_table(controllers: list[SlidingModePID]) -> np.ndarray:
    """(lane, kernels.law.LAW) for one axis: each controller's row (controller.law_row / pid_row) with its
    state as it stands, as the kernel reads them."""
    state = ("kp", "kd", "ki", "E", "ri", "lm")
    rows = []
    for c in controllers:
        lm = c.lm if isinstance(c, SlidingModePID) else 0.0  # the PID's Lm is the law's 0 (it reads NaN)
        rows.append(c.row[: len(LAW) - len(state)] + (c.kp, c.kd, c.ki, c.E, c.ref_integral, lm))
    return np.array(rows, dtype=float)


def _lanes_of(scenarios: list[Scenario], can_take, name: str) -> tuple[tuple, list, list]:
    """The batch's shape, and each lane's plant (reset to its initial state) and ClosedLoop; scenarios a
    batch cannot take, or of different shapes, are a ValueError."""
    first = shape(scenarios[0])
    if any(not can_take(s) or shape(s) != first for s in scenarios):
        raise ValueError(f"{name} takes scenarios it can run as lanes, all of one shape (see batchable, shape)")
    plants = [make_plant(s) for s in scenarios]
    for s, plant in zip(scenarios, plants):
        plant.reset(s.initial)
    return first, plants, [ClosedLoop(s, plant) for s, plant in zip(scenarios, plants)]


KERNELS = ("auto", "numba", "python")


def _kernel(kernel: str) -> bool:
    """Whether the lanes run compiled: "auto" (where numba is installed), "numba" (or an ImportError), or
    "python" (the kernel's own functions as plain Python, never compiled)."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(KERNELS)}, not {kernel!r}")
    if kernel == "numba" and not COMPILED:
        raise ImportError("the numba kernel needs numba: pip install 'smpid-mujoco[batch]'")
    return COMPILED and kernel != "python"


def run_batch(scenarios: list[Scenario], *, kernel: str = "auto") -> list[Trajectory]:
    """The runs of ``scenarios`` (all batchable, all of one shape) in lockstep; one trajectory per lane.

    ``kernel``: "auto" (compiled where numba is installed), "numba" (the ``batch`` extra), or "python"
    (the same functions uncompiled: slow, the same numbers)."""
    if not scenarios:
        return []
    compiled = _kernel(kernel)
    first, plants, policies = _lanes_of(scenarios, lambda s: batchable(s, kernel), "run_batch")
    n_steps, dt, h, actuation, friction, vs, _ = first
    par = {k: np.array([getattr(s.params, k, 0.0) for s in scenarios], dtype=float) for k in _PARAMS}
    references = _references(scenarios, plants, dt)
    max_angle = np.array([s.run.max_abs_angle for s in scenarios])
    max_rate = np.array([s.run.max_abs_rate for s in scenarios])
    k = substeps(dt, h)
    run = lanes if compiled else python_lanes
    user = kernel_controller(scenarios[0].controller.kind)
    if user is not None:  # a kernel-form controller's own lanes: the same loop with its functions
        from .batch_kernel import lanes_for

        run = lanes_for(user, len(policies[0].controller.c), compiled)
    return _run_lanes(run, scenarios, policies, plants, par, references, max_angle, max_rate, first, k)


def _identified(policies, plants) -> tuple:
    """The identified models' lanes as batch_kernel reads them (its docstring: model, Km, xm0, belief, Kb,
    mact): each lane's plant (plants.model_plant.ModelPlant: its model's code, constants, state) and its
    actuation (actuation.ModelVoltages, the controller's model: code, constants, rotor estimate), apart,
    since the controller's model need not be the plant's."""
    n = len(policies)
    model, belief = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    plant_rows = [plant.constants if isinstance(plant, ModelPlant) else () for plant in plants]
    belief_rows = [p.actuation.constants if isinstance(p.actuation, ModelVoltages) else () for p in policies]
    Km = np.zeros((n, max(1, *(len(r) for r in plant_rows))))
    Kb = np.zeros((n, max(1, *(len(r) for r in belief_rows))))
    xm0, mact = np.zeros((n, 12)), np.zeros((n, 8))
    for i, (policy, plant) in enumerate(zip(policies, plants)):
        if isinstance(plant, ModelPlant):
            model[i], Km[i, : len(plant_rows[i])] = plant.code, plant_rows[i]
            xm0[i, :6] = plant.state
            mact[i, 5] = plant.rest
        a = policy.actuation
        if isinstance(a, ModelVoltages):
            belief[i], Kb[i, : len(belief_rows[i])] = a.code, belief_rows[i]
            xm0[i, 6:] = a.estimate
            mact[i, :5] = (a.inertia_yaw, a.inertia_pitch, float(a.gravity), float(a.cross_reaction), a.lag)
        if policy.voltages:  # the controller's own voltages, held to the believed model's limits
            mact[i, 6:8] = policy.limits
    return model, Km, xm0, belief, Kb, mact


def _run_lanes(run, scenarios, policies, plants, par, references, max_angle, max_rate, first, k):
    """run_batch through batch_kernel's loop ``run`` (compiled or not): the lanes as trajectories."""
    n_steps, dt, h, actuation, friction, vs, _ = first
    rotor = actuation == "rotor"
    n = len(scenarios)
    P = np.column_stack([par[name] for name in _PARAMS])
    names = _kept(policies[0].controller)
    if hasattr(policies[0].controller, "c"):  # a kernel-form controller: its constants' rows (lane, len(c))
        law = np.array([p.controller.c for p in policies], dtype=float).reshape(n, -1)
    else:
        law = np.stack([_law_table([p.controller.yaw for p in policies]),
                        _law_table([p.controller.pitch for p in policies])])  # fmt: skip
    x0 = np.array([(0.0,) * 7 if isinstance(plant, ModelPlant) else plant.state for plant in plants], dtype=float)
    model, Km, xm0, belief, Kb, mact = _identified(policies, plants)
    ref, ref_table, times, values, held_n, referenced = references
    bounds = np.column_stack([max_angle, max_rate])
    rec = np.empty((n, 8, n_steps))
    last = np.full((n, max(len(names), 1)), np.nan)
    rows = np.empty(n, dtype=np.int64)
    status = np.empty(n, dtype=np.int64)
    at = np.zeros((n, 4))
    friction_code = standard.FRICTION_CODES[friction]
    act, act_state = _actuation_tables(policies)
    cond, noise, dist, line, conditioned = _conditions(scenarios, plants)
    run(n_steps, dt, h, k, rotor, friction_code, vs, P, law, x0, ref, bounds, rec, last, rows, status, at,
        act, act_state, cond, noise, dist, line, conditioned, ref_table, times, values, held_n, referenced,
        model, Km, xm0, belief, Kb, mact, np.array([plant.pitch_stops for plant in plants]))  # fmt: skip
    return _lane_trajectories(scenarios, dt, rec, last, rows, status, at, names=names)


GAINS = tuple(f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki"))  # what the law's lanes keep


def _kept(controller) -> tuple[str, ...]:
    """The names of what a lane keeps of its last row: the law's gains, or a kernel-form controller's
    signals (its traces)."""
    return tuple(name for name, _ in controller.signals) if hasattr(controller, "c") else GAINS


def _lane_trajectories(scenarios, dt, rec, last, rows, status, at, serial=None, names=None) -> list[Trajectory]:
    """The compiled kernels' lanes as trajectories: rec (lane, 8, step), last (lane, 6), rows, status
    (1: left its bounds, at the state where; 2: the plant failed; 3: the law's output not finite), as
    batch_kernel writes them.
    ``serial``: lanes run again serially (MuJoCo warned in them), by index."""
    n_steps = rec.shape[2]
    times = np.arange(n_steps) * dt
    out = []
    for i, s in enumerate(scenarios):
        if serial and i in serial:
            out.append(serial[i])
            continue
        m = int(rows[i])
        t = m * dt
        diverged = None
        if status[i] == 1:
            v = tuple(float(x) for x in at[i])
            diverged = left_bounds(s.run, t, m, *v)
        elif status[i] == 2:
            diverged = failure(t, m, f"the plant failed at t = {t:.6g} s: math domain error")
        elif status[i] == 3:
            diverged = not_finite(t, m, float(at[i, 0]), float(at[i, 1]))
        arrays = {"t": times[:m].copy()}
        for j, c in enumerate(("yaw", "pitch", "u_tail", "u_main", "sat_tail", "sat_main", "yaw_ref", "pitch_ref")):
            arrays[c] = rec[i, j, :m]  # a view: the lane's block of one array
        kept = GAINS if names is None else names
        for g in GAINS + tuple(k for k in kept if k not in GAINS):  # the gains always (NaN: none), then its own
            j = kept.index(g) if g in kept else None
            arrays[g] = (last[i, j : j + 1].copy() if j is not None else np.full(1, np.nan)) if m else np.empty(0)
        meta = {"scenario": {"run": {"control_period": dt}}, "diverged": diverged, "mode": "closed-loop"}
        out.append(Trajectory(arrays, meta))
    return out


def mujoco_batchable(scenario: Scenario, kernel: str = "auto") -> bool:
    """Whether this run can be a MuJoCo lane (run_mujoco_batch): the MuJoCo plant of the standard model
    (an identified model's MuJoCo form not yet), controlled through the standard model's actuation (an
    identified controller's model, ModelVoltages, not yet on MuJoCo lanes), and otherwise what
    :func:`batchable` asks — every controller, friction law, reference and condition."""
    p = scenario.plant
    if p.kind != "mujoco" or p.model != "standard" or scenario.controller.model.name != "standard":
        return False
    if scenario.controller.kind not in (*_LAW_KINDS, "pid"):  # another controller's lanes are analytic only yet
        return False
    return batchable(dataclasses.replace(scenario, plant=dataclasses.replace(p, kind="analytic")), kernel)


def _model_field(model, name: str) -> np.ndarray:
    return np.asarray(getattr(model.opt, name[4:])) if name.startswith("opt.") else getattr(model, name)


def _lane_models(batch, models: list) -> None:
    """Give lane i of ``batch`` the model ``models[i]`` (compiled from one spec, parameters differing).

    The fields in which some lane's model differs from the batch's are written per lane
    (``Batch.expand``: every value, the compiler's derived ones too — body_invweight0, dof_M0, ... — so
    no set_const is needed and each lane is its own model bit for bit); steps then run as fast as on one
    shared model. Where a differing field cannot be expanded, each lane runs on its own model
    (``set_models``, ≈ 20 % slower steps: 256 models' memory instead of one)."""
    from mujoco.batch import MODEL_FIELDS

    base = batch.model
    arrays = [a for a in dir(base) if not a.startswith("_") and isinstance(getattr(base, a), np.ndarray)]
    names = sorted(set(arrays) | {f for f in MODEL_FIELDS if f.startswith("opt.")})
    differing = {}
    for name in names:
        ref = _model_field(base, name)
        values = [_model_field(m, name) for m in models]
        if any(v.shape != ref.shape for v in values):
            differing = None  # another layout: set_models says why, if it refuses too
            break
        stacked = np.stack(values)
        if not np.array_equal(stacked, np.broadcast_to(ref, stacked.shape), equal_nan=True):
            differing[name] = stacked
    if differing is None or not set(differing) <= set(MODEL_FIELDS):
        batch.set_models(models)
        return
    for name, stacked in differing.items():
        batch.expand(name)[...] = stacked.reshape(batch.expand(name).shape)


def _step_live(batch, nstep: int, alive, again, clock) -> None:
    """One ``Batch.step`` of the live lanes; a lane MuJoCo failed or warned in (a warning resets its MjData,
    its clock too) leaves them, marked to run ``again`` serially."""
    before = clock.copy()
    ids = None if alive.all() else np.flatnonzero(alive)  # (a subset costs a few % more)
    try:
        batch.step(ids, nstep=nstep)
    except Exception:  # noqa: BLE001 - MuJoCo's error in some lanes: those run serially
        again[alive] = True
    again |= alive & ~(clock > before)
    alive &= ~again


def run_mujoco_batch(
    scenarios: list[Scenario], nthread: int = 0, *, kernel: str = "auto", inputs=None
) -> list[Trajectory]:
    """MuJoCo lanes in lockstep: the law and actuation of each lane (batch_kernel.mujoco_controls), every
    lane's MjData stepped by one ``mujoco.batch.Batch`` call per control step (``nthread`` threads, 0: all
    cores), each on its own compiled model (:func:`_lane_models`: lanes differ in parameters). Each step does
    what plants.mujoco_plant.MujocoPlant.step does — in torque actuation the rotor values and thrusts in
    ``ctrl``, in rotor actuation the voltages and the thrusts of each motor's mean moment over the step,
    the gyroscopic moment at mid-step, smooth friction and the disturbances in ``qfrc_applied``
    (kernels.mujoco_inputs, the serial plant's own) — so a lane equals the serial run; the sensors and the
    delay as in the analytic lanes.
    A lane in which MuJoCo warns (it resets that MjData) is run again serially, from the start.
    ``kernel``: "auto" (the controls compiled where numba is installed: one call per step), "numba", or
    "python" (the same functions uncompiled). ``inputs``: open loop (``simulate(s, inputs=...)`` of each
    lane): an InputSequence for every lane, or one per lane, checked as simulate checks them (InputError)."""
    from mujoco.batch import Batch

    from ..inputs import InputSequence
    from ..plants import mujoco_plant
    from .loop import validate

    if not scenarios:
        return []
    controls = mujoco_controls if _kernel(kernel) else python_mujoco_controls
    first, plants, policies = _lanes_of(scenarios, lambda s: mujoco_batchable(s, kernel), "run_mujoco_batch")
    n_steps, dt, _, _, _, _, _ = first
    n = len(scenarios)
    sequences = None if inputs is None else ([inputs] * n if isinstance(inputs, InputSequence) else list(inputs))
    u_in = np.zeros((n, 2, 1))
    if sequences is not None:
        held = {}  # loop.Replay's inputs at each control step, once per distinct sequence
        for s, seq in zip(scenarios, sequences):
            validate(s, seq)
            if id(seq) not in held:
                held[id(seq)] = np.array([seq.at(k * dt) for k in range(n_steps)], dtype=float).T.reshape(2, n_steps)
        u_in = np.stack([held[id(seq)] for seq in sequences])
    p0 = plants[0]
    layout = p0.layout  # every lane's model is compiled from one spec: the same indices
    vy = layout.vyaw
    nstep = p0.step_row(dt)[0]
    rotor = first[3] == "rotor"
    S = np.array([p.step_row(dt)[1] for p in plants], dtype=float)  # kernels.mujoco_inputs.STEP per lane
    batch = Batch(p0.model, n, nthread=nthread, persistent=True)
    _lane_models(batch, [p.model for p in plants])
    qpos, qvel, act, ctrl = (batch.bind(f) for f in ("qpos", "qvel", "act", "ctrl"))
    qfrc, qacc, clock = batch.bind("qfrc_applied"), batch.bind("qacc"), batch.bind("time")
    for i, p in enumerate(plants):  # MujocoPlant.reset's state
        qpos[i], qvel[i], act[i], ctrl[i] = p.data.qpos, p.data.qvel, p.data.act, p.data.ctrl
    refs, ref_table, times, values, held_n, referenced = _references(scenarios, plants, dt)
    lane = {
        "max_angle": [s.run.max_abs_angle for s in scenarios], "max_rate": [s.run.max_abs_rate for s in scenarios],
    }  # fmt: skip
    for j, names in enumerate((("ry", "ry_d", "ry_dd"), ("rp", "rp_d", "rp_dd"))):
        lane.update(zip(names, refs[j].T))
    K = np.column_stack([np.asarray(lane[name], dtype=float) for name in LANE])
    cond, noise, dist, line, conditioned = _conditions(scenarios, plants)
    head, rate_state = np.zeros(n, dtype=np.int64), np.zeros((n, 2, 3))
    E, act_state = _actuation_tables(policies)
    # the states the kernel carries: both motors' models, the cross-reaction model's (tau1, lag), the prefilters'
    x0 = REF.index("x0")  # each axis's filter starts at its initial output
    xs = np.column_stack([act_state] + [ref_table[0, :, x0]] * 3 + [ref_table[1, :, x0]] * 3)  # fmt: skip
    law = np.stack([_law_table([p.controller.yaw for p in policies]),
                    _law_table([p.controller.pitch for p in policies])])  # fmt: skip
    ix = np.array([getattr(layout, name) for name in INDICES], dtype=np.int64)
    rec = np.empty((n, 8, n_steps))
    last = np.full((n, 6), np.nan)
    rows = np.full(n, n_steps, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    at = np.zeros((n, 4))
    alive = np.ones(n, dtype=bool)
    again = np.zeros(n, dtype=bool)
    yaw_acc = np.zeros(n)
    for step in range(n_steps + 1):
        controls(
            step, 0.5 * dt, rotor, qpos, qvel, act, yaw_acc, alive, law, K, S, ix, ctrl, qfrc,
            rec, last, rows, status, at, E, xs, ref_table, times, values, held_n, referenced, dt,
            cond, noise, dist, line, head, rate_state, conditioned, sequences is not None, u_in,
        )  # fmt: skip
        if step == n_steps or not alive.any():
            break
        _step_live(batch, nstep, alive, again, clock)
        yaw_acc = qacc[:, vy].copy()
    mujoco_plant.WARNINGS.clear()  # the lanes they came from run again serially
    serial = {}
    for i in np.flatnonzero(again):
        full = simulate(scenarios[i], inputs=None if sequences is None else sequences[i])
        serial[int(i)] = Trajectory({k: full[k] for k in _LANE_COLUMNS if k in full.arrays}, full.meta)
    out = _lane_trajectories(scenarios, dt, rec, last, rows, status, at, serial)
    if sequences is not None:  # open loop: no controller, no gains
        for tr in out:
            tr.meta["mode"] = "open-loop"
    return out


_LANE_COLUMNS = ("t", "yaw", "pitch", "yaw_ref", "pitch_ref", "u_tail", "u_main", "sat_tail", "sat_main")
_LANE_COLUMNS += tuple(f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki"))
