"""Turning the controllers' angular accelerations into plant inputs.

The controller of each axis outputs v [rad/s^2] (paper eq. 9, where the plant
has unit input gain). A plant takes axis moments or motor voltages instead; this
step, kept apart from both, makes the conversion:

- ``torque`` (ideal rotors): moment = nominal inertia * v, unsaturated.
  u_tail = I_yaw * v_yaw, u_main = I_pitch * v_pitch [N*m].
- ``rotor`` (the real machine): the moment is asked of the rotor by inverting
  its moment curve (rotor.inverse_moment_curve) and the motor's static gain
  k/T0, then clipped to +-u_max [V]. Without motor-lag compensation (below) this
  is a static inversion: the motor lag (T11/T10 = 1.1 s, T21/T20 = 1 s in the
  standard parameter set) is left to the controller.

Model-based feed-forwards, off by default (the paper has none), add to
the commanded moments what the parameter set predicts the plant needs:

- gravity: + Mg*sin(pitch) on pitch, from the measured pitch;
- friction: + f (B1 xd' + B2 sgn(xd')) on each axis, the fraction f
  (``friction_feedforward``) of the viscous and Coulomb friction the reference's
  motion xd' meets (two-degree-of-freedom friction compensation: Armstrong-Helouvry,
  Dupont & Canudas de Wit, Automatica 30(7), 1994, sec. 5.2, feed-forward on the
  desired velocity); 0 where the reference holds, so a hold is left to feedback;
- cross-reaction: + MR on yaw, MR predicted by running the standard model's
  lead-lag kc (T0 s + 1)/(Tp s + 1) on the main rotor value that the main input
  of this very step implies (torque: the inverse moment curve, so MR jumps with
  the command as the lead term makes the plant's jump; rotor: the motor lag).
  The tail is asked for the *mean* of MR over the step, exact for held inputs,
  so the tail moment's impulse cancels the cross-reaction's.

A third addition, for ``rotor`` only: motor-lag compensation. With a target
time constant Tc < T (``motor_lag_compensation = Tc``), the voltage asks the
motor for Tc-fast response instead of its own T: u = (tau + (T/Tc)(tau* - tau))/g,
with tau* the rotor value that gives the wanted moment and tau the motor's
state predicted from the voltages applied (exactly, for held voltages). It is a
proportional lead on the rotor, clipped like any voltage.

The models start from the run's initial rotor and cross-reaction states. On an
identified model (rotondo2013, tastemirov2017) the actuation is ModelVoltages:
the same three additions, each computed from that model's own equations.
Each call returns (u_tail, u_main, tail_saturated, main_saturated): yaw first, as everywhere.
The arithmetic is kernels/actuation.py (the standard model) and kernels/identified.py (ModelVoltages),
written once; the classes here build their constants and carry their state.
"""

from __future__ import annotations

import math

from ..kernels import actuation as kernel
from ..kernels import identified
from ..params import TRMSParams
from ..schema import ACTUATIONS, InitialState


def _lag_mean(decay: float, h: float, tau: float) -> float:
    """(1/h) * integral_0^h exp(-t/tau) dt, the mean weight of a decaying exponential over a step."""
    return tau / h * (1.0 - decay)


class CrossReactionModel:
    """The standard model's cross-reaction MR, driven by the main input actually applied (exact for held inputs).

    State: the main rotor value tau1 and its Tp-lag L, so that MR = kc*T0/Tp*tau1 + kc*(1 - T0/Tp)*L
    (the lead-lag kc (T0 s + 1)/(Tp s + 1) split into its direct and lagged parts: kernels/actuation.py).
    """

    def __init__(self, params: TRMSParams, rotor_mode: bool, dt: float, initial: InitialState = InitialState()):
        p = self.p = params
        self.rotor_mode = rotor_mode
        self.dt = dt
        self.motor_decay = math.exp(-dt / p.main_motor_lag)
        self.lag_decay = math.exp(-dt / p.Tp)
        self.motor_mean = _lag_mean(self.motor_decay, dt, p.main_motor_lag)
        self.lag_mean = _lag_mean(self.lag_decay, dt, p.Tp)
        self.tau1 = initial.main_rotor
        lagged = p.kc * (1.0 - p.T0 / p.Tp)
        # the lag state that gives the initial MR (any value when MR has no lagged part)
        self.lag = (initial.cross_reaction - p.kc * p.T0 / p.Tp * self.tau1) / lagged if lagged else self.tau1

    @property
    def mr(self) -> float:
        """MR now."""
        p = self.p
        return kernel.cross_reaction(p.kc, p.T0, p.Tp, self.tau1, self.lag)

    def _targets(self, u_main: float) -> tuple[float, float, float]:
        p = self.p
        return kernel.cross_targets(
            self.rotor_mode, p.a1, p.b1, p.main_motor_gain, p.main_motor_lag, p.Tp, self.tau1, u_main
        )

    def mean_over_step(self, u_main: float) -> float:
        """The mean of MR over the coming step with ``u_main`` held.

        torque: tau1 = c at once, L(t) = c + (L0 - c) e^{-t/Tp}.
        rotor: tau1(t) = c + d e^{-t/T}, L(t) = c + A e^{-t/T} + (L0 - c - A) e^{-t/Tp}, A = d T/(T - Tp).
        """
        c, d, a = self._targets(u_main)
        p = self.p
        return kernel.cross_mean(p.kc, p.T0, p.Tp, self.motor_mean, self.lag_mean, c, d, a, self.lag)

    def advance(self, u_main: float) -> None:
        """Propagate over one control period with ``u_main`` held."""
        c, d, a = self._targets(u_main)
        self.tau1, self.lag = kernel.cross_next(self.motor_decay, self.lag_decay, c, d, a, self.lag)


class MotorModel:
    """A motor's rotor value predicted from the voltages applied to it: tau' = (k u - T0 tau)/T1, held u."""

    def __init__(self, gain: float, lag: float, dt: float, tau0: float = 0.0):
        self.gain, self.lag = gain, lag
        self.decay = math.exp(-dt / lag)
        self.tau = tau0

    def advance(self, u: float) -> None:
        self.tau = kernel.motor_advance(self.tau, self.gain, self.decay, u)


class _Actuation:
    """Shared: nominal inertias, the optional feed-forwards, and the kernel's row and state.

    ``row`` (kernels.actuation.ROW) holds the constants, ``state`` the motors' and the cross-reaction
    model's (main tau, tail tau, tau1, L); ``apply`` is kernels.actuation.actuate on them."""

    rotor_mode: bool

    def __init__(
        self,
        params: TRMSParams,
        inertia_yaw: float,
        inertia_pitch: float,
        *,
        gravity: bool = False,
        cross_reaction: bool = False,
        dt: float = 1e-3,
        initial: InitialState = InitialState(),
        lag_compensation: float = 0.0,
        friction: float = 0.0,
    ):
        self.params = params
        self.inertia_yaw = inertia_yaw
        self.inertia_pitch = inertia_pitch
        self.gravity = gravity
        self.cross = CrossReactionModel(params, self.rotor_mode, dt, initial) if cross_reaction else None
        self.tc = lag_compensation if self.rotor_mode else 0.0
        self.u_max = params.u_max
        self.main_motor = MotorModel(params.main_motor_gain, params.main_motor_lag, dt, initial.main_rotor)
        self.tail_motor = MotorModel(params.tail_motor_gain, params.tail_motor_lag, dt, initial.tail_rotor)
        p, cr, mm, tm = params, self.cross, self.main_motor, self.tail_motor
        values = dict(
            rotor=float(self.rotor_mode), iy=inertia_yaw, ip=inertia_pitch, gravity=float(gravity), Mg=p.Mg,
            a1=p.a1, b1=p.b1, a2=p.a2, b2=p.b2, main_gain=mm.gain, tail_gain=tm.gain, u_max=p.u_max, tc=self.tc,
            main_lag=mm.lag, main_decay=mm.decay, tail_lag=tm.lag, tail_decay=tm.decay, cross=float(cr is not None),
            kc=p.kc, T0=p.T0, Tp=p.Tp, friction=friction, B1_yaw=p.B1_yaw, B2_yaw=p.B2_yaw, B1_pitch=p.B1_pitch,
            B2_pitch=p.B2_pitch,
        )  # fmt: skip
        if cr is not None:
            values.update(cr_motor_decay=cr.motor_decay, cr_lag_decay=cr.lag_decay, cr_motor_mean=cr.motor_mean,
                          cr_lag_mean=cr.lag_mean)  # fmt: skip
        self.row = tuple(float(values.get(name, 0.0)) for name in kernel.ROW)
        # (main motor's tau, tail motor's tau, cross-reaction tau1, its lag L): what the kernel carries
        self.state = (mm.tau, tm.tau, cr.tau1 if cr else 0.0, cr.lag if cr else 0.0)
        self.plain = not (self.rotor_mode or gravity or cr is not None or friction)  # the paper's case: u = I v

    def apply(
        self, v_yaw: float, v_pitch: float, pitch: float = 0.0, rate_yaw: float = 0.0, rate_pitch: float = 0.0
    ) -> tuple[float, float, bool, bool]:
        """kernels.actuation.actuate at the measured pitch and the references' rates: (u_tail, u_main, tail
        saturated, main saturated), the state advanced."""
        if self.plain:  # the paper's case, the hot path: moments = nominal inertia x output
            return self.inertia_yaw * v_yaw, self.inertia_pitch * v_pitch, False, False
        u_tail, u_main, tail_sat, main_sat, *state = kernel.actuate(
            self.row, v_yaw, v_pitch, pitch, rate_yaw, rate_pitch, *self.state
        )
        self.state = tuple(state)
        return u_tail, u_main, tail_sat, main_sat


class TorqueActuation(_Actuation):
    """Axis moments = nominal inertia x controller output (+ feed-forwards); never saturates."""

    name = "torque"
    rotor_mode = False


class RotorActuation(_Actuation):
    """Motor voltages from the inverse moment curves and static motor gains (or motor-lag compensation), clipped."""

    name = "rotor"
    rotor_mode = True


def make_actuation(
    kind: str,
    params: TRMSParams,
    inertia_yaw: float,
    inertia_pitch: float,
    *,
    gravity: bool = False,
    cross_reaction: bool = False,
    dt: float = 1e-3,
    lag_compensation: float = 0.0,
    initial: InitialState = InitialState(),
    friction: float = 0.0,
):
    """The actuation step named by ``kind`` for a plant of the given nominal inertias."""
    shared = dict(gravity=gravity, cross_reaction=cross_reaction, dt=dt, initial=initial, friction=friction)
    if kind == "torque":
        return TorqueActuation(params, inertia_yaw, inertia_pitch, **shared)
    if kind == "rotor":
        return RotorActuation(params, inertia_yaw, inertia_pitch, lag_compensation=lag_compensation, **shared)
    raise ValueError(f"actuation must be one of {ACTUATIONS}, not {kind!r}")


class ModelVoltages:
    """Rotor actuation of an identified model: its own equations in place of the standard model's.

    The wanted axis moments (nominal inertia x controller output) become the held voltages whose settled
    rotors give them (``Model.voltages_for``, the inverse of the model's thrust and motor curves), clipped
    to the model's motor limits. The three model-based additions are each model's own:

    - gravity: + the model's gravity moment at the measured pitch (``trms.base.gravity_moment``);
    - cross-reaction: - the yaw acceleration the model predicts from everything but the tail rotor (its
      rotor reactions, cables, couplings and friction) at the measured body state and the estimated rotor
      speeds, times the nominal yaw inertia, asked of the tail through the model's own lever
      (kernels.identified.tail_for);
    - motor-lag compensation Tc: each voltage asks its rotor for w' = (w* - w)/Tc, w* the speed that
      settles to the wanted moment and w the estimate (the rotor equations are affine in the voltage).

    The rotor speeds are estimated by integrating the model's equations over each control step (RK4) with
    the voltages applied, from the measured body state and the estimated rotors (from the run's initial
    rotor states): on the model's own analytic form the estimate is the plant's rotor state exactly.
    """

    name = "rotor"
    rotor_mode = True

    def __init__(
        self,
        model,
        params,
        inertia_yaw: float,
        inertia_pitch: float,
        *,
        gravity: bool = False,
        cross_reaction: bool = False,
        lag_compensation: float = 0.0,
        dt: float = 1e-3,
        initial=None,
    ):
        self.model, self.params = model, params
        self.inertia_yaw, self.inertia_pitch = inertia_yaw, inertia_pitch
        self.tail_limit, self.main_limit = model.voltage_limits(params)
        self.gravity, self.cross_reaction, self.lag = gravity, cross_reaction, lag_compensation
        self.dt = dt
        self.code, self.constants = model.kernel, model.constants(params)  # kernels/identified.py's
        self.rest = identified.rest(self.code, self.constants)
        rotors = dict(model.rotors)
        x = model.rest_state(params, self.rest, 0.0, 0.0)  # the estimate: body measured, rotors integrated
        if initial is not None:
            x[rotors["tail_rotor"]], x[rotors["main_rotor"]] = initial.tail_rotor, initial.main_rotor
        self.estimate = tuple(x)
        if initial is None:
            self.measure(0.0, 0.0, 0.0, 0.0)
        else:
            self.measure(initial.yaw, initial.pitch, initial.yaw_rate, initial.pitch_rate)

    def measure(self, yaw: float, pitch: float, yaw_rate: float, pitch_rate: float) -> None:
        """The body state measured this step (pitch from rest), for the estimate and the feed-forwards."""
        self.estimate = identified.measured(self.code, self.constants, self.estimate, yaw, pitch, yaw_rate, pitch_rate)

    def apply(
        self, v_yaw: float, v_pitch: float, pitch: float = 0.0, rate_yaw: float = 0.0, rate_pitch: float = 0.0
    ) -> tuple[float, float, bool, bool]:
        """kernels.identified.actuate: the voltages, and the estimate one step on (no friction feed-forward:
        the references' rates are not read)."""
        u_tail, u_main, tail_sat, main_sat, self.estimate = identified.actuate(
            self.code, self.constants, self.inertia_yaw, self.inertia_pitch, self.gravity, self.cross_reaction,
            self.lag, self.dt, self.estimate, v_yaw, v_pitch, pitch,
        )  # fmt: skip
        return u_tail, u_main, tail_sat, main_sat


def believed_actuation(scenario):
    """The scenario's actuation step, built from what the controller believes ([controller.model]: a TRMS
    model and its parameters), never from the plant's truth ([params]): the moment scaling (the model's
    nominal inertias at its rest pitch), the feed-forwards, motor-lag compensation and, for an identified
    model, its voltage inversion. On the second-order plant the controller's output is the plant's input
    (unit inertias)."""
    from ..trms import MODELS

    c, belief = scenario.controller, scenario.controller.model
    model, p = MODELS[belief.name], belief.params
    if scenario.plant.kind == "second-order":
        inertia_yaw = inertia_pitch = 1.0
    else:
        inertia_yaw, inertia_pitch = model.inertias(p, model.rest_pitch(p) if model.rest_pitch is not None else 0.0)
    shared = dict(
        gravity=c.gravity_feedforward,
        cross_reaction=c.cross_reaction_feedforward,
        lag_compensation=c.motor_lag_compensation,
        dt=scenario.run.control_period,
        initial=scenario.initial,
    )
    if belief.name != "standard":
        return ModelVoltages(model, p, inertia_yaw, inertia_pitch, **shared)
    return make_actuation(
        scenario.plant.actuation, p, inertia_yaw, inertia_pitch, friction=c.friction_feedforward, **shared
    )
