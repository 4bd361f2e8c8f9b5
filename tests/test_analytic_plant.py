"""The standard nonlinear TRMS model (trms-model.md) as integrated by AnalyticPlant."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from smpid_mujoco.params import TRMSParams
from smpid_mujoco.plants import AnalyticPlant, InitialState
from smpid_mujoco.rotor import trim

P = TRMSParams()
H = 1e-3
FRICTIONLESS = dataclasses.replace(P, B1_pitch=0.0, B2_pitch=0.0, B1_yaw=0.0, B2_yaw=0.0)


def run_open_loop(plant, u_tail, u_main, seconds, dt=H):
    """Yaw, pitch and rates sampled every dt under constant inputs."""
    out = [plant.observe()]
    for _ in range(round(seconds / dt)):
        plant.step(u_tail, u_main, dt)
        out.append(plant.observe())
    return np.array(out)  # columns yaw, pitch, yaw_rate, pitch_rate


# With sgn friction a rounding-level velocity (1e-18 rad/s) meets the full
# Coulomb moment, which RK4 turns into a stick-slip chatter of order 1e-8 rad
# over 5 s; without Coulomb friction the beam holds to rounding.
@pytest.mark.parametrize("friction, hold_tol", [("none", 1e-12), ("sign", 1e-7)])
@pytest.mark.parametrize("pitch_deg", [-20.0, 0.0, 10.0, 20.0])
def test_trim_voltages_give_zero_acceleration(pitch_deg, friction, hold_tol):
    psi = math.radians(pitch_deg)
    u2, u1 = trim(P, psi)
    tau1, tau2 = u1 * P.main_motor_gain, u2 * P.tail_motor_gain
    plant = AnalyticPlant(P, "rotor", H, friction=friction)
    x = (psi, 0.0, 0.3, 0.0, tau1, tau2, P.kc * tau1)
    # Rounding only: the accelerations are sums of terms of order 5 rad/s^2.
    assert np.max(np.abs(plant.derivatives(x, u1, u2))) < 1e-13
    plant.reset(InitialState(yaw=0.3, pitch=psi, main_rotor=tau1, tail_rotor=tau2, cross_reaction=P.kc * tau1))
    traj = run_open_loop(plant, u2, u1, 5.0, dt=0.1)
    assert np.max(np.abs(traj[:, 1] - psi)) < hold_tol
    assert np.max(np.abs(traj[:, 0] - 0.3)) < hold_tol


def _upward_zero_crossings(t, x):
    i = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


@pytest.mark.parametrize("amplitude", [0.01, 0.5])
def test_frictionless_pitch_oscillates_at_the_pendulum_frequency(amplitude):
    plant = AnalyticPlant(FRICTIONLESS, "rotor", H, friction="none")
    plant.reset(InitialState(yaw=0.0, pitch=amplitude))
    traj = run_open_loop(plant, 0.0, 0.0, 30.0)
    t = np.arange(len(traj)) * H
    crossings = _upward_zero_crossings(t, traj[:, 1])
    period = np.mean(np.diff(crossings))
    w0 = math.sqrt(P.Mg / P.I1)
    exact_period = 4.0 * ellipk(math.sin(amplitude / 2) ** 2) / w0  # large-amplitude pendulum
    assert period == pytest.approx(exact_period, rel=1e-6)
    if amplitude <= 0.01:  # small-angle: sqrt(Mg/I1) itself, to the amplitude correction
        assert 2 * math.pi / period == pytest.approx(w0, rel=1e-5)


def test_frictionless_energy_is_conserved():
    plant = AnalyticPlant(FRICTIONLESS, "rotor", H, friction="none")
    plant.reset(InitialState(yaw=0.0, pitch=0.8, yaw_rate=0.5, pitch_rate=-0.3))
    traj = run_open_loop(plant, 0.0, 0.0, 20.0)
    yaw_rate, pitch, pitch_rate = traj[:, 2], traj[:, 1], traj[:, 3]
    energy = 0.5 * P.I1 * pitch_rate**2 + P.Mg * (1 - np.cos(pitch)) + 0.5 * P.I2 * yaw_rate**2
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-9
    assert np.ptp(pitch) > 1.0  # it really swung


def _reference_rhs(p: TRMSParams, v_s: float):
    """trms-model.md, equations as written, with sgn(v) -> tanh(v/v_s); independent of the plant code."""

    def rhs(_t, x, u1, u2):
        psi, dpsi, phi, dphi, tau1, tau2, mr = x
        dtau1 = (p.k1 * u1 - p.T10 * tau1) / p.T11
        dtau2 = (p.k2 * u2 - p.T20 * tau2) / p.T21
        m1 = p.a1 * tau1 * abs(tau1) + p.b1 * tau1
        m2 = p.a2 * tau2 * abs(tau2) + p.b2 * tau2
        ddpsi = (
            m1
            - p.Mg * np.sin(psi)
            - p.B1_pitch * dpsi
            - p.B2_pitch * np.tanh(dpsi / v_s)
            - p.Kgy * m1 * dphi * np.cos(psi)
        ) / p.I1
        dmr = (-mr + p.kc * tau1 + p.kc * p.T0 * dtau1) / p.Tp
        ddphi = (m2 - p.B1_yaw * dphi - p.B2_yaw * np.tanh(dphi / v_s) - mr) / p.I2
        return [dpsi, ddpsi, dphi, ddphi, dtau1, dtau2, dmr]

    return rhs


def test_rk4_plant_agrees_with_dop853_on_an_open_loop_voltage_profile():
    v_s = 0.05
    segments = [
        (1.2, 0.4),
        (2.0, -1.0),
        (0.3, 2.0),
        (-0.8, 1.5),
        (1.5, -2.5),
        (2.5, 0.0),
        (0.9, -1.8),
        (-2.0, 1.0),
        (1.0, 2.5),
        (0.6, -0.6),
    ]
    hold = 0.5
    plant = AnalyticPlant(P, "rotor", H, friction="smooth", friction_velocity=v_s)
    x0 = InitialState(yaw=0.1, pitch=-0.2)
    plant.reset(x0)
    y = [x0.pitch, 0.0, x0.yaw, 0.0, 0.0, 0.0, 0.0]
    rhs = _reference_rhs(P, v_s)
    worst = 0.0
    for u1, u2 in segments:
        sol = solve_ivp(rhs, (0.0, hold), y, method="DOP853", rtol=1e-13, atol=1e-13, args=(u1, u2), dense_output=True)
        samples = np.linspace(0.0, hold, 51)[1:]
        for dt_prev, ts in zip(np.diff(np.concatenate(([0.0], samples))), samples):
            plant.step(u2, u1, round(dt_prev / H) * H)
            ref = sol.sol(ts)
            yaw, pitch, _, _ = plant.observe()
            worst = max(worst, abs(pitch - ref[0]), abs(yaw - ref[2]))
        y = sol.y[:, -1]
    assert abs(y[0]) + abs(y[2]) > 0.5  # the profile moved the beam
    assert worst <= 1e-8


def test_torque_mode_cross_reaction_is_the_lead_lag_step_response():
    # MR = kc (T0 s + 1)/(Tp s + 1) tau1; for a step of tau1 at t = 0 from rest,
    # MR(t) = kc tau1 (1 - (1 - T0/Tp) exp(-t/Tp)).
    plant = AnalyticPlant(P, "torque", H)
    plant.reset(InitialState(yaw=0.0, pitch=0.0))
    moment = 0.2
    for k in range(1, 4001):
        plant.step(0.0, moment, H)
        if k % 500 == 0:
            _, tau1, mr = plant.internal()
            t = k * H
            assert tau1 == pytest.approx(2 * moment / (P.b1 + math.sqrt(P.b1**2 + 4 * P.a1 * moment)), rel=1e-15)
            assert mr == pytest.approx(P.kc * tau1 * (1 - (1 - P.T0 / P.Tp) * math.exp(-t / P.Tp)), abs=1e-12)


def test_torque_mode_applies_the_commanded_moments_at_once():
    # From rest, level, frictionless: psi'' = M1/I1 and phi'' = (M2 - MR)/I2, where MR
    # has jumped to kc*T0/Tp*tau1 (the lead term). Over 1 ms gravity (psi ~ 1e-5 rad)
    # and the MR lag (h/Tp = 5e-4) change these by less than 1e-3 relative.
    plant = AnalyticPlant(FRICTIONLESS, "torque", H, friction="none")
    plant.reset(InitialState(yaw=0.0, pitch=0.0))
    m1, m2 = 0.05, 0.02
    plant.step(m2, m1, H)
    tau2, tau1, _ = plant.internal()
    _, _, yaw_rate, pitch_rate = plant.observe()
    mr0 = P.kc * P.T0 / P.Tp * tau1
    assert pitch_rate == pytest.approx(m1 / P.I1 * H, rel=1e-3)
    assert yaw_rate == pytest.approx((m2 - mr0) / P.I2 * H, rel=1e-3)
    assert plant.derivatives(plant.state, 0.0, 0.0)[4:6] == (0.0, 0.0)  # rotors held


def test_every_form_stops_the_beam_at_its_pitch_range():
    """The beam driven up against its mechanical stop (a pitch set-point beyond it): the analytic and rigid
    forms hold it exactly at params.pitch_range's high end with no rate into it (kernels.bounds.stop, an
    inelastic impact), as the MuJoCo form holds it by its pitch joint's limit (a soft constraint: within
    0.07 rad, and settling on it); an identified model's analytic form at its own range, as its MuJoCo
    form."""
    from smpid_mujoco.engines.loop import simulate
    from smpid_mujoco.scenarios import load

    up = {"run": {"duration": 1.5}, "reference": {"pitch": {"setpoint": 1.3}}}
    for kind in ("analytic", "rigid", "mujoco"):
        tr = simulate(load("paper", [up, {"plant": {"kind": kind}}]))
        high = 1.0  # TRMSParams.pitch_range
        reached = tr["pitch"] >= high - 1e-3
        assert reached.any(), kind
        if kind == "mujoco":
            assert tr["pitch"].max() < high + 0.07
        else:
            assert tr["pitch"].max() == high and np.all(tr["pitch_rate"][tr["pitch"] == high] <= 0.0)
    up = {"run": {"duration": 4.0}, "reference": {"pitch": {"setpoint": 2.5}}}
    peaks = {}
    for kind in ("analytic", "mujoco"):
        s = load("trms-rotor-models", [up, {"plant": {"kind": kind, "model": "tastemirov2017"}}])
        tr = simulate(s)
        rest = s.params.rest_pitch  # the run's pitch is from rest; the stops are above horizontal
        peaks[kind] = tr["pitch"].max() + rest
    assert peaks["analytic"] == pytest.approx(1.2, abs=1e-12)
    assert abs(peaks["mujoco"] - 1.2) < 0.01
