"""Every bad input of the hostile-input probe: exit 2, one line naming the field and what it allows, no file.

Each case is a reproducer of a traceback, a silent wrong result or a damaged file found
by probing the command line as a user would; the numbers that bound each field are in
the schema (``smpid-mujoco scenarios --show paper`` prints them).
"""

import os

import pytest
from conftest import one_line_error, run_cli

HUGE_INT = "9" * 400


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _nothing_written(d):
    assert sorted(os.listdir(d)) == [p for p in sorted(os.listdir(d)) if not p.startswith(".")]
    assert not [p for p in os.listdir(d) if p.endswith((".npz", ".csv", ".rrd", ".part", ".TXT"))]


@pytest.mark.parametrize(
    "args, says",
    [
        (["--duration", "1e308"], "run.duration: must be > 0 and <= 3600 s, got 1e+308"),
        (["--duration", "1e-320"], "must be at least one control period"),
        (["--set", "run.physics_step=1e-320", "--set", "run.control_period=1e-320"], "run.control_period: must be"),
        (["--set", f"run.duration={HUGE_INT}"], "run.duration: must be a finite number > 0 and <= 3600 s"),
        (["--set", f"initial.yaw=-{HUGE_INT}"], "initial.yaw: must be a finite number"),
        (["--set", "controller.pitch.pid_bandwidth=1e200", "--controller", "pid"], "pid_bandwidth: must be > 0"),
        (["--plant", "rigid", "--set", "params.Mg=4e206"], "params.Mg: must be >= 0 and <= 100 N*m"),
        (["--set", "controller.pitch.k=1e12"], "controller.pitch.k: must be > 0 and <= 1e+06"),
        (["--set", "controller.pitch.k=1e300"], "controller.pitch.k: must be > 0 and <= 1e+06"),
        (["--set", "controller.pitch.lam=1e308"], "controller.pitch.lam: must be > 0 and <= 10000"),
        (
            ["--set", "run.duration=3600", "--set", "run.control_period=1e-5", "--set", "run.physics_step=1e-5"],
            "at most 5000000 are allowed",
        ),
        (["--set", "reference.yaw.steps=[[1, 1e9]]"], "reference.yaw.steps[0]"),
        (["--set", "name=" + "x" * 300], "name: must be at most 200 characters"),
        (["--set", "controller.yaw.kp_range=[1, 2, 3]"], "must be an array of 2 numbers"),
        (["--set", "plant.kind=[1]"], "plant.kind: must be one of mujoco"),
        (["--set", "controller=1"], "controller: must be a table of fields"),
        (["--set", "params.I1=0.021"], "params.I1: = 0.021 kg*m^2 must exceed I2 + m*d^2"),
        (["--actuation", "rotor", "--set", "params.Tp=1.1"], "params.Tp: = 1.1 s must differ from the main motor lag"),
        (
            ["--set", "sensors.seed=9223372036854775808"],
            "seed: must be >= 0 and <= 9223372036854775807, got 9223372036854775808",
        ),
        (
            ["--set", "disturbance.yaw.sine_amplitude=0.01", "--set", "disturbance.yaw.sine_frequency=999"],
            "disturbance.yaw.sine_frequency: = 999 Hz is not below the control rate's Nyquist frequency 500 Hz",
        ),
        (
            ["--set", "disturbance.pitch.sine_amplitude=0.01", "--set", "disturbance.pitch.sine_frequency=1000"],
            "disturbance.pitch.sine_frequency: = 1000 Hz is not below",
        ),
    ],
)
def test_out_of_range_values_are_bad_input(in_tmp, args, says):
    code, out, err = run_cli("simulate", *args, "--out", "run.npz", "--rrd", "run.rrd")
    assert code == 2 and out == ""
    one_line_error(err, says)
    assert os.listdir(in_tmp) == []


# The parameter sets MuJoCo refuses to compile are refused on every plant, with or without a recording:
# whether a run is valid never depends on which plant or outputs it uses.
@pytest.mark.parametrize("plant", ["mujoco", "rigid", "analytic", "second-order"])
@pytest.mark.parametrize("rrd", [False, True])
@pytest.mark.parametrize(
    "setting, says", [("params.I2=1e-12", "params.I2: must be >= 0.001"), ("params.l_m=1e-20", "params.l_m: must be")]
)
def test_parameter_sets_mujoco_refuses_are_refused_on_every_plant(in_tmp, plant, rrd, setting, says):
    code, _, err = run_cli("simulate", "--plant", plant, "--set", setting, *(["--rrd", "a.rrd"] if rrd else []))
    assert code == 2
    one_line_error(err, says)
    assert os.listdir(in_tmp) == []


def test_nested_too_deeply_is_bad_input_in_toml_and_in_set(in_tmp):
    (in_tmp / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    code, _, err = run_cli("simulate", "--scenario", "deep.toml")
    assert code == 2
    one_line_error(err, "--scenario: deep.toml is nested too deeply")
    code, _, err = run_cli("simulate", "--set", "reference.yaw.steps=" + "[" * 5000 + "]" * 5000)
    assert code == 2
    one_line_error(err, "nested too deeply")
    (in_tmp / "tables.toml").write_text("[" + ".".join(["a"] * 3000) + "]\n")
    code, _, err = run_cli("simulate", "--scenario", "tables.toml")
    assert code == 2 and "Traceback" not in err


def test_a_huge_integer_in_a_toml_file_names_its_field(in_tmp):
    (in_tmp / "s.toml").write_text(f"[run]\nduration = {HUGE_INT}\n")
    code, _, err = run_cli("simulate", "--scenario", "s.toml")
    assert code == 2
    one_line_error(err, "run.duration: must be a finite number > 0 and <= 3600 s, got an integer of 400 digits")


def test_a_utf8_byte_order_mark_is_accepted_in_toml_and_csv(in_tmp):
    (in_tmp / "s.toml").write_bytes(b"\xef\xbb\xbf[run]\nduration = 0.05\n")
    (in_tmp / "in.csv").write_bytes(b"\xef\xbb\xbft,u_main,u_tail\n0,0.01,0\n")
    code, out, err = run_cli("simulate", "--plant", "analytic", "--scenario", "s.toml", "--inputs", "in.csv")
    assert code == 0, err
    assert "open-loop, 50 steps" in out


@pytest.mark.parametrize(
    "content, says",
    [(b"t,u_main,u_tail\n0,\xff,0\n", "is not UTF-8 text"), (b"t,u_main,u_tail\n0,1e400,0\n", "must be finite")],
)
def test_unreadable_inputs_are_bad_input(in_tmp, content, says):
    (in_tmp / "in.csv").write_bytes(content)
    code, _, err = run_cli("simulate", "--inputs", "in.csv", "--out", "run.npz")
    assert code == 2
    one_line_error(err, says)
    assert sorted(os.listdir(in_tmp)) == ["in.csv"]


def test_an_unreadable_scenario_file_is_bad_input(in_tmp):
    (in_tmp / "s.toml").write_bytes(b"name = '\xff'\n")
    code, _, err = run_cli("simulate", "--scenario", "s.toml")
    assert code == 2
    one_line_error(err, "--scenario: s.toml is not UTF-8 text")
    code, _, err = run_cli("simulate", "--scenario", str(in_tmp))
    assert code == 2 and "Traceback" not in err


def test_the_motor_limit_holds_for_the_library_entry_too():
    from smpid_mujoco import InputError, load_scenario, simulate
    from smpid_mujoco.inputs import InputSequence

    sc = load_scenario("paper-rotor", overrides={"plant.kind": "analytic", "run.duration": 0.01})
    over = InputSequence(t=(0.0,), u_tail=(0.0,), u_main=(2.6,), source="mine")
    with pytest.raises(InputError, match=r"u_main: = 2.6 V at t = 0 s is outside the motor limit \+-2.5 V"):
        simulate(sc, inputs=over)


def test_a_hand_built_scenario_is_validated_by_the_library_entry():
    import dataclasses

    from smpid_mujoco import InputError, load_scenario, simulate

    sc = load_scenario("paper")
    bad = dataclasses.replace(sc, run=dataclasses.replace(sc.run, duration=-1.0))
    with pytest.raises(InputError) as err:
        simulate(bad)
    assert err.value.field == "run.duration"


def test_scenarios_show_names_its_own_option():
    code, out, err = run_cli("scenarios", "--show", "nope")
    assert code == 2 and out == ""
    one_line_error(
        err, "--show: unknown scenario 'nope'; built-ins: paper, paper-rotor, second-order, lab, lab-rotor, trms-rotor"
    )


def test_the_largest_seed_the_schema_prints_is_accepted(in_tmp):
    """sensors.seed's printed maximum, 2**63 - 1, is a seed (an integer compared exactly, not as a double)."""
    code, out, err = run_cli("simulate", "--set", "sensors.seed=9223372036854775807", "--set", "sensors.noise_yaw=1e-3",
                             "--duration", "0.1", "--plant", "analytic")  # fmt: skip
    assert code == 0, err
    code, out, _ = run_cli("scenarios", "--show", "paper")
    assert "(>= 0 and <= 9223372036854775807)" in out
