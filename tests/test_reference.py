"""The C^2 set-point prefilter w^3/(s + w)^3 against its closed-form step response."""

import math

import pytest

from smpid_mujoco.control.reference import AxisReference
from smpid_mujoco.schema import AxisReferenceConfig


def test_prefilter_step_response_and_its_derivatives_are_exact():
    w, y0, r, dt = 4.0, 0.5, 0.3, 1e-3
    ref = AxisReference(AxisReferenceConfig(setpoint=r, prefilter=w), initial_angle=y0, dt=dt)
    for n in range(3001):
        t = n * dt
        y, yd, ydd = ref(t)
        q = math.exp(-w * t)
        # y = r + (y0 - r) e^{-wt} (1 + wt + (wt)^2/2) and its derivatives
        assert y == pytest.approx(r + (y0 - r) * q * (1 + w * t + (w * t) ** 2 / 2), abs=1e-13)
        assert yd == pytest.approx(-(y0 - r) * q * w * (w * t) ** 2 / 2, abs=1e-12)
        assert ydd == pytest.approx(-(y0 - r) * q * w * w * (w * t - (w * t) ** 2 / 2), abs=1e-11)


def test_steps_switch_the_raw_setpoint_at_their_times():
    ref = AxisReference(AxisReferenceConfig(setpoint=0.1, steps=((1.0, 0.2), (2.5, -0.3))), 0.0, 1e-3)
    assert [ref.setpoint(t) for t in (0.0, 0.999, 1.0, 2.0, 2.5, 9.0)] == [0.1, 0.1, 0.2, 0.2, -0.3, -0.3]
    assert ref(1.5) == (0.2, 0.0, 0.0)  # no prefilter: no derivatives


def test_a_rate_and_acceleration_limited_square_wave_is_the_time_optimal_trapezoid():
    """reference.*.max_rate, max_accel: each transition of a +-0.2 rad square wave is the time-optimal
    move — rate within max_rate, acceleration within max_accel, no overshoot, and it arrives in the
    closed-form time of a trapezoidal profile, D/v + v/a (D = 0.4 rad, v = 0.5 rad/s, a = 2 rad/s^2:
    1.05 s), to a few samples; it then holds the target exactly."""
    import numpy as np

    from smpid_mujoco.control.reference import AxisReference
    from smpid_mujoco.schema import AxisReferenceConfig

    h = 1e-3
    cfg = AxisReferenceConfig(waveform="square", amplitude=0.2, period=6.0, max_rate=0.5, max_accel=2.0)
    ref = AxisReference(cfg, 0.2, h)  # starts on the first half-period's value
    out = np.array([ref(k * h) for k in range(6000)])
    r, v, a = out.T
    assert np.max(np.abs(v)) <= 0.5 + 1e-12 and np.max(np.abs(a)) <= 2.0 + 1e-9
    down = np.arange(6000) * h >= 3.0  # the wave falls to -0.2 at t = 3 s
    assert np.all(r[down] >= -0.2 - 1e-15) and np.all(r[down] <= 0.2 + 1e-15)  # never past the target
    arrived = np.argmax(r[down] == -0.2) * h
    assert arrived == pytest.approx(0.4 / 0.5 + 0.5 / 2.0, abs=5 * h)
    assert np.all(r[down][int(arrived / h) :] == -0.2)
    # the derivative it reports is the motion it makes
    np.testing.assert_allclose(np.diff(r), v[:-1] * h, rtol=0, atol=1e-15)


def test_an_acceleration_limited_move_lands_without_passing_in_the_bang_bang_time():
    """E10: reference.yaw.max_accel = 1e4 alone (no rate limit), 0 -> 0.4 rad: the reference never passes
    0.4 (it did by 1.2 mrad: the braking bound v^2/(2a) + v h/2 is the discrete braking distance only at
    multiples of a h), and it arrives in the fewest samples any move within the limit can (12: the
    triangle of speeds a h, ..., 6 a h, 6 a h, ..., a h covers 0.42 rad; 11 cover 0.36), within a sample of
    the continuous bang-bang time 2 sqrt(D/a) = 12.65 ms. Then random moves (acceleration 0.01-1e4,
    with and without a rate limit, three sample times): none passes its target, each arrives, and the
    acceleration stays within its limit to rounding."""
    import math

    import numpy as np

    from smpid_mujoco.kernels.reference import limited

    def move(max_rate, max_accel, h, start, target, n):
        r = r_last = start
        out = []
        for _ in range(n):
            x, v, a, r, r_last = limited(max_rate, max_accel, h, target, r, r_last)
            out.append((x, v, a))
        return np.array(out).T

    def fewest_samples(a, h, distance):  # the triangle of speeds a h, 2 a h, ..., then down: what N covers
        for n in range(1, 10**6):
            m = (n + 1) // 2
            if a * h * h * (m * m if n % 2 else m * (m + 1)) >= distance:
                return n

    x, _, _ = move(0.0, 1e4, 1e-3, 0.0, 0.4, 40)
    assert x.max() <= 0.4
    arrival = int(np.argmax(x == 0.4))
    assert arrival == fewest_samples(1e4, 1e-3, 0.4) == 12 and np.all(x[arrival:] == 0.4)
    assert arrival <= 2 * math.sqrt(0.4 / 1e4) / 1e-3 < arrival + 1  # the continuous bang-bang time, 12.65 ms
    rng = np.random.default_rng(0)
    for _ in range(60):
        a, h = 10 ** rng.uniform(-2, 4), float(rng.choice([1e-4, 1e-3, 2e-3]))
        v_max = float(rng.choice([0.0, 10 ** rng.uniform(-1, 1)]))
        start, target = rng.uniform(-3, 3, 2)
        t_move = 2 * math.sqrt(abs(target - start) / a) + (abs(target - start) / v_max if v_max else 0.0)
        x, v, acc = move(v_max, a, h, start, target, int(1.2 * t_move / h) + 10)
        assert np.all((x - target) * np.sign(target - start) <= 0.0)  # never past the target
        assert x[-1] == target
        assert np.max(np.abs(acc)) <= a + 1e-9 * max(1.0, a) + 2e-15 * 8 / h**2
        if v_max:
            assert np.max(np.abs(v)) <= v_max + 1e-12
