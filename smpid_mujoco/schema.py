"""The scenario schema: every setting of a run, its unit, its allowed range and what it means.

A scenario is one tree of frozen dataclasses (:class:`Scenario`). This module is
light on purpose — it imports nothing beyond the standard library and the
parameter set — so that loading and validating a scenario never imports mujoco,
numpy or rerun. The plants, controllers and references read these dataclasses;
they are built from them in the simulation layer (:mod:`smpid_mujoco.engines.loop`).

Each set of allowed values (plants, actuations, frictions, integrators,
controllers, update signs, Lm modes) is declared once, here, as a ``Literal``
type; the tuples of names the CLI and the docs show are derived from it.

Every number has a documented bound (:func:`~smpid_mujoco.config.setting`), so
that no setting can push a run into overflow or into a model MuJoCo refuses:
``smpid-mujoco scenarios --show paper`` prints each field with its unit, bound
and meaning. The defaults are the paper's simulation (Section 4 of the paper;
docs/controller.md, "The paper's simulation").
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass
from typing import Literal

from . import registry
from .config import setting
from .errors import InputError
from .params import TRMSParams
from .trms import MODELS

PlantKind = Literal["mujoco", "rigid", "analytic", "second-order"]
# the TRMS models: smpid_mujoco.trms.MODELS, the models' registry (a new model: its files and one line there)
ModelName = Literal[tuple(MODELS)]
Actuation = Literal["torque", "rotor"]
Friction = Literal["sign", "smooth", "none"]
Integrator = Literal["RK4", "implicitfast", "implicit", "Euler"]
UpdateSign = Literal["lyapunov", "printed"]
LmMode = Literal["constant", "eq23"]
RateEstimator = Literal["exact", "difference", "filtered", "levant", "kalman", "eso"]
Waveform = Literal["setpoints", "sine", "square", "triangle", "csv"]


def _check_split_lags(p: TRMSParams, where: str) -> None:
    """Rotor actuation of the standard model: the MuJoCo model, the comparison profiles and the
    actuation's cross-reaction model split its lead-lag into two first-order lags (rotor.cross_reaction_split)."""
    t = p.main_motor_lag
    if abs(t - p.Tp) <= 1e-6 * max(t, p.Tp):
        raise InputError(
            f"{where}.Tp",
            f"= {p.Tp:g} s must differ from the main motor lag T11/T10 = {t:g} s in rotor actuation "
            "(the cross-reaction is split into two lags)",
        )


PLANTS: tuple[str, ...] = typing.get_args(PlantKind)
MODEL_NAMES: tuple[str, ...] = typing.get_args(ModelName)
ACTUATIONS: tuple[str, ...] = typing.get_args(Actuation)
FRICTIONS: tuple[str, ...] = typing.get_args(Friction)
INTEGRATORS: tuple[str, ...] = typing.get_args(Integrator)
# the paper's law and its baselines (registry.names(): every controller, the field's standard ones too)
CONTROLLERS: tuple[str, ...] = ("smpid", "fixed-gains", "smc", "boundary-layer", "pid")

# the unit of a plant's inputs u_tail, u_main, per actuation (the second-order plant takes accelerations)
INPUT_UNITS: dict[str, str] = {"torque": "N*m", "rotor": "V"}
ACCELERATION_UNIT = "rad/s^2"

MAX_STEPS = 5_000_000  # control steps in one run: about 1.5 GB of rows at the widest layout
MAX_DURATION = 3600.0  # s


@dataclass(frozen=True)
class RunConfig:
    duration: float = setting(10.0, "s", "simulated time", gt=0.0, le=MAX_DURATION)
    control_period: float = setting(
        1e-3, "s", "controller sample time (a whole multiple of physics_step)", ge=1e-5, le=1.0
    )
    physics_step: float = setting(1e-3, "s", "plant integration step", ge=1e-6, le=0.1)
    max_abs_angle: float = setting(
        2 * math.pi, "rad", "a run whose |yaw| or |pitch| exceeds this has diverged", gt=0.0, le=1e3
    )
    max_abs_rate: float = setting(100.0, "rad/s", "a run whose |rate| exceeds this has diverged", gt=0.0, le=1e4)

    @property
    def substeps(self) -> int:
        return round(self.control_period / self.physics_step)

    @property
    def n_steps(self) -> int:
        return round(self.duration / self.control_period)

    def check(self, where: str) -> None:
        n = self.control_period / self.physics_step
        if round(n) < 1 or abs(n - round(n)) > 1e-9 * n:
            raise InputError(
                f"{where}.control_period",
                f"= {self.control_period:g} s must be a whole multiple of run.physics_step = {self.physics_step:g} s",
            )
        if self.duration < self.control_period:
            raise InputError(
                f"{where}.duration",
                f"= {self.duration:g} s must be at least one control period ({self.control_period:g} s)",
            )
        if self.n_steps > MAX_STEPS:
            raise InputError(
                f"{where}.duration",
                f"= {self.duration:g} s is {self.n_steps} control periods of {self.control_period:g} s; "
                f"at most {MAX_STEPS} are allowed (shorten the run or lengthen run.control_period)",
            )


@dataclass(frozen=True)
class PlantConfig:
    kind: PlantKind = setting("mujoco", doc="which plant")
    model: ModelName = setting(
        "standard", doc="which TRMS model: its equations and parameter set (smpid-mujoco models lists them)"
    )
    actuation: Actuation = setting(
        "torque", doc="torque: ideal rotors, axis moments [N*m]; rotor: motor voltages [V] with lags and limits"
    )
    friction: Friction = setting(
        "sign", doc="Coulomb friction: sgn(v) (MuJoCo: frictionloss), tanh(v/friction_velocity), or none"
    )
    integrator: Integrator = setting(
        "RK4", doc="MuJoCo's integrator (the analytic, rigid and second-order plants always use RK4)"
    )
    friction_velocity: float = setting(1e-3, "rad/s", "velocity scale of the smooth friction", ge=1e-9, le=10.0)
    dac_bits: int = setting(
        0, "bits", "the DAC that drives the motors: each voltage the nearest of its 2^bits levels, -u_max to "
        "u_max - step in steps of 2 u_max / 2^bits (a bipolar two's-complement DAC: 0 is a level); 0 = ideal",
        ge=0, le=32,
    )  # fmt: skip
    motor_dead_zone: float = setting(
        0.0, "V", "the motors' dead zone: no torque for |u| below it, u - dead_zone sign(u) above; 0 = none",
        ge=0.0, le=10.0,
    )  # fmt: skip

    def check(self, where: str) -> None:
        for name in ("dac_bits", "motor_dead_zone"):
            if getattr(self, name) and self.actuation != "rotor":
                raise InputError(f"{where}.{name}", "acts on the motors' voltages: needs plant.actuation = rotor")
        if self.kind == "second-order" and self.actuation != "torque":
            raise InputError(
                f"{where}.actuation", "the second-order plant takes accelerations directly; allowed: torque"
            )


GAIN = 1e6  # bound of every gain, rate and switching gain of the controllers


@dataclass(frozen=True)
class AxisControllerConfig:
    """Settings of one axis's controller. The defaults are the paper's simulation."""

    lam: float = setting(30.0, "1/s", "lambda of the sliding variable, eq. (7)", gt=0.0, le=1e4)
    k: float = setting(1.0, "rad/s^2", "reaching gain k of eq. (18)", gt=0.0, le=GAIN)
    rho: float = setting(1.0, "rad/s^2", "bound rho on |g| (Assumption 1), eq. (20)", ge=0.0, le=GAIN)
    lm: float = setting(1.0, "rad/s^2", "constant bound Lm on |L|, eq. (26)", ge=0.0, le=GAIN)
    lm_mode: LmMode = setting("constant", doc="Lm constant, or the bound of eq. (23)")
    kp0: float = setting(5.0, "1/s^2", "initial estimate of kp", ge=-GAIN, le=GAIN)
    kd0: float = setting(5.0, "1/s", "initial estimate of kd", ge=-GAIN, le=GAIN)
    ki0: float = setting(5.0, "1/s^3", "initial estimate of ki", ge=-GAIN, le=GAIN)
    gamma_p: float = setting(1.0, "", "adaptation rate of kp", gt=0.0, le=GAIN)
    gamma_d: float = setting(1.0, "", "adaptation rate of kd", gt=0.0, le=GAIN)
    gamma_i: float = setting(1.0, "", "adaptation rate of ki", gt=0.0, le=GAIN)
    update_sign: UpdateSign = setting("lyapunov", doc="adaptation sign: + (derived from V) or - (as printed in eq. 15)")
    boundary_layer: float = setting(0.0, "rad/s", "boundary layer phi: sat(s/phi) for sgn(s); 0 = off", ge=0.0, le=GAIN)
    dead_zone: float = setting(0.0, "rad/s", "no adaptation while |s| < dead_zone; 0 = off", ge=0.0, le=GAIN)
    sigma: float = setting(0.0, "1/s", "sigma-modification leak toward the initial gains; 0 = off", ge=0.0, le=GAIN)
    projection: bool = setting(False, doc="keep the estimates inside kp_range, kd_range, ki_range")
    kp_range: tuple[float, float] = setting(
        (-20.0, 20.0), "1/s^2", "known interval of kp (Assumption 2)", ge=-GAIN, le=GAIN
    )
    kd_range: tuple[float, float] = setting(
        (-20.0, 20.0), "1/s", "known interval of kd (Assumption 2)", ge=-GAIN, le=GAIN
    )
    ki_range: tuple[float, float] = setting(
        (-20.0, 20.0), "1/s^3", "known interval of ki (Assumption 2)", ge=-GAIN, le=GAIN
    )
    conditional_integration: bool = setting(False, doc="freeze E and the gains while the actuator saturates")
    disturbance_feedforward: bool = setting(
        False,
        doc="subtract the observer's lumped-disturbance estimate from the output (sensors.rate = kalman, eso)",
    )
    adaptation: bool = setting(True, doc="adapt the gains (false: fixed at kp0, kd0, ki0)")
    pid_bandwidth: float = setting(
        5.0, "rad/s", "the conventional PID baseline's triple closed-loop pole", gt=0.0, le=1e3
    )
    pid_plant_damping: float = setting(
        0.0, "1/s", "known viscous term a of x'' = -a x' + u that the PID is tuned for", ge=0.0, le=1e3
    )

    def check(self, where: str) -> None:
        """Raise InputError for settings that contradict each other."""
        for name in ("kp_range", "kd_range", "ki_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise InputError(f"{where}.{name}", f"must be [low, high] with low < high, got [{lo}, {hi}]")
        if self.projection:
            for g in ("kp", "kd", "ki"):
                lo, hi = getattr(self, f"{g}_range")
                v = getattr(self, f"{g}0")
                if not lo <= v <= hi:
                    raise InputError(
                        f"{where}.{g}0",
                        f"= {v} lies outside {g}_range [{lo}, {hi}]; with projection on it must lie inside",
                    )


# the parameter set of each TRMS model, by name: [params] and [controller.model.params] are of the class the
# model names (config.merge)
MODEL_PARAMS = {name: model.params_class for name, model in MODELS.items()}


@dataclass(frozen=True)
class ControllerModelConfig:
    """What the controller believes the plant is: every model-based part of the law (the feed-forwards, the
    moment scaling by the nominal inertias, motor-lag compensation, an identified model's voltage
    inversion) reads this model, never [params] (the plant's truth).

    Resolved when a scenario is loaded (smpid_mujoco.scenarios): ``name`` not given is the plant's model,
    and a field of ``params`` not given is the scenario's [params] value (the model's published value
    when the names differ). A campaign fixes it from its base and [set] before any draw."""

    name: ModelName = setting("standard", doc="the TRMS model the controller uses; not given: the plant's")
    params: object = TRMSParams()  # the class of the model ``name`` names (MODEL_PARAMS)

    __variants__ = {"params": ("", "name", MODEL_PARAMS)}


@dataclass(frozen=True)
class ControllerConfig:
    kind: str = setting(
        "smpid",
        doc="the controller: a registered name (the paper's law smpid; fixed-gains, smc, boundary-layer, pid, lqi, "
        'super-twisting, mpc; smpid_mujoco.registry) or "package.module:Name" (docs/controllers.md)',
        max_length=300,
    )
    # the selected controller's own settings: the fields of its Options dataclass (registry.OPTIONS)
    options: object = None
    gravity_feedforward: bool = setting(
        False, doc="add the model's gravity moment (standard: Mg*sin(pitch)) to the pitch command"
    )
    cross_reaction_feedforward: bool = setting(
        False,
        doc="cancel the main rotor's predicted cross-reaction on yaw (standard: MR of its lead-lag; an "
        "identified model: all its equations predict on yaw but the tail rotor)",
    )
    friction_feedforward: float = setting(
        0.0,
        "1",
        "add this fraction of the model's friction moment at the reference rate to each axis's command "
        "(standard: B1 xd' + B2 sgn(xd')); 0 = off, 1 = all of it",
        ge=0.0,
        le=1.0,
    )
    motor_lag_compensation: float = setting(
        0.0,
        "s",
        "rotor actuation: drive each motor (an identified model: each rotor) as a lag of this time constant "
        "instead of its own; 0 = off",
        ge=0.0,
        le=100.0,
    )
    yaw: AxisControllerConfig = AxisControllerConfig()
    pitch: AxisControllerConfig = AxisControllerConfig()
    model: ControllerModelConfig = ControllerModelConfig()

    __variants__ = {"options": ("", "kind", registry.OPTIONS)}

    def __post_init__(self):
        if self.options is None:  # ControllerConfig(): the selected controller's default options
            object.__setattr__(self, "options", registry.OPTIONS[self.kind]())


ANGLE = 100.0  # rad, bound of every angle setting


@dataclass(frozen=True)
class AxisReferenceConfig:
    """The reference of one axis: set-points (a constant, later steps) or a waveform; an optional prefilter."""

    waveform: Waveform = setting(
        "setpoints",
        doc="setpoints (setpoint, then steps) | sine | square | triangle (offset + amplitude, period) | csv (file)",
    )
    setpoint: float = setting(0.0, "rad", "set-point from t = 0 (waveform setpoints)", ge=-ANGLE, le=ANGLE)
    steps: tuple[tuple[float, float], ...] = setting(
        (),
        "s, rad",
        "later set-point steps as [[t, value], ...], t increasing (waveform setpoints)",
        ge=-ANGLE,
        le=MAX_DURATION,
        max_items=10_000,
    )
    amplitude: float = setting(0.2, "rad", "half the peak-to-peak of sine, square, triangle", ge=0.0, le=ANGLE)
    period: float = setting(20.0, "s", "period of sine, square, triangle", gt=0.0, le=MAX_DURATION)
    offset: float = setting(0.0, "rad", "centre of sine, square, triangle", ge=-ANGLE, le=ANGLE)
    file: str = setting("", doc="waveform csv: a CSV t,yaw,pitch [s, rad, rad], held between rows", max_length=4096)
    prefilter: float = setting(0.0, "rad/s", "bandwidth w of the C^2 prefilter; 0 = off", ge=0.0, le=1e4)
    max_rate: float = setting(
        0.0, "rad/s", "the reference's rate limit (a time-optimal move toward the waveform); 0 = none", ge=0.0, le=1e4
    )
    max_accel: float = setting(
        0.0, "rad/s^2", "the reference's acceleration limit (with max_rate: a feasible move); 0 = none", ge=0.0,
        le=1e6,
    )  # fmt: skip

    def check(self, where: str) -> None:
        if self.prefilter and (self.max_rate or self.max_accel):
            name = "max_rate" if self.max_rate else "max_accel"
            raise InputError(f"{where}.{name}", "shapes the reference as the prefilter does: set one of them (0 off)")
        if self.waveform != "setpoints" and self.steps:
            raise InputError(f"{where}.steps", f"go with waveform = setpoints, not {self.waveform}")
        if self.waveform == "csv" and not self.file:
            raise InputError(f"{where}.file", "waveform = csv needs a CSV file t,yaw,pitch")
        if self.waveform != "csv" and self.file:
            raise InputError(f"{where}.file", f"goes with waveform = csv, not {self.waveform}")
        last = 0.0
        for i, (t, value) in enumerate(self.steps):
            if t < last or (i and t == last):
                raise InputError(f"{where}.steps", "step times must be >= 0 and strictly increasing")
            if abs(value) > ANGLE:
                raise InputError(f"{where}.steps[{i}]", f"value must be within +-{ANGLE:g} rad, got {value:g}")
            last = t


@dataclass(frozen=True)
class ReferenceConfig:
    yaw: AxisReferenceConfig = AxisReferenceConfig(setpoint=0.4)
    pitch: AxisReferenceConfig = AxisReferenceConfig(setpoint=0.3)


@dataclass(frozen=True)
class SensorsConfig:
    """What the controller sees: encoders, measurement noise, the rate estimate, the computation delay.

    Off by default (ideal: the plant's exact angles and rates, at once). smpid_mujoco/control/conditions.py.
    """

    encoder_counts_yaw: int = setting(
        0,
        "counts/rev",
        "yaw encoder: the angle in whole counts of 2*pi/N from the start pose; 0 = ideal",
        ge=0,
        le=10**9,
    )
    encoder_counts_pitch: int = setting(
        0,
        "counts/rev",
        "pitch encoder: the angle in whole counts of 2*pi/N from the start pose; 0 = ideal",
        ge=0,
        le=10**9,
    )
    noise_yaw: float = setting(0.0, "rad", "standard deviation of white Gaussian yaw measurement noise", ge=0.0, le=1.0)
    noise_pitch: float = setting(
        0.0, "rad", "standard deviation of white Gaussian pitch measurement noise", ge=0.0, le=1.0
    )
    seed: int = setting(0, doc="seed of every random stream (measurement and disturbance noise)", ge=0, le=2**63 - 1)
    rate: RateEstimator = setting(
        "exact",
        doc="the rates the controller gets: exact (the plant's) | difference (of the measured angle) | "
        "filtered (that difference through a first-order filter) | levant (Levant's robust exact differentiator) | "
        "kalman (a steady-state Kalman filter on the commanded acceleration) | eso (an extended state observer "
        "of the rate and the lumped disturbance); the observers filter the angle too",
    )
    rate_bandwidth: float = setting(50.0, "rad/s", "bandwidth of the filtered rate estimate", gt=0.0, le=1e6)
    levant_L: float = setting(
        200.0, "rad/s^2", "Levant's differentiator: a bound of the angle's second derivative", gt=0.0, le=1e8
    )
    # the observers' defaults: the best of a grid on the lab scenario (scripts/estimators.py, results/estimators.md)
    kalman_acceleration_noise: float = setting(
        0.1, "rad/s^2", "kalman: the std of what the axis's acceleration does beyond the commanded one and the "
        "disturbance, white over a sample (process noise)", gt=0.0, le=1e6,
    )  # fmt: skip
    kalman_disturbance_drift: float = setting(
        0.05, "rad/s^2/s^0.5", "kalman: how fast the lumped disturbance acceleration drifts (a random walk)",
        gt=0.0, le=1e6,
    )  # fmt: skip
    kalman_measurement_noise: float = setting(
        0.0, "rad", "kalman: the std of the measured angle; 0 = from the sensors (noise and encoder count)",
        ge=0.0, le=1.0,
    )  # fmt: skip
    eso_bandwidth: float = setting(
        10.0, "rad/s", "eso: every pole of the observer's error dynamics at exp(-bandwidth * h)", gt=0.0, le=1e5
    )
    delay: int = setting(
        0, "samples", "the command computed at step k is applied from step k + delay (zero before)", ge=0, le=10_000
    )

    @property
    def measuring(self) -> bool:
        """Whether the controller's angles or rates differ from the plant's (encoders, noise, an estimator)."""
        return bool(
            self.encoder_counts_yaw
            or self.encoder_counts_pitch
            or self.noise_yaw
            or self.noise_pitch
            or self.rate != "exact"
        )


@dataclass(frozen=True)
class AxisDisturbanceConfig:
    """An external moment on one axis [N*m]: the sum of a step, a sine and band-limited noise."""

    step_time: float = setting(0.0, "s", "when the step starts", ge=0.0, le=MAX_DURATION)
    step_value: float = setting(0.0, "N*m", "the step's moment from step_time on", ge=-100.0, le=100.0)
    sine_amplitude: float = setting(0.0, "N*m", "amplitude of a sine moment", ge=0.0, le=100.0)
    sine_frequency: float = setting(0.0, "Hz", "frequency of the sine moment", ge=0.0, le=1e4)
    noise_std: float = setting(
        0.0, "N*m", "standard deviation of band-limited noise (from sensors.seed)", ge=0.0, le=100.0
    )
    noise_bandwidth: float = setting(5.0, "Hz", "bandwidth of that noise (a first-order low-pass)", gt=0.0, le=1e5)

    @property
    def active(self) -> bool:
        return bool(self.step_value or self.sine_amplitude or self.noise_std)


@dataclass(frozen=True)
class DisturbanceConfig:
    """External moments on the axes, the same on every plant at every step (smpid_mujoco/control/conditions.py)."""

    yaw: AxisDisturbanceConfig = AxisDisturbanceConfig()
    pitch: AxisDisturbanceConfig = AxisDisturbanceConfig()

    @property
    def active(self) -> bool:
        return self.yaw.active or self.pitch.active


@dataclass(frozen=True)
class InitialState:
    """Where a run starts: angles [rad], rates [rad/s] and rotor states."""

    yaw: float = setting(0.5, "rad", "yaw angle at t = 0", ge=-ANGLE, le=ANGLE)
    pitch: float = setting(0.5, "rad", "pitch angle at t = 0", ge=-ANGLE, le=ANGLE)
    yaw_rate: float = setting(0.0, "rad/s", "yaw rate at t = 0", ge=-1e3, le=1e3)
    pitch_rate: float = setting(0.0, "rad/s", "pitch rate at t = 0", ge=-1e3, le=1e3)
    main_rotor: float = setting(0.0, "ru", "main rotor state tau1 at t = 0", ge=-1e3, le=1e3)
    tail_rotor: float = setting(0.0, "ru", "tail rotor state tau2 at t = 0", ge=-1e3, le=1e3)
    cross_reaction: float = setting(0.0, "N*m", "cross-reaction moment MR at t = 0", ge=-1e3, le=1e3)


@dataclass(frozen=True)
class RigidTerms:
    """The terms the multibody has beyond the standard model (all on: the MuJoCo model's physics)."""

    coriolis: bool = setting(True, doc="yaw: -M11'(psi) psi' phi' - M12' psi'^2")
    centrifugal: bool = setting(True, doc="pitch: +1/2 M11'(psi) phi'^2")
    varying_yaw_inertia: bool = setting(True, doc="M11(psi), M12(psi) instead of their values at psi = 0")
    tail_lever: bool = setting(True, doc="the tail thrust's yaw lever follows the pitch (l_t cos psi) instead of l_t")
    gravity_from_com: bool = setting(True, doc="gravity from the centre of mass instead of -Mg sin(psi)")


@dataclass(frozen=True)
class AxisPlantConfig:
    """Parameters of one axis of the paper's second-order plant, eqs. (1)-(4)."""

    kp: float = setting(-2.0, "1/s^2", "true kp of eq. (3)", ge=-GAIN, le=GAIN)
    kd: float = setting(-1.0, "1/s", "true kd of eq. (3)", ge=-GAIN, le=GAIN)
    ki: float = setting(0.0, "1/s^3", "true ki of eq. (3)", ge=-GAIN, le=GAIN)
    g_amp: float = setting(0.5, "rad/s^2", "bound of g: g = g_amp*sin(g_omega*t + x1)", ge=0.0, le=GAIN)
    g_omega: float = setting(2.0, "rad/s", "frequency of g", ge=-1e4, le=1e4)


@dataclass(frozen=True)
class SecondOrderConfig:
    yaw: AxisPlantConfig = AxisPlantConfig()
    pitch: AxisPlantConfig = AxisPlantConfig()


@dataclass(frozen=True)
class Scenario:
    name: str = setting("paper", doc="the scenario's name (in results and recordings)", max_length=200)
    description: str = setting(
        "The paper's simulation: lam = 30, k = rho = Lm = 1, gains from 5, "
        "both axes from 0.5 rad to 0.4 rad (yaw) and 0.3 rad (pitch), 10 s.",
        doc="what the scenario is for",
        max_length=5000,
    )
    run: RunConfig = RunConfig()
    plant: PlantConfig = PlantConfig()
    # the parameter set of the model that plant.model names
    params: object = TRMSParams()
    second_order: SecondOrderConfig = SecondOrderConfig()
    rigid: RigidTerms = RigidTerms()
    initial: InitialState = InitialState()
    reference: ReferenceConfig = ReferenceConfig()
    controller: ControllerConfig = ControllerConfig()
    sensors: SensorsConfig = SensorsConfig()
    disturbance: DisturbanceConfig = DisturbanceConfig()

    # the [params] table is of the parameter class of the model that plant.model names (config.merge)
    __variants__ = {"params": ("plant", "model", MODEL_PARAMS)}

    def check(self, where: str) -> None:
        """Rules across tables."""
        p = self.params
        nyquist = 0.5 / self.run.control_period
        for axis in ("yaw", "pitch"):
            d = getattr(self.disturbance, axis)
            if d.sine_amplitude and not d.sine_frequency < nyquist:  # sampled once per control period
                raise InputError(
                    f"disturbance.{axis}.sine_frequency",
                    f"= {d.sine_frequency:g} Hz is not below the control rate's Nyquist frequency {nyquist:g} Hz "
                    "(the moment is held over each control period: above it the sine vanishes or aliases)",
                )
        if self.plant.model != "standard":
            self._check_identified_model()
        elif self.plant.actuation == "rotor":
            _check_split_lags(p, "params")
        self._check_controller_model()  # after the plant's own rules: what the plant cannot be is said first
        self._check_estimators()
        self._check_motors_and_stops()

    def _check_motors_and_stops(self) -> None:
        """A dead zone a motor's whole range lies in (it would never turn), and a start outside the beam's
        mechanical stops (MuJoCo would kick it back, the analytic plant would start past a stop)."""
        pc = self.plant
        if pc.kind == "second-order":
            return
        if pc.motor_dead_zone:
            from .trms import MODELS

            limits = MODELS[pc.model].voltage_limits(self.params)
            for motor, limit in zip(("tail", "main"), limits):
                if not pc.motor_dead_zone < limit:
                    raise InputError(
                        "plant.motor_dead_zone",
                        f"= {pc.motor_dead_zone:g} V is not below the {motor} motor's limit {limit:g} V (tail "
                        f"{limits[0]:g} V, main {limits[1]:g} V): that motor would never turn; allowed: < "
                        f"{min(limits):g} V",
                    )
        low, high = self.params.pitch_range
        if not low <= self.initial.pitch <= high:
            raise InputError(
                "initial.pitch",
                f"= {self.initial.pitch:g} rad is outside params.pitch_range = [{low:g}, {high:g}] (the beam's "
                "mechanical stops): start it within them",
            )

    @property
    def conditioned(self) -> bool:
        """Whether any real-machine condition is on (sensors, delay, disturbances, the motors' DAC or dead
        zone): otherwise the loop builds none of them (the ideal loop, bit-identical)."""
        p = self.plant
        return bool(self.sensors.measuring or self.sensors.delay or self.disturbance.active or p.dac_bits
                    or p.motor_dead_zone)  # fmt: skip

    def _check_estimators(self) -> None:
        for axis in ("yaw", "pitch"):
            if getattr(self.controller, axis).disturbance_feedforward and self.sensors.rate not in ("kalman", "eso"):
                raise InputError(
                    f"controller.{axis}.disturbance_feedforward",
                    f"needs an observer's disturbance estimate: set sensors.rate = kalman or eso (it is "
                    f"{self.sensors.rate})",
                )

    def _check_controller_model(self) -> None:
        """The controller's model drives the plant's inputs: an identified model computes motor voltages."""
        belief = self.controller.model
        if belief.name != "standard" and self.plant.actuation != "rotor" and self.plant.kind != "second-order":
            raise InputError(
                "controller.model.name",
                f"= {belief.name} computes motor voltages; with plant.actuation = {self.plant.actuation} "
                "the controller's model must be standard (or set plant.actuation = rotor)",
            )
        if belief.name == "standard" and self.plant.actuation == "rotor":
            _check_split_lags(belief.params, "controller.model.params")
        if self.plant.kind == "second-order" and self.controller.friction_feedforward:
            raise InputError(
                "controller.friction_feedforward",
                "is the standard model's friction moment; the second-order plant has none: it must be 0",
            )
        if belief.name != "standard" and self.controller.friction_feedforward:
            raise InputError(
                "controller.friction_feedforward",
                f"is the standard model's friction (B1, B2); with controller.model.name = {belief.name} it must "
                "be 0 (or set controller.model.name = standard)",
            )

    def _check_identified_model(self) -> None:
        """What an identified model has: an analytic and a MuJoCo form (its rigid-body form), motor voltages."""
        model, pc = self.plant.model, self.plant
        forms = ("analytic", "mujoco")
        if pc.kind not in forms:
            raise InputError(
                "plant.kind",
                f"the {model} model has no {pc.kind} form (its rigid-body form is the MuJoCo form); "
                f"allowed: {', '.join(forms)}",
            )
        if pc.actuation != "rotor":
            raise InputError(
                "plant.actuation",
                f"the {model} model takes motor voltages: its rotor speeds are states its motors drive, and axis "
                "moments cannot bypass them without dropping them (the controller's moments become voltages "
                "through the inverse of its thrust curves); allowed: rotor",
            )
