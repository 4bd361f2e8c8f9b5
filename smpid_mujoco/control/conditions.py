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

    def __init__(self, h: float, c1: float = 0.0, c2: float = 0.0):
        self.h, self._c1, self._c2 = h, c1, c2
        self._started = self._s1 = self._s2 = 0.0

    @property
    def constants(self) -> tuple[float, float, float]:
        """(h, c1, c2) as kernels.conditions.estimate_rate takes them."""
        return self.h, self._c1, self._c2

    @property
    def state(self) -> tuple[float, float, float]:
        """(started, s1, s2) as kernels.conditions.estimate_rate takes them."""
        return self._started, self._s1, self._s2

    def __call__(self, y: float) -> float:
        rate, self._started, self._s1, self._s2 = kernel.estimate_rate(
            self.code, self.h, self._c1, self._c2, self._started, self._s1, self._s2, y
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


def rate_estimator(config: SensorsConfig, h: float):
    """A fresh estimator of the kind ``config.rate`` names (None for the plant's exact rate)."""
    kind = config.rate
    if kind == "exact":
        return None
    if kind == "difference":
        return DifferenceRate(h)
    if kind == "filtered":
        return FilteredRate(h, config.rate_bandwidth)
    if kind == "levant":
        return LevantRate(h, config.levant_L)
    raise ValueError(f"unknown rate estimator {kind!r}")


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
        self.rates = (rate_estimator(c, h), rate_estimator(c, h))
        estimator = self.rates[0]
        values = {"rate": float(kernel.RATE_CODES[c.rate]), "noise_yaw": float(self.noise[0] is not None),
                  "noise_pitch": float(self.noise[1] is not None)}  # fmt: skip
        for axis, e in zip(("yaw", "pitch"), self.encoders):
            if e is not None:
                values[f"enc_{axis}"], values[f"start_{axis}"] = e.resolution, e.start
        if estimator is not None:
            values["rate_h"], values["rate_c1"], values["rate_c2"] = estimator.constants
        self.row = tuple(float(values.get(name, 0.0)) for name in kernel.SENSORS)
        self.states = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # the yaw and pitch rate estimators' (started, s1, s2)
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
