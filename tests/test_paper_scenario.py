"""The paper's scenario (section 4) on the analytic TRMS with ideal rotors."""

import numpy as np
import pytest

from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.params import TRMSParams
from smpid_mujoco.scenarios import load
from smpid_mujoco.summary import summary

P = TRMSParams()


@pytest.fixture(scope="module")
def paper():
    return simulate(load("paper", [{"plant": {"kind": "analytic"}}]))


def test_pitch_is_driven_to_the_setpoint(paper):
    e = paper["pitch_ref"] - paper["pitch"]
    assert paper.diverged is None and len(paper) == 10_000
    assert abs(e[-1]) < 1e-4
    assert np.abs(e[-1000:]).max() < 1e-4


def test_pitch_reaches_the_surface_in_the_time_the_reaching_law_allows(paper):
    # s(0) = 2*lam*e1(0) = -12 rad/s. Until s = 0, s' = -g - sum(k~ e) + K with K = 3: gravity
    # (Mg/I1 * sin 0.3 = 1.39 rad/s^2) helps, so |s| falls at about 4.4 rad/s^2: reaching near 2.7 s.
    s = paper["s_pitch"]
    reached = paper["t"][np.argmax(s > 0)]
    assert 2.4 < reached < 3.1
    assert np.abs(s[paper["t"] > 4.0]).max() < 0.01


def test_yaw_is_reported_honestly_it_never_reaches_the_surface(paper):
    # The main rotor's cross-reaction MR acts on yaw. The pitch input chatters (sgn(s) at 1 kHz),
    # and the lead term of MR passes each jump at once: |MR|/I2 reaches far more than the
    # switching gain K = k + rho + Lm = 3 rad/s^2. s_yaw never comes back to zero, the integral
    # gain ki keeps growing, and the yaw error is held (not removed) by the lam^2*e1 term.
    mr_accel = np.abs(paper["cross_reaction"]) / P.I2
    assert np.median(mr_accel[paper["t"] > 3.0]) > 3 * 3.0
    s = paper["s_yaw"]
    assert np.all(s[paper["t"] > 1.0] < -5.0)
    assert paper["ki_yaw"][-1] > 25.0
    e = paper["yaw_ref"] - paper["yaw"]
    assert 1e-3 < np.abs(e[-1000:]).max() < 1e-2
    m = summary(paper)["yaw"]
    assert m["final_error"] == e[-1] and m["settling_time_2pct"] is None


def test_control_inputs_are_nominal_inertia_times_controller_output(paper):
    assert np.array_equal(paper["u_main"], P.I1 * paper["v_pitch"])
    assert np.array_equal(paper["u_tail"], P.I2 * paper["v_yaw"])
    assert paper["u_main"][0] == pytest.approx(P.I1 * -184.0, rel=1e-15)
