"""The rigid-body TRMS: Euler-Lagrange equations of exactly the mass distribution MuJoCo compiles.

Derivation in docs/comparison.md. Generalised coordinates q = (phi, psi), yaw and
pitch. With a the pitch axis and c the beam's centre of mass (both in the beam
frame), I_O the beam's inertia about the pivot, J0 the yaw link's inertia about
the yaw axis, and z_b(psi) = R(psi)^T z the yaw axis seen from the pitched beam:

    M11(psi) = J0 + z_b^T I_O z_b,   M12(psi) = z_b^T I_O a,   M22 = a^T I_O a
    dz_b/dpsi = -a x z_b,  M11' = 2 z_b^T I_O (dz_b/dpsi),  M12' = (dz_b/dpsi)^T I_O a

    M11 phi'' + M12 psi'' = Q_phi - M11' psi' phi' - M12' psi'^2          (Coriolis)
    M12 phi'' + M22 psi'' = Q_psi + 1/2 M11' phi'^2                       (centrifugal)

    Q_psi = -m g z.(a x R(psi) c) + sum_i ((r_i x n_i).a) F_i - B1 psi' - B2 sgn psi' - Kgy M1 phi' cos psi
    Q_phi = sum_i ((r_i x n_i).z_b) F_i - B1 phi' - B2 sgn phi' - MR

with thrusts F_i = M_i / l_i along the rotor axes n_i at the sites r_i. Every
constant (J0, I_O, m, c, a, r_i, n_i) is read from the compiled MuJoCo model,
never retyped. The rotor curves, motor lags, cross-reaction and gyroscopic
term are the standard model's, shared with :class:`AnalyticPlant`.

Each rigid-body term can be switched off (``RigidTerms``); with all of them off
the equations are the standard model's, term for term.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from ..kernels import bounds
from ..model import compile_model
from ..params import TRMSParams
from ..schema import RigidTerms
from .analytic import AnalyticPlant
from .base import rk4_step


@dataclass(frozen=True)
class RigidConstants:
    """What the rigid-body equations need, read from a compiled MuJoCo model."""

    J0: float  # yaw link's inertia about the yaw axis
    I_O: np.ndarray  # beam's inertia about the pivot, beam frame
    mass: float
    com: np.ndarray  # beam's centre of mass, beam frame
    pitch_axis: np.ndarray  # a, beam frame
    yaw_axis: np.ndarray  # z, yaw-link frame (= beam frame at psi = 0)
    main_arm: np.ndarray  # r x n of the main thrust, beam frame
    tail_arm: np.ndarray
    gravity: float

    @classmethod
    def from_model(cls, m: mujoco.MjModel) -> RigidConstants:
        yaw_link, beam = m.body("yaw_link"), m.body("beam")
        yaw, pitch = m.joint("yaw"), m.joint("pitch")
        if np.any(beam.pos != 0.0) or np.any(beam.quat != [1, 0, 0, 0]) or np.any(pitch.pos != 0.0):
            raise ValueError("the rigid-body plant assumes the beam's frame at the pivot")

        def inertia_about_origin(body) -> np.ndarray:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, body.iquat)
            rot = rot.reshape(3, 3)
            c = body.ipos
            return rot @ np.diag(body.inertia) @ rot.T + body.mass[0] * (c @ c * np.eye(3) - np.outer(c, c))

        z = yaw.axis / np.linalg.norm(yaw.axis)

        def arm(site: str) -> np.ndarray:
            s = m.site(site)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, s.quat)
            return np.cross(s.pos, rot.reshape(3, 3)[:, 2])

        return cls(
            J0=float(z @ inertia_about_origin(yaw_link) @ z),
            I_O=inertia_about_origin(beam),
            mass=float(beam.mass[0]),
            com=beam.ipos.copy(),
            pitch_axis=pitch.axis / np.linalg.norm(pitch.axis),
            yaw_axis=z,
            main_arm=arm("main_rotor"),
            tail_arm=arm("tail_rotor"),
            gravity=-float(m.opt.gravity[2]),
        )


class RigidBodyPlant(AnalyticPlant):
    """Euler-Lagrange TRMS (module docstring), RK4 at ``physics_step``, same actuation modes as the standard model."""

    name = "rigid"

    def __init__(
        self,
        params: TRMSParams,
        actuation: str,
        physics_step: float,
        friction: str = "sign",
        friction_velocity: float = 1e-3,
        terms: RigidTerms | None = None,
    ):
        super().__init__(params, actuation, physics_step, friction=friction, friction_velocity=friction_velocity)
        self.terms = terms if terms is not None else RigidTerms()
        # the mass distribution does not depend on the actuators: compile the torque model
        self.constants = k = RigidConstants.from_model(compile_model(params))
        a, z, I = k.pitch_axis, k.yaw_axis, k.I_O
        # Rodrigues: z_b(psi) = R(psi)^T z = cos(psi) e0 + sin(psi) e1 + e2, so every psi-dependent
        # quantity is a trigonometric polynomial whose coefficients are computed once, here.
        e = (z - (a @ z) * a, -np.cross(a, z), (a @ z) * a)
        A = [[float(ei @ I @ ej) for ej in e] for ei in e]
        B = [float(ei @ I @ a) for ei in e]
        self._m11 = (k.J0, A[0][0], A[1][1], A[2][2], A[0][1], A[0][2], A[1][2])
        self._m12 = tuple(B)
        self._M22 = float(a @ I @ a)
        self._yaw_lever = tuple(tuple(float(arm @ ei) for ei in e) for arm in (k.main_arm, k.tail_arm))
        self._pitch_lever = (float(k.main_arm @ a), float(k.tail_arm @ a))
        v = k.mass * k.gravity * k.com  # weight times the centre of mass, beam frame
        axv = np.cross(a, v)
        self._grav = (float(z @ axv), float(z @ np.cross(a, axv)))  # z.(a x R(psi) v) = c*g0 + s*g1
        self._inv_lm, self._inv_lt = 1.0 / params.l_m, 1.0 / params.l_t
        self._level = self.geometry(0.0)

    def geometry(self, psi: float) -> tuple[float, float, float, float, float, float]:
        """M11, M12, dM11/dpsi, dM12/dpsi and the yaw levers of the main and tail thrusts at pitch psi."""
        c, s = math.cos(psi), math.sin(psi)
        j0, a00, a11, a22, a01, a02, a12 = self._m11
        m11 = j0 + c * c * a00 + s * s * a11 + a22 + 2.0 * (c * s * a01 + c * a02 + s * a12)
        dm11 = 2.0 * ((c * c - s * s) * a01 + c * s * (a11 - a00) - s * a02 + c * a12)
        b0, b1, b2 = self._m12
        (p0, p1, p2), (t0, t1, t2) = self._yaw_lever
        return (m11, c * b0 + s * b1 + b2, dm11, -s * b0 + c * b1, c * p0 + s * p1 + p2, c * t0 + s * t1 + t2)

    def derivatives(self, x, u1: float, u2: float) -> tuple[float, ...]:
        p, t = self.params, self.terms
        psi, dpsi, phi, dphi, tau1, tau2, mr = x
        m1, m2, dtau1, dtau2, dmr = self.rotor_terms(tau1, tau2, mr, u1, u2)
        f1, f2 = m1 * self._inv_lm, m2 * self._inv_lt

        m11, m12, dm11, dm12, main_yaw, tail_yaw = self.geometry(psi)
        level = self._level
        if not t.varying_yaw_inertia:
            m11, m12 = level[0], level[1]
        if not t.tail_lever:
            main_yaw, tail_yaw = level[4], level[5]
        c, s = math.cos(psi), math.sin(psi)
        grav = -(c * self._grav[0] + s * self._grav[1]) if t.gravity_from_com else -p.Mg * s
        sgn = self._sgn
        main_pitch, tail_pitch = self._pitch_lever
        q_psi = (
            grav
            + main_pitch * f1
            + tail_pitch * f2
            - p.B1_pitch * dpsi
            - p.B2_pitch * sgn(dpsi)
            - p.Kgy * m1 * dphi * c
            + self._d_pitch
        )
        q_phi = main_yaw * f1 + tail_yaw * f2 - p.B1_yaw * dphi - p.B2_yaw * sgn(dphi) - mr + self._d_yaw
        if t.coriolis:
            q_phi -= dm11 * dpsi * dphi + dm12 * dpsi * dpsi
        if t.centrifugal:
            q_psi += 0.5 * dm11 * dphi * dphi
        m22 = self._M22
        det = m11 * m22 - m12 * m12
        return (dpsi, (m11 * q_psi - m12 * q_phi) / det, dphi, (m22 * q_phi - m12 * q_psi) / det, dtau1, dtau2, dmr)

    def _integrate(self, x, n: int):
        """n RK4 steps of this plant's own right-hand side (plants.base.rk4_step), the inputs held: the rest of
        AnalyticPlant.step (torque actuation's held rotors, the inputs) is the standard model's."""
        u1, u2 = self._u1, self._u2
        f = lambda s: self.derivatives(s, u1, u2)  # noqa: E731
        h = self.physics_step
        low, high = self.pitch_stops
        for _ in range(n):
            x = rk4_step(f, x, h)
            if not low <= x[0] <= high:  # the beam at a stop (kernels.bounds.stop)
                x = (*bounds.stop(x[0], x[1], low, high), *x[2:])
        return x

    def describe(self) -> dict:
        d = super().describe()
        d["plant"] = self.name
        d["rigid_terms"] = asdict(self.terms)
        return d
