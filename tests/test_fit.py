"""Fitting a model to a machine (smpid_mujoco.fit): synthetic truth recovered within the reported intervals
on both plants, a fit across models that lowers the residual, the intervals agreeing with mujoco.sysid's
own, an excitation that keeps the beam in range, and bad requests refused before any file is written."""

import math

import numpy as np
import pytest
from conftest import one_line_error, run_cli

from smpid_mujoco.config import override
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.fit import fit
from smpid_mujoco.fit.excite import design, to_csv
from smpid_mujoco.fit.problem import Experiment
from smpid_mujoco.fit.solve import statistics
from smpid_mujoco.fit.synthetic import synthetic_experiment
from smpid_mujoco.scenarios import load

pytestmark = pytest.mark.slow  # fits of seconds to minutes: `pytest -m "not slow"` skips them

TRUTH = {"I1": 1.2, "B1_pitch": 0.8, "Mg": 1.1}  # the machine's parameters, as factors of the model's
NOISE = 1e-3  # rad, white, on each measured angle


@pytest.fixture(scope="module")
def excitation():
    return design(load("paper-rotor", [{"plant": {"kind": "analytic"}}]), 8.0, seed=2)


def measured(seq, plant: str, model: str = "standard", factors=TRUTH, seed: int = 5, name: str = "y.csv"):
    """What the machine would log (fit.synthetic_experiment): the truth run on ``plant`` from rest at yaw
    -0.2, pitch 0.1, sampled at 100 Hz, seeded noise on every sample (the fit estimates the start)."""
    base = load("paper-rotor", [{"plant": {"kind": plant, "model": model}}])
    return synthetic_experiment(seq, base, factors, noise=NOISE, seed=seed, name=name)


def write_log(path, exp: Experiment) -> list[str]:
    """The experiment's angles as a measured CSV (t,yaw,pitch); its lines."""
    rows = ["t,yaw,pitch"] + [
        f"{t!r},{y!r},{p!r}" for t, y, p in zip(exp.t.tolist(), exp.yaw.tolist(), exp.pitch.tolist())
    ]
    path.write_text("\n".join(rows) + "\n")
    return rows


@pytest.mark.parametrize("plant", ["analytic", "mujoco"])
def test_synthetic_truth_is_recovered_within_the_reported_intervals(excitation, plant):
    exp, truth = measured(excitation, plant)
    result = fit([exp], plant=plant, params=list(TRUTH))
    for name, value in truth.items():
        got, half = result.values[name], result.intervals[name]
        assert abs(got - value) <= half, (name, got, value, half)
        assert half < 0.05 * value  # and the interval says something
    after = result.after[0]
    # what is left is the noise: its RMS, to within its sampling spread (800 samples per axis)
    assert abs(after["pitch"] - NOISE) < 0.15 * NOISE and abs(after["yaw"] - NOISE) < 0.15 * NOISE
    assert result.before[0]["pitch"] > 10 * NOISE


SEEDS = 3  # of make fit-coverage's ten


@pytest.mark.parametrize("truth", ["A", "B"])
def test_the_intervals_hold_the_truth_about_95_percent_of_the_time(truth):
    """make fit-coverage, reduced: its two truths on sgn-friction data (A: I2 x0.85, B1_yaw x1.3, kc x1.1;
    B: I2 x1.12, B1_yaw x0.85, kc x1.08 — a probe's, whose intervals missed often, the errors on one side,
    before the fit was polished on sgn), its first three noise seeds: the rows recompute to
    the ones results/fit_coverage.md shows; 9 intervals, each should hold its truth with probability 0.95
    — at least 7 of 9 (P(X <= 6) = 0.08 % for Binomial(9, 0.95)), none missing it by more than 3
    half-widths, the errors not leaning one way (mean signed error within 0.6 half-widths); every fit
    converged and adequate, its residual at the noise and the noise estimated to within 15 %."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "scripts"))
    import fit_coverage

    shown = (root / "results" / "fit_coverage.md").read_text().splitlines()
    held, worst, signed = 0, 0.0, []
    for seed, ratios, result in fit_coverage.coverage_rows("analytic", truth, "sign", range(SEEDS)):
        assert result.converged and result.adequate, result.judged["warnings"]
        for axis in ("yaw", "pitch"):  # the residual at the noise, and the noise estimated to within 15 %
            assert abs(result.judged["noise_rms"][axis] - NOISE) < 0.15 * NOISE
            assert result.judged["residual_rms"][axis] < 1.1 * NOISE
        row = (f"| analytic | sign | {truth} | {seed} | " + " | ".join(f"{ratios[k]:+.2f}" for k in fit_coverage.NAMES)
               + " | yes | yes |")  # fmt: skip
        assert row in shown, row
        held += sum(abs(q) <= 1.0 for q in ratios.values())
        worst = max(worst, *(abs(q) for q in ratios.values()))
        signed += list(ratios.values())
    assert held >= 7 and worst < 3.0, (held, worst)
    assert abs(np.mean(signed)) < 0.6, signed


def test_a_fit_across_models_lowers_the_residual_and_says_the_model_is_inadequate(excitation):
    """rotondo2013's voltages-to-angles, fitted with the standard model: the residual falls, but stays far
    above the noise and is not white — adequate is false, with a warning per axis; parameters held by
    their bounds say so."""
    exp, _ = measured(excitation, "analytic", model="rotondo2013", factors={})
    result = fit([exp], params="I1,B1_pitch,Mg,kc", starts=1)
    before, after = result.before[0], result.after[0]
    assert after["pitch"] < 0.8 * before["pitch"]
    assert after["pitch"] ** 2 + after["yaw"] ** 2 < before["pitch"] ** 2 + before["yaw"] ** 2
    assert not result.adequate
    warnings = result.judged["warnings"]
    assert any(w.startswith("yaw: the residual") and "does not explain" in w for w in warnings), warnings
    assert result.judged["residual_rms"]["yaw"] > 10 * result.judged["noise_rms"]["yaw"]
    report = result.to_json()
    assert report["adequate"] is False and any(p["at_bound"] for p in report["parameters"].values())


def test_a_fit_stopped_by_its_iteration_limit_is_not_converged(excitation):
    """One iteration from a start 40 % off: the solver stops on its limit far from the optimum. And one
    iteration from 2 % off: stopped on its limit too, though with the residual already at the noise
    (within FAR of it) — still not converged: converged needs both halves, the solver stopping on its own
    tolerances and a stationary point or the noise (solve.py's docstring)."""
    from smpid_mujoco.fit.solve import FAR

    exp, _ = measured(excitation, "analytic", factors={"I1": 1.4})
    result = fit([exp], params="I1", max_iterations=1, starts=1)
    assert not result.converged  # (the polish on sgn friction, solve.polish, may still reach the optimum)
    assert any("not converged" in w for w in result.judged["warnings"])
    exp, _ = measured(excitation, "analytic", factors={"I1": 1.02})
    result = fit([exp], params="I1", max_iterations=1, starts=1)
    judged = result.judged
    assert all(judged["residual_rms"][a] <= FAR * judged["noise_rms"][a] for a in ("yaw", "pitch"))
    assert not result.converged and "its iteration limit" in judged["warnings"][0]


def test_the_intervals_are_mujoco_sysid_s():
    """statistics() and mujoco.sysid.calculate_intervals: two implementations of s^2 (J^T J)^-1 with
    Student's t, on the same residual and Jacobian."""
    from mujoco import sysid

    rng = np.random.default_rng(0)
    J = rng.normal(size=(200, 3)) * [1.0, 10.0, 0.1]
    r = rng.normal(0, 0.01, 200)
    ours, _ = statistics(r, J, np.ones(3))
    _, theirs = sysid.calculate_intervals([r], J)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9)


def test_the_cli_writes_a_loadable_fitted_scenario_and_a_report(tmp_path, excitation):
    from smpid_mujoco.fit.report import is_fit_figure

    exp, truth = measured(excitation, "analytic")
    (tmp_path / "u.csv").write_text(to_csv(excitation))
    write_log(tmp_path / "y.csv", exp)
    write_log(tmp_path / "y2.csv", measured(excitation, "analytic", seed=6)[0])  # another log: the validation
    code, out, err = run_cli(
        "fit", "--inputs", tmp_path / "u.csv", "--measured", tmp_path / "y.csv", "--params", "I1,Mg",
        "--validate", tmp_path / "u.csv", tmp_path / "y2.csv", "--out", tmp_path / "fitted.toml",
        "--report", tmp_path / "fit.md",
    )  # fmt: skip
    assert code == 0, err
    assert is_fit_figure(str(tmp_path / "fit.png")) and not is_fit_figure(str(tmp_path / "u.csv"))  # may replace
    fitted = load(str(tmp_path / "fitted.toml"))
    assert abs(fitted.params.I1 - truth["I1"]) < 0.02 * truth["I1"]  # B1_pitch is off by 20 %: I1, Mg absorb it
    assert fitted.controller.model.params == fitted.params  # the controller is given the fitted model
    report = (tmp_path / "fit.md").read_text()
    assert "| I1 |" in report and "(validation)" in report and (tmp_path / "fit.png").stat().st_size > 10_000


def test_the_excitation_keeps_the_beam_in_range_and_is_reproducible(tmp_path, excitation):
    base = load("paper-rotor", [{"plant": {"kind": "analytic"}}])
    assert design(base, 8.0, seed=2) == excitation
    assert max(excitation.u_main) <= base.params.u_max and min(excitation.u_tail) >= -base.params.u_max
    tr = simulate(override(base, {"run": {"duration": 8.0, "max_abs_angle": 1e3}}), inputs=excitation)
    assert np.max(np.abs(tr["pitch"] - tr["pitch"][0])) <= 1.0 and np.max(np.abs(tr["yaw"] - tr["yaw"][0])) <= 2.0
    assert np.std(tr["pitch"]) > 0.05  # it moves the beam
    code, _, err = run_cli("excite", "--out", tmp_path / "u.csv", "--duration", "4", "--kind", "multisine")
    assert code == 0, err


@pytest.fixture
def files(tmp_path, excitation):
    exp, _ = measured(excitation, "analytic")
    (tmp_path / "u.csv").write_text(to_csv(excitation))
    rows = write_log(tmp_path / "y.csv", exp)
    (tmp_path / "short.csv").write_text("\n".join(rows[: len(rows) // 2]) + "\n")
    degrees = [rows[0]] + [",".join([t, repr(math.degrees(float(y))), repr(math.degrees(float(p)))])
                           for t, y, p in (r.split(",") for r in rows[1:])]  # fmt: skip
    (tmp_path / "degrees.csv").write_text("\n".join(degrees) + "\n")
    (tmp_path / "bounds.toml").write_text("I1 = [0.1, 0.2]\n")
    return tmp_path


def test_fit_json_says_converged_adequate_and_each_interval(files):
    code, out, err = run_cli(
        "fit", "--inputs", files / "u.csv", "--measured", files / "y.csv", "--params", "I1,Mg",
        "--out", files / "fitted.toml", "--json",
    )  # fmt: skip
    assert code == 0, err
    import json

    report = json.loads(out)
    assert {"converged", "adequate", "parameters", "residual_rms", "noise_rms"} <= set(report)
    assert report["converged"] is True and set(report["parameters"]) == {"I1", "Mg"}
    for p in report["parameters"].values():
        low, high = p["interval"]
        assert low < p["value"] < high and p["at_bound"] is False
    assert abs(report["noise_rms"]["pitch"] - NOISE) < 0.15 * NOISE


@pytest.mark.parametrize(
    "extra, says",
    [
        (["--params", "I1", "--max-iterations", "0"], "--max-iterations: must be a whole number >= 1"),
        (["--params", "I1", "--max-iterations", "-5"], "--max-iterations: must be a whole number >= 1"),
        (["--params", "I1", "--measured-degrees"], "were they degrees?"),
        (["--params", "I1,nope"], "no parameter 'nope'"),
        (["--params", "I1", "--measured-short"], "over the same time"),
        (["--params", "I1", "--bounds", "bounds.toml"], "excludes the start"),
        (["--params", "I1,u_max"], "u_max has no effect"),
        (["--params", "I1", "--model", "rotondo2013"], "no parameter 'I1'"),
    ],
)
def test_a_bad_request_is_exit_2_with_one_line_and_no_file(files, extra, says):
    measured_file = {"--measured-short": "short.csv", "--measured-degrees": "degrees.csv"}.get(extra[-1], "y.csv")
    extra = [files / a if a.endswith(".toml") else a for a in extra if not a.startswith("--measured-")]
    code, _, err = run_cli(
        "fit", "--inputs", files / "u.csv", "--measured", files / measured_file, *extra,
        "--out", files / "fitted.toml", "--report", files / "fit.md",
    )  # fmt: skip
    assert code == 2
    one_line_error(err, says)
    assert not (files / "fitted.toml").exists() and not (files / "fit.md").exists() and not (files / "fit.png").exists()


def test_the_estimates_correlation_is_minus_the_cosine_between_their_sensitivities():
    """For two parameters of sensitivities u, v (the Jacobian's columns) the estimates' covariance is
    s^2 (J^T J)^-1, whose off-diagonal is -u.v / det: their correlation is -cos(angle(u, v)), whatever
    the columns' scales (so very different scales are used here), and each one's with itself is 1."""
    rng = np.random.default_rng(1)
    u = rng.normal(size=300)
    w = rng.normal(size=300)
    v = 0.6 * u / np.linalg.norm(u) + 0.8 * w / np.linalg.norm(w)
    J = np.column_stack([1e3 * u, 1e-2 * v])
    _, corr = statistics(rng.normal(0, 1e-3, 300), J, np.ones(2))
    cos = (u @ v) / (np.linalg.norm(u) * np.linalg.norm(v))
    np.testing.assert_allclose(np.diag(corr), 1.0, rtol=1e-12)
    np.testing.assert_allclose([corr[0, 1], corr[1, 0]], -cos, rtol=1e-9)


def test_a_long_wide_multisine_is_its_sum_of_tones_without_a_matrix_of_them():
    """excite's multisine of 600 s at a 0.01 s band edge (30,000 tones, 60,001 samples: a tones x samples
    matrix would take 14 GiB) equals sum_k sin(2 pi k f0 t + phase_k) at sampled instants, phases Schroeder's."""
    import math

    from smpid_mujoco.fit.excite import _waveform

    n, dt, hold = 60_001, 0.01, 0.01
    wave = _waveform("multisine", n, dt, hold, np.random.default_rng(4))
    f0 = 1.0 / (n * dt)
    ks = np.arange(math.ceil(0.05 / f0), math.floor(1.0 / (2.0 * hold) / f0) + 1)
    ks = ks[ks < (n + 1) // 2]
    phases = -np.pi * ks * (ks - 1) / len(ks) + np.random.default_rng(4).uniform(0, 2 * np.pi)
    i = np.array([0, 1, 777, 30_000, n - 1])
    direct = np.sin(2 * np.pi * f0 * ks[None, :] * (i[:, None] * dt) + phases[None, :]).sum(axis=1)
    peak = direct / wave[i]  # the file's waveform is the sum divided by its peak over all samples: one constant
    np.testing.assert_allclose(peak, peak[0], rtol=1e-9)
    assert peak[0] >= np.max(np.abs(direct)) and np.max(np.abs(wave)) == 1.0


@pytest.mark.parametrize(
    "args, says",
    [(["--seed", "-1"], "--seed: must be a whole number in 0.."),
     (["--hold", "60", "--duration", "2"], "--hold: 60 s in a 2 s excitation"),
     (["--hold", "0.6", "--duration", "2"], "at most duration / 4 = 0.5 s")],
)  # fmt: skip
def test_excite_refuses_what_would_not_excite(tmp_path, args, says):
    full = ["--duration", "4", *args] if "--duration" not in args else args
    code, _, err = run_cli("excite", "--out", tmp_path / "u.csv", *full)
    assert code == 2
    one_line_error(err, says)
    assert not (tmp_path / "u.csv").exists()


def test_excite_runs_on_a_torque_scenario_in_rotor_actuation(tmp_path):
    code, out, err = run_cli("excite", "--scenario", "paper", "--out", tmp_path / "u.csv", "--duration", "2")
    assert code == 0, err
    assert (tmp_path / "u.csv").read_text().startswith("t,u_main,u_tail\n")


def test_a_parameter_set_the_model_refuses_is_a_residual_as_far_off_as_can_be(excitation):
    """The standard model refuses I1 < I2 + m d^2 (0.021 here). A theta below that rule (where a solver may
    step inside bounds that reach below it) is a residual of 1e3 rad at every sample — the solver steps
    back — not an error that ends the fit halfway; a valid theta is the ordinary residual."""
    from smpid_mujoco.fit import setup

    exp, _ = measured(excitation, "analytic")
    problem = setup([exp], params="I1", bounds={"I1": [0.005, 0.1]})
    theta = problem.start.copy()
    theta[0] = 0.015
    r = problem.residual(theta)
    assert r.shape == (2 * len(exp.t),) and np.all(r == 1e3)
    theta[0] = 0.068
    assert np.max(np.abs(problem.residual(theta))) < 1.0


def test_a_small_model_error_hidden_in_the_noise_is_caught_by_the_whiteness_test(excitation):
    """B1_pitch 2 % off and not fitted: the pitch residual is only ~1.15 times the noise (below the RMS
    check's 1.3), but it is the model's error, not noise — correlated from sample to sample, and the
    Ljung-Box test says so: adequate is false, with the whiteness warning."""
    exp, _ = measured(excitation, "analytic", factors={"I1": 1.1, "B1_pitch": 0.98})
    result = fit([exp], params="I1", starts=1)
    j = result.judged
    assert j["residual_rms"]["pitch"] < 1.3 * j["noise_rms"]["pitch"]  # the RMS alone would pass it
    assert not result.adequate and j["whiteness_p"]["pitch"] < 1e-3
    assert any(w.startswith("pitch: the residual is not white") for w in j["warnings"]), j["warnings"]


def test_a_mujoco_fits_columns_run_as_lanes_are_its_runs_one_by_one(excitation):
    """problem.residual_columns (the finite-difference columns mujoco.sysid asks for at once, run as open-loop
    MuJoCo lanes in lockstep) equals problem.residual of each column bit for bit — a refused theta (I1
    below its rule) included, as 1e3 rad everywhere — and counts every run made."""
    from smpid_mujoco.fit import setup

    exp, _ = measured(excitation, "analytic")
    problem = setup([exp], plant="mujoco", params="I1,B1_pitch")
    x = problem.start
    X = np.column_stack([x, x * [1.001, 1.0, 1.0, 1.0], x * [1.0, 0.99, 1.0, 1.0], x + [0.0, 0.0, 0.01, -0.01]])
    X = np.column_stack([X, [0.015, *x[1:]]])  # I1 below I2 + m d^2: refused
    before = problem.simulations
    columns = problem.residual_columns(X)
    assert problem.simulations - before == X.shape[1] - 1  # the refused theta makes no run
    for k in range(X.shape[1]):
        np.testing.assert_array_equal(columns[:, k], problem.residual(X[:, k]), err_msg=f"column {k}")
    assert np.all(columns[:, -1] == 1e3) and np.max(np.abs(columns[:, 0])) < 1.0
