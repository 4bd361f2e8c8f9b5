"""The TRMS as a MuJoCo multibody (``models/trms.xml``), behind the plant interface.

MuJoCo integrates the rigid-body dynamics (pitch-dependent yaw inertia,
centrifugal and Coriolis coupling, gravity from the centre of mass, the
thrusts through their lever arms), the hinge damping and friction, the motor
lags and the cross-reaction lead-lag (actuator activations, ``filterexact``).
Two terms of the standard model are not multibody physics and are applied from
Python once per ``step``, held over it like the inputs (models/README.md says
why, term by term):

- the rotor moment curve M = a*tau|tau| + b*tau: the thrust actuator's control
  is M/l. ``torque``: the commanded moment. ``rotor``: the mean of M(tau(t))
  over the step, by Simpson's rule on the motor's activation, which under the
  held voltage follows act(t) = u + (act0 - u) exp(-t/T) exactly;
- the gyroscopic moment -Kgy*M1*yaw_rate*cos(pitch), as ``qfrc_applied`` on pitch,
  evaluated at mid-step (and the ``smooth`` Coulomb friction, when chosen).

All ids and addresses are resolved by name once, here; the conversion from
MuJoCo's state to the project's happens only in :meth:`observe` and
:meth:`internal`.

MuJoCo never fails silently here. When a step meets a NaN, an infinity or a
huge value (in ctrl, qpos, qvel or qacc), MuJoCo warns, then zeroes the control
or resets the whole state and carries on; a run that went on would record
values that were never applied. So the plant takes MuJoCo's warnings itself —
the legacy warning handler ``mju_user_warning``, installed once per process and
chained to any handler that was there before, which also keeps MuJoCo from
writing ``MUJOCO_LOG.TXT`` into the working directory — and after each step in
which one arrived, checks its own ``MjData`` warning counters and raises
:class:`~.base.PlantFailure` with MuJoCo's message. The fast path costs one
truth test of a list per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from ..kernels import mujoco_inputs
from ..model import compile_model
from ..params import TRMSParams
from ..rotor import cross_reaction_split
from ..schema import INPUT_UNITS
from .base import InitialState, PlantFailure, substeps

WARNINGS: list[str] = []  # MuJoCo's warning texts, appended by the handler below (every MuJoCo plant reads it)
_handler: dict = {}


def capture_mujoco_warnings() -> None:
    """Install (once) the handler that collects MuJoCo's warnings, chained to any previous one."""
    if _handler:
        return
    previous = mujoco.get_mju_user_warning()

    def on_warning(text: str) -> None:
        WARNINGS.append(text)
        if previous is not None:
            previous(text)

    _handler["previous"] = previous
    mujoco.set_mju_user_warning(on_warning)
    _handler["installed"] = on_warning


class MujocoPlant:
    name = "mujoco"
    internal_names = ("tail_rotor", "main_rotor", "cross_reaction")

    def __init__(
        self,
        params: TRMSParams,
        actuation: str,
        physics_step: float,
        *,
        friction: str = "sign",
        friction_velocity: float = 1e-3,
        integrator: str = "RK4",
    ):
        self.params = params
        self.actuation = actuation
        self.physics_step = physics_step
        self.friction = friction
        self.friction_velocity = friction_velocity
        self.integrator = integrator
        self.model = m = compile_model(
            params, actuation=actuation, friction=friction, integrator=integrator, timestep=physics_step
        )
        capture_mujoco_warnings()
        self.data = mujoco.MjData(m)
        self._warning_counts = self.data.warning.number  # a view of this MjData's counters
        self._rotor_mode = actuation == "rotor"
        self.input_unit = INPUT_UNITS[actuation]
        self.nominal_inertia_yaw = params.I2
        self.nominal_inertia_pitch = params.I1

        yaw, pitch = m.joint("yaw"), m.joint("pitch")
        self._qyaw, self._qpitch = int(yaw.qposadr[0]), int(pitch.qposadr[0])
        self._vyaw, self._vpitch = int(yaw.dofadr[0]), int(pitch.dofadr[0])
        ids = {
            n: m.actuator(n).id
            for n in (
                "main_thrust",
                "tail_thrust",
                "main_motor",
                "tail_motor",
                "cross_reaction_lead",
                "cross_reaction_lag",
            )
        }
        self._u_main_thrust, self._u_tail_thrust = ids["main_thrust"], ids["tail_thrust"]
        self._u_main_motor, self._u_tail_motor = ids["main_motor"], ids["tail_motor"]
        self._u_lead, self._u_lag = ids["cross_reaction_lead"], ids["cross_reaction_lag"]
        adr = m.actuator_actadr
        self._a_main, self._a_tail = int(adr[ids["main_motor"]]), int(adr[ids["tail_motor"]])
        self._a_lead, self._a_lag = int(adr[ids["cross_reaction_lead"]]), int(adr[ids["cross_reaction_lag"]])
        split = cross_reaction_split(params, actuation)
        self._g_lead, self._g_lag = split["lead"][0], split["lag"][0]

        self._inv_lm, self._inv_lt = 1.0 / params.l_m, 1.0 / params.l_t
        self._curves = (params.a1, params.b1, params.a2, params.b2)
        self._g1, self._g2 = params.main_motor_gain, params.tail_motor_gain
        self._kgy = params.Kgy
        # Views kept for the hot path (MjData owns the memory for its lifetime): memoryviews, whose item
        # get and set cost a third of a numpy array's (22 against 56 ns), for the arrays read or written
        # an element at a time.
        d = self.data
        self._qpos, self._qvel, self._qacc = d.qpos, d.qvel, memoryview(d.qacc)
        self._ctrl, self._act, self._qfrc = memoryview(d.ctrl), memoryview(d.act), memoryview(d.qfrc_applied)
        self._smooth = friction == "smooth"
        self._nstep_for: dict[float, tuple[int, tuple[float, ...]]] = {}
        self._tau1 = self._tau2 = 0.0  # torque mode: rotor values implied by the last command
        self._d_yaw = self._d_pitch = 0.0  # external moments (disturb), through qfrc_applied
        self.reset(InitialState())

    # ---- the plant interface ----
    def _lag_state(self, mr: float, u: float) -> float:
        """The cross-reaction lag's state that makes MR = mr with the lead at ``u``. Without a lag part
        (kc = 0, or T0 = Tp: its gain is 0) MR is the lead's alone and cannot start elsewhere: the lag rests
        at its input."""
        if self._g_lag == 0.0:
            return u
        return (-mr - self._g_lead * u) / self._g_lag

    def reset(self, initial: InitialState) -> None:
        m, d, p = self.model, self.data, self.params
        mujoco.mj_resetData(m, d)
        d.qpos[self._qyaw], d.qpos[self._qpitch] = initial.yaw, initial.pitch
        d.qvel[self._vyaw], d.qvel[self._vpitch] = initial.yaw_rate, initial.pitch_rate
        tau1, tau2, mr = initial.main_rotor, initial.tail_rotor, initial.cross_reaction
        if self._rotor_mode:
            volts = tau1 / p.main_motor_gain
            d.act[self._a_main] = volts
            d.act[self._a_tail] = tau2 / p.tail_motor_gain
            d.act[self._a_lead] = volts  # the same lag of u1 as the main motor
            d.act[self._a_lag] = self._lag_state(mr, volts)
        else:
            self._tau1, self._tau2 = tau1, tau2
            d.ctrl[self._u_lead] = d.ctrl[self._u_lag] = tau1
            d.act[self._a_lag] = self._lag_state(mr, tau1)
        mujoco.mj_forward(m, d)
        if WARNINGS:
            self._check_warnings()
        self._yaw_acc = 0.0  # no step taken yet: the first gyroscopic estimate uses the rate alone
        self._seen = None  # (qpos, qvel) as lists, read once per state by observe() and step()

    def step(self, u_tail: float, u_main: float, dt: float) -> None:
        # The hot path: cached array views (each MjData attribute access builds a new one),
        # Python floats, no allocation beyond a few small lists; the inputs are kernels/mujoco_inputs.py's.
        c = self._nstep_for.get(dt)
        if c is None:
            c = self._nstep_for[dt] = self.step_row(dt)
        nstep, S = c
        seen = self._seen
        q, v = seen if seen is not None else (self._qpos.tolist(), self._qvel.tolist())
        vyaw, vpitch = self._vyaw, self._vpitch
        act_main = act_tail = 0.0  # the motors' states: rotor actuation only
        if self._rotor_mode:
            act = self._act.tolist()
            act_main, act_tail = act[self._a_main], act[self._a_tail]
        thrust_main, thrust_tail, filters, tau1, tau2, f_yaw, f_pitch = mujoco_inputs.inputs(
            S, u_tail, u_main, act_main, act_tail, q[self._qpitch], v[vyaw], v[vpitch], self._yaw_acc,
            self._d_yaw, self._d_pitch, 0.5 * dt,
        )  # fmt: skip
        ctrl = self._ctrl
        if self._rotor_mode:
            ctrl[self._u_main_motor] = u_main
            ctrl[self._u_tail_motor] = u_tail
        else:
            self._tau1, self._tau2 = tau1, tau2
        ctrl[self._u_lead] = ctrl[self._u_lag] = filters
        ctrl[self._u_main_thrust] = thrust_main
        ctrl[self._u_tail_thrust] = thrust_tail
        qfrc = self._qfrc
        qfrc[vyaw] = f_yaw
        qfrc[vpitch] = f_pitch
        mujoco.mj_step(self.model, self.data, nstep)
        self._seen = None  # a new state
        if WARNINGS:
            self._check_warnings()
        self._yaw_acc = self._qacc[vyaw]

    def disturb(self, yaw_moment: float, pitch_moment: float) -> None:
        self._d_yaw, self._d_pitch = yaw_moment, pitch_moment

    def _check_warnings(self) -> None:
        """Raise PlantFailure if this plant's MjData has counted a warning (the slow path)."""
        counts = self._warning_counts.tolist()
        if not any(counts):
            return  # another MjData's warning; its own plant reports it
        names = [mujoco.mjtWarning(i).name for i, n in enumerate(counts) if n]
        text = "; ".join(WARNINGS)
        WARNINGS.clear()
        raise PlantFailure(f"MuJoCo: {text} ({', '.join(names)})")

    def step_row(self, dt: float) -> tuple[int, tuple[float, ...]]:
        """(substeps, kernels.mujoco_inputs.STEP row) for control steps of length dt: the curves, gains and
        lever arms, the motors' decays over half and all of a step, the smooth friction's terms."""
        p = self.params
        t1, t2 = p.main_motor_lag, p.tail_motor_lag
        values = dict(
            rotor=float(self._rotor_mode), a1=p.a1, b1=p.b1, a2=p.a2, b2=p.b2, g1=self._g1, g2=self._g2,
            inv_lm=self._inv_lm, inv_lt=self._inv_lt, kgy=self._kgy, main_half=math.exp(-0.5 * dt / t1),
            main_full=math.exp(-dt / t1), tail_half=math.exp(-0.5 * dt / t2), tail_full=math.exp(-dt / t2),
            smooth=float(self._smooth), B2_pitch=p.B2_pitch, B2_yaw=p.B2_yaw, vs=self.friction_velocity,
        )  # fmt: skip
        return substeps(dt, self.physics_step), tuple(float(values[k]) for k in mujoco_inputs.STEP)

    @property
    def layout(self) -> MujocoLayout:
        """Where this plant's quantities sit in its MjData (what a fast path needs; the views are MjData's)."""
        return MujocoLayout(
            qyaw=self._qyaw, qpitch=self._qpitch, vyaw=self._vyaw, vpitch=self._vpitch, a_main=self._a_main,
            a_tail=self._a_tail, a_lead=self._a_lead, a_lag=self._a_lag, u_main_thrust=self._u_main_thrust,
            u_tail_thrust=self._u_tail_thrust, u_main_motor=self._u_main_motor, u_tail_motor=self._u_tail_motor,
            u_lead=self._u_lead, u_lag=self._u_lag, g_lead=self._g_lead, g_lag=self._g_lag, g1=self._g1,
            g2=self._g2, rotor=self._rotor_mode, qpos=self._qpos, qvel=self._qvel, qacc=self._qacc,
            act=self._act, ctrl=self._ctrl, qfrc=self._qfrc,
        )  # fmt: skip

    @property
    def hot_state(self) -> tuple:
        """(tau1, tau2, yaw acceleration, external yaw and pitch moments, the state as last read): what
        ``step`` carries between calls — the fused loop takes it over and gives it back (restore)."""
        return self._tau1, self._tau2, self._yaw_acc, self._d_yaw, self._d_pitch, self._seen

    def restore(self, tau1: float, tau2: float, yaw_acc: float, seen) -> None:
        """The state ``step`` carries, as a fast path that stepped this plant left it."""
        self._tau1, self._tau2, self._yaw_acc, self._seen = tau1, tau2, yaw_acc, seen

    def check_warnings(self) -> None:
        """PlantFailure if MuJoCo warned in this plant's MjData (a fast path's check after its mj_step)."""
        if WARNINGS:
            self._check_warnings()

    def observe(self) -> tuple[float, float, float, float]:
        seen = self._seen
        if seen is None:
            seen = self._seen = (self._qpos.tolist(), self._qvel.tolist())  # kept for the next step()
        q, v = seen
        return q[self._qyaw], q[self._qpitch], v[self._vyaw], v[self._vpitch]

    def internal(self) -> tuple[float, ...]:
        act = self._act.tolist()
        if self._rotor_mode:
            tau1 = self._g1 * act[self._a_main]
            tau2 = self._g2 * act[self._a_tail]
            mr = -(self._g_lead * act[self._a_lead] + self._g_lag * act[self._a_lag])
        else:
            tau1, tau2 = self._tau1, self._tau2
            mr = -(self._g_lead * tau1 + self._g_lag * act[self._a_lag])
        return tau2, tau1, mr

    def describe(self) -> dict:
        from dataclasses import asdict

        opt = self.model.opt
        return {
            "plant": self.name,
            "actuation": self.actuation,
            "integrator": self.integrator,
            "physics_step": float(opt.timestep),
            "input_unit": self.input_unit,
            "friction": self.friction,
            "friction_velocity": self.friction_velocity,
            "mujoco_version": mujoco.__version__,
            "model": "models/trms.xml",
            "params": asdict(self.params),
        }


@dataclass(frozen=True)
class MujocoLayout:
    """A MujocoPlant's indices, constants and MjData views (MujocoPlant.layout)."""

    qyaw: int
    qpitch: int
    vyaw: int
    vpitch: int
    a_main: int
    a_tail: int
    a_lead: int
    a_lag: int
    u_main_thrust: int
    u_tail_thrust: int
    u_main_motor: int
    u_tail_motor: int
    u_lead: int
    u_lag: int
    g_lead: float
    g_lag: float
    g1: float
    g2: float
    rotor: bool
    qpos: object
    qvel: object
    qacc: object
    act: object
    ctrl: object
    qfrc: object
