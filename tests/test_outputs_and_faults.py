"""Outputs and faults: checked before the run, written in one step, nothing lost or half-written.

Reproducers of the fault probe: outputs that name inputs or each other, long names,
devices and FIFOs, a write that fails (a full device, a file-size limit), two runs
at once on the same files, Ctrl-C, SIGTERM and SIGHUP in the middle of a run, a
MuJoCo run that meets a huge value, a diverged plant in ``compare``, strict JSON.
"""

import json
import os
import resource
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
from conftest import INTERRUPTIBLE, children, one_line_error, run_cli, tmpfs, wait_until

from smpid_mujoco.trajectory import Trajectory

RERUN = os.path.join(os.path.dirname(sys.executable), "rerun")
ENV = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def cli(*args, cwd, **kw):
    return subprocess.run(
        [sys.executable, "-m", "smpid_mujoco", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=ENV,
        **kw,
    )


def verify_rrd(path) -> None:
    r = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def strict_json(text: str):
    """RFC 8259: NaN and infinities are not JSON."""

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


# ---- outputs checked before the run ----
@pytest.mark.parametrize(
    "command, args, says",
    [
        ("simulate", ["--inputs", "in.csv", "--csv", "in.csv"], "--csv: names the input file of --inputs (in.csv)"),
        ("simulate", ["--scenario", "s.toml", "--out", "s.toml"], "--out: names the input file of --scenario"),
        ("simulate", ["--out", "x", "--csv", "x"], "--csv: names the same file as --out (x)"),
        ("simulate", ["--out", "x", "--rrd", "./x"], "--rrd: names the same file as --out (x)"),
        ("compare", ["--measured", "m.csv", "--report", "m.csv"], "--report: names the input file of --measured"),
        ("compare", ["--report", "x", "--rrd", "x"], "--rrd: names the same file as --report (x)"),
        ("simulate", ["--out", "no/such/dir/run.npz"], "--out: directory no/such/dir does not exist"),
        ("simulate", ["--out", "."], "--out: . is a directory"),
        ("simulate", ["--csv", "/proc/run.csv"], "--csv: cannot write in /proc"),
        ("simulate", ["--out", "n" * 256], "--out: the file name is 256 bytes long; . allows at most 255"),
        ("simulate", ["--out", ""], "--out: the file name is empty"),
    ],
)
def test_outputs_are_checked_before_the_run_and_nothing_is_written(in_tmp, command, args, says):
    (in_tmp / "in.csv").write_text("t,u_main,u_tail\n0,0,0\n")
    (in_tmp / "m.csv").write_text("t,yaw,pitch\n0,0,0\n")
    (in_tmp / "s.toml").write_text("[run]\nduration = 0.1\n")
    before = {p.name: p.read_bytes() for p in in_tmp.iterdir()}
    code, out, err = run_cli(command, *args)
    assert code == 2 and out == ""
    one_line_error(err, says)
    assert {p.name: p.read_bytes() for p in in_tmp.iterdir()} == before  # nothing written, no temporary left


def test_a_255_byte_name_works(in_tmp):
    name = "n" * 251 + ".npz"
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.01", "--out", name)
    assert code == 0, err
    assert os.listdir(in_tmp) == [name] and len(Trajectory.load_npz(name)) == 10


def test_an_existing_file_keeps_its_permissions(in_tmp):
    (in_tmp / "run.csv").write_text("old")
    os.chmod("run.csv", 0o640)
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.01", "--csv", "run.csv")
    assert code == 0, err
    assert os.stat("run.csv").st_mode & 0o777 == 0o640 and (in_tmp / "run.csv").read_text().startswith("t,yaw")


def test_a_link_to_a_file_keeps_the_link_and_replaces_the_file(in_tmp):
    os.mkdir("real")
    (in_tmp / "real" / "run.csv").write_text("old")
    os.symlink("real/run.csv", "link.csv")
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.01", "--csv", "link.csv")
    assert code == 0, err
    assert os.path.islink("link.csv") and (in_tmp / "real" / "run.csv").read_text().startswith("t,yaw")
    assert sorted(os.listdir(in_tmp)) == ["link.csv", "real"] and os.listdir("real") == ["run.csv"]


# ---- non-regular targets are written through ----
def test_dev_null_is_written_through_and_stays_a_device(in_tmp):
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.01", "--out", "/dev/null")
    assert code == 0, err
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null") and os.listdir(in_tmp) == []


def test_a_fifo_receives_the_csv_and_stays_a_fifo(in_tmp):
    os.mkfifo("pipe.csv")
    received = []
    reader = threading.Thread(target=lambda: received.append(open("pipe.csv", "rb").read()), daemon=True)
    reader.start()
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.01", "--csv", "pipe.csv")
    reader.join(timeout=60)
    assert code == 0, err
    lines = received[0].decode().splitlines()
    assert lines[0].startswith("t,yaw,pitch") and len(lines) == 11
    import stat

    assert stat.S_ISFIFO(os.stat("pipe.csv").st_mode) and os.listdir(in_tmp) == ["pipe.csv"]


# ---- a write that fails: non-zero exit, the old file stays ----
def test_a_full_device_is_exit_4_in_one_line(in_tmp):
    code, _, err = run_cli("simulate", "--plant", "second-order", "--duration", "0.5", "--csv", "/dev/full")
    assert code == 4
    one_line_error(err, "--csv: cannot write /dev/full: No space left on device")


def _file_size_limit(limit_bytes):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # the write then fails with EFBIG, as on a full disk
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return apply


@pytest.mark.parametrize("option, name", [("--out", "run.npz"), ("--rrd", "run.rrd"), ("--csv", "run.csv")])
def test_a_write_that_fails_midway_leaves_the_old_file_and_no_temporary(in_tmp, option, name):
    (in_tmp / name).write_bytes(b"the earlier result")
    r = cli("simulate", "--duration", "1", option, name, cwd=in_tmp, preexec_fn=_file_size_limit(50_000))
    assert r.returncode == 4, r.stderr
    one_line_error(r.stderr, f"{option}: cannot write {name}: File too large")
    assert (in_tmp / name).read_bytes() == b"the earlier result"
    assert os.listdir(in_tmp) == [name]


@pytest.fixture
def tiny_disk(tmp_path):
    """A 256 KiB tmpfs mounted for the test (conftest.tmpfs): a real full disk."""
    with tmpfs(tmp_path / "disk", "256k", "; the RLIMIT_FSIZE test stands in") as disk:
        yield disk


@pytest.mark.parametrize("option, name", [("--out", "run.npz"), ("--rrd", "run.rrd")])
def test_a_full_disk_is_exit_4_and_the_old_file_stays(tiny_disk, option, name):
    (tiny_disk / name).write_bytes(b"the earlier result")
    code, _, err = run_cli("simulate", "--duration", "2", option, tiny_disk / name)
    assert code == 4
    one_line_error(err, "No space left on device")
    assert (tiny_disk / name).read_bytes() == b"the earlier result"
    assert os.listdir(tiny_disk) == [name]


# ---- two runs at once on the same files ----
def test_two_identical_runs_at_once_both_leave_valid_files(in_tmp):
    args = [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", "1", "--out", "run.npz", "--rrd", "run.rrd"]
    procs = [
        subprocess.Popen(args, cwd=in_tmp, env=ENV, stderr=subprocess.PIPE, text=True, **INTERRUPTIBLE)
        for _ in range(2)
    ]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
        p.stderr.close()
    assert sorted(os.listdir(in_tmp)) == ["run.npz", "run.rrd"]
    assert len(Trajectory.load_npz(in_tmp / "run.npz")) == 1000
    verify_rrd(in_tmp / "run.rrd")


# ---- signals: every temporary removed, the old file untouched ----
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_mid_run_removes_every_temporary_and_keeps_the_old_file(in_tmp, sig):
    (in_tmp / "run.rrd").write_bytes(b"the earlier recording")
    args = [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", "600", "--rrd", "run.rrd"]
    proc = subprocess.Popen(args, cwd=in_tmp, env=ENV, stderr=subprocess.PIPE, text=True, **INTERRUPTIBLE)
    # the temporary is reserved before the run starts: once it exists, the run is under way
    for _ in range(30_000):  # bounded: at most about 5 minutes of 10 ms waits on the process
        if any(n.endswith(".part") for n in os.listdir(in_tmp)):
            break
        try:
            proc.wait(timeout=0.01)
            raise AssertionError(f"exited before running: {proc.stderr.read()}")
        except subprocess.TimeoutExpired:
            pass
    else:
        proc.kill()
        raise AssertionError("the run never reserved its output")
    proc.send_signal(sig)
    code = proc.wait(timeout=120)
    err = proc.stderr.read()
    proc.stderr.close()
    assert code == 128 + sig and "Traceback" not in err, err
    assert "no output was replaced" in err
    assert os.listdir(in_tmp) == ["run.rrd"] and (in_tmp / "run.rrd").read_bytes() == b"the earlier recording"


# ---- the MuJoCo plant never hides a numerical failure ----
def test_mujoco_failure_is_exit_3_with_its_message_and_the_rows_applied(in_tmp):
    (in_tmp / "in.csv").write_text("t,u_main,u_tail\n0,0.01,0\n0.1,1e300,0\n")
    r = cli("simulate", "--inputs", "in.csv", "--out", "run.npz", cwd=in_tmp)  # the file's 0.2 s
    assert r.returncode == 3, r.stderr
    one_line_error(r.stderr, "the plant failed at t = 0.1 s: MuJoCo: Nan, Inf or huge value in CTRL")
    assert "kept 100 steps in run.npz" in r.stderr
    tr = Trajectory.load_npz(in_tmp / "run.npz")
    assert len(tr) == 100 and np.all(tr["u_main"] == 0.01)  # every kept row's input was applied
    assert tr.diverged["time"] == pytest.approx(0.1) and "mjWARN" in tr.diverged["reason"]
    assert sorted(os.listdir(in_tmp)) == ["in.csv", "run.npz"]  # no MUJOCO_LOG.TXT


def test_strict_json_when_a_metric_overflows(in_tmp):
    # u = 1e200 rad/s^2 is kept for one row (the state leaves its bounds after it): RMS u overflows
    (in_tmp / "in.csv").write_text("t,u_main,u_tail\n0,1e200,0\n")
    code, out, err = run_cli("simulate", "--plant", "second-order", "--inputs", "in.csv", "--duration", "0.1", "--json")
    assert code == 3 and "Traceback" not in err and "Warning" not in err
    report = strict_json(out)
    assert report["steps"] == 1 and report["diverged"]["reason"].startswith("|pitch| = 4.99833e+193 exceeds")
    # open loop no reference applies: no tracking metrics, the kept row's angles (strict JSON numbers)
    assert report["metrics"] is None and report["excursions"]["pitch"] == {"start": 0.5, "end": 0.5, "min": 0.5,
                                                                           "max": 0.5}  # fmt: skip


# ---- compare: a diverged plant is reported, not an IndexError ----
def test_compare_reports_a_diverged_plant_and_exits_3(in_tmp):
    code, out, err = run_cli("compare", "--scenario", "paper-rotor", "--plants", "analytic,rigid", "--profiles", "none")
    assert code == 3
    assert "closed-loop:paper-rotor, plant analytic: run diverged at t = 2.331 s" in err and "Traceback" not in err
    assert "closed-loop:paper-rotor" in out


def test_compare_refuses_a_start_outside_the_bounds_and_a_trace_of_no_rows_has_no_figures(in_tmp):
    code, out, err = run_cli(
        "compare", "--set", "initial.pitch=7", "--profiles", "none", "--plants", "analytic,rigid", "--json"
    )
    assert code == 2 and out == ""
    one_line_error(err, "initial.pitch: = 7 rad is outside params.pitch_range = [-1, 1]")
    from smpid_mujoco.compare import Trace, deviation

    empty = Trace("failed at reset", np.zeros(0), np.zeros(0), np.zeros(0), {})
    full = Trace("ran", np.linspace(0, 1, 11), np.zeros(11), np.zeros(11), {})
    assert all(v is None for d in deviation(empty, full, 1e-3).values() for v in d.values())


# ---- live sinks: refused before the run ----
def test_serve_on_a_busy_port_is_refused_before_running(in_tmp):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        code, _, err = run_cli("simulate", "--serve", port, "--bind", "127.0.0.1", "--out", "run.npz")
    assert code == 2
    one_line_error(err, f"--serve: cannot listen on 127.0.0.1:{port}")
    assert os.listdir(in_tmp) == []


@pytest.mark.parametrize(
    "url, says",
    [
        ("rerun+http://127.0.0.1:99999/proxy", "is not a valid URL"),
        ("rerun+http://127.0.0.1:abc/proxy", "is not a valid URL"),
        ("http://127.0.0.1:9876/proxy", "expected a URL like rerun+http://"),
        ("", "expected a URL like rerun+http://"),
    ],
)
def test_connect_with_a_bad_url_is_refused_before_running(in_tmp, url, says):
    code, _, err = run_cli("simulate", "--connect", url, "--out", "run.npz")
    assert code == 2
    one_line_error(err, says)
    assert os.listdir(in_tmp) == []


def test_serve_port_out_of_range(in_tmp):
    code, _, err = run_cli("simulate", "--serve", "70000")
    assert code == 2
    one_line_error(err, "--serve: port must be 1-65535, got 70000")


# ---- the recording process (smpid_mujoco.recorder_process): its death and its parent's ----
def _recording_processes(pid: int) -> list[int]:
    """The children of ``pid`` that hold the recording's temporary open (not a short-lived helper process)."""
    found = []
    for kid in children(pid):
        try:
            links = [os.readlink(f"/proc/{kid}/fd/{fd}") for fd in os.listdir(f"/proc/{kid}/fd")]
        except OSError:  # gone meanwhile
            continue
        if any(link.endswith(".part") for link in links):
            found.append(kid)
    return found


def _long_run_with_its_recording_process(in_tmp):
    """A 600 s run writing run.rrd over an earlier file, once its recording process exists: (proc, child)."""
    (in_tmp / "run.rrd").write_bytes(b"the earlier recording")
    args = [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", "600", "--rrd", "run.rrd"]
    proc = subprocess.Popen(args, cwd=in_tmp, env=ENV, stderr=subprocess.PIPE, text=True, **INTERRUPTIBLE)
    kids = wait_until(proc, lambda: _recording_processes(proc.pid), "a recording process was started")
    return proc, kids[0]


def test_a_recording_process_killed_mid_run_is_exit_4_and_the_old_file_stays(in_tmp):
    proc, child = _long_run_with_its_recording_process(in_tmp)
    os.kill(child, signal.SIGKILL)
    code = proc.wait(timeout=120)
    err = proc.stderr.read()
    proc.stderr.close()
    assert code == 4, err
    one_line_error(err, "--rrd: the recording process ended early (killed by SIGKILL); no recording was written")
    assert os.listdir(in_tmp) == ["run.rrd"] and (in_tmp / "run.rrd").read_bytes() == b"the earlier recording"


def test_a_recording_process_ends_by_itself_when_its_parent_is_killed(in_tmp):
    import select

    proc, child = _long_run_with_its_recording_process(in_tmp)
    try:
        watch = os.pidfd_open(child)  # readable once the process has ended; nothing to reap
    except ProcessLookupError:
        raise AssertionError("the recording process ended before its parent was killed") from None
    try:
        proc.kill()
        proc.wait(timeout=120)
        proc.stderr.close()
        ended, _, _ = select.select([watch], [], [], 120)
        assert ended, "the recording process outlived its parent"
    finally:
        os.close(watch)


# ---- no output names an input; inputs that have no end (the probe's defects) ----
def _files_for_probe(tmp_path):
    (tmp_path / "s.toml").write_text('[plant]\nkind = "analytic"\nactuation = "rotor"\n[run]\nduration = 0.2\n')
    (tmp_path / "b.toml").write_text("I1 = [0.03, 0.1]\n")
    (tmp_path / "u.csv").write_text("t,u_main,u_tail\n0,0.5,0.1\n0.2,0.5,0.1\n")
    (tmp_path / "y.csv").write_text("t,yaw,pitch\n0,0,0\n0.1,0,0\n0.2,0,0\n")
    return {name: (tmp_path / name).read_bytes() for name in ("s.toml", "b.toml", "u.csv", "y.csv")}


@pytest.mark.parametrize(
    "args, option, named",
    [
        (["excite", "--scenario", "s.toml", "--duration", "2", "--out", "s.toml"], "--out", "--scenario"),
        (["fit", "--inputs", "u.csv", "--measured", "y.csv", "--params", "I1", "--bounds", "b.toml",
          "--out", "b.toml"], "--out", "--bounds"),
        (["fit", "--inputs", "u.csv", "--measured", "y.csv", "--params", "I1", "--scenario", "s.toml",
          "--out", "s.toml"], "--out", "--scenario"),
        (["fit", "--inputs", "u.csv", "--measured", "y.csv", "--params", "I1", "--out", "f.toml",
          "--report", "y.csv"], "--report", "--measured"),
    ],
)  # fmt: skip
def test_no_output_may_name_an_input_and_every_input_is_left_as_it_was(tmp_path, monkeypatch, args, option, named):
    monkeypatch.chdir(tmp_path)
    before = _files_for_probe(tmp_path)
    code, out, err = run_cli(*args)
    assert code == 2, err
    one_line_error(err, f"{option}: names the input file of {named}")
    assert {name: (tmp_path / name).read_bytes() for name in before} == before


def test_simulate_may_not_overwrite_the_scenarios_reference_csv_which_is_read_beside_the_scenario(
    tmp_path, monkeypatch
):
    """A scenario's reference.*.file is read relative to the scenario file (not the working directory),
    and no output may name it."""
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "ref.csv").write_text("t,yaw,pitch\n0,0.1,0.2\n0.1,0.3,0.2\n")
    (folder / "s.toml").write_text(
        '[plant]\nkind = "analytic"\n[run]\nduration = 0.2\n[reference.yaw]\nwaveform = "csv"\nfile = "ref.csv"\n'
    )
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    code, out, err = run_cli("simulate", "--scenario", "study/s.toml", "--csv", "study/ref.csv")
    assert code == 2
    one_line_error(err, "--csv: names the input file of reference.yaw.file")
    code, out, err = run_cli("simulate", "--scenario", "study/s.toml", "--out", "run.npz")
    assert code == 0, err
    with np.load(tmp_path / "run.npz") as run:
        assert run["yaw_ref"][0] == 0.1 and run["yaw_ref"][-1] == 0.3  # the file beside the scenario


@pytest.mark.parametrize("option", ["--inputs", "--measured"])
def test_a_device_with_no_end_is_refused_not_read_into_memory(tmp_path, monkeypatch, option):
    monkeypatch.chdir(tmp_path)
    _files_for_probe(tmp_path)
    files = {"--inputs": "u.csv", "--measured": "y.csv", option: "/dev/zero"}
    code, out, err = run_cli("fit", "--inputs", files["--inputs"], "--measured", files["--measured"],
                             "--params", "I1", "--out", "f.toml")  # fmt: skip
    assert code == 2
    one_line_error(err, f"{option}: /dev/zero is not a regular file")
    code, out, err = run_cli("simulate", "--scenario", "s.toml", "--set", 'reference.pitch.waveform="csv"',
                             "--set", 'reference.pitch.file="/dev/zero"')  # fmt: skip
    assert code == 2
    one_line_error(err, "reference.pitch.file: /dev/zero is not a regular file")


@pytest.mark.parametrize("plant", ["mujoco", "analytic"])
def test_a_controller_whose_state_leaves_the_numbers_is_a_diverged_run(tmp_path, plant):
    """A sigma-modification leak whose explicit Euler step is unstable (dt gamma_d sigma = 1e4 > 2) drives
    kd to infinity while the saturated motors keep the beam in bounds: a failure (exit 3) at the first
    sample whose output is not finite, every kept row finite."""
    code, out, err = run_cli(
        "simulate", "--scenario", "trms-rotor", "--plant", plant, "--duration", "1", "--out", tmp_path / "r.npz",
        "--set", "controller.yaw.sigma=1e6", "--set", "controller.yaw.gamma_d=10",
        "--set", "controller.yaw.projection=false", "--set", "controller.yaw.conditional_integration=false",
    )  # fmt: skip
    assert code == 3
    assert "the controller's output is not finite at t = " in err and "Traceback" not in err
    with np.load(tmp_path / "r.npz") as run:
        assert 10 < len(run["t"]) < 1000
        assert np.isfinite(run["v_yaw"]).all() and np.isfinite(run["kd_yaw"]).all()


@pytest.mark.parametrize("field, value", [("yaw", 7.0), ("pitch_rate", -200.0)])
def test_an_initial_state_outside_the_runs_bounds_is_refused_before_the_run(tmp_path, field, value):
    code, out, err = run_cli("simulate", "--set", f"initial.{field}={value}", "--out", tmp_path / "r.npz")
    assert code == 2
    one_line_error(err, f"initial.{field}: = {value:g} is outside the run's bound run.max_abs_")
    assert not (tmp_path / "r.npz").exists()
