"""Real-machine conditions: encoders, noise, rate estimators, delay, disturbances, reference waveforms.

Each is checked against what defines it: whole counts of 2*pi/N, the delay's shift, the noise's
statistics, each estimator on signals with known derivatives, a constant moment's terminal rate and
initial acceleration, the waveforms' closed forms.
"""

import math

import numpy as np
import pytest
from conftest import one_line_error, run_cli, scenario

from smpid_mujoco.control.conditions import DifferenceRate, FilteredRate, LevantRate
from smpid_mujoco.control.reference import AxisReference
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.inputs import InputSequence
from smpid_mujoco.params import TRMSParams
from smpid_mujoco.schema import AxisReferenceConfig

P = TRMSParams()


def _run(*sets, plant="analytic", duration=2.0, inputs=None, spec="paper"):
    return simulate(
        scenario(spec, f"plant.kind={plant!r}".replace("'", '"'), f"run.duration={duration}", *sets), inputs
    )


# ---- encoders ----
def test_encoder_reads_whole_counts_from_the_start_pose_within_half_a_count():
    n = 4096
    tr = _run(f"sensors.encoder_counts_yaw={n}", f"sensors.encoder_counts_pitch={n // 2}")
    for axis, counts in (("yaw", n), ("pitch", n // 2)):
        q = 2 * math.pi / counts
        steps = (tr[f"{axis}_meas"] - tr[axis][0]) / q
        assert np.max(np.abs(steps - np.round(steps))) < 1e-9  # whole counts from the start pose
        assert np.max(np.abs(tr[f"{axis}_meas"] - tr[axis])) <= 0.5 * q * (1 + 1e-12)  # within one count
        assert np.unique(np.round(steps)).size > 10  # it really moved over many counts
    assert np.array_equal(tr["yaw_rate_est"], tr["yaw_rate"])  # rates stay exact unless asked


# ---- noise ----
def test_noise_is_seeded_the_same_on_every_plant_and_has_its_standard_deviation():
    sets = ("sensors.noise_yaw=0.002", "sensors.noise_pitch=0.001", "sensors.seed=7")
    a, b = _run(*sets), _run(*sets)
    assert np.array_equal(a["yaw_meas"], b["yaw_meas"]) and np.array_equal(a["pitch"], b["pitch"])
    m = _run(*sets, plant="mujoco")
    # the noise samples do not depend on the plant: measured minus true is the same sequence (to rounding)
    assert np.max(np.abs((a["yaw_meas"] - a["yaw"]) - (m["yaw_meas"] - m["yaw"]))) < 1e-15
    c = _run("sensors.noise_yaw=0.002", "sensors.noise_pitch=0.001", "sensors.seed=8")
    assert not np.array_equal(a["yaw_meas"] - a["yaw"], c["yaw_meas"] - c["yaw"])
    for axis, sigma in (("yaw", 0.002), ("pitch", 0.001)):
        e = a[f"{axis}_meas"] - a[axis]
        # the sample standard deviation of n normal draws: sigma within a few sigma/sqrt(2n)
        assert abs(np.std(e) - sigma) < 5 * sigma / math.sqrt(2 * len(e))
        assert abs(np.mean(e)) < 5 * sigma / math.sqrt(len(e))
    # yaw and pitch noise are independent streams: turning one off leaves the other's samples unchanged
    only_pitch = _run("sensors.noise_pitch=0.001", "sensors.seed=7")
    assert np.array_equal(only_pitch["yaw_meas"], only_pitch["yaw"])
    assert np.max(np.abs((only_pitch["pitch_meas"] - only_pitch["pitch"]) - (a["pitch_meas"] - a["pitch"]))) < 1e-15
    # each axis has the stream the docs give it (conditions.py: SeedSequence(seed).spawn(4), yaw's first), so a
    # user can regenerate the noise of a run: yaw's samples are sigma times stream 0's normals, pitch's stream 1's
    children = np.random.SeedSequence(7).spawn(4)
    for axis, sigma, child in (("yaw", 0.002, children[0]), ("pitch", 0.001, children[1])):
        documented = sigma * np.random.Generator(np.random.PCG64(child)).standard_normal(len(a))
        assert np.max(np.abs(a[f"{axis}_meas"] - a[axis] - documented)) < 1e-15, axis


# ---- rate estimators on signals with known derivatives ----
def test_the_backward_difference_is_exact_on_a_ramp():
    h, r = 1e-3, 0.7
    est = DifferenceRate(h)
    out = [est(0.3 + r * k * h) for k in range(100)]
    assert out[0] == 0.0  # no earlier sample
    assert out[1:] == pytest.approx([r] * 99, rel=1e-9)


def test_the_filtered_rate_lags_a_ramp_by_its_bandwidth():
    # x' = w_c (d - x) from rest, d = r from the second sample: x_k = r (1 - exp(-w_c k h)), exactly
    h, r, wc = 1e-3, 0.7, 20.0
    est = FilteredRate(h, wc)
    out = np.array([est(r * k * h) for k in range(400)])
    k = np.arange(400)
    assert out == pytest.approx(r * (1 - np.exp(-wc * k * h)), abs=1e-12)
    # on a sine, the steady state is the first-order filter's gain at that frequency
    w = 5.0
    est = FilteredRate(h, wc)
    t = np.arange(20000) * h
    out = np.array([est(math.sin(w * tk)) for tk in t])
    amplitude = np.max(np.abs(out[-5000:]))
    assert amplitude == pytest.approx(w / math.sqrt(1 + (w / wc) ** 2), rel=2e-3)


@pytest.mark.parametrize("h", [1e-3, 5e-4])
def test_levant_converges_in_finite_time_to_an_accuracy_of_order_L_h(h):
    # f = A sin(w t), |f''| <= A w^2 <= L: after the transient the error is bounded by a small multiple of L h
    # (Levant 1998); halving h halves it
    amp, w, lip = 0.5, 3.0, 10.0
    est = LevantRate(h, lip)
    t = np.arange(round(6.0 / h)) * h
    out = np.array([est(amp * math.sin(w * tk)) for tk in t])
    err = np.abs(out - amp * w * np.cos(w * t))
    settled = err[t > 1.0]
    assert np.max(settled) < 3.0 * lip * h  # converged within 1 s, to O(L h)
    assert np.max(err[t < 0.05]) > 0.2  # it did start away from the derivative (z1 = 0, f'(0) = 1.5)


def test_each_rate_estimator_runs_in_the_loop_and_uses_the_measured_angle():
    for kind in ("difference", "filtered", "levant"):
        tr = _run(f'sensors.rate="{kind}"', "sensors.encoder_counts_yaw=100000", duration=1.0)
        assert tr.diverged is None
        assert not np.array_equal(tr["yaw_rate_est"], tr["yaw_rate"])
        # the estimate follows the true rate once started (well inside the transient's scale)
        assert np.max(np.abs(tr["yaw_rate_est"][300:] - tr["yaw_rate"][300:])) < 0.5


# ---- delay ----
def test_delay_applies_the_command_of_d_steps_earlier_and_zero_before():
    d = 3
    tr = _run(f"sensors.delay={d}", duration=0.5)
    for u in ("u_tail", "u_main"):
        assert np.array_equal(tr[u][d:], tr[f"{u}_cmd"][:-d])
        assert np.all(tr[u][:d] == 0.0)
    assert np.any(tr["u_main_cmd"][:d] != 0.0)  # the commands were not zero: the shift is the delay's
    plain = _run(duration=0.5)
    assert np.array_equal(plain["u_tail"], plain["u_tail_cmd"])


# ---- disturbances ----
def _zero_inputs(seconds: float) -> InputSequence:
    n = round(seconds / 1e-3)
    t = tuple(k * 1e-3 for k in range(n))
    return InputSequence(t, (0.0,) * n, (0.0,) * n, "zeros")


def test_a_constant_yaw_moment_gives_its_acceleration_and_terminal_rate():
    # open loop, rotors off, from rest: I2 phi'' = d - B1 phi' - B2 sgn(phi'), sgn(0) = 0 at the start
    dist, h = 0.05, 1e-3
    sets = ("initial.yaw=0", "initial.pitch=0", f"disturbance.yaw.step_value={dist}", 'plant.actuation="torque"')
    tr = _run(*sets, duration=3.0, inputs=_zero_inputs(3.0))
    assert tr["yaw_rate"][-1] == pytest.approx((dist - P.B2_yaw) / P.B1_yaw, rel=1e-5)  # 15 time constants
    assert np.all(tr["dist_yaw"] == dist) and np.all(tr["dist_pitch"] == 0.0)
    assert np.max(np.abs(tr["pitch"])) == 0.0  # nothing reached pitch
    # the acceleration at the start, without Coulomb friction (which switches on within the first step):
    # phi' after one step = (d/B1)(1 - exp(-h B1/I2)) = d h / I2 (1 - O(h B1/I2))
    free = _run(*sets, 'plant.friction="none"', duration=0.01, inputs=_zero_inputs(0.01))
    tau = P.I2 / P.B1_yaw
    assert free["yaw_rate"][1] == pytest.approx(dist / P.B1_yaw * (1 - math.exp(-h / tau)), rel=1e-9)
    assert free["yaw_rate"][1] / h == pytest.approx(dist / P.I2, rel=3e-3)


def test_the_same_moment_on_mujoco_agrees_to_the_engine_error():
    sets = (
        "initial.yaw=0",
        "initial.pitch=0",
        'plant.friction="none"',
        "disturbance.yaw.step_value=0.05",
        "disturbance.pitch.sine_amplitude=0.03",
        "disturbance.pitch.sine_frequency=0.5",
    )
    a = _run(*sets, duration=3.0, inputs=_zero_inputs(3.0), plant="rigid")
    b = _run(*sets, duration=3.0, inputs=_zero_inputs(3.0), plant="mujoco")
    assert np.max(np.abs(a["pitch"])) > 0.01 and np.max(np.abs(a["yaw"])) > 0.5
    assert np.max(np.abs(a["yaw"] - b["yaw"])) < 1e-6 and np.max(np.abs(a["pitch"] - b["pitch"])) < 1e-6


@pytest.mark.parametrize("model", ["tastemirov2017", "rotondo2013"])
def test_an_identified_models_two_forms_take_the_same_moments(model):
    # pitch only for rotondo2013: with yaw moving its forms differ by the Coriolis terms the model leaves out
    yaw_at_rest = ("initial.yaw=0", "params.k_cvp=0", "params.k_cvn=0", "params.k_m=0")
    extra = (
        yaw_at_rest if model == "rotondo2013" else ("disturbance.yaw.step_value=0.01", "disturbance.yaw.step_time=0.5")
    )
    sets = (f'plant.model="{model}"', 'plant.actuation="rotor"', "disturbance.pitch.step_value=0.02", *extra)
    a = _run(*sets, duration=2.0, inputs=_zero_inputs(2.0))
    b = _run(*sets, duration=2.0, inputs=_zero_inputs(2.0), plant="mujoco")
    assert np.max(np.abs(a["pitch"])) > 0.05
    assert np.max(np.abs(a["pitch"] - b["pitch"])) < 1e-6 and np.max(np.abs(a["yaw"] - b["yaw"])) < 1e-6


def test_band_limited_noise_has_its_standard_deviation_and_bandwidth():
    from smpid_mujoco.control.conditions import Disturbance
    from smpid_mujoco.schema import AxisDisturbanceConfig, DisturbanceConfig

    h, n, sigma, fc = 1e-3, 400_000, 0.02, 2.0
    d = Disturbance(DisturbanceConfig(yaw=AxisDisturbanceConfig(noise_std=sigma, noise_bandwidth=fc)), 3, h, n)
    x = np.array([d(k)[0] for k in range(n)])
    assert np.std(x) == pytest.approx(sigma, rel=0.05)
    # a first-order low-pass: the lag-one correlation is exp(-2 pi fc h)
    r1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert r1 == pytest.approx(math.exp(-2 * math.pi * fc * h), abs=2e-4)


# ---- reference waveforms ----
def _reference(dt=1e-3, seconds=20.0, **fields):
    ref = AxisReference(AxisReferenceConfig(**fields), fields.get("offset", 0.0), dt)
    t = np.arange(round(seconds / dt)) * dt
    return t, np.array([ref(tk) for tk in t])


def test_waveforms_equal_their_closed_forms():
    amp, period, offset = 0.3, 8.0, 0.1
    t, r = _reference(waveform="sine", amplitude=amp, period=period, offset=offset)
    w = 2 * math.pi / period
    assert r[:, 0] == pytest.approx(offset + amp * np.sin(w * t), abs=1e-12)
    assert r[:, 1] == pytest.approx(amp * w * np.cos(w * t), abs=1e-12)
    assert r[:, 2] == pytest.approx(-amp * w * w * np.sin(w * t), abs=1e-12)
    t, r = _reference(waveform="square", amplitude=amp, period=period, offset=offset)
    assert r[:, 0] == pytest.approx(offset + amp * np.where((t % period) < period / 2, 1.0, -1.0), abs=1e-12)
    assert np.all(r[:, 1:] == 0.0)  # never a numerical derivative of a step
    t, r = _reference(waveform="triangle", amplitude=amp, period=period, offset=offset)
    assert r[:, 0] == pytest.approx(offset + amp * (2 / math.pi) * np.arcsin(np.sin(w * t)), abs=1e-9)
    # its slope: +-4A/P, rising where the sine it follows rises (corners excluded)
    away = np.abs(np.cos(w * t)) > 1e-3
    assert r[away, 1] == pytest.approx(4 * amp / period * np.sign(np.cos(w * t[away])), abs=1e-12)


def test_a_prefiltered_square_wave_has_continuous_derivatives():
    # C^2: the per-sample change of the first and second derivatives shrinks with the sample time
    jumps = []
    for dt in (1e-3, 5e-4):
        _, r = _reference(dt=dt, waveform="square", amplitude=0.3, period=8.0, prefilter=3.0)
        jumps.append(np.max(np.abs(np.diff(r[:, 1:], axis=0)), axis=0))
    assert np.all(jumps[1] < 0.55 * jumps[0])
    assert jumps[0][0] < 0.3 * 3.0**2 * 1e-3 * 2  # d(xd1') per sample <= max|xd1''| dt
    _, r = _reference(waveform="square", amplitude=0.3, period=8.0, prefilter=3.0)
    assert np.max(r[:, 0]) < 0.3 + 1e-9  # the critically damped prefilter does not overshoot


def test_a_csv_reference_is_held_between_rows(tmp_path):
    f = tmp_path / "ref.csv"
    f.write_text("t,yaw,pitch\n0,0.1,0.2\n1.5,0.3,-0.1\n4,0.0,0.05\n")
    for axis, values in (("yaw", (0.1, 0.3, 0.0)), ("pitch", (0.2, -0.1, 0.05))):
        ref = AxisReference(AxisReferenceConfig(waveform="csv", file=str(f)), 0.0, 1e-3, axis)
        got = [ref(t) for t in (0.0, 1.499, 1.5, 3.9, 4.0, 9.0)]
        assert [g[0] for g in got] == [values[0], values[0], values[1], values[1], values[2], values[2]]
        assert all(g[1] == g[2] == 0.0 for g in got)


def test_a_square_wave_scenario_runs_and_tracks(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tr = simulate(
        scenario(
            "paper",
            'plant.kind="analytic"',
            "run.duration=12",
            'reference.pitch.waveform="square"',
            "reference.pitch.amplitude=0.1",
            "reference.pitch.period=6",
            "reference.pitch.offset=0.2",
            "reference.pitch.prefilter=4",
        )
    )
    assert tr.diverged is None
    # pitch follows the prefiltered square wave (the paper's law tracks pitch to micro-radians once sliding)
    late = tr["t"] > 4.0
    assert np.max(np.abs(tr["pitch_ref"][late] - tr["pitch"][late])) < 1e-3
    assert set(np.round(tr["pitch_ref"][tr["t"] > 2.9][:1], 2)) == {0.3}


# ---- the paper's scenario is unchanged ----
def test_conditions_at_their_defaults_change_nothing():
    a = _run(duration=1.0, plant="mujoco")
    b = _run(
        "sensors.encoder_counts_yaw=0",
        'sensors.rate="exact"',
        "sensors.delay=0",
        "disturbance.yaw.noise_bandwidth=50",
        duration=1.0,
        plant="mujoco",
    )
    for k in a.arrays:
        assert np.array_equal(a[k], b[k]), k
    assert np.array_equal(a["yaw_meas"], a["yaw"]) and np.all(a["dist_pitch"] == 0.0)


# ---- bad input ----
@pytest.mark.parametrize(
    "sets, says",
    [
        (["sensors.encoder_counts_yaw=-1"], "sensors.encoder_counts_yaw: must be >= 0"),
        (["sensors.delay=1.5"], "sensors.delay: must be a whole number, got 1.5"),
        (['sensors.rate="luenberger"'], "sensors.rate: must be one of exact, difference, filtered, levant, kalman"),
        (["sensors.noise_yaw=-0.1"], "sensors.noise_yaw: must be >= 0"),
        (["plant.dac_bits=8"], "plant.dac_bits: acts on the motors' voltages: needs plant.actuation = rotor"),
        (["plant.motor_dead_zone=0.1"], "plant.motor_dead_zone: acts on the motors' voltages"),
        (["controller.yaw.disturbance_feedforward=true"], "controller.yaw.disturbance_feedforward: needs an observer"),
        (['reference.yaw.waveform="sawtooth"'], "reference.yaw.waveform: must be one of setpoints, sine, square"),
        (['reference.yaw.waveform="csv"'], "reference.yaw.file: waveform = csv needs a CSV file t,yaw,pitch"),
        (["disturbance.yaw.noise_bandwidth=0"], "disturbance.yaw.noise_bandwidth: must be > 0"),
        (['reference.yaw.waveform="sine"', "reference.yaw.steps=[[1, 0.2]]"], "reference.yaw.steps: go with"),
    ],
)
def test_bad_conditions_are_one_line_errors(tmp_path, monkeypatch, sets, says):
    monkeypatch.chdir(tmp_path)
    args = ["simulate", "--plant", "analytic", "--duration", "0.1", "--out", "x.npz"]
    for s in sets:
        args += ["--set", s]
    code, out, err = run_cli(*args)
    assert code == 2 and out == ""
    one_line_error(err, says)
    assert list(tmp_path.iterdir()) == []


def test_a_reference_csv_with_a_missing_column_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ref.csv").write_text("t,yaw\n0,0.1\n1,0.2\n")
    code, _, err = run_cli(
        "simulate",
        "--plant",
        "analytic",
        "--duration",
        "0.1",
        "--set",
        'reference.yaw.waveform="csv"',
        "--set",
        'reference.yaw.file="ref.csv"',
    )
    assert code == 2
    one_line_error(err, "missing column(s) pitch")


# ---- the lab scenario ----
@pytest.mark.parametrize(
    "args",
    [
        ["--plant", "mujoco"],
        ["--plant", "rigid"],
        ["--plant", "analytic"],
        ["--plant", "second-order"],
        ["--plant", "analytic", "--model", "rotondo2013", "--actuation", "rotor"],
        ["--plant", "mujoco", "--model", "tastemirov2017", "--actuation", "rotor"],
    ],
)
def test_the_lab_scenario_runs_on_every_plant_and_model(tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("simulate", "--scenario", "lab", "--duration", "1", "--out", "lab.npz", *args)
    assert code in (0, 3), err  # 3: the paper's law may diverge in rotor actuation; the run still reports it
    from smpid_mujoco.trajectory import Trajectory

    tr = Trajectory.load_npz("lab.npz")
    assert np.std(tr["pitch_meas"] - tr["pitch"]) > 5e-4  # noise of 1e-3 rad on top of the counts
    assert np.array_equal(tr["u_main"][1:], tr["u_main_cmd"][:-1]) and tr["u_main"][0] == 0.0  # one sample late
    assert tr["pitch_ref"][0] == tr["pitch"][0]  # the prefilter starts at the initial angle


def test_noise_rides_on_the_encoder_counts():
    # meas - quantised truth is the noise alone: its standard deviation is noise_*, within its statistical bound
    n, sigma = 4096, 2e-3
    tr = _run(f"sensors.encoder_counts_yaw={n}", f"sensors.noise_yaw={sigma}", "sensors.seed=3")
    q, start = 2 * math.pi / n, tr["yaw"][0]
    quantised = start + q * np.round((tr["yaw"] - start) / q)
    e = tr["yaw_meas"] - quantised
    assert abs(np.std(e) - sigma) < 5 * sigma / math.sqrt(2 * len(e))


def test_the_constant_yaw_moment_run_on_mujoco_agrees_with_the_analytic_plant():
    # the check: at pitch 0 with the rotors off the two models share their yaw equation (yaw inertia
    # I2, no gravity, no cross-reaction), so they part only by MuJoCo's engine error
    sets = (
        "initial.yaw=0",
        "initial.pitch=0",
        'plant.friction="none"',
        "disturbance.yaw.step_value=0.05",
        'plant.actuation="torque"',
    )
    a = _run(*sets, duration=3.0, inputs=_zero_inputs(3.0), plant="analytic")
    b = _run(*sets, duration=3.0, inputs=_zero_inputs(3.0), plant="mujoco")
    assert a["yaw"][-1] > 1.0  # it turned
    assert np.max(np.abs(a["yaw"] - b["yaw"])) < 1e-6 and np.max(np.abs(b["pitch"])) < 1e-9
