"""The batch engine (smpid_mujoco.engines.batch): lane i of a batch equals the serial simulate of its scenario —
every column it returns, its length and its divergence record — over a grid of options, with lanes that
differ in parameters, initial states, set-points and the law's settings within one batch."""

import zlib

import numpy as np
import pytest

from smpid_mujoco.engines.batch import batchable, run_batch
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load

OPTIONS = {
    "paper": {},
    "boundary-layer+conditional-integration+projection+eq23": {
        "controller": {
            "yaw": {"boundary_layer": 0.05, "conditional_integration": True},
            "pitch": {"projection": True, "lm_mode": "eq23"},
        }
    },
    "sigma+dead-zone+printed-sign": {
        "controller": {"yaw": {"sigma": 0.5, "dead_zone": 0.01}, "pitch": {"update_sign": "printed"}}
    },
    "adaptation-off+lam+gains": {
        "controller": {"yaw": {"adaptation": False, "lam": 12.0}, "pitch": {"kp0": 2.0, "gamma_d": 3.0}}
    },
    "no-coulomb-friction+substeps": {"plant": {"friction": "none"}, "run": {"physics_step": 0.0005}},
    "smooth-friction": {"plant": {"friction": "smooth"}},
    "diverging-at-rate-0.3": {"run": {"max_abs_rate": 0.3}},
    "pitch-stops": {"params": {"pitch_range": [-1.0, 0.55]}, "reference": {"pitch": {"setpoint": 0.8}}},
    # an unstable leak (dt gamma_d sigma = 1e4): kd runs off to infinity; in rotor actuation the saturated
    # motors keep the beam in bounds, and the run fails when the law's output stops being a number
    "diverging-gains": {
        "controller": {"yaw": {"sigma": 1e6, "gamma_d": 10.0, "projection": False, "conditional_integration": False}}
    },
}
# the actuation's extras: feed-forwards, motor-lag compensation, prefilters
COMPILED_OPTIONS = {
    "gravity-feedforward": {"controller": {"gravity_feedforward": True}},
    "cross-reaction-feedforward": {"controller": {"cross_reaction_feedforward": True}},
    "lag-compensation+both-feedforwards": {
        "controller": {"gravity_feedforward": True, "cross_reaction_feedforward": True, "motor_lag_compensation": 0.3}
    },
    "prefiltered-set-points": {"reference": {"yaw": {"prefilter": 1.0}, "pitch": {"prefilter": 5.0}}},
    "friction-feedforward+moving-references": {
        "controller": {"friction_feedforward": 0.7, "gravity_feedforward": True},
        "reference": {
            axis: {"waveform": "square", "amplitude": 0.1, "period": 2.0, "max_rate": 0.3, "max_accel": 1.0}
            for axis in ("yaw", "pitch")
        },
    },
    "pid+anti-windup": {"controller": {"kind": "pid", "yaw": {"conditional_integration": True}}},
    "the-trms-rotor-configuration": {
        "controller": {
            "gravity_feedforward": True,
            "cross_reaction_feedforward": True,
            "motor_lag_compensation": 0.3,
            "yaw": {"boundary_layer": 0.05, "projection": True},
        },
        "reference": {"yaw": {"prefilter": 1.0}, "pitch": {"prefilter": 5.0}},
        "initial": {"main_rotor": 0.1, "tail_rotor": -0.05},
    },
}
KINDS = ("smpid", "fixed-gains", "smc", "boundary-layer")


def lanes(actuation: str, option: dict, n: int = 6, kind: str = "analytic") -> list:
    rng = np.random.default_rng(zlib.crc32(f"{actuation}{option}".encode()))  # the same lanes in every process
    out = []
    for i in range(n):
        lane = {
            "plant": {"kind": kind, "actuation": actuation},
            "run": {"duration": 3.0 if kind == "analytic" else 2.0},
            "params": {
                "I1": 0.068 * (1 + 0.2 * rng.uniform(-1, 1)),
                "kc": rng.uniform(-0.24, 0.24),
                "B1_yaw": 0.1 * (1 + 0.3 * rng.uniform(-1, 1)),
                "Mg": 0.32 * (1 + 0.1 * rng.uniform(-1, 1)),
            },  # fmt: skip
            "initial": {"pitch": rng.uniform(-0.1, 0.1), "yaw_rate": rng.uniform(-0.05, 0.05)},
            "reference": {"yaw": {"setpoint": rng.uniform(-0.5, 0.5)}},
            "controller": {"kind": KINDS[i % len(KINDS)], "pitch": {"lam": 30.0 * (1 + 0.5 * rng.uniform(-1, 1))}},
        }
        out.append(load("paper", [lane, option], strict=False))  # (each kind takes what it reads)
    return out


def assert_each_lane_is_its_serial_run(batch, scenarios) -> None:
    """Every column a lane returns equals the serial run's bit for bit (the gains: its last row), and so
    do its length and its divergence record."""
    for lane, s in zip(batch, scenarios, strict=True):
        serial = simulate(s)
        assert len(lane) == len(serial) and lane.diverged == serial.diverged
        for column, values in lane.arrays.items():
            expected = serial[column] if len(values) == len(lane) else serial[column][-1:]
            np.testing.assert_array_equal(values, expected, err_msg=column)


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("name", OPTIONS)
def test_every_lane_equals_the_serial_run_of_its_scenario(actuation, name, kernel):
    if kernel == "numba":
        pytest.importorskip("numba")  # the batch extra; make test installs it
    scenarios = lanes(actuation, OPTIONS[name])
    assert all(batchable(s) for s in scenarios)
    batch = run_batch(scenarios, kernel=kernel)
    for lane, s in zip(batch, scenarios):
        serial = simulate(s)
        assert len(lane) == len(serial) and lane.diverged == serial.diverged
        for column, values in lane.arrays.items():
            expected = serial[column] if column in ("t", "yaw_ref", "pitch_ref") or len(values) == len(lane) else None
            if expected is None:  # the gains: the last row's only
                expected = serial[column][-1:]
            np.testing.assert_array_equal(values, expected, err_msg=column)
    if "diverging" in name:
        assert any(lane.diverged for lane in batch)
    if name == "pitch-stops":  # the beam held at its stop in every lane
        assert all(lane["pitch"].max() == 0.55 for lane in batch)
    if name == "diverging-gains" and actuation == "rotor":
        assert any("output is not finite" in lane.diverged["reason"] for lane in batch if lane.diverged)


@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("name", COMPILED_OPTIONS)
def test_the_compiled_kernel_takes_feedforwards_lag_compensation_and_prefilters(actuation, name):
    """Each lane, with the actuation's feed-forwards (gravity, the cross-reaction's model), motor-lag
    compensation and prefiltered set-points, equals its serial run bit for bit — references included."""
    scenarios = lanes(actuation, COMPILED_OPTIONS[name])
    assert all(batchable(s) for s in scenarios)
    batch = run_batch(scenarios, kernel="numba")
    assert_each_lane_is_its_serial_run(batch, scenarios)
    if "prefilter" in name or "configuration" in name:
        assert all(np.ptp(lane["pitch_ref"]) > 0.01 for lane in batch)  # the reference moves


# the real-machine conditions and every reference waveform: lanes too, on every option of each
CONDITION_OPTIONS = {
    "lab-sensors+delay": {
        "sensors": {
            "encoder_counts_yaw": 4096,
            "encoder_counts_pitch": 2048,
            "noise_yaw": 1e-3,
            "noise_pitch": 2e-3,
            "rate": "filtered",
            "rate_bandwidth": 50.0,
            "delay": 2,
            "seed": 5,
        },
    },  # fmt: skip
    "levant+noise": {"sensors": {"noise_pitch": 1e-3, "rate": "levant", "levant_L": 50.0, "seed": 9}},
    "rate-limited-square+steps": {
        "reference": {
            "yaw": {"waveform": "square", "amplitude": 0.2, "period": 2.0, "max_rate": 0.5, "max_accel": 2.0},
            "pitch": {"steps": [[0.5, 0.3]], "max_accel": 1.0},
        }
    },
    "kalman+encoders+delay": {
        "sensors": {"encoder_counts_yaw": 4096, "noise_pitch": 1e-3, "rate": "kalman", "delay": 1, "seed": 4}
    },
    "eso+disturbance-feedforward": {
        "sensors": {"noise_yaw": 1e-3, "rate": "eso", "eso_bandwidth": 20.0, "seed": 2},
        "controller": {"yaw": {"disturbance_feedforward": True}, "pitch": {"disturbance_feedforward": True}},
        "disturbance": {"pitch": {"step_value": 0.02, "step_time": 0.5}},
    },
    "encoder+difference": {"sensors": {"encoder_counts_yaw": 1000, "rate": "difference"}},
    "disturbances": {
        "disturbance": {
            "yaw": {"step_value": 0.01, "step_time": 1.0, "noise_std": 0.002, "noise_bandwidth": 5.0},
            "pitch": {"sine_amplitude": 0.01, "sine_frequency": 0.5},
        }
    },
    "sine+triangle": {
        "reference": {
            "yaw": {"waveform": "sine", "amplitude": 0.2, "period": 4.0, "offset": 0.1},
            "pitch": {"waveform": "triangle", "amplitude": 0.1, "period": 2.0},
        }
    },
    "square+prefilter+steps": {
        "reference": {
            "pitch": {"waveform": "square", "amplitude": 0.1, "period": 2.0, "prefilter": 3.0},
            "yaw": {"steps": [[0.5, 0.3], [2.0, -0.1]], "prefilter": 2.0},
        }
    },
}


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("name", CONDITION_OPTIONS)
def test_lanes_take_sensors_delay_disturbances_and_every_waveform(name, actuation, kernel):
    """Encoders, noise streams, each rate estimator, the delay line, disturbances, and every reference
    waveform (steps, sine, square, triangle, through the prefilter or not): each lane equals its serial run."""
    if kernel == "numba":
        pytest.importorskip("numba")
    scenarios = lanes(actuation, CONDITION_OPTIONS[name], n=4)
    assert all(batchable(s) for s in scenarios)
    batch = run_batch(scenarios, kernel=kernel)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    if "reference" in CONDITION_OPTIONS[name]:
        assert all(np.ptp(lane["yaw_ref"]) > 0.05 for lane in batch)  # the reference moves


IDENTIFIED_OPTIONS = {
    "trms-rotor-models": {},
    "lab-sensors+delay": CONDITION_OPTIONS["lab-sensors+delay"],
    "no-feedforwards": {
        "controller": {"gravity_feedforward": False, "cross_reaction_feedforward": False, "motor_lag_compensation": 0.0}
    },
    "disturbances+sine": {**CONDITION_OPTIONS["disturbances"], "reference": {"yaw": {"waveform": "sine"}}},
}


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("name", IDENTIFIED_OPTIONS)
def test_the_identified_models_are_lanes_among_the_standard_models(name, kernel):
    """rotondo2013 and tastemirov2017 (each model's own equations, rotor estimate and feed-forwards:
    kernels/identified.py) in one batch with the standard model, under every controller kind: each lane
    equals its serial run bit for bit."""
    if kernel == "numba":
        pytest.importorskip("numba")
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    scenarios = []
    for i in range(6):
        lane = {
            "plant": {"kind": "analytic", "model": ("standard", "rotondo2013", "tastemirov2017")[i % 3]},
            "run": {"duration": 3.0},
            "initial": {"yaw": rng.uniform(-0.1, 0.1), "pitch": rng.uniform(-0.1, 0.1)},
            "controller": {"kind": ("smpid", "pid")[i // 3]},
        }
        scenarios.append(load("trms-rotor-models", [lane, IDENTIFIED_OPTIONS[name]]))
    assert all(batchable(s) for s in scenarios)
    batch = run_batch(scenarios, kernel=kernel)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    assert all(np.ptp(lane["u_main"]) > 0.1 for lane in batch)  # the motors work


@pytest.mark.parametrize("kernel", ["python", "numba"])
def test_lanes_whose_controller_believes_another_plant_equal_their_serial_runs(kernel):
    """The controller's model apart from the plant ([controller.model]): a standard plant whose controller
    believes other inertias, gravity and cross-reaction; identified plants driven through the standard
    model's actuation; a standard plant driven through an identified model's — in one batch, each lane
    its serial run bit for bit."""
    if kernel == "numba":
        pytest.importorskip("numba")
    ff = {"gravity_feedforward": True, "cross_reaction_feedforward": True, "motor_lag_compensation": 0.3}
    beliefs = [
        ("standard", {"name": "standard", "params": {"I1": 0.08, "I2": 0.025, "Mg": 0.28, "kc": 0.1}}),
        ("rotondo2013", {"name": "standard"}),
        ("tastemirov2017", {"name": "standard", "params": {"Mg": 0.3}}),
        ("standard", {"name": "tastemirov2017"}),
        ("rotondo2013", {"name": "tastemirov2017"}),
        ("standard", {}),
    ]
    scenarios = [
        load(
            "trms-rotor-models",
            [
                {
                    "plant": {"kind": "analytic", "model": plant},
                    "run": {"duration": 3.0},
                    "controller": {**ff, "model": belief},
                }
            ],
        )  # fmt: skip
        for plant, belief in beliefs
    ]
    assert [s.controller.model.name for s in scenarios][1:4] == ["standard", "standard", "tastemirov2017"]
    assert scenarios[0].controller.model.params.I2 == 0.025 != scenarios[0].params.I2
    assert all(batchable(s) for s in scenarios)
    batch = run_batch(scenarios, kernel=kernel)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    assert all(np.ptp(lane["u_main"]) > 0.1 for lane in batch)  # the motors work


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("plant", ["analytic", "mujoco"])
def test_lanes_take_the_motors_dac_and_dead_zone(plant, kernel):
    """plant.dac_bits and plant.motor_dead_zone (conditions.MotorInputs) on the three models' analytic lanes
    and the standard model's MuJoCo lanes, closed loop: each lane its serial run; the applied voltages
    are DAC levels, and none lies inside the dead zone but 0."""
    if kernel == "numba":
        pytest.importorskip("numba")
    from smpid_mujoco.engines.batch import mujoco_batchable, run_mujoco_batch

    models = ("standard", "rotondo2013", "tastemirov2017") if plant == "analytic" else ("standard",) * 3
    scenarios = [
        load(
            "trms-rotor-models",
            [{"plant": {"kind": plant, "model": m, "dac_bits": bits, "motor_dead_zone": dz}, "run": {"duration": 2.0}}],
        )  # fmt: skip
        for m, bits, dz in zip(models, (8, 12, 0), (0.0, 0.05, 0.2))
    ]
    run = run_batch if plant == "analytic" else run_mujoco_batch
    assert all((batchable if plant == "analytic" else mujoco_batchable)(s) for s in scenarios)
    batch = run(scenarios, kernel=kernel)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    from smpid_mujoco.trms import MODELS

    limits = MODELS[models[0]].voltage_limits(scenarios[0].params)
    levels = batch[0]["u_tail"] / (2 * limits[0] / 2**8)
    np.testing.assert_array_equal(levels, np.round(levels))  # 8 bits: whole levels only
    serial = simulate(scenarios[2])  # the dead zone: 0 within 0.2 V, the command less 0.2 V sign(u) beyond
    cmd = serial["u_main_cmd"]
    expected = np.where(np.abs(cmd) <= 0.2, 0.0, cmd - 0.2 * np.sign(cmd))
    np.testing.assert_allclose(serial["u_main"], expected, rtol=0, atol=1e-15)
    assert np.ptp(batch[2]["u_main"]) > 0.1 and np.any(np.abs(cmd) <= 0.2)


def test_a_csv_reference_is_a_lane(tmp_path):
    path = tmp_path / "reference.csv"
    path.write_text("t,yaw,pitch\n0,0.1,0.0\n0.7,0.3,-0.1\n1.9,-0.2,0.05\n")
    csv = {
        "reference": {"yaw": {"waveform": "csv", "file": str(path)}, "pitch": {"waveform": "csv", "file": str(path)}}
    }
    scenarios = lanes("torque", csv, n=3)
    batch = run_batch(scenarios)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    assert set(np.unique(batch[0]["yaw_ref"])) == {0.1, 0.3, -0.2}


def test_what_a_batch_cannot_take_is_said_and_refused():
    base = [{"plant": {"kind": "analytic"}}]
    assert batchable(load("paper", base))
    for change in ({"plant": {"kind": "mujoco"}}, {"plant": {"kind": "rigid"}}):
        assert not batchable(load("paper", [*base, change])), change
    for change in (  # the PID, the actuation's extras, the conditions, the waveforms: lanes too
        {"controller": {"kind": "pid"}},
        {"controller": {"gravity_feedforward": True}},
        {"reference": {"pitch": {"prefilter": 2.0}}},
        {"sensors": {"noise_yaw": 1e-3}},
        {"reference": {"pitch": {"steps": [[1.0, 0.2]]}}},
        {"reference": {"yaw": {"waveform": "sine"}}},
        {"disturbance": {"yaw": {"step_value": 0.01}}},
        {"plant": {"model": "rotondo2013", "actuation": "rotor"}},
    ):
        s = load("paper", [*base, change])
        assert batchable(s), change
    with pytest.raises(ValueError, match="one shape"):
        run_batch([load("paper", base), load("paper", [*base, {"run": {"duration": 1.0}}])])


MUJOCO_OPTIONS = {
    "paper": {},
    "layer+sigma+projection+eq23+conditional-integration": {
        "controller": {
            "yaw": {"boundary_layer": 0.05, "sigma": 0.5, "conditional_integration": True},
            "pitch": {"projection": True, "lm_mode": "eq23", "dead_zone": 0.01},
        }
    },
    "no-coulomb-friction+substeps+implicitfast": {
        "plant": {"friction": "none", "integrator": "implicitfast"},
        "run": {"physics_step": 0.0005},
    },
    "diverging-at-rate-0.3": {"run": {"max_abs_rate": 0.3}},
    "pitch-stops": {"params": {"pitch_range": [-1.0, 0.55]}, "reference": {"pitch": {"setpoint": 0.8}}},
    "diverging-gains": OPTIONS["diverging-gains"],
    "smooth-friction": {"plant": {"friction": "smooth", "friction_velocity": 0.01}},
    "lab-sensors+delay": CONDITION_OPTIONS["lab-sensors+delay"],
    "levant+noise": CONDITION_OPTIONS["levant+noise"],
    "disturbances+waveforms": {**CONDITION_OPTIONS["disturbances"], **CONDITION_OPTIONS["sine+triangle"]},
}


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("name", MUJOCO_OPTIONS)
def test_every_mujoco_lane_equals_the_serial_run_of_its_scenario(name, actuation, kernel):
    from smpid_mujoco.engines.batch import mujoco_batchable, run_mujoco_batch

    scenarios = lanes(actuation, MUJOCO_OPTIONS[name], kind="mujoco")
    assert all(mujoco_batchable(s) for s in scenarios)
    batch = run_mujoco_batch(scenarios, kernel=kernel)
    assert_each_lane_is_its_serial_run(batch, scenarios)
    if "diverging" in name:
        assert any(lane.diverged for lane in batch)
    if name == "pitch-stops":  # the beam at its joint's limit in every lane (a soft constraint)
        assert all(0.54 < lane["pitch"].max() < 0.55 + 0.07 for lane in batch)
    if name == "diverging-gains" and actuation == "rotor":
        assert any("output is not finite" in lane.diverged["reason"] for lane in batch if lane.diverged)
    assert not mujoco_batchable(
        load("paper", [{"plant": {"kind": "mujoco", "model": "rotondo2013", "actuation": "rotor"}}])
    )


@pytest.mark.parametrize("actuation", ["torque", "rotor"])
@pytest.mark.parametrize("name", COMPILED_OPTIONS)
def test_compiled_mujoco_lanes_take_feedforwards_lag_compensation_and_prefilters(name, actuation):
    from smpid_mujoco.engines.batch import mujoco_batchable, run_mujoco_batch

    scenarios = lanes(actuation, COMPILED_OPTIONS[name], n=4, kind="mujoco")
    assert all(mujoco_batchable(s) for s in scenarios)
    assert_each_lane_is_its_serial_run(run_mujoco_batch(scenarios, kernel="numba"), scenarios)


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("actuation", ["torque", "rotor"])
def test_open_loop_mujoco_lanes_are_simulate_with_those_inputs(actuation, kernel):
    """run_mujoco_batch(..., inputs=seq): each lane equals simulate(s, inputs=seq) (loop.Replay) bit for bit,
    lanes differing in parameters and initial angles, a disturbance pushing one of them."""
    from smpid_mujoco.engines.batch import run_mujoco_batch
    from smpid_mujoco.inputs import InputSequence

    if kernel == "numba":
        pytest.importorskip("numba")
    t = np.arange(0.0, 1.0, 0.05)
    rng = np.random.default_rng(4)
    scale = 0.01 if actuation == "torque" else 1.5
    seq = InputSequence(tuple(t.tolist()), tuple((scale * rng.uniform(-1, 1, len(t))).tolist()),
                        tuple((scale * rng.uniform(-1, 1, len(t))).tolist()), source="test")  # fmt: skip
    scenarios = [
        load("paper", [{"plant": {"kind": "mujoco", "actuation": actuation}, "run": {"duration": 1.0},
                        "params": {"I2": 0.02 * (1 + 0.1 * k)}, "initial": {"yaw": 0.05 * k, "pitch": -0.03 * k},
                        "disturbance": {"yaw": {"step_value": 0.002 * (k == 2)}}}])
        for k in range(3)
    ]  # fmt: skip
    for lane, s in zip(run_mujoco_batch(scenarios, kernel=kernel, inputs=seq), scenarios, strict=True):
        serial = simulate(s, inputs=seq)
        assert len(lane) == len(serial) and lane.diverged == serial.diverged and lane.meta["mode"] == "open-loop"
        for column in ("t", "yaw", "pitch", "u_tail", "u_main"):
            np.testing.assert_array_equal(lane[column], serial[column], err_msg=column)
