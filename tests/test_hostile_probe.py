"""The reproducers of the hostile probe (E01-E28 of the issue "Every path honest and every input safe";
E10 is in test_reference.py, E24-E25 in test_envs.py): each failed before its fix. ``TC`` is the probe's small
campaign: base trms-rotor on the analytic plant, 4 cases, seed 7, 2 s runs; ``F`` tunes the yaw's lambda
with a budget of 40 runs (two generations of five candidates)."""

import json
import os
import resource
import shutil
import signal
import subprocess
import sys

import pytest
from conftest import one_line_error, run_cli, tmpfs

import smpid_mujoco as sm
from smpid_mujoco.errors import InputError
from smpid_mujoco.resources import scenario_files

TC = 'base = "{base}"\ncases = 4\nseed = {seed}\n[set]\nplant.kind = "analytic"\nrun.duration = 2.0\n'
F = ("--fields", "controller.yaw.lam=0.5:5", "--budget", "40", "--quiet")


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def campaign(path, base="trms-rotor", seed=7) -> str:
    with open(path, "w") as f:
        f.write(TC.format(base=base, seed=seed))
    return str(path)


def base_file(path) -> str:
    shutil.copy(str(scenario_files()["trms-rotor"]), path)
    return str(path)


# ---- E01, E02, E23: no output names an input ----
@pytest.mark.parametrize("name", ["tuned.toml", "report.md", "tune.json", "evaluations.jsonl"])
def test_e01_tune_refuses_an_output_that_is_its_campaign(in_tmp, name):
    campaign(name)
    before = (in_tmp / name).read_text()
    code, _, err = run_cli("tune", name, *F, "--out", ".")
    assert code == 2
    one_line_error(err, f"--out: {name} is the input CAMPAIGN ({name}); it would be overwritten")
    assert (in_tmp / name).read_text() == before and sorted(os.listdir(in_tmp)) == [name]


def test_e01_tune_refuses_an_output_that_is_its_base_scenario_or_an_also_campaign(in_tmp):
    before = (in_tmp / base_file("tuned.toml")).read_text()
    campaign("c.toml", base="tuned.toml")
    code, _, err = run_cli("tune", "c.toml", *F, "--out", ".")
    assert code == 2
    one_line_error(err, "--out: tuned.toml is the input CAMPAIGN's base")
    assert (in_tmp / "tuned.toml").read_text() == before
    campaign("d.toml")
    campaign("report.md", seed=20)
    code, _, err = run_cli("tune", "d.toml", *F[:3], "80", "--also", "report.md", "--out", ".")
    assert code == 2
    one_line_error(err, "--out: report.md is the input --also")


@pytest.mark.parametrize("name", ["summary.md", "cases.parquet", "campaign.toml"])
def test_e02_e23_sweep_refuses_an_output_that_is_its_base_or_its_campaign(in_tmp, name):
    base_file(name)
    campaign("c.toml", base=name)
    before = (in_tmp / name).read_bytes()
    code, _, err = run_cli("sweep", "c.toml", "--out", ".", "--quiet")
    assert code == 2
    one_line_error(err, f"--out: {name} is the input CAMPAIGN's base ({name})")
    assert (in_tmp / name).read_bytes() == before and sorted(os.listdir(in_tmp)) == sorted(["c.toml", name])
    os.remove(name)
    campaign("campaign.toml")  # the user's own campaign file named as the record
    code, _, err = run_cli("sweep", "campaign.toml", "--out", ".", "--quiet")
    assert code == 2
    one_line_error(err, "--out: campaign.toml is the input CAMPAIGN (campaign.toml)")


def test_e02_sweep_refuses_an_output_that_is_a_reference_csv(in_tmp):
    (in_tmp / "summary.md").write_text("t,yaw,pitch\n0,0.1,0.1\n10,0.2,0.2\n")
    with open("c.toml", "w") as f:
        f.write(TC.format(base="trms-rotor", seed=7) + 'reference.yaw.waveform = "csv"\n'
                'reference.yaw.file = "summary.md"\n')  # fmt: skip
    code, _, err = run_cli("sweep", "c.toml", "--out", ".", "--quiet")
    assert code == 2
    one_line_error(err, "--out: summary.md is the input reference.yaw.file")


# ---- E03: a tuning resumed on an edited base scenario is another tuning ----
def test_e03_tune_refuses_to_resume_on_an_edited_base(in_tmp):
    base_file("base.toml")
    campaign("c.toml", base="base.toml")
    assert run_cli("tune", "c.toml", *F, "--out", "o")[0] == 0
    record = json.loads((in_tmp / "o" / "tune.json").read_text())
    assert record["base_scenario"]["reference"]["yaw"]["setpoint"] == 0.4 and "code" in record["versions"]
    text = (in_tmp / "base.toml").read_text().replace("[reference.yaw]\n", "[reference.yaw]\nsetpoint = 3.0\n", 1)
    (in_tmp / "base.toml").write_text(text)
    for f in ("report.md", "tuned.toml"):
        os.remove(in_tmp / "o" / f)
    code, _, err = run_cli("tune", "c.toml", *F, "--out", "o")
    assert code == 2
    one_line_error(err, "--out: o holds another tuning (base_scenario differ")


# ---- E04, E05: pooled campaigns that share draws ----
def test_e04_e05_pooled_draws_that_are_held_out_draws_or_twins_are_refused(in_tmp):
    campaign("c.toml")
    campaign("b.toml", seed=8)
    code, _, err = run_cli("tune", "c.toml", *F[:2], "--budget", "80", "--quiet", "--also", "b.toml", "--out", "o")
    assert code == 2
    one_line_error(err, "--also: the held-out draws (seeds 8, 9) would include training draws (seeds 7, 8)")
    code, _, err = run_cli("tune", "c.toml", *F[:2], "--budget", "80", "--quiet", "--also", "c.toml", "--out", "o")
    assert code == 2
    one_line_error(err, "--also: campaign c is campaign c again: its runs would be pooled twice")
    assert not os.path.exists("o")


# ---- E15, E16: a file system that refuses writes ----
def test_e15_a_finished_campaign_resumed_read_only_is_exit_4_in_one_line(tmp_path):
    with tmpfs(tmp_path / "disk", "64m") as disk:  # (worst.rrd of four runs takes a few MB)
        c = campaign(disk / "c.toml")
        assert run_cli("sweep", c, "--out", disk / "o", "--quiet")[0] == 0
        subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
        code, _, err = run_cli("sweep", c, "--out", disk / "o", "--quiet")
        assert code == 4
        one_line_error(err, "Read-only file system")


def test_e16_a_full_disk_at_the_evaluations_is_exit_4_and_keeps_them(in_tmp):
    campaign("c.toml")
    os.makedirs("o")
    with open("o/evaluations.jsonl", "w") as f:  # records of candidates this tuning never makes (lam > 5)
        for k in range(80):
            f.write(json.dumps({"values": {"controller.yaw.lam": 100.0 + k}, "success": 0.0, "cost": 1.0,
                                "objective": 1.0}) + "\n")  # fmt: skip
    seeded = os.path.getsize("o/evaluations.jsonl")
    assert 6000 < seeded < 7400

    def limit():  # a file-size limit: a write past it fails with EFBIG, as on a full disk
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (7500, 7500))

    r = subprocess.run([sys.executable, "-m", "smpid_mujoco", "tune", "c.toml", *F, "--out", "o"], cwd=in_tmp,
                       capture_output=True, text=True, timeout=300, preexec_fn=limit)  # fmt: skip
    assert r.returncode == 4, r.stderr
    one_line_error(r.stderr, "--out: cannot write o/evaluations.jsonl: File too large; the evaluations before are kept")
    assert sorted(os.listdir(in_tmp / "o")) == ["evaluations.jsonl", "tune.json"]
    assert os.path.getsize("o/evaluations.jsonl") <= 7500


# ---- E17, E19, E20, E26: arguments refused up front, in one line ----
@pytest.mark.parametrize(
    "args, says",
    [
        (("--seed", "-1"), "--seed: must be a whole number >= 0; got -1"),
        (("--held-out-seed", "-1"), "--held-out-seed: must be a whole number >= 0; got -1"),
        (("--out", "/proc/o"), "--out: cannot make /proc/o"),
        (("--also", "nope.toml"), "--also: no such file: nope.toml"),
    ],
)
def test_e17_e19_e26_bad_arguments_are_refused_before_anything_runs(in_tmp, args, says):
    campaign("c.toml")
    code, _, err = run_cli("tune", "c.toml", *F, *(("--out", "o") if "--out" not in args else ()), *args)
    assert code == 2
    one_line_error(err, says)
    assert not os.path.exists("o")


def test_e19_an_evaluations_file_that_is_a_directory_is_refused(in_tmp):
    campaign("c.toml")
    os.makedirs("o/evaluations.jsonl")
    code, _, err = run_cli("tune", "c.toml", *F, "--out", "o")
    assert code == 2
    one_line_error(err, "--out: o/evaluations.jsonl is not a regular file")


def test_e26_a_field_missing_from_an_also_campaign_names_it(in_tmp):
    campaign("c.toml")
    with open("b.toml", "w") as f:  # the rotondo2013 model: its parameter set has no Mg
        f.write('base = "trms-rotor-models"\ncases = 4\nseed = 20\n[set]\nrun.duration = 2.0\n'
                'plant.kind = "analytic"\nplant.model = "rotondo2013"\n')  # fmt: skip
    code, _, err = run_cli("tune", "c.toml", "--fields", "params.Mg=0.2:0.4", "--budget", "80", "--also", "b.toml",
                           "--out", "o", "--quiet")  # fmt: skip
    assert code == 2
    one_line_error(err, "--also b.toml: params.Mg: the campaign's scenario has no such field")
    assert not os.path.exists("o")
    code, _, err = run_cli("tune", "c.toml", "--fields", "controller.yaw.nope=1:2", "--budget", "80", "--out", "p")
    assert code == 2
    one_line_error(err, "--fields: controller.yaw.nope: the campaign's scenario has no such field")
    os.makedirs("q")
    with open("q/tune.json", "w") as f:
        f.write('{"torn')
    code, _, err = run_cli("tune", "c.toml", *F, "--out", "q")
    assert code == 2
    one_line_error(err, "--out: q/tune.json cannot be read as a tuning's record")


@pytest.mark.parametrize(
    "call, says",
    [
        (lambda: sm.sweep("robustness", "out", workers="2"), "--workers: must be a whole number >= 1 or None"),
        (lambda: sm.sweep("robustness", 5), "--out: must be a directory path; got int"),
        (lambda: sm.sweep("robustness", "out", engine_name=3), "engine_name: must be text or None"),
    ],
)
def test_e20_sweep_s_python_arguments_are_input_errors(in_tmp, call, says):
    with pytest.raises(InputError, match=says):
        call()
    assert not os.path.exists("out")


# ---- E18: an evaluations file with lines that are not records ----
def test_e18_lines_that_are_not_evaluations_are_left_out_on_resume(in_tmp):
    campaign("c.toml")
    assert run_cli("tune", "c.toml", *F, "--out", "o")[0] == 0
    log = in_tmp / "o" / "evaluations.jsonl"
    whole = log.read_text()
    first = json.loads(whole.splitlines()[0])
    with open(log, "ab") as f:
        f.write(b'{}\n[1, 2]\n{"values": 3}\n{"values": {"controller.yaw.lam": 1.0}}\n\x00\xff garbage\n')
    code, out, err = run_cli("tune", "c.toml", *F[:-1], "--out", "o")
    assert code == 0, err
    again = json.loads((in_tmp / "o" / "tune.json").read_text())
    assert again["budget"] == 40 and first["values"]["controller.yaw.lam"] > 0


# ---- E21: bounds, rule-breaking candidates and integer fields ----
def test_e21_a_bound_outside_the_field_s_range_is_refused_before_anything_runs(in_tmp):
    campaign("c.toml")
    code, _, err = run_cli("tune", "c.toml", "--fields", "controller.yaw.lam=-5:5", "--budget", "40", "--out", "o")
    assert code == 2
    one_line_error(err, "--fields: controller.yaw.lam=-5:5: the bound -5 is outside the field's range: "
                        "controller.yaw.lam: must be > 0 and <= 10000 1/s")  # fmt: skip
    assert not os.path.exists("o")


def test_e21_candidates_that_break_a_rule_fail_and_integer_fields_are_tuned_as_integers(in_tmp):
    campaign("c.toml")
    # I1 below I2 + m d^2 is no rigid body: those candidates' runs are refused, counted as failed
    code, _, err = run_cli("tune", "c.toml", "--fields", "params.I1=0.001:0.5", "--budget", "40", "--out", "o",
                           "--quiet")  # fmt: skip
    assert code == 0, err
    rows = [json.loads(x) for x in (in_tmp / "o" / "evaluations.jsonl").read_text().splitlines()]
    broken = [r for r in rows if r["values"]["params.I1"] < 0.0211642]
    assert broken and all(r["success"] == 0.0 for r in broken)
    code, _, err = run_cli("tune", "c.toml", "--fields", "sensors.delay=0:3,plant.dac_bits=8:16", "--budget", "120",
                           "--out", "i", "--quiet")  # fmt: skip
    assert code == 0, err
    rows = [json.loads(x) for x in (in_tmp / "i" / "evaluations.jsonl").read_text().splitlines()]
    delays = {r["values"]["sensors.delay"] for r in rows}
    assert all(isinstance(v, int) for r in rows for v in r["values"].values())
    assert delays <= {0, 1, 2, 3} and len(delays) > 1
    code, _, err = run_cli("tune", "c.toml", "--fields", "sensors.delay=0.5:3", "--budget", "40", "--out", "j")
    assert code == 2
    one_line_error(err, "--fields: sensors.delay: a whole-number field; give whole bounds, got 0.5:3")


# ---- E22: a sweep whose engine never starts leaves nothing ----
def test_e22_a_dask_scheduler_that_is_not_there_leaves_no_campaign_behind(in_tmp, monkeypatch):
    from conftest import free_port

    from smpid_mujoco.campaign import engines

    monkeypatch.setattr(engines, "CONNECT_SECONDS", 2.0)  # a port nothing listens on: no answer, sooner
    campaign("c.toml")
    code, _, err = run_cli("sweep", "c.toml", "--out", "o", "--engine", "dask", "--address",
                           f"tcp://127.0.0.1:{free_port()}", "--quiet")  # fmt: skip
    assert code == 2
    one_line_error(err, "--address: no Dask scheduler answered")
    assert not os.path.exists("o")
    with open("c.toml", "w") as f:  # the corrected campaign: runs, not "another campaign"
        f.write("worst = 0\n" + TC.format(base="trms-rotor", seed=7))
    assert run_cli("sweep", "c.toml", "--out", "o", "--quiet")[0] == 0


def test_e23_editing_only_worst_resumes_the_campaign(in_tmp):
    campaign("c.toml")
    assert run_cli("sweep", "c.toml", "--out", "o", "--quiet")[0] == 0
    import pyarrow.parquet as pq

    table = pq.read_table(in_tmp / "o" / "cases.parquet")
    assert (in_tmp / "o" / "worst.rrd").exists()
    with open("c.toml", "w") as f:
        f.write("worst = 0\n" + TC.format(base="trms-rotor", seed=7))
    code, _, err = run_cli("sweep", "c.toml", "--out", "o", "--quiet")
    assert code == 0, err
    assert "worst = 0" in (in_tmp / "o" / "campaign.toml").read_text()
    assert pq.read_table(in_tmp / "o" / "cases.parquet").equals(table) and not (in_tmp / "o" / "worst.rrd").exists()


# ---- E06-E09: scenarios that said one thing and ran another ----
def test_e06_a_shown_scenario_edited_in_params_moves_plant_and_belief_together(in_tmp):
    from smpid_mujoco.scenarios import load

    code, out, _ = run_cli("scenarios", "--show", "trms-rotor")
    assert code == 0 and "\n# I1 = 0.068" in out  # the belief's I1 is what loading resolves: a comment
    (in_tmp / "shown.toml").write_text(out.replace("\nI1 = 0.068 ", "\nI1 = 0.1 ", 1))
    s = load("shown.toml")
    assert s.params.I1 == s.controller.model.params.I1 == 0.1
    apart = load("lab-rotor", [{"plant": {"model": "rotondo2013"}}])  # a belief held apart is printed
    from smpid_mujoco.scenarios import shown_toml

    (in_tmp / "apart.toml").write_text(shown_toml(apart))
    assert load("apart.toml") == apart and load("apart.toml").controller.model.name == "standard"


def test_e07_a_dead_zone_a_motor_never_leaves_is_refused(in_tmp):
    code, _, err = run_cli("simulate", "--plant", "analytic", "--actuation", "rotor", "--set",
                           "plant.motor_dead_zone=2.5", "--duration", "0.1")  # fmt: skip
    assert code == 2
    one_line_error(err, "plant.motor_dead_zone: = 2.5 V is not below the tail motor's limit 2.5 V (tail 2.5 V, main "
                        "2.5 V)")  # fmt: skip
    code, _, err = run_cli("simulate", "--plant", "analytic", "--actuation", "rotor", "--set",
                           "plant.motor_dead_zone=2.4", "--duration", "0.1")  # fmt: skip
    assert code in (0, 3), err


def test_e08_a_start_outside_the_pitch_stops_is_refused(in_tmp):
    code, _, err = run_cli("simulate", "--set", "params.pitch_range=[-0.2, 0.2]", "--duration", "0.1")
    assert code == 2
    one_line_error(err, "initial.pitch: = 0.5 rad is outside params.pitch_range = [-0.2, 0.2]")


@pytest.mark.parametrize("bits", [1, 2, 3, 8])
def test_e09_a_dac_of_n_bits_has_two_to_the_n_levels(bits):
    """Commands swept across twice the limit give exactly 2^bits voltages, -L to L - 2L/2^bits in equal
    steps (a bipolar two's-complement DAC): 1 bit is {-L, 0}."""
    import numpy as np

    from smpid_mujoco.control.conditions import MotorInputs

    m = MotorInputs(bits, 0.0, 2.5, 2.0)
    levels = sorted({m(u, u)[0] for u in np.linspace(-5.0, 5.0, 20001)})
    step = 5.0 / 2**bits
    assert len(levels) == 2**bits
    np.testing.assert_allclose(levels, -2.5 + step * np.arange(2**bits), rtol=0, atol=1e-12)
    if bits == 1:
        assert levels == [-2.5, 0.0]


# ---- E11-E14: crashes ----
def test_e11_an_identified_model_s_mujoco_run_records(in_tmp):
    """The identified models' MuJoCo forms have rotor joints the drawing has no angle for (drawn at 0)."""
    code, _, err = run_cli("simulate", "--scenario", "trms-rotor-models", "--plant", "mujoco", "--duration", "0.2",
                           "--rrd", "x.rrd")  # fmt: skip
    assert code == 0, err
    r = subprocess.run([os.path.join(os.path.dirname(sys.executable), "rerun"), "rrd", "verify", "x.rrd"],
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr


def test_e12_a_belief_whose_tail_has_no_lever_diverges_in_one_line(in_tmp):
    """Im1 = 3.4e-9 (allowed) makes the belief's rotor estimate blow up, the yaw acceleration swallowing the
    tail's share: the tail asked for nothing there, the run diverges and says when (exit 3), no traceback."""
    code, _, err = run_cli("simulate", "--plant", "analytic", "--model", "tastemirov2017", "--actuation", "rotor",
                           "--set", "controller.cross_reaction_feedforward=true", "--set",
                           "controller.model.params.Im1=3.4e-9", "--duration", "0.5")  # fmt: skip
    assert code == 3
    one_line_error(err, "run diverged at t = ")


def test_e13_a_measured_log_that_never_changes_is_refused_up_front(in_tmp):
    import numpy as np

    t = np.arange(0.0, 2.0001, 0.01)
    u = np.column_stack([t, np.full_like(t, 1.0), np.full_like(t, -1.0)])
    np.savetxt("u.csv", u, delimiter=",", header="t,u_main,u_tail", comments="")
    np.savetxt("y.csv", np.column_stack([t, np.sin(t), np.full_like(t, -0.3)]), delimiter=",",
               header="t,yaw,pitch", comments="")  # fmt: skip
    code, _, err = run_cli("fit", "--inputs", "u.csv", "--measured", "y.csv", "--params", "I1,I2", "--out", "f.toml",
                           "--quiet")  # fmt: skip
    assert code == 2
    one_line_error(err, "--measured: y.csv: pitch is the same value in every sample")
    assert not os.path.exists("f.toml")


def test_e14_a_truncated_numba_cache_entry_is_compiled_again_and_rewritten(tmp_path):
    pytest.importorskip("numba")
    probe = ("from smpid_mujoco.kernels import jit, bounds\nf = jit(bounds.within)\n"
             "print(f(1.0, 1.0, 0.1, 0.2, 0.3, 0.4), sum(f.stats.cache_hits.values()))")  # fmt: skip
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run() -> str:
        r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
        return r.stdout.split()

    assert run() == ["True", "0"]  # compiled, cached
    entries = list((tmp_path / "cache").rglob("*.nbc"))
    assert entries
    for e in entries:
        e.write_bytes(e.read_bytes()[:100])  # a write cut short
    assert run() == ["True", "0"]  # the entry did not load: compiled again
    assert all(e.stat().st_size > 100 for e in entries)  # and rewritten
    assert run() == ["True", "1"]  # now a cache hit


# ---- E27, E28: settings accepted and ignored, files taken that are not the command's ----
@pytest.mark.parametrize("setting", ["controller.model.params.I1=0.1", "controller.model.name=rotondo2013"])
def test_e27_a_belief_on_the_second_order_plant_is_refused(in_tmp, setting):
    code, _, err = run_cli("simulate", "--plant", "second-order", "--set", setting, "--duration", "0.1")
    assert code == 2
    one_line_error(err, "controller.model: the second-order plant takes the controller's accelerations")


def test_e27_compile_model_refuses_options_an_identified_model_ignores():
    from smpid_mujoco.trms import MODELS

    with pytest.raises(InputError, match="compile_model: the rotondo2013 model's MuJoCo form takes timestep only"):
        sm.compile_model(MODELS["rotondo2013"].params_class(), friction="none")


def test_e28_fit_keeps_an_unrelated_figure_and_refuses_to_validate_on_its_own_data(in_tmp):
    from PIL import Image

    Image.new("RGB", (4, 4)).save("u.png")
    before = (in_tmp / "u.png").read_bytes()
    code, _, err = run_cli("excite", "--out", "x.csv", "--duration", "4", "--hold", "0.2")
    assert code == 0, err
    code, _, err = run_cli("simulate", "--scenario", "paper-rotor", "--plant", "analytic", "--inputs", "x.csv",
                           "--csv", "y.csv")  # fmt: skip
    assert code in (0, 3), err
    args = ("fit", "--inputs", "x.csv", "--measured", "y.csv", "--params", "I1", "--out", "f.toml", "--quiet")
    code, _, err = run_cli(*args, "--report", "u.md")
    assert code == 2
    one_line_error(err, "--report: its figure u.png exists and is not one of fit's figures")
    assert (in_tmp / "u.png").read_bytes() == before
    code, _, err = run_cli(*args, "--validate", "x.csv", "./y.csv")
    assert code == 2
    one_line_error(err, "--validate: x.csv ./y.csv is one of the fitted experiments")


# ---- long commands: progress per run (a task of lanes), not per shard ----
def test_the_batch_engine_s_bar_moves_per_task_of_lanes_not_per_shard(in_tmp):
    from smpid_mujoco.campaign import engines
    from smpid_mujoco.campaign.spec import load_campaign

    c = load_campaign(campaign("c.toml"))
    c = type(c)(**{**c.__getstate__(), "cases": 40, "shard_size": 40})
    steps: list[int] = []
    shards = list(engines.batch(c, [0], steps.append, workers=1))
    assert [j for j, _ in shards] == [0] and len(shards[0][1]) == 40
    assert sum(steps) == 40 and max(steps) <= engines.TASK_LANES < 40  # the bar moved before the shard was done


def test_excite_reports_each_trial_run():
    from smpid_mujoco.fit.excite import TRIALS, design
    from smpid_mujoco.scenarios import load

    seconds: list[float] = []
    design(load("paper-rotor", [{"plant": {"kind": "analytic"}}]), 4.0, hold=0.2, progress=seconds.append)
    assert 1 <= len(seconds) <= TRIALS and set(seconds) == {4.0}
