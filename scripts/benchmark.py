#!/usr/bin/env python
"""Wall time per control step of the closed loop against the bare plant, measured side by side.

For the paper's scenario (10 s, 1 ms steps) it times, as medians over repeats
taken in turn (so that drifts in the shared machine's load hit all alike):

- ``bare mj_step``: a Python loop of ``mujoco.mj_step`` on models/trms.xml as written;
- each plant's closed loop through ``simulate`` (controllers, actuation,
  reference, recording into arrays; no Rerun), and the plant stepped bare with
  constant inputs through its own ``step``,

and prints the ratios; then the cost of a Rerun recording: the paper's run on
MuJoCo with ``--rrd`` against the same run without it (in one process, so the
one-time ``import rerun`` is reported apart), and the file's size; the added
cost per step of the ``lab`` scenario's sensors; the whole 30 s command with
``--rrd`` against without (interleaved pairs); and the peak RSS of a 600 s
command without and with ``--rrd``. Every line states its target.
Timing is never asserted in a test.

    .venv/bin/python scripts/benchmark.py [--repeats 7] [--duration 10]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

from smpid_mujoco.engines.loop import make_plant, simulate
from smpid_mujoco.resources import model_file
from smpid_mujoco.scenarios import load

CASES = (
    ("mujoco", "torque"),
    ("mujoco", "rotor"),
    ("analytic", "torque"),
    ("analytic", "rotor"),
    ("second-order", "torque"),
)


def bare_mj_step(n: int) -> float:
    m = mujoco.MjModel.from_xml_path(str(model_file()))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.5, 0.5]
    step = mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(n):
        step(m, d)
    return time.perf_counter() - t0


def bare_plant(scenario) -> float:
    plant = make_plant(scenario)
    plant.reset(scenario.initial)
    dt, n = scenario.run.control_period, scenario.run.n_steps
    step = plant.step
    t0 = time.perf_counter()
    for _ in range(n):
        step(0.0, 0.01, dt)  # (u_tail, u_main)
    return time.perf_counter() - t0


def closed_loop(scenario) -> float:
    t0 = time.perf_counter()
    simulate(scenario)
    return time.perf_counter() - t0


def recording_overhead(repeats: int, duration: float) -> None:
    import os
    import subprocess
    import sys
    import tempfile

    from smpid_mujoco.recording import RerunRecorder

    sc = load("paper", [{"run": {"duration": duration}}])
    ratios, plain, recorded = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "paper.rrd")
        for _ in range(repeats):  # pairs taken back to back; the ratio is the median of the pairs'
            plain.append(closed_loop(sc))
            t0 = time.perf_counter()
            simulate(sc, recorder=RerunRecorder(rrd=path))
            recorded.append(time.perf_counter() - t0)
            ratios.append(recorded[-1] / plain[-1])
        size = os.path.getsize(path)
    a, b, ratio = statistics.median(plain), statistics.median(recorded), statistics.median(ratios)

    def start(code: str) -> float:
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True)
            runs.append(time.perf_counter() - t0)
        return statistics.median(runs)

    imp = start("import smpid_mujoco.engines.loop, rerun") - start("import smpid_mujoco.engines.loop")
    print(
        f"paper run on mujoco, {duration:g} s: without --rrd {a * 1e3:.0f} ms, with --rrd {b * 1e3:.0f} ms: "
        f"{ratio:.2f} x (median of pairs; {min(ratios):.2f}-{max(ratios):.2f}; target <= 1.1 x); "
        f"recording {size / 1e6:.1f} MB, {size / 1e6 / duration:.2f} MB per simulated second (target <= 0.3)"
    )
    print(f"one-time import of rerun per process: {imp * 1e3:.0f} ms")


def sensors_cost(repeats: int, duration: float) -> None:
    """The added cost per step of the lab's sensors (encoders, noise, filtered rates, one sample of delay)."""
    lab = {
        "sensors": {
            "encoder_counts_yaw": 4096,
            "encoder_counts_pitch": 4096,
            "noise_yaw": 1e-3,
            "noise_pitch": 1e-3,
            "rate": "filtered",
            "delay": 1,
        }
    }
    for kind in ("mujoco", "analytic"):
        plain = load("paper", [{"plant": {"kind": kind}, "run": {"duration": duration}}])
        sensed = load("paper", [{"plant": {"kind": kind}, "run": {"duration": duration}}, lab])
        a, b = [], []
        for _ in range(repeats):
            a.append(closed_loop(plain))
            b.append(closed_loop(sensed))
        n = plain.run.n_steps
        extra = (statistics.median(b) - statistics.median(a)) / n * 1e6
        ratio = statistics.median(b) / statistics.median(a)
        print(f"[sensors] of the lab scenario on {kind}: +{extra:.2f} us per step ({ratio:.2f} x)")


def peak_memory(seconds: float = 600.0) -> None:
    """Peak RSS of the whole command for a long run, without and with a recording (targets 150 and 250 MB).

    The command runs in a fresh interpreter of its own (``main`` called there), so that interpreter's own
    peak is the command's and its children's peak is the recording process's (the two are reported apart:
    ``/usr/bin/time -v`` would give their maximum; their sum bounds what both hold at once).
    """
    import os
    import subprocess
    import sys
    import tempfile

    code = (
        "import resource, sys; from smpid_mujoco.cli import main; code = main(sys.argv[1:]); "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "
        "resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(code)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for extra, target in (([], 150), (["--rrd", os.path.join(tmp, "a.rrd")], 250)):
            cmd = ["simulate", "--duration", str(seconds), "--out", os.path.join(tmp, "a.npz"), *extra]
            out = subprocess.run([sys.executable, "-c", code, *cmd], capture_output=True, text=True, check=True)
            own, child = (int(v) / 1024 for v in out.stdout.split()[-2:])
            if extra:
                print(
                    f"peak RSS, {seconds:g} s run with --rrd: the command {own:.0f} MB, its recording process "
                    f"{child:.0f} MB (both at once at most {own + child:.0f} MB; target <= {target} MB)"
                )
            else:
                print(f"peak RSS, {seconds:g} s run without --rrd: {own:.0f} MB (target <= {target} MB)")


def whole_command(repeats: int, seconds: float = 30.0) -> None:
    """The issue's measure of a recording's cost: the whole command with --rrd against without (pairs),
    on every core (the recording process takes the second) and pinned to one core."""
    import os
    import subprocess
    import sys
    import tempfile

    def one_core():
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    with tempfile.TemporaryDirectory() as tmp:
        base = [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", str(seconds)]
        base += ["--out", os.path.join(tmp, "a.npz")]
        rrd = [*base, "--rrd", os.path.join(tmp, "a.rrd")]
        for label, pin in ((f"{os.cpu_count()} cores", None), ("one core", one_core)):
            ratios = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                subprocess.run(base, check=True, stdout=subprocess.DEVNULL, preexec_fn=pin)
                t1 = time.perf_counter()
                subprocess.run(rrd, check=True, stdout=subprocess.DEVNULL, preexec_fn=pin)
                ratios.append((time.perf_counter() - t1) / (t1 - t0))
            print(
                f"whole command, {seconds:g} s run, {label}: with --rrd {statistics.median(ratios):.2f} x without "
                f"(median of {repeats} pairs, {min(ratios):.2f}-{max(ratios):.2f}; target <= 1.1 x)"
            )


def streaming(repeats: int, seconds: float = 30.0) -> None:
    """The live sinks' cost, whole command against the same without a recording: --connect to a running
    receiver (``rerun --port P --save F``, headless), and --serve up to the moment it says it is serving."""
    import os
    import signal
    import socket
    import subprocess
    import sys
    import tempfile

    def free_port() -> int:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    def wait_for(stream, needle: str) -> None:
        for line in stream:
            if needle in line:
                return
        raise RuntimeError(f"{needle!r} never appeared")

    def interruptible():  # a shell's background job ignores SIGINT, and its children would inherit that
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    rerun = os.path.join(os.path.dirname(sys.executable), "rerun")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    with tempfile.TemporaryDirectory() as tmp:
        base = [sys.executable, "-m", "smpid_mujoco", "simulate", "--duration", str(seconds)]
        port = free_port()
        receiver = subprocess.Popen(
            [rerun, "--port", str(port), "--save", os.path.join(tmp, "received.rrd")],
            stderr=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            text=True,
            env=env,
            preexec_fn=interruptible,
        )
        try:
            wait_for(receiver.stderr, "Listening for gRPC connections")
            connect, serve = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                subprocess.run(base, check=True, stdout=subprocess.DEVNULL, env=env)
                plain = time.perf_counter() - t0
                t0 = time.perf_counter()
                url = f"rerun+http://127.0.0.1:{port}/proxy"
                subprocess.run([*base, "--connect", url], check=True, stdout=subprocess.DEVNULL, env=env)
                connect.append((time.perf_counter() - t0) / plain)
                t0 = time.perf_counter()
                served = subprocess.Popen(
                    [*base, "--serve", str(free_port())],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE,
                    text=True,
                    env=env,
                    preexec_fn=interruptible,
                )
                wait_for(served.stderr, "serving the recording at")
                serve.append((time.perf_counter() - t0) / plain)
                served.send_signal(signal.SIGINT)
                served.wait(timeout=60)
                served.stderr.close()
        finally:
            receiver.send_signal(signal.SIGINT)
            receiver.wait(timeout=60)
            receiver.stderr.close()
    for label, ratios in (("--connect to a running receiver", connect), ("--serve, until it serves", serve)):
        print(
            f"whole command, {seconds:g} s run, {label}: {statistics.median(ratios):.2f} x without "
            f"(median of {repeats} pairs, {min(ratios):.2f}-{max(ratios):.2f}; target <= 1.1 x)"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--no-memory", action="store_true", help="skip the 600 s peak-memory runs (about a minute)")
    args = ap.parse_args()
    scenarios = {
        case: load(
            "paper",
            [
                {
                    "plant": {"kind": case[0], "actuation": case[1]},
                    "run": {"duration": args.duration, "max_abs_angle": 1e3, "max_abs_rate": 1e4},  # the widest bounds
                }
            ],
        )
        for case in CASES
    }
    n = next(iter(scenarios.values())).run.n_steps
    times: dict[str, list[float]] = {"bare mj_step": []}
    for case in CASES:
        times[f"{case} bare"] = []
        times[f"{case} closed"] = []
    for _ in range(args.repeats):
        times["bare mj_step"].append(bare_mj_step(n))
        for case, sc in scenarios.items():
            times[f"{case} bare"].append(bare_plant(sc))
            times[f"{case} closed"].append(closed_loop(sc))
    med = {k: statistics.median(v) / n * 1e6 for k, v in times.items()}  # us per control step
    ref = med["bare mj_step"]
    print(f"per control step, median of {args.repeats} runs of {n} steps ({args.duration:g} s at 1 ms)")
    print(f"{'bare mj_step (models/trms.xml, RK4)':<40} {ref:8.2f} us   1.00 x bare mj_step")
    for plant, act in CASES:
        b, c = med[f"{(plant, act)} bare"], med[f"{(plant, act)} closed"]
        print(
            f"{plant + '/' + act:<14} bare plant.step {b:8.2f} us   closed loop {c:8.2f} us   "
            f"{c / b:5.2f} x bare plant   {c / ref:5.2f} x bare mj_step"
        )
    print("targets (issue 12): mujoco/torque closed loop <= 1.25 x bare mj_step, mujoco/rotor <= 1.35 x")
    recording_overhead(args.repeats, args.duration)
    whole_command(args.repeats)
    streaming(args.repeats)
    sensors_cost(args.repeats, args.duration)
    if not args.no_memory:
        peak_memory()


if __name__ == "__main__":
    main()
