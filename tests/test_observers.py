"""The observers (sensors.rate = kalman, eso; control/conditions.py, kernels/conditions.py) against their
own closed forms.

Both estimate (angle, rate, lumped disturbance) of an axis modelled as theta'' = v + d, v the commanded
acceleration held over a sample. On a plant that IS that model (exact zero-order-hold samples of a
double integrator with a constant disturbance), an observer's estimation error obeys the linear recursion
e_{n+1} = Phi (I - L C) e_n exactly, so by Cayley-Hamilton each component satisfies the recurrence of
that matrix's characteristic polynomial: for the ESO (mu + q)^3 with every pole at p = exp(-w_o h), a
closed form independent of the gains' formula. The Kalman gain is held to scipy's own solver of the
discrete algebraic Riccati equation (the project solves it by the doubling algorithm).
"""

import math

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from smpid_mujoco.control.conditions import Sensors, eso_gains, kalman_gain, observer_model
from smpid_mujoco.schema import SensorsConfig

H = 1e-3


def double_integrator(n, x0, rate0, d, v):
    """Exact samples of theta'' = v_k + d, v held over each sample: (angles, rates)."""
    phi, gamma = observer_model(H)
    x = np.array([x0, rate0, d])
    out = []
    for k in range(n):
        out.append(x.copy())
        x = phi @ x + gamma * v[k]
    return np.array(out)


def observe(config: SensorsConfig, truth: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The public Sensors object on the exact angles (both axes the same): its (angle, rate, disturbance)."""
    sensors = Sensors(config, 0.0, 0.0, H, len(truth))
    out = []
    for k, (angle, rate, _) in enumerate(truth):
        seen = sensors.measure(k, angle, angle, rate, rate)
        out.append((seen[0], seen[2], sensors.disturbances[0]))
        sensors.advance(v[k], v[k])
    return np.array(out)


@pytest.mark.parametrize(("h", "r", "sigma_a", "sigma_d"), [
    (1e-3, 1.2e-6, 0.1, 0.05), (1e-3, 1e-6, 5.0, 20.0), (1e-2, 1e-4, 0.3, 0.01), (1e-3, 1e-10, 1.0, 1.0),
])  # fmt: skip
def test_the_kalman_gain_solves_the_discrete_riccati_equation(h, r, sigma_a, sigma_d):
    phi, gamma = observer_model(h)
    Q = sigma_a**2 * np.outer(gamma, gamma)
    Q[2, 2] += sigma_d**2 * h
    C = np.array([[1.0, 0.0, 0.0]])
    P = solve_discrete_are(phi.T, C.T, Q, np.array([[r]]))
    expected = (P @ C.T / (C @ P @ C.T + r)).ravel()
    np.testing.assert_allclose(kalman_gain(h, r, sigma_a, sigma_d), expected, rtol=1e-8)


@pytest.mark.parametrize("bandwidth", [5.0, 30.0, 200.0])
def test_the_eso_error_has_every_pole_at_exp_minus_bandwidth_h(bandwidth):
    n = 400
    v = np.sin(np.arange(n) * 0.01) * 3.0
    truth = double_integrator(n, 0.2, -0.5, 1.7, v)  # a constant disturbance of 1.7 rad/s^2
    est = observe(SensorsConfig(rate="eso", eso_bandwidth=bandwidth), truth, v)
    e = truth - est
    p = math.exp(-bandwidth * H)
    # (lambda - p)^3 = lambda^3 - 3p lambda^2 + 3p^2 lambda - p^3: the error's recurrence, each component
    residual = e[3:] - 3 * p * e[2:-1] + 3 * p * p * e[1:-2] - p**3 * e[:-3]
    scale = np.max(np.abs(e), axis=0)
    right = np.max(np.abs(residual) / scale)
    assert right < 1e-9
    # and a pole 10 % off fails the same recurrence by orders of magnitude: the test sees the placement
    q = math.exp(-1.1 * bandwidth * H)
    wrong = e[3:] - 3 * q * e[2:-1] + 3 * q * q * e[1:-2] - q**3 * e[:-3]
    assert np.max(np.abs(wrong) / scale) > 1e3 * right


def test_the_kalman_filter_error_follows_its_own_closed_loop_matrix_and_vanishes():
    """Noise-free, on its own model, the Kalman filter's error obeys Phi (I - L C) (whose eigenvalues are
    inside the unit circle): the recurrence of its characteristic polynomial, and the estimate converges to
    the true angle, rate and disturbance."""
    cfg = SensorsConfig(rate="kalman", noise_yaw=1e-3, noise_pitch=1e-3)  # the gain from 1e-3 rad of noise
    L = np.array(kalman_gain(H, 1e-6, cfg.kalman_acceleration_noise, cfg.kalman_disturbance_drift))
    phi, _ = observer_model(H)
    M = phi @ (np.eye(3) - np.outer(L, [1.0, 0.0, 0.0]))
    c = np.poly(M)  # lambda^3 + c1 lambda^2 + c2 lambda + c3
    assert max(abs(np.linalg.eigvals(M))) < 1.0
    n = 20000
    v = np.cos(np.arange(n) * 0.003)
    truth = double_integrator(n, -0.1, 0.3, -0.8, v)
    sensors_cfg = SensorsConfig(rate="kalman", kalman_measurement_noise=1e-3)  # the same gain, no noise drawn
    est = observe(sensors_cfg, truth, v)
    e = truth - est
    residual = e[3:] + c[1] * e[2:-1] + c[2] * e[1:-2] + c[3] * e[:-3]
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(e))
    np.testing.assert_allclose(est[-1], truth[-1], atol=1e-6)


def test_the_eso_gains_are_the_closed_form_of_the_docstring():
    """A second derivation: L such that Phi (I - L C) has (lambda - p)^3 as characteristic polynomial,
    solved numerically (np.poly of the matrix is linear in L): the same gains."""
    for bandwidth in (10.0, 80.0):
        L = np.array(eso_gains(H, bandwidth))
        phi, _ = observer_model(H)
        p = math.exp(-bandwidth * H)
        M = phi @ (np.eye(3) - np.outer(L, [1.0, 0.0, 0.0]))
        np.testing.assert_allclose(np.poly(M), [1.0, -3 * p, 3 * p * p, -(p**3)], rtol=0, atol=1e-12)


def test_disturbance_feedforward_subtracts_the_estimate_and_needs_an_observer():
    from smpid_mujoco.control.controller import law_row
    from smpid_mujoco.errors import InputError
    from smpid_mujoco.kernels import law
    from smpid_mujoco.scenarios import load
    from smpid_mujoco.schema import AxisControllerConfig

    args = (5.0, 5.0, 5.0, 0.1, 0.0, 1.0, 0.4, 0.1, 0.0, 0.35, 0.05)
    on = law_row(AxisControllerConfig(disturbance_feedforward=True), H)
    off = law_row(AxisControllerConfig(), H)
    assert law.output(on, *args, 2.5)[0] == law.output(off, *args, 0.0)[0] - 2.5
    assert law.output(off, *args, 2.5) == law.output(off, *args, 0.0)  # off: the estimate is not read
    with pytest.raises(InputError) as err:
        load("lab", [{"controller": {"pitch": {"disturbance_feedforward": True}}}])
    assert err.value.field == "controller.pitch.disturbance_feedforward"
    load("lab", [{"sensors": {"rate": "eso"}, "controller": {"pitch": {"disturbance_feedforward": True}}}])


def test_the_rate_estimators_on_lab_reduced():
    """results/estimators.md (make estimators) reduced: 10 s of lab, one noise seed the defaults were not
    chosen on — the Kalman filter's rate error at most a third of the 50 rad/s filtered difference's."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
    from estimators import errors

    filtered = errors({"rate": "filtered"}, 3, 10.0)
    kalman = errors({"rate": "kalman"}, 3, 10.0)
    eso = errors({"rate": "eso"}, 3, 10.0)
    assert kalman[0] <= filtered[0] / 3 and kalman[1] <= filtered[1] / 3
    assert eso[0] < filtered[0] and eso[1] < filtered[1]
