"""Rerun recordings of a run: every trace, the moving 3D TRMS, a ready layout.

The only module that imports rerun. It uses an explicit ``RecordingStream``
(never the global one) and logs with ``send_columns``: whole arrays, or chunks
of rows while a run goes on when a live sink is attached. The simulation loop
knows it only as a recorder (``start``, ``chunk``, ``finish``); without one
nothing here is imported.

What a recording holds:

- timelines ``sim_time`` (duration, s) and ``step`` (sequence);
- per axis, under ``/yaw`` and ``/pitch``: ``angle`` (angle and reference),
  ``rate`` (rate and reference rate), ``error``, ``s``, ``control/v`` (the
  controller's output, rad/s^2), ``control/u_main`` or ``control/u_tail`` (the
  plant input applied), ``control/saturated``, ``gains`` (kp, kd, ki),
  ``integral`` (E), ``lm``, and ``plant`` (the plant's internal states); names
  and colours logged once, as static;
- ``/trms``: every geom of models/trms.xml (shape, size, colour) under its body's
  entity, each body posed from yaw and pitch through the model's own joint axes
  (so the analytic plants show the same machine), and the thrust of each rotor
  as an arrow (0.1 m per N) — at POSE_RATE (100 Hz: every 10th step at 1 ms),
  the rate a viewer shows, where every trace keeps every step;
- ``/scenario``: the resolved scenario as a static TOML text document;
- a default blueprint: the 3D view beside time series per axis (angles and
  references, control, gains).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from dataclasses import dataclass

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .config import to_toml
from .errors import OutputError
from .model import compile_model
from .outputs import Output
from .params import TRMSParams
from .rotor import moment_curve
from .sinks import check_sinks, serve_url
from .trajectory import column_names

THRUST_ARROW_SCALE = 0.1  # m of arrow per N of thrust
POSE_RATE = 100.0  # Hz: the 3D machine's poses and thrust arrows are logged at least this often (a viewer's rate)


def pose_stride(control_period: float) -> int:
    """Every how many control steps a pose is logged: the largest stride that keeps POSE_RATE."""
    return max(1, int(1.0 / (POSE_RATE * control_period) + 1e-9))


ROOT = "trms"

_BLUE, _GREY, _ORANGE, _PURPLE = [31, 119, 180], [150, 150, 150], [255, 127, 14], [148, 103, 189]
_RED, _GREEN, _TEAL, _BROWN = [214, 39, 40], [44, 160, 44], [23, 190, 207], [140, 86, 75]


@dataclass(frozen=True)
class Plot:
    """One scalar entity: one or more trajectory columns drawn as lines (one row per step)."""

    path: str
    columns: tuple[str, ...]  # "<axis>_error" is derived: reference minus angle
    names: tuple[str, ...]
    colors: tuple[list[int], ...]


def axis_plots(axis: str, internal: tuple[str, ...], conditions: frozenset[str] = frozenset()) -> list[Plot]:
    """The scalar entities of one axis. Related series share an entity (and its time columns).

    ``conditions`` names the real-machine conditions a run has on ("sensors", "delay", "disturbance"):
    what the controller saw is drawn beside the truth, the command beside the input applied, and the
    external moment, only where they differ from the ideal loop.
    """
    a = axis
    u, sat = ("u_tail", "sat_tail") if a == "yaw" else ("u_main", "sat_main")
    mine = {"yaw": ("tail_rotor", "cross_reaction", "yaw_integral"), "pitch": ("main_rotor", "pitch_integral")}[a]
    plant = tuple(n for n in internal if n in mine)
    angle = Plot(f"{a}/angle", (a, f"{a}_ref"), (a, f"{a} reference"), (_BLUE, _GREY))
    rate = Plot(f"{a}/rate", (f"{a}_rate", f"{a}_ref_rate"), (f"{a} rate", f"{a} reference rate"), (_BLUE, _GREY))
    control = Plot(f"{a}/control/{u}", (u,), (u,), (_PURPLE,))
    if "sensors" in conditions:
        angle = Plot(angle.path, (*angle.columns, f"{a}_meas"), (*angle.names, f"{a} measured"), (_BLUE, _GREY, _GREEN))
        rate = Plot(
            rate.path, (*rate.columns, f"{a}_rate_est"), (*rate.names, f"{a} rate estimate"), (_BLUE, _GREY, _GREEN)
        )
    if "delay" in conditions:
        control = Plot(control.path, (u, f"{u}_cmd"), (f"{u} applied", f"{u} commanded"), (_PURPLE, _GREY))
    plots = [
        angle,
        rate,
        Plot(f"{a}/error", (f"{a}_error",), (f"{a} error",), (_RED,)),
        Plot(f"{a}/s", (f"s_{a}",), (f"s ({a})",), (_TEAL,)),
        Plot(f"{a}/control/v", (f"v_{a}",), (f"v_{a} [rad/s^2]",), (_ORANGE,)),
        control,
        Plot(f"{a}/control/saturated", (sat,), (sat,), (_BROWN,)),
        Plot(f"{a}/gains", (f"kp_{a}", f"kd_{a}", f"ki_{a}"), ("kp", "kd", "ki"), (_RED, _GREEN, _BLUE)),
        Plot(f"{a}/integral", (f"E_{a}",), (f"E ({a})",), (_TEAL,)),
        Plot(f"{a}/lm", (f"lm_{a}",), (f"Lm ({a})",), (_BROWN,)),
    ]
    if plant:
        plots.append(Plot(f"{a}/plant", plant, plant, (_PURPLE, _BROWN, _TEAL)[: len(plant)]))
    if "disturbance" in conditions:
        plots.append(Plot(f"{a}/disturbance", (f"dist_{a}",), (f"external moment on {a} [N*m]",), (_RED,)))
    return plots


def all_plots(internal: tuple[str, ...], conditions: frozenset[str] = frozenset()) -> list[Plot]:
    return axis_plots("yaw", internal, conditions) + axis_plots("pitch", internal, conditions)


def conditions_of(scenario) -> frozenset[str]:
    """The real-machine conditions a scenario has on (see axis_plots)."""
    s, on = scenario.sensors, set()
    if s.measuring:
        on.add("sensors")
    if s.delay:
        on.add("delay")
    if scenario.disturbance.active:
        on.add("disturbance")
    return frozenset(on)


# ---- the 3D machine, from the compiled model ----
def _xyzw(wxyz) -> list[float]:
    w, x, y, z = (float(v) for v in wxyz)
    return [x, y, z, w]


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of xyzw quaternions (broadcasting over rows)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


class Machine:
    """Bodies, geoms and rotor sites of models/trms.xml, with entity paths that follow the body tree."""

    def __init__(self, model: mujoco.MjModel, root: str = ROOT):
        self.model = m = model
        self.paths: dict[int, str] = {0: root}
        for b in range(1, m.nbody):
            self.paths[b] = f"{self.paths[m.body_parentid[b]]}/{m.body(b).name}"
        self.joint_of: dict[int, tuple[str, np.ndarray]] = {}
        for j in range(m.njnt):
            if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or np.any(m.jnt_pos[j] != 0.0):
                raise ValueError("the 3D machine supports hinges through their body's origin only")
            self.joint_of[int(m.jnt_bodyid[j])] = (m.joint(j).name, m.jnt_axis[j].copy())
        self.offsets = {self.paths[b]: m.body_pos[b].copy() for b in self.joint_of}

    def body_rotations(self, angles: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Per moving body, its xyzw rotation relative to its parent, one row per sample.

        A hinge through the body's origin turns it about the joint axis after the body's
        own fixed orientation: q = q_body * q_axis(angle); the offset body_pos is fixed. A hinge
        ``angles`` does not give (an identified model's rotor joints, whose positions carry no meaning
        the drawing shows) is drawn at 0.
        """
        m = self.model
        out = {}
        rows = len(next(iter(angles.values())))
        for b, (joint, axis) in self.joint_of.items():
            half = 0.5 * angles[joint] if joint in angles else np.zeros(rows)
            q_joint = np.column_stack([np.outer(np.sin(half), axis), np.cos(half)])
            out[self.paths[b]] = _quat_mul(np.asarray(_xyzw(m.body_quat[b])), q_joint)
        return out

    def log_static(self, rec: rr.RecordingStream) -> None:
        m = self.model
        for b, path in self.paths.items():
            if b and b not in self.joint_of:  # a fixed body: its pose never changes
                rec.log(path, rr.Transform3D(translation=m.body_pos[b], quaternion=_xyzw(m.body_quat[b])), static=True)
        for g in range(m.ngeom):
            body = int(m.geom_bodyid[g])
            if body == 0:
                continue
            geom = m.geom(g)
            kind = "collision" if m.geom_group[g] == 3 else "visual"
            path = f"{self.paths[body]}/{kind}/{geom.name or g}"
            rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
            color = [int(round(255 * c)) for c in rgba]
            size, pos, quat = m.geom_size[g], m.geom_pos[g], _xyzw(m.geom_quat[g])
            t = m.geom_type[g]
            if t == mujoco.mjtGeom.mjGEOM_BOX:
                shape = rr.Boxes3D(
                    half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid"
                )
            elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
                shape = rr.Cylinders3D(
                    lengths=[2 * size[1]],
                    radii=[size[0]],
                    centers=[pos],
                    quaternions=[quat],
                    colors=[color],
                    fill_mode="solid",
                )
            elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
                # Rerun's capsule starts at its translation and runs along +z; MuJoCo's is centred.
                rot = np.zeros(9)
                mujoco.mju_quat2Mat(rot, m.geom_quat[g])
                start = pos - rot.reshape(3, 3)[:, 2] * size[1]
                shape = rr.Capsules3D(
                    lengths=[2 * size[1]], radii=[size[0]], translations=[start], quaternions=[quat], colors=[color]
                )
            elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
                shape = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid")
            else:
                continue  # no other shapes in the machine
            rec.log(path, shape, static=True)

    def site(self, name: str) -> tuple[str, np.ndarray, np.ndarray]:
        """(entity path of the site's body, its position, its z axis) in the body frame."""
        m = self.model
        s = m.site(name)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, s.quat)
        return self.paths[int(s.bodyid[0])], s.pos.copy(), rot.reshape(3, 3)[:, 2].copy()


def drawing_model(params) -> mujoco.MjModel:
    """The machine to draw for a plant without a MuJoCo model of its own: models/trms.xml with the run's
    lever arms (the only parameters the drawing shows; the masses and inertias of an analytic run need
    not be those of a rigid body, and MuJoCo would refuse some)."""
    from .trms import MODELS

    model = next(m for m in MODELS.values() if isinstance(params, m.params_class))
    l_m, l_t = model.lever_arms(params)
    return compile_model(TRMSParams(l_m=l_m, l_t=l_t))


def thrusts(arrays: dict[str, np.ndarray], meta_plant: dict, params) -> tuple[np.ndarray, np.ndarray] | None:
    """Tail and main thrust [N] per row (yaw first), or None for a plant without rotors."""
    kind, actuation = meta_plant["plant"], meta_plant.get("actuation")
    if kind == "second-order":
        return None
    if meta_plant.get("trms_model", "standard") != "standard":
        from .trms import MODELS

        f = np.vectorize(MODELS[meta_plant["trms_model"]].thrusts, excluded={0}, otypes=[float, float])
        return f(params, arrays["tail_rotor"], arrays["main_rotor"])
    if actuation == "torque":
        return arrays["u_tail"] / params.l_t, arrays["u_main"] / params.l_m
    # moment_curve works on arrays too: M = (a|tau| + b) tau
    tail = moment_curve(arrays["tail_rotor"], params.a2, params.b2)
    main = moment_curve(arrays["main_rotor"], params.a1, params.b1)
    return tail / params.l_t, main / params.l_m


def blueprint(conditions: frozenset[str] = frozenset()) -> rrb.Blueprint:
    def axis_column(a: str) -> rrb.Vertical:
        u = "u_tail" if a == "yaw" else "u_main"
        views = [
            rrb.TimeSeriesView(origin=f"/{a}/angle", name=f"{a}: angle and reference"),
            rrb.TimeSeriesView(origin=f"/{a}/control/v", name=f"{a}: controller output v"),
            rrb.TimeSeriesView(origin=f"/{a}/control/{u}", name=f"{a}: plant input {u}"),
            rrb.TimeSeriesView(origin=f"/{a}/gains", name=f"{a}: gains"),
        ]
        if "disturbance" in conditions:
            views.append(rrb.TimeSeriesView(origin=f"/{a}/disturbance", name=f"{a}: external moment"))
        return rrb.Vertical(*views)

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Tabs(
                rrb.Spatial3DView(
                    origin=f"/{ROOT}", contents=[f"/{ROOT}/**", f"- /{ROOT}/**/collision/**"], name="TRMS"
                ),
                rrb.TextDocumentView(origin="/scenario", name="scenario"),
            ),
            axis_column("yaw"),
            axis_column("pitch"),
            column_shares=[2, 1, 1],
        ),
        # the plots against simulated seconds, not the step index the viewer would pick first
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=True,
    )


@contextlib.contextmanager
def _uninterrupted():
    """Hold SIGINT, SIGTERM and SIGHUP while rerun builds its objects: a signal raised half-way through a
    constructor leaves an object whose finaliser prints a traceback. The signal is delivered right after."""
    held = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class _FilePump:
    """The file sink: Rerun's own file writer writes the encoded stream into a FIFO, and a thread of ours
    moves the bytes into an Output as they come, so a recording never waits in memory and every write is
    ours: a full disk or an I/O error is an OutputError, and the old file stays.

    (A BinaryStream would hold the whole encoded recording until the end: each read of one ends a segment
    with its own manifest, and ``rerun rrd verify`` rejects a file of several.) The FIFO's name exists only
    between its creation and Rerun opening it, with the terminating signals held (_uninterrupted).
    Use: ``pump = _FilePump(output)``; ``rec.set_sinks(pump.sink, ...)``; ``pump.attached()``; at the end
    ``rec.disconnect()`` (Rerun closes its end) and :meth:`commit` or :meth:`abort`.
    """

    def __init__(self, output: Output):
        self.output, self.error = output, None
        self.f = output.open(binary=True)
        self._dir = tempfile.mkdtemp(prefix="smpid-mujoco-rrd-")
        self._fifo = os.path.join(self._dir, "stream")
        os.mkfifo(self._fifo, 0o600)
        self.sink = rr.FileSink(self._fifo)
        # The reader is there before Rerun opens the FIFO: set_sinks may write more than a pipe holds
        # (the blueprint) before it returns, and nothing may wait for our reading to begin.
        self._opened = threading.Event()
        self._thread = threading.Thread(target=self._pump, name="rrd-file", daemon=True)
        self._thread.start()

    def attached(self) -> None:
        """Rerun has opened the FIFO (in set_sinks): its name goes."""
        if not self._opened.wait(timeout=60.0):
            self.close_unattached()
            raise OutputError(self.output.option, "Rerun's file writer never opened its stream")
        os.unlink(self._fifo)
        os.rmdir(self._dir)

    def close_unattached(self) -> None:
        """Rerun never opened the FIFO: end the reader, remove the FIFO and the Output's temporary."""
        with contextlib.suppress(OSError):  # a writer that opens and closes: the waiting reader sees the end
            os.close(os.open(self._fifo, os.O_WRONLY | os.O_NONBLOCK))
        self._thread.join(timeout=10.0)
        with contextlib.suppress(OSError):
            os.unlink(self._fifo)
        with contextlib.suppress(OSError):
            os.rmdir(self._dir)
        with contextlib.suppress(OSError):
            self.f.close()
        self.output.discard()

    def _pump(self) -> None:
        fd = os.open(self._fifo, os.O_RDONLY)  # waits for the writing end
        self._opened.set()
        with os.fdopen(fd, "rb", buffering=0) as pipe:
            while data := pipe.read(1 << 20):
                if self.error is None:
                    try:
                        self.f.write(data)
                    except OSError as exc:  # keep draining, so that Rerun's writer never blocks
                        self.error = exc

    def commit(self) -> None:
        self._thread.join()
        if self.error is not None:
            self.abort()
            raise OutputError(self.output.option, f"cannot write {self.output.path}: {self.error.strerror}") from None
        self.output.commit(self.f)

    def abort(self) -> None:
        self._thread.join(timeout=10.0)
        with contextlib.suppress(OSError):
            self.f.close()
        self.output.discard()


def _open_sinks(rec: rr.RecordingStream, output: Output | None, live: list, **blueprint) -> _FilePump | None:
    """Set the recording's sinks: the file through a _FilePump, plus the live ones. Call with signals held."""
    pump = _FilePump(output) if output is not None else None
    try:
        rec.set_sinks(*([pump.sink] if pump is not None else []), *live, **blueprint)
    except BaseException:
        if pump is not None:
            pump.close_unattached()
        raise
    if pump is not None:
        pump.attached()
    return pump


class RerunRecorder:
    """Logs a run to a file, a gRPC server, and/or a running viewer.

    ``output`` is the .rrd file (an :class:`~smpid_mujoco.outputs.Output`, or a path).
    ``chunk_steps`` is None when only a file is written (everything is sent once, at the
    end: fastest); with a live sink it is the number of steps per chunk sent while the
    run goes on. Every run is a new recording (a fresh recording id) named after its
    scenario, so two files opened together are two recordings.
    """

    def __init__(
        self,
        *,
        rrd: str | Output | None = None,
        serve_port: int | None = None,
        bind: str = "0.0.0.0",
        connect: str | None = None,
        spawn: bool = False,
        live_chunk_steps: int = 250,
        application_id: str = "smpid-mujoco",
    ):
        check_sinks(spawn=spawn, connect=connect, serve_port=serve_port, bind=bind)
        # a path, an Output, or an object with Output's open/commit/discard (recorder_process._InheritedFile)
        self.output = Output(rrd, "--rrd") if isinstance(rrd, str | os.PathLike) else rrd
        self.serve_port, self.bind, self.connect, self.spawn = serve_port, bind, connect, spawn
        self.live = serve_port is not None or connect is not None or spawn
        self.chunk_steps = live_chunk_steps if self.live else None
        self.application_id = application_id
        self.url: str | None = None
        self._file: _FilePump | None = None
        self.rec: rr.RecordingStream | None = None

    # ---- the recorder interface the loop sees ----
    def start(self, scenario, plant, columns: tuple[str, ...]) -> None:
        with _uninterrupted():
            rec = self.rec = rr.RecordingStream(self.application_id)  # a fresh random recording id
            live = []
            if self.serve_port is not None:
                live.append(rr.GrpcServerSink(bind_ip=self.bind, port=self.serve_port))
                self.url = serve_url(self.bind, self.serve_port)
            if self.connect is not None:
                live.append(rr.GrpcSink(self.connect))
            if self.spawn:
                rr.spawn(connect=False)
                live.append(rr.GrpcSink())
            self._file = _open_sinks(rec, self.output, live, default_blueprint=blueprint(conditions_of(scenario)))
        rec.send_recording_name(f"{scenario.name} ({plant.name}, {scenario.plant.actuation})")
        rec.send_property(
            "run",
            rr.AnyValues(
                scenario=scenario.name,
                plant=plant.name,
                actuation=scenario.plant.actuation,
                controller=scenario.controller.kind,
            ),
        )
        self.scenario = scenario
        self.params = scenario.params
        self.plant_info = plant.describe()
        self.columns = columns
        self.plots = all_plots(plant.internal_names, conditions_of(scenario))
        # the controller's own signals (control/interface.py: the columns it declares beyond the law's)
        usual = set(column_names(plant.internal_names))
        self.plots += [Plot(f"controller/{c}", (c,), (c,), (_TEAL,)) for c in columns if c not in usual]
        self.pose_stride = pose_stride(scenario.run.control_period)
        # the plant's own MuJoCo model when it has one, else the same file compiled from the parameters
        model = getattr(plant, "model", None)
        self.machine = Machine(model if isinstance(model, mujoco.MjModel) else drawing_model(scenario.params))
        self.rest = self.plant_info.get("rest_pitch", 0.0)  # pitch is reported from rest; the machine is drawn as it is
        main_path, main_pos, main_axis = self.machine.site("main_rotor")
        tail_path, tail_pos, tail_axis = self.machine.site("tail_rotor")
        self._rotors = (
            (f"{tail_path}/tail_thrust", tail_pos, tail_axis, _PURPLE),
            (f"{main_path}/main_thrust", main_pos, main_axis, _ORANGE),
        )
        rec.log(
            "scenario",
            rr.TextDocument(f"```toml\n{to_toml(scenario)}\n```", media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
        for plot in self.plots:
            rec.log(plot.path, rr.SeriesLines(colors=list(plot.colors), names=list(plot.names)), static=True)
        rec.log(ROOT, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.machine.log_static(rec)
        for path, pos, _, color in self._rotors:
            rec.log(path, rr.Arrows3D.from_fields(origins=[pos], colors=[color]), static=True)

    def chunk(self, arrays: dict[str, np.ndarray], first_step: int) -> None:
        n = len(arrays["t"])
        if n == 0:
            return
        rec = self.rec
        index = [
            rr.TimeColumn("sim_time", duration=arrays["t"]),
            rr.TimeColumn("step", sequence=np.arange(first_step, first_step + n)),
        ]
        arrays = dict(
            arrays, yaw_error=arrays["yaw_ref"] - arrays["yaw"], pitch_error=arrays["pitch_ref"] - arrays["pitch"]
        )
        for plot in self.plots:
            cols = plot.columns
            values = arrays[cols[0]] if len(cols) == 1 else np.column_stack([arrays[c] for c in cols])
            rec.send_columns(plot.path, indexes=index, columns=rr.Scalars.columns(scalars=values))
        # The 3D machine at POSE_RATE (every trace above keeps every step): the rows whose step is a
        # multiple of the stride, the same rows whatever the chunking.
        steps = np.arange(first_step, first_step + n)
        keep = np.flatnonzero(steps % self.pose_stride == 0)
        if keep.size == 0:
            return
        poses = {k: v[keep] for k, v in arrays.items() if k in ("t", "yaw", "pitch", "u_tail", "u_main")}
        poses.update({k: arrays[k][keep] for k in ("tail_rotor", "main_rotor") if k in arrays})
        pose_index = [
            rr.TimeColumn("sim_time", duration=poses["t"]),
            rr.TimeColumn("step", sequence=steps[keep]),
        ]
        # A body's transform is resolved as a whole: its fixed offset goes with every rotation row
        # (a static translation beside temporal rotations is not applied by the viewer).
        rotations = self.machine.body_rotations({"yaw": poses["yaw"], "pitch": poses["pitch"] + self.rest})
        for path, quaternion in rotations.items():
            offset = np.tile(self.machine.offsets[path], (keep.size, 1))
            rec.send_columns(
                path, indexes=pose_index, columns=rr.Transform3D.columns(translation=offset, quaternion=quaternion)
            )
        forces = thrusts(poses, self.plant_info, self.params)
        if forces is not None:
            for (path, _, axis, _), force in zip(self._rotors, forces):
                rec.send_columns(
                    path,
                    indexes=pose_index,
                    columns=rr.Arrows3D.columns(vectors=np.outer(force * THRUST_ARROW_SCALE, axis)),
                )

    def finish(self, trajectory) -> None:
        """The run is over: close every sink, or, while a server must stay up, flush."""
        if self.serve_port is None:
            self.close()
        else:
            self.rec.flush()

    def close(self) -> None:
        """Disconnect every sink (this ends serving and writes the file's footer), then put the file in place."""
        if self.rec is not None:
            self.rec.disconnect()
        if self._file is not None:
            drain, self._file = self._file, None
            drain.commit()

    def abort(self) -> None:
        """The run failed or was interrupted: stop every sink and leave no file behind."""
        if self.rec is not None:
            self.rec.disconnect()
        if self._file is not None:
            self._file.abort()
            self._file = None
        elif self.output is not None:
            self.output.discard()


def _entity(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)


def record_comparison(path: str | Output, comparison, scenario) -> None:
    """One recording of a comparison: per case, every plant's angles overlaid per axis, and the
    plants' machines side by side (1 m apart) posed from their own yaw and pitch."""
    output = path if isinstance(path, Output) else Output(path, "--rrd")
    with _uninterrupted():
        rec = rr.RecordingStream("smpid-mujoco-compare")  # a fresh random recording id
        drain = _open_sinks(rec, output, [])
    rec.send_recording_name(f"compare {scenario.name}")
    model = drawing_model(scenario.params)
    colors = [_BLUE, _ORANGE, _GREEN, _RED, _PURPLE, _BROWN]
    tabs = []
    for case in comparison.cases:
        root = _entity(case.name)
        views = []
        for axis in ("yaw", "pitch"):
            for k, tr in enumerate(case.traces):
                p = f"{root}/{axis}/{tr.label}"
                rec.log(p, rr.SeriesLines(colors=[colors[k % len(colors)]], names=[tr.label]), static=True)
                index = [rr.TimeColumn("sim_time", duration=tr.t), rr.TimeColumn("step", sequence=np.arange(len(tr.t)))]
                rec.send_columns(p, indexes=index, columns=rr.Scalars.columns(scalars=getattr(tr, axis)))
            views.append(rrb.TimeSeriesView(origin=f"/{root}/{axis}", name=f"{case.name}: {axis}"))
        for k, tr in enumerate(case.traces):
            base = f"{root}/machines/{tr.label}"
            rec.log(base, rr.Transform3D(translation=[1.0 * k, 0.0, 0.0]), static=True)
            sub = Machine(model, root=base)
            sub.log_static(rec)
            index = [rr.TimeColumn("sim_time", duration=tr.t), rr.TimeColumn("step", sequence=np.arange(len(tr.t)))]
            for body, quaternion in sub.body_rotations({"yaw": tr.yaw, "pitch": tr.pitch}).items():
                offset = np.tile(sub.offsets[body], (len(tr.t), 1))
                rec.send_columns(
                    body, indexes=index, columns=rr.Transform3D.columns(translation=offset, quaternion=quaternion)
                )
        tabs.append(
            rrb.Horizontal(
                rrb.Spatial3DView(
                    origin=f"/{root}/machines",
                    contents=[f"/{root}/machines/**", "- /**/collision/**"],
                    name=f"{case.name}: machines",
                ),
                rrb.Vertical(*views),
                name=case.name,
            )
        )
    rec.send_blueprint(rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=True))
    rec.disconnect()
    drain.commit()
