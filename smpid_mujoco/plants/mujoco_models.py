"""The MuJoCo forms of the identified TRMS models: each model's multibody in MuJoCo, the rest applied from Python.

rotondo2013 (Rotondo, Nejjari & Puig 2013; equations in smpid_mujoco/trms/rotondo2013.py). The multibody is
``models/trms.xml`` with the model's lever arms and a beam built from its masses and lengths:

- mass m = the sum of the parts' masses, centre of mass (x_c, 0, z_c) with m x_c = K_B - K_A and
  m z_c = -K_C, so that gravity's pitch moment is g((K_A - K_B) cos th - K_C sin th), the model's;
- inertia about the pivot diag(K_E + K_F, J_v, K_D + K_F) (less the yaw link's token inertia), so that the
  yaw inertia at pitch th is K_D cos^2 th + K_E sin^2 th + K_F and the pitch inertia J_v, the model's; MuJoCo
  takes it at the centre of mass, where the parallel-axis theorem adds the product m x_c z_c (``fullinertia``);
- viscous friction k_oh, k_ov as joint damping; the thrusts f2, f5 through the thrust actuators at the rotor
  sites (so the tail's yaw lever l_t cos th comes from the geometry, as the model has it).

Not multibody, applied from Python each physics step: the rotor speeds (their ODEs do not depend on the body:
integrated by RK4 at half steps, each thrust applied as its Simpson mean over the step), and, as
``qfrc_applied`` evaluated at the start of the step, the yaw cable moments -f3(th_h) + f6(th_v), the main
rotor's reaction on yaw (the k_m terms) and the gyroscopic moment k_g W_h f5 cos th_v on pitch.

What the multibody has and the model has not: MuJoCo's equations of motion carry the Coriolis term
-J_h'(th) th' W_h in yaw and the centrifugal term +1/2 J_h'(th) W_h^2 = -(K_D - K_E) sin th cos th W_h^2 in
pitch, where the model has none in yaw and -K_H sin th cos th W_h^2 in pitch (with its own K_H). With the yaw
at rest the two forms share their equations (tests/test_trms_models.py pins them to each other there); the
rest of the difference is these terms, measured in docs/trms-model.md.

tastemirov2017 (Tastemirov, Lecchini-Visintini & Morales-Viviescas 2017; equations in
smpid_mujoco/trms/tastemirov2017.py) is an Euler-Lagrange model, and its MuJoCo form lets MuJoCo derive every
inertial term from the bodies alone — the pitch-dependent yaw inertia, the axis coupling H(psi), the
centrifugal, Coriolis and gyroscopic terms, the rotors' reactions:

- the rotors are bodies on hinges: the main rotor's axis is the beam's normal at (l_m, 0, 0) (its absolute
  spin w_m + phi' cos psi), the tail rotor's the pitch axis at (-l_t, 0, 0) (its spin w_t + psi'); each a disc
  of spin inertia I_m1, I_t1 and a token mass;
- the beam's inertia tensor about the pivot (beam frame: x to the main rotor, y along -pitch axis, z the
  normal) is the model's kinetic energy less the rotors' and the yaw link's shares:
  I_xx = I_phi, I_yy = I_psi - I_t1, I_zz = I_phi + I_c - I_m1, I_xy = H_y, I_yz = H_z, I_xz = 0;
  its first moment m c = (G_y, 0, G_z)/g (only m c enters a beam on a fixed pivot; m is the machine's
  0.914 kg, docs/trms-model.md). That tensor is no rigid body — I_zz - I_xx = I_c - I_m1 exceeds I_yy, the
  triangle inequality fails by 0.021 kg m^2 — so MuJoCo's compiler refuses it; its equations of motion do
  not need it. The spec is compiled with the beam's inertia balanced and the model's tensor then written into
  the compiled model (body_inertia, body_iquat; mj_setConst);
- viscous friction and each motor's back EMF as joint damping (f_v + k_t k_v / R on a rotor hinge), the yaw
  cable C_c as joint stiffness about phi_0; the drive k_t k_u U / R as ``qfrc_applied`` on the rotor hinges
  (held over the step, as the analytic form holds U);
- state-dependent forces at every RK4 stage through MuJoCo's passive-force callback (so both forms evaluate
  the same right-hand side at the same points): the thrusts C w|w| at the rotor sites, the rotors' air drag
  C_r w|w| as external torques on the rotor bodies, the smoothed Coulomb friction tanh(20 v) on both axes.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import asdict

import mujoco
import numpy as np

from ..errors import InputError
from ..kernels import rotondo2013 as kernel
from ..model import machine_spec, place_rotors
from ..schema import INPUT_UNITS, InitialState
from ..trms.rotondo2013 import Rotondo2013Params, constants, thrusts
from ..trms.tastemirov2017 import TASTEMIROV2017, Tastemirov2017Params
from .base import PlantFailure, rk4_step, substeps
from .mujoco_plant import WARNINGS, capture_mujoco_warnings


def rotondo_spec(p: Rotondo2013Params, *, timestep: float = 1e-3) -> mujoco.MjSpec:
    """The multibody of rotondo2013 (module docstring)."""
    spec = machine_spec()
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, -p.g]
    yaw_link, beam = spec.body("yaw_link"), spec.body("beam")
    token = yaw_link.inertia[2]
    m = p.moving_mass
    xc, zc = p.centre_of_mass
    # at the centre of mass the parallel-axis theorem adds the product m x_c z_c; the principal axes turn
    # about y, which is what the body's inertial frame (iquat) carries (Rotondo2013Params.check: realisable)
    principal, axes = np.linalg.eigh(np.array(p.beam_inertia_at_com(token)))
    if np.linalg.det(axes) < 0.0:
        axes[:, 0] = -axes[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    beam.mass = m
    beam.ipos = [xc, 0.0, zc]
    beam.iquat = quat.tolist()
    beam.inertia = principal.tolist()
    for name, damping in (("yaw", p.k_oh), ("pitch", p.k_ov)):
        j = spec.joint(name)
        j.damping = [damping, 0.0, 0.0]
        j.frictionloss = 0.0
    spec.joint("pitch").range = list(p.pitch_range)  # above horizontal: the model's rest -0.62 rad inside
    place_rotors(spec, p.l_m, p.l_t)
    return spec


class _IdentifiedMujocoPlant:
    """What both identified models' MuJoCo forms share: warnings, outputs (as ModelPlant's), description."""

    name = "mujoco"
    internal_names = ("tail_rotor", "main_rotor")
    trms_model = ""
    # set by each subclass: model, data, rest, params, physics_step, input_unit; _q, _v start with yaw, pitch

    def _start(self, m: mujoco.MjModel) -> mujoco.MjData:
        self._d = (0.0, 0.0)  # external moments (disturb), through qfrc_applied on yaw and pitch
        capture_mujoco_warnings()
        self.data = d = mujoco.MjData(m)
        self._warning_counts = d.warning.number
        self.input_unit = INPUT_UNITS["rotor"]
        return d

    def disturb(self, yaw_moment: float, pitch_moment: float) -> None:
        self._d = (yaw_moment, pitch_moment)

    def _check(self) -> None:
        if WARNINGS and any(self._warning_counts.tolist()):
            text = "; ".join(WARNINGS)
            WARNINGS.clear()
            raise PlantFailure(f"MuJoCo: {text}")

    def observe(self) -> tuple[float, float, float, float]:
        d = self.data
        (qy, qp), (vy, vp) = self._q[:2], self._v[:2]
        return float(d.qpos[qy]), float(d.qpos[qp]) - self.rest, float(d.qvel[vy]), float(d.qvel[vp])

    def describe(self) -> dict:
        return {
            "plant": self.name,
            "trms_model": self.trms_model,
            "actuation": "rotor",
            "integrator": "RK4",
            "physics_step": self.physics_step,
            "input_unit": self.input_unit,
            "rest_pitch": self.rest,
            "mujoco_version": mujoco.__version__,
            "params": asdict(self.params),
        }


class RotondoMujocoPlant(_IdentifiedMujocoPlant):
    """rotondo2013 in MuJoCo (module docstring), behind the plant interface; outputs as ModelPlant's."""

    trms_model = "rotondo2013"

    def __init__(self, params: Rotondo2013Params, physics_step: float):
        self.params = p = params
        self.physics_step = physics_step
        try:
            self.model = m = rotondo_spec(p, timestep=physics_step).compile()
        except ValueError as exc:
            raise InputError("params", f"MuJoCo cannot build rotondo2013's beam: {exc}") from None
        self._start(m)
        self.rest = p.rest_pitch
        self.internal_units = dict.fromkeys(self.internal_names, "rotondo2013 rotor unit")
        self.nominal_inertia_yaw, self.nominal_inertia_pitch = p.J_h(self.rest), p.J_v
        yaw, pitch = m.joint("yaw"), m.joint("pitch")
        self._q = (int(yaw.qposadr[0]), int(pitch.qposadr[0]))
        self._v = (int(yaw.dofadr[0]), int(pitch.dofadr[0]))
        self._thrust = (m.actuator("tail_thrust").id, m.actuator("main_thrust").id)
        self._K = constants(p)  # kernels/rotondo2013.py's constants: the model's own equations
        self.reset(InitialState())

    def reset(self, initial: InitialState) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        (qy, qp), (vy, vp) = self._q, self._v
        d.qpos[qy], d.qpos[qp] = initial.yaw, self.rest + initial.pitch
        d.qvel[vy], d.qvel[vp] = initial.yaw_rate, initial.pitch_rate
        self._w = [initial.tail_rotor, initial.main_rotor]
        mujoco.mj_forward(m, d)
        self._check()

    def _rotor_rates(self, w) -> tuple[float, float]:
        return kernel.rotor_rates(self._K, w[0], w[1], self._u[0], self._u[1])[:2]

    def step(self, u_tail: float, u_main: float, dt: float) -> None:
        p, m, d, K = self.params, self.model, self.data, self._K
        (qy, qp), (vy, vp) = self._q, self._v
        h = self.physics_step
        self._u = (u_tail, u_main)
        for _ in range(substeps(dt, h)):
            w0 = self._w
            w_mid = rk4_step(self._rotor_rates, w0, 0.5 * h)
            w1 = rk4_step(self._rotor_rates, w_mid, 0.5 * h)
            f0, f_mid, f1 = thrusts(p, *w0), thrusts(p, *w_mid), thrusts(p, *w1)
            tail_thrust = (f0[0] + 4 * f_mid[0] + f1[0]) / 6.0
            main_thrust = (f0[1] + 4 * f_mid[1] + f1[1]) / 6.0
            th_h, th_v = float(d.qpos[qy]), float(d.qpos[qp])
            W_h, W_v = float(d.qvel[vy]), float(d.qvel[vp])
            c, s = math.cos(th_v), math.sin(th_v)
            j_h = kernel.yaw_inertia(K, th_v)
            f3, f6 = kernel.cable_moments(K, th_h, th_v)
            torque = kernel.rotor_rates(K, w_mid[0], w_mid[1], u_tail, u_main)[2]
            coupling = kernel.coupling(K, w_mid[1], W_v, c, s) / j_h
            d.qfrc_applied[vy] = -f3 + f6 + coupling + p.k_m * c * torque / p.J_mr + self._d[0]
            d.qfrc_applied[vp] = p.k_g * W_h * main_thrust * c + self._d[1]
            d.ctrl[self._thrust[0]] = tail_thrust
            d.ctrl[self._thrust[1]] = main_thrust
            mujoco.mj_step(m, d)
            self._w = w1
            self._check()

    def internal(self) -> tuple[float, ...]:
        return tuple(self._w)


# ---- tastemirov2017 ----
MACHINE_MASS = 0.914  # kg: the moving mass of the machine (docs/trms-model.md); not in the model (module docstring)
GRAVITY = 9.81  # m/s^2: the model's G_y, G_z are moments, so any g with m c = G/g gives its gravity
_ROTOR_MASS = 1e-3  # kg: a token, subtracted from the beam's first and second moments


def _disc(spin: float, axis: int) -> np.ndarray:
    """The inertia of a thin disc of spin inertia ``spin`` about the beam-frame ``axis``."""
    inertia = np.full(3, 0.5 * spin)
    inertia[axis] = spin
    return np.diag(inertia)


def _point_mass(m: float, r) -> np.ndarray:
    r = np.asarray(r, dtype=float)
    return m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))


def tastemirov_beam(p: Tastemirov2017Params, token: float) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, inertia tensor at the centre of mass) of the beam (module docstring)."""
    total = np.array(
        [
            [p.Iphi, p.Hy, 0.0],
            [p.Hy, p.Ipsi - p.It1, p.Hz],
            [0.0, p.Hz, p.Iphi + p.Ic - p.Im1],
        ]
    )
    main, tail = np.array([p.lm, 0.0, 0.0]), np.array([-p.lt, 0.0, 0.0])
    # the rotors' shares other than their spin about their own axis (the model's separate spin terms)
    main_share = _disc(p.Im1, 2) - np.diag([0.0, 0.0, p.Im1]) + _point_mass(_ROTOR_MASS, main)
    tail_share = _disc(p.It1, 1) - np.diag([0.0, p.It1, 0.0]) + _point_mass(_ROTOR_MASS, tail)
    beam_at_pivot = total - main_share - tail_share - np.diag([token, 0.0, token])  # the yaw link turns in yaw
    m = MACHINE_MASS - 2 * _ROTOR_MASS
    com = (np.array([p.Gy, 0.0, p.Gz]) / GRAVITY - _ROTOR_MASS * (main + tail)) / m
    return m, com, beam_at_pivot - _point_mass(m, com)


def tastemirov_spec(p: Tastemirov2017Params, *, timestep: float = 1e-3) -> mujoco.MjSpec:
    """The multibody of tastemirov2017, with the beam's inertia balanced for the compiler (module docstring)."""
    spec = machine_spec()
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, -GRAVITY]
    beam = spec.body("beam")
    m, com, _ = tastemirov_beam(p, spec.body("yaw_link").inertia[2])
    beam.mass = m
    beam.ipos = com.tolist()
    beam.inertia = [0.05, 0.05, 0.05]  # a placeholder the compiler accepts; TastemirovMujocoPlant writes the model's
    for name, damping in (("yaw", p.fvphi), ("pitch", p.fvpsi)):
        j = spec.joint(name)
        j.damping = [damping, 0.0, 0.0]
        j.frictionloss = 0.0
    yaw = spec.joint("yaw")
    yaw.stiffness = [p.Cc, 0.0, 0.0]
    yaw.springref = p.phi_zero
    spec.joint("pitch").range = list(p.pitch_range)  # above horizontal: the model's rest -0.54 rad inside
    place_rotors(spec, p.lm, p.lt)
    for name, pos, axis, spin, kt, kv, r, fv in (
        ("main_rotor", [p.lm, 0.0, 0.0], [0.0, 0.0, 1.0], p.Im1, p.ktm, p.kvm, p.Rm, p.fvm),
        ("tail_rotor", [-p.lt, 0.0, 0.0], [0.0, -1.0, 0.0], p.It1, p.ktt, p.kvt, p.Rt, p.fvt),
    ):
        body = beam.add_body(name=f"{name}_body", pos=pos)
        body.explicitinertial = True
        body.ipos = [0.0, 0.0, 0.0]
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.mass = _ROTOR_MASS
        body.inertia = np.diag(_disc(spin, int(np.argmax(np.abs(axis))))).tolist()
        joint = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis)
        joint.damping = [fv + kt * kv / r, 0.0, 0.0]  # bearing friction and the motor's back EMF
    return spec


@contextlib.contextmanager
def passive_forces(forces):
    """MuJoCo's passive-force callback set to ``forces(m, d)`` for the duration, and then restored.

    The callback is process-wide, and MuJoCo's Python bindings cannot run one while a model is compiled
    (the compiler's forward pass has no Python MjModel to hand it): so it is on only around our own steps.
    """
    previous = mujoco.get_mjcb_passive()
    mujoco.set_mjcb_passive(forces)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(previous)


class TastemirovMujocoPlant(_IdentifiedMujocoPlant):
    """tastemirov2017 in MuJoCo (module docstring), behind the plant interface; outputs as ModelPlant's."""

    trms_model = "tastemirov2017"

    def __init__(self, params: Tastemirov2017Params, physics_step: float):
        self.params = p = params
        self.physics_step = physics_step
        spec = tastemirov_spec(p, timestep=physics_step)
        try:
            self.model = m = spec.compile()
        except ValueError as exc:
            raise InputError("params", f"MuJoCo cannot build tastemirov2017's multibody: {exc}") from None
        _, _, at_com = tastemirov_beam(p, float(m.body_inertia[m.body("yaw_link").id][2]))
        principal, axes = np.linalg.eigh(at_com)
        if principal[0] <= 0.0:
            raise InputError("params", "the inertias give tastemirov2017's beam no positive-definite inertia")
        if np.linalg.det(axes) < 0.0:
            axes[:, 0] = -axes[:, 0]
        beam = m.body("beam").id
        mujoco.mju_mat2Quat(m.body_iquat[beam], axes.flatten())
        m.body_inertia[beam] = principal
        d = self._start(m)
        mujoco.mj_setConst(m, d)
        self.rest = p.rest_pitch
        self.internal_units = dict.fromkeys(self.internal_names, TASTEMIROV2017.rotor_state_unit)
        self.nominal_inertia_yaw, self.nominal_inertia_pitch = TASTEMIROV2017.inertias(p, self.rest)
        joints = [m.joint(n) for n in ("yaw", "pitch", "tail_rotor", "main_rotor")]
        self._q = tuple(int(j.qposadr[0]) for j in joints)
        self._v = tuple(int(j.dofadr[0]) for j in joints)
        self._jnt = tuple(j.id for j in joints)
        self._sites = (m.site("tail_rotor").id, m.site("main_rotor").id)
        self._bodies = (beam, m.body("tail_rotor_body").id, m.body("main_rotor_body").id)
        self._drive = (p.ktt * p.kut / p.Rt, p.ktm * p.kum / p.Rm)
        self.reset(InitialState())

    def forces(self):
        """The context in which MuJoCo evaluates this plant's per-stage forces (:func:`passive_forces`)."""
        return passive_forces(self._stage_forces)

    def _stage_forces(self, m, d) -> None:
        """The state-dependent forces, added to qfrc_passive at every RK4 stage (module docstring)."""
        p = self.params
        _, _, vt, vm = self._v
        beam, tail_body, main_body = self._bodies
        w_t, w_m = float(d.qvel[vt]), float(d.qvel[vm])
        zero = np.zeros(3)
        for site, thrust in zip(self._sites, (p.Ctt * w_t * abs(w_t), p.Ctm * w_m * abs(w_m)), strict=True):
            force = thrust * d.site_xmat[site].reshape(3, 3)[:, 2]  # along the site's z: the rotor's thrust axis
            mujoco.mj_applyFT(m, d, force, zero, d.site_xpos[site], beam, d.qfrc_passive)
        _, _, jt, jm = self._jnt
        for body, joint, drag in ((tail_body, jt, p.Crt * w_t * abs(w_t)), (main_body, jm, p.Crm * w_m * abs(w_m))):
            mujoco.mj_applyFT(m, d, zero, -drag * d.xaxis[joint], d.xipos[body], body, d.qfrc_passive)
        vy, vp, _, _ = self._v
        d.qfrc_passive[vy] -= p.fcphi * math.tanh(20.0 * d.qvel[vy])
        d.qfrc_passive[vp] -= p.fcpsi * math.tanh(20.0 * d.qvel[vp])

    def reset(self, initial: InitialState) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        (qy, qp, _, _), (vy, vp, vt, vm) = self._q, self._v
        d.qpos[qy], d.qpos[qp] = initial.yaw, self.rest + initial.pitch
        d.qvel[vy], d.qvel[vp] = initial.yaw_rate, initial.pitch_rate
        d.qvel[vt], d.qvel[vm] = initial.tail_rotor, initial.main_rotor
        with self.forces():
            mujoco.mj_forward(m, d)
        self._check()

    def step(self, u_tail: float, u_main: float, dt: float) -> None:
        m, d = self.model, self.data
        vy, vp, vt, vm = self._v
        d.qfrc_applied[vt] = self._drive[0] * u_tail
        d.qfrc_applied[vm] = self._drive[1] * u_main
        d.qfrc_applied[vy], d.qfrc_applied[vp] = self._d
        with self.forces():
            for _ in range(substeps(dt, self.physics_step)):
                mujoco.mj_step(m, d)
                self._check()

    def internal(self) -> tuple[float, ...]:
        _, _, vt, vm = self._v
        return float(self.data.qvel[vt]), float(self.data.qvel[vm])


MUJOCO_FORMS = {"rotondo2013": RotondoMujocoPlant, "tastemirov2017": TastemirovMujocoPlant}
