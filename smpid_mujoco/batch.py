"""Many runs in lockstep: the loop over lanes (the analytic part of the batch engine).

Two kernels run the lanes: ``numba`` (smpid_mujoco/batch_kernel.py, compiled, lane after lane; the
``batch`` extra — used where numba is installed) and ``numpy`` (below: every lane's step at once, as
arrays). Both are pinned to the serial loop by tests/test_batch.py.

The lanes of a batch are runs of one shape — the same steps, control period, physics step, actuation and
friction law — that may differ in everything else numeric: parameter set, initial state, set-points and
every setting of the law. Each step does what :func:`smpid_mujoco.loop.simulate` does for one run, on
arrays: observe, check the bounds, the two axes' law (controller.SlidingModePID.output), the actuation
(actuation.TorqueActuation / RotorActuation.apply without feed-forwards or lag compensation), the law's
update, then the standard model's RK4 substeps (plants.analytic.AnalyticPlant), every expression in the
same order as there, so lane i equals the serial run of its scenario (tests/test_batch.py, to 1e-12 rad).
A lane that leaves its bounds (or whose plant fails: MuJoCo-free here, a math domain error on an
infinite angle) stops being recorded at that step; the others go on.

What runs here (:func:`batchable`): the analytic plant of the standard model, a sliding-mode law or one
of its variants (smpid, fixed-gains, smc, boundary-layer) on both axes, no feed-forward, no motor-lag
compensation, constant set-points, no real-machine condition. Anything else runs serially. A lane
returns the columns the campaign's metrics and verdict read, as a :class:`~smpid_mujoco.trajectory.Trajectory`:
t, the angles, their references, the inputs applied and the saturation flags per row, and the gains of
the last row only (kp_yaw ... ki_pitch, one value each: a run's final gains); its meta holds only the
control period and the divergence record (what the metrics read).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .batch_kernel import EXT, INDICES, LANE, mujoco_controls
from .batch_kernel import kernel as compiled
from .controller import SlidingModePID
from .kernels.law import LAW
from .loop import ClosedLoop, _failure, _left_bounds, make_plant, simulate
from .plants.base import substeps
from .reference import AxisReference
from .schema import Scenario
from .trajectory import Trajectory

AXES = ("yaw", "pitch")
_LAW_KINDS = ("smpid", "fixed-gains", "smc", "boundary-layer")
_PARAMS = ("I1", "I2", "a1", "b1", "a2", "b2", "Mg", "B1_pitch", "B2_pitch", "B1_yaw", "B2_yaw", "Kgy")
_PARAMS += ("k1", "T11", "T10", "k2", "T21", "T20", "kc", "T0", "Tp")


def batchable(scenario: Scenario, kernel: str = "auto") -> bool:
    """Whether this run can be a lane of a batch (module docstring). The compiled kernel (numba, where it
    runs: ``kernel`` "auto" or "numba") also takes the feed-forwards, motor-lag compensation and
    prefiltered set-points; the numpy kernel does not."""
    p, c, s = scenario.plant, scenario.controller, scenario.sensors
    extended = compiled is not None and kernel != "numpy"
    if p.kind != "analytic" or p.model != "standard" or c.kind not in (*_LAW_KINDS, *(("pid",) if extended else ())):
        return False
    if not extended and (c.gravity_feedforward or c.cross_reaction_feedforward or c.motor_lag_compensation > 0.0):
        return False
    if s.measuring or s.delay or scenario.disturbance.active:
        return False
    r = scenario.reference
    for axis_ref in (r.yaw, r.pitch):
        held = axis_ref.waveform == "setpoints" and not axis_ref.steps  # a set-point held from t = 0
        if not held or (axis_ref.prefilter > 0.0 and not extended):
            return False
    return True


def _extended(scenario: Scenario) -> bool:
    """Whether a lane needs the compiled kernel's extras (batch_kernel.EXT)."""
    c, r = scenario.controller, scenario.reference
    lag = scenario.plant.actuation == "rotor" and c.motor_lag_compensation > 0.0
    return c.gravity_feedforward or c.cross_reaction_feedforward or lag or r.yaw.prefilter > 0 or r.pitch.prefilter > 0


def _extras(policy, references: tuple[AxisReference, AxisReference]) -> list[float]:
    """A lane's row of batch_kernel.EXT, read from its own actuation and reference objects (their
    constants as they computed them: the kernel repeats only their per-step arithmetic)."""
    a = policy.actuation
    rotor = getattr(a, "rotor_mode", False)
    main, tail = (a.main_motor, a.tail_motor) if rotor else (None, None)
    cr = a.cross
    values = dict(
        gravity=float(a.gravity), Mg=a.params.Mg, tc=a.tc if rotor else 0.0,
        main_lag=main.lag if main else 1.0, main_decay=main.decay if main else 0.0, main_tau0=main.tau if main else 0.0,
        tail_lag=tail.lag if tail else 1.0, tail_decay=tail.decay if tail else 0.0, tail_tau0=tail.tau if tail else 0.0,
        cross=float(cr is not None),
    )  # fmt: skip
    if cr is not None:
        values.update(
            cr_gain=cr.p.main_motor_gain, cr_lag_main=cr.p.main_motor_lag, cr_motor_decay=cr.motor_decay,
            cr_lag_decay=cr.lag_decay, cr_motor_mean=cr.motor_mean, cr_lag_mean=cr.lag_mean, cr_kc=cr.p.kc,
            cr_T0=cr.p.T0, cr_Tp=cr.p.Tp, cr_tau0=cr.tau1, cr_lag0=cr.lag,
        )  # fmt: skip
    for prefix, ref in zip(("y", "p"), references):
        values.update(zip((f"{prefix}{k}" for k in ("w", "a", "b", "c", "r", "x0")), ref.prefilter_state))
    return [float(values.get(name, 0.0)) for name in EXT]


def shape(scenario: Scenario) -> tuple:
    """What the lanes of one batch share."""
    p, run = scenario.plant, scenario.run
    return (run.n_steps, run.control_period, run.physics_step, p.actuation, p.friction, p.friction_velocity)


class _Lanes:
    """Per-lane constants and state of the law on one axis, taken from SlidingModePID objects."""

    def __init__(self, controllers: list[SlidingModePID]):
        t = _law_table(controllers)
        col = {name: t[:, k] for k, name in enumerate(LAW)}
        self.lam, self.lam2, self.k_sum, self.phi = col["lam"], col["lam2"], col["k_sum"], col["phi"]
        self.eq23 = col["eq23"] != 0.0
        self.mp, self.md, self.mi = col["mp"], col["md"], col["mi"]
        self.dt = col["dt"]
        self.adapt = col["adapt"] != 0.0
        self.sign, self.dz, self.sigma = col["sign"], col["dz"], col["sigma"]
        self.gp, self.gd, self.gi = col["gp"], col["gd"], col["gi"]
        self.kp0, self.kd0, self.ki0 = col["kp0"], col["kd0"], col["ki0"]
        self.proj = col["proj"] != 0.0
        self.bounds = [(col["plo"], col["phi_hi"]), (col["dlo"], col["dhi"]), (col["ilo"], col["ihi"])]
        self.freeze = col["freeze"] != 0.0
        self.kp, self.kd, self.ki = col["kp"], col["kd"], col["ki"]
        self.E, self.ri, self.lm = col["E"], col["ri"], col["lm"]
        self.e1 = self.e2 = self.s = self.xd1 = np.zeros(len(controllers))

    def output(self, xd1, xd2, xd2_dot, x1, x2):
        """SlidingModePID.output over lanes."""
        e1 = xd1 - x1
        e2 = xd2 - x2
        E, lam = self.E, self.lam
        s = e2 + 2.0 * lam * e1 + self.lam2 * E
        self.e1, self.e2, self.s, self.xd1 = e1, e2, s, xd1
        self.lm = np.where(
            self.eq23, self.mp * np.abs(xd1) + self.md * np.abs(xd2) + self.mi * np.abs(self.ri), self.lm
        )
        phi = self.phi
        sgn = np.where(s > 0.0, 1.0, -1.0)
        layer = np.where((-phi < s) & (s < phi), s / np.where(phi > 0.0, phi, 1.0), sgn)
        switch = np.where(phi > 0.0, layer, np.where(s == 0.0, 0.0, sgn))
        u_pid = self.kp * e1 + self.kd * e2 + self.ki * E
        u_r = xd2_dot + 2.0 * lam * e2 + self.lam2 * e1 + (self.k_sum + self.lm) * switch
        return u_pid + u_r

    def update(self, saturated) -> None:
        """SlidingModePID.update over lanes."""
        dt = self.dt
        self.ri = self.ri + dt * self.xd1
        hold = saturated & self.freeze
        e1, e2, E, s = self.e1, self.e2, self.E, self.s
        se = np.where(np.abs(s) >= self.dz, self.sign * s, 0.0)
        sigma = self.sigma
        leak = sigma > 0.0
        kp = np.where(
            leak, self.kp + dt * self.gp * (se * e1 - sigma * (self.kp - self.kp0)), self.kp + dt * self.gp * se * e1
        )
        kd = np.where(
            leak, self.kd + dt * self.gd * (se * e2 - sigma * (self.kd - self.kd0)), self.kd + dt * self.gd * se * e2
        )
        ki = np.where(
            leak, self.ki + dt * self.gi * (se * E - sigma * (self.ki - self.ki0)), self.ki + dt * self.gi * se * E
        )
        (plo, phi_), (dlo, dhi), (ilo, ihi) = self.bounds
        proj = self.proj
        kp = np.where(proj, np.minimum(np.maximum(kp, plo), phi_), kp)
        kd = np.where(proj, np.minimum(np.maximum(kd, dlo), dhi), kd)
        ki = np.where(proj, np.minimum(np.maximum(ki, ilo), ihi), ki)
        adapting = self.adapt & ~hold
        self.kp = np.where(adapting, kp, self.kp)
        self.kd = np.where(adapting, kd, self.kd)
        self.ki = np.where(adapting, ki, self.ki)
        self.E = np.where(hold, E, E + dt * e1)


def _leave_bounds(scenarios, t, step, observed, limits, alive, rows, diverged) -> None:
    """The loop's bound check over lanes: a live lane outside its bounds stops at this step, with the
    serial loop's divergence record."""
    yaw, pitch, yaw_rate, pitch_rate = observed
    max_angle, max_rate = limits
    ok = (
        (np.abs(yaw) <= max_angle)
        & (np.abs(pitch) <= max_angle)
        & (np.abs(yaw_rate) <= max_rate)
        & (np.abs(pitch_rate) <= max_rate)
    )
    for i in np.flatnonzero(alive & ~ok):
        diverged[i] = _left_bounds(scenarios[i].run, t, step, *(float(x[i]) for x in observed))
        rows[i] = step
        alive[i] = False


def _record(rec, last, step, yaw, pitch, inputs, laws, alive) -> None:
    """A step's row over lanes (angles, inputs applied, saturation), the gains it used, then the law's
    update (ClosedLoop: the row holds the gains before SlidingModePID.update)."""
    ut, um, sat_tail, sat_main = inputs
    rec["yaw"][step], rec["pitch"][step], rec["u_tail"][step], rec["u_main"][step] = yaw, pitch, ut, um
    rec["sat_tail"][step], rec["sat_main"][step] = sat_tail, sat_main
    ly, lp = laws
    for name, lane in (("yaw", ly), ("pitch", lp)):
        for g, value in (("kp", lane.kp), ("kd", lane.kd), ("ki", lane.ki)):
            np.copyto(last[f"{g}_{name}"], value, where=alive)
    ly.update(sat_tail)
    lp.update(sat_main)


def _voltages(u, u_max):
    """RotorActuation._voltage without lag compensation, over lanes: (clipped u, saturated)."""
    saturated = ~((-u_max <= u) & (u <= u_max))
    return np.where(saturated, np.where(u > 0.0, u_max, -u_max), u), saturated


def _mean_moment(act0, u, half, full, gain, a, b):
    """plants.mujoco_plant._mean_moment over lanes: the motor's mean moment over a step (Simpson's rule)."""
    t0 = gain * act0
    th = gain * (u + (act0 - u) * half)
    t1 = gain * (u + (act0 - u) * full)
    return ((a * np.abs(t0) + b) * t0 + 4.0 * (a * np.abs(th) + b) * th + (a * np.abs(t1) + b) * t1) / 6.0


def _acting(ly, lp, refs, policies, params, rotor: bool):
    """ClosedLoop over lanes up to the plant inputs: both axes' law (_Lanes.output), then the actuation
    (TorqueActuation.apply, or RotorActuation.apply without feed-forwards or lag compensation).
    Returns f(yaw, pitch, yaw_rate, pitch_rate) -> (u_tail, u_main, tail saturated, main saturated)."""
    iy = np.array([p.actuation.inertia_yaw for p in policies])
    ip = np.array([p.actuation.inertia_pitch for p in policies])
    a1, b1, a2, b2 = (np.array([getattr(s, k) for s in params]) for k in ("a1", "b1", "a2", "b2"))
    if rotor:
        main_gain = np.array([p.actuation.main_motor.gain for p in policies])
        tail_gain = np.array([p.actuation.tail_motor.gain for p in policies])
        u_max = np.array([p.actuation.u_max for p in policies])
    never = np.zeros(len(policies), dtype=bool)

    def act_on(yaw, pitch, yaw_rate, pitch_rate):
        v_yaw = ly.output(*refs["yaw"], yaw, yaw_rate)
        v_pitch = lp.output(*refs["pitch"], pitch, pitch_rate)
        if rotor:  # pitch first, as RotorActuation.apply
            um, sat_main = _voltages(_inverse_moment(ip * v_pitch, a1, b1) / main_gain, u_max)
            ut, sat_tail = _voltages(_inverse_moment(iy * v_yaw, a2, b2) / tail_gain, u_max)
            return ut, um, sat_tail, sat_main
        return iy * v_yaw, ip * v_pitch, never, never  # the paper's case: never saturates

    return act_on


def _inverse_moment(m, a, b):
    """rotor.inverse_moment_curve over lanes."""
    return 2.0 * m / (b + np.sqrt(b * b + 4.0 * a * np.abs(m)))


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


def _use_numba(kernel: str) -> bool:
    if kernel not in ("auto", "numba", "numpy"):
        raise ValueError(f"kernel must be auto, numba or numpy, not {kernel!r}")
    if kernel == "numba" and compiled is None:
        raise ImportError("the numba kernel needs numba: pip install 'smpid-mujoco[batch]'")
    return compiled is not None and kernel != "numpy"


def run_batch(scenarios: list[Scenario], *, kernel: str = "auto") -> list[Trajectory]:
    """The runs of ``scenarios`` (all batchable, all of one shape) in lockstep; one trajectory per lane.

    ``kernel``: "numba" (batch_kernel, compiled; the ``batch`` extra), "numpy" (the lanes as arrays,
    step by step), or "auto" (numba where it is installed)."""
    if not scenarios:
        return []
    use_numba = _use_numba(kernel)
    first, plants, policies = _lanes_of(scenarios, lambda s: batchable(s, kernel), "run_batch")
    n_steps, dt, h, actuation, friction, vs = first
    rotor = actuation == "rotor"
    n = len(scenarios)
    par = {k: np.array([getattr(s.params, k) for s in scenarios], dtype=float) for k in _PARAMS}
    x = [np.array([plant.state[i] for plant in plants], dtype=float) for i in range(7)]  # psi .. MR
    refs, references = {}, {}
    for axis in AXES:
        start = [plant.observe()[0 if axis == "yaw" else 1] for plant in plants]
        objects = [AxisReference(getattr(s.reference, axis), y0, dt, axis) for s, y0 in zip(scenarios, start)]
        consts = [r.constant or (r.prefilter_state[4], 0.0, 0.0) for r in objects]  # prefiltered: the kernel's
        refs[axis] = [np.array([c[i] for c in consts], dtype=float) for i in range(3)]
        references[axis] = objects
    max_angle = np.array([s.run.max_abs_angle for s in scenarios])
    max_rate = np.array([s.run.max_abs_rate for s in scenarios])

    if friction == "sign":
        sgn = np.sign
    elif friction == "smooth":

        def sgn(v):
            return np.tanh(v / vs)
    else:

        def sgn(v):
            return np.zeros_like(v)

    a1, b1, a2, b2 = par["a1"], par["b1"], par["a2"], par["b2"]

    def f(state, u1, u2):
        """AnalyticPlant.derivatives over lanes (ideal loop: no external moment)."""
        psi, dpsi, phi, dphi, tau1, tau2, mr = state
        m1 = (a1 * np.abs(tau1) + b1) * tau1
        m2 = (a2 * np.abs(tau2) + b2) * tau2
        if rotor:
            dtau1 = (par["k1"] * u1 - par["T10"] * tau1) / par["T11"]
            dtau2 = (par["k2"] * u2 - par["T20"] * tau2) / par["T21"]
        else:
            dtau1 = dtau2 = 0.0
        dmr = (-mr + par["kc"] * tau1 + par["kc"] * par["T0"] * dtau1) / par["Tp"]
        ddpsi = (
            m1
            - par["Mg"] * np.sin(psi)
            - par["B1_pitch"] * dpsi
            - par["B2_pitch"] * sgn(dpsi)
            - par["Kgy"] * m1 * dphi * np.cos(psi)
            + 0.0
        ) / par["I1"]
        ddphi = (m2 - par["B1_yaw"] * dphi - par["B2_yaw"] * sgn(dphi) - mr + 0.0) / par["I2"]
        failed[:] |= np.isinf(psi)  # math.sin(inf) raises in the serial plant: a plant failure there
        return dpsi, ddpsi, dphi, ddphi, dtau1, dtau2, dmr

    k = substeps(dt, h)
    if use_numba:
        ext = [_extras(p, (ry, rp)) for p, ry, rp in zip(policies, references["yaw"], references["pitch"])]
        extended = any(_extended(s) for s in scenarios)
        return _run_compiled(scenarios, policies, plants, par, refs, max_angle, max_rate, first, k, ext, extended)
    columns = ("yaw", "pitch", "u_tail", "u_main")
    rec = {c: np.empty((n_steps, n)) for c in columns}
    rec.update({c: np.empty((n_steps, n), dtype=bool) for c in ("sat_tail", "sat_main")})
    gains = [f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki")]
    last = {g: np.full(n, np.nan) for g in gains}  # the gains used in each lane's last kept row
    rows = np.full(n, n_steps)  # rows kept per lane
    diverged: list[dict | None] = [None] * n
    alive = np.ones(n, dtype=bool)
    failed = np.zeros(n, dtype=bool)
    u1 = np.zeros(n)
    u2 = np.zeros(n)
    ly, lp = _Lanes([p.yaw for p in policies]), _Lanes([p.pitch for p in policies])
    act_on = _acting(ly, lp, refs, policies, [s.params for s in scenarios], rotor)
    with np.errstate(all="ignore"):  # lanes past their end compute garbage that is never kept
        for step in range(n_steps + 1):
            t = step * dt
            yaw, pitch, yaw_rate, pitch_rate = x[2], x[0], x[3], x[1]
            observed = (yaw, pitch, yaw_rate, pitch_rate)
            _leave_bounds(scenarios, t, step, observed, (max_angle, max_rate), alive, rows, diverged)
            if step == n_steps or not alive.any():
                break
            ut, um, sat_tail, sat_main = inputs = act_on(yaw, pitch, yaw_rate, pitch_rate)
            before = {g: v.copy() for g, v in last.items()}  # a lane whose plant fails keeps its previous row's
            _record(rec, last, step, yaw, pitch, inputs, (ly, lp), alive)
            # AnalyticPlant.step
            if rotor:
                u1, u2 = um, ut
            else:
                tau1 = _inverse_moment(um, a1, b1)
                x[6] = x[6] + par["kc"] * par["T0"] / par["Tp"] * (tau1 - x[4])
                x[4] = tau1
                x[5] = _inverse_moment(ut, a2, b2)
            failed[:] = False
            for _ in range(k):
                k1 = f(x, u1, u2)
                k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)], u1, u2)
                k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)], u1, u2)
                k4 = f([xi + h * ki for xi, ki in zip(x, k3)], u1, u2)
                h6 = h / 6.0
                x = [xi + h6 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
            for i in np.flatnonzero(alive & failed):
                for g in gains:
                    last[g][i] = before[g][i]
                diverged[i] = _failure(t, step, f"the plant failed at t = {t:.6g} s: math domain error")
                rows[i] = step
                alive[i] = False
    out = []
    times = np.arange(n_steps) * dt
    for i in range(len(scenarios)):
        m = int(rows[i])
        arrays = {"t": times[:m].copy()}
        for axis in AXES:
            arrays[f"{axis}_ref"] = np.full(m, refs[axis][0][i])
        for c in (*columns, "sat_tail", "sat_main"):
            arrays[c] = rec[c][:m, i].astype(float)
        for g in gains:  # the last row's only: what the metrics' final gains read
            arrays[g] = last[g][i : i + 1].copy() if m else np.empty(0)
        meta = {"scenario": {"run": {"control_period": dt}}, "diverged": diverged[i], "mode": "closed-loop"}
        out.append(Trajectory(arrays, meta))
    return out


def _run_compiled(scenarios, policies, plants, par, refs, max_angle, max_rate, first, k, ext, extended):
    """run_batch through batch_kernel's compiled loop: the same lanes, the same trajectories."""
    n_steps, dt, h, actuation, friction, vs = first
    rotor = actuation == "rotor"
    n = len(scenarios)
    P = np.column_stack([par[name] for name in _PARAMS])
    law = np.stack([_law_table([p.yaw for p in policies]), _law_table([p.pitch for p in policies])])
    if rotor:
        gains = [(p.actuation.main_motor.gain, p.actuation.tail_motor.gain, p.actuation.u_max) for p in policies]
    else:
        gains = [(1.0, 1.0, 0.0)] * n
    act = np.array([(p.actuation.inertia_yaw, p.actuation.inertia_pitch, *g) for p, g in zip(policies, gains)])
    x0 = np.array([plant.state for plant in plants], dtype=float)
    ref = np.stack([np.column_stack(refs[axis]) for axis in AXES])
    bounds = np.column_stack([max_angle, max_rate])
    rec = np.empty((n, 8, n_steps))
    last = np.full((n, 6), np.nan)
    rows = np.empty(n, dtype=np.int64)
    status = np.empty(n, dtype=np.int64)
    at = np.zeros((n, 4))
    friction_code = {"sign": 0, "smooth": 1, "none": 2}[friction]
    E = np.array(ext, dtype=float).reshape(n, len(EXT))
    compiled(n_steps, dt, h, k, rotor, friction_code, vs, P, law, act, x0, ref, bounds, rec, last, rows, status, at,
             E, extended)  # fmt: skip
    return _lane_trajectories(scenarios, dt, rec, last, rows, status, at)


def _lane_trajectories(scenarios, dt, rec, last, rows, status, at, serial=None) -> list[Trajectory]:
    """The compiled kernels' lanes as trajectories: rec (lane, 8, step), last (lane, 6), rows, status
    (1: left its bounds, at the state where; 2: the plant failed), as batch_kernel writes them.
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
            diverged = _left_bounds(s.run, t, m, *v)
        elif status[i] == 2:
            diverged = _failure(t, m, f"the plant failed at t = {t:.6g} s: math domain error")
        arrays = {"t": times[:m].copy()}
        for j, c in enumerate(("yaw", "pitch", "u_tail", "u_main", "sat_tail", "sat_main", "yaw_ref", "pitch_ref")):
            arrays[c] = rec[i, j, :m]  # a view: the lane's block of one array
        for j, g in enumerate(f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki")):
            arrays[g] = last[i, j : j + 1].copy() if m else np.empty(0)
        meta = {"scenario": {"run": {"control_period": dt}}, "diverged": diverged, "mode": "closed-loop"}
        out.append(Trajectory(arrays, meta))
    return out


def mujoco_batchable(scenario: Scenario, kernel: str = "auto") -> bool:
    """Whether this run can be a MuJoCo lane (run_mujoco_batch): the MuJoCo plant of the standard model,
    sign or no Coulomb friction, and otherwise what :func:`batchable` asks (the compiled controls take
    the compiled kernel's extras too)."""
    p = scenario.plant
    if p.kind != "mujoco" or p.friction == "smooth":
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


def run_mujoco_batch(scenarios: list[Scenario], nthread: int = 0, *, kernel: str = "auto") -> list[Trajectory]:
    """MuJoCo lanes in lockstep: the law and actuation over lanes (numpy, as :func:`run_batch`), every
    lane's MjData stepped by one ``mujoco.batch.Batch`` call per control step (``nthread`` threads, 0: all
    cores), each on its own compiled model (:func:`_lane_models`: lanes differ in parameters). Each step does
    what plants.mujoco_plant.MujocoPlant.step does — in torque actuation the rotor values and thrusts in
    ``ctrl``, in rotor actuation the voltages and the thrusts of each motor's mean moment over the step
    (Simpson's rule, mujoco_plant._mean_moment), and the gyroscopic moment at mid-step in
    ``qfrc_applied`` — so a lane equals the serial run.
    A lane in which MuJoCo warns (it resets that MjData) is run again serially, from the start.
    ``kernel``: what computes the lanes' controls between steps — "numba" (batch_kernel.mujoco_controls,
    one call per step), "numpy" (arrays over lanes), "auto" (numba where it is installed)."""
    from mujoco.batch import Batch

    from .plants import mujoco_plant

    if not scenarios:
        return []
    use_numba = _use_numba(kernel)
    first, plants, policies = _lanes_of(scenarios, lambda s: mujoco_batchable(s, kernel), "run_mujoco_batch")
    n_steps, dt, _, _, _, _ = first
    n = len(scenarios)
    p0 = plants[0]
    qy, qp, vy, vp = p0._qyaw, p0._qpitch, p0._vyaw, p0._vpitch
    u_lead, u_lag, u_mth, u_tth = p0._u_lead, p0._u_lag, p0._u_main_thrust, p0._u_tail_thrust
    nstep = p0._step_constants(dt)[0]
    rotor = first[3] == "rotor"
    if rotor:  # the motors' decays over half and all of a step
        c1, c2, c3, c4 = (np.array([p._step_constants(dt)[j] for p in plants]) for j in range(1, 5))
        g1, g2 = np.array([p._g1 for p in plants]), np.array([p._g2 for p in plants])
        a_main, a_tail = p0._a_main, p0._a_tail
        u_main_motor, u_tail_motor = p0._u_main_motor, p0._u_tail_motor
    batch = Batch(p0.model, n, nthread=nthread, persistent=True)
    _lane_models(batch, [p.model for p in plants])
    qpos, qvel, act, ctrl = (batch.bind(f) for f in ("qpos", "qvel", "act", "ctrl"))
    qfrc, qacc, clock = batch.bind("qfrc_applied"), batch.bind("qacc"), batch.bind("time")
    for i, p in enumerate(plants):  # MujocoPlant.reset's state
        qpos[i], qvel[i], act[i], ctrl[i] = p.data.qpos, p.data.qvel, p.data.act, p.data.ctrl
    a1, b1, a2, b2 = (np.array([p._curves[j] for p in plants]) for j in range(4))
    inv_lm = np.array([p._inv_lm for p in plants])
    inv_lt = np.array([p._inv_lt for p in plants])
    kgy = np.array([p._kgy for p in plants])
    refs = {}
    references = {}
    for axis, j in (("yaw", 0), ("pitch", 1)):
        objects = [
            AxisReference(getattr(s.reference, axis), plant.observe()[j], dt, axis)
            for s, plant in zip(scenarios, plants)
        ]
        consts = [r.constant or (r.prefilter_state[4], 0.0, 0.0) for r in objects]  # prefiltered: the kernel's
        refs[axis] = [np.array([c[k] for c in consts], dtype=float) for k in range(3)]
        references[axis] = objects
    max_angle = np.array([s.run.max_abs_angle for s in scenarios])
    max_rate = np.array([s.run.max_abs_rate for s in scenarios])
    if use_numba:
        lane = {
            "iy": [p.actuation.inertia_yaw for p in policies], "ip": [p.actuation.inertia_pitch for p in policies],
            "a1": a1, "b1": b1, "a2": a2, "b2": b2, "inv_lm": inv_lm, "inv_lt": inv_lt, "kgy": kgy,
            "max_angle": max_angle, "max_rate": max_rate,
        }  # fmt: skip
        for axis, names in (("yaw", ("ry", "ry_d", "ry_dd")), ("pitch", ("rp", "rp_d", "rp_dd"))):
            lane.update(zip(names, refs[axis]))
        if rotor:
            lane.update(main_half=c1, main_full=c2, tail_half=c3, tail_full=c4, g1=g1, g2=g2)
            lane["main_gain"] = [p.actuation.main_motor.gain for p in policies]
            lane["tail_gain"] = [p.actuation.tail_motor.gain for p in policies]
            lane["u_max"] = [p.actuation.u_max for p in policies]
        K = np.column_stack([np.broadcast_to(np.asarray(lane.get(name, 0.0), dtype=float), n) for name in LANE])
        ext = [_extras(p, (ry, rp)) for p, ry, rp in zip(policies, references["yaw"], references["pitch"])]
        E = np.array(ext, dtype=float).reshape(n, len(EXT))
        extended = any(_extended(s) for s in scenarios)
        # the states the kernel carries: both motors' models, the cross-reaction model's (tau1, lag), the prefilters'
        xs = np.column_stack([E[:, EXT.index(c)] for c in ("main_tau0", "tail_tau0", "cr_tau0", "cr_lag0")]
                             + [E[:, EXT.index("yx0")]] * 3 + [E[:, EXT.index("px0")]] * 3)  # fmt: skip
        law = np.stack([_law_table([p.yaw for p in policies]), _law_table([p.pitch for p in policies])])
        ix = np.array([getattr(p0, f"_{name}") for name in INDICES], dtype=np.int64)
        rec = np.empty((n, 8, n_steps))
        last = np.full((n, 6), np.nan)
        rows = np.full(n, n_steps, dtype=np.int64)
        status = np.zeros(n, dtype=np.int64)
        at = np.zeros((n, 4))
        alive = np.ones(n, dtype=bool)
        again = np.zeros(n, dtype=bool)
        yaw_acc = np.zeros(n)
        for step in range(n_steps + 1):
            mujoco_controls(
                step, 0.5 * dt, rotor, qpos, qvel, act, yaw_acc, alive, law, K, ix, ctrl, qfrc,
                rec, last, rows, status, at, E, xs, extended,
            )  # fmt: skip
            if step == n_steps or not alive.any():
                break
            _step_live(batch, nstep, alive, again, clock)
            yaw_acc = qacc[:, vy].copy()
        mujoco_plant._WARNINGS.clear()  # the lanes they came from run again serially
        serial = {}
        for i in np.flatnonzero(again):
            full = simulate(scenarios[i])
            serial[int(i)] = Trajectory({k: full[k] for k in _LANE_COLUMNS if k in full.arrays}, full.meta)
        return _lane_trajectories(scenarios, dt, rec, last, rows, status, at, serial)
    ly, lp = _Lanes([p.yaw for p in policies]), _Lanes([p.pitch for p in policies])
    act_on = _acting(ly, lp, refs, policies, [s.params for s in scenarios], rotor)
    rec = {c: np.empty((n_steps, n)) for c in ("yaw", "pitch", "u_tail", "u_main")}
    rec.update({c: np.empty((n_steps, n), dtype=bool) for c in ("sat_tail", "sat_main")})
    gains = [f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki")]
    last = {g: np.full(n, np.nan) for g in gains}
    rows = np.full(n, n_steps)
    diverged: list[dict | None] = [None] * n
    alive = np.ones(n, dtype=bool)
    again = np.zeros(n, dtype=bool)  # lanes MuJoCo warned in: run serially
    yaw_acc = np.zeros(n)  # MujocoPlant.reset: no step yet
    half = 0.5 * dt
    with np.errstate(all="ignore"):
        for step in range(n_steps + 1):
            t = step * dt
            q, v = qpos.copy(), qvel.copy()
            yaw, pitch, yaw_rate, pitch_rate = q[:, qy], q[:, qp], v[:, vy], v[:, vp]
            observed = (yaw, pitch, yaw_rate, pitch_rate)
            _leave_bounds(scenarios, t, step, observed, (max_angle, max_rate), alive, rows, diverged)
            if step == n_steps or not alive.any():
                break
            ut, um, sat_tail, sat_main = inputs = act_on(yaw, pitch, yaw_rate, pitch_rate)
            _record(rec, last, step, yaw, pitch, inputs, (ly, lp), alive)
            # ---- MujocoPlant.step ----
            if rotor:
                a = act.copy()
                m1 = _mean_moment(a[:, a_main], um, c1, c2, g1, a1, b1)
                m2 = _mean_moment(a[:, a_tail], ut, c3, c4, g2, a2, b2)
                ctrl[:, u_main_motor] = um
                ctrl[:, u_tail_motor] = ut
                ctrl[:, u_lead] = um
                ctrl[:, u_lag] = um
            else:
                m1, m2 = um, ut
                tau1 = 2.0 * m1 / (b1 + np.sqrt(b1 * b1 + 4.0 * a1 * np.abs(m1)))
                ctrl[:, u_lead] = tau1
                ctrl[:, u_lag] = tau1
            ctrl[:, u_mth] = m1 * inv_lm
            ctrl[:, u_tth] = m2 * inv_lt
            gyro = -kgy * m1 * (v[:, vy] + half * yaw_acc) * np.cos(q[:, qp] + half * v[:, vp])
            qfrc[:, vy] = 0.0
            qfrc[:, vp] = gyro + 0.0
            _step_live(batch, nstep, alive, again, clock)
            yaw_acc = qacc[:, vy].copy()
    if mujoco_plant._WARNINGS:
        mujoco_plant._WARNINGS.clear()  # the lanes they came from run again serially
    out = []
    times = np.arange(n_steps) * dt
    for i, s in enumerate(scenarios):
        if again[i]:
            full = simulate(s)
            out.append(Trajectory({k: full[k] for k in _LANE_COLUMNS if k in full.arrays}, full.meta))
            continue
        m = int(rows[i])
        arrays = {"t": times[:m].copy()}
        for axis in AXES:
            arrays[f"{axis}_ref"] = np.full(m, refs[axis][0][i])
        for c, values in rec.items():
            arrays[c] = values[:m, i].astype(float)
        for g in gains:
            arrays[g] = last[g][i : i + 1].copy() if m else np.empty(0)
        out.append(Trajectory(arrays, {"scenario": {"run": {"control_period": dt}}, "diverged": diverged[i]}))
    return out


_LANE_COLUMNS = ("t", "yaw", "pitch", "yaw_ref", "pitch_ref", "u_tail", "u_main", "sat_tail", "sat_main")
_LANE_COLUMNS += tuple(f"{g}_{axis}" for axis in AXES for g in ("kp", "kd", "ki"))
