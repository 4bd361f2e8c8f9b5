"""The reported metrics on synthetic signals whose answers are known in closed form."""

import math

import numpy as np
import pytest

from smpid_mujoco.summary import summary
from smpid_mujoco.trajectory import Trajectory


def trajectory(t, dt, yaw, yaw_ref, u_tail, pitch=None, pitch_ref=None, u_main=None, sat_tail=None) -> Trajectory:
    zeros = np.zeros_like(t)
    arrays = {
        "sat_tail": zeros if sat_tail is None else sat_tail,
        "sat_main": zeros,
        "t": t,
        "yaw": yaw,
        "yaw_ref": yaw_ref,
        "u_tail": u_tail,
        "pitch": zeros if pitch is None else pitch,
        "pitch_ref": zeros if pitch_ref is None else pitch_ref,
        "u_main": zeros if u_main is None else u_main,
    }
    for g in ("kp", "kd", "ki"):
        arrays[f"{g}_yaw"] = np.full_like(t, 2.0)
        arrays[f"{g}_pitch"] = np.full_like(t, np.nan)
    return Trajectory(arrays, {"scenario": {"run": {"control_period": dt}}})


DT, T, TAU = 1e-3, 10.0, 0.5
t = np.arange(round(T / DT)) * DT


def test_first_order_step_response():
    # y = 1 - exp(-t/tau): e = exp(-t/tau), monotone (no overshoot), inside 2 % from tau*ln(50) on
    e = np.exp(-t / TAU)
    m = summary(trajectory(t, DT, 1.0 - e, np.ones_like(t), np.zeros_like(t)))["yaw"]
    assert m["overshoot_pct"] == 0.0
    assert m["settling_time_2pct"] == pytest.approx(math.ceil(TAU * math.log(50.0) / DT) * DT, abs=1e-12)
    # rectangle rule of a geometric series: sum exp(-n dt/tau) dt = dt / (1 - exp(-dt/tau))
    assert m["iae"] == pytest.approx(DT / (1.0 - math.exp(-DT / TAU)), rel=1e-6)
    assert m["ise"] == pytest.approx(DT / (1.0 - math.exp(-2.0 * DT / TAU)), rel=1e-6)
    assert m["iae"] == pytest.approx(TAU, abs=DT) and m["ise"] == pytest.approx(TAU / 2, abs=DT)  # the integrals
    assert m["final_error"] == pytest.approx(math.exp(-t[-1] / TAU), rel=1e-12)
    assert m["max_error_last_1s"] == pytest.approx(math.exp(-(t[-1] - 1.0 + DT) / TAU), rel=1e-9)
    assert (m["kp"], m["kd"], m["ki"]) == (2.0, 2.0, 2.0)


@pytest.mark.parametrize("start, target", [(0.0, 0.4), (0.5, 0.1)])  # up and down
def test_underdamped_step_overshoot_is_exp_of_minus_pi_zeta(start, target):
    zeta, wn, dt = 0.3, 5.0, 1e-5
    tt = np.arange(round(6.0 / dt)) * dt
    wd = wn * math.sqrt(1 - zeta**2)
    unit = 1 - np.exp(-zeta * wn * tt) * (np.cos(wd * tt) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tt))
    y = start + (target - start) * unit
    m = summary(trajectory(tt, dt, y, np.full_like(tt, target), np.zeros_like(tt)))["yaw"]
    assert m["overshoot_pct"] == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-6)


def test_a_run_that_never_settles_has_no_settling_time():
    y = 0.5 * np.sin(t)  # around a set-point of 0: |e| leaves any band until the end
    hold = np.full_like(t, 0.2)  # at its set-point throughout: settled from t = 0
    m = summary(trajectory(t, DT, y, np.zeros_like(t), np.zeros_like(t), pitch=hold, pitch_ref=hold))
    assert m["yaw"]["settling_time_2pct"] is None
    assert m["pitch"]["settling_time_2pct"] == 0.0 and m["pitch"]["overshoot_pct"] == 0.0


def test_control_effort_and_chattering_of_known_signals():
    f, a = 7.0, 0.3
    sine = a * np.sin(2 * np.pi * f * t)  # 70 whole periods
    square = np.sign(np.sin(2 * np.pi * f * t + 0.1))  # no sample at a zero crossing
    m = summary(trajectory(t, DT, np.zeros_like(t), np.zeros_like(t), sine, u_main=square))
    assert m["yaw"]["rms_control"] == pytest.approx(a / math.sqrt(2), rel=1e-12)
    assert m["yaw"]["peak_control"] == pytest.approx(a, rel=1e-3)
    # a square wave of f Hz changes sign 2f times a second
    crossings = np.floor(2 * f * t[-1] + 0.1 / math.pi) - np.floor(0.1 / math.pi)
    assert m["pitch"]["chattering"] == pytest.approx(crossings / T, rel=1e-12)
    assert m["pitch"]["chattering"] == pytest.approx(2 * f, rel=1e-2)
    assert m["pitch"]["kp"] is None  # NaN gains (an open-loop replay) are reported as absent
    # total variation per second: a sine of amplitude a travels 4a a period (f periods a second); the
    # square wave 2 at each of its crossings (the samples miss the sine's peaks: (pi f dt)^2 / 2 = 2.4e-4 of it)
    assert m["yaw"]["total_variation"] == pytest.approx(4 * a * f, rel=4e-4)
    assert m["pitch"]["total_variation"] == pytest.approx(2 * crossings / T, rel=1e-12)


def test_the_saturated_fraction_is_the_share_of_rows_saturated():
    sat = (t >= 2.5).astype(float)  # saturated over the last three quarters of the run
    m = summary(trajectory(t, DT, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), sat_tail=sat))
    assert m["yaw"]["saturated_fraction"] == 0.75 and m["pitch"]["saturated_fraction"] == 0.0


def test_no_rows_give_no_numbers():
    empty = np.zeros(0)
    m = summary(trajectory(empty, DT, empty, empty, empty))
    assert all(v is None for v in m["yaw"].values())


def test_the_judge_settles_where_both_errors_stay_inside_the_tolerance_and_doubles_it():
    from smpid_mujoco.campaign.run import judge
    from smpid_mujoco.campaign.spec import Success

    e = 0.1 * np.exp(-t / TAU)  # yaw's error; pitch on its reference throughout
    tr = trajectory(t, DT, 1.0 - e, np.ones_like(t), np.zeros_like(t))
    # |e| <= 0.01 from tau ln 10 on (the first sample there); 0.02 from tau ln 5
    v = judge(tr, Success(tolerance=0.01, settle_by=1.0, unsaturated_last=0.0), T)
    assert v["settling_time"] == pytest.approx(math.ceil(TAU * math.log(10.0) / DT) * DT, abs=1e-12)
    # from 1 s on the worst error is 0.1 exp(-2) = 0.0135: outside 0.01, inside twice it
    assert v["max_error_after_settle"] == pytest.approx(0.1 * math.exp(-1.0 / TAU), rel=1e-12)
    assert (v["success"], v["success_2x"]) == (False, True)
    # from 0.7 s on it is 0.1 exp(-1.4) = 0.0247: outside twice the tolerance (inside three times it)
    v = judge(tr, Success(tolerance=0.01, settle_by=0.7, unsaturated_last=0.0), T)
    assert v["max_error_after_settle"] == pytest.approx(0.1 * math.exp(-1.4), rel=1e-3)
    assert (v["success"], v["success_2x"]) == (False, False)
    tr.meta["diverged"] = {"time": 5.0, "reason": "left its bounds"}
    v = judge(tr, Success(tolerance=0.01, settle_by=1.0, unsaturated_last=0.0), T)
    assert (v["success"], v["success_2x"], v["settling_time"]) == (False, False, None)
