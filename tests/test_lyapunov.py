"""The paper's theorem on the paper's own plant (second-order), and why eq. (15)'s printed sign is wrong.

V = s^2/2 + sum_j (k^_j - k_j)^2 / (2 gamma_j), with the plant's true kp, kd, ki
(paper eq. 13; docs/controller.md). In continuous time V' <= -k|s| when
|g| <= rho and |L| <= Lm. Sampled at Ts with u held, V may rise only when s
crosses zero inside a sample: by at most (|s'| Ts)^2/2, i.e. O(Ts^2).
The built-in ``second-order`` scenario meets the assumptions: |g| <= 0.5 <= rho = 1,
ki = 0 and |L| = |kp*xd1| = 2*0.4 <= Lm = 1.
"""

import numpy as np
import pytest
from conftest import scenario

from smpid_mujoco.engines.loop import simulate

AXES = ("yaw", "pitch")


def lyapunov(tr, sc, axis):
    true = getattr(sc.second_order, axis)
    c = getattr(sc.controller, axis)
    return (
        0.5 * tr[f"s_{axis}"] ** 2
        + (tr[f"kp_{axis}"] - true.kp) ** 2 / (2 * c.gamma_p)
        + (tr[f"kd_{axis}"] - true.kd) ** 2 / (2 * c.gamma_d)
        + (tr[f"ki_{axis}"] - true.ki) ** 2 / (2 * c.gamma_i)
    )


def gain_error(tr, sc, axis):
    return lyapunov(tr, sc, axis) - 0.5 * tr[f"s_{axis}"] ** 2


def run(ts, sign="lyapunov"):
    ax = {"update_sign": sign}
    sc = scenario(
        "second-order", f"run.control_period={ts}", f"run.physics_step={ts}", controller={"yaw": ax, "pitch": ax}
    )
    return sc, simulate(sc)


@pytest.fixture(scope="module")
def runs():
    return {ts: run(ts) for ts in (1e-3, 5e-4)}


def test_assumptions_of_the_theorem_hold_in_the_scenario():
    sc = scenario("second-order")
    for axis in AXES:
        plant, ctrl, ref = getattr(sc.second_order, axis), getattr(sc.controller, axis), getattr(sc.reference, axis)
        assert plant.g_amp <= ctrl.rho
        assert plant.ki == 0.0 and abs(plant.kp * ref.setpoint) <= ctrl.lm


@pytest.mark.parametrize("axis", AXES)
def test_lyapunov_function_never_rises_by_more_than_order_ts_squared(runs, axis):
    rises = {}
    for ts, (sc, tr) in runs.items():
        assert tr.diverged is None
        dv = np.diff(lyapunov(tr, sc, axis))
        c = getattr(sc.controller, axis)
        # |s'| <= K + |g| + |L| + |sum k~ e| with K = k + rho + Lm; a generous bound of
        # the pre-factor is (2K)^2/2 with K = 3 rad/s^2: 18. Measured: about 10.
        assert dv.max() <= 0.5 * (2 * (c.k + c.rho + c.lm)) ** 2 * ts**2
        rises[ts] = dv.max()
    # and the bound scales as Ts^2: halving Ts quarters the largest rise
    assert rises[1e-3] / rises[5e-4] == pytest.approx(4.0, rel=0.25)


@pytest.mark.parametrize("axis", AXES)
def test_lyapunov_function_ends_well_below_its_start_and_the_error_vanishes(runs, axis):
    sc, tr = runs[1e-3]
    v = lyapunov(tr, sc, axis)
    assert v[-1] < 0.75 * v[0]
    assert abs(tr[f"s_{axis}"][-1000:]).max() < 0.01  # on the sliding surface, within K*Ts
    e = tr[f"{axis}_ref"] - tr[axis]
    assert abs(e[-1000:]).max() < 2e-5  # last second; E'' + 2 lam E' + lam^2 E = 0 on s = 0
    assert abs(e[0]) > 0.099  # it started 0.1 or 0.2 rad away


@pytest.mark.parametrize("axis", AXES)
def test_printed_update_sign_makes_the_lyapunov_function_rise(axis):
    # With k^' = -gamma*s*e (the scan's eq. 15) V' = ... - 2*s*sum(k~*e): not sign-definite.
    # V then rises at a finite *rate*: its largest one-sample rise shrinks like Ts, not Ts^2,
    # and the gain errors end larger than they started: the estimates drift away from the truth.
    rises = {}
    for ts in (1e-3, 5e-4):
        sc, tr = run(ts, sign="printed")
        dv = np.diff(lyapunov(tr, sc, axis))
        rises[ts] = dv.max()
        c = getattr(sc.controller, axis)
        assert rises[ts] > 100 * 0.5 * (2 * (c.k + c.rho + c.lm)) ** 2 * ts**2
        ge = gain_error(tr, sc, axis)
        assert ge[-1] > 1.05 * ge[0]
    assert rises[1e-3] / rises[5e-4] == pytest.approx(2.0, rel=0.2)
