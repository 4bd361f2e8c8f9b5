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

Two model-based feed-forwards, off by default (the paper has neither), add to
the commanded moments what the parameter set predicts the plant needs:

- gravity: + Mg*sin(pitch) on pitch, from the measured pitch;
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
"""

from __future__ import annotations

import math

from .kernels import identified
from .params import TRMSParams
from .rotor import main_rotor_for_moment, tail_rotor_for_moment
from .schema import ACTUATIONS, InitialState


def _lag_mean(decay: float, h: float, tau: float) -> float:
    """(1/h) * integral_0^h exp(-t/tau) dt, the mean weight of a decaying exponential over a step."""
    return tau / h * (1.0 - decay)


class CrossReactionModel:
    """The standard model's cross-reaction MR, driven by the main input actually applied (exact for held inputs).

    State: the main rotor value tau1 and its Tp-lag L, so that MR = kc*T0/Tp*tau1 + kc*(1 - T0/Tp)*L
    (the lead-lag kc (T0 s + 1)/(Tp s + 1) split into its direct and lagged parts).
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

    def _mr(self, tau1: float, lag: float) -> float:
        p = self.p
        return p.kc * p.T0 / p.Tp * tau1 + p.kc * (1.0 - p.T0 / p.Tp) * lag

    @property
    def mr(self) -> float:
        """MR now."""
        return self._mr(self.tau1, self.lag)

    def _targets(self, u_main: float) -> tuple[float, float, float]:
        """(c, rotor deviation, A): tau1 tends to c; in rotor mode tau1 and L are two cascaded lags toward c."""
        p = self.p
        if not self.rotor_mode:
            return main_rotor_for_moment(p, u_main), 0.0, 0.0
        c = p.main_motor_gain * u_main
        t_m = p.main_motor_lag
        d = self.tau1 - c
        return c, d, d * t_m / (t_m - p.Tp) if t_m != p.Tp else 0.0

    def mean_over_step(self, u_main: float) -> float:
        """The mean of MR over the coming step with ``u_main`` held.

        torque: tau1 = c at once, L(t) = c + (L0 - c) e^{-t/Tp}.
        rotor: tau1(t) = c + d e^{-t/T}, L(t) = c + A e^{-t/T} + (L0 - c - A) e^{-t/Tp}, A = d T/(T - Tp).
        """
        c, d, a = self._targets(u_main)
        tau1 = c + d * self.motor_mean
        lag = c + a * self.motor_mean + (self.lag - c - a) * self.lag_mean
        return self._mr(tau1, lag)

    def advance(self, u_main: float) -> None:
        """Propagate over one control period with ``u_main`` held."""
        c, d, a = self._targets(u_main)
        self.lag = c + a * self.motor_decay + (self.lag - c - a) * self.lag_decay
        self.tau1 = c + d * self.motor_decay


class MotorModel:
    """A motor's rotor value predicted from the voltages applied to it: tau' = (k u - T0 tau)/T1, held u."""

    def __init__(self, gain: float, lag: float, dt: float, tau0: float = 0.0):
        self.gain, self.lag = gain, lag
        self.decay = math.exp(-dt / lag)
        self.tau = tau0

    def voltage_for(self, tau_wanted: float, tc: float) -> float:
        """The voltage that drives the rotor toward ``tau_wanted`` as a lag of time constant tc would."""
        return (self.tau + self.lag / tc * (tau_wanted - self.tau)) / self.gain

    def advance(self, u: float) -> None:
        target = self.gain * u
        self.tau = target + (self.tau - target) * self.decay


class _Actuation:
    """Shared: nominal inertias and the optional feed-forwards."""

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
    ):
        self.params = params
        self.inertia_yaw = inertia_yaw
        self.inertia_pitch = inertia_pitch
        self.gravity = gravity
        self.cross = CrossReactionModel(params, self.rotor_mode, dt, initial) if cross_reaction else None

    def pitch_moment(self, v_pitch: float, pitch: float) -> float:
        m = self.inertia_pitch * v_pitch
        return m + self.params.Mg * math.sin(pitch) if self.gravity else m


class TorqueActuation(_Actuation):
    """Axis moments = nominal inertia x controller output (+ feed-forwards); never saturates."""

    name = "torque"
    rotor_mode = False

    def apply(self, v_yaw: float, v_pitch: float, pitch: float = 0.0) -> tuple[float, float, bool, bool]:
        if not self.gravity and self.cross is None:  # the paper's case: the hot path, kept short
            return self.inertia_yaw * v_yaw, self.inertia_pitch * v_pitch, False, False
        m_pitch = self.pitch_moment(v_pitch, pitch)
        m_yaw = self.inertia_yaw * v_yaw
        if self.cross is not None:
            m_yaw += self.cross.mean_over_step(m_pitch)
            self.cross.advance(m_pitch)
        return m_yaw, m_pitch, False, False


class RotorActuation(_Actuation):
    """Motor voltages from the inverse moment curves and static motor gains, clipped."""

    name = "rotor"
    rotor_mode = True

    def __init__(
        self,
        params: TRMSParams,
        inertia_yaw: float,
        inertia_pitch: float,
        *,
        gravity: bool = False,
        cross_reaction: bool = False,
        dt: float = 1e-3,
        lag_compensation: float = 0.0,
        initial: InitialState = InitialState(),
    ):
        super().__init__(
            params,
            inertia_yaw,
            inertia_pitch,
            gravity=gravity,
            cross_reaction=cross_reaction,
            dt=dt,
            initial=initial,
        )
        self.u_max = params.u_max
        self.tc = lag_compensation
        self.main_motor = MotorModel(params.main_motor_gain, params.main_motor_lag, dt, initial.main_rotor)
        self.tail_motor = MotorModel(params.tail_motor_gain, params.tail_motor_lag, dt, initial.tail_rotor)

    def _voltage(self, motor: MotorModel, tau_wanted: float) -> tuple[float, bool]:
        u = motor.voltage_for(tau_wanted, self.tc) if self.tc > 0.0 else tau_wanted / motor.gain
        lim = self.u_max
        if -lim <= u <= lim:
            return u, False
        return (lim if u > 0.0 else -lim), True

    def apply(self, v_yaw: float, v_pitch: float, pitch: float = 0.0) -> tuple[float, float, bool, bool]:
        p = self.params
        # pitch first: the cross-reaction feed-forward needs the main voltage of this step
        u_main, main_sat = self._voltage(self.main_motor, main_rotor_for_moment(p, self.pitch_moment(v_pitch, pitch)))
        m_yaw = self.inertia_yaw * v_yaw
        if self.cross is not None:
            m_yaw += self.cross.mean_over_step(u_main)
            self.cross.advance(u_main)
        u_tail, tail_sat = self._voltage(self.tail_motor, tail_rotor_for_moment(p, m_yaw))
        self.main_motor.advance(u_main)
        self.tail_motor.advance(u_tail)
        return u_tail, u_main, tail_sat, main_sat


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
):
    """The actuation step named by ``kind`` for a plant of the given nominal inertias."""
    shared = dict(gravity=gravity, cross_reaction=cross_reaction, dt=dt, initial=initial)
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
      speeds, times the nominal yaw inertia, asked of the tail through the model's own lever (_tail_for);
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

    def apply(self, v_yaw: float, v_pitch: float, pitch: float = 0.0) -> tuple[float, float, bool, bool]:
        """kernels.identified.actuate: the voltages, and the estimate one step on."""
        u_tail, u_main, tail_sat, main_sat, self.estimate = identified.actuate(
            self.code, self.constants, self.inertia_yaw, self.inertia_pitch, self.gravity, self.cross_reaction,
            self.lag, self.dt, self.estimate, v_yaw, v_pitch, pitch,
        )  # fmt: skip
        return u_tail, u_main, tail_sat, main_sat
