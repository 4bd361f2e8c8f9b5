"""The model registry and the characteristics computed from each model's equations.

For the standard model every figure has an independent closed form: the trim of rotor.trim,
the pendulum frequency sqrt(Mg/I1) and damping B1/(2 sqrt(Mg I1)) of the parameter set's
derived values, the moment curves at the settled rotor values.
"""

import json
import math

import pytest
from conftest import one_line_error, run_cli

from smpid_mujoco.params import TRMSParams
from smpid_mujoco.rotor import moment_curve, trim
from smpid_mujoco.schema import MODEL_NAMES
from smpid_mujoco.trms import MODELS
from smpid_mujoco.trms.base import characteristics, hold_voltages

P = TRMSParams()


def test_the_registry_holds_exactly_the_names_the_schema_allows():
    assert tuple(MODELS) == MODEL_NAMES


def test_standard_characteristics_match_their_closed_forms():
    c = characteristics(MODELS["standard"])
    assert abs(c["rest_pitch"]) < 1e-12
    assert c["pitch_frequency"] == pytest.approx(P.pitch_natural_frequency, rel=1e-7)
    assert c["pitch_damping_ratio"] == pytest.approx(P.pitch_damping_ratio, rel=1e-6)
    assert c["main_moment_1V"] == pytest.approx(moment_curve(P.main_motor_gain, P.a1, P.b1), rel=1e-7)
    assert c["tail_moment_1V"] == pytest.approx(moment_curve(P.tail_motor_gain, P.a2, P.b2), rel=1e-7)
    assert c["cross_reaction_1V"] == pytest.approx(-P.kc * P.main_motor_gain, rel=1e-7)
    assert c["yaw_inertia"] == P.I2
    for deg in (10, 20, 26):
        u_tail, u_main = trim(P, math.radians(deg))
        assert (c[f"hold_{deg}deg"]["u_tail"], c[f"hold_{deg}deg"]["u_main"]) == pytest.approx(
            (u_tail, u_main), rel=1e-8
        )


def test_beyond_the_tail_motors_reach_no_voltage_holds_the_beam():
    assert hold_voltages(MODELS["standard"], P, math.radians(27.0)) is None
    assert abs(trim(P, math.radians(27.0))[0]) > P.u_max


def test_models_command_prints_the_table_and_strict_json():
    code, out, err = run_cli("models")
    assert code == 0 and err == ""
    assert "tail voltage holding 10 deg above rest" in out and "-1.262 V" in out
    code, out, _ = run_cli("models", "--json")
    report = json.loads(out, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert [m["model"] for m in report["models"]] == ["standard", "rotondo2013", "tastemirov2017"]


def test_an_unknown_model_is_bad_input(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli("simulate", "--model", "nope")
    assert code == 2
    one_line_error(err, "invalid choice: 'nope'")
    code, _, err = run_cli("simulate", "--set", "plant.model=rotondo")
    assert code == 2
    one_line_error(err, "plant.model: must be one of standard, rotondo2013, tastemirov2017")


def test_the_standard_model_named_explicitly_gives_the_same_run_bit_for_bit(tmp_path, monkeypatch):
    from smpid_mujoco import load_scenario, simulate

    a = simulate(load_scenario("paper", overrides={"run.duration": 0.5, "plant.kind": "analytic"}))
    b = simulate(
        load_scenario("paper", overrides={"run.duration": 0.5, "plant.kind": "analytic", "plant.model": "standard"})
    )
    assert all(a[k].tobytes() == b[k].tobytes() for k in a.arrays)


# ---- rotondo2013: each figure against a closed form of its own equations ----
from smpid_mujoco.plants.model_plant import ModelPlant  # noqa: E402
from smpid_mujoco.schema import InitialState  # noqa: E402
from smpid_mujoco.trms.rotondo2013 import Rotondo2013Params, settled_speeds, thrusts, voltages_for  # noqa: E402

R = Rotondo2013Params()
ROTONDO = MODELS["rotondo2013"]


def test_rotondo_rest_is_where_gravity_vanishes():
    c = characteristics(ROTONDO)
    rest = math.atan((R.K_A - R.K_B) / R.K_C)
    assert c["rest_pitch"] == pytest.approx(rest, abs=1e-12) and c["rest_pitch"] == pytest.approx(-0.6194, abs=1e-4)
    plant = ModelPlant(ROTONDO, R, 1e-3)
    plant.reset(InitialState(yaw=0.0, pitch=0.0))
    for _ in range(2000):
        plant.step(0.0, 0.0, 1e-3)
    assert max(abs(v) for v in plant.observe()) < 1e-12  # at rest it stays, measured from rest


def test_rotondo_small_pitch_oscillation_is_its_linearisation():
    # psi'' = (g ((K_A - K_B) cos - K_C sin) - k_ov psi') / J_v about the rest: w^2 = g sqrt((K_A-K_B)^2 + K_C^2) / J_v
    c = characteristics(ROTONDO)
    w = math.sqrt(R.g * math.hypot(R.K_A - R.K_B, R.K_C) / R.J_v)
    assert c["pitch_frequency"] == pytest.approx(w, rel=1e-7)
    assert c["pitch_damping_ratio"] == pytest.approx(R.k_ov / (2 * R.J_v * w), rel=1e-6)
    # and the plant swings at the damped frequency: successive upward zero crossings one damped period apart
    plant = ModelPlant(ROTONDO, R, 1e-3)
    plant.reset(InitialState(yaw=0.0, pitch=1e-3))
    pitch = []
    for _ in range(12000):
        plant.step(0.0, 0.0, 1e-3)
        pitch.append(plant.observe()[1])
    up = [k for k in range(1, len(pitch)) if pitch[k - 1] < 0.0 <= pitch[k]]
    zeta = c["pitch_damping_ratio"]
    assert (up[1] - up[0]) * 1e-3 == pytest.approx(2 * math.pi / (w * math.sqrt(1 - zeta**2)), abs=2e-3)


def test_rotondo_pitch_energy_is_conserved_without_friction_and_inputs():
    # pitch-only swing (no yaw moment: the cable terms off): E = J_v psi'^2 / 2 - g ((K_A - K_B) sin + K_C cos)
    import dataclasses

    p = dataclasses.replace(R, k_ov=0.0, k_oh=0.0, k_cvp=0.0, k_cvn=0.0)
    plant = ModelPlant(ROTONDO, p, 1e-3)
    plant.reset(InitialState(yaw=0.0, pitch=0.5))

    def energy():
        _, _, _, rate = plant.observe()
        th = plant.state[5]
        return 0.5 * p.J_v * rate**2 - p.g * ((p.K_A - p.K_B) * math.sin(th) + p.K_C * math.cos(th))

    e0 = energy()
    for _ in range(5000):
        plant.step(0.0, 0.0, 1e-3)
    assert abs(energy() - e0) < 1e-10 * abs(e0)
    assert plant.observe()[0] == 0.0  # nothing moved yaw


def test_rotondo_hold_voltages_solve_its_static_equations():
    # At pitch th: l_m f5(w_v) balances gravity; l_t f2(w_h) cos th + f6(th) = 0 on yaw; speeds settled
    c = characteristics(ROTONDO)
    for deg in (10, 20):
        th = R.rest_pitch + math.radians(deg)
        main_thrust = -R.g * ((R.K_A - R.K_B) * math.cos(th) - R.K_C * math.sin(th)) / R.l_m
        f6 = R.k_cvp * (th - R.rest_pitch) ** 2
        tail_thrust = -f6 / (R.l_t * math.cos(th))
        u_tail, u_main = voltages_for(R, tail_thrust * R.l_t, main_thrust * R.l_m)
        held = c[f"hold_{deg}deg"]
        assert (held["u_tail"], held["u_main"]) == pytest.approx((u_tail, u_main), rel=1e-7)
        w_h, w_v = settled_speeds(R, u_tail, u_main)
        assert thrusts(R, w_h, w_v) == pytest.approx((tail_thrust, main_thrust), rel=1e-9)


def test_rotondo_thrust_curves_at_their_breakpoint():
    assert thrusts(R, 0.0, 0.0) == (0.0, 0.0)
    assert thrusts(R, 1.0, 1.0) == (R.k_fhp, R.k_fvp)
    assert thrusts(R, -1.0, -1.0) == (-R.k_fhn, -R.k_fvn)
    for w in (-2.0, -0.3, 0.4, 1.7):  # each curve is inverted by the actuation's static inversion
        tail, main = thrusts(R, w, w)
        assert settled_speeds(R, *voltages_for(R, tail * R.l_t, main * R.l_m)) == pytest.approx((w, w), rel=1e-12)


def test_rotondo_runs_from_the_command_line_and_refuses_what_it_lacks(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(
        "simulate",
        "--model",
        "rotondo2013",
        "--plant",
        "analytic",
        "--actuation",
        "rotor",
        "--duration",
        "0.2",
        "--out",
        "r.npz",
    )
    assert code == 0, err
    from smpid_mujoco.trajectory import Trajectory

    tr = Trajectory.load_npz("r.npz")
    assert tr.meta["plant"]["trms_model"] == "rotondo2013" and tr.meta["plant"]["rest_pitch"] == R.rest_pitch
    assert abs(tr["u_main"]).max() <= R.u_main_max and abs(tr["u_tail"]).max() <= R.u_tail_max
    for args, says in (
        ([], "plant.actuation: the rotondo2013 model takes motor voltages: its rotor speeds are states"),
        (["--plant", "rigid", "--actuation", "rotor"], "plant.kind: the rotondo2013 model has no rigid form"),
        (
            ["--plant", "analytic"],
            "plant.actuation: the rotondo2013 model takes motor voltages: its rotor speeds are states",
        ),
        (["--plant", "analytic", "--actuation", "rotor", "--set", "params.Kgy=0"], "params.Kgy: unknown field"),
    ):
        code, _, err = run_cli("simulate", "--model", "rotondo2013", *args)
        assert code == 2
        one_line_error(err, says)


# ---- tastemirov2017 ----
from smpid_mujoco.trms import tastemirov2017 as tast  # noqa: E402

T = tast.Tastemirov2017Params()
TASTEMIROV = MODELS["tastemirov2017"]


def test_tastemirov_axis_accelerations_solve_its_symmetric_mass_matrix():
    # [[I_psi - I_t1, -H], [-H, J]] (psi'', phi'') = (Q_psi, Q_phi): the implementation's yaw row and the pitch row
    # its numerator implies. Solving the 2x2 system directly must give the model's accelerations (the published
    # denominator, I_psi - I_t1 - H/J, does not: it mixes kg*m^2 and a pure number).
    import numpy as np

    f = tast.derivatives(T)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = [
            rng.uniform(-1.2, 0.8),
            rng.uniform(-2, 2),
            rng.uniform(-1, 1),
            rng.uniform(-2, 2),
            rng.uniform(-300, 300),
            rng.uniform(-300, 300),
        ]
        u_tail, u_main = rng.uniform(-2.5, 2.5, 2)
        _, ddpsi, _, ddphi, _, _ = f(x, u_tail, u_main)
        psi = x[0]
        h, j = _H(T, psi), _J(T, psi)
        # Q_phi and Q_psi from the accelerations' own definitions: J phi'' - H psi'' and the pitch row
        q_phi = j * ddphi - h * ddpsi
        q_psi = (T.Ipsi - T.It1) * ddpsi - h * ddphi
        solved = np.linalg.solve([[T.Ipsi - T.It1, -h], [-h, j]], [q_psi, q_phi])
        assert solved == pytest.approx([ddpsi, ddphi], rel=1e-10, abs=1e-12)
        # and Q_psi is the model's generalised force: the equation with the H^2/J denominator
        assert ddpsi == pytest.approx((q_psi + h * q_phi / j) / _pitch_inertia(T, psi), rel=1e-10, abs=1e-12)


def test_tastemirov_rest_and_small_signal_pitch():
    c = characteristics(TASTEMIROV)
    rest = math.atan2(-T.Gy, -T.Gz)
    assert c["rest_pitch"] == pytest.approx(rest, abs=1e-12) and c["rest_pitch"] == pytest.approx(-0.537, abs=1e-3)
    d = _pitch_inertia(T, rest)
    w = math.sqrt(math.hypot(T.Gy, T.Gz) / d)  # gravity's stiffness over the effective pitch inertia
    assert c["pitch_frequency"] == pytest.approx(w, rel=1e-6)
    # damping: viscous plus the slope of the smoothed Coulomb friction tanh(20 v) at rest
    assert c["pitch_damping_ratio"] == pytest.approx((T.fvpsi + 20 * T.fcpsi) / (2 * d * w), rel=1e-5)
    assert c["yaw_inertia"] == pytest.approx(T.Iphi + (T.Ic - T.Im1) * math.cos(rest) ** 2, rel=1e-12)


def test_tastemirov_hold_voltages_solve_its_static_equations():
    # Settled rotors: each motor's shaft torque equals its rotor's drag, and that torque reacts on the beam.
    # Yaw: the tail thrust's moment balances the main motor's reaction, C_tt l_t w_t^2 cos = C_rm w_m^2 cos;
    # pitch: the main thrust balances gravity and the tail motor's reaction C_rt w_t^2.
    c = characteristics(TASTEMIROV)
    for deg in (10, 20, 26):
        th = T.rest_pitch + math.radians(deg)
        gravity = T.Gy * math.cos(th) - T.Gz * math.sin(th)
        wm2 = gravity / (T.Ctm * T.lm - T.Crt * T.Crm / (T.Ctt * T.lt))
        wt2 = T.Crm * wm2 / (T.Ctt * T.lt)
        u_tail, u_main = tast.voltages_for(T, T.Ctt * T.lt * wt2, T.Ctm * T.lm * wm2)
        held = c[f"hold_{deg}deg"]
        assert (held["u_tail"], held["u_main"]) == pytest.approx((u_tail, u_main), rel=1e-7)
    # the settled cross-reaction at 1 V main: the main motor's reaction Q_phi = -C_rm w_m^2 cos at the pitch
    # where the beam then rests, psi'' = 0: Q_psi + H Q_phi / J = 0 (yaw free, accelerating)
    (_, wm) = tast.settled_speeds(T, 0.0, 1.0)

    def q_phi(th):
        return -T.Crm * wm * wm * math.cos(th)

    def balance(th):
        return T.Ctm * T.lm * wm * wm - T.Gy * math.cos(th) + T.Gz * math.sin(th) + _H(T, th) * q_phi(th) / _J(T, th)

    lo, hi = T.rest_pitch, T.rest_pitch + 1.0  # bisection: main thrust lifts the beam above rest
    assert balance(lo) > 0.0 > balance(hi)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if balance(mid) > 0.0 else (lo, mid)
    assert c["cross_reaction_1V"] == pytest.approx(q_phi(lo), rel=1e-7)
    assert c["cross_reaction_1V"] < 0.0  # opposite in sign to the other two models' (the issue's observation)


def test_tastemirov_thrust_curves_and_their_inversion():
    assert tast.thrusts(T, 0.0, 0.0) == (0.0, 0.0)
    assert tast.thrusts(T, -10.0, 10.0) == pytest.approx((-100 * T.Ctt, 100 * T.Ctm))
    for w in (-250.0, -3.0, 40.0, 300.0):
        tail, main = tast.thrusts(T, w, w)
        u = tast.voltages_for(T, tail * T.lt, main * T.lm)
        assert tast.settled_speeds(T, *u) == pytest.approx((w, w), rel=1e-12)


def test_tastemirov_runs_in_its_analytic_form_and_stays_at_rest_unforced():
    plant = ModelPlant(TASTEMIROV, T, 1e-3)
    plant.reset(InitialState(yaw=0.0, pitch=0.0))
    for _ in range(2000):
        plant.step(0.0, 0.0, 1e-3)
    assert max(abs(v) for v in plant.observe()) < 1e-12
    code, _, err = run_cli(
        "simulate", "--model", "tastemirov2017", "--plant", "analytic", "--actuation", "rotor", "--duration", "0.2"
    )
    assert code == 0, err


def test_tastemirov_rotors_keep_their_absolute_spin_without_torque():
    # With no drag, friction or motor torque, each rotor's absolute angular velocity about its shaft is
    # conserved while the body moves: main w_m + phi' cos(psi), tail w_t + psi' (the reaction terms).
    import dataclasses

    free = dataclasses.replace(
        T, Crm=0.0, Crt=0.0, fvm=0.0, fvt=0.0, ktm=0.0, ktt=0.0, fvpsi=0.0, fcpsi=0.0, fvphi=0.0, fcphi=0.0
    )
    plant = ModelPlant(TASTEMIROV, free, 1e-3)
    plant.reset(InitialState(yaw=0.0, pitch=0.6, yaw_rate=0.8, pitch_rate=0.0, main_rotor=50.0, tail_rotor=-40.0))

    def spins():
        psi, dpsi, _, dphi, wm, wt = plant.state
        return wm + dphi * math.cos(psi), wt + dpsi

    start = spins()
    swing = 0.0
    for _ in range(3000):
        plant.step(0.0, 0.0, 1e-3)
        swing = max(swing, abs(plant.observe()[3]))
    assert swing > 1.0  # the body really moved
    assert spins() == pytest.approx(start, abs=1e-9)


# ---- compare --models ----
def test_compare_models_runs_identical_voltages_from_each_models_rest():
    import numpy as np

    from smpid_mujoco.compare import compare_models, model_profile
    from smpid_mujoco.scenarios import load

    sc = load("paper", [{"run": {"duration": 2.0}}])
    result = compare_models(sc, ("rotondo2013", "tastemirov2017"), profiles=("steps",), closed_loop=False)
    (case,) = result.cases
    inputs = model_profile("steps", sc)
    for tr in case.traces:
        assert tr.pitch[0] == 0.0 and tr.yaw[0] == 0.0  # from each model's own rest
        assert np.array_equal(tr.trajectory["u_main"], np.array(inputs.u_main))  # the same voltages for all
    a, b = case.traces
    pitch_pair = next(p for p in result.pairs if p["axis"] == "pitch")
    assert pitch_pair["max_abs"] == pytest.approx(np.max(np.abs(a.pitch - b.pitch)), rel=1e-15)


@pytest.mark.parametrize(
    "args, says",
    [
        (["--models", "standard"], "--models: name two or more models, each once"),
        (["--models", "standard,standard"], "--models: name two or more models, each once"),
        (["--models", "standard,nope"], "--models: unknown model 'nope'"),
        (["--models", "standard,rotondo2013", "--inputs", "x.csv"], "--inputs: no such file"),
        (["--models", "standard,rotondo2013", "--actuation", "torque"], "--actuation: goes with a comparison of"),
        (["--models", "standard,rotondo2013", "--profiles", "sine"], "--profiles: unknown profile 'sine'"),
    ],
)
def test_compare_models_bad_input(tmp_path, monkeypatch, args, says):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("compare", *args)
    assert code == 2 and out == ""
    one_line_error(err, says)


def test_compare_models_takes_the_users_voltages_and_the_machines_trace(tmp_path, monkeypatch):
    """--models with --inputs and --measured: the user's voltages through every model, and the "machine"
    (here rotondo2013's own run of those voltages, logged at 100 Hz) against each: rotondo2013 meets it to
    within the log's linear interpolation (h^2/8 |theta''| < 1e-5 rad at h = 10 ms), tastemirov2017 does not."""
    import numpy as np

    from smpid_mujoco.compare import model_profile
    from smpid_mujoco.config import override, to_dict
    from smpid_mujoco.engines.loop import simulate
    from smpid_mujoco.fit.excite import to_csv
    from smpid_mujoco.scenarios import load
    from smpid_mujoco.schema import InitialState

    monkeypatch.chdir(tmp_path)
    sc = load("paper", [{"run": {"duration": 2.0, "max_abs_angle": 1e3}}])
    seq = model_profile("steps", sc)
    (tmp_path / "u.csv").write_text(to_csv(seq))
    machine = simulate(override(sc, {"plant": {"kind": "analytic", "actuation": "rotor", "model": "rotondo2013"},
                                     "initial": to_dict(InitialState(yaw=0.0, pitch=0.0))}), inputs=seq)  # fmt: skip
    keep = np.arange(0, len(machine), 10)
    t, yaw, pitch = (machine[k][keep].tolist() for k in ("t", "yaw", "pitch"))
    rows = ["t,yaw,pitch"] + [f"{a!r},{b!r},{c!r}" for a, b, c in zip(t, yaw, pitch)]
    (tmp_path / "y.csv").write_text("\n".join(rows) + "\n")
    code, out, err = run_cli("compare", "--models", "rotondo2013,tastemirov2017", "--profiles", "none",
                             "--no-closed-loop", "--duration", "2", "--inputs", "u.csv", "--measured", "y.csv",
                             "--json")  # fmt: skip
    assert code == 0, err
    pairs = {(p["a"], p["b"], p["axis"]): p for p in json.loads(out)["pairs"]}
    assert {p["profile"] for p in pairs.values()} == {"inputs:u.csv"}
    for axis in ("yaw", "pitch"):
        assert pairs["rotondo2013", "measured", axis]["max_abs"] < 1e-5
        assert pairs["tastemirov2017", "measured", axis]["max_abs"] > 1e-3
        assert pairs["rotondo2013", "tastemirov2017", axis]["max_abs"] > 1e-3


def test_compare_models_reports_every_pair_and_a_diverged_model(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(
        "compare", "--models", "standard,rotondo2013,tastemirov2017", "--duration", "3", "--json", "--report", "r.md"
    )
    assert code == 3  # the paper's law as published diverges on the voltage-limited standard model (as alone)
    report = json.loads(out)
    assert {(p["a"], p["b"]) for p in report["pairs"]} == {
        ("standard", "rotondo2013"),
        ("standard", "tastemirov2017"),
        ("rotondo2013", "tastemirov2017"),
    }
    assert "closed-loop:paper, model standard: run diverged" in err
    assert (tmp_path / "r.md").read_text().startswith("# Model comparison")


def test_each_models_gravity_moment_is_its_own():
    from smpid_mujoco.trms.base import gravity_moment

    for th in (-1.0, -0.3, 0.2):
        rotondo = -R.g * ((R.K_A - R.K_B) * math.cos(th) - R.K_C * math.sin(th))
        assert gravity_moment(ROTONDO, R, th) == pytest.approx(rotondo, rel=1e-12)
        tastemirov = T.Gy * math.cos(th) - T.Gz * math.sin(th)  # the moment against -G_y cos + G_z sin
        assert gravity_moment(TASTEMIROV, T, th) == pytest.approx(tastemirov, rel=1e-9)
        assert gravity_moment(MODELS["standard"], P, th) == pytest.approx(P.Mg * math.sin(th), rel=1e-12)


# ---- rotondo2013's MuJoCo form ----
def _rotondo_pair(p, inputs, seconds=10.0):
    from smpid_mujoco.plants.mujoco_models import RotondoMujocoPlant

    a, b = ModelPlant(ROTONDO, p, 1e-3), RotondoMujocoPlant(p, 1e-3)
    for plant in (a, b):
        plant.reset(InitialState(yaw=0.0, pitch=0.0))
    worst = [0.0, 0.0]
    for n in range(round(seconds / 1e-3)):
        u_tail, u_main = inputs(n)
        for plant in (a, b):
            plant.step(u_tail, u_main, 1e-3)
        (ya, pa, _, _), (yb, pb, _, _) = a.observe(), b.observe()
        worst = [max(worst[0], abs(ya - yb)), max(worst[1], abs(pa - pb))]
    return worst, a


def test_rotondo_mujoco_multibody_has_the_models_inertias_and_gravity():
    import mujoco
    import numpy as np

    from smpid_mujoco.plants.mujoco_models import RotondoMujocoPlant

    plant = RotondoMujocoPlant(R, 1e-3)
    m, d = plant.model, plant.data
    for th in (-1.2, -0.62, 0.0, 0.7):
        d.qpos[:] = 0.0
        d.qpos[plant._q[1]] = th
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        vy, vp = plant._v
        assert full[vy, vy] == pytest.approx(R.J_h(th), rel=1e-9)  # yaw inertia K_D cos^2 + K_E sin^2 + K_F
        assert full[vp, vp] == pytest.approx(R.J_v, rel=1e-12) and abs(full[vy, vp]) < 1e-12
        gravity = -d.qfrc_bias[vp]  # at rest the bias force is gravity's
        assert gravity == pytest.approx(R.g * ((R.K_A - R.K_B) * math.cos(th) - R.K_C * math.sin(th)), rel=1e-9)


@pytest.mark.parametrize("profile", ["steps", "chirp", "prbs"])
def test_rotondo_mujoco_and_analytic_agree_where_they_share_their_equations(profile):
    # Yaw at rest (tail off, the yaw moments off): the MuJoCo form's Coriolis and centrifugal terms vanish
    # and the two forms are the same equations; friction off.
    import dataclasses

    from smpid_mujoco.compare import model_profile
    from smpid_mujoco.scenarios import load

    p = dataclasses.replace(R, k_oh=0.0, k_ov=0.0, k_chp=0.0, k_chn=0.0, k_cvp=0.0, k_cvn=0.0, k_m=0.0)
    u_main = model_profile(profile, load("paper")).u_main
    worst, analytic = _rotondo_pair(p, lambda n: (0.0, u_main[n]))
    assert abs(analytic.observe()[1]) > 0.1  # the beam really moved
    assert worst[0] < 1e-12 and worst[1] < 1e-6


def test_rotondo_mujoco_and_analytic_differ_by_the_terms_the_model_leaves_out():
    # PINNED REGRESSION NUMBERS (measured; regenerate with this test's inputs): with yaw moving, MuJoCo's
    # Coriolis term in yaw and its centrifugal term in pitch (the model has none, and -K_H sin cos W_h^2)
    # part the forms by about 1e-2 rad in yaw and 2e-3 rad in pitch over 10 s.
    worst, _ = _rotondo_pair(R, lambda n: (0.4 * math.sin(3e-3 * n), 0.7 + 0.3 * math.sin(2e-3 * n)))
    assert 1e-3 < worst[0] < 3e-2 and 3e-4 < worst[1] < 6e-3


# ---- tastemirov2017: energy, and its MuJoCo form ----
CONSERVATIVE = dict(
    Crm=0.0, Crt=0.0, Ctm=0.0, Ctt=0.0, fvm=0.0, fvt=0.0, ktm=0.0, ktt=0.0, fvpsi=0.0, fcpsi=0.0, fvphi=0.0, fcphi=0.0
)


def _tastemirov_energy(p, x):
    """The kinetic energy the model's equations are the Euler-Lagrange equations of, plus gravity and cable."""
    psi, dpsi, phi, dphi, wm, wt = x
    c, s = math.cos(psi), math.sin(psi)
    kinetic = (
        0.5 * _J(p, psi) * dphi**2
        - _H(p, psi) * dphi * dpsi
        + 0.5 * (p.Ipsi - p.It1) * dpsi**2
        + 0.5 * p.Im1 * (wm + dphi * c) ** 2
        + 0.5 * p.It1 * (wt + dpsi) ** 2
    )
    return kinetic + p.Gy * s + p.Gz * c + 0.5 * p.Cc * (phi - p.phi_zero) ** 2


def test_tastemirov_energy_is_conserved_without_friction_drag_and_inputs():
    # Both axes and both rotors moving, every coupling on (H, the pitch-dependent yaw inertia, gyroscopic
    # terms): energy stays to RK4's accuracy. The published pitch denominator I_psi - I_t1 - H/J would not.
    import dataclasses

    p = dataclasses.replace(T, **CONSERVATIVE)
    plant = ModelPlant(TASTEMIROV, p, 1e-3)
    plant.reset(InitialState(yaw=0.3, pitch=0.6, yaw_rate=1.5, pitch_rate=-0.5, main_rotor=200.0, tail_rotor=-150.0))
    e0 = _tastemirov_energy(p, plant.state)
    swing = 0.0
    for _ in range(5000):
        plant.step(0.0, 0.0, 1e-3)
        swing = max(swing, abs(plant.observe()[1]))
    assert swing > 0.5
    assert _tastemirov_energy(p, plant.state) == pytest.approx(e0, rel=1e-9)


def _tastemirov_mujoco(p):
    from smpid_mujoco.plants.mujoco_models import TastemirovMujocoPlant

    return TastemirovMujocoPlant(p, 1e-3)


def test_tastemirov_mujoco_derives_the_models_accelerations_from_its_bodies():
    # MuJoCo's own multibody equations (mass matrix, bias forces, applied forces projected by its Jacobians)
    # give the model's accelerations at arbitrary states and voltages, drag and friction on: the corrected
    # pitch equation is the multibody's. The implementation as published (denominator I_psi - I_t1 - H/J and
    # no drag in its pitch numerator's Q_phi) is not.
    import mujoco
    import numpy as np

    plant = _tastemirov_mujoco(T)
    m, d = plant.model, plant.data
    (qy, qp, _, _), (vy, vp, vt, vm) = plant._q, plant._v
    f = tast.derivatives(T)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = [rng.uniform(-1.2, 0.8), *rng.uniform(-2, 2, 3), *rng.uniform(-300, 300, 2)]
        u_tail, u_main = rng.uniform(-2.5, 2.5, 2)
        d.qpos[:] = 0.0
        d.qpos[qy], d.qpos[qp] = x[2], x[0]
        d.qvel[vy], d.qvel[vp], d.qvel[vm], d.qvel[vt] = x[3], x[1], x[4], x[5]
        d.qfrc_applied[vt], d.qfrc_applied[vm] = plant._drive[0] * u_tail, plant._drive[1] * u_main
        with plant.forces():
            mujoco.mj_forward(m, d)
        dx = f(x, u_tail, u_main)
        got = [d.qacc[vp], d.qacc[vy], d.qacc[vm], d.qacc[vt]]
        assert got == pytest.approx([dx[1], dx[3], dx[4], dx[5]], rel=1e-9, abs=1e-9)
        psi, j, h = x[0], _J(T, x[0]), _H(T, x[0])
        q_psi = (T.Ipsi - T.It1) * dx[1] - h * dx[3]
        q_phi_as_published = j * dx[3] - h * dx[1] + T.Crm * x[4] * abs(x[4]) * math.cos(psi)
        published = (q_psi + h * q_phi_as_published / j) / (T.Ipsi - T.It1 - h / j)
        assert abs(published - d.qacc[vp]) > 1e-4 * max(1.0, abs(d.qacc[vp]))


@pytest.mark.parametrize("profile", ["steps", "chirp", "prbs"])
def test_tastemirov_mujoco_and_analytic_agree_on_the_profiles(profile):
    # Every term on, both axes moving (the profile on the main motor, a sine on the tail): the two forms are
    # the same equations evaluated at the same RK4 stages.
    from smpid_mujoco.compare import model_profile
    from smpid_mujoco.scenarios import load

    u_main = model_profile(profile, load("paper")).u_main
    a, b = ModelPlant(TASTEMIROV, T, 1e-3), _tastemirov_mujoco(T)
    for plant in (a, b):
        plant.reset(InitialState())
    worst, moved = 0.0, 0.0
    for n in range(10000):
        for plant in (a, b):
            plant.step(0.4 * math.sin(3e-3 * n), u_main[n], 1e-3)
        (ya, pa, _, _), (yb, pb, _, _) = a.observe(), b.observe()
        worst, moved = max(worst, abs(ya - yb), abs(pa - pb)), max(moved, abs(ya), abs(pa))
    assert moved > 0.1 and worst < 1e-9
    assert a.internal() == pytest.approx(b.internal(), rel=1e-9)


def test_tastemirov_mujoco_form_leaves_other_mujoco_models_untouched(tmp_path, monkeypatch):
    # Its per-stage forces go through MuJoCo's process-wide passive callback, set only around its own steps:
    # a standard-model run is bit-identical before and after a tastemirov2017 plant has stepped.
    import numpy as np

    from smpid_mujoco.engines.loop import simulate
    from smpid_mujoco.scenarios import load

    sc = load("paper", [{"run": {"duration": 0.3}}])
    before = simulate(sc)
    plant = _tastemirov_mujoco(T)
    plant.step(1.0, 1.0, 1e-3)
    after = simulate(sc)
    assert np.array_equal(before["yaw"], after["yaw"]) and np.array_equal(before["pitch"], after["pitch"])
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(
        "simulate", "--model", "tastemirov2017", "--plant", "mujoco", "--actuation", "rotor", "--duration", "0.3"
    )
    assert code == 0, err


def test_compare_runs_an_identified_models_two_forms(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["compare", "--model", "tastemirov2017", "--actuation", "rotor", "--duration", "3", "--no-closed-loop"]
    code, out, err = run_cli(*args, "--json")
    assert code == 0, err
    pairs = json.loads(out)["pairs"]
    assert {(p["a"], p["b"]) for p in pairs} == {("mujoco", "analytic")} and len(pairs) == 6  # 3 profiles x 2 axes
    assert max(p["max_abs"] for p in pairs) < 1e-9
    code, out, err = run_cli(*args, "--plants", "rigid,analytic")
    assert code == 2 and out == ""
    one_line_error(err, "--plants: the tastemirov2017 model has no rigid form; allowed: mujoco, analytic")


# ---- each identified model's own feed-forwards (actuation.ModelVoltages) ----
def _model_voltages(name, plant, **kw):
    from smpid_mujoco.control.actuation import ModelVoltages

    model = MODELS[name]
    return ModelVoltages(
        model, model.params_class(), plant.nominal_inertia_yaw, plant.nominal_inertia_pitch, dt=1e-3, **kw
    )


@pytest.mark.parametrize("name", ["rotondo2013", "tastemirov2017"])
def test_the_rotor_estimate_is_the_analytic_plants_rotor_state(name):
    # The feed-forwards need the rotor speeds, which a real machine does not measure: the actuation integrates
    # the model from the measured body state. On the model's own analytic form that is the plant's state.
    model = MODELS[name]
    plant = ModelPlant(model, model.params_class(), 1e-3)
    act = _model_voltages(name, plant, gravity=True, cross_reaction=True, lag_compensation=0.3, initial=InitialState())
    moved = 0.0
    for n in range(3000):
        yaw, pitch, yaw_rate, pitch_rate = plant.observe()
        act.measure(yaw, pitch, yaw_rate, pitch_rate)
        u_tail, u_main, _, _ = act.apply(0.5 * math.sin(2e-3 * n), math.sin(3e-3 * n), pitch)
        plant.step(u_tail, u_main, 1e-3)
        moved = max(moved, abs(plant.internal()[0]))
    rotors = dict(model.rotors)
    assert moved > 1.0
    assert (act.estimate[rotors["tail_rotor"]], act.estimate[rotors["main_rotor"]]) == pytest.approx(
        plant.internal(), abs=1e-12
    )


@pytest.mark.parametrize("deg", [10, 20])
def test_the_feedforwards_alone_hold_the_beam_where_the_model_balances(deg):
    # At an equilibrium of the model (hold voltages, rotors settled, body at rest) and zero controller output,
    # gravity and cross-reaction feed-forward ask for the hold voltages again: rotondo2013 exactly (its pitch
    # has no moment from the tail rotor, its tail lever is l_t cos th); tastemirov2017 to 2 %, the tail motor's
    # reaction on pitch (-k_tt I_t) not being fed forward and the main voltage's current reacting on yaw.
    for name, rel in (("rotondo2013", 1e-9), ("tastemirov2017", 0.02)):
        model = MODELS[name]
        p = model.params_class()
        plant = ModelPlant(model, p, 1e-3)
        act = _model_voltages(name, plant, gravity=True, cross_reaction=True)
        pitch = act.rest + math.radians(deg)
        u_hold = hold_voltages(model, p, pitch)
        x = model.rest_state(p, pitch, *u_hold)
        act.estimate = tuple(x)
        act.measure(x[model.index["yaw"]], pitch - act.rest, 0.0, 0.0)
        u_tail, u_main, _, _ = act.apply(0.0, 0.0, pitch - act.rest)
        assert (u_tail, u_main) == pytest.approx(u_hold, rel=rel)


def test_compare_models_across_plants_pairs_every_form(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["compare", "--models", "rotondo2013,tastemirov2017", "--profiles", "steps", "--no-closed-loop"]
    code, out, err = run_cli(*args, "--plants", "mujoco,analytic", "--duration", "2", "--json")
    assert code == 0, err
    pairs = {(p["a"], p["b"], p["axis"]): p["max_abs"] for p in json.loads(out)["pairs"]}
    assert len(pairs) == 6 * 2  # four traces: six pairs, two axes
    assert pairs[("tastemirov2017/mujoco", "tastemirov2017/analytic", "yaw")] < 1e-9
    assert pairs[("rotondo2013/mujoco", "tastemirov2017/mujoco", "pitch")] > 1e-2  # the models differ
    code, out, err = run_cli(*args, "--plants", "rigid")
    assert code == 2 and out == ""
    one_line_error(err, "--plants: the rotondo2013 model has no rigid form; allowed: mujoco, analytic")


@pytest.mark.parametrize("name", ["rotondo2013", "tastemirov2017"])
def test_trms_rotor_models_meets_the_rotor_goal_on_both_identified_models(name):
    # the README's claim: within 0.01 rad of both set-points in under 15 s, no saturation after 15 s
    from smpid_mujoco.engines.loop import simulate
    from smpid_mujoco.paper import saturated_fraction, settle_within
    from smpid_mujoco.scenarios import load

    tr = simulate(load("trms-rotor-models", [{"plant": {"kind": "analytic", "model": name}}]))
    settle = settle_within(tr, band=0.01)
    assert settle["yaw"] is not None and settle["yaw"] < 15.0
    assert settle["pitch"] is not None and settle["pitch"] < 15.0
    assert saturated_fraction(tr, after=15.0) == {"yaw": 0.0, "pitch": 0.0}


# Tastemirov et al. (2017)'s inertias, written here from the paper (the model's own are the kernel's,
# kernels/tastemirov2017.py): the yaw inertia J(psi), the axes' coupling H(psi), pitch's effective inertia
def _J(p, psi):
    return p.Iphi + (p.Ic - p.Im1) * math.cos(psi) ** 2


def _H(p, psi):
    return p.Hy * math.sin(psi) + p.Hz * math.cos(psi)


def _pitch_inertia(p, psi):
    return p.Ipsi - p.It1 - _H(p, psi) ** 2 / _J(p, psi)
