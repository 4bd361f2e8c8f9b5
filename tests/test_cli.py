"""The command line end to end, as a user runs it (a real subprocess, real files)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from smpid_mujoco.params import TRMSParams
from smpid_mujoco.rotor import trim
from smpid_mujoco.trajectory import Trajectory, column_names

REQUIRED = (
    "t",
    "yaw",
    "pitch",
    "yaw_rate",
    "pitch_rate",
    "yaw_ref",
    "pitch_ref",
    "u_main",
    "u_tail",
    "v_yaw",
    "v_pitch",
    "s_yaw",
    "s_pitch",
    "kp_yaw",
    "kd_yaw",
    "ki_yaw",
    "kp_pitch",
    "kd_pitch",
    "ki_pitch",
)


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "smpid_mujoco", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_simulate_writes_every_column_with_one_row_per_control_step(tmp_path):
    out, csv = tmp_path / "run.npz", tmp_path / "run.csv"
    r = cli("simulate", "--duration", "2", "--out", str(out), "--csv", str(csv), "--json")
    assert r.returncode == 0, r.stderr
    tr = Trajectory.load_npz(out)
    assert set(REQUIRED) <= set(tr.arrays)
    assert list(tr.arrays) == list(column_names(("tail_rotor", "main_rotor", "cross_reaction")))
    assert all(len(a) == 2000 for a in tr.arrays.values())
    assert np.allclose(np.diff(tr["t"]), 1e-3, rtol=0, atol=1e-12)
    assert tr.meta["scenario"]["name"] == "paper" and tr.meta["scenario"]["run"]["duration"] == 2.0
    assert tr.meta["plant"]["plant"] == "mujoco" and tr.meta["plant"]["integrator"] == "RK4"
    assert tr.meta["plant"]["physics_step"] == 1e-3
    assert tr.meta["version"] and tr.meta["diverged"] is None
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    header = csv.read_text().splitlines()[0].split(",")
    assert header == list(tr.arrays) and table.shape == (2000, len(header))
    assert np.array_equal(table[:, header.index("pitch")], tr["pitch"])  # repr() round-trips floats
    metrics = json.loads(r.stdout)["metrics"]
    assert metrics["pitch"]["final_error"] == pytest.approx(tr["pitch_ref"][-1] - tr["pitch"][-1], rel=1e-12)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz"]  # no temporary left


def test_two_runs_of_one_scenario_are_bit_identical(tmp_path):
    for name in ("a.npz", "b.npz"):
        assert cli("simulate", "--duration", "1", "--out", str(tmp_path / name)).returncode == 0
    a, b = Trajectory.load_npz(tmp_path / "a.npz"), Trajectory.load_npz(tmp_path / "b.npz")
    for k in a.arrays:
        assert a[k].tobytes() == b[k].tobytes(), k


def test_table_is_printed_by_default():
    r = cli("simulate", "--duration", "0.5", "--plant", "second-order")
    assert r.returncode == 0 and r.stderr == ""
    lines = r.stdout.splitlines()
    assert lines[0].startswith("scenario paper: plant second-order")
    assert lines[1].split() == ["metric", "yaw", "pitch"] and lines[2].startswith("final_error [rad]")


@pytest.mark.parametrize(
    "args, says",
    [
        (["--scenario", "nope"], "--scenario: unknown scenario 'nope'"),
        (["--scenario", "missing.toml"], "--scenario: no such file"),
        (["--plant", "mujocco"], "invalid choice: 'mujocco'"),
        (["--set", "controller.pitch.lamda=3"], "controller.pitch.lamda: unknown field"),
        (["--set", "run.physics_step=abc"], "run.physics_step: must be a number"),
        (["--set", "noequals"], "--set: expected section.field=value"),
        (["--duration", "0"], "run.duration: must be > 0"),
        (["--duration", "-3"], "run.duration: must be > 0"),
        (["--duration", "inf"], "run.duration: must be a finite number"),
        (["--duration", "ten"], "invalid float value: 'ten'"),
        (["--set", "controller.yaw.lam=-30"], "controller.yaw.lam: must be > 0"),
        (["--set", "controller.pitch.gamma_p=0"], "controller.pitch.gamma_p: must be > 0"),
        (["--set", "run.physics_step=0"], "run.physics_step: must be >= 1e-06 and <= 0.1 s"),
        (["--set", "run.control_period=0.0025", "--set", "run.physics_step=0.001"], "whole multiple"),
        (["--set", "initial.pitch=nan"], "initial.pitch: must be a finite number"),
        (["--set", "controller.yaw.update_sign=minus"], "must be one of lyapunov, printed"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, args, says):
    r = cli("simulate", *args, "--out", str(tmp_path / "run.npz"), "--csv", str(tmp_path / "run.csv"))
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert says in r.stderr
    assert list(tmp_path.iterdir()) == []


def _write(path, text):
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    "content, says",
    [
        ("time,u_main,u_tail\n0,0,0\n", "missing column(s) t"),
        ("t,u_main\n0,0\n", "missing column(s) u_tail"),
        ("t,u_main,u_tail\n0,0,0\n0.5,abc,0\n", "line 3: u_main = 'abc' is not a number"),
        ("t,u_main,u_tail\n0,0,0\n0.5,0,0\n0.5,1,0\n", "line 4: t = 0.5 must be greater"),
        ("t,u_main,u_tail\n0,0,0\n1.0,0,0\n0.5,1,0\n", "strictly increasing"),
        ("t,u_main,u_tail\n0,nan,0\n", "u_main = nan must be finite"),
        ("t,u_main,u_tail\n0.2,0,0\n", "t must start at 0"),
        ("t,u_main,u_tail\n", "no data rows"),
        ("", "empty file"),
    ],
)
def test_malformed_inputs_csv_is_rejected(tmp_path, content, says):
    inputs = _write(tmp_path / "in.csv", content)
    r = cli("simulate", "--inputs", inputs, "--out", str(tmp_path / "run.npz"))
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run.npz").exists()


def test_rotor_inputs_beyond_the_motor_limit_are_rejected(tmp_path):
    inputs = _write(tmp_path / "in.csv", "t,u_main,u_tail\n0,3.0,0\n")
    r = cli("simulate", "--actuation", "rotor", "--inputs", inputs)
    assert r.returncode == 2 and "outside the motor limit +-2.5 V" in r.stderr


def test_output_into_a_missing_directory_is_bad_input(tmp_path):
    r = cli("simulate", "--out", str(tmp_path / "no" / "run.npz"))
    assert r.returncode == 2 and "--out: directory" in r.stderr


def test_replaying_the_trim_voltages_holds_the_beam(tmp_path):
    # Open loop on the voltage-driven model: the trim of 10 deg, started at rest on its
    # equilibrium (rotors spun up), holds the beam there.
    p = TRMSParams()
    psi = math.radians(10.0)
    u2, u1 = trim(p, psi)
    inputs = _write(tmp_path / "trim.csv", f"t,u_main,u_tail\n0,{u1!r},{u2!r}\n")
    tau1 = u1 * p.main_motor_gain
    out = tmp_path / "run.npz"
    r = cli(
        "simulate",
        "--plant",
        "analytic",
        "--actuation",
        "rotor",
        "--inputs",
        inputs,
        "--duration",
        "3",
        "--out",
        str(out),
        "--set",
        f"initial.pitch={psi!r}",
        "--set",
        "initial.yaw=0.0",
        "--set",
        f"initial.main_rotor={tau1!r}",
        "--set",
        f"initial.tail_rotor={u2 * p.tail_motor_gain!r}",
        "--set",
        f"initial.cross_reaction={p.kc * tau1!r}",
        "--set",
        "plant.friction=none",
    )
    assert r.returncode == 0, r.stderr
    tr = Trajectory.load_npz(out)
    assert tr.meta["mode"] == "open-loop" and tr.meta["inputs"].endswith("trim.csv")
    assert np.max(np.abs(tr["pitch"] - psi)) < 1e-12 and np.max(np.abs(tr["yaw"])) < 1e-12
    assert np.all(tr["u_main"] == u1) and np.all(np.isnan(tr["s_pitch"]))


def test_a_diverging_run_says_when_keeps_its_rows_and_exits_3(tmp_path):
    out = tmp_path / "run.npz"
    r = cli("simulate", "--scenario", "paper-rotor", "--plant", "analytic", "--out", str(out))
    assert r.returncode == 3
    assert "run diverged at t = " in r.stderr and "exceeds run.max_abs_angle" in r.stderr
    tr = Trajectory.load_npz(out)
    d = tr.meta["diverged"]
    assert 0 < len(tr) == d["step"] < 10_000
    assert d["time"] == pytest.approx(len(tr) * 1e-3, rel=1e-12)
    assert np.all(np.abs(tr["yaw"]) <= 2 * math.pi)  # every kept row is within the bounds
    assert abs(d["state"]["yaw"]) > 2 * math.pi or abs(d["state"]["pitch"]) > 2 * math.pi


def test_scenarios_lists_builtins_and_shows_a_loadable_toml(tmp_path):
    r = cli("scenarios")
    assert r.returncode == 0 and [line.split()[0] for line in r.stdout.splitlines()] == [
        "paper",
        "paper-rotor",
        "second-order",
        "lab",
        "lab-rotor",
        "trms-rotor",
        "trms-rotor-models",
    ]
    r = cli("scenarios", "--show", "paper-rotor")
    path = _write(tmp_path / "mine.toml", r.stdout)
    r2 = cli("simulate", "--scenario", path, "--duration", "0.1", "--json")
    assert r2.returncode == 0 and json.loads(r2.stdout)["actuation"] == "rotor"
