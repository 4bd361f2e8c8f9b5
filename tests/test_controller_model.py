"""The controller's model apart from the plant ([controller.model]): what the controller believes is read by
every model-based part of the law, the plant's truth ([params]) by the plant alone.

The physics: on the standard model's analytic plant with no Coulomb friction and no cross-reaction
(kc = 0), yaw is exactly linear, I2 phi'' = M2 - B1y phi', and in torque actuation M2 = I2_belief v with
the PID baseline's v = kp e1 + kd e2 + ki E. The sampled closed loop is then computed independently here
— the plant's exact zero-order-hold discretisation (a matrix exponential with the TRUE inertia), the
controller's forward-Euler integral with the BELIEVED one — and the simulated run must follow it to
RK4's accuracy, and must not follow the loop in which the controller knew the truth.
"""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from smpid_mujoco.campaign.spec import from_dict as campaign_from_dict
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load

LINEAR_YAW = {
    "plant": {"kind": "analytic", "friction": "none"},
    "params": {"kc": 0.0},
    "controller": {"kind": "pid"},
    "run": {"duration": 3.0},
}


def sampled_yaw_loop(inertia_true, inertia_believed, B, kp, kd, ki, dt, n, yaw0, ref):
    """The PID on the linear yaw axis, sampled exactly: x_{n+1} = Ad x_n + Bd u_n (u held over dt)."""
    A = np.array([[0.0, 1.0], [0.0, -B / inertia_true]])
    Bc = np.array([0.0, 1.0 / inertia_true])
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2] = A * dt, Bc * dt
    E = expm(M)
    Ad, Bd = E[:2, :2], E[:2, 2]
    x, integral, out = np.array([yaw0, 0.0]), 0.0, []
    for _ in range(n):
        out.append(x[0])
        e1, e2 = ref - x[0], -x[1]
        u = inertia_believed * (kp * e1 + kd * e2 + ki * integral)
        integral += dt * e1
        x = Ad @ x + Bd * u
    return np.array(out)


@pytest.mark.parametrize("believed", [0.02, 0.03, 0.012])
def test_the_moment_scaling_reads_the_believed_inertia_and_the_plant_the_true_one(believed):
    s = load("paper", [LINEAR_YAW, {"controller": {"model": {"params": {"I2": believed}}}}])
    assert s.params.I2 == 0.02 and s.controller.model.params.I2 == believed
    tr = simulate(s)
    assert tr.diverged is None
    kp, kd, ki = tr["kp_yaw"][0], tr["kd_yaw"][0], tr["ki_yaw"][0]
    args = (s.params.B1_yaw, kp, kd, ki, s.run.control_period, len(tr), s.initial.yaw, s.reference.yaw.setpoint)
    expected = sampled_yaw_loop(s.params.I2, believed, *args)
    np.testing.assert_allclose(tr["yaw"], expected, rtol=0, atol=1e-9)  # RK4 at 1 ms against the exact map
    if believed != s.params.I2:  # the loop in which the controller knew the truth is another loop
        knew = sampled_yaw_loop(s.params.I2, s.params.I2, *args)
        assert np.max(np.abs(knew - expected)) > 1e-3


def test_the_gravity_feedforward_reads_the_believed_gravity_moment_only():
    """The commanded pitch moment at the first sample carries + Mg_believed sin(pitch): two beliefs differ
    there by exactly (Mg_a - Mg_b) sin(pitch0); the plant's own Mg changes nothing the controller commands
    at that sample."""
    base = {"plant": {"kind": "analytic"}, "controller": {"gravity_feedforward": True}, "initial": {"pitch": 0.3}}

    def first_u_main(truth, belief):
        return simulate(
            load(
                "paper",
                [
                    base,
                    {"run": {"duration": 0.01}, "params": {"Mg": truth}},
                    {"controller": {"model": {"params": {"Mg": belief}}}},
                ],
            )  # fmt: skip
        )["u_main"][0]

    a, b = first_u_main(0.32, 0.40), first_u_main(0.32, 0.20)
    assert a - b == pytest.approx(0.20 * math.sin(0.3), rel=1e-12)
    assert first_u_main(0.25, 0.40) == a  # the truth is not read by the controller


def test_fields_not_given_follow_the_plant_and_given_ones_stay():
    s = load("paper", [{"params": {"Mg": 0.3, "I1": 0.07}, "controller": {"model": {"params": {"I1": 0.05}}}}])
    assert (s.params.Mg, s.params.I1) == (0.3, 0.07)
    assert (s.controller.model.params.Mg, s.controller.model.params.I1) == (0.3, 0.05)
    assert s.controller.model.name == "standard"
    s = load("trms-rotor-models", [{"plant": {"model": "rotondo2013"}}])
    assert s.controller.model.name == "rotondo2013" and s.controller.model.params == s.params
    # another model than the plant's: its published values
    s = load("trms-rotor-models", [{"plant": {"model": "rotondo2013"}, "params": {"g": 9.8},
                                    "controller": {"model": {"name": "standard"}}}])  # fmt: skip
    assert type(s.controller.model.params).__name__ == "TRMSParams" and s.controller.model.params.I1 == 0.068


def test_a_campaign_fixes_the_controllers_model_before_its_draws():
    """[vary] on params.* or plant.model moves the plant only, on controller.model.params.* the belief
    only; [set] and the grid reach the belief (it is fixed from the base, [set] and the grid point)."""
    c = campaign_from_dict(
        {
            "base": "trms-rotor",
            "cases": 6,
            "seed": 3,
            "set": {"plant.kind": "analytic", "params.Mg": 0.3},
            "grid": {"params.B1_yaw": [0.1, 0.12]},
            "vary": {"params.I2": {"relative": 0.2}, "controller.model.params.I1": {"uniform": [0.05, 0.08]}},
        }
    )
    plants, beliefs = set(), set()
    for case in range(6):
        for point, b1 in enumerate((0.1, 0.12)):
            s, drawn = c.scenario(case, point)
            assert s.params.I2 == drawn["params.I2"] and s.controller.model.params.I2 == 0.02
            assert s.controller.model.params.I1 == drawn["controller.model.params.I1"] and s.params.I1 == 0.068
            assert s.params.Mg == s.controller.model.params.Mg == 0.3
            assert s.params.B1_yaw == s.controller.model.params.B1_yaw == b1
            plants.add(s.params.I2)
            beliefs.add(s.controller.model.params.I1)
    assert len(plants) == len(beliefs) == 6
    drawn_model = campaign_from_dict(
        {"base": "trms-rotor-models", "cases": 8, "seed": 1, "set": {"plant.kind": "analytic"},
         "vary": {"plant.model": {"choice": ["standard", "rotondo2013"]}}}
    )  # fmt: skip
    models = {drawn_model.scenario(case, 0)[0].plant.model for case in range(8)}
    assert models == {"standard", "rotondo2013"}
    assert {drawn_model.scenario(case, 0)[0].controller.model.name for case in range(8)} == {"tastemirov2017"}


def test_the_run_records_both_tables_and_bad_beliefs_name_their_field():
    from smpid_mujoco.errors import InputError

    s = load("paper", [{"plant": {"kind": "analytic"}, "run": {"duration": 0.01},
                       "controller": {"model": {"params": {"Mg": 0.25}}}}])  # fmt: skip
    meta = simulate(s).meta["scenario"]
    assert meta["params"]["Mg"] == 0.32 and meta["controller"]["model"]["params"]["Mg"] == 0.25
    for change, field in (
        ({"controller": {"model": {"name": "rotondo2013"}}}, "controller.model.name"),  # torque actuation
        ({"controller": {"model": {"params": {"J_v": 1.0}}}}, "controller.model.params.J_v"),
        ({"controller": {"model": {"params": {"I1": -1.0}}}}, "controller.model.params.I1"),
        ({"controller": {"model": 3}}, "controller.model"),
        ({"plant": {"actuation": "rotor"}, "controller": {"model": {"params": {"Tp": 1.1}}}},
         "controller.model.params.Tp"),
    ):  # fmt: skip
        with pytest.raises(InputError) as err:
            load("paper", [change])
        assert err.value.field == field, (change, str(err.value))


# Feasible moves on both axes (rate- and acceleration-limited square waves) from on the reference, torque actuation,
# ideal sensors, every model-based feed-forward on: what is left for feedback is the friction the moves meet.
FRICTION_MOVES = {
    "plant": {"actuation": "torque"},
    "run": {"duration": 12.0},
    "initial": {"yaw": 0.2, "pitch": 0.1},
    "controller": {
        "kind": "pid",
        "gravity_feedforward": True,
        "cross_reaction_feedforward": True,
        "yaw": {"pid_bandwidth": 3.0},
        "pitch": {"pid_bandwidth": 3.0},
    },
    "reference": {
        axis: {"waveform": "square", "offset": 0.0, "amplitude": a, "period": 8.0, "max_rate": a, "max_accel": 0.5}
        for axis, a in (("yaw", 0.2), ("pitch", 0.1))
    },
}


def _max_errors(*changes) -> tuple[float, float]:
    run = simulate(load("paper", [FRICTION_MOVES, *changes]))
    return float(np.abs(run["yaw_ref"] - run["yaw"]).max()), float(np.abs(run["pitch_ref"] - run["pitch"]).max())


@pytest.mark.parametrize("plant, bound", [("analytic", 2e-4), ("mujoco", 2e-3)])
def test_the_friction_feedforward_makes_a_believed_plant_track_its_moves_exactly(plant, bound):
    """With the belief equal to the plant, the reference's own acceleration (the law's xd'') and the friction
    its rate meets (B1 xd' + B2 sgn xd') fed forward, the analytic plant follows the moves to within the
    couplings left (Coriolis, the varying yaw inertia): 7e-5 rad where without the friction feed-forward the
    yaw error reaches 0.05 rad (the Coulomb and viscous moments, 0.01 + 0.02 N*m, against a 3 rad/s loop).
    MuJoCo's frictionloss is not the analytic sgn law at each reversal: 6e-4. Half the feed-forward leaves 0.62 of
    the error; the belief's friction is what it reads (a belief without friction is no feed-forward)."""
    kind = {"plant": {"kind": plant}}
    full = _max_errors(kind, {"controller": {"friction_feedforward": 1.0}})
    none = _max_errors(kind)
    half = _max_errors(kind, {"controller": {"friction_feedforward": 0.5}})
    assert max(full) < bound
    assert none[0] > 0.04
    assert 0.4 * none[0] < half[0] < 0.7 * none[0]  # not 0.5: the plant's rate and the reference's differ in sign
    if plant == "analytic":
        frictionless_belief = {"controller": {"friction_feedforward": 1.0, "model": {"params": {
            "B1_yaw": 0.0, "B2_yaw": 0.0, "B1_pitch": 0.0, "B2_pitch": 0.0}}}}  # fmt: skip
        assert _max_errors(kind, frictionless_belief) == none


def test_the_friction_feedforward_is_the_standard_models():
    from smpid_mujoco.errors import InputError

    for change, said in (
        ({"controller": {"model": {"name": "rotondo2013"}}, "plant": {"actuation": "rotor"}}, "rotondo2013"),
        ({"plant": {"kind": "second-order"}}, "second-order"),
    ):
        with pytest.raises(InputError) as err:
            load("paper", [{"controller": {"friction_feedforward": 0.5}}, change])
        assert err.value.field == "controller.friction_feedforward" and said in str(err.value)
