"""smpid-mujoco tune: seeded and reproducible, resumable after a stop, its reported success the campaign's
own (a sweep of tuned.toml's values gives the same rate), tuned.toml loadable, bad requests one line."""

import json
import os

import numpy as np
import pytest
from conftest import one_line_error, run_cli

from smpid_mujoco.campaign import load_campaign, sweep
from smpid_mujoco.campaign.tune import OPTIMIZERS, _cma_es, _differential_evolution, tune, tuned_values
from smpid_mujoco.scenarios import load

pytest.importorskip("scipy")

CAMPAIGN = """
name = "tiny"
base = "paper"
cases = 4
seed = 11
worst = 0
[set]
plant.kind = "analytic"
run.duration = 5.0
[vary]
params.I1 = {relative = 0.3}
params.I2 = {relative = 0.3}
initial.yaw = {uniform = [0.2, 0.8]}
[success]
tolerance = 0.0056
settle_by = 3.0
unsaturated_last = 0.0
"""
FIELDS = "controller.pitch.lam=10:60,controller.yaw.lam=10:60"
BUDGET = 2 * 6 * 4  # two generations of six candidates, four runs each


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("tune") / "tiny.toml"
    path.write_text(CAMPAIGN)
    return path


@pytest.fixture(scope="module")
def tuned(campaign_file, tmp_path_factory):
    return tune(campaign_file, FIELDS, BUDGET, tmp_path_factory.mktemp("out"), seed=3, quiet=True)


def test_a_tuning_is_reproducible_and_resumes_where_it_stopped(campaign_file, tuned, tmp_path):
    assert len(tuned.evaluations) == BUDGET // 4
    again = tune(campaign_file, FIELDS, BUDGET, tmp_path / "a", seed=3, quiet=True)
    assert again.tuned == tuned.tuned and again.evaluations == tuned.evaluations
    # stopped after three evaluations, the last line torn: started again, the same tuning
    log = tmp_path / "a" / "evaluations.jsonl"
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])
    resumed = tune(campaign_file, FIELDS, BUDGET, tmp_path / "a", seed=3, quiet=True)
    assert resumed.tuned == tuned.tuned and resumed.evaluations == tuned.evaluations
    assert tuned_values(tmp_path / "a") == tuned.tuned  # what the directory says it chose
    assert len([json.loads(x) for x in log.read_text().splitlines()[:3]]) == 3
    other = tune(campaign_file, FIELDS, BUDGET, tmp_path / "b", seed=4, quiet=True)
    assert other.evaluations[1]["values"] != tuned.evaluations[1]["values"]  # the seed decides the candidates


def test_the_reported_success_is_the_campaigns_own_on_both_draws(campaign_file, tuned, tmp_path):
    """tune's evaluation against sweep's: the campaign with the tuned values in [set], on the training
    seed and on the held-out one, gives the rates the report states; tuned.toml carries the values."""
    c = load_campaign(campaign_file)
    base = {"controller.pitch.lam": 30.0, "controller.yaw.lam": 30.0}
    for seed, rates in ((11, tuned.training), (12, tuned.held_out)):
        for which, values in (("base", base), ("tuned", tuned.tuned)):
            c2 = c.__class__(**{**c.__dict__, "fixed": {**c.fixed, **values}, "seed": seed})
            out = tmp_path / f"sweep{seed}{which}"
            rows = sweep(c2, out, engine_name="serial", quiet=True, report=False).table
            assert sum(rows.column("success").to_pylist()) / rows.num_rows == rates[which][0], (seed, which)
    assert tuned.training["base"][0] != tuned.held_out["base"][0]  # the two seeds' draws differ here
    text = (tuned.out / "report.md").read_text()
    assert f"{100 * tuned.held_out['tuned'][0]:.1f} %" in text
    s = load(str(tuned.out / "tuned.toml"))
    assert s.controller.pitch.lam == tuned.tuned["controller.pitch.lam"]
    assert s.controller.yaw.lam == tuned.tuned["controller.yaw.lam"]
    assert all(10.0 <= e["values"]["controller.pitch.lam"] <= 60.0 for e in tuned.evaluations)
    assert 0.0 < tuned.training["tuned"][0] and tuned.training["tuned"][0] >= tuned.training["base"][0]
    # the base values (lam = 30) are among the first candidates: the tuned ones are no worse on training
    assert tuned.evaluations[0]["values"] == {"controller.pitch.lam": 30.0, "controller.yaw.lam": 30.0}


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--fields", "controller.pitch.nothing"], "--fields: controller.pitch.nothing: the campaign's scenario has"),
        (["--fields", "controller.kind"], "--fields: controller.kind: only numbers can be tuned"),
        (["--fields", "controller.pitch.lam=5"], "--fields: controller.pitch.lam: bounds must be low:high"),
        (["--fields", "controller.pitch.lam=5:1"], "--fields: controller.pitch.lam: bounds must be finite"),
        (["--fields", "controller.pitch.lam", "--budget", "10"], "--budget: = 10 runs is fewer than two generations"),
        (["--fields", "controller.pitch.lam", "--held-out-seed", "11"], "--held-out-seed: must differ"),
        (["--fields", "controller.pitch.lam", "--engine", "lanes"], "--engine: must be one of local, dask; got"),
        (["--fields", "controller.pitch.lam", "--optimizer", "nelder-mead"], "--optimizer: must be one of cma-es, "),
        (["--fields", "controller.pitch.lam", "--address", "tcp://127.0.0.1:1"], "--address: is the Dask cluster"),
        (["--fields", "controller.pitch.lam", "--engine", "dask", "--address", "x"], "--address: must be a Dask"),
        (["--fields", "controller.pitch.lam", "--engine", "dask", "--workers", "0"], "--workers: must be a whole"),
    ],
)
def test_a_bad_request_is_exit_2_with_one_line_and_no_file(campaign_file, tmp_path, args, says):
    base = ["tune", str(campaign_file), "--budget", str(BUDGET), "--out", str(tmp_path / "out")]
    code, out, err = run_cli(*base, *args)
    assert code == 2
    one_line_error(err, f"smpid-mujoco: error: {says}")
    assert not os.path.exists(tmp_path / "out" / "tuned.toml")


def test_a_tuning_on_a_dask_cluster_is_the_same_tuning(campaign_file, tuned, tmp_path):
    # a local cluster of two worker processes: each candidate of a generation a task, finished in any order,
    # put back in the candidates' order — the same evaluations, tuned values, report and tuned.toml
    remote = tune(campaign_file, FIELDS, BUDGET, tmp_path / "dask", seed=3, quiet=True, engine="dask", workers=2)
    assert remote.evaluations == tuned.evaluations and remote.tuned == tuned.tuned
    for name in ("report.md", "tuned.toml", "evaluations.jsonl"):
        assert (tmp_path / "dask" / name).read_text() == (tuned.out / name).read_text(), name


def test_a_directory_of_another_tuning_is_refused(campaign_file, tuned):
    code, _, err = run_cli("tune", str(campaign_file), "--fields", "controller.pitch.lam=1:30", "--budget",
                           str(BUDGET), "--out", str(tuned.out), "--seed", "3")  # fmt: skip
    assert code == 2 and "holds another tuning" in err


def test_campaigns_pooled_are_judged_on_all_their_runs(campaign_file, tmp_path):
    """--also: a second campaign's runs join every evaluation; the reported rates are the two campaigns'
    sweeps pooled (on the training seeds and on both moved by the same held-out offset), and a directory
    tuned without it is another tuning."""
    other = tmp_path / "other.toml"
    other.write_text(CAMPAIGN.replace('name = "tiny"', 'name = "other"').replace("cases = 4", "cases = 2")
                     .replace("seed = 11", "seed = 21").replace("[0.2, 0.8]", "[-0.8, -0.2]"))  # fmt: skip
    budget = 2 * 6 * 6
    code, _, err = run_cli("tune", str(campaign_file), "--also", str(other), "--fields", FIELDS, "--budget",
                           str(budget), "--out", str(tmp_path / "out"), "--seed", "3", "--quiet")  # fmt: skip
    assert code == 0, err
    evaluations = [json.loads(x) for x in (tmp_path / "out" / "evaluations.jsonl").read_text().splitlines()]
    assert len(evaluations) == budget // 6
    chosen = tuned_values(tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text()
    assert "6 runs per evaluation" in report and "other's 2 runs (seed 21) pooled" in report
    assert "| training draws (seeds 11, 21) | held-out draws (seeds 12, 22) |" in report
    base = {"controller.pitch.lam": 30.0, "controller.yaw.lam": 30.0}
    for which, values in (("base", base), ("tuned", chosen)):  # base: 2 of 6 training runs, 1 of 6 held out
        for offset in (0, 1):  # training, held-out
            successes = 0
            for path in (campaign_file, other):
                c = load_campaign(path)
                c2 = c.__class__(**{**c.__dict__, "fixed": {**c.fixed, **values}, "seed": c.seed + offset})
                out = tmp_path / f"s{which}{offset}{c.name}"
                successes += sum(
                    sweep(c2, out, engine_name="serial", quiet=True, report=False).table["success"].to_pylist()
                )
            row = next(x for x in report.splitlines() if x.startswith(f"| {which} | ")).split(" | ")[1 + offset]
            assert row.startswith(f"{100 * successes / 6:.1f} %"), (which, offset, row)
            if (which, offset) == ("base", 0):  # the first candidate evaluated, on all six runs too
                assert evaluations[0]["values"] == base and evaluations[0]["success"] == successes / 6
    code, _, err = run_cli("tune", str(campaign_file), "--fields", FIELDS, "--budget", str(budget), "--out",
                           str(tmp_path / "out"), "--seed", "3")  # fmt: skip
    assert code == 2 and "holds another tuning" in err


def test_the_tuned_values_are_the_best_success_then_the_lowest_cost(tuned):
    """The choice read off the log without the objective: the highest success rate, and among the
    candidates that share it the lowest error integral (the tie-break the objective's cost term makes;
    the tiny campaign's rates come in quarters, so ties are there to break)."""
    best = max(e["success"] for e in tuned.evaluations)
    tied = [e for e in tuned.evaluations if e["success"] == best]
    assert len({e["cost"] for e in tied}) > 1  # a tie with different costs: the test can tell
    assert tuned.tuned == min(tied, key=lambda e: e["cost"])["values"]


@pytest.mark.parametrize("search", [_cma_es, _differential_evolution], ids=OPTIMIZERS)
def test_each_optimiser_finds_a_known_minimum_inside_the_cube(search):
    """Each search as tune drives it — a (d, n) array of candidates a call, the unit cube — on a quadratic
    whose minimum (one coordinate on the cube's face) is known: it gets there, never leaves the cube, takes
    the start as its first candidate, and stops where ``stop`` says."""
    c = np.array([0.2, 0.7, 1.0])
    seen = []

    def f(U):
        seen.append(U.T.copy())
        return ((U.T - c) ** 2 @ np.array([1.0, 4.0, 9.0])).ravel()

    ran = search(f, 3, 9, 60, 5, [0.5, 0.5, 0.5], lambda best: False)
    every = np.concatenate(seen)
    assert ran == 60 and len(seen) == 60 and all(len(x) == 9 for x in seen)
    assert every.min() >= 0.0 and every.max() <= 1.0
    assert list(every[0]) == [0.5, 0.5, 0.5]
    best = every[np.argmin(f(every.T))]
    assert np.allclose(best, c, atol=0.01), best
    calls = []
    ran = search(f, 3, 9, 60, 5, None, lambda best: len(calls.append(best) or calls) == 4)  # stop at the 4th
    assert ran == 5 and np.all(np.diff(calls) <= 0.0)  # called after each generation past the first, best so far


def test_the_optimiser_is_part_of_what_a_tuning_is(campaign_file, tuned, tmp_path):
    """Differential evolution through tune: its own candidates (the base values first, then a Latin
    hypercube), the same budget, reproducible; a CMA-ES tuning's directory is not resumed by it."""
    de = tune(campaign_file, FIELDS, BUDGET, tmp_path / "de", seed=3, quiet=True, optimizer="differential-evolution")
    assert len(de.evaluations) == len(tuned.evaluations) == BUDGET // 4
    assert de.evaluations[0] == tuned.evaluations[0]  # both begin with the base values
    assert [e["values"] for e in de.evaluations[1:]] != [e["values"] for e in tuned.evaluations[1:]]
    assert "differential evolution, 6 candidates × 2 generations" in (tmp_path / "de" / "report.md").read_text()
    assert "CMA-ES, 6 candidates × 2 generations" in (tuned.out / "report.md").read_text()
    again = tune(campaign_file, FIELDS, BUDGET, tmp_path / "de", seed=3, quiet=True, optimizer="differential-evolution")
    assert again.evaluations == de.evaluations
    code, _, err = run_cli("tune", str(campaign_file), "--fields", FIELDS, "--budget", str(BUDGET), "--out",
                           str(tuned.out), "--seed", "3", "--optimizer", "differential-evolution")  # fmt: skip
    assert code == 2 and "holds another tuning (optimizer differ" in err
