"""Options and model-based parts, each checked where it acts against a number the math or physics fixes.

- sigma-modification: with no error it leaks each estimate to its initial value geometrically;
- the PID baseline: its closed loop has the triple pole it is tuned for, and its response is the
  linear system's; conditional integration is its anti-windup;
- the feed-forwards: with them (and a zero controller output) the beam stays at rest where the
  standard model puts its equilibrium, in torque and in rotor actuation;
- the actuation's motor and cross-reaction models agree with the analytic plant's states;
- MuJoCo's smooth Coulomb friction decelerates at B2/I (its sign);
- every hot-path copy of a formula equals its one definition in rotor.py.
"""

import dataclasses
import math
import sys

import numpy as np
import pytest
from conftest import scenario
from scipy.linalg import expm

from smpid_mujoco.control.actuation import CrossReactionModel, MotorModel, make_actuation
from smpid_mujoco.control.controller import PID, SlidingModePID
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.params import TRMSParams
from smpid_mujoco.plants import AnalyticPlant
from smpid_mujoco.rotor import main_rotor_for_moment, moment_curve, tail_rotor_for_moment
from smpid_mujoco.schema import AxisControllerConfig, InitialState

P = TRMSParams()
DT = 1e-3


def test_sigma_modification_leaks_the_estimates_to_their_initial_values():
    cfg = AxisControllerConfig(sigma=0.5, gamma_p=2.0, gamma_d=3.0, gamma_i=4.0)
    c = SlidingModePID(cfg, DT)
    c.kp, c.kd, c.ki = 7.0, 1.0, -2.0  # away from kp0 = kd0 = ki0 = 5
    for _ in range(1000):
        c.output(0.3, 0.0, 0.0, 0.3, 0.0)  # no error: s = 0, so only the leak acts
        c.update()
    for value, start, gamma in ((c.kp, 7.0, 2.0), (c.kd, 1.0, 3.0), (c.ki, -2.0, 4.0)):
        assert value - 5.0 == pytest.approx((start - 5.0) * (1.0 - DT * gamma * 0.5) ** 1000, rel=1e-12)


def test_boundary_layer_switch_is_linear_inside_and_saturated_outside():
    cfg = AxisControllerConfig(kp0=0.0, kd0=0.0, ki0=0.0, lam=3.0, k=0.5, rho=0.25, lm=0.25, boundary_layer=0.2)
    c = SlidingModePID(cfg, DT)
    # e1 = E = 0: s = e2 and u = 2*lam*e2 + (k + rho + Lm)*switch(s)
    for e2, switch in ((0.05, 0.25), (-0.1, -0.5), (0.4, 1.0), (-3.0, -1.0)):
        assert c.output(0.0, e2, 0.0, 0.0, 0.0) == pytest.approx(6.0 * e2 + 1.0 * switch, rel=1e-14)


def _pid_closed_loop(w: float, a: float) -> np.ndarray:
    """x'' = -a x' + u under the PID baseline, regulating x to 0: state (x, x', integral of x)."""
    pid = PID(AxisControllerConfig(pid_bandwidth=w, pid_plant_damping=a), DT)
    return np.array([[0.0, 1.0, 0.0], [-pid.kp, -a - pid.kd, -pid.ki], [1.0, 0.0, 0.0]])


@pytest.mark.parametrize("w, a", [(5.0, 0.0), (2.0, 5.0), (8.0, 1.5)])
def test_pid_closed_loop_has_the_triple_pole_it_is_tuned_for(w, a):
    poles = np.linalg.eigvals(_pid_closed_loop(w, a))
    assert np.allclose(poles, -w, atol=1e-4 * w)  # a triple root: eigenvalues agree to ~eps^(1/3)
    assert np.prod(-poles).real == pytest.approx(w**3, rel=1e-9)


def test_pid_response_on_the_paper_plant_is_the_linear_systems():
    # second-order plant with kp = ki = 0, kd = -a, no g: x'' = -a x' + u; the PID tuned for a
    w, a = 4.0, 2.0
    plant = {"kp": 0.0, "kd": -a, "ki": 0.0, "g_amp": 0.0}
    ctrl = {"pid_bandwidth": w, "pid_plant_damping": a}
    sc = scenario(
        "second-order",
        "controller.kind=pid",
        "run.duration=3.0",
        "run.control_period=1e-4",
        "run.physics_step=1e-4",
        second_order={"yaw": plant, "pitch": plant},
        controller={"yaw": ctrl, "pitch": ctrl},
        reference={"yaw": {"setpoint": 0.0}, "pitch": {"setpoint": 0.0}},
    )
    tr = simulate(sc)
    A = _pid_closed_loop(w, a)
    exact = np.array([(expm(A * t) @ [0.5, 0.0, 0.0])[0] for t in tr["t"][::1000]])
    assert np.max(np.abs(tr["pitch"][::1000] - exact)) < 5e-4 * 0.5  # zero-order hold at 0.1 ms: O(w*dt)
    assert abs(tr["pitch"][-1]) < 0.1 * 0.5  # and it converges


def test_pid_conditional_integration_is_its_anti_windup():
    frozen = PID(AxisControllerConfig(conditional_integration=True), DT)
    free = PID(AxisControllerConfig(), DT)
    for c in (frozen, free):
        c.output(0.3, 0.0, 0.0, 0.5, 0.0)  # e1 = -0.2
        c.update(saturated=True)
    assert frozen.E == 0.0 and free.E == pytest.approx(-2e-4, rel=1e-15)
    frozen.update(saturated=False)
    assert frozen.E == pytest.approx(-2e-4, rel=1e-15)


# ---- the feed-forwards, against the standard model's equilibrium ----
def _hold(actuation: str, gravity: bool, cross: bool, seconds: float = 2.0):
    """Zero controller output; the feed-forwards alone act on the analytic plant, from rest at pitch 0.3."""
    p = dataclasses.replace(P, B2_pitch=0.0, B2_yaw=0.0)
    psi = 0.3
    if actuation == "rotor":  # rotors spun up at the trim, as a real start from hover would be
        tau1 = main_rotor_for_moment(p, p.Mg * math.sin(psi))
        initial = InitialState(
            yaw=0.0,
            pitch=psi,
            main_rotor=tau1,
            tail_rotor=tail_rotor_for_moment(p, p.kc * tau1),
            cross_reaction=p.kc * tau1,
        )
    else:
        initial = InitialState(yaw=0.0, pitch=psi)
    plant = AnalyticPlant(p, actuation, DT, friction="none")
    plant.reset(initial)
    act = make_actuation(actuation, p, p.I2, p.I1, gravity=gravity, cross_reaction=cross, dt=DT, initial=initial)
    for _ in range(round(seconds / DT)):
        yaw, pitch, _, _ = plant.observe()
        u_tail, u_main, _, _ = act.apply(0.0, 0.0, pitch)
        plant.step(u_tail, u_main, DT)
    yaw, pitch, _, _ = plant.observe()
    return yaw, pitch - psi


def test_with_both_feed_forwards_the_beam_stays_at_its_equilibrium_rotor():
    # from the trim the rotors stay spun up: every term is constant and cancels to rounding
    yaw, dpitch = _hold("rotor", gravity=True, cross=True)
    assert abs(yaw) < 1e-11 and abs(dpitch) < 1e-11


def test_with_both_feed_forwards_the_beam_stays_at_its_equilibrium_torque(monkeypatch):
    # The main rotor jumps to the gravity trim at t = 0 and MR relaxes over Tp = 2 s. The tail holds the
    # mean of MR over each step, so the impulses cancel and yaw rate stays 0; within a step yaw moves by
    # MR' h^3 / (12 I2), which sums to O(h^2): halving the control period divides the drift by 4.
    yaw, dpitch = _hold("torque", gravity=True, cross=True)
    assert abs(yaw) < 1e-7 and abs(dpitch) < 1e-8  # (pitch: the within-step yaw rate's gyroscopic moment)
    monkeypatch.setattr(sys.modules[__name__], "DT", DT / 2)
    yaw_half, _ = _hold("torque", gravity=True, cross=True)
    assert 3.5 < yaw / yaw_half < 4.5


@pytest.mark.parametrize("actuation", ["torque", "rotor"])
def test_without_the_cross_reaction_feed_forward_yaw_is_pushed_away(actuation):
    yaw, _ = _hold(actuation, gravity=True, cross=False)
    assert abs(yaw) > 1.0  # (pitch moves too: the yaw rate's gyroscopic moment)


def test_without_the_gravity_feed_forward_the_beam_falls():
    _, dpitch = _hold("torque", gravity=False, cross=True)
    assert dpitch < -0.2


# ---- the actuation's models against the analytic plant ----
def test_motor_and_cross_reaction_models_follow_the_analytic_plant():
    rng = np.random.default_rng(7)
    plant = AnalyticPlant(P, "rotor", DT, friction="none")
    start = InitialState(yaw=0.0, pitch=0.0, main_rotor=0.4, tail_rotor=-0.2, cross_reaction=-0.05)
    plant.reset(start)
    cross = CrossReactionModel(P, True, DT, start)
    main = MotorModel(P.main_motor_gain, P.main_motor_lag, DT, start.main_rotor)
    tail = MotorModel(P.tail_motor_gain, P.tail_motor_lag, DT, start.tail_rotor)
    worst = 0.0
    for u_main, u_tail in rng.uniform(-2.5, 2.5, size=(300, 2)).repeat(10, axis=0):  # held 10 ms each
        tau2, tau1, mr = plant.internal()
        worst = max(worst, abs(tau1 - main.tau), abs(tau2 - tail.tau), abs(mr - cross.mr), abs(tau1 - cross.tau1))
        plant.step(u_tail, u_main, DT)
        main.advance(u_main)
        tail.advance(u_tail)
        cross.advance(u_main)
    assert worst < 1e-12  # exact propagation against RK4 on the same linear lags


def test_the_actuations_own_state_follows_the_analytic_plant_it_drives():
    """The rotor actuation with every addition on (kernels/actuation.py): the motors' and the
    cross-reaction model's state it carries equals the plant's rotors and MR at every sample, the voltages
    being its own (saturated ones included)."""
    rng = np.random.default_rng(8)
    plant = AnalyticPlant(P, "rotor", DT, friction="none")
    start = InitialState(main_rotor=0.3, tail_rotor=-0.1, cross_reaction=0.02)
    plant.reset(start)
    act = make_actuation("rotor", P, 0.02, 0.07, gravity=True, cross_reaction=True, dt=DT,
                         lag_compensation=0.3, initial=start)  # fmt: skip
    worst, saturated = 0.0, 0
    for v_yaw, v_pitch in rng.normal(0, 40, size=(200, 2)).repeat(5, axis=0):
        tau2, tau1, mr = plant.internal()
        main_tau, tail_tau, cr_tau1, cr_lag = act.state
        kc, t0, tp = P.kc, P.T0, P.Tp
        predicted_mr = kc * t0 / tp * cr_tau1 + kc * (1 - t0 / tp) * cr_lag
        worst = max(worst, abs(tau1 - main_tau), abs(tau2 - tail_tau), abs(tau1 - cr_tau1), abs(mr - predicted_mr))
        u_tail, u_main, sat_tail, sat_main = act.apply(v_yaw, v_pitch, plant.observe()[1])
        saturated += sat_tail + sat_main
        plant.step(u_tail, u_main, DT)
    assert saturated > 50  # the limits were reached, and the models followed through them
    assert worst < 1e-12


def test_the_cross_reaction_mean_over_a_step_is_the_plants_mean():
    # MR over one step under a held voltage, integrated finely from the plant, against the closed form
    start = InitialState(yaw=0.0, pitch=0.0, main_rotor=0.4, cross_reaction=-0.05)
    for rotor in (True, False):
        cross = CrossReactionModel(P, rotor, 0.05, start)
        plant = AnalyticPlant(P, "rotor" if rotor else "torque", 1e-5, friction="none")
        plant.reset(start)
        u = 2.0 if rotor else 0.1
        samples = []
        for _ in range(5000):
            plant.step(0.0, u, 1e-5)
            samples.append(plant.internal()[2])
        # MR just after t = 0 (after the lead term's jump), extrapolated, then the trapezoid rule: O(h^2)
        mr = np.array([2 * samples[0] - samples[1], *samples])
        plant_mean = np.sum(mr[1:] + mr[:-1]) / 2 / 5000
        assert cross.mean_over_step(u) == pytest.approx(plant_mean, abs=1e-10)


# ---- MuJoCo's smooth friction ----
@pytest.mark.parametrize("axis", ["yaw", "pitch"])
def test_mujoco_smooth_coulomb_friction_decelerates_at_b2_over_i(axis):
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant

    p = dataclasses.replace(P, B1_yaw=0.0, B1_pitch=0.0, B2_pitch=0.05, Mg=0.0)  # stops within the joint range
    plant = MujocoPlant(p, "torque", DT, friction="smooth", friction_velocity=1e-3)
    v0 = 0.5
    plant.reset(InitialState(yaw=0.0, pitch=0.0, **{f"{axis}_rate": v0}))
    decel = (p.B2_yaw / p.I2) if axis == "yaw" else (p.B2_pitch / p.I1)
    seconds = 0.5 * v0 / decel  # half-way to rest, tanh(v/v_s) = 1 to 1e-100
    for _ in range(round(seconds / DT)):
        plant.step(0.0, 0.0, DT)
    rate = plant.observe()[2 if axis == "yaw" else 3]
    assert rate == pytest.approx(v0 - decel * seconds, rel=1e-9)


# ---- one definition of each formula: the hot-path copies are pinned to rotor.py ----
def test_the_inlined_moment_curves_and_inverses_equal_rotor_py():
    from smpid_mujoco.kernels.mujoco_inputs import mean_moment as _mean_moment
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant

    plant = AnalyticPlant(P, "rotor", DT)
    for tau in (-3.0, -0.4, 0.0, 1e-9, 0.7, 2.5):
        m1, m2, *_ = plant.rotor_terms(tau, -tau, 0.0, 0.0, 0.0)
        assert (m1, m2) == (moment_curve(tau, P.a1, P.b1), moment_curve(-tau, P.a2, P.b2))
        # no decay over the step: the Simpson mean is the curve at the held value
        assert _mean_moment(tau, tau, 1.0, 1.0, 1.0, P.a1, P.b1) == pytest.approx(moment_curve(tau, P.a1, P.b1))
    m = MujocoPlant(P, "torque", DT)
    for m_tail, m_main in ((0.01, 0.3), (-0.2, -0.05), (0.0, 0.0)):
        m.step(m_tail, m_main, DT)
        tau2, tau1, _ = m.internal()
        assert (tau2, tau1) == (tail_rotor_for_moment(P, m_tail), main_rotor_for_moment(P, m_main))


def test_on_mujoco_the_feed_forwards_leave_only_the_tail_levers_cos_pitch():
    # From the rotor trim at pitch 0.3 with both feed-forwards and no controller output, MuJoCo's beam holds
    # its pitch (gravity is Mg sin(pitch) there too), but its tail thrust reaches yaw through the lever
    # l_t cos(pitch): the tail moment the standard model asks for, MR, acts as MR cos(pitch). Yaw then
    # accelerates at MR (cos(pitch) - 1) / M11(pitch), M11 the multibody's yaw inertia at that pitch.
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant
    from smpid_mujoco.plants.rigid import RigidBodyPlant

    p = dataclasses.replace(P, B1_yaw=0.0, B1_pitch=0.0, Kgy=0.0)
    psi = 0.3
    tau1 = main_rotor_for_moment(p, p.Mg * math.sin(psi))
    mr = p.kc * tau1
    initial = InitialState(
        yaw=0.0, pitch=psi, main_rotor=tau1, tail_rotor=tail_rotor_for_moment(p, mr), cross_reaction=mr
    )
    plant = MujocoPlant(p, "rotor", DT, friction="none")
    plant.reset(initial)
    act = make_actuation("rotor", p, p.I2, p.I1, gravity=True, cross_reaction=True, dt=DT, initial=initial)
    seconds = 0.25
    for _ in range(round(seconds / DT)):
        yaw, pitch, _, _ = plant.observe()
        u_tail, u_main, _, _ = act.apply(0.0, 0.0, pitch)
        plant.step(u_tail, u_main, DT)
    yaw, pitch, _, _ = plant.observe()
    m11 = RigidBodyPlant(p, "rotor", DT, friction="none").geometry(psi)[0]
    accel = mr * (math.cos(psi) - 1.0) / m11
    # over a quarter second the yaw rate's centrifugal moment moves pitch by ~5e-6 rad (it grows as t^4)
    assert yaw == pytest.approx(0.5 * accel * seconds**2, rel=1e-5)
    assert abs(pitch - psi) < 1e-5
