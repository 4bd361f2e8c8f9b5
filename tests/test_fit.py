"""Fitting a model to a machine (smpid_mujoco.fit): synthetic truth recovered within the reported intervals
on both plants, a fit across models that lowers the residual, the intervals agreeing with mujoco.sysid's
own, an excitation that keeps the beam in range, and bad requests refused before any file is written."""

import numpy as np
import pytest
from conftest import one_line_error, run_cli

from smpid_mujoco.config import override
from smpid_mujoco.fit import fit
from smpid_mujoco.fit.excite import design, to_csv
from smpid_mujoco.fit.problem import Experiment
from smpid_mujoco.fit.solve import statistics
from smpid_mujoco.loop import simulate
from smpid_mujoco.scenarios import load

TRUTH = {"I1": 1.2, "B1_pitch": 0.8, "Mg": 1.1}  # the machine's parameters, as factors of the model's
NOISE = 1e-3  # rad, white, on each measured angle


@pytest.fixture(scope="module")
def excitation():
    return design(load("paper-rotor", [{"plant": {"kind": "analytic"}}]), 8.0, seed=2)


def measured(seq, plant: str, model: str = "standard", factors=TRUTH, seed: int = 5, name: str = "y.csv"):
    """What the machine would log: the truth run on ``plant``, sampled at 100 Hz, plus seeded noise;
    it starts at rest at pitch 0.1, yaw -0.2 (the fit must start from the log's first sample)."""
    base = load("paper-rotor", [{"plant": {"kind": plant, "model": model}}])
    truth = {k: getattr(base.params, k) * f for k, f in factors.items()}
    s = override(base, {"params": truth, "initial": {"yaw": -0.2, "pitch": 0.1},
                        "run": {"duration": 8.01, "max_abs_angle": 1e3, "max_abs_rate": 1e4}})  # fmt: skip
    tr = simulate(s, inputs=seq)
    keep = np.arange(0, len(tr), 10)
    rng = np.random.default_rng(seed)
    yaw = tr["yaw"][keep] + rng.normal(0, NOISE, len(keep))
    pitch = tr["pitch"][keep] + rng.normal(0, NOISE, len(keep))
    yaw[0], pitch[0] = -0.2, 0.1
    return Experiment(seq, tr["t"][keep], yaw, pitch, name), truth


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


def test_a_fit_across_models_lowers_the_residual(excitation):
    """rotondo2013's voltages-to-angles, fitted with the standard model: the residual falls."""
    exp, _ = measured(excitation, "analytic", model="rotondo2013", factors={})
    result = fit([exp], params="I1,B1_pitch,Mg,kc")
    before, after = result.before[0], result.after[0]
    assert after["pitch"] < 0.8 * before["pitch"]
    assert after["pitch"] ** 2 + after["yaw"] ** 2 < before["pitch"] ** 2 + before["yaw"] ** 2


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
    exp, truth = measured(excitation, "analytic")
    (tmp_path / "u.csv").write_text(to_csv(excitation))
    write_log(tmp_path / "y.csv", exp)
    code, out, err = run_cli(
        "fit", "--inputs", tmp_path / "u.csv", "--measured", tmp_path / "y.csv", "--params", "I1,Mg",
        "--validate", tmp_path / "u.csv", tmp_path / "y.csv", "--out", tmp_path / "fitted.toml",
        "--report", tmp_path / "fit.md",
    )  # fmt: skip
    assert code == 0, err
    fitted = load(str(tmp_path / "fitted.toml"))
    assert abs(fitted.params.I1 - truth["I1"]) < 0.02 * truth["I1"]  # B1_pitch is off by 20 %: I1, Mg absorb it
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
    (tmp_path / "bounds.toml").write_text("I1 = [0.1, 0.2]\n")
    return tmp_path


@pytest.mark.parametrize(
    "extra, says",
    [
        (["--params", "I1,nope"], "no parameter 'nope'"),
        (["--params", "I1", "--measured-short"], "over the same time"),
        (["--params", "I1", "--bounds", "bounds.toml"], "excludes the start"),
        (["--params", "I1,u_max"], "u_max has no effect"),
        (["--params", "I1", "--model", "rotondo2013"], "no parameter 'I1'"),
    ],
)
def test_a_bad_request_is_exit_2_with_one_line_and_no_file(files, extra, says):
    measured_file = "short.csv" if "--measured-short" in extra else "y.csv"
    extra = [files / a if a.endswith(".toml") else a for a in extra if a != "--measured-short"]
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
