"""The sliding-mode self-tuning PID of the paper, in discrete time.

Source: the paper (Proc. International Symposium of Mechanism and Machine
Science, Baku, 2017; README "Reference"), eqs. (5)-(26), with the signs
re-derived in docs/controller.md. Per axis, with e1 = xd1 - x1, e2 = xd2 - x2, E = int e1:

    s     = e2 + 2*lam*e1 + lam^2*E                                  eq. (7)
    u     = u_PID + u_R                                              eq. (9)
    u_PID = kp^*e1 + kd^*e2 + ki^*E                                  eq. (10)
    u_R   = xd2' + 2*lam*e2 + lam^2*e1 + (k + rho + Lm)*sgn(s)       eqs. (17), (18), (20), (26)
    kp^'  = +gamma_p*s*e1,  kd^' = +gamma_d*s*e2,  ki^' = +gamma_i*s*E

The adaptation sign is the one that makes V = s^2/2 + sum (k^ - k)^2/(2*gamma)
non-increasing; the scan's eq. (15) prints a minus, kept selectable as
``update_sign = "printed"`` so that its failure can be shown (tests, docs).

Discretisation at the control period dt (zero-order hold on u): at sample n the
controller measures x, forms e1, e2 and s with the integrals E_n, computes u_n
with the gains k^_n, and then (``update``) advances every integral and gain by
one forward-Euler step with the sample-n values. The output u is an angular
acceleration (rad/s^2); turning it into plant inputs is the actuation step's job
(:mod:`smpid_mujoco.control.actuation`). This module never imports mujoco or rerun.

Options (all off by default, so the default is the paper's law):

- ``boundary_layer`` phi > 0: sgn(s) -> sat(s/phi) (Slotine & Li 1991, 7.2).
- ``dead_zone`` > 0: no s*e adaptation while |s| < dead_zone.
- ``sigma`` > 0: sigma-modification, k^' = gamma*(s*e - sigma*(k^ - k^0)).
- ``projection``: keep each estimate in its known interval (Assumption 2),
  which the paper's reaching condition, eq. (30), silently requires.
- ``conditional_integration``: freeze E and the gains while the actuator saturates.
- ``adaptation = false``: gains fixed at kp0, kd0, ki0 (the fixed-gains baseline).
- ``lm_mode = "eq23"``: the time-varying bound
  Lm = |kp|max*|xd1| + |kd|max*|xd2| + |ki|max*|int xd1| of eq. (23) from the
  known intervals, instead of the paper's constant Lm.

The baselines of :func:`make_axis_controller` (fixed gains, classic sliding mode,
boundary layer, a conventional pole-placement :class:`PID`) share this interface.
"""

from __future__ import annotations

from dataclasses import fields, replace

from ..kernels import law
from ..schema import CONTROLLERS, AxisControllerConfig
from .interface import LAW_SIGNALS, Controller

__all__ = ["CONTROLLERS", "PID", "AxisControllerConfig", "SlidingModePID", "make_axis_controller"]


def law_row(config: AxisControllerConfig, dt: float) -> tuple[float, ...]:
    """One axis's row of the law's constants and initial state, in kernels.law.LAW order: the one place
    where the configuration becomes the numbers the law computes with (the serial controller and every
    batch lane read this row)."""
    c = config
    (plo, phi_hi), (dlo, dhi), (ilo, ihi) = c.kp_range, c.kd_range, c.ki_range
    mp, md, mi = (max(abs(lo), abs(hi)) for lo, hi in (c.kp_range, c.kd_range, c.ki_range))
    values = dict(
        lam=c.lam, lam2=c.lam * c.lam, k_sum=c.k + c.rho, phi=c.boundary_layer, eq23=c.lm_mode == "eq23",
        mp=mp, md=md, mi=mi, dt=dt, adapt=c.adaptation, sign=1.0 if c.update_sign == "lyapunov" else -1.0,
        dz=c.dead_zone, sigma=c.sigma, gp=c.gamma_p, gd=c.gamma_d, gi=c.gamma_i, kp0=c.kp0, kd0=c.kd0,
        ki0=c.ki0, proj=c.projection, plo=plo, phi_hi=phi_hi, dlo=dlo, dhi=dhi, ilo=ilo, ihi=ihi,
        freeze=c.conditional_integration, dff=c.disturbance_feedforward, kp=c.kp0, kd=c.kd0, ki=c.ki0, E=0.0,
        ri=0.0, lm=c.lm,
    )  # fmt: skip
    return tuple(float(values[name]) for name in law.LAW)


def pid_row(config: AxisControllerConfig, dt: float) -> tuple[float, ...]:
    """The conventional PID baseline as the law's row (:class:`PID`): lam = k = rho = Lm = 0, no
    adaptation, so u = kp e1 + kd e2 + ki E + xd1'' exactly; gains by pole placement, conditional
    integration as its anti-windup."""
    w = config.pid_bandwidth
    values = dict.fromkeys(law.LAW, 0.0)
    values.update(dt=dt, freeze=config.conditional_integration, dff=config.disturbance_feedforward, kp=3.0 * w * w,
                  kd=3.0 * w - config.pid_plant_damping, ki=w**3)  # fmt: skip
    return tuple(float(values[name]) for name in law.LAW)


class SlidingModePID:
    """One axis of the self-tuning sliding-mode PID: its row of constants (:func:`law_row`) and its state,
    around the law of kernels/law.py (module docstring)."""

    __slots__ = ("config", "dt", "row", "kp", "kd", "ki", "E", "ref_integral", "lm", "e1", "e2", "s", "xd1")

    def __init__(self, config: AxisControllerConfig, dt: float, row: tuple[float, ...] | None = None):
        self.config = config
        self.dt = dt
        self.row = law_row(config, dt) if row is None else row
        self.reset()

    def reset(self) -> None:
        r = self.row
        self.kp, self.kd, self.ki = r[law.KP], r[law.KD], r[law.KI]
        self.E = self.ref_integral = 0.0
        self.lm = r[law.LM]
        self.e1 = self.e2 = self.s = self.xd1 = 0.0

    def output(self, xd1: float, xd2: float, xd2_dot: float, x1: float, x2: float, d: float = 0.0) -> float:
        """u at this sample [rad/s^2], from the reference (xd1, xd1', xd1''), x and the estimated
        disturbance d (read with disturbance_feedforward; kernels.law.output)."""
        u, self.e1, self.e2, self.s, self.lm = law.output(
            self.row, self.kp, self.kd, self.ki, self.E, self.ref_integral, self.lm, xd1, xd2, xd2_dot, x1, x2, d
        )
        self.xd1 = xd1
        return u

    def update(self, saturated: bool = False) -> None:
        """Advance E, the reference integral and the gains by one sample (kernels.law.update)."""
        self.kp, self.kd, self.ki, self.E, self.ref_integral = law.update(
            self.row, self.kp, self.kd, self.ki, self.E, self.ref_integral, self.e1, self.e2, self.s, self.xd1,
            saturated,
        )  # fmt: skip


class PID:
    """The conventional PID baseline on the same errors: u = kp*e1 + kd*e2 + ki*E + xd1''.

    Tuned by pole placement for the damped double integrator x'' = -a x' + u: the closed
    loop s^3 + (kd + a) s^2 + kp s + ki = (s + w)^3 gives kp = 3 w^2, kd = 3 w - a,
    ki = w^3, with w = ``pid_bandwidth`` and a = ``pid_plant_damping`` (0: the paper's
    unit-gain plant; B1/I for a TRMS axis). ``conditional_integration`` is its anti-windup.
    It is the law of kernels/law.py with the row of :func:`pid_row`; the same attributes as
    :class:`SlidingModePID` (s and Lm, which it has not, read NaN).
    """

    __slots__ = ("config", "dt", "row", "kp", "kd", "ki", "E", "ref_integral", "e1", "e2", "xd1", "_s")
    s = lm = float("nan")

    def __init__(self, config: AxisControllerConfig, dt: float):
        self.config, self.dt = config, dt
        self.row = pid_row(config, dt)
        r = self.row
        self.kp, self.kd, self.ki = r[law.KP], r[law.KD], r[law.KI]
        self.reset()

    def reset(self) -> None:
        self.E = self.ref_integral = self.e1 = self.e2 = self.xd1 = self._s = 0.0

    def output(self, xd1: float, xd2: float, xd2_dot: float, x1: float, x2: float, d: float = 0.0) -> float:
        u, self.e1, self.e2, self._s, _ = law.output(
            self.row, self.kp, self.kd, self.ki, self.E, self.ref_integral, 0.0, xd1, xd2, xd2_dot, x1, x2, d
        )
        self.xd1 = xd1
        return u

    def update(self, saturated: bool = False) -> None:
        self.kp, self.kd, self.ki, self.E, self.ref_integral = law.update(
            self.row, self.kp, self.kd, self.ki, self.E, self.ref_integral, self.e1, self.e2, self._s, self.xd1,
            saturated,
        )  # fmt: skip


DEFAULT_BOUNDARY_LAYER = 0.1  # rad/s, for the boundary-layer baseline when none is set


def make_axis_controller(kind: str, config: AxisControllerConfig, dt: float):
    """One axis's controller: the paper's law, or one of the baselines built from the same settings.

    - ``smpid``: the paper's law with every option as configured;
    - ``fixed-gains``: the same law with adaptation off (gains stay at kp0, kd0, ki0);
    - ``smc``: classic sliding mode, the law without its PID part (no u_PID, nothing adapts);
    - ``boundary-layer``: the law with sat(s/phi) for sgn(s) and no adaptation inside the layer
      (phi = the configured boundary_layer, else 0.1 rad/s);
    - ``pid``: a conventional PID tuned by pole placement (:class:`PID`).
    """
    if kind == "smpid":
        return SlidingModePID(config, dt)
    if kind == "fixed-gains":
        return SlidingModePID(replace(config, adaptation=False), dt)
    if kind == "smc":
        return SlidingModePID(replace(config, kp0=0.0, kd0=0.0, ki0=0.0, adaptation=False, projection=False), dt)
    if kind == "boundary-layer":
        phi = config.boundary_layer or DEFAULT_BOUNDARY_LAYER
        return SlidingModePID(replace(config, boundary_layer=phi, dead_zone=max(config.dead_zone, phi)), dt)
    if kind == "pid":
        return PID(config, dt)
    raise ValueError(f"controller must be one of {CONTROLLERS}, not {kind!r}")


# ---- the family as controllers of the interface (smpid_mujoco.registry's built-ins) ----

_AXIS = tuple(f.name for f in fields(AxisControllerConfig))
_PID_ONLY = ("pid_bandwidth", "pid_plant_damping")
_ADAPTING = ("gamma_p", "gamma_d", "gamma_i", "update_sign", "dead_zone", "sigma", "projection", "adaptation")


def _both(names) -> tuple[str, ...]:
    names = tuple(names)
    return tuple(f"{axis}.{n}" for axis in ("yaw", "pitch") for n in names)


def _tuning(bounds: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """The same bounds on both axes' fields (the bench's tuning space, Controller.tuning)."""
    return {f"controller.{axis}.{n}": b for axis in ("yaw", "pitch") for n, b in bounds.items()}


# the sliding-mode family's tuning space: the surface's slope, the switching gain and the boundary layer on
# each axis — the same fields for every member, so that two members' difference is their one change
_SURFACE = _tuning({"lam": (0.1, 10.0), "k": (0.01, 5.0), "boundary_layer": (0.01, 2.0)})


class _LawOnBothAxes(Controller):
    """One axis controller of :func:`make_axis_controller` per axis (yaw: the tail motor, pitch: the main),
    each from its axis table ([controller.yaw], [controller.pitch]); its traces are the law's columns."""

    variant = "smpid"
    signals = LAW_SIGNALS
    tuning = _SURFACE

    def __init__(self, options, context):
        super().__init__(options, context)
        c, dt = context.controller, context.dt
        self.yaw = make_axis_controller(self.variant, c.yaw, dt)
        self.pitch = make_axis_controller(self.variant, c.pitch, dt)

    def reset(self) -> None:
        self.yaw.reset()
        self.pitch.reset()

    def output(self, t, y, r, d):
        return (self.yaw.output(r[0], r[1], r[2], y[0], y[2], d[0]),
                self.pitch.output(r[3], r[4], r[5], y[1], y[3], d[1]))  # fmt: skip

    def update(self, saturated_tail, saturated_main):
        self.yaw.update(saturated_tail)
        self.pitch.update(saturated_main)

    def traces(self):
        cy, cp = self.yaw, self.pitch
        return (cy.s, cp.s, cy.kp, cy.kd, cy.ki, cp.kp, cp.kd, cp.ki, cy.E, cp.E, cy.lm, cp.lm)  # LAW_SIGNALS


class SMPID(_LawOnBothAxes):
    """The paper's sliding-mode self-tuning PID with every option as configured (module docstring)."""

    reads = _both(n for n in _AXIS if n not in _PID_ONLY)


class FixedGains(_LawOnBothAxes):
    """The law with adaptation off: the gains stay at kp0, kd0, ki0."""

    variant = "fixed-gains"
    reads = _both(n for n in _AXIS if n not in _PID_ONLY + _ADAPTING)


class ClassicSMC(_LawOnBothAxes):
    """Classic sliding mode: the law without its PID part (no u_PID, nothing adapts)."""

    variant = "smc"
    reads = _both(n for n in _AXIS if n not in _PID_ONLY + _ADAPTING + ("kp0", "kd0", "ki0"))


class BoundaryLayer(_LawOnBothAxes):
    """The law with sat(s/phi) for sgn(s), no adaptation inside the layer."""

    variant = "boundary-layer"
    reads = SMPID.reads


class PoleplacementPID(_LawOnBothAxes):
    """The conventional PID baseline tuned by pole placement (:class:`PID`)."""

    variant = "pid"
    reads = _both(_PID_ONLY + ("conditional_integration", "disturbance_feedforward"))
    tuning = _tuning({"pid_bandwidth": (0.1, 10.0), "pid_plant_damping": (0.0, 10.0)})
