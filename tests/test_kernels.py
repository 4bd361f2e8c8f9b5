"""The kernels (smpid_mujoco/kernels/): each written once, the compiled form equal to the plain one.

The law's maths is tested through the controller that wraps it (test_controller.py: the first sample by
hand, the boundary layer, projection; test_lyapunov.py: V never rises with the derived sign;
test_models_and_options.py: sigma-modification, the PID's closed-loop poles). Here: ``jit(f)`` equals
``f`` bit for bit on random rows and states — every option of the law drawn — so the batch engine's
compiled lanes compute what the serial controller does, by construction and by test.
"""

import math
import os

import numpy as np
import pytest

from smpid_mujoco.kernels import jit, law

pytest.importorskip("numba")


def _random_rows(rng, n):
    """n rows in LAW order: every option on or off, constants of every sign and size the schema allows."""
    rows = []
    for _ in range(n):
        lam = float(rng.uniform(0.1, 50.0))
        lo = np.sort(rng.uniform(-10, 10, 6))
        values = dict(
            lam=lam, lam2=lam * lam, k_sum=float(rng.uniform(0, 5)), phi=float(rng.choice([0.0, 0.05, 0.5])),
            eq23=float(rng.integers(2)), mp=float(rng.uniform(0, 5)), md=float(rng.uniform(0, 5)),
            mi=float(rng.uniform(0, 5)), dt=1e-3, adapt=float(rng.integers(2)), sign=float(rng.choice([1.0, -1.0])),
            dz=float(rng.choice([0.0, 0.05])), sigma=float(rng.choice([0.0, 0.3])), gp=float(rng.uniform(0, 3)),
            gd=float(rng.uniform(0, 3)), gi=float(rng.uniform(0, 3)), kp0=0.1, kd0=-0.2, ki0=0.05,
            proj=float(rng.integers(2)), plo=lo[0], phi_hi=lo[1], dlo=lo[2], dhi=lo[3], ilo=lo[4], ihi=lo[5],
            freeze=float(rng.integers(2)), dff=float(rng.integers(2)), kp=0.0, kd=0.0, ki=0.0, E=0.0, ri=0.0,
            lm=float(rng.uniform(0, 2)),
        )  # fmt: skip
        rows.append(tuple(float(values[k]) for k in law.LAW))
    return rows


def test_the_compiled_law_is_the_plain_law_bit_for_bit():
    rng = np.random.default_rng(7)
    output, update = jit(law.output), jit(law.update)
    assert output is not law.output  # numba is installed: this really compares two implementations
    for row in _random_rows(rng, 300):
        state = tuple(float(v) for v in rng.normal(0, 2, 6))
        sample = tuple(float(v) for v in rng.normal(0, 1, 6))  # xd1, xd2, xd2', x1, x2, the estimated disturbance
        if rng.integers(4) == 0:
            sample = (sample[0], sample[1], sample[2], sample[0], sample[1], sample[5])  # s = 0: the switch is 0
        a = law.output(row, *state, *sample)
        b = output(row, *state, *sample)
        assert a == b, (row, state, sample)
        _, e1, e2, s, _ = a
        saturated = bool(rng.integers(2))
        kp, kd, ki, E, ri = state[:5]
        assert law.update(row, kp, kd, ki, E, ri, e1, e2, s, sample[0], saturated) == update(
            row, kp, kd, ki, E, ri, e1, e2, s, sample[0], saturated
        )


def test_the_law_with_a_zero_row_but_the_gains_is_the_pid():
    """pid_row's claim: with lam = k = rho = Lm = 0 and no adaptation the law is u = kp e1 + kd e2 + ki E
    + xd1'' and its update integrates e1 (unless saturated under conditional integration)."""
    from smpid_mujoco.control.controller import pid_row
    from smpid_mujoco.schema import AxisControllerConfig

    row = pid_row(AxisControllerConfig(pid_bandwidth=2.0, pid_plant_damping=0.5), 1e-3)
    kp, kd, ki = row[law.KP], row[law.KD], row[law.KI]
    assert (kp, kd, ki) == (12.0, 5.5, 8.0)  # (s + 2)^3 = s^3 + (kd + a) s^2 + kp s + ki
    u, e1, e2, _, _ = law.output(row, kp, kd, ki, 0.3, 0.0, 0.0, 1.0, 0.5, 0.25, 0.8, 0.1, 7.0)  # dff off: d unread
    assert u == pytest.approx(kp * 0.2 + kd * 0.4 + ki * 0.3 + 0.25, rel=1e-15)
    assert law.update(row, kp, kd, ki, 0.3, 0.0, e1, e2, math.nan, 1.0, False)[3] == pytest.approx(0.3 + 1e-3 * 0.2)


def test_the_rotor_curves_compiled_are_the_plain_ones_and_invert_each_other():
    from smpid_mujoco.kernels.rotor import inverse_moment_curve, moment_curve

    rng = np.random.default_rng(3)
    compiled_m, compiled_inv = jit(moment_curve), jit(inverse_moment_curve)
    for tau, a, b in zip(rng.normal(0, 3, 500), rng.uniform(0, 0.1, 500), rng.uniform(0.01, 0.2, 500)):
        tau, a, b = float(tau), float(a), float(b)
        m = moment_curve(tau, a, b)
        assert compiled_m(tau, a, b) == m and compiled_inv(m, a, b) == inverse_moment_curve(m, a, b)
        assert inverse_moment_curve(m, a, b) == pytest.approx(tau, rel=1e-12, abs=1e-15)  # the inverse
    assert inverse_moment_curve(0.3, 0.0, 0.1) == pytest.approx(3.0, rel=1e-15)  # a = 0: M / b


def test_the_standard_models_right_hand_side_compiled_is_the_plain_one():
    """kernels/standard.py's derivatives (its callees, the rotor curves, compiled with it by jit) equal
    the plain function bit for bit at random states, inputs and parameters, on every friction law and
    both actuations; and at the trim (M1 = Mg sin psi, rotors settled, MR = kc tau1) pitch has no
    acceleration."""
    from smpid_mujoco.kernels import standard
    from smpid_mujoco.params import TRMSParams
    from smpid_mujoco.rotor import trim

    rng = np.random.default_rng(11)
    compiled = jit(standard.derivatives)
    base = TRMSParams()
    P = tuple(float(getattr(base, k)) for k in standard.PARAMS)
    for _ in range(300):
        p = tuple(v * float(rng.uniform(0.8, 1.2)) for v in P)
        args = (p, bool(rng.integers(2)), int(rng.integers(3)), 1e-3, *(float(v) for v in rng.normal(0, 1, 4)),
                tuple(float(v) for v in rng.normal(0, 1, 7)))  # fmt: skip
        assert compiled(*args) == standard.derivatives(*args)
    u_tail, u_main = trim(base, 0.2)
    tau1, tau2 = base.main_motor_gain * u_main, base.tail_motor_gain * u_tail
    rates = standard.derivatives(P, True, 2, 1e-3, u_main, u_tail, 0.0, 0.0,
                                 (0.2, 0.0, 0.0, 0.0, tau1, tau2, base.kc * tau1))  # fmt: skip
    assert rates[1] == pytest.approx(0.0, abs=1e-12) and rates[3] == pytest.approx(0.0, abs=1e-12)


def test_the_conditions_compiled_are_the_plain_ones_bit_for_bit():
    """Encoder (ties included: round half to even, as Python's), every rate estimator over a noisy run,
    the delay line, and the disturbance moment."""
    from smpid_mujoco.kernels import conditions as k

    rng = np.random.default_rng(11)
    encoder = jit(k.encoder)
    for angle, start, q in zip(rng.normal(0, 1, 300), rng.normal(0, 0.3, 300), rng.uniform(1e-4, 0.1, 300)):
        assert encoder(float(angle), float(start), float(q)) == k.encoder(float(angle), float(start), float(q))
    for ties in (0.5, 1.5, 2.5, -0.5, -1.5):  # (angle - start)/q exactly half a count: ties to even
        assert encoder(ties * 0.25, 0.0, 0.25) == k.encoder(ties * 0.25, 0.0, 0.25) == 0.25 * round(ties)
    estimate = jit(k.estimate_rate)
    for code, c in ((1, (0.0, 0.0, 0.0)), (2, (math.exp(-0.05), 0.0, 0.0)), (3, (1.5 * math.sqrt(50.0), 55.0, 0.0)),
                    (4, (0.2, 15.0, 300.0)), (5, (0.14, 9.0, 120.0))):  # fmt: skip
        a = b = (0.0, 0.0, 0.0)
        for y in np.cumsum(rng.normal(0, 1e-3, 200)):
            ra, *a = k.estimate_rate(code, 1e-3, *c, *a, float(y))
            rb, *b = estimate(code, 1e-3, *c, *b, float(y))
            assert (ra, a) == (rb, b)
            if code >= k.OBSERVERS:
                v = float(rng.normal(0, 3))
                a, b = k.predict(1e-3, tuple(a), v), jit(k.predict)(1e-3, tuple(b), v)
    delayed = jit(k.delayed)
    plain, compiled = [0.0] * 6, np.zeros(6)
    head_a = head_b = 0
    for u in rng.normal(0, 1, (20, 2)):
        *out_a, head_a = k.delayed(plain, head_a, *map(float, u))
        *out_b, head_b = delayed(compiled, head_b, *map(float, u))
        assert (out_a, head_a) == (out_b, head_b)
    moment = jit(k.axis_moment)
    for args in rng.uniform(-2, 2, (100, 6)):
        assert moment(*map(float, args)) == k.axis_moment(*map(float, args))


def test_the_references_compiled_are_the_plain_ones_bit_for_bit():
    """Every waveform at times of both signs and at the cycle's corners, held values at and between their
    times, and the prefilter's step."""
    from smpid_mujoco.kernels import reference as k

    rng = np.random.default_rng(12)
    waveform, sample = jit(k.waveform), jit(k.sample)
    times, values = np.array([0.5, 1.0, 2.0]), np.array([0.1, 0.2, -0.3, 0.4])
    for t in [*rng.uniform(-3, 10, 200), 0.0, 0.5, 1.0, 2.0, 2.5, 0.25, 0.75]:
        t = float(t)
        for code in (1, 2, 3):
            assert waveform(code, 0.1, 0.3, 2.0, math.pi, t) == k.waveform(code, 0.1, 0.3, 2.0, math.pi, t)
        for code, w, limits in ((0, 0.0, (0.0, 0.0)), (0, 3.0, (0.0, 0.0)), (2, 3.0, (0.0, 0.0)),
                                (2, 0.0, (0.5, 2.0)), (0, 0.0, (0.0, 1.0)), (1, 0.0, (0.3, 0.0))):  # fmt: skip
            state = tuple(float(v) for v in rng.normal(0, 0.2, 3))
            args = (code, 0.1, 0.3, 2.0, math.pi, w, 0.99, 0.01, 5e-5, *limits, 1e-3, times, values, t, *state)
            assert sample(*args) == k.sample(*args)
    assert k.held(times, values, 1.0) == -0.3 and k.held(times, values, 0.999) == 0.2  # from its time on


@pytest.mark.parametrize("name", ["rotondo2013", "tastemirov2017"])
def test_the_identified_models_compiled_are_the_plain_ones_bit_for_bit(name):
    """Each model's right-hand side and RK4 step on random states and inputs, and its voltage actuation
    with every feed-forward on or off: the compiled kernels (array constants, as the lanes pass them)
    equal the plain ones (tuple constants, as the serial plant passes them). Their maths is held to
    independent translations of the published implementations in test_trms_models.py."""
    from smpid_mujoco.kernels import identified
    from smpid_mujoco.trms import MODELS

    model = MODELS[name]
    code, K = model.kernel, model.constants(model.params_class())
    Ka = np.array(K)
    rng = np.random.default_rng(13)
    rk4, actuate = jit(identified.rk4), jit(identified.actuate)
    for _ in range(100):
        x = tuple(float(v) for v in rng.normal(0, 1, 6))
        u = tuple(float(v) for v in rng.uniform(-2, 2, 2))
        q = tuple(float(v) for v in rng.normal(0, 0.01, 2))
        assert rk4(code, Ka, x, *u, *q, 1e-3) == identified.rk4(code, K, x, *u, *q, 1e-3)
        assert not identified.rk4(code, K, x, *u, *q, 1e-3)[1]
        flags = (bool(rng.integers(2)), bool(rng.integers(2)), float(rng.choice([0.0, 0.3])))
        v = tuple(float(w) for w in rng.normal(0, 3, 3))
        args = (0.02, 0.06, *flags, 1e-3, x, *v)
        assert actuate(code, Ka, *args) == identified.actuate(code, K, *args)


def test_the_actuation_mujoco_inputs_and_episode_kernels_compiled_are_the_plain_ones_bit_for_bit():
    """The standard model's actuation (every addition on or off, both actuations, saturating outputs), MuJoCo's
    per-step inputs (both actuations, smooth friction or not) and the environment's action and reward."""
    from smpid_mujoco.control.actuation import make_actuation
    from smpid_mujoco.kernels import actuation, episode, mujoco_inputs
    from smpid_mujoco.params import TRMSParams
    from smpid_mujoco.plants.mujoco_plant import MujocoPlant

    rng = np.random.default_rng(14)
    actuate = jit(actuation.actuate)
    assert actuate is not actuation.actuate  # numba is installed: two implementations compared
    for kind in ("torque", "rotor"):
        for gravity, cross, tc, fr in ((False, False, 0.0, 0.0), (True, True, 0.0, 1.0), (True, True, 0.3, 0.4),
                                       (False, True, 0.5, 0.0)):  # fmt: skip
            row = make_actuation(kind, TRMSParams(), 0.02, 0.07, gravity=gravity, cross_reaction=cross,
                                 lag_compensation=tc, friction=fr).row  # fmt: skip
            for _ in range(50):
                args = (*(float(v) for v in rng.normal(0, 60, 2)), float(rng.uniform(-1, 1)),  # v, pitch
                        *(float(v) for v in rng.normal(0, 0.1, 2)),  # the references' rates
                        *(float(v) for v in rng.normal(0, 1, 4)))  # fmt: skip
                assert actuate(row, *args) == actuation.actuate(row, *args), (kind, gravity, cross, tc)
    inputs = jit(mujoco_inputs.inputs)
    for kind in ("torque", "rotor"):
        for friction in ("sign", "smooth"):
            _, S = MujocoPlant(TRMSParams(), kind, 1e-3, friction=friction).step_row(1e-3)
            for _ in range(50):
                args = tuple(float(v) for v in rng.normal(0, 1, 10)) + (5e-4,)
                assert inputs(S, *args) == mujoco_inputs.inputs(S, *args), (kind, friction)
    voltages, reward = jit(episode.voltages), jit(episode.reward)
    for a in rng.uniform(-2, 2, (50, 2)):
        assert voltages(float(a[0]), float(a[1]), 2.5, 2.0) == episode.voltages(float(a[0]), float(a[1]), 2.5, 2.0)
        args = (1.0, 0.5, 0.01, float(a[0]), float(a[1]), 0.3, -0.7)
        assert reward(*args) == episode.reward(*args)
    assert episode.reward(1.0, 1.0, 1.0, math.inf, 0.0, 0.0, 0.0) == -1e6  # still a number


def test_the_pitch_stop_is_an_inelastic_impact():
    from smpid_mujoco.kernels.bounds import stop

    assert stop(1.2, 3.0, -1.0, 1.0) == (1.0, 0.0) and stop(1.2, -0.5, -1.0, 1.0) == (1.0, -0.5)  # away: kept
    assert stop(-1.5, -2.0, -1.0, 1.0) == (-1.0, 0.0) and stop(0.3, 7.0, -1.0, 1.0) == (0.3, 7.0)
    compiled = jit(stop)
    for q, v in np.random.default_rng(18).normal(0, 1.5, (200, 2)):
        assert compiled(float(q), float(v), -1.0, 1.0) == stop(float(q), float(v), -1.0, 1.0)


def test_the_motor_stage_is_a_dac_then_a_dead_zone():
    """kernels.conditions.motor_input: the nearest DAC level (half-way ties to even) of a bipolar
    two's-complement DAC (levels -limit to limit - step), then the unit-slope dead zone; compiled, the same."""
    from smpid_mujoco.kernels import conditions as k

    q = 2.0 * 2.5 / 2**4  # four bits over +-2.5 V: 0.3125 V a level
    assert k.motor_input(0.2, q, 2.5, 0.0) == q and k.motor_input(0.1, q, 2.5, 0.0) == 0.0
    assert k.motor_input(0.5 * q, q, 2.5, 0.0) == 0.0 and k.motor_input(1.5 * q, q, 2.5, 0.0) == 2 * q  # to even
    assert k.motor_input(3.0, q, 2.5, 0.0) == 2.5 - q and k.motor_input(-9.0, q, 2.5, 0.0) == -2.5
    assert k.motor_input(0.3, 0.0, 2.5, 0.4) == 0.0 and k.motor_input(-1.0, 0.0, 2.5, 0.4) == pytest.approx(-0.6)
    assert k.motor_input(0.7, 0.0, 2.5, 0.0) == 0.7  # neither: the command itself
    compiled = jit(k.motor_input)
    for u in np.random.default_rng(17).normal(0, 2, 300):
        for args in ((q, 2.5, 0.0), (0.0, 2.5, 0.3), (q, 2.0, 0.2)):
            assert compiled(float(u), *args) == k.motor_input(float(u), *args)


def test_the_bound_check_compiled_is_the_plain_one_and_refuses_nan():
    from smpid_mujoco.kernels.bounds import within

    compiled = jit(within)
    rng = np.random.default_rng(15)
    for state in rng.normal(0, 2, (300, 4)):
        args = (1.5, 3.0, *(float(v) for v in state))
        assert compiled(*args) == within(*args)
    assert within(1.0, 2.0, 1.0, -1.0, 2.0, -2.0)  # on the bound is inside
    assert not within(1.0, 2.0, 0.0, 1.0 + 1e-12, 0.0, 0.0)  # pitch is held to the angle bound
    assert not within(1.0, 2.0, 0.0, 0.0, 0.0, 2.0 + 1e-12)
    assert not within(1.0, 2.0, 0.0, 0.0, math.nan, 0.0) and not compiled(1.0, 2.0, 0.0, 0.0, math.nan, 0.0)


def test_the_control_step_compiled_is_the_plain_one_bit_for_bit():
    """kernels/step.py's control step — what both lane engines run between plant steps — on random law
    rows and states, both actuations and an identified model's or none (a controller that commands the
    voltages), sensors (every rate estimator), a delay line and the disturbances on or off. What it computes
    is held to the serial loop's objects by test_batch.py (every lane equals its serial run)."""
    from smpid_mujoco.control.actuation import make_actuation
    from smpid_mujoco.kernels import step
    from smpid_mujoco.params import TRMSParams
    from smpid_mujoco.trms import MODELS

    rng = np.random.default_rng(16)
    control = jit(step.control)
    assert control is not step.control
    model = MODELS["tastemirov2017"]
    code, K = model.kernel, model.constants(model.params_class())
    rows = _random_rows(rng, 60)
    for n in range(60):
        kind = ("torque", "rotor")[n % 2]
        R = make_actuation(kind, TRMSParams(), 0.02, 0.07, gravity=bool(n % 3), cross_reaction=bool(n % 5),
                           lag_compensation=0.3 * (n % 4 == 0)).row  # fmt: skip
        rate = n % 6  # every estimator, the observers included
        c = {2: (0.95, 0.0, 0.0), 3: (20.0, 200.0, 0.0), 4: (0.2, 15.0, 300.0), 5: (0.14, 9.0, 120.0)}.get(
            rate, (0.0, 0.0, 0.0)
        )
        sensors = (4096.0 * (n % 2), 2048.0, 0.1, -0.2, 1e-3, 2e-3, float(rate), 1e-3, *c, *c)
        delay = n % 3
        line = np.array(rng.normal(0, 1, 2 * delay))
        line_copy = line.copy()
        disturbance = (0.01, 0.5, 0.02, 3.0, -0.01, 0.2, 0.0, 1.0, float(n % 2))
        state = tuple(tuple(float(v) for v in rng.normal(0, 1, 6)) + (0.0,) * 4 for _ in range(2))
        args = (
            (rows[n], rows[-n - 1]), state, (0.1, 0.0, 0.0), (-0.2, 0.1, 0.0), bool(n % 3),
            sensors, (1e-3, -2e-3), (0.0, 0.0, 0.0), (0.1, 0.2, 0.3), code * (n % 5 == 0), np.array(K),
            (0.02, 0.06, 1.0, 1.0, 0.0), (0.0,) * 6, R, (0.1, 0.2, 0.0, 0.0), 1e-3, delay, line, 0, disturbance,
            0.6, (0.3, -0.1), tuple(float(v) for v in rng.normal(0, 0.3, 4)),
            (0.01 * (n % 2), 0.02 * (n % 2), 2.5, 2.0, 0.1 * (n % 3 == 1)),  # the DAC, the dead zone
            (2.5, 2.0) if n % 7 == 3 else (0.0, 0.0),  # a controller that commands the voltages (held to them)
        )  # fmt: skip
        a = step.control(*args)
        b = control(*args[:17], line_copy, *args[18:])
        assert a == b, n
        assert np.array_equal(line, line_copy)


def test_the_compiled_lanes_cache_is_named_by_the_kernels_text(tmp_path):
    """numba keys a cached function by its own file only: a lane loop with a kernel of another file
    compiled in would outlive an edit of that kernel. The cache folder is named by the kernels' text, so
    the same sources share one and an edited kernel gets another (a fresh compilation)."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import smpid_mujoco

    source = Path(smpid_mujoco.__file__).parent

    def folder(package_parent: Path) -> str:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env.update(PYTHONPATH=str(package_parent), XDG_CACHE_HOME=str(tmp_path / "cache"))
        code = "import os, smpid_mujoco.kernels; print(os.environ['NUMBA_CACHE_DIR'])"
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path,
                              check=True).stdout.strip()  # fmt: skip

    for name in ("same", "edited"):
        shutil.copytree(source, tmp_path / name / "smpid_mujoco", ignore=shutil.ignore_patterns("__pycache__"))
    kernel = tmp_path / "edited" / "smpid_mujoco" / "kernels" / "reference.py"
    kernel.write_text(kernel.read_text() + "\n# an edit\n")
    same, edited = folder(tmp_path / "same"), folder(tmp_path / "edited")
    assert same.startswith(str(tmp_path / "cache")) and Path(same).is_dir()
    assert edited != same and folder(tmp_path / "same") == same
