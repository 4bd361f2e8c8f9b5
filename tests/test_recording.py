"""Rerun recordings read back with rerun.chunk.RrdReader: complete, equal to the npz, with a layout."""

import os
import signal
import subprocess
import sys
import tomllib
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import INTERRUPTIBLE, free_port, wait_for_line
from rerun.chunk import RrdReader

from smpid_mujoco.params import TRMSParams
from smpid_mujoco.recording import THRUST_ARROW_SCALE
from smpid_mujoco.resources import model_file
from smpid_mujoco.scenarios import resolve
from smpid_mujoco.trajectory import Trajectory

P = TRMSParams()
RERUN = os.path.join(os.path.dirname(sys.executable), "rerun")
ENV = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "smpid_mujoco", *args], capture_output=True, text=True, timeout=180, env=ENV, **kw
    )


def read(path):
    """{entity: {"static": [record batches], "rows": [record batches]}} from an .rrd file."""
    out = defaultdict(lambda: {"static": [], "rows": []})
    for ch in RrdReader(str(path)).stream():
        out[ch.entity_path]["static" if ch.is_static else "rows"].append(ch.to_record_batch())
    return out


def column(batches, name):
    """A component's values over all chunks, ordered by the step index."""
    steps, values = [], []
    for b in batches:
        if name not in b.schema.names:
            continue
        steps.append(b.column("step").to_numpy())
        values.extend(b.column(name).to_pylist())
    order = np.argsort(np.concatenate(steps), kind="stable")
    return np.concatenate(steps)[order], [values[i] for i in order]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    # 20 s: more rows than a run holds in memory (rows.SPILL_ROWS), so the recorder gets them in two blocks
    r = cli("simulate", "--duration", "20", "--rrd", str(d / "run.rrd"), "--out", str(d / "run.npz"))
    assert r.returncode == 0, r.stderr
    return d / "run.rrd", Trajectory.load_npz(d / "run.npz"), read(d / "run.rrd")


def test_every_scalar_trace_has_one_row_per_step_equal_to_the_npz(recorded):
    _, tr, ents = recorded
    expected = {  # entity -> the npz arrays it holds, one scalar each per row
        "yaw/angle": ["yaw", "yaw_ref"],
        "pitch/angle": ["pitch", "pitch_ref"],
        "yaw/rate": ["yaw_rate", "yaw_ref_rate"],
        "pitch/s": ["s_pitch"],
        "pitch/control/v": ["v_pitch"],
        "pitch/control/u_main": ["u_main"],
        "yaw/control/u_tail": ["u_tail"],
        "yaw/control/saturated": ["sat_tail"],
        "yaw/gains": ["kp_yaw", "kd_yaw", "ki_yaw"],
        "pitch/gains": ["kp_pitch", "kd_pitch", "ki_pitch"],
        "pitch/integral": ["E_pitch"],
        "yaw/lm": ["lm_yaw"],
        "pitch/plant": ["main_rotor"],
        "yaw/plant": ["tail_rotor", "cross_reaction"],
    }
    for path, names in expected.items():
        steps, got = column(ents[f"/{path}"]["rows"], "Scalars:scalars")
        assert np.array_equal(steps, np.arange(len(tr))), path
        assert np.array_equal(np.array(got).reshape(len(tr), len(names)), np.column_stack([tr[n] for n in names]))
        style = ents[f"/{path}"]["static"][0]
        assert len(style.column("SeriesLines:names").to_pylist()[0]) == len(names), path
    _, err = column(ents["/pitch/error"]["rows"], "Scalars:scalars")
    assert np.array_equal(np.array(err).ravel(), tr["pitch_ref"] - tr["pitch"])


def test_both_timelines_index_every_row(recorded):
    _, tr, ents = recorded
    batches = ents["/pitch/angle"]["rows"]
    steps = np.concatenate([b.column("step").to_numpy() for b in batches])
    t_ns = np.concatenate([b.column("sim_time").cast("int64").to_numpy() for b in batches])
    order = np.argsort(steps)
    assert np.array_equal(steps[order], np.arange(len(tr)))
    # Rerun keeps whole nanoseconds, truncating: 1.025 s is stored as 1 024 999 999 ns
    assert np.abs(t_ns[order] - tr["t"] * 1e9).max() <= 1.0


STRIDE = 10  # poses at 100 Hz, every 10th step of 1 ms (recording.POSE_RATE)


def test_bodies_move_with_their_pose_at_100_hz(recorded):
    _, tr, ents = recorded
    # Rerun stores quaternions as float32: compare to 1e-7 relative to their unit norm
    steps, q = column(ents["/trms/tower/yaw_link/beam"]["rows"], "Transform3D:quaternion")
    assert np.array_equal(steps, np.arange(0, len(tr), STRIDE))
    n = len(steps)
    half = tr["pitch"][::STRIDE] / 2  # a rotation by pitch about -y, in Rerun's xyzw order
    q = np.array(q).reshape(n, 4)
    assert np.allclose(q, np.column_stack([0 * half, -np.sin(half), 0 * half, np.cos(half)]), atol=2e-7)
    steps, q = column(ents["/trms/tower/yaw_link"]["rows"], "Transform3D:quaternion")
    q = np.array(q).reshape(n, 4)
    assert np.allclose(q[:, 2], np.sin(tr["yaw"][::STRIDE] / 2), atol=2e-7) and np.allclose(q[:, :2], 0.0)
    _, translation = column(ents["/trms/tower/yaw_link"]["rows"], "Transform3D:translation")
    assert np.allclose(np.array(translation).reshape(n, 3), [0.0, 0.0, 0.47])  # the body's offset


def test_every_geom_of_the_model_is_in_the_3d_view(recorded):
    _, _, ents = recorded
    m = mujoco.MjModel.from_xml_path(str(model_file()))
    names = [m.geom(g).name for g in range(m.ngeom)]
    logged = {path.rsplit("/", 1)[-1] for path, e in ents.items() if path.startswith("/trms") and e["static"]}
    assert set(names) <= logged


def test_thrust_arrows_follow_the_applied_inputs(recorded):
    _, tr, ents = recorded
    steps, vectors = column(ents["/trms/tower/yaw_link/beam/main_thrust"]["rows"], "Arrows3D:vectors")
    assert np.array_equal(steps, np.arange(0, len(tr), STRIDE))
    expected = tr["u_main"][::STRIDE] / P.l_m * THRUST_ARROW_SCALE
    assert np.allclose(np.array(vectors)[:, 0, 2], expected, rtol=1e-6)


def test_scenario_document_is_the_resolved_scenario(recorded):
    _, tr, ents = recorded
    text = ents["/scenario"]["static"][0].column("TextDocument:text").to_pylist()[0][0]
    toml = text.split("```toml\n", 1)[1].rsplit("```", 1)[0]
    assert resolve(tomllib.loads(toml)) == resolve(tr.meta["scenario"])


def test_blueprint_is_present_and_the_file_verifies(recorded):
    path, _, _ = recorded
    reader = RrdReader(str(path))
    stores = reader.blueprints()
    assert len(stores) == 1 and stores[0].application_id == "smpid-mujoco"
    # the time panel on the simulated seconds (the plots against t, not the step index)
    panels = [ch for ch in reader.stream(store=stores[0]) if ch.entity_path == "/time_panel"]
    assert panels and any("sim_time" in str(ch.to_record_batch()) for ch in panels)
    r = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_spawn_without_a_display_says_so_and_touches_nothing(tmp_path):
    out = tmp_path / "run.npz"
    out.write_bytes(b"an earlier result")
    r = cli("simulate", "--spawn", "--out", str(out), "--rrd", str(tmp_path / "run.rrd"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "--spawn: no display" in r.stderr and "--rrd FILE" in r.stderr
    assert out.read_bytes() == b"an earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


def test_connect_with_no_viewer_listening_is_refused_before_running(tmp_path):
    r = cli("simulate", "--connect", "rerun+http://127.0.0.1:1/proxy", "--out", str(tmp_path / "run.npz"))
    assert r.returncode == 2 and "no Rerun viewer listening at 127.0.0.1:1" in r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # the receiver is stopped by a signal
def test_connect_streams_every_row_to_a_running_viewer(tmp_path):
    port = free_port()
    saved = tmp_path / "received.rrd"
    receiver = subprocess.Popen(
        [RERUN, "--port", str(port), "--save", str(saved)],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=ENV,
        **INTERRUPTIBLE,
    )
    try:
        wait_for_line(receiver.stderr, "Listening for gRPC connections")
        r = cli("simulate", "--duration", "1", "--connect", f"rerun+http://127.0.0.1:{port}/proxy")
        assert r.returncode == 0, r.stderr
    finally:
        receiver.send_signal(signal.SIGINT)
        receiver.wait(timeout=60)
    rows = sum(b.num_rows for b in read(saved)["/pitch/angle"]["rows"])
    assert rows == 1000


def test_serve_streams_live_and_still_writes_the_file(tmp_path):
    port = free_port()
    rrd = tmp_path / "served.rrd"
    proc = subprocess.Popen(
        [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", "1", "--serve", str(port), "--rrd", str(rrd)],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=ENV,
        **INTERRUPTIBLE,
    )
    try:
        line = wait_for_line(proc.stderr, "serving the recording at")
        assert f"rerun+http://127.0.0.1:{port}/proxy" in line
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
    assert sum(b.num_rows for b in read(rrd)["/yaw/angle"]["rows"]) == 1000
    assert not (tmp_path / "served.rrd.part").exists()


def test_without_a_recording_rerun_is_never_imported():
    code = (
        "import sys; from smpid_mujoco.cli import main; main(['simulate', '--duration', '0.1']); "
        "assert 'rerun' not in sys.modules, 'rerun imported'"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_analytic_runs_show_the_same_machine_posed_from_yaw_and_pitch(tmp_path):
    r = cli(
        "simulate",
        "--plant",
        "analytic",
        "--duration",
        "0.5",
        "--rrd",
        str(tmp_path / "a.rrd"),
        "--out",
        str(tmp_path / "a.npz"),
    )
    assert r.returncode == 0, r.stderr
    tr, ents = Trajectory.load_npz(tmp_path / "a.npz"), read(tmp_path / "a.rrd")
    _, q = column(ents["/trms/tower/yaw_link/beam"]["rows"], "Transform3D:quaternion")
    pitch = tr["pitch"][::STRIDE]
    assert len(q) == len(pitch)
    assert np.allclose(np.array(q).reshape(len(pitch), 4)[:, 1], -np.sin(pitch / 2), atol=2e-7)


def test_every_run_is_a_recording_of_its_own_named_after_its_scenario(tmp_path):
    for name in ("a.rrd", "b.rrd"):
        r = cli("simulate", "--plant", "analytic", "--duration", "0.05", "--rrd", str(tmp_path / name))
        assert r.returncode == 0, r.stderr
    ids = [RrdReader(str(tmp_path / n)).recordings()[0].recording_id for n in ("a.rrd", "b.rrd")]
    assert ids[0] != ids[1]  # opened together they are two recordings, not one
    props = read(tmp_path / "a.rrd")
    names = [
        v
        for b in props["/__properties"]["static"] + props["/__properties"]["rows"]
        if "RecordingInfo:name" in b.schema.names
        for v in b.column("RecordingInfo:name").to_pylist()
    ]
    assert names == [["paper (analytic, torque)"]]
    run = [b for b in props["/__properties/run"]["static"] + props["/__properties/run"]["rows"]][0]
    assert run.column("scenario").to_pylist() == [["paper"]] and run.column("plant").to_pylist() == [["analytic"]]


def test_a_run_under_real_machine_conditions_shows_measured_beside_true_and_the_moments(tmp_path):
    r = cli(
        "simulate",
        "--plant",
        "analytic",
        "--duration",
        "1",
        "--rrd",
        str(tmp_path / "c.rrd"),
        "--out",
        str(tmp_path / "c.npz"),
        "--set",
        "sensors.noise_yaw=0.001",
        "--set",
        'sensors.rate="filtered"',
        "--set",
        "sensors.delay=2",
        "--set",
        "disturbance.pitch.step_value=0.02",
    )
    assert r.returncode == 0, r.stderr
    tr, ents = Trajectory.load_npz(tmp_path / "c.npz"), read(tmp_path / "c.rrd")
    for path, names in {
        "yaw/angle": ["yaw", "yaw_ref", "yaw_meas"],
        "yaw/rate": ["yaw_rate", "yaw_ref_rate", "yaw_rate_est"],
        "pitch/control/u_main": ["u_main", "u_main_cmd"],
        "pitch/disturbance": ["dist_pitch"],
        "yaw/disturbance": ["dist_yaw"],
    }.items():
        _, got = column(ents[f"/{path}"]["rows"], "Scalars:scalars")
        assert np.array_equal(np.array(got).reshape(len(tr), len(names)), np.column_stack([tr[n] for n in names]))
    r = cli("simulate", "--plant", "analytic", "--duration", "0.2", "--rrd", str(tmp_path / "i.rrd"))
    assert r.returncode == 0, r.stderr
    plain = read(tmp_path / "i.rrd")
    assert "/yaw/disturbance" not in plain  # the ideal loop's recording carries nothing of the conditions
    assert len(plain["/yaw/angle"]["static"][0].column("SeriesLines:names").to_pylist()[0]) == 2


@pytest.mark.parametrize("model", ["rotondo2013", "tastemirov2017"])
def test_an_identified_model_on_the_analytic_plant_is_drawn_with_its_own_lever_arms(tmp_path, model):
    from smpid_mujoco.recording import drawing_model
    from smpid_mujoco.scenarios import load
    from smpid_mujoco.trms import MODELS

    path = tmp_path / "m.rrd"
    r = cli("simulate", "--scenario", "trms-rotor-models", "--plant", "analytic", "--set", f'plant.model="{model}"',
            "--duration", "0.2", "--rrd", str(path))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "/trms/tower/yaw_link/beam" in read(path)
    params = load("trms-rotor-models", [{"plant": {"model": model}}]).params
    m = drawing_model(params)
    main, tail = (float(np.linalg.norm(m.site(s).pos)) for s in ("main_rotor", "tail_rotor"))
    assert (main, tail) == pytest.approx(MODELS[model].lever_arms(params), abs=1e-12)


def test_an_analytic_run_whose_inertias_no_rigid_body_has_is_still_drawn(tmp_path):
    # I1 = 0.0551, I2 = 0.0217: MuJoCo refuses the beam's inertia (A + B >= C) — the analytic model does not care,
    # and the drawing shows only the machine's geometry (a draw of the README's robustness campaign)
    from smpid_mujoco.errors import InputError
    from smpid_mujoco.model import compile_model
    from smpid_mujoco.params import TRMSParams

    with pytest.raises(InputError):
        compile_model(TRMSParams(I1=0.05511265051376143, I2=0.02169073782379438))
    inertias = ["--set", "params.I1=0.05511265051376143", "--set", "params.I2=0.02169073782379438"]
    r = cli("simulate", "--plant", "analytic", *inertias, "--duration", "0.2", "--rrd", str(tmp_path / "a.rrd"))
    assert r.returncode == 0, r.stderr
    assert "/trms/tower/yaw_link/beam" in read(tmp_path / "a.rrd")


def test_a_controllers_own_signals_are_traces_of_the_recording(tmp_path):
    """A user's controller (docs/examples/pd_gravity.py, by "module:Class") declares gravity_term: the
    recording draws it under controller/, one scalar per step, equal to the npz column."""
    import shutil

    shutil.copy(Path(__file__).resolve().parents[1] / "docs" / "examples" / "pd_gravity.py", tmp_path)
    r = cli("simulate", "--controller", "pd_gravity:PDGravity", "--plant", "analytic", "--duration", "0.5", "--rrd",
            str(tmp_path / "pd.rrd"), "--out", str(tmp_path / "pd.npz"), cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    tr, ents = Trajectory.load_npz(tmp_path / "pd.npz"), read(tmp_path / "pd.rrd")
    steps, got = column(ents["/controller/gravity_term"]["rows"], "Scalars:scalars")
    assert np.array_equal(steps, np.arange(len(tr)))
    assert np.array_equal(np.array(got).ravel(), tr["gravity_term"]) and tr["gravity_term"][0] > 1.0
