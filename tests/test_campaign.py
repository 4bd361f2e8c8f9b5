"""Campaigns (smpid_mujoco.campaign): draws that depend only on (seed, case, field), rows equal to the
serial run of their scenario, the same table from every engine (a real Dask scheduler and two workers
started here), resuming after kill -9, and bad campaign files refused before anything is written."""

import dataclasses
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import INTERRUPTIBLE, children, dask_cluster, one_line_error, run_cli, wait_until

from smpid_mujoco.campaign import load_campaign, sweep
from smpid_mujoco.campaign.report import quantile_with_interval, wilson
from smpid_mujoco.campaign.spec import from_dict
from smpid_mujoco.config import nested, to_dict
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load
from smpid_mujoco.summary import summary

ROOT = Path(__file__).resolve().parents[1]
BASE = '[plant]\nkind = "analytic"\n[run]\nduration = 2.0\n'
CAMPAIGN = """
base = "base.toml"
cases = {cases}
seed = 7
shard_size = {shard}
worst = {worst}

[vary]
params.I1 = {{relative = 0.2}}
initial.pitch = {{uniform = [-0.05, 0.05]}}
params.B1_yaw = {{normal = [0.0095, 0.001]}}
controller.pitch.lam = {{loguniform = [2.0, 20.0]}}
reference.yaw.setpoint = {{choice = [0.2, -0.3]}}

[grid]
controller.kind = ["smpid", "pid"]

[success]
tolerance = {tolerance}
settle_by = 1.5
unsaturated_last = 0.5
"""


def write(tmp_path, cases=6, shard=4, worst=0, tolerance=0.05, name="c.toml"):
    (tmp_path / "base.toml").write_text(BASE)
    path = tmp_path / name
    path.write_text(CAMPAIGN.format(cases=cases, shard=shard, worst=worst, tolerance=tolerance))
    return path


def rows(table):
    return table.to_pylist()


def test_draws_depend_only_on_seed_case_and_field(tmp_path):
    c = load_campaign(write(tmp_path, cases=50))
    again = load_campaign(write(tmp_path, cases=50, name="again.toml"))
    assert [c.draws(i) for i in range(50)] == [again.draws(i) for i in reversed(range(50))][::-1]
    # adding a field changes no other field's draws
    data = {"base": str(tmp_path / "base.toml"), "cases": 50, "seed": 7, "vary": {"params": {"I1": {"relative": 0.2}}}}
    one = from_dict(data)
    data["vary"]["run"] = {"duration": {"uniform": [1.5, 2.0]}}
    two = from_dict(data)
    assert [one.draws(i)["params.I1"] for i in range(50)] == [two.draws(i)["params.I1"] for i in range(50)]
    # and each is the documented stream
    rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(3, zlib.crc32(b"params.I1"))))
    assert one.draws(3)["params.I1"] == rng.uniform(-0.2, 0.2) + 1.0


def test_each_distribution_has_its_moments(tmp_path):
    n = 4000
    c = load_campaign(write(tmp_path, cases=n))
    d = [c.draws(i) for i in range(n)]
    pitch = np.array([x["initial.pitch"] for x in d])
    assert pitch.min() >= -0.05 and pitch.max() <= 0.05
    assert abs(pitch.mean()) < 4 * 0.1 / math.sqrt(12 * n)  # U(a, b): mean (a+b)/2, sd (b-a)/sqrt(12)
    b1 = np.array([x["params.B1_yaw"] for x in d])
    assert abs(b1.mean() - 0.0095) < 4 * 0.001 / math.sqrt(n) and abs(b1.std() - 0.001) < 4 * 0.001 / math.sqrt(2 * n)
    lam = np.log([x["controller.pitch.lam"] for x in d])  # log-uniform: uniform in the log
    assert abs(lam.mean() - 0.5 * (math.log(2) + math.log(20))) < 4 * math.log(10) / math.sqrt(12 * n)
    factor = np.array([x["params.I1"] for x in d])  # relative: the unit draw 1 + U(-f, f)
    assert factor.min() >= 0.8 and factor.max() <= 1.2
    choice = [x["reference.yaw.setpoint"] for x in d]
    assert abs(choice.count(0.2) / n - 0.5) < 4 * 0.5 / math.sqrt(n)


def test_a_row_is_the_serial_run_of_its_scenario_and_draws_are_common_to_the_grid(tmp_path):
    c = load_campaign(write(tmp_path, cases=3))
    result = sweep(c, tmp_path / "out", engine_name="serial", quiet=True, report=False)
    table = rows(result.table)
    assert [r["run"] for r in table] == list(range(6)) and [r["grid"] for r in table] == [0, 1] * 3
    base_i1 = load(str(tmp_path / "base.toml")).params.I1
    for r in table:
        scenario, drawn = c.scenario(r["case"], r["grid"])
        assert scenario.controller.kind == r["controller.kind"]
        assert scenario.params.I1 == r["params.I1"] and scenario.initial.pitch == r["initial.pitch"]
        tr = simulate(scenario)
        m = summary(tr)
        assert r["pitch.iae"] == m["pitch"]["iae"] and r["yaw.final_error"] == m["yaw"]["final_error"]
        after = tr["t"] >= 1.5
        worst = max(np.abs(tr["yaw_ref"] - tr["yaw"])[after].max(), np.abs(tr["pitch_ref"] - tr["pitch"])[after].max())
        assert r["max_error_after_settle"] == worst
        assert r["success"] == (worst <= 0.05 and not r["saturated_last"] and tr.diverged is None)
        assert r["params.I1"] == base_i1 * c.draws(r["case"])["params.I1"]  # relative to the base value
    for a, b in zip(table[0::2], table[1::2]):  # the same case at both grid points: the same draws
        assert {k: a[k] for k in c.vary} == {k: b[k] for k in c.vary} and a["case"] == b["case"]


@pytest.mark.parametrize("model_drawn", [False, True])
def test_a_runs_scenario_is_its_layers_loaded_from_the_base(tmp_path, model_drawn):
    """Campaign.scenario builds a grid point once and each case's changed tables only (or, when a draw
    picks the model, layers from the base); a scenario loaded from the base file with every layer at
    once must be the same, field for field — the controller's model being the one the base, [set] and
    the grid point fix before the draws."""
    params = "l_t = 0.26" if model_drawn else "B1_pitch = 0.0011"
    (tmp_path / "base.toml").write_text(f"{BASE}[params]\n{params}\n")
    data = {
        "base": str(tmp_path / "base.toml"), "cases": 8, "seed": 3,
        "set": {"run": {"duration": 1.0}, "controller": {"yaw": {"lam": 7.0}}},
        "grid": {"controller.kind": ["smpid", "boundary-layer"], "initial.yaw": [0.0, 0.1]},
        "vary": {"initial": {"pitch": {"uniform": [-0.05, 0.05]}}},
    }  # fmt: skip
    if model_drawn:  # the base's l_t applies to whichever model is drawn (both have one); rotor: voltages
        data["vary"]["plant"] = {"model": {"choice": ["standard", "rotondo2013"]}}
        data["set"]["plant"] = {"actuation": "rotor"}
    else:
        data["vary"]["params"] = {"I1": {"relative": 0.2}, "B1_pitch": {"relative": 0.5}}
    c = from_dict(data)
    for case in range(8):
        for point, grid in enumerate(c.grid_points):
            scenario, drawn = c.scenario(case, point)
            believed = load(str(tmp_path / "base.toml"), [data["set"], nested(grid)]).controller.model
            layers = [data["set"], nested(grid), {"controller": {"model": to_dict(believed)}}, nested(drawn)]
            assert scenario == load(str(tmp_path / "base.toml"), layers)
            assert scenario.controller.model == believed
            if not model_drawn:  # relative to what the base file set
                assert drawn["params.B1_pitch"] == 0.0011 * c.draws(case)["params.B1_pitch"]


def test_every_engine_and_shard_size_gives_the_same_table(tmp_path):
    serial = sweep(load_campaign(write(tmp_path, cases=10, shard=3)), tmp_path / "a", engine_name="serial",
                   quiet=True, report=False).table  # fmt: skip
    # 12-run shards: each comes back from the pool in tasks of 8 and 4 runs, put back in order
    other = sweep(load_campaign(write(tmp_path, cases=10, shard=12, name="d.toml")), tmp_path / "b",
                  engine_name="local", workers=2, quiet=True, report=False).table  # fmt: skip
    assert serial.equals(other)
    assert pq.read_table(tmp_path / "a" / "cases.parquet").equals(serial)
    # the batch engine: the smpid runs as lanes in lockstep, the pid runs one by one, the same table
    batched = sweep(load_campaign(write(tmp_path, cases=10, shard=12, name="e.toml")), tmp_path / "c",
                    engine_name="batch", workers=2, quiet=True, report=False).table  # fmt: skip
    assert batched.equals(serial)


def test_a_real_dask_scheduler_and_two_workers_give_the_local_table(tmp_path):
    c = load_campaign(write(tmp_path, cases=5, shard=2))
    with dask_cluster(2) as address:
        remote = sweep(c, tmp_path / "dask", engine_name="dask", address=address, quiet=True, report=False).table
    local = sweep(c, tmp_path / "local", engine_name="serial", quiet=True, report=False).table
    assert remote.equals(local)


def test_the_batch_engine_on_mujoco_gives_the_serial_table(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    c = from_dict(
        {
            "base": str(tmp_path / "base.toml"), "cases": 3, "seed": 7, "shard_size": 6, "worst": 0,
            "set": {"plant": {"kind": "mujoco"}},  # the smpid runs as MuJoCo lanes, the pid ones serially
            "vary": {"params": {"I1": {"relative": 0.2}}, "initial": {"pitch": {"uniform": [-0.05, 0.05]}}},
            "grid": {"controller": {"kind": ["smpid", "pid"]}},
        }
    )  # fmt: skip
    batched = sweep(c, tmp_path / "b", engine_name="batch", workers=1, quiet=True, report=False).table
    assert batched.equals(sweep(c, tmp_path / "s", engine_name="serial", quiet=True, report=False).table)


def test_dask_without_an_address_starts_and_stops_its_own_local_cluster(tmp_path):
    import socket
    import warnings

    c = load_campaign(write(tmp_path, cases=3, shard=2))
    # another cluster's HTTP port (distributed's default, 8787) taken: ours picks a free one, no warning
    with socket.socket() as taken, warnings.catch_warnings():
        try:
            taken.bind(("127.0.0.1", 8787))
            taken.listen()
        except OSError:  # already taken by something else: the same situation
            pass
        warnings.simplefilter("error", UserWarning)
        table = sweep(c, tmp_path / "dask", engine_name="dask", workers=1, quiet=True, report=False).table
    assert table.equals(sweep(c, tmp_path / "serial", engine_name="serial", quiet=True, report=False).table)


def test_a_campaign_killed_mid_run_resumes_to_the_same_table(tmp_path):
    path = write(tmp_path, cases=12, shard=2)
    args = [sys.executable, "-m", "smpid_mujoco", "sweep", str(path), "--out", "out", "--engine", "serial", "--quiet"]
    proc = subprocess.Popen(args, cwd=tmp_path, stderr=subprocess.PIPE, text=True, **INTERRUPTIBLE)
    shards = tmp_path / "out" / "shards"
    wait_until(proc, lambda: shards.is_dir() and any(n.endswith(".parquet") for n in os.listdir(shards)),
               "a shard was stored")  # fmt: skip
    proc.kill()
    proc.wait(timeout=60)
    proc.stderr.close()
    kept = {n: os.stat(shards / n).st_ino for n in os.listdir(shards) if n.endswith(".parquet")}
    assert 1 <= len(kept) < 12 and not (tmp_path / "out" / "cases.parquet").exists()
    code, out, err = run_cli("sweep", path, "--out", tmp_path / "out", "--engine", "serial", "--quiet")
    assert code == 0, err
    assert {n: os.stat(shards / n).st_ino for n in kept} == kept  # the finished shards were not run again
    assert sorted(os.listdir(shards)) == [f"shard-{j:06d}.parquet" for j in range(12)]
    whole = sweep(load_campaign(path), tmp_path / "whole", engine_name="serial", quiet=True).table
    assert pq.read_table(tmp_path / "out" / "cases.parquet").equals(whole)


def test_an_impossible_criterion_reports_zero_percent_and_the_report_is_written(tmp_path):
    path = write(tmp_path, cases=4, worst=2, tolerance=1e-12)
    code, out, err = run_cli("sweep", path, "--out", tmp_path / "out", "--engine", "serial")
    assert code == 0, err
    assert "0/4 succeeded, 0.0 % (95 % CI 0.0-49.0)" in out  # Wilson's interval for 0 of 4
    names = set(os.listdir(tmp_path / "out"))
    assert {"campaign.toml", "cases.parquet", "summary.md", "summary.png", "worst.rrd", "shards"} <= names
    assert not any(n.startswith(".") for n in names)
    assert "| controller.kind = pid | 4 | 0.0 %" in (tmp_path / "out" / "summary.md").read_text()
    rerun = os.path.join(os.path.dirname(sys.executable), "rerun")
    r = subprocess.run([rerun, "rrd", "verify", str(tmp_path / "out" / "worst.rrd")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_intervals_are_the_textbook_ones():
    lo, hi = wilson(0, 4)
    assert lo == 0.0 and abs(hi - 0.48986) < 1e-4  # z²/(n+z²) for no success
    for n in range(1, 400):  # the ends exactly: a figure's error bars are never negative
        assert wilson(0, n)[0] == 0.0 and wilson(n, n)[1] == 1.0
        assert wilson(0, n)[1] > 0.0 and wilson(n, n)[0] < 1.0
    lo, hi = wilson(50, 100)
    assert abs(lo - 0.40383) < 1e-4 and abs(hi - 0.59617) < 1e-4
    x = np.arange(1.0, 101.0)
    est, lo, hi = quantile_with_interval(x, 0.5)
    assert est == 50.0 and lo == x[40] and hi == x[60]  # ranks 50 -+ 1.96 * 5


@pytest.mark.parametrize(
    "change, says",
    [
        ("cases = 0", "cases: must be an integer in 1..10000000, got 0"),
        ("bogus = 1", "bogus: unknown campaign key"),
        ("[vary]\nparams.I1 = {triangle = 1}", "vary.params.I1: must be one of"),
        ("[vary]\nparams.I1 = {uniform = [0.2, 0.1]}", "vary.params.I1.uniform: needs low < high"),
        ("[vary]\nparams.I1 = {relative = 1.5}", "vary.params.I1.relative: must be a fraction below 1"),
        ("[vary]\nparams.I9 = {uniform = [0.1, 0.2]}", "params.I9"),
        ("[grid]\nparams.I1 = []", "grid.params.I1: must be a non-empty list"),
        ("[grid]\ncontroller.kind = ['smpid', 'nope']", "controller.kind"),
        ("[success]\nsettle_by = 99.0", "success.settle_by: 99 s is after the run's end (2 s)"),
        ("[success]\nwithin = 1", "success.within: unknown"),
        # rotondo2013's parameter set has no I1: found before anything runs, whichever case would draw it
        (
            "[set]\nplant.actuation = 'rotor'\n[vary]\nplant.model = {choice = ['standard', 'rotondo2013']}\n"
            "params.I1 = {relative = 0.1}",
            "vary.params.I1: the scenario of case 0 has no such field",
        ),
        ("[vary]\nsensors.seed = {integer = [5, 1]}", "vary.sensors.seed.integer: must be [low, high]"),
        ("[grid]\ncontroller.yaw.lam = [5, 'ten']", "grid.controller.yaw.lam: values must all be of one kind"),
        ("[set]\nrun.duration = 1.0\n[grid]\nrun.duration = [1.0]", "set.run.duration: is also drawn or crossed"),
        ("[vary]\nparams.I1 = {uniform = [-1e308, 1e308]}", "vary.params.I1.uniform: high - low must be a finite"),
        ("[vary]\n" + "a." * 3000 + "b = {uniform = [0, 1]}", "nested too deeply"),
        ("[vary]\ncontroller.yaw = {choice = [{lam = 5.0}, {lam = 10.0}]}", "vary.controller.yaw.choice: values must"),
        (
            "cases = 10000000\n[grid]\ncontroller.yaw.lam = [1.0, 2.0]",
            "cases: x the grid's 2 points is 20,000,000 runs",
        ),
        ("base = 'missing.toml'", "base: no such scenario file: "),
    ],
)
def test_a_bad_campaign_is_exit_2_with_one_line_and_nothing_written(tmp_path, change, says):
    (tmp_path / "base.toml").write_text(BASE)
    text = (
        ("" if change.startswith("base") else 'base = "base.toml"\n')
        + ("" if change.startswith("cases") else "cases = 3\n")
        + change
        + "\n"
    )
    (tmp_path / "bad.toml").write_text(text)
    code, _, err = run_cli("sweep", tmp_path / "bad.toml", "--out", tmp_path / "out")
    assert code == 2
    one_line_error(err, says)
    assert not (tmp_path / "out").exists()


def test_a_directory_of_another_campaign_is_refused(tmp_path):
    sweep(load_campaign(write(tmp_path, cases=2)), tmp_path / "out", engine_name="serial", quiet=True, report=False)
    code, _, err = run_cli("sweep", write(tmp_path, cases=3, name="d.toml"), "--out", tmp_path / "out")
    assert code == 2
    one_line_error(err, "holds the shards of another campaign")
    code, _, err = run_cli("sweep", write(tmp_path, cases=3, name="e.toml"), "--out", tmp_path / "x", "--engine", "gpu")
    assert code == 2
    one_line_error(err, "--engine: must be one of local, serial, dask, batch")


def test_set_fixes_fields_and_integer_draws_are_whole_numbers_in_range(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "c.toml").write_text(
        'base = "base.toml"\ncases = 2000\n[set]\nrun.duration = 1.0\ncontroller.kind = "pid"\n'
        "[vary]\nsensors.seed = {integer = [1, 4]}\n"
    )
    c = load_campaign(tmp_path / "c.toml")
    scenario, drawn = c.scenario(5, 0)
    assert scenario.run.duration == 1.0 and scenario.controller.kind == "pid"
    assert scenario.sensors.seed == drawn["sensors.seed"]
    seeds = [c.draws(i)["sensors.seed"] for i in range(2000)]
    assert set(seeds) == {1, 2, 3, 4} and all(type(x) is int for x in seeds)
    assert all(abs(seeds.count(v) / 2000 - 0.25) < 4 * math.sqrt(0.25 * 0.75 / 2000) for v in (1, 2, 3, 4))


@pytest.mark.parametrize("name", ["robustness", "published_models"])
def test_the_readme_study_runs_reduced(tmp_path, name):
    """The study's campaign files (campaigns/) as shipped, reduced to 2 draws and 5 s runs."""
    text = re.sub(r"cases = \d+", "cases = 2", (ROOT / "campaigns" / f"{name}.toml").read_text())
    text = text.replace("[set]\n", "[set]\nrun.duration = 5.0\n").replace("settle_by = 15.0", "settle_by = 4.0")
    (tmp_path / f"{name}.toml").write_text(text)
    campaign = load_campaign(tmp_path / f"{name}.toml")
    points = len(campaign.grid_points)
    assert points == {"robustness": 3, "published_models": 9}[name]
    result = sweep(campaign, tmp_path / "out", engine_name="serial", quiet=True)
    assert result.table.num_rows == 2 * points and [e["runs"] for e in result.summary] == [2] * points
    # the figures docs/campaigns.md quotes beyond the summary (make study): their success rates are the summary's
    (tmp_path / "results" / name).mkdir(parents=True)
    shutil.copy(tmp_path / "out" / "cases.parquet", tmp_path / "results" / name / "cases.parquet")
    facts = tmp_path / "facts.md"
    done = subprocess.run([sys.executable, ROOT / "scripts" / "study_facts.py", "--results", tmp_path / "results",
                           "--out", facts], capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    rates = re.findall(r"^\| [^|]+ \| 2 \| (\d+\.\d) % \|", facts.read_text(), flags=re.M)
    assert [float(r) for r in rates] == [round(100 * e["success_rate"], 1) for e in result.summary]
    assert {"cases.parquet", "summary.md", "summary.png", "worst.rrd"} <= set(os.listdir(tmp_path / "out"))


@pytest.mark.parametrize("engine", ["serial", "batch", "local"])
def test_a_draw_the_plant_refuses_is_a_refused_run_not_a_failed_campaign(tmp_path, engine):
    # I1 = 0.0551, I2 = 0.0217 (case 1 below): MuJoCo builds no rigid body with them (A + B >= C)
    (tmp_path / "base.toml").write_text(BASE)
    c = from_dict(
        {
            "base": str(tmp_path / "base.toml"), "cases": 2, "worst": 0, "set": {"plant": {"kind": "mujoco"}},
            "vary": {"params": {"I1": {"choice": [0.068, 0.05511265051376143]},
                                "I2": {"choice": [0.02, 0.02169073782379438]}}},
        }
    )  # fmt: skip
    refused = [k for k in range(2) if c.scenario(k, 0)[1] == {"params.I1": 0.05511265051376143,
                                                                "params.I2": 0.02169073782379438}]  # fmt: skip
    result = sweep(c, tmp_path / "out", engine_name=engine, workers=1, quiet=True)
    rows = result.table.to_pylist()
    for r in rows:
        if r["case"] in refused:
            assert r["diverged_reason"].startswith("refused: params: MuJoCo cannot compile the model")
            assert not r["success"] and r["steps"] == 0
        else:
            assert r["diverged_reason"] == "" and r["steps"] == 2000
    assert result.summary[0]["refused"] == len(refused)


def test_the_worst_runs_are_failures_first_then_the_largest_error():
    """worst_runs: every failure before every success, failures and successes each by falling error (a run
    that never settled, error None, is the worst), ties by run number."""
    import pyarrow as pa

    from smpid_mujoco.campaign.report import worst_runs

    table = pa.table({
        "run": [0, 1, 2, 3, 4, 5, 6],
        "success": [True, False, True, False, False, True, True],
        "max_error_after_settle": [0.001, 0.3, 0.004, None, 0.3, 0.002, 0.004],
    })  # fmt: skip
    assert worst_runs(table, 7) == [3, 1, 4, 2, 6, 5, 0]
    assert worst_runs(table, 2) == [3, 1]


# ---- resuming only the same campaign; one sweep at a time; refused draws ----
def test_an_edited_base_or_a_lost_campaign_toml_never_mixes_campaigns(tmp_path):
    """The resume key covers the base scenario's every field and lives with each shard: editing the base
    file between two sweeps into one DIR is another campaign (refused), and so is another campaign run
    into a DIR whose campaign.toml was deleted (its shards are never taken)."""
    path = write(tmp_path, cases=4, shard=2)
    out = tmp_path / "out"
    sweep(load_campaign(path), out, engine_name="serial", quiet=True, report=False)
    (tmp_path / "base.toml").write_text(BASE.replace("duration = 2.0", "duration = 2.5"))
    code, _, err = run_cli("sweep", path, "--out", out, "--engine", "serial", "--quiet")
    assert code == 2
    one_line_error(err, "holds the shards of another campaign (or of another base scenario")
    (out / "campaign.toml").unlink()
    code, _, err = run_cli("sweep", path, "--out", out, "--engine", "serial", "--quiet")
    assert code == 2
    one_line_error(err, "holds 4 shard(s) of another campaign (its campaign.toml is gone)")


def test_a_second_sweep_into_a_busy_directory_is_refused_and_touches_nothing(tmp_path):
    from smpid_mujoco.campaign.sweep import _lock

    path = write(tmp_path, cases=2, shard=1)
    out = tmp_path / "out"
    (out / "shards").mkdir(parents=True)
    (out / "shards" / ".shard-000000.parquet.part").write_bytes(b"another sweep's shard, in flight")
    held = _lock(out)  # as the first sweep holds it
    try:
        code, _, err = run_cli("sweep", path, "--out", out, "--engine", "serial", "--quiet")
    finally:
        os.close(held)
    assert code == 2
    one_line_error(err, f"{out} is in use by another sweep (pid {os.getpid()})")
    assert (out / "shards" / ".shard-000000.parquet.part").read_bytes() == b"another sweep's shard, in flight"
    assert not (out / "campaign.toml").exists()


def test_an_empty_shard_left_behind_is_run_again(tmp_path):
    path = write(tmp_path, cases=4, shard=2)
    out = tmp_path / "out"
    whole = sweep(load_campaign(path), out, engine_name="serial", quiet=True, report=False).table
    (out / "shards" / "shard-000001.parquet").write_bytes(b"")
    again = sweep(load_campaign(path), out, engine_name="serial", quiet=True, report=False).table
    assert again.equals(whole)


@pytest.mark.parametrize("engine", ["serial", "batch"])
def test_draws_that_break_a_rule_or_end_before_settling_are_refused_runs(tmp_path, engine):
    """params.I1 ~ N(0.068, 0.06): some draws fall below the rigid-body bound I1 >= I2 + m d^2 (or below
    0); run.duration ~ U(0.5, 2) with settle_by 1.5: some runs end before the criterion starts. Each is a
    refused run with its reason, counted; the others run; the campaign ends normally."""
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "c.toml").write_text(
        'base = "base.toml"\ncases = 12\nseed = 3\nworst = 0\n[vary]\nparams.I1 = {normal = [0.068, 0.06]}\n'
        "run.duration = {uniform = [0.5, 2.0]}\n[success]\nsettle_by = 1.5\n"
    )
    result = sweep(load_campaign(tmp_path / "c.toml"), tmp_path / "out", engine_name=engine, quiet=True)
    table = result.table.to_pylist()
    reasons = [r["diverged_reason"] for r in table]
    rule = [r for r in table if r["diverged_reason"].startswith("refused: params.I1")]
    short = [r for r in table if "after this run's end" in r["diverged_reason"]]
    assert rule and all(r["params.I1"] < 0.021 for r in rule)  # I2 + m d^2 of the standard model is 0.021
    assert short and all(r["run.duration"] < 1.5 for r in short)
    ran = [r for r in table if not r["diverged_reason"].startswith("refused")]
    assert ran and all(r["steps"] > 0 and r["params.I1"] >= 0.021 and r["run.duration"] >= 1.5 for r in ran)
    assert result.summary[0]["refused"] == sum(r.startswith("refused") for r in reasons)


@pytest.mark.parametrize(
    "address, says",
    [("bogus", "--address: must be a Dask scheduler's address, tcp://HOST:PORT"),
     ("", "--address: must be a Dask scheduler's address"),
     ("http://127.0.0.1:8787", "--address: must be a Dask scheduler's address, tcp://HOST:PORT"),
     ("tcp://127.0.0.1:99999", "(a port 1..65535)")],
)  # fmt: skip
def test_a_dask_address_that_is_not_one_is_refused_before_anything(tmp_path, address, says):
    path = write(tmp_path, cases=2)
    code, _, err = run_cli("sweep", path, "--out", tmp_path / "out", "--engine", "dask", "--address", address)
    assert code == 2
    one_line_error(err, says)
    assert not (tmp_path / "out").exists()


def test_a_peer_that_is_not_a_dask_scheduler_is_said_within_the_time_given(tmp_path):
    """A TCP service on 127.0.0.1 that accepts and never speaks Dask's protocol (Dask's own timeout does
    not cover it): an InputError naming --address once the time given has passed — here 2 s."""
    import socket

    from smpid_mujoco.campaign.engines import connect
    from smpid_mujoco.errors import InputError

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        with pytest.raises(InputError) as exc:
            connect(f"tcp://127.0.0.1:{port}", seconds=2.0)
    assert str(exc.value).startswith(f"--address: no Dask scheduler answered at tcp://127.0.0.1:{port}")


@pytest.mark.parametrize("how", ["SIGKILL", "SIGINT"])
def test_the_pools_workers_end_with_the_sweep(tmp_path, how):
    """A local-engine sweep with two workers running: kill -9 of the sweep (its workers die with it:
    PR_SET_PDEATHSIG), or Ctrl-C (exit 130, the workers killed rather than waited for). Every worker
    process ends; none is left reparented to init."""
    import select

    path = write(tmp_path, cases=400, shard=100)
    args = [sys.executable, "-m", "smpid_mujoco", "sweep", str(path), "--out", "out", "--workers", "2", "--quiet"]
    proc = subprocess.Popen(args, cwd=tmp_path, stderr=subprocess.PIPE, text=True, **INTERRUPTIBLE)
    try:

        def workers():
            kids = [
                k
                for k in children(proc.pid)
                if "multiprocessing" in _cmdline(k) and "resource_tracker" not in _cmdline(k)
            ]
            return kids if len(kids) >= 2 else None

        kids = wait_until(proc, workers, "two workers were started")
        watches = [os.pidfd_open(k) for k in kids]
        proc.send_signal(signal.SIGKILL if how == "SIGKILL" else signal.SIGINT)
        code = proc.wait(timeout=120)
        if how == "SIGINT":
            assert code == 130, proc.stderr.read()
        for w in watches:
            ended, _, _ = select.select([w], [], [], 120)
            assert ended, "a worker outlived the sweep"
            os.close(w)
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def test_the_summary_line_lists_only_the_files_written(tmp_path):
    path = write(tmp_path, cases=2, worst=0)
    code, out, err = run_cli("sweep", path, "--out", tmp_path / "out", "--engine", "serial")
    assert code == 0, err
    line = out.strip().splitlines()[-1]
    assert line.endswith("cases.parquet, summary.md, summary.png") and not (tmp_path / "out" / "worst.rrd").exists()


def test_the_default_engine_is_the_batch_engine_where_the_runs_are_lanes(tmp_path):
    """sweep without an engine: batch where every probed run is a lane (and numba compiles them), local
    as soon as one is not (here: the rigid-body plant drawn as a choice); the table is the serial engine's."""
    from smpid_mujoco.campaign.engines import default_engine

    pytest.importorskip("numba")
    path = write(tmp_path, cases=4)
    campaign = load_campaign(path)
    assert default_engine(campaign) == "batch"
    chosen = sweep(campaign, tmp_path / "default", quiet=True, report=False).table
    assert chosen.equals(sweep(campaign, tmp_path / "serial", engine_name="serial", quiet=True, report=False).table)
    text = path.read_text().replace("[vary]\n", "[vary]\nsensors.noise_yaw = {choice = [0.0, 0.001]}\n")
    (tmp_path / "noisy.toml").write_text(text)
    assert default_engine(load_campaign(tmp_path / "noisy.toml")) == "batch"  # sensors are lanes
    text = path.read_text().replace("[vary]\n", '[vary]\nplant.kind = {choice = ["analytic", "rigid"]}\n')
    (tmp_path / "noisy.toml").write_text(text)
    assert default_engine(load_campaign(tmp_path / "noisy.toml")) == "local"


def test_the_fair_study_runs_reduced(tmp_path):
    """scripts/fair_study.py (make fair-study) reduced: every variant tuned with the same small budget on 4
    training cases, judged on 6 fresh ones, on the ideal-sensor and the lab-sensor robustness campaigns
    (5 s runs); the estimators' variants only where rates are estimated; each rate a fraction of 6 runs."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from fair_study import figure, study

    for name in ("robustness.toml", "robustness_lab.toml"):
        text = (ROOT / "campaigns" / name).read_text().replace("[set]\n", "[set]\nrun.duration = 5.0\n")
        (tmp_path / name).write_text(text.replace("settle_by = 15.0", "settle_by = 4.0"))
    conditions = {"ideal": ("robustness.toml", False, 1), "lab": ("robustness_lab.toml", True, 1)}
    lines = study(2 * 12 * 4, 4, 6, tmp_path / "work", workers=1, conditions=conditions, folder=tmp_path)
    rows = [line for line in lines if line.startswith("| ") and not line.startswith("| variant")]
    ideal = ["| smpid", "| smpid-bl", "| fixed-gains", "| pid"]
    assert [r.split(" | ")[0] for r in rows] == ideal + ideal + ["| smpid-kalman", "| smpid-eso"]
    for r in rows:
        for cell in r.split(" | ")[2:4]:
            percent = float(cell.split(" %")[0])
            assert any(abs(percent - 100 * k / 6) < 0.06 for k in range(7)), r
    figure("\n".join(lines), tmp_path / "fair.png")
    assert (tmp_path / "fair.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "section, variant",
    [("±20 % uncertainty, ideal sensors", "pid"), ("±20 % uncertainty, ideal sensors", "smpid"),
     ("±20 % uncertainty, lab sensors and delay", "smpid-bl"),
     ("±20 % uncertainty, lab sensors and delay", "smpid-kalman")],
)  # fmt: skip
def test_the_fair_study_figures_recompute_on_fewer_fresh_draws(section, variant):
    """results/study/fair.md's held-out rate of a tuned variant lies in the 95 % interval of the same
    variant (its printed tuned values) judged on the first 100 of the same fresh draws."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from fair_study import CONDITIONS, VARIANTS

    from smpid_mujoco.campaign.report import wilson
    from smpid_mujoco.campaign.run import run_rows

    text = (ROOT / "results" / "study" / "fair.md").read_text()
    block = text[text.index(f"## {section} ") :].split("\n## ")[0]
    row = next(line for line in block.splitlines() if line.startswith(f"| {variant} |")).split(" | ")
    values = {f"controller.{n}" if not n.startswith("sensors.") else n: float(v)
              for n, v in (pair.rsplit(" ", 1) for pair in row[1].split(", "))}  # fmt: skip
    published = float(row[3].split(" %")[0]) / 100
    full = load_campaign(ROOT / "campaigns" / CONDITIONS[section][0])
    grid = {k: v for k, v in full.grid.items() if k != "controller.kind"}
    c = dataclasses.replace(full, grid=grid, cases=100, seed=full.seed + 1,
                            fixed={**full.fixed, **VARIANTS[variant][0], **values})  # fmt: skip
    k = sum(bool(r["success"]) for r in run_rows(c, range(c.runs), batch=True))
    lo, hi = wilson(k, c.runs)
    assert lo <= published <= hi, (k, published)


def test_the_docs_quote_the_fair_study_as_it_is():
    """docs/campaigns.md's table of the tuned study holds fair.md's held-out rates, cell for cell."""
    sections = (ROOT / "results" / "study" / "fair.md").read_text().split("\n## ")[1:]
    tuned = {}
    for j, block in enumerate(sections):
        for row in block.splitlines():
            if row.startswith("| ") and not row.startswith("| variant"):
                cells = row.split(" | ")
                tuned[cells[0][2:], j] = cells[3].strip(" |")
    docs = (ROOT / "docs" / "campaigns.md").read_text()
    rows = docs[docs.index("| variant | ±20 % uncertainty, ideal sensors") :].splitlines()[2:8]
    quoted = 0
    for row in rows:
        cells = [c.strip().replace("**", "") for c in row.strip("|").split("|")]
        for j, cell in enumerate(cells[1:4]):
            if cell != "—":
                assert cell == tuned[cells[0].removesuffix(" (sgn)"), j], row
                quoted += 1
    assert quoted == len(tuned) == 16


def test_a_dir_swept_by_other_code_is_not_resumed(tmp_path):
    """The resume key holds the package's code (resources.code_fingerprint): the same sources in another
    place resume a DIR, an edited module does not — it is refused, one line, exit 2, the shards kept."""
    import smpid_mujoco

    source = Path(smpid_mujoco.__file__).parent
    for name in ("same", "edited"):
        shutil.copytree(source, tmp_path / name / "smpid_mujoco", symlinks=False,
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    module = tmp_path / "edited" / "smpid_mujoco" / "summary.py"
    module.write_text(module.read_text() + "\n# an edit\n")
    campaign = write(tmp_path, cases=2, shard=2)

    def sweep_with(code: str) -> subprocess.CompletedProcess:
        env = {**os.environ, "PYTHONPATH": str(tmp_path / code)}
        args = [sys.executable, "-m", "smpid_mujoco", "sweep", str(campaign), "--out", str(tmp_path / "out"),
                "--engine", "serial", "--quiet"]  # fmt: skip
        return subprocess.run(args, env=env, cwd=tmp_path, capture_output=True, text=True)

    first = sweep_with("same")
    assert first.returncode == 0, first.stderr
    shards = sorted(os.listdir(tmp_path / "out" / "shards"))
    assert sweep_with("same").returncode == 0  # the same code elsewhere: resumed, nothing to run
    edited = sweep_with("edited")
    assert edited.returncode == 2
    one_line_error(edited.stderr, "holds the shards of another campaign")
    assert sorted(os.listdir(tmp_path / "out" / "shards")) == shards


def test_runs_that_never_settle_are_never_in_the_percentiles(tmp_path):
    """A 0.2 s run cannot settle trms-rotor's 0.4 rad yaw move (it needs seconds): its 2 % settling time
    is none, counted as after the run's end — the point's p50 and p90 are 'never', not 0 s — while the
    same draws run for 30 s settle at a finite time."""
    from smpid_mujoco.campaign.report import summarise

    c = from_dict({"name": "settle", "base": "trms-rotor", "cases": 3, "seed": 1, "worst": 0,
                   "set": {"plant": {"kind": "analytic"}}, "grid": {"run": {"duration": [0.2, 30.0]}}})  # fmt: skip
    result = sweep(c, tmp_path / "out", engine_name="serial", quiet=True, report=False)
    short, long = summarise(c, result.table)
    assert short["yaw.settling.p50"][0] == math.inf and short["yaw.settling.p90"][0] == math.inf
    assert 0.2 < long["yaw.settling.p50"][0] < 30.0
    result = sweep(c, tmp_path / "out", engine_name="serial", quiet=True)
    assert (
        "| run.duration = 0.2 | yaw | never (never–never) | never (never–never) |"
        in (tmp_path / "out" / "summary.md").read_text()
    )
