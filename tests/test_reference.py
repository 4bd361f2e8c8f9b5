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
