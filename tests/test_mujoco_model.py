"""models/trms.xml: compiled from the parameter set, checked against the numbers that define it."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from scipy.special import ellipk

from smpid_mujoco.model import build_spec, compile_model
from smpid_mujoco.params import TRMSParams
from smpid_mujoco.resources import model_file
from smpid_mujoco.rotor import main_rotor_for_moment, tail_rotor_for_moment

P = TRMSParams()


def _arrays(m: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(m):
        if name.startswith("_"):
            continue
        v = getattr(m, name)
        if isinstance(v, np.ndarray):
            out[name] = v
    for name in ("timestep", "gravity", "integrator", "impratio", "tolerance"):
        out[f"opt.{name}"] = np.asarray(getattr(m.opt, name))
    return out


def test_xml_as_written_equals_the_model_built_from_the_parameter_set():
    written = _arrays(mujoco.MjModel.from_xml_path(str(model_file())))
    built = _arrays(compile_model(P))
    assert written.keys() == built.keys()
    different = [k for k in written if written[k].shape != built[k].shape or not np.array_equal(written[k], built[k])]
    assert different == []


def test_scene_opens_on_its_own_and_includes_the_machine():
    scene = mujoco.MjModel.from_xml_path(str(model_file("scene.xml")))
    machine = mujoco.MjModel.from_xml_path(str(model_file()))
    assert scene.nq == machine.nq == 2 and scene.nu == machine.nu
    assert scene.geom("floor").id >= 0 and scene.ncam == 3
    assert np.array_equal(scene.body_inertia, machine.body_inertia)


@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("integrator", ["RK4", "implicitfast"])
def test_random_controls_across_the_ranges_raise_no_mujoco_warning(actuation, integrator):
    # Menagerie's model test: 1 s of pseudo-random controls across each actuator's range.
    m = compile_model(P, actuation=actuation, integrator=integrator)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    thrust = 3.0 * max(abs(P.a1) * 2.75**2 + P.b1 * 2.75, 1.0) / min(P.l_m, P.l_t)
    lo = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 0], -thrust)
    hi = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 1], thrust)
    for _ in range(1000):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.all(np.isfinite(d.qpos))


def test_mass_matrix_at_level_is_diag_I2_I1():
    m = compile_model(P)
    d = mujoco.MjData(m)
    for yaw in (0.0, 1.3):
        d.qpos[:] = [yaw, 0.0]
        mujoco.mj_forward(m, d)
        full = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, full)
        assert full == pytest.approx(np.diag([P.I2, P.I1]), abs=1e-9)


def test_yaw_inertia_depends_on_pitch_as_a_planar_rigid_body():
    # I_yaw(psi) = I2 + (I1 - 2*(I2 - token)) sin^2(psi): Izz cos^2 + (Ixx + m d^2) sin^2.
    m = compile_model(P)
    d = mujoco.MjData(m)
    token = m.body_inertia[m.body("yaw_link").id][2]
    for psi in (0.2, 0.5, 0.9):
        d.qpos[:] = [0.0, psi]
        mujoco.mj_forward(m, d)
        full = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, full)
        assert full[0, 0] == pytest.approx(P.I2 + (P.I1 - 2 * (P.I2 - token)) * math.sin(psi) ** 2, rel=1e-12)
        assert full[1, 1] == pytest.approx(P.I1, rel=1e-12) and abs(full[0, 1]) < 1e-15


@pytest.mark.parametrize("psi", [-0.9, -0.4, 0.0, 0.3, 0.8])
def test_gravity_moment_is_Mg_sin_pitch(psi):
    m = compile_model(P)
    d = mujoco.MjData(m)
    d.qpos[:] = [0.7, psi]
    mujoco.mj_forward(m, d)
    # qfrc_bias at rest is minus the gravity generalised force
    assert -d.qfrc_bias[1] == pytest.approx(-P.Mg * math.sin(psi), abs=1e-14)
    assert d.qfrc_bias[0] == pytest.approx(0.0, abs=1e-15)


def test_damping_friction_and_ranges_equal_the_parameter_set():
    m = compile_model(P)
    yaw, pitch = m.joint("yaw"), m.joint("pitch")
    assert m.dof_damping[yaw.dofadr[0]] == P.B1_yaw and m.dof_damping[pitch.dofadr[0]] == P.B1_pitch
    assert m.dof_frictionloss[yaw.dofadr[0]] == P.B2_yaw and m.dof_frictionloss[pitch.dofadr[0]] == P.B2_pitch
    assert tuple(yaw.range) == P.yaw_range and tuple(pitch.range) == P.pitch_range
    assert m.body("beam").mass[0] == P.moving_mass
    assert -m.body("beam").ipos[2] * P.moving_mass * P.gravity == pytest.approx(P.Mg, rel=1e-15)
    none = compile_model(P, friction="none")
    assert np.all(none.dof_frictionloss == 0.0)


@pytest.mark.parametrize("psi", [0.0, 0.4, -0.7])
def test_actuator_moment_arms_are_the_lever_arms(psi):
    m = compile_model(P)
    d = mujoco.MjData(m)
    d.qpos[:] = [0.2, psi]
    mujoco.mj_forward(m, d)
    moment = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    yaw, pitch = 0, 1
    assert moment[m.actuator("main_thrust").id] == pytest.approx([0.0, P.l_m], abs=1e-15)
    # the tail thrust stays horizontal; its lever arm about the yaw axis shrinks as cos(pitch)
    assert moment[m.actuator("tail_thrust").id] == pytest.approx([P.l_t * math.cos(psi), 0.0], abs=1e-15)
    for name in ("cross_reaction_lead", "cross_reaction_lag", "tail_motor"):
        assert moment[m.actuator(name).id][yaw] == 1.0
    assert moment[m.actuator("main_motor").id][pitch] == 1.0


def _lag_error(dyntype: str, integrator: str) -> float:
    xml = f"""<mujoco><option timestep="0.001" integrator="{integrator}"/>
      <worldbody><body><joint name="j" axis="0 0 1"/><geom size=".1" mass="1"/></body></worldbody>
      <actuator><general joint="j" gainprm="0" dyntype="{dyntype}" dynprm="1.1"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.ctrl[0] = 1.0
    worst = 0.0
    for n in range(1, 3001):
        mujoco.mj_step(m, d)
        worst = max(worst, abs(d.act[0] - (1.0 - math.exp(-n * 1e-3 / 1.1))))
    return worst


def test_the_lag_dynamics_are_exact_under_each_integrator():
    # Why build_spec picks "filter" under RK4 and "filterexact" otherwise (MuJoCo 4.0.1).
    assert _lag_error("filter", "RK4") < 1e-13
    assert _lag_error("filterexact", "Euler") < 1e-13
    assert _lag_error("filterexact", "RK4") > 1e-5  # RK4 on top of the exact update double-counts
    assert _lag_error("filter", "Euler") > 1e-5


def test_rigid_body_trim_holds_the_beam():
    # At rest at psi the multibody needs M1 = Mg sin(psi) and, since the tail thrust's lever
    # shrinks as cos(psi), a tail moment kc*tau1/cos(psi) against the cross-reaction.
    from smpid_mujoco.plants import InitialState
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant

    psi = math.radians(15.0)
    tau1 = main_rotor_for_moment(P, P.Mg * math.sin(psi))
    tau2 = tail_rotor_for_moment(P, P.kc * tau1 / math.cos(psi))
    plant = MujocoPlant(P, "rotor", 1e-3, friction="none")
    plant.reset(InitialState(yaw=0.1, pitch=psi, main_rotor=tau1, tail_rotor=tau2, cross_reaction=P.kc * tau1))
    u1, u2 = tau1 / P.main_motor_gain, tau2 / P.tail_motor_gain
    for _ in range(3000):
        plant.step(u2, u1, 1e-3)
    yaw, pitch, yaw_rate, pitch_rate = plant.observe()
    assert abs(pitch - psi) < 1e-12 and abs(yaw - 0.1) < 1e-12


def test_frictionless_pitch_swings_at_the_pendulum_period():
    from smpid_mujoco.plants import InitialState
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant

    p = dataclasses.replace(P, B1_pitch=0.0, B2_pitch=0.0)
    plant = MujocoPlant(p, "torque", 1e-3, friction="none")
    amplitude = 0.4
    plant.reset(InitialState(yaw=0.0, pitch=amplitude))
    pitch = [plant.observe()[1]]
    for _ in range(20000):
        plant.step(0.0, 0.0, 1e-3)
        pitch.append(plant.observe()[1])
    x = np.array(pitch)
    t = np.arange(len(x)) * 1e-3
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    crossings = t[i] - x[i] * 1e-3 / (x[i + 1] - x[i])
    exact = 4 * ellipk(math.sin(amplitude / 2) ** 2) / math.sqrt(P.Mg / P.I1)
    assert np.mean(np.diff(crossings)) == pytest.approx(exact, rel=1e-6)


def test_spec_edits_follow_the_lever_arms():
    p = dataclasses.replace(P, l_m=0.3, l_t=0.2)
    spec = build_spec(p)
    m = spec.compile()
    assert m.site("main_rotor").pos[0] == 0.3 and m.site("tail_rotor").pos[0] == -0.2
    assert m.geom("main_shield").pos[0] == 0.3 and m.geom("tail_rotor_disc").pos[0] == -0.2


def _yaw_rate_after(torque: float, seconds: float = 5.0) -> float:
    m = compile_model(P)
    d = mujoco.MjData(m)
    d.qfrc_applied[m.joint("yaw").dofadr[0]] = torque
    mujoco.mj_step(m, d, round(seconds / m.opt.timestep))
    return float(d.qvel[m.joint("yaw").dofadr[0]])


def test_frictionloss_is_coulomb_above_breakaway_and_creeps_below_it():
    # Above B2 the yaw reaches the viscous terminal rate (tau - B2)/B1 exactly.
    assert _yaw_rate_after(1.5 * P.B2_yaw) == pytest.approx(0.5 * P.B2_yaw / P.B1_yaw, rel=1e-6)
    # Below B2 MuJoCo's soft friction constraint does not stick: it creeps at a rate
    # proportional to the torque, like a damper of about 19 N*m*s/rad (190 x B1_yaw) with the
    # default solref/solimp. The standard model's sgn friction would hold the beam still.
    creep = _yaw_rate_after(0.5 * P.B2_yaw)
    assert 1e-5 < creep < 1e-3
    assert _yaw_rate_after(0.25 * P.B2_yaw) == pytest.approx(creep / 2, rel=1e-3)
    assert 0.5 * P.B2_yaw / creep == pytest.approx(19.0, rel=0.05)


@pytest.mark.parametrize("actuation", ["torque", "rotor"])
def test_without_a_cross_reaction_lag_the_mujoco_plant_starts_and_yaw_feels_no_reaction(actuation):
    """kc = 0 (no cross-reaction: the lag's gain is 0, which the reset once divided by): the run starts and
    the main rotor puts no moment on yaw — MR is 0 at every sample."""
    from smpid_mujoco.engines.loop import simulate
    from smpid_mujoco.scenarios import load

    tr = simulate(load("paper", [{"params": {"kc": 0.0}, "run": {"duration": 0.5}, "plant": {"actuation": actuation}}]))
    assert tr.diverged is None and np.all(tr["cross_reaction"] == 0.0) and np.ptp(tr["main_rotor"]) > 0
