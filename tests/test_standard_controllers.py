"""The linearisation and the field's standard controllers (LQI, super-twisting, MPC): numbers that the
mathematics fixes — Jacobians against central differences and the models' printed pitch oscillation,
python-control's closed-loop eigenvalues, a small-signal response, a convergence-time bound, the
constraints of a QP and its unconstrained optimum."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smpid_mujoco.control.interface import make_controller
from smpid_mujoco.control.linear import LinearDesign
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.linearization import linearize
from smpid_mujoco.scenarios import load
from smpid_mujoco.trms import MODELS
from smpid_mujoco.trms.base import characteristics

pytest.importorskip("control")
MODEL_NAMES = tuple(MODELS)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_the_jacobians_are_the_central_differences_of_the_models_right_hand_side(name):
    """Forward-mode AD (kernels/dual.py) against central differences with h = 1e-6 (truncation ~1e-12,
    rounding ~1e-10 of the scale) at a trim off rotondo2013's yaw-cable kink."""
    lin = linearize(name, pitch=0.1, yaw=0.2)
    m = MODELS[name]
    f = m.derivatives(m.params_class())
    x0, u0, h = list(lin.x0), list(lin.u0), 1e-6
    columns = []
    for j in range(len(x0) + 2):
        plus, minus = [*x0, *u0], [*x0, *u0]
        plus[j] += h
        minus[j] -= h
        fp = np.array(f(plus[: len(x0)], plus[-2], plus[-1]))
        fm = np.array(f(minus[: len(x0)], minus[-2], minus[-1]))
        columns.append((fp - fm) / (2 * h))
    numeric = np.column_stack(columns)
    exact = np.hstack([lin.A, lin.B])
    scale = np.max(np.abs(exact))
    assert np.max(np.abs(numeric - exact)) < 1e-7 * scale
    # the trim holds: every derivative is zero there (both accelerations, every internal state settled)
    assert np.max(np.abs(f(x0, *u0))) < 1e-9


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_the_pitch_oscillation_at_rest_is_what_smpid_mujoco_models_prints(name):
    """The pitch subsystem of the linearisation at rest (motors off): psi'' = a psi + b psi', so
    w = sqrt(-a), zeta = -b / (2 w) — the numbers of ``smpid-mujoco models`` (trms.base.characteristics)."""
    from smpid_mujoco.trms.base import rest_pitch

    m = MODELS[name]
    p = m.params_class()
    published = m.rest_pitch(p) if m.rest_pitch is not None else 0.0  # the runs' zero of pitch
    lin = linearize(name, pitch=rest_pitch(m, p) - published, yaw=0.0)  # at the equations' own rest
    assert max(abs(u) for u in lin.u0) < 1e-6  # at rest the motors hold nothing
    i, iv = lin.states.index("pitch"), lin.states.index("pitch_rate")
    w = math.sqrt(-lin.A[iv, i])
    zeta = -lin.A[iv, iv] / (2 * w)
    printed = characteristics(m, p)
    assert w == pytest.approx(printed["pitch_frequency"], rel=1e-6)
    assert zeta == pytest.approx(printed["pitch_damping_ratio"], rel=1e-5)


def test_the_discrete_system_is_the_zero_order_hold_of_the_continuous_one():
    from scipy.linalg import expm

    lin = linearize("paper-rotor")
    n = lin.A.shape[0]
    M = expm(np.block([[lin.A, lin.B], [np.zeros((2, n + 2))]]) * lin.dt)  # Van Loan: [[Ad, Bd], [0, I]]
    d = lin.discrete
    np.testing.assert_allclose(d.A, M[:n, :n], atol=1e-12)
    np.testing.assert_allclose(d.B, M[:n, n:], atol=1e-12)
    assert d.dt == 1e-3 and lin.continuous.ninputs == 2 and lin.continuous.noutputs == 4


def _lqi(name="standard", **extra):
    return load("trms-rotor", [{"plant": {"kind": "analytic", "model": name}, "controller": {"kind": "lqi"},
                                **extra}], strict=False)  # fmt: skip


def _design(ctrl) -> LinearDesign:
    """The design an LQI's constants were made from (control/linear.py), made again from its options."""
    return LinearDesign(ctrl.options, ctrl.context)


def _gains_read_back(ctrl) -> np.ndarray:
    """The controller's feedback matrix as implemented: its voltage's response to a unit deviation of each
    augmented state (measured ones through y, predicted ones through its internal state, integrators)."""
    g = _design(ctrl)
    n = g.A.shape[0]
    r = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    h = 1e-7

    def u(dxi):
        ctrl.reset()
        x = list(ctrl.x)
        for k, j in enumerate(g.internal):  # the state: the internal states' predictions, then z
            x[k] = g.x0[j] + dxi[j]
        x[3], x[4] = dxi[n], dxi[n + 1]
        ctrl.x = tuple(x)
        m = g.measured
        y = (dxi[m[0]], dxi[m[1]], dxi[m[2]], dxi[m[3]])
        return np.array(ctrl.output(0.0, y, r, (0.0, 0.0)))

    base = u(np.zeros(n + 2))
    return -np.column_stack([(u(np.eye(n + 2)[j] * h) - base) / h for j in range(n + 2)])


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_lqis_closed_loop_has_the_eigenvalues_python_control_designed(name):
    """The linear plant in closed loop with the LQI as implemented (its gains read back by perturbing it,
    its integrators advancing as update() advances them) has the eigenvalues dlqr returns: the deviation's
    signs, the state order and the integrators are the design's."""
    s = _lqi(name)
    ctrl = make_controller(s)
    g = _design(ctrl)
    K = _gains_read_back(ctrl)
    np.testing.assert_allclose(K, g.K, rtol=1e-5, atol=1e-6 * np.max(np.abs(g.K)))
    closed = np.linalg.eigvals(g.Aa - g.Ba @ K)
    assert np.max(np.abs(np.sort_complex(closed) - np.sort_complex(g.E))) < 1e-6
    assert np.max(np.abs(closed)) < 1.0  # stable


def test_lqi_on_the_analytic_plant_follows_its_linear_closed_loop_near_the_trim():
    """Started 10 mrad from the set-points with the rotors at the trim, the nonlinear analytic plant under
    LQI follows the linear closed loop xi[n+1] = (Aa - Ba K) xi[n] to small-signal accuracy (5 % of the
    offset over 10 s: the neglected terms are second order in 10 mrad)."""
    name = "tastemirov2017"
    lin = linearize(name, pitch=0.3, yaw=0.4)
    rotors = {k: lin.x0[lin.states.index(k)] for k in ("main_rotor", "tail_rotor")}
    offset = 0.01
    s = _lqi(
        name,
        initial={"yaw": 0.4 - offset, "pitch": 0.3 - offset, "yaw_rate": 0.0, "pitch_rate": 0.0, **rotors},
        run={"duration": 10.0},
        reference={"yaw": {"prefilter": 0.0}, "pitch": {"prefilter": 0.0}},
    )  # fmt: skip  (a step)
    tr = simulate(s)
    assert tr.diverged is None
    g = _design(make_controller(s))
    n = g.A.shape[0]
    xi = np.zeros(n + 2)
    m = g.measured
    xi[m[0]], xi[m[1]] = -offset, -offset
    closed = g.Aa - g.Ba @ g.K
    linear = np.empty((len(tr), 2))
    for k in range(len(tr)):
        linear[k] = xi[m[0]], xi[m[1]]
        xi = closed @ xi
    nonlinear = np.column_stack([tr["yaw"] - 0.4, tr["pitch"] - 0.3])
    assert np.max(np.abs(nonlinear - linear)) < 0.05 * offset
    assert np.max(np.abs(linear)) >= offset * 0.99  # (the comparison is of a real transient)


def test_mpcs_first_move_is_the_lqr_gains_where_no_constraint_is_active():
    s = _lqi("standard", controller={"kind": "mpc"})
    ctrl = make_controller(s)
    g = ctrl.design
    rng = np.random.default_rng(7)
    for _ in range(5):
        xi = rng.normal(size=g.Aa.shape[0]) * 1e-3
        du = ctrl.move(xi)
        np.testing.assert_allclose(du, -g.K @ xi, rtol=1e-4, atol=1e-7)


def test_mpc_never_violates_the_voltage_limits():
    """A large step (1 rad yaw) that saturates the motors: every move of every QP (not only the first)
    lies within the limits (to OSQP's 1e-9), the applied voltages within them, and the loop reaches the
    set-points."""
    s = load("trms-rotor", [{"plant": {"kind": "analytic"}, "controller": {"kind": "mpc"}, "run": {"duration": 12.0},
                             "reference": {"yaw": {"setpoint": 1.0}}}])  # fmt: skip
    ctrl = make_controller(s)
    g = ctrl.design
    low, high = -g.limits - g.u0, g.limits - g.u0
    seen = []
    solve = ctrl.solver.solve

    def checked(raise_error=False):
        result = solve(raise_error=raise_error)
        U = result.x.reshape(-1, 2)
        seen.append(np.max(np.maximum(U - high, low - U)))
        return result

    ctrl.solver.solve = checked
    from smpid_mujoco.engines import loop

    original = loop.make_controller
    loop.make_controller = lambda scenario: ctrl
    try:
        tr = simulate(s)
    finally:
        loop.make_controller = original
    assert max(seen) < 1e-7
    tail, main = g.limits
    assert np.max(np.abs(tr["u_tail"])) <= tail and np.max(np.abs(tr["u_main"])) <= main
    assert np.mean(tr["sat_tail"] + tr["sat_main"]) > 0.01  # the limits were met
    assert abs(tr["yaw"][-1] - 1.0) < 0.02 and tr.diverged is None


def test_super_twisting_converges_in_finite_time_within_moreno_and_osorios_bound():
    """On the nominal double integrator the sliding variable s reaches zero (the sampled band: 1e-4 rad/s)
    before T = 2 V(0)^(1/2) / gamma (docs/controllers.md), and the Lyapunov function V of Moreno & Osorio
    (2012) never rises above its start; after T it stays in the band."""
    from smpid_mujoco.control.super_twisting import gains

    C, c = 2.0, 4.0
    k1, k2 = gains(C)
    s = load("paper", [{"plant": {"kind": "second-order"}, "run": {"duration": 6.0, "control_period": 1e-4,
                                                                    "physics_step": 1e-4},
                        "second_order": {a: {"kp": 0.0, "kd": 0.0, "ki": 0.0, "g_amp": 0.0} for a in ("yaw", "pitch")},
                        "controller": {"kind": "super-twisting", "options": {"yaw_bound": C, "yaw_slope": c}},
                        "initial": {"yaw": 0.0, "yaw_rate": 0.0}}])  # fmt: skip
    tr = simulate(s)
    sigma, w = tr["s_yaw"], tr["w_yaw"]
    zeta = np.vstack([np.sqrt(np.abs(sigma)) * np.sign(sigma), -w])  # x2 = -(w + D), D = 0
    P = 0.5 * np.array([[4 * k2 + k1**2, -k1], [-k1, 2.0]])
    Q = 0.5 * k1 * np.array([[2 * k2 + k1**2, -k1], [-k1, 1.0]])
    V = np.einsum("in,ij,jn->n", zeta, P, zeta)
    gamma = np.min(np.linalg.eigvalsh(Q)) / math.sqrt(np.max(np.linalg.eigvalsh(P)))
    T = 2 * math.sqrt(V[0]) / gamma
    band = 1e-4
    outside = np.nonzero(np.abs(sigma) > band)[0]
    reached = tr["t"][outside[-1] + 1]
    assert 0.05 < reached <= T, (reached, T)
    assert np.max(V) <= V[0] * (1 + 1e-6)
    # up to its first zero the sampled loop is the super-twisting ODE s' = -k1 |s|^(1/2) sgn(s) + x2,
    # x2' = -k2 sgn(s), integrated on its own by scipy (to the hold's O(dt))
    from scipy.integrate import solve_ivp

    def sta(_, z):
        sg = np.sign(z[0])
        return [-k1 * math.sqrt(abs(z[0])) * sg + z[1], -k2 * sg]

    crossing = lambda _, z: z[0]  # noqa: E731
    crossing.terminal = True
    ode = solve_ivp(sta, (0.0, 6.0), [sigma[0], 0.0], events=crossing, rtol=1e-10, atol=1e-12, dense_output=True)
    t_zero = ode.t_events[0][0]
    upto = tr["t"] < 0.95 * t_zero
    assert np.max(np.abs(sigma[upto] - ode.sol(tr["t"][upto])[0])) < 2e-3 * abs(sigma[0])


@pytest.mark.parametrize("kind", ["lqi", "super-twisting", "mpc"])
@pytest.mark.parametrize("plant", ["analytic", "mujoco"])
def test_each_standard_controller_runs_on_every_model_and_both_plants(kind, plant):
    """trms-rotor (voltage-limited, the rotors' lags) on each model for 20 s: no divergence; LQI and MPC end
    within 5 mrad of the set-points, super-twisting within 0.1 rad (its limit cycle on the motors' lags:
    control/super_twisting.py)."""
    tolerance = 0.1 if kind == "super-twisting" else 5e-3
    for name in MODEL_NAMES:
        s = load("trms-rotor", [{"plant": {"kind": plant, "model": name}, "controller": {"kind": kind},
                                 "run": {"duration": 20.0}}])  # fmt: skip
        tr = simulate(s)
        assert tr.diverged is None, (name, tr.diverged)
        for axis in ("yaw", "pitch"):
            target = getattr(s.reference, axis).setpoint
            assert abs(tr[axis][-1] - target) < tolerance, (name, axis, tr[axis][-1])


def test_simulate_runs_a_standard_controller_by_name(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "smpid_mujoco", "simulate", "--scenario", "paper-rotor", "--controller",
                        "mpc", "--duration", "0.5", "--out", str(tmp_path / "mpc.npz")], capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    z = np.load(tmp_path / "mpc.npz")
    assert "qp_iterations" in z.files and np.all(np.isnan(z["kp_yaw"]))
