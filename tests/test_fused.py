"""The fused loop (smpid_mujoco/engines/fused.py) is the readable loop, bit for bit, on every option of the law.

It calls the law's and the actuation's kernels and repeats MujocoPlant's step in one loop; each case here
runs a scenario both ways (simulate(..., fuse=False) is the readable loop)
and compares every array, the divergence record and the state the objects are left in.
"""

import numpy as np
import pytest
from conftest import scenario

from smpid_mujoco.engines.fused import fused_loop
from smpid_mujoco.engines.loop import ClosedLoop, make_plant, simulate

AXIS_OPTIONS = [
    [],
    ["boundary_layer=0.2"],
    ["boundary_layer=0.2", "dead_zone=0.3"],
    ["sigma=0.5"],
    ["projection=true", "kp_range=[4.0, 6.0]", "kd_range=[4.5, 5.5]", "ki_range=[0.0, 8.0]"],
    ['lm_mode="eq23"'],
    ['update_sign="printed"'],
    ["adaptation=false"],
    ["lam=5.0", "k=0.3", "rho=0.2", "lm=0.0", "gamma_p=3.0"],
]


def _both(*sets, duration=2.0):
    sc = scenario("paper", f"run.duration={duration}", *sets)
    return simulate(sc), simulate(sc, fuse=False)


ACTUATIONS = [[], ['plant.actuation="rotor"']]


def _same(a, b):
    assert list(a.arrays) == list(b.arrays)
    for k in a.arrays:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    assert a.diverged == b.diverged


@pytest.mark.parametrize("actuation", ACTUATIONS, ids=["torque", "rotor"])
@pytest.mark.parametrize(
    "options", AXIS_OPTIONS + [["conditional_integration=true"]], ids=lambda o: ",".join(o) or "paper"
)
def test_every_option_of_the_law_gives_the_same_arrays(options, actuation):
    sets = [f"controller.{axis}.{o}" for axis in ("yaw", "pitch") for o in options]
    _same(*_both(*sets, *actuation))


@pytest.mark.parametrize("actuation", ACTUATIONS, ids=["torque", "rotor"])
@pytest.mark.parametrize("kind", ["smpid", "fixed-gains", "smc", "boundary-layer"])
def test_every_variant_of_the_law_gives_the_same_arrays(kind, actuation):
    _same(*_both(f'controller.kind="{kind}"', *actuation))


@pytest.mark.parametrize(
    "sets",
    [
        ['plant.friction="none"'],
        ['plant.friction="smooth"', "plant.friction_velocity=0.01"],
        ['plant.actuation="rotor"', 'plant.friction="smooth"'],
        ['plant.integrator="Euler"'],
        ['plant.integrator="implicitfast"'],
        ["reference.yaw.prefilter=3.0", "reference.pitch.steps=[[0.7, 0.1]]"],
        ['reference.pitch.waveform="square"', "reference.pitch.period=1.0", "reference.pitch.prefilter=5.0"],
        ["initial.yaw_rate=0.3", "initial.pitch_rate=-0.2", "initial.main_rotor=0.1"],
        ["run.control_period=0.002", "run.physics_step=0.001"],
        ["params.I1=0.08", "params.Kgy=0.2"],
        ['plant.actuation="rotor"', "params.u_max=1.5", 'plant.friction="none"'],
        ['plant.actuation="rotor"', "initial.main_rotor=0.3", "initial.cross_reaction=0.02"],
    ],
    ids=lambda s: ",".join(s),
)
def test_plant_reference_and_run_settings_give_the_same_arrays(sets):
    _same(*_both(*sets))


@pytest.mark.parametrize(
    "sets",
    [
        ["controller.pitch.k=1e6", "controller.pitch.lam=1e4", "run.max_abs_rate=1e4", "run.max_abs_angle=1e3"],
        ["controller.pitch.k=1e4", "run.max_abs_angle=0.55", "run.duration=2"],  # |yaw| > 0.55 at t = 1.434 s
    ],
    ids=["rate", "angle"],
)
def test_a_diverging_run_ends_at_the_same_step_with_the_same_record(sets):
    a, b = _both(*sets)
    assert a.diverged is not None
    _same(a, b)


FEEDFORWARDS = [
    ["controller.gravity_feedforward=true", "controller.cross_reaction_feedforward=true"],
    ['plant.actuation="rotor"', "controller.gravity_feedforward=true", "controller.cross_reaction_feedforward=true",
     "controller.motor_lag_compensation=0.3", "initial.main_rotor=0.1", "initial.cross_reaction=0.01"],
]  # fmt: skip


@pytest.mark.parametrize("sets", FEEDFORWARDS, ids=["torque", "rotor"])
def test_the_feedforwards_and_lag_compensation_give_the_same_arrays(sets):
    _same(*_both(*sets))


@pytest.mark.parametrize("actuation", ACTUATIONS + FEEDFORWARDS, ids=["torque", "rotor", "torque-ff", "rotor-ff"])
def test_the_objects_are_left_in_the_same_state(actuation):
    sc = scenario("paper", "run.duration=0.5", *actuation)
    states = []
    for fuse in (True, False):
        plant = make_plant(sc)
        simulate(sc, plant=plant, fuse=fuse)
        states.append((plant.observe(), plant.internal(), plant._yaw_acc, plant.data.act.tolist()))
    assert states[0] == states[1]


def test_recorder_chunks_are_the_same_rows():
    class Collect:  # the loop's Recorder interface (smpid_mujoco.engines.loop.Recorder), rows kept in memory
        chunk_steps = 300

        def __init__(self):
            self.chunks = []

        def start(self, scenario, plant, columns):
            self.columns = columns

        def chunk(self, arrays, first_step):
            self.chunks.append((first_step, {k: np.array(v) for k, v in arrays.items()}))

        def finish(self, trajectory):
            pass

    sc = scenario("paper", "run.duration=1.0")
    got = []
    for fuse in (True, False):
        r = Collect()
        tr = simulate(sc, recorder=r, fuse=fuse)
        assert [f for f, _ in r.chunks] == sorted({f for f, _ in r.chunks})
        yaw = np.concatenate([c["yaw"] for _, c in r.chunks])
        assert np.array_equal(yaw, tr["yaw"])
        got.append([f for f, _ in r.chunks])
    assert got[0] == got[1]


def test_the_fused_loop_runs_only_where_it_is_a_copy_of_the_readable_one():
    def fused_for(*sets):
        sc = scenario("paper", *sets)
        plant = make_plant(sc)
        return fused_loop(plant, ClosedLoop(sc, plant)) is not None

    assert fused_for()
    assert fused_for('plant.actuation="rotor"')
    assert fused_for('plant.actuation="rotor"', "controller.motor_lag_compensation=0.3")  # the actuation's kernel
    assert fused_for('plant.actuation="rotor"', "controller.cross_reaction_feedforward=true")
    assert fused_for("controller.gravity_feedforward=true")
    assert not fused_for('plant.kind="analytic"')
    assert fused_for('plant.friction="smooth"')  # MuJoCo's per-step inputs' kernel has it
    assert not fused_for('controller.kind="pid"')
