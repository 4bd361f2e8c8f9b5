"""The discrete sliding-mode self-tuning PID: its law sample by sample, and each option."""

import numpy as np
import pytest
from conftest import scenario

from smpid_mujoco.control.controller import SlidingModePID
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.schema import AxisControllerConfig

DT = 1e-3


def test_first_sample_is_the_law_by_hand():
    # Paper's pitch axis at t = 0: e1 = 0.3 - 0.5 = -0.2, e2 = 0, E = 0, so s = 2*30*(-0.2) = -12 and
    # u = 5*(-0.2) + 0 + 0 + 0 + 2*30*0 + 30^2*(-0.2) + (1 + 1 + 1)*sgn(-12) = -1 - 180 - 3.
    c = SlidingModePID(AxisControllerConfig(), DT)
    assert c.output(0.3, 0.0, 0.0, 0.5, 0.0) == pytest.approx(-184.0, rel=1e-15)
    assert c.s == pytest.approx(-12.0, rel=1e-15)
    c.update()
    # k^' = +gamma*s*e: kp += dt*s*e1 = 1e-3*(-12)*(-0.2); kd, ki unchanged (e2 = E = 0); E += dt*e1
    assert (c.kp, c.kd, c.ki, c.E) == pytest.approx((5.0 + 2.4e-3, 5.0, 5.0, -2e-4), rel=1e-15)


def test_options_one_sample_by_hand():
    cfg = AxisControllerConfig(
        lam=2.0,
        k=0.5,
        rho=0.25,
        lm=0.0,
        lm_mode="eq23",
        kp0=1.0,
        kd0=2.0,
        ki0=3.0,
        gamma_p=2.0,
        gamma_d=3.0,
        gamma_i=4.0,
        boundary_layer=10.0,
        sigma=0.5,
        projection=True,
        kp_range=(-5.0, 5.0),
        kd_range=(-1.0, 2.001),
        ki_range=(0.0, 7.0),
    )
    c = SlidingModePID(cfg, DT)
    c.E = 0.1
    c.ref_integral = 0.4
    xd1, xd2, xd2d, x1, x2 = 0.3, 0.2, -0.1, 0.1, -0.3
    e1, e2, E = 0.2, 0.5, 0.1
    s = e2 + 2 * 2.0 * e1 + 4.0 * E
    lm = 5.0 * abs(xd1) + 2.001 * abs(xd2) + 7.0 * 0.4  # eq. (23) from the interval bounds
    u = 1.0 * e1 + 2.0 * e2 + 3.0 * E + xd2d + 2 * 2.0 * e2 + 4.0 * e1 + (0.5 + 0.25 + lm) * s / 10.0
    assert c.output(xd1, xd2, xd2d, x1, x2) == pytest.approx(u, rel=1e-14)
    assert c.lm == pytest.approx(lm, rel=1e-15)
    c.update()
    assert c.kp == pytest.approx(1.0 + DT * 2.0 * (s * e1 - 0.5 * 0.0), rel=1e-14)
    assert c.kd == 2.001  # 2 + dt*3*(s*e2) = 2.0042 is projected onto the interval's top
    assert c.ki == pytest.approx(3.0 + DT * 4.0 * (s * E), rel=1e-14)
    assert c.E == pytest.approx(0.1 + DT * e1, rel=1e-14)


def test_conditional_integration_freezes_integral_and_gains_while_saturated():
    c = SlidingModePID(AxisControllerConfig(conditional_integration=True), DT)
    c.output(0.3, 0.0, 0.0, 0.5, 0.0)
    c.update(saturated=True)
    assert (c.kp, c.kd, c.ki, c.E) == (5.0, 5.0, 5.0, 0.0)
    c.update(saturated=False)
    assert c.E == pytest.approx(-2e-4, rel=1e-15)


def test_dead_zone_stops_adaptation_inside_it():
    c = SlidingModePID(AxisControllerConfig(dead_zone=13.0), DT)
    c.output(0.3, 0.0, 0.0, 0.5, 0.0)  # |s| = 12 < 13
    c.update()
    assert (c.kp, c.kd, c.ki) == (5.0, 5.0, 5.0)


def test_projection_keeps_estimates_in_their_intervals_over_a_run():
    ax = {"projection": True, "kp_range": [4.0, 5.5], "kd_range": [4.5, 6.0], "ki_range": [4.9, 5.2]}
    sc = scenario("paper", controller={"yaw": ax, "pitch": ax})
    tr = simulate(sc)
    for axis in ("yaw", "pitch"):
        for g, (lo, hi) in (("kp", (4.0, 5.5)), ("kd", (4.5, 6.0)), ("ki", (4.9, 5.2))):
            v = tr[f"{g}_{axis}"]
            assert v.min() >= lo and v.max() <= hi
    assert tr["ki_yaw"].max() == 5.2  # without projection ki_yaw climbs past 30 (test_paper_scenario)


def test_eq23_bound_grows_with_the_reference_integral():
    sc = scenario("paper", 'controller.pitch.lm_mode="eq23"', "run.duration=2.0")
    tr = simulate(sc)
    # constant xd1 = 0.3: Lm(t_n) = 20*0.3 + 20*0 + 20*0.3*t_n (intervals [-20, 20])
    assert np.allclose(tr["lm_pitch"], 20 * 0.3 + 20 * 0.3 * tr["t"], rtol=1e-12, atol=1e-12)
    assert np.all(tr["lm_yaw"] == 1.0)


def test_boundary_layer_ends_chattering_on_the_second_order_plant():
    ax = {"boundary_layer": 0.5}
    plain = simulate(scenario("second-order"))
    smooth = simulate(scenario("second-order", controller={"yaw": ax, "pitch": ax}))
    last = plain["t"] >= 5.0

    def flips(tr, u):
        return np.count_nonzero(np.diff(np.sign(tr[u][last])) != 0)

    for axis, u in (("yaw", "u_tail"), ("pitch", "u_main")):
        assert flips(plain, u) > 1000  # sgn(s) sampled at 1 ms: a switch every few samples
        assert flips(smooth, u) <= 10  # inside the layer u is continuous: only g's own zero crossings
        assert np.abs(smooth[f"s_{axis}"][last]).max() < 0.5


def test_the_boundary_layer_baseline_does_not_adapt_inside_its_layer():
    """The boundary-layer baseline (phi = 0.1 rad/s): inside |s| < phi its switching term is s/phi and its
    gains stay where they are; outside, they move by dt gamma s e (the Lyapunov sign) and the switch is +-1."""
    from smpid_mujoco.control.controller import make_axis_controller
    from smpid_mujoco.schema import AxisControllerConfig

    c = AxisControllerConfig(lam=2.0, gamma_p=3.0, gamma_d=5.0, gamma_i=7.0, boundary_layer=0.1)
    dt = 1e-3
    inside = make_axis_controller("boundary-layer", c, dt)
    u = inside.output(0.01, 0.0, 0.0, 0.0, 0.0)  # e1 = 0.01, e2 = 0, E = 0: s = 2 lam e1 = 0.04 < phi
    assert inside.s == pytest.approx(0.04, rel=1e-12)
    gains = (inside.kp, inside.kd, inside.ki)
    u_r = c.lam**2 * 0.01 + (c.k + c.rho + c.lm) * 0.04 / 0.1  # the saturated switch is s / phi
    assert u == pytest.approx(c.kp0 * 0.01 + u_r, rel=1e-12)
    inside.update()
    assert (inside.kp, inside.kd, inside.ki) == gains
    outside = make_axis_controller("boundary-layer", c, dt)
    outside.output(0.2, 0.0, 0.0, 0.0, 0.0)  # s = 0.8 > phi
    outside.update()
    assert outside.kp == pytest.approx(c.kp0 + dt * c.gamma_p * 0.8 * 0.2, rel=1e-12)
