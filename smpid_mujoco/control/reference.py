"""Set-point references per axis, with an optional C^2 prefilter.

The controller needs xd1, xd1' and xd1'' (paper eqs. 5-6 and 18). A raw
set-point (a constant, then steps at given times) has xd1' = xd1'' = 0 and makes
s jump by 2*lam*delta at each step (docs/controller.md). The prefilter
is the critically damped third-order low-pass w^3/(s + w)^3, a chain of three
first-order lags x1' = w(r - x1), x2' = w(x1 - x2), x3' = w(x2 - x3) with
xd1 = x3. Its output is C^2 for a step input, and its first two derivatives
are exact functions of the chain's state:

    xd1' = w (x2 - x3),    xd1'' = w^2 (x1 - 2 x2 + x3).

It is propagated exactly for the zero-order-held r: with A = w(N - I), N the
lower shift, exp(A h) = e^{-wh} (I + wh N + (wh)^2 N^2 / 2), and the chain's
deviation from the equilibrium (r, r, r) decays by that matrix each sample.
It starts at rest at the axis's initial angle.

Waveforms (``waveform``), with offset c, amplitude A, period P, w0 = 2 pi / P:

- ``setpoints``: the set-point, then its steps (above);
- ``sine``: c + A sin(w0 t), derivatives A w0 cos(w0 t) and -A w0^2 sin(w0 t);
- ``square``: c + A for the first half of each period, c - A for the second; derivatives 0;
- ``triangle``: c + A (2/pi) asin(sin(w0 t)) — from c up to c + A at P/4, down to c - A at 3P/4;
  derivative +-4A/P, second derivative 0 (its corners are left to the prefilter);
- ``csv``: the axis's column of a CSV t,yaw,pitch, held from each row's t to the next (the first value
  before it); derivatives 0.

With a prefilter the waveform, sampled at the control instants and held between them, is the prefilter's
input, and the derivatives are the prefilter's; without one they are the waveform's own (0 across a
jump: never a numerical derivative of a step).
"""

from __future__ import annotations

import math
from bisect import bisect_right

from ..kernels import reference as kernel
from ..schema import AxisReferenceConfig


def _csv_column(path: str, axis: str, where: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    from ..inputs import read_columns

    c = read_columns(path, ("t", "yaw", "pitch"), f"{where}.file")
    return c["t"], c[axis]


class AxisReference:
    """Generates (xd1, xd1', xd1'') at successive samples t_n = n*dt."""

    __slots__ = (
        "_h",
        "_config",
        "_times",
        "_values",
        "_w",
        "_a",
        "_b",
        "_c",
        "_x1",
        "_x2",
        "_x3",
        "_constant",
        "_omega",
        "_code",
    )

    def __init__(self, config: AxisReferenceConfig, initial_angle: float, dt: float, axis: str = "yaw"):
        self._config = config
        self._h = dt
        if config.waveform == "csv":
            self._times, self._values = _csv_column(config.file, axis, f"reference.{axis}")
            self._times = self._times[1:]  # bisect over the change times: value i holds from row i on
        else:
            self._times = tuple(t for t, _ in config.steps)
            self._values = (config.setpoint, *(v for _, v in config.steps))
        self._omega = 2.0 * math.pi / config.period
        self._code = kernel.WAVEFORMS[config.waveform]
        w = config.prefilter
        self._w = w
        wh = w * dt
        decay = math.exp(-wh)
        self._a, self._b, self._c = decay, decay * wh, decay * wh * wh / 2.0
        self._x1 = self._x2 = self._x3 = initial_angle
        # the common case, a set-point held from t = 0 without prefilter, costs one test per sample
        limited = config.max_rate or config.max_accel
        constant = config.waveform == "setpoints" and not self._times and w == 0.0 and not limited
        self._constant = (config.setpoint, 0.0, 0.0) if constant else None

    @property
    def constant(self) -> tuple[float, float, float] | None:
        """(xd1, 0, 0) when the reference is a set-point held from t = 0 without prefilter, else None."""
        return self._constant

    @property
    def kernel_row(self) -> tuple[float, ...]:
        """kernels.reference.sample's constants and the prefilter's state now, in batch_kernel.REF order:
        (waveform code, or -1 for a constant reference, offset, amplitude, period, omega, w, a, b, c, x3, the rate
        and acceleration limits, the sample time)."""
        c = self._config
        code = -1.0 if self._constant is not None else float(self._code)
        return (code, c.offset, c.amplitude, c.period, self._omega, self._w, self._a, self._b, self._c, self._x3,
                c.max_rate, c.max_accel, self._h)  # fmt: skip

    @property
    def prefilter(self) -> tuple[float, float, float]:
        """The prefilter's state (x1, x2, x3) now."""
        return self._x1, self._x2, self._x3

    @property
    def held(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(times, values): values[i] is held from times[i - 1] on (set-points and csv; kernels.reference.held)."""
        return self._times, self._values

    def setpoint(self, t: float) -> float:
        """The raw (unfiltered) reference at time t."""
        return self.raw(t)[0]

    def raw(self, t: float) -> tuple[float, float, float]:
        """The waveform and its own first two derivatives at time t (module docstring)."""
        c = self._config
        if self._code == 0:
            return self._values[bisect_right(self._times, t)], 0.0, 0.0
        return kernel.waveform(self._code, c.offset, c.amplitude, c.period, self._omega, t)

    def __call__(self, t: float) -> tuple[float, float, float]:
        """Reference at sample time t; then propagates the prefilter to t + dt."""
        if self._constant is not None:
            return self._constant
        c = self._config
        if c.max_rate or c.max_accel:  # the rate- and acceleration-limited move (kernels.reference.limited)
            *out, self._x1, self._x2 = kernel.limited(
                c.max_rate, c.max_accel, self._h, self.raw(t)[0], self._x1, self._x2
            )
            return tuple(out)
        w = self._w
        if w == 0.0:
            return self.raw(t)
        *out, self._x1, self._x2, self._x3 = kernel.prefiltered(
            w, self._a, self._b, self._c, self.raw(t)[0], self._x1, self._x2, self._x3
        )
        return tuple(out)
