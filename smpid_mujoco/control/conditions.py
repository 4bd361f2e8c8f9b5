"""Real-machine conditions: what the controller sees, when its command acts, and what pushes the plant.

They sit between the plant and the controller in the loop (smpid_mujoco/engines/loop.py); the controller never
learns whether its inputs are exact. All are off by default, and then the loop does not build them: the
paper's scenario is bit-identical with or without this module.

**Sensors** (``[sensors]``), per control sample k, on the plant's true angle theta_k:

- encoder: theta0 + (2 pi / N) round((theta_k - theta0) / (2 pi / N)) — an incremental encoder of N counts per
  revolution zeroed at the start pose theta0, read to the nearest count (error within half a count);
- noise: + sigma w_k, w_k standard normal, one stream per axis (``seed``), added after the encoder;
- rate: ``exact`` the plant's rate; ``difference`` (y_k - y_{k-1}) / h of the measured angle y (0 at k = 0:
  no earlier sample); ``filtered`` that difference through x' = w_c (d - x), discretised exactly for the
  difference held over a sample, x_k = a x_{k-1} + (1 - a) d_k, a = exp(-w_c h); ``levant`` Levant's
  first-order robust exact differentiator (A. Levant, "Robust exact differentiation via sliding mode
  technique", Automatica 34(3), 1998, with the parameters lambda_1 = 1.5, lambda_0 = 1.1 of A. Levant,
  "Higher-order sliding modes, differentiation and output-feedback control", Int. J. Control 76(9-10), 2003):

      z0' = -1.5 L^(1/2) |z0 - y|^(1/2) sign(z0 - y) + z1,    z1' = -1.1 L sign(z0 - y),

  discretised by explicit Euler at the sample time (as in both papers), z0 = y_0, z1 = 0 at the start; the
  estimate is z1 after the update with y_k. With L a bound of |theta''| it converges in finite time, and with
  sampling its accuracy is of order L h (Levant 1998, Theorem 1 and its discrete-time remark).

Two observers use what the controller commands, not only the angle (``kalman``, ``eso``): each axis as
the double integrator theta'' = v (+ d), v the controller's output [rad/s^2] — the acceleration the
actuation asks of the controller's model — held over each sample; exactly discretised,
x_{n+1} = Phi x_n + Gamma v_n, Phi = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]], Gamma = [h^2/2, h, 0]. Both are
current-estimator forms (G. F. Franklin, J. D. Powell, M. Workman, "Digital Control of Dynamic Systems",
3rd ed., 1998, sec. 8.2.3): the prediction z- = Phi z + Gamma v, corrected by this sample's innovation,
z = z- + L (y - z1-); the controller gets z1 (the filtered angle) and z2 (the rate).

- ``kalman``: the steady-state Kalman filter of the (angle, rate) double integrator whose acceleration
  differs from v by white noise of standard deviation ``kalman_acceleration_noise`` over each sample
  (Q = sigma_a^2 Gamma Gamma^T, Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and
  Navigation", 2001, sec. 6.3.2), measured with variance R = sigma^2 + q^2/12 (the noise and the encoder
  count's quantisation), or ``kalman_measurement_noise``^2 where set; L = P C^T (C P C^T + R)^(-1), P the
  stabilising solution of the filter's discrete Riccati equation (solved by the doubling algorithm:
  E. K.-W. Chu et al., "Structure-preserving algorithms for periodic discrete-time algebraic Riccati
  equations", Int. J. Control 77(8), 2004).
- ``eso``: the linear extended state observer (Z. Gao, "Scaling and bandwidth-parameterization based
  controller tuning", Proc. ACC 2003), a third state z3 for the lumped disturbance d (all the model does
  not say: gravity where not fed forward, friction, coupling, the motors' lag), every pole of its error
  dynamics Phi (I - L C) at p = exp(-w_o h) (``eso_bandwidth`` = w_o): with q = 1 - p, its characteristic
  polynomial mu^3 + a mu^2 + (h b + h^2 c / 2) mu + h^2 c (mu = lambda - 1; a, b, c the entries of Phi L)
  equals (mu + q)^3 for L = (3q - 3q^2 + q^3, (3q^2 - 1.5 q^3)/h, q^3/h^2). With
  ``controller.<axis>.disturbance_feedforward`` the law subtracts z3 from its output (active disturbance
  rejection, Gao 2003).

**Delay** (``sensors.delay`` = d): the command computed from the measurement of step k is applied from step
k + d; during the first d steps the plant gets zero input (motors off, no moment).

**Disturbances** (``[disturbance.yaw]``, ``[disturbance.pitch]``): an external axis moment m_k [N*m], held
over control step k, the sum of a step (``step_value`` from ``step_time``), a sine
``sine_amplitude sin(2 pi f t_k)`` and band-limited noise: n_k = a n_{k-1} + sqrt(1 - a^2) sigma w_k,
a = exp(-2 pi f_c h), n_0 = sigma w_0 — a first-order low-pass of bandwidth f_c whose stationary standard
deviation is sigma from the first sample. Every plant adds it to its axis equations (MuJoCo through
``qfrc_applied``), the same moment on every plant at every step.

Random streams: numpy's PCG64 seeded by ``SeedSequence(seed).spawn(4)`` — measurement noise yaw, pitch;
disturbance noise yaw, pitch — so a stream does not depend on which others are on, nor on the plant.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import conditions as kernel
from ..schema import AxisDisturbanceConfig, DisturbanceConfig, SensorsConfig

LEVANT_LAMBDA1 = 1.5  # Levant (2003), first-order differentiator
LEVANT_LAMBDA0 = 1.1


def streams(seed: int) -> list[np.random.Generator]:
    """The four independent random streams of a run (module docstring)."""
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(4)]


class Encoder:
    """An incremental encoder of ``counts`` per revolution zeroed at ``start``, read to the nearest count."""

    def __init__(self, counts: int, start: float):
        self.resolution = 2.0 * math.pi / counts
        self.start = start

    def __call__(self, angle: float) -> float:
        return kernel.encoder(angle, self.start, self.resolution)


class _RateEstimator:
    """A rate estimator of kernels/conditions.py: its constants, and its state carried between samples."""

    code = 0

    def __init__(self, h: float, c1: float = 0.0, c2: float = 0.0, c3: float = 0.0):
        self.h, self._c = h, (c1, c2, c3)
        self._started = self._s1 = self._s2 = 0.0

    @property
    def constants(self) -> tuple[float, float, float, float]:
        """(h, c1, c2, c3) as kernels.conditions.estimate_rate takes them."""
        return (self.h, *self._c)

    @property
    def state(self) -> tuple[float, float, float]:
        """(started, s1, s2) as kernels.conditions.estimate_rate takes them."""
        return self._started, self._s1, self._s2

    def __call__(self, y: float) -> float:
        rate, self._started, self._s1, self._s2 = kernel.estimate_rate(
            self.code, self.h, *self._c, self._started, self._s1, self._s2, y
        )
        return rate


class DifferenceRate(_RateEstimator):
    """(y_k - y_{k-1}) / h, 0 at the first sample."""

    code = kernel.RATE_CODES["difference"]


class FilteredRate(_RateEstimator):
    """The backward difference through a first-order low-pass of bandwidth ``bandwidth`` [rad/s]."""

    code = kernel.RATE_CODES["filtered"]

    def __init__(self, h: float, bandwidth: float):
        super().__init__(h, math.exp(-bandwidth * h))


class LevantRate(_RateEstimator):
    """Levant's first-order robust exact differentiator, explicit Euler at the sample time (module docstring)."""

    code = kernel.RATE_CODES["levant"]

    def __init__(self, h: float, lipschitz: float):
        super().__init__(h, LEVANT_LAMBDA1 * math.sqrt(lipschitz), LEVANT_LAMBDA0 * lipschitz)


class KalmanRate(_RateEstimator):
    """The steady-state Kalman filter of the axis driven by the commanded acceleration, with a random-walk
    disturbance (module docstring): its gain from the measurement variance ``r`` [rad^2], the acceleration
    noise ``sigma_a`` [rad/s^2] and the disturbance's drift ``sigma_d`` [rad/s^2/sqrt(s)]."""

    code = kernel.RATE_CODES["kalman"]

    def __init__(self, h: float, r: float, sigma_a: float, sigma_d: float):
        super().__init__(h, *kalman_gain(h, r, sigma_a, sigma_d))


class ExtendedStateObserver(_RateEstimator):
    """The linear extended state observer of bandwidth ``bandwidth`` [rad/s] (module docstring)."""

    code = kernel.RATE_CODES["eso"]

    def __init__(self, h: float, bandwidth: float):
        super().__init__(h, *eso_gains(h, bandwidth))


def observer_model(h: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Gamma): an axis as z1' = z2, z2' = z3 + v, z3' = 0, held over a sample (kernels.conditions.predict)."""
    return np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]]), np.array([0.5 * h * h, h, 0.0])


def eso_gains(h: float, bandwidth: float) -> tuple[float, float, float]:
    """The extended state observer's gains L that put the three poles of its error dynamics Phi (I - L C)
    at p = exp(-bandwidth h) (module docstring: with q = 1 - p, L = (3q - 3q^2 + q^3, (3q^2 - 1.5 q^3)/h,
    q^3/h^2))."""
    q = -math.expm1(-bandwidth * h)
    return 3.0 * q - 3.0 * q * q + q**3, (3.0 * q * q - 1.5 * q**3) / h, q**3 / (h * h)


def kalman_gain(h: float, r: float, sigma_a: float, sigma_d: float) -> tuple[float, float, float]:
    """The steady-state Kalman gain (angle, rate, disturbance) of the sampled axis x_{n+1} = Phi x_n +
    Gamma (v_n + w_n) + (0, 0, e_n): w white of standard deviation ``sigma_a``, e the disturbance's
    random walk of variance sigma_d^2 h per sample, y_n = x1_n + noise of variance ``r``:
    L = P C^T / (C P C^T + r), P the filter Riccati equation's stabilising solution, by the doubling
    algorithm (module docstring; a few tens of iterations, each doubling the horizon)."""
    r = max(r, 1e-18)  # a perfect sensor: the filter trusts the angle (L1 -> 1)
    phi, gamma = observer_model(h)
    Q = sigma_a**2 * np.outer(gamma, gamma)
    Q[2, 2] += sigma_d**2 * h
    G = np.zeros((3, 3))
    G[0, 0] = 1.0 / r
    A, H = phi.T.copy(), Q
    eye = np.eye(3)
    for _ in range(200):
        W = np.linalg.solve(eye + G @ H, np.hstack([A, G]))  # (I + G H)^-1 [A, G]
        A, G, H_next = A @ W[:, :3], G + A @ W[:, 3:] @ A.T, H + A.T @ H @ W[:, :3]
        done = np.allclose(H_next, H, rtol=1e-14, atol=0.0)
        H = H_next
        if done:
            break
    P = H  # the prior covariance
    return tuple(float(P[i, 0] / (P[0, 0] + r)) for i in range(3))


def rate_estimator(config: SensorsConfig, h: float, axis: str = "yaw"):
    """A fresh estimator of the kind ``config.rate`` names on ``axis`` (None for the plant's exact rate)."""
    kind = config.rate
    if kind == "exact":
        return None
    if kind == "difference":
        return DifferenceRate(h)
    if kind == "filtered":
        return FilteredRate(h, config.rate_bandwidth)
    if kind == "levant":
        return LevantRate(h, config.levant_L)
    if kind == "kalman":
        c = config
        return KalmanRate(h, measurement_variance(c, axis), c.kalman_acceleration_noise, c.kalman_disturbance_drift)
    if kind == "eso":
        return ExtendedStateObserver(h, config.eso_bandwidth)
    raise ValueError(f"unknown rate estimator {kind!r}")


def measurement_variance(config: SensorsConfig, axis: str) -> float:
    """The variance [rad^2] of an axis's measured angle: ``kalman_measurement_noise``^2 where set, else the
    noise's sigma^2 plus the encoder count's quantisation q^2/12 (q = 2 pi / N; uniform rounding error)."""
    if config.kalman_measurement_noise:
        return config.kalman_measurement_noise**2
    counts = getattr(config, f"encoder_counts_{axis}")
    q = 2.0 * math.pi / counts if counts else 0.0
    return getattr(config, f"noise_{axis}") ** 2 + q * q / 12.0


class Sensors:
    """What the controller gets at each sample: measured angles and the rates it uses (module docstring).

    ``row`` is kernels.conditions.SENSORS's row of constants and ``noise`` the drawn streams (None where off):
    ``measure`` is kernels.conditions.measure on them, the estimators' states carried between samples."""

    def __init__(self, config: SensorsConfig, start_yaw: float, start_pitch: float, h: float, n_samples: int):
        c = config
        self.encoders = tuple(
            Encoder(n, start) if n else None
            for n, start in ((c.encoder_counts_yaw, start_yaw), (c.encoder_counts_pitch, start_pitch))
        )
        noise_yaw, noise_pitch, _, _ = streams(c.seed)
        # drawn up front, one per sample: the stream's values do not depend on the run's length
        self.noise = tuple(
            (sigma * gen.standard_normal(n_samples)).tolist() if sigma else None
            for sigma, gen in ((c.noise_yaw, noise_yaw), (c.noise_pitch, noise_pitch))
        )
        self.rates = (rate_estimator(c, h, "yaw"), rate_estimator(c, h, "pitch"))
        values = {"rate": float(kernel.RATE_CODES[c.rate]), "noise_yaw": float(self.noise[0] is not None),
                  "noise_pitch": float(self.noise[1] is not None), "start_yaw": start_yaw,
                  "start_pitch": start_pitch}  # fmt: skip
        for axis, e in zip(("yaw", "pitch"), self.encoders):
            if e is not None:
                values[f"enc_{axis}"] = e.resolution
        if self.rates[0] is not None:
            values["rate_h"], values["rate_c1"], values["rate_c2"], values["rate_c3"] = self.rates[0].constants
            _, values["rate_pitch_c1"], values["rate_pitch_c2"], values["rate_pitch_c3"] = self.rates[1].constants
        self.row = tuple(float(values.get(name, 0.0)) for name in kernel.SENSORS)
        # the yaw and pitch rate estimators' (started, s1, s2); an observer's (z1, z2, z3) from the start pose
        self.states = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        zeros = [0.0] * n_samples  # read where an axis has no noise (the row says it is off)
        self._streams = tuple(n if n is not None else zeros for n in self.noise)

    def measure(self, k: int, yaw: float, pitch: float, yaw_rate: float, pitch_rate: float):
        """(yaw, pitch, yaw rate, pitch rate) as the controller gets them at sample k."""
        noise_yaw, noise_pitch = self._streams
        y, p, ry, rp, ys, ps = kernel.measure(
            self.row, noise_yaw[k], noise_pitch[k], *self.states, yaw, pitch, yaw_rate, pitch_rate
        )
        self.states = (ys, ps)
        return y, p, ry, rp

    def advance(self, v_yaw: float, v_pitch: float) -> None:
        """After the controller's outputs of this sample: an observer predicts the next sample's estimate."""
        self.states = kernel.advance(self.row, *self.states, v_yaw, v_pitch)

    @property
    def disturbances(self) -> tuple[float, float]:
        """The lumped disturbance accelerations (yaw, pitch) an extended state observer estimates (else 0)."""
        return tuple(kernel.disturbance_estimate(self.row, s) for s in self.states)


class MotorInputs:
    """The stage between the controller's voltages and the motors (``plant.dac_bits``,
    ``plant.motor_dead_zone``): each voltage through the DAC (the nearest of its 2^bits levels, -limit to
    limit - step in steps of 2 limit / 2^bits) and the motor's dead zone (kernels.conditions.motor_input).
    Hardware: it acts on given inputs too."""

    def __init__(self, bits: int, dead_zone: float, tail_limit: float, main_limit: float):
        steps = (2.0 * tail_limit / 2**bits, 2.0 * main_limit / 2**bits) if bits else (0.0, 0.0)
        self.row = (*steps, tail_limit, main_limit, dead_zone)  # kernels.conditions.motor_inputs's M

    def __call__(self, u_tail: float, u_main: float) -> tuple[float, float]:
        return kernel.motor_inputs(self.row, u_tail, u_main)


class Delay:
    """The command of step k applied from step k + d: a delay line primed with d zero commands."""

    def __init__(self, samples: int):
        self.line = [0.0] * (2 * samples)  # kernels.conditions.delayed's line and head
        self.head = 0

    def __call__(self, u_tail: float, u_main: float) -> tuple[float, float]:
        u_tail, u_main, self.head = kernel.delayed(self.line, self.head, u_tail, u_main)
        return u_tail, u_main


class AxisDisturbance:
    """The moment on one axis at successive control steps (module docstring)."""

    def __init__(self, config: AxisDisturbanceConfig, h: float, n_steps: int, generator: np.random.Generator):
        c = config
        self.config, self.h = c, h
        self.omega = 2.0 * math.pi * c.sine_frequency
        self.noise = np.zeros(n_steps)  # the band-limited noise per step (zeros without it)
        if c.noise_std:
            a = math.exp(-2.0 * math.pi * c.noise_bandwidth * h)
            kernel.lowpass_noise(a, (c.noise_std * generator.standard_normal(n_steps)).tolist(), self.noise)
        self._noise = self.noise.tolist()

    def __call__(self, k: int) -> float:
        c = self.config
        return kernel.axis_moment(c.step_value, c.step_time, c.sine_amplitude, self.omega, k * self.h, self._noise[k])


class Disturbance:
    """(yaw moment, pitch moment) [N*m] at control step k."""

    def __init__(self, config: DisturbanceConfig, seed: int, h: float, n_steps: int):
        _, _, gen_yaw, gen_pitch = streams(seed)
        n = max(n_steps, 1)
        self.yaw = AxisDisturbance(config.yaw, h, n, gen_yaw)
        self.pitch = AxisDisturbance(config.pitch, h, n, gen_pitch)

    def __call__(self, k: int) -> tuple[float, float]:
        return self.yaw(k), self.pitch(k)
