"""The benchmark: its tasks as shipped, the uncertain machine they draw, the protocol's rules (no privileged
start, the plateau rule) as the tunings' own records show them, and `smpid-mujoco bench` end to end — a
user's controller one more row, a stopped bench resumed to the same table, the pool's and a Dask cluster's
table the serial one's."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import dask_cluster

from smpid_mujoco.bench import HELD_OUT_OFFSET, criteria, fields_of, task_campaigns
from smpid_mujoco.bench.tasks import MODEL_NAMES, TASKS, UNCERTAINTY, campaign_data, campaign_toml, campaigns
from smpid_mujoco.campaign.spec import from_dict, load_campaign
from smpid_mujoco.campaign.tune import parse_fields, tune
from smpid_mujoco.trms import MODELS

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "pd_gravity.py"


def test_the_shipped_task_files_are_the_tasks():
    for task in TASKS.values():
        for model in MODEL_NAMES:
            path = ROOT / "campaigns" / "bench" / f"{task.name}-{model}.toml"
            assert path.read_text() == campaign_toml(task, model), f"{path}: run make bench-tasks"
            shipped = load_campaign(path).to_toml_dict()
            assert shipped == from_dict(campaign_data(task, model)).to_toml_dict()
    assert len(list((ROOT / "campaigns" / "bench").glob("*.toml"))) == len(TASKS) * len(MODEL_NAMES)


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_the_machine_is_drawn_within_20_percent_each_sign_kept_and_the_controller_believes_the_published(model):
    c = campaigns("steps")[MODEL_NAMES.index(model)]
    published = MODELS[model].params_class()
    lows, highs = [], []
    for case in range(40):
        s, drawn = c.scenario(case, 0)
        for name in MODELS[model].uncertain:
            nominal = getattr(published, name)
            ratio = getattr(s.params, name) / nominal
            assert drawn[f"params.{name}"] == getattr(s.params, name)
            assert 1 - UNCERTAINTY <= ratio <= 1 + UNCERTAINTY, name  # (a positive ratio: the sign kept)
            lows.append(ratio), highs.append(ratio)
        assert s.controller.model.params == published  # the draws move the plant only
    assert min(lows) < 0.82 and max(highs) > 1.18  # the draws span the band


def test_the_criteria_of_known_rows():
    def row(success, success_2x, iae, settling, rms, tv, sat, diverged=None):
        r = {"success": success, "success_2x": success_2x, "settling_time": settling, "diverged_time": diverged}
        for axis in ("yaw", "pitch"):
            r.update({f"{axis}.iae": iae / 2, f"{axis}.rms_control": rms / 2, f"{axis}.total_variation": tv / 2,
                      f"{axis}.saturated_fraction": sat})  # fmt: skip
        return r

    rows = [row(True, True, 0.2, 5.0, 1.0, 10.0, 0.0), row(False, True, 0.4, None, 2.0, 20.0, 0.5),
            row(False, False, 0.1, 7.0, 3.0, 30.0, 0.25, diverged=3.0)]  # fmt: skip
    c = criteria(rows, [10.0, 10.0, 10.0])
    assert c["success"] == pytest.approx(100 / 3) and c["success_2x"] == pytest.approx(200 / 3)
    assert c["iae"] == pytest.approx(0.4)  # the median of 0.2, 0.4 and the diverged run's 10 pi
    assert c["settling"] == 7.0  # the median of 5, never (inf), 7
    assert (c["effort"], c["variation"]) == (2.0, 20.0)
    assert c["saturated"] == pytest.approx(25.0)


def small(kind: str) -> list:
    return task_campaigns("steps", kind, cases=1)


@pytest.mark.slow
def test_a_tuning_from_no_start_never_tries_the_base_values_and_one_from_the_start_does(tmp_path):
    pooled = small("pid")
    fields = parse_fields(fields_of("pid"), pooled[0])
    base = {f.name: f.base for f in fields}
    runs = sum(c.runs for c in pooled)
    budget = 2 * 12 * runs  # two generations of 12 candidates
    for start in (False, True):
        r = tune(pooled[0], fields_of("pid"), budget, tmp_path / str(start), quiet=True, also=tuple(pooled[1:]),
                 start=start, held_out_seed=pooled[0].seed + HELD_OUT_OFFSET)  # fmt: skip
        first = [e["values"] for e in r.evaluations[:12]]
        tried = any(all(math.isclose(v[n], base[n], rel_tol=1e-12, abs_tol=1e-12) for n in base) for v in first)
        assert tried is start  # (the log scale's round trip moves the base by an ulp or two)


def test_the_plateau_rule_looks_over_the_last_generations():
    from smpid_mujoco.campaign.tune import plateaued

    best = [1.0, 0.5, 0.49, 0.485]  # after each generation
    assert not plateaued(best[:2], 0.02, 2)  # too few generations to judge
    assert not plateaued(best[:3], 0.02, 2)  # 1.0 -> 0.49 over the last two
    assert plateaued(best, 0.02, 2)  # 0.5 -> 0.485: less than 0.02
    assert not plateaued(best, 0.01, 2)
    assert not plateaued([1.2, 1.1, 1.1, 1.1], 0.02, 2)  # flat, but nothing has succeeded yet: no plateau


def test_a_run_that_diverges_costs_pi_rad_from_then_on_so_diverging_early_never_pays():
    from smpid_mujoco.campaign.tune import run_iae

    def row(iae_yaw, iae_pitch, diverged=None):
        return {"yaw.iae": iae_yaw, "pitch.iae": iae_pitch, "diverged_time": diverged}

    d = 40.0
    early, late = run_iae(row(0.5, 0.5, 1.0), d), run_iae(row(2.0, 2.0, 30.0), d)
    assert early == pytest.approx(1.0 + 2 * math.pi * 39.0) and late == pytest.approx(4.0 + 2 * math.pi * 10.0)
    assert early > late  # the IAE kept before a divergence is smaller the earlier it diverges: not a reward
    held = run_iae(row(math.pi * d, math.pi * d), d)  # an error of pi rad on both axes, throughout, no divergence
    assert held == pytest.approx(run_iae(row(0.0, 0.0, 0.0), d))  # = diverging at once
    assert run_iae({"diverged_time": 0.0}, d) == pytest.approx(2 * math.pi * d)  # refused: no IAE at all
    assert run_iae(row(0.3, 0.2), d) == pytest.approx(0.5)
    assert run_iae(row(math.nan, 0.2), d) == pytest.approx(math.pi * d + 0.2)  # an axis with no finite IAE


@pytest.mark.slow
def test_the_plateau_rule_stops_the_first_generation_it_holds(tmp_path):
    pooled = small("super-twisting")
    runs, per_generation, eps, last = sum(c.runs for c in pooled), 12, 0.02, 2
    r = tune(pooled[0], fields_of("super-twisting"), 40 * per_generation * runs, tmp_path, quiet=True,
             also=tuple(pooled[1:]), start=False, plateau=(eps, last, 0),
             held_out_seed=pooled[0].seed + HELD_OUT_OFFSET)  # fmt: skip
    objectives = [e["objective"] for e in r.evaluations]
    assert len(objectives) % per_generation == 0
    best = [min(objectives[: per_generation * (g + 1)]) for g in range(len(objectives) // per_generation)]
    # best[0]: the first generation; the rule looks at the generations after it
    from smpid_mujoco.campaign.tune import plateaued

    held = [g for g in range(1 + last, len(best)) if plateaued(best[1 : g + 1], eps, last)]
    assert r.stopped == "plateau" and held and held[0] == len(best) - 1


def bench_cli(cwd: Path, out: Path, *more: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [sys.executable, "-m", "smpid_mujoco", "bench", "--controllers", "pid,pd_gravity:PDGravity", "--tasks",
         "steps", "--seeds", "1", "--cases", "1", "--held-out-cases", "1", "--budget", "72", "--mujoco-cases", "1",
         "--quiet", "--out", str(out), *more],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip


@pytest.mark.slow
def test_bench_takes_a_users_controller_by_name_resumes_to_the_same_table_and_pools_to_it(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "pd_gravity.py")
    out = tmp_path / "bench"
    r = bench_cli(tmp_path, out, "--workers", "1")
    assert r.returncode == 0, r.stderr[-2000:]
    table = (out / "leaderboard.md").read_text()
    assert "| `pd_gravity:PDGravity` |" in table and "| `pid` |" in table
    judged = json.loads((out / "judged" / "steps" / "pd_gravity_PDGravity" / "seed-0.json").read_text())
    # judged on fresh draws: each model's campaign at its seed + HELD_OUT_OFFSET, one case each
    assert judged["held_out"]["runs"] == len(MODEL_NAMES) and HELD_OUT_OFFSET > 0
    assert set(judged["tuned"]) == {"controller.options.bandwidth", "controller.options.damping"}
    assert 0.2 <= judged["tuned"]["controller.options.bandwidth"] <= 10.0
    # the final column: the one seed's tuned values judged again on each model's MuJoCo form, on the same
    # fresh draws — another plant, so another IAE (the analytic form's would be equal to the last bit)
    again = json.loads((out / "judged" / "steps" / "pd_gravity_PDGravity" / "mujoco.json").read_text())
    assert again["seed"] == 0 and again["tuned"] == judged["tuned"] and again["held_out"]["runs"] == len(MODEL_NAMES)
    assert again["held_out"]["iae"] != judged["held_out"]["iae"]
    assert "MuJoCo success [%]" in table and f"| {again['held_out']['success']:.0f} (seed 0) |" in table
    # stopped: two judged records gone, a tuning's last evaluation torn — resumed on two worker processes
    # (the pool), the same table
    (out / "judged" / "steps" / "pd_gravity_PDGravity" / "seed-0.json").unlink()
    (out / "judged" / "steps" / "pid" / "seed-0.json").unlink()
    (out / "judged" / "steps" / "pid" / "mujoco.json").unlink()
    log = out / "tunings" / "steps" / "pd_gravity_PDGravity" / "seed-0" / "evaluations.jsonl"
    text = log.read_text()
    log.write_text(text[: text.rstrip().rfind("\n") + 20])
    r = bench_cli(tmp_path, out, "--workers", "2")
    assert r.returncode == 0, r.stderr[-2000:]
    assert (out / "leaderboard.md").read_text() == table
    # another bench into the same directory: refused before it runs, in one line
    r = bench_cli(tmp_path, out, "--workers", "1", "--seeds", "2")
    assert r.returncode == 2 and "holds another bench (seeds differ" in r.stderr, r.stderr
    # on a real Dask scheduler and two workers (separate processes that import the user's file by their
    # PYTHONPATH, and see DIR), without the MuJoCo column, whose runs the first bench checked: the same
    # judged records, and so the same table (tests/test_bench_results.py: the table is a function of them).
    # DIR given relative to the bench's working directory, the workers started in another: they write
    # where the bench reads, not under their own
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(tmp_path)])}
    (tmp_path / "workers").mkdir()
    with dask_cluster(2, env=env, cwd=tmp_path / "workers") as address:
        r = bench_cli(tmp_path, Path("dask"), "--engine", "dask", "--address", address, "--mujoco-cases", "0")
    assert r.returncode == 0, r.stderr[-2000:]
    assert not list((tmp_path / "workers").iterdir())
    for kind in ("pid", "pd_gravity_PDGravity"):
        path = Path("judged") / "steps" / kind / "seed-0.json"
        assert (tmp_path / "dask" / path).read_text() == (out / path).read_text()
    assert not (tmp_path / "dask" / "judged" / "steps" / "pid" / "mujoco.json").exists()
    assert not list(out.rglob("*.part"))


def test_bench_refuses_what_it_cannot_run_in_one_line(tmp_path):
    (tmp_path / "untunable.py").write_text(
        "from smpid_mujoco.control.interface import KernelController\n\n\n"
        "class Still(KernelController):\n"
        "    @staticmethod\n    def constants(options, context):\n        return ()\n\n"
        "    @staticmethod\n    def initial(c):\n        return ()\n\n"
        "    @staticmethod\n    def output(c, x, t, y, r, d):\n        return 0.0, 0.0, x\n"
    )  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for args, says in (
        (["--controllers", "untunable:Still"], "--controllers: untunable:Still declares no tuning space"),
        (["--controllers", "nope"], "--controllers: must be one of"),
        (["--tasks", "hover"], "--tasks: 'hover' is no task"),
        (["--seeds", "0"], "--seeds: must be a whole number >= 1"),
        (["--engine", "serial"], "--engine: must be one of local, dask; got 'serial'"),
        (["--address", "tcp://127.0.0.1:1"], "--address: is a Dask scheduler's: give it with --engine dask"),
        (["--engine", "dask", "--address", "http://x:1"], "--address: must be a Dask scheduler's address"),
    ):
        r = subprocess.run([sys.executable, "-m", "smpid_mujoco", "bench", *args, "--out", str(tmp_path / "b")],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "b").exists()


def test_every_built_in_controller_declares_a_tuning_space_inside_its_fields_ranges():
    from smpid_mujoco import registry

    for kind in registry.CONTROLLERS:
        c = dataclasses.replace(campaigns("steps")[0], fixed={**campaigns("steps")[0].fixed, "controller.kind": kind})
        fields = parse_fields(fields_of(kind), c)  # each bound checked against its field's allowed range
        assert fields and all(math.isfinite(f.low) and f.low < f.high for f in fields)


def test_the_default_set_is_every_lane_controller_and_mujoco_judges_the_best_trained_seed():
    from smpid_mujoco import registry
    from smpid_mujoco.bench import chosen_seed, default_controllers

    kept, left = default_controllers("steps")
    assert kept + list(left) == [k for k in registry.CONTROLLERS if k in kept] + list(left)  # the registry's order
    assert sorted(kept + list(left)) == sorted(registry.CONTROLLERS) and list(left) == ["mpc"]  # MPC: serial
    assert "not a lane" in left["mpc"]
    # the seed kept is the one whose tuning ended lowest in training (not in the held-out draws), ties the first
    seeds = [{"best_objective": [1.0, 0.4]}, {"best_objective": [0.9, 0.3]}, {"best_objective": [0.5, 0.3]}]
    assert chosen_seed(seeds) == 1 and chosen_seed(seeds[:1]) == 0
