"""The paper's scenario on the MuJoCo plant, through the same loop as every other plant."""

import mujoco
import numpy as np
import pytest

from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.params import TRMSParams
from smpid_mujoco.scenarios import load

P = TRMSParams()
CALLBACKS = [name for name in dir(mujoco) if name.startswith("get_mjcb_")]


@pytest.fixture(scope="module")
def paper_on_mujoco():
    return simulate(load("paper"))


def test_mujoco_is_the_default_plant_and_its_integrator_is_in_meta(paper_on_mujoco):
    plant = paper_on_mujoco.meta["plant"]
    assert plant["plant"] == "mujoco" and plant["actuation"] == "torque"
    assert plant["integrator"] == "RK4" and plant["physics_step"] == 1e-3
    assert plant["mujoco_version"] == mujoco.__version__


def test_paper_scenario_tracks_pitch_on_mujoco(paper_on_mujoco):
    tr = paper_on_mujoco
    e = tr["pitch_ref"] - tr["pitch"]
    assert tr.diverged is None and len(tr) == 10_000
    assert abs(e[-1]) < 1e-3
    assert np.abs(e[-1000:]).max() < 1e-4


def test_paper_scenario_on_mujoco_and_on_the_analytic_model_differ_in_the_transient_only(paper_on_mujoco):
    # The pitch-dependent yaw inertia (30 % above I2 at pitch 0.5) matters while the main rotor's
    # cross-reaction kicks yaw in the first 0.1 s; afterwards both plants sit at the set-points.
    # Measured: max 1.2e-3 rad (pitch, 0.6 % of its step) and 1.5e-2 rad (yaw, 15 %); final 2e-6, 4e-5.
    analytic = simulate(load("paper", [{"plant": {"kind": "analytic"}}]))
    dev = {k: np.abs(analytic[k] - paper_on_mujoco[k]) for k in ("pitch", "yaw")}
    assert dev["pitch"].max() < 0.01 * 0.2 and dev["yaw"].max() < 0.2 * 0.1
    assert dev["pitch"][-1] < 1e-5 and dev["yaw"][-1] < 1e-4


def test_no_process_global_callback_is_left_set(paper_on_mujoco):
    assert CALLBACKS  # the bindings expose them
    assert all(getattr(mujoco, name)() is None for name in CALLBACKS)


def test_rotor_mode_runs_with_the_motor_limits_in_the_model():
    tr = simulate(load("paper-rotor", [{"run": {"duration": 1.0}}]))
    assert np.abs(tr["u_main"]).max() == P.u_max  # the actuation clips at the motor limit
    assert np.all(np.abs(tr["main_rotor"]) <= P.main_motor_gain * P.u_max + 1e-12)
