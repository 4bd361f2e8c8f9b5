"""The controller interface (control/interface.py, registry.py): a controller written outside the package,
selected by "module:Name", runs where the built-ins run; what it reads and declares is checked; a setting
it does not read is refused. The example is docs/controllers.md's own file (docs/examples/pd_gravity.py)."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.errors import InputError
from smpid_mujoco.scenarios import load

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "pd_gravity.py"
KIND = "pd_gravity:PDGravity"
DOUBLE_INTEGRATOR = {  # the second-order plant with nothing but x'' = u on each axis
    "plant": {"kind": "second-order"},
    "second_order": {axis: {"kp": 0.0, "kd": 0.0, "ki": 0.0, "g_amp": 0.0} for axis in ("yaw", "pitch")},
}


@pytest.fixture
def example(tmp_path, monkeypatch):
    """The example saved in a directory of its own, as a reader would, and that directory current."""
    shutil.copy(EXAMPLE, tmp_path / "pd_gravity.py")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_the_example_is_at_most_40_lines_and_shown_whole_in_the_docs():
    text = EXAMPLE.read_text()
    assert len(text.splitlines()) <= 40
    assert text.strip() in (ROOT / "docs" / "controllers.md").read_text()


def test_a_users_pd_follows_the_closed_form_of_its_critically_damped_loop(example):
    """On x'' = u the PD's error obeys e'' + 2 w e' + w^2 e = 0: e(t) = (e0 + w e0 t) e^(-w t) from rest. The
    run (zero-order hold at 1 ms) follows it to the hold's O(dt) (the bound: 1 % of e0), and its declared
    signal is a column of the run (0: no gravity on the second-order plant), the law's columns NaN."""
    w = 2.0
    s = load("paper", [{**DOUBLE_INTEGRATOR, "controller": {"kind": KIND, "options": {"bandwidth": w}},
                        "initial": {"yaw": 0.0, "pitch": 0.0, "yaw_rate": 0.0, "pitch_rate": 0.0},
                        "run": {"duration": 4.0}}])  # fmt: skip
    tr = simulate(s)
    assert tr.diverged is None
    t = tr["t"]
    for axis in ("yaw", "pitch"):
        e0 = getattr(s.reference, axis).setpoint
        exact = (e0 + w * e0 * t) * np.exp(-w * t)
        error = tr[f"{axis}_ref"] - tr[axis]
        assert np.max(np.abs(error - exact)) < 0.01 * e0, axis
    assert np.all(tr["gravity_term"] == 0.0)
    assert np.all(np.isnan(tr["kp_yaw"])) and np.all(np.isnan(tr["s_pitch"]))
    assert tr.meta["units"]["gravity_term"] == "rad/s^2"


def test_the_example_compensates_the_believed_gravity_at_the_set_point(example):
    """On the analytic TRMS (the paper's scenario with the cross-reaction fed forward) the pitch settles at
    its set-point: the gravity term is the believed holding moment there over the pitch inertia; without it
    a PD of w = 2 rad/s droops by about g / w^2."""
    s = load("paper", [{"plant": {"kind": "analytic"}, "run": {"duration": 20.0},
                        "controller": {"kind": KIND, "cross_reaction_feedforward": True}}])  # fmt: skip
    tr = simulate(s)
    g = tr["gravity_term"][0]
    assert g > 1.0  # rad/s^2: the beam's weight at 0.3 rad above rest
    assert abs(tr["pitch"][-1] - 0.3) < 0.05 * g / 4.0  # well inside the droop it would have without it


def test_the_command_line_runs_a_users_controller_and_refuses_what_it_does_not_read(example):
    exe = [sys.executable, "-m", "smpid_mujoco"]
    ok = subprocess.run([*exe, "simulate", "--controller", KIND, "--plant", "analytic", "--duration", "0.2",
                         "--set", "controller.options.bandwidth=3", "--out", "run.npz"], cwd=example,
                        capture_output=True, text=True)  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert "gravity_term" in np.load(example / "run.npz").files
    for setting, named in (
        (["--controller", KIND, "--set", "controller.yaw.lam=3"], "controller.yaw.lam: is not read"),
        (["--controller", KIND, "--set", "controller.options.nope=1"], "controller.options.nope: unknown field"),
        (["--controller", "pid", "--set", "controller.pitch.lam=20"], "controller.pitch.lam: is not read"),
        (["--controller", "smpid", "--set", "controller.yaw.pid_bandwidth=3"], "controller.yaw.pid_bandwidth"),
        (["--controller", "no_such_module:X"], "controller.kind: cannot import 'no_such_module'"),
        (["--controller", "lqi"], "controller.kind: = lqi commands motor voltages"),
    ):
        r = subprocess.run([*exe, "simulate", "--duration", "0.1", *setting], cwd=example, capture_output=True,
                           text=True)  # fmt: skip
        assert r.returncode == 2, (setting, r.stderr)
        assert named in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert "Traceback" not in r.stderr


def test_a_class_that_breaks_the_interface_is_refused_naming_the_rule(tmp_path, monkeypatch):
    (tmp_path / "bad_law.py").write_text(
        "from dataclasses import dataclass\n"
        "@dataclass\nclass Loose:\n    x: float = 1.0\n"
        "class NotFrozen:\n    Options = Loose\n    commands = 'acceleration'\n    signals = ()\n    reads = ()\n"
        "    def output(self, t, y, r, d): return 0.0, 0.0\n"
        "class Clash(NotFrozen):\n    Options = None\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    for name, rule in (("NotFrozen", "frozen dataclass"), ("Clash", "Options must be a dataclass")):
        with pytest.raises(InputError, match=rule):
            load("paper", [{"controller": {"kind": f"bad_law:{name}"}}])


def test_the_env_policy_of_a_users_controller_is_its_simulate_run(example):
    """envs.policy(module:Name, env) drives the environment exactly as simulate runs the scenario."""
    pytest.importorskip("gymnasium")
    from smpid_mujoco import envs
    from smpid_mujoco.config import override

    env = envs.TRMSEnv("paper-rotor", plant="analytic")
    env.scenario = override(env.scenario, {"run": {"duration": 0.5}, "controller": {"kind": KIND}})
    policy = envs.policy(KIND, env)
    obs, _ = env.reset(seed=0)
    yaw = [obs[0]]
    for _ in range(499):
        obs, *_ = env.step(policy(obs))
        yaw.append(obs[0])
    run = simulate(env.episode["scenario"])
    np.testing.assert_array_equal(np.array(yaw), run["yaw"][:500])


def test_a_users_kernel_controller_runs_as_lanes_equal_to_its_serial_runs(example):
    """Its lanes (batch_kernel.lanes_for: the lane loop with its functions) equal its serial runs bit for bit,
    compiled and not, its declared signal kept (the last row's) beside the law's gains (NaN: it has none)."""
    from smpid_mujoco.engines.batch import batchable, run_batch

    scenarios = [load("paper", [{"plant": {"kind": "analytic", "actuation": actuation}, "run": {"duration": 1.0},
                                 "controller": {"kind": KIND, "options": {"bandwidth": 1.0 + i},
                                                "cross_reaction_feedforward": True},
                                 "reference": {"yaw": {"setpoint": 0.1 * i}}}])
                 for i, actuation in enumerate(("torque", "rotor", "torque"))]  # fmt: skip
    for kernel in ("python", "numba"):
        same_shape = [s for s in scenarios if s.plant.actuation == "torque"]
        assert all(batchable(s) for s in same_shape)
        for lane, s in zip(run_batch(same_shape, kernel=kernel), same_shape, strict=True):
            serial = simulate(s)
            assert len(lane) == len(serial) and lane.diverged == serial.diverged
            for column, values in lane.arrays.items():
                expected = serial[column] if len(values) == len(lane) else serial[column][-1:]
                np.testing.assert_array_equal(values, expected, err_msg=column)
            assert lane["gravity_term"][0] > 1.0 and np.isnan(lane["kp_yaw"][0])


def test_a_campaign_says_which_controllers_are_not_lanes_before_it_starts(example):
    """sweep on the default engine: a user's kernel controller and LQI (plain functions that command voltages)
    go as lanes (nothing said); MPC (an ordinary class) is said in one line not to be a lane, and its runs
    are its simulate runs."""
    import pyarrow.parquet as pq

    for kind, said in ((KIND, False), ("lqi", False), ("mpc", True)):
        (example / "c.toml").write_text(
            'base = "trms-rotor"\ncases = 2\nseed = 1\n[set]\nplant.kind = "analytic"\nrun.duration = 0.5\n'
            f'controller.kind = "{kind}"\n'
        )
        out = f"out-{kind.split(':')[0]}"
        r = subprocess.run([sys.executable, "-m", "smpid_mujoco", "sweep", "c.toml", "--out", out], cwd=example,
                           capture_output=True, text=True, timeout=600)  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert ("is not a lane" in r.stderr) == said, r.stderr
        table = pq.read_table(example / out / "cases.parquet").to_pydict()
        assert len(table["run"]) == 2 and all(math.isfinite(v) for v in table["yaw.iae"])


def test_tune_tunes_a_users_controllers_options(example):
    """tune over [controller.options] fields (the PD's bandwidth): the best candidate beats the start on
    the same training draws (a PD too slow to reach the set-points in 3 s cannot succeed)."""
    from smpid_mujoco.campaign.tune import tune

    (example / "c.toml").write_text(
        'base = "paper"\ncases = 2\nseed = 3\n[set]\nplant.kind = "analytic"\nrun.duration = 3.0\n'
        f'controller.kind = "{KIND}"\ncontroller.cross_reaction_feedforward = true\n'
        "controller.options.bandwidth = 0.3\n[success]\ntolerance = 0.05\nsettle_by = 2.5\n"
    )
    result = tune(example / "c.toml", "controller.options.bandwidth=0.2:8,controller.options.damping=0.5:2",
                  budget=96, out=example / "t", quiet=True)  # fmt: skip
    assert result.tuned["controller.options.bandwidth"] > 1.0
    assert result.training["tuned"][0] > result.training["base"][0]


@pytest.mark.parametrize("kind, carried", [("super-twisting", "w_yaw"), ("lqi", "E_yaw")])
def test_the_kernel_form_built_ins_lanes_are_their_serial_runs_on_every_model(kind, carried):
    """The built-in kernel-form controllers (super-twisting's update advances w; LQI commands the voltages,
    its state the predicted rotors and the integrators) as analytic lanes on the three models under the
    lab's sensors and a delay, compiled: each lane its serial run bit for bit."""
    from smpid_mujoco.engines.batch import run_batch

    lab = {"encoder_counts_yaw": 4096, "encoder_counts_pitch": 4096, "noise_yaw": 1e-3, "noise_pitch": 1e-3,
           "rate": "filtered", "delay": 1}  # fmt: skip
    for name in ("standard", "rotondo2013", "tastemirov2017"):
        s = load("trms-rotor", [{"plant": {"kind": "analytic", "model": name}, "run": {"duration": 2.0},
                                 "controller": {"kind": kind}, "sensors": lab}])  # fmt: skip
        (lane,) = run_batch([s])
        serial = simulate(s)
        for column, values in lane.arrays.items():
            expected = serial[column] if len(values) == len(lane) else serial[column][-1:]
            np.testing.assert_array_equal(values, expected, err_msg=f"{name} {column}")
        assert lane[carried][-1] != 0.0 and serial.diverged is None
