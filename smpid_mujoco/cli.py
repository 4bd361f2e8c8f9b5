"""Command line: ``smpid-mujoco simulate``, ``compare`` and ``scenarios``: a thin layer over the library.

Exit codes: 0 success; 2 bad input (one line on stderr naming the field and
what is allowed; nothing is written); 3 the run diverged or the plant failed
(the time and reason on stderr; the rows computed until then are saved,
marked in ``meta["diverged"]``); 4 an output could not be written (the old
file stays); 130 Ctrl-C, 128 + N signal N (SIGTERM, SIGHUP): every temporary
file is removed. Every output is checked before the run starts. Never needs
a display; never prints a traceback for any of these.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from . import __version__, registry
from .config import override, parse_assignment
from .engines.loop import make_plant, simulate, validate
from .errors import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_OUTPUT_FAILED, InputError, Interrupted, OutputError
from .inputs import read_inputs
from .outputs import Output, check_distinct, json_safe, remove_temporaries
from .scenarios import builtin_names, load, shown_toml
from .schema import ACTUATIONS, MODEL_NAMES, PLANTS
from .summary import format_table, summary

PROG = "smpid-mujoco"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line, without the usage block."""

    def error(self, message: str):  # noqa: D102
        raise InputError(
            "usage",
            f"{message} (see '{PROG} {self.prog.split()[-1]} --help')"
            if " " in self.prog
            else f"{message} (see '{PROG} --help')",
        )


def _scenario_options(parser: argparse.ArgumentParser) -> None:
    """The options that change the scenario, shared by simulate and compare."""
    parser.add_argument(
        "--model",
        choices=MODEL_NAMES,
        help="the TRMS model: equations and parameter set (default: the scenario's, standard)",
    )
    parser.add_argument(
        "--actuation",
        choices=ACTUATIONS,
        help="torque: ideal rotors [N*m]; rotor: motor voltages [V] (default: the scenario's)",
    )
    parser.add_argument("--duration", type=float, metavar="S", help="simulated seconds (default: the scenario's)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.FIELD=VALUE",
        help="change one scenario field, e.g. controller.pitch.lam=20 (repeatable)",
    )


def where(command: argparse.ArgumentParser, engine: str, workers: str, default: str | None = "local") -> None:
    """The options saying where a command's runs go (sweep, tune, bench): ``--engine`` (its help ``engine``),
    ``--workers N`` (``workers``) and a Dask scheduler's ``--address``."""
    command.add_argument("--engine", default=default, help=engine)
    command.add_argument("--workers", type=int, metavar="N", help=workers)
    command.add_argument("--address", metavar="tcp://HOST:8786", help="with --engine dask: an existing Dask scheduler")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG, description="The sliding-mode self-tuning PID of the paper on a Twin Rotor MIMO System, headless."
    )
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("simulate", help="run a scenario and print its metrics")
    s.add_argument(
        "--scenario",
        default="paper",
        metavar="NAME|FILE.toml",
        help=f"a built-in ({', '.join(builtin_names())}) or a TOML file (default: paper)",
    )
    s.add_argument("--plant", choices=PLANTS, help="plant (default: the scenario's; the built-ins use mujoco)")
    _scenario_options(s)
    s.add_argument(
        "--controller",
        metavar="NAME|module:Class",
        help=f"the controller: {', '.join(registry.CONTROLLERS)} (smpid, the paper's law, is the default), another "
        "package's registered one, or a class of your own as module:Class (docs/controllers.md)",
    )
    s.add_argument(
        "--inputs",
        metavar="FILE.csv",
        help="replay open-loop inputs (columns t,u_main,u_tail, actuation units) instead of the controller",
    )
    s.add_argument("--out", metavar="RUN.npz", help="save the trajectory and meta as .npz")
    s.add_argument("--csv", metavar="RUN.csv", help="save the trajectory as CSV")
    s.add_argument("--plot", metavar="RUN.png", help="a figure of the run: angles, references, inputs, gains (plots)")
    s.add_argument("--json", action="store_true", help="print the metrics as JSON (RFC 8259: NaN as null)")
    rr = s.add_argument_group("Rerun recording")
    rr.add_argument("--rrd", metavar="RUN.rrd", help="write a Rerun recording of the run (no viewer needed)")
    rr.add_argument(
        "--serve",
        nargs="?",
        type=int,
        const=9876,
        metavar="PORT",
        help="serve the recording live over gRPC (default port 9876) until Ctrl-C",
    )
    rr.add_argument(
        "--bind",
        default="0.0.0.0",
        metavar="ADDRESS",
        help="the address --serve listens on (default 0.0.0.0, every interface; 127.0.0.1 for this machine only)",
    )
    rr.add_argument(
        "--connect",
        nargs="?",
        const="rerun+http://127.0.0.1:9876/proxy",
        metavar="URL",
        help="stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy)",
    )
    rr.add_argument("--spawn", action="store_true", help="start a local viewer (only where a display exists)")

    c = sub.add_parser("compare", help="run plants on identical inputs and measure how far apart they end")
    c.add_argument(
        "--plants",
        metavar="A,B,...",
        help=f"plants to compare, from {', '.join(PLANTS)} (default: mujoco,rigid,analytic; "
        "on an identified model its two forms, mujoco,analytic)",
    )
    c.add_argument(
        "--profiles",
        default=None,
        metavar="P,...|none",
        help="open-loop profiles from steps, chirp, prbs, or none (default: all three; none with --inputs)",
    )
    c.add_argument("--inputs", metavar="FILE.csv", help="also compare on these open-loop inputs (t,u_main,u_tail)")
    c.add_argument(
        "--scenario",
        default="paper",
        metavar="NAME|FILE.toml",
        help="settings, and the closed-loop case (default: paper)",
    )
    loop = c.add_mutually_exclusive_group()
    loop.add_argument("--no-closed-loop", action="store_true", help="skip the closed-loop case")
    loop.add_argument(
        "--closed-loop", action="store_true", help="add the closed-loop case with --inputs too (default: without)"
    )
    c.add_argument(
        "--models",
        metavar="A,B,...",
        help=f"compare TRMS models instead of plants, from {', '.join(MODEL_NAMES)}: the same voltages through "
        "each model's forms (--plants, default analytic), each from its own rest",
    )
    c.add_argument(
        "--measured",
        metavar="FILE.csv",
        help="a measured trace (t,yaw,pitch) of the --inputs run (else of the closed loop)",
    )
    _scenario_options(c)
    c.add_argument(
        "--tolerance",
        type=float,
        default=1e-3,
        metavar="RAD",
        help="report the first time a deviation exceeds this (default 1e-3 rad)",
    )
    c.add_argument("--json", action="store_true", help="print JSON (RFC 8259: NaN as null) instead of the table")
    c.add_argument("--report", metavar="FILE.md", help="write a Markdown report")
    c.add_argument("--rrd", metavar="FILE.rrd", help="write a Rerun recording with every plant's traces overlaid")
    c.add_argument("--plot", metavar="FILE.png", help="a figure: every case's traces overlaid (the plots extra)")

    m = sub.add_parser("models", help="the TRMS models and their characteristics, computed from their equations")
    m.add_argument("--json", action="store_true", help="print JSON (RFC 8259) instead of the table")

    w = sub.add_parser("sweep", help="a campaign: many runs under drawn uncertainty, crossed with a grid")
    w.add_argument(
        "campaign",
        metavar="CAMPAIGN.toml",
        help="the campaign file, or a shipped one by name: robustness, published-models",
    )
    w.add_argument("--out", required=True, metavar="DIR", help="the directory of its results (resumed if it exists)")
    where(
        w,
        "batch (lanes in lockstep: the default where the runs are lanes and numba is installed), local (a process "
        "per core: the default otherwise), serial, dask",
        "worker processes (default: one per core)",
        default=None,
    )
    w.add_argument(
        "--cases", type=int, metavar="N", help="draws per grid point in place of the campaign's (a quick try)"
    )
    w.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")

    t = sub.add_parser("tune", help="tune named fields of a campaign's scenario for its success rate (lanes)")
    t.add_argument("campaign", metavar="CAMPAIGN.toml", help="the campaign file, or a shipped one by name")
    t.add_argument(
        "--fields",
        required=True,
        metavar="F[=LOW:HIGH],...",
        help="the numbers to tune, e.g. controller.yaw.lam=1:50,controller.pitch.boundary_layer; without "
        "bounds a decade either side of the base value",
    )
    t.add_argument("--budget", required=True, type=int, metavar="N", help="runs to spend (the campaign's runs each)")
    t.add_argument("--out", required=True, metavar="DIR", help="tuned.toml, report.md, the evaluations (resumed)")
    t.add_argument("--seed", type=int, default=0, help="the optimiser's seed (default 0)")
    t.add_argument("--held-out-seed", type=int, default=None, help="the fresh draws' seed (default: campaign's + 1)")
    t.add_argument(
        "--also",
        action="append",
        default=[],
        metavar="CAMPAIGN.toml",
        help="another training campaign whose runs join every evaluation, pooled (repeatable; its held-out seed "
        "moves with the first's)",
    )
    t.add_argument("--cases", type=int, metavar="N", help="draws per grid point of every campaign (a quick try)")
    t.add_argument(
        "--optimizer",
        default="cma-es",
        help="cma-es (the default: CMA-ES, the cmaes package) or differential-evolution (scipy's)",
    )
    where(
        t,
        "local (each candidate's runs one batch of lanes, in this process: the default) or dask (a generation's "
        "candidates as tasks of a Dask cluster): the same tuning",
        "with --engine dask and no --address: its local workers",
    )
    t.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")

    b = sub.add_parser("bench", help="every controller tuned by one protocol on the benchmark's tasks: a leaderboard")
    b.add_argument(
        "--controllers",
        metavar="A,B,...",
        help="registered names or package.module:Name (default: every built-in controller that runs as lanes)",
    )
    b.add_argument("--tasks", metavar="T,...", help="of steps, tracking, disturbance, slow-regulation (default: all)")
    b.add_argument("--seeds", type=int, default=3, metavar="N", help="optimiser seeds per tuning (default 3)")
    b.add_argument("--budget", type=int, default=None, metavar="N", help="closed-loop runs per tuning, at most")
    b.add_argument("--held-out-cases", type=int, default=None, metavar="N", help="fresh draws per model to judge on")
    b.add_argument(
        "--cases", type=int, metavar="N", help="training draws per model in place of the tasks' (a quick try)"
    )
    b.add_argument(
        "--out", required=True, metavar="DIR", help="leaderboard.md, leaderboard.png, every tuning (resumed)"
    )
    b.add_argument(
        "--optimizer", default="cma-es", help="every tuning's: cma-es (the default) or differential-evolution"
    )
    where(
        b,
        "local (the tunings on a pool of worker processes here: the default) or dask (each tuning a task of a Dask "
        "cluster whose workers share DIR's file system): the same table",
        "tunings at once, one per worker process (default: one per core)",
    )
    b.add_argument(
        "--mujoco-cases",
        type=int,
        default=None,
        metavar="N",
        help="fresh draws per model for the final column on each model's MuJoCo form (0: none; default 2)",
    )
    b.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")

    f = sub.add_parser("fit", help="fit a model's parameters to measured open-loop experiments")
    f.add_argument(
        "--inputs",
        action="append",
        default=[],
        metavar="U.csv",
        help="an experiment's voltages (t,u_main,u_tail); repeat per experiment",
    )
    f.add_argument(
        "--measured",
        action="append",
        default=[],
        metavar="Y.csv",
        help="its measured angles (t,yaw,pitch), in the same order",
    )
    f.add_argument("--model", default="standard", choices=MODEL_NAMES, help="the model fitted (default: standard)")
    f.add_argument(
        "--plant", default="analytic", choices=("analytic", "mujoco"), help="analytic (scipy) or mujoco (mujoco.sysid)"
    )
    f.add_argument("--params", required=True, metavar="P1,P2,...", help="the parameters fitted, by their names")
    f.add_argument(
        "--bounds",
        metavar="FILE.toml",
        help="NAME = [low, high] per parameter (default: a fifth to five times the start)",
    )
    f.add_argument("--validate", nargs=2, metavar=("U.csv", "Y.csv"), help="an experiment judged, not fitted")
    f.add_argument(
        "--scenario", default="paper-rotor", metavar="NAME|FILE.toml", help="the base scenario (default: paper-rotor)"
    )
    f.add_argument("--max-iterations", type=int, default=50, metavar="N", help="solver iterations (default 50)")
    f.add_argument(
        "--starts", type=int, default=3, metavar="N", help="starts at most, when a fit is not adequate (default 3)"
    )
    f.add_argument(
        "--friction",
        default="auto",
        choices=("auto", "sign", "smooth", "none"),
        help="Coulomb friction during the fit (auto: smooth in place of sgn on the analytic plant; docs/fit.md)",
    )
    f.add_argument("--out", required=True, metavar="FITTED.toml", help="the fitted scenario")
    f.add_argument("--report", metavar="FIT.md", help="the fit's report (its figure beside it, .png)")
    f.add_argument("--json", action="store_true", help="print the verdict, values and intervals as JSON")
    f.add_argument("--quiet", action="store_true", help="no progress bar")

    e = sub.add_parser("excite", help="write an excitation for identification (the voltages to run on the machine)")
    e.add_argument("--out", required=True, metavar="U.csv", help="the inputs file (t,u_main,u_tail)")
    e.add_argument("--duration", type=float, required=True, metavar="S", help="its length [s]")
    e.add_argument("--model", default="standard", choices=MODEL_NAMES, help="the model it is checked on")
    e.add_argument(
        "--scenario", default="paper-rotor", metavar="NAME|FILE.toml", help="the base scenario (default: paper-rotor)"
    )
    e.add_argument("--kind", default="prbs", help="prbs (default) or multisine")
    e.add_argument(
        "--hold",
        type=float,
        default=0.5,
        metavar="S",
        help="PRBS clock / multisine band edge 1/(2 hold) (default 0.5 s)",
    )
    e.add_argument(
        "--amplitude", type=float, default=0.5, metavar="FRACTION", help="of the voltage limit, at most (default 0.5)"
    )
    e.add_argument("--seed", type=int, default=0, help="the random stream (default 0)")
    e.add_argument(
        "--pitch-range", type=float, default=1.0, metavar="RAD", help="largest pitch excursion allowed (default 1.0)"
    )
    e.add_argument(
        "--yaw-range", type=float, default=2.0, metavar="RAD", help="largest yaw excursion allowed (default 2.0)"
    )

    sc = sub.add_parser("scenarios", help="list the built-in scenarios, or print one as TOML")
    sc.add_argument("--show", metavar="NAME|FILE.toml", help="print this scenario, fully resolved, as TOML")
    return p


def _outputs(args, names: tuple[tuple[str, str], ...], inputs: list[tuple[str, str | None]]) -> dict[str, Output]:
    """The command's output files, each checked and reserved before the run (module outputs)."""
    outs = {attr: Output(getattr(args, attr), option) for attr, option in names if getattr(args, attr) is not None}
    check_distinct(list(outs.values()), inputs)
    return outs


def _scenario_from_args(args):
    overrides = [parse_assignment(a) for a in args.set]
    if getattr(args, "plant", None) is not None:
        overrides.append({"plant": {"kind": args.plant}})
    if args.model is not None:
        overrides.append({"plant": {"model": args.model}})
    if args.actuation is not None:
        overrides.append({"plant": {"actuation": args.actuation}})
    if args.duration is not None:
        overrides.append({"run": {"duration": args.duration}})
    if getattr(args, "controller", None) is not None:
        overrides.append({"controller": {"kind": args.controller}})
    return load(args.scenario, overrides)


def _read_by(spec: str, scenario=None) -> list[tuple[str, str | None]]:
    """Every file a run reads for its scenario — the scenario file and its reference CSVs — by option:
    no output may name one of them."""
    files = [("--scenario", _scenario_file(spec))]
    if scenario is not None:
        for axis in ("yaw", "pitch"):
            ref = getattr(scenario.reference, axis)
            files.append((f"reference.{axis}.file", ref.file or None))
    return files


def _replay_length(scenario, inputs, args):
    """An open-loop replay runs as long as its inputs (the scenario's own length is a closed loop's):
    --duration may shorten it, never stretch the last voltages over time the file does not cover (a file
    of one row is a constant input: held for the scenario's length)."""
    if len(inputs.t) < 2:  # one row: a constant input, held for the scenario's (or --duration's) length
        return scenario
    dt = scenario.run.control_period
    # each row holds until the next, the last for the file's own last interval (a log's sample)
    end = float(inputs.t[-1]) + (float(inputs.t[-1]) - float(inputs.t[-2]))
    span = math.ceil(end / dt - 1e-9) * dt
    if args.duration is None:
        return override(scenario, {"run": {"duration": span}})
    if args.duration > span + 1e-9:
        raise InputError(
            "--duration", f"{args.duration:g} s is longer than {args.inputs} ({span:g} s): its last voltages would "
            f"be held for the rest; give at most {span:g} s",
        )  # fmt: skip
    return scenario


def _excursions(tr) -> dict:
    """Each angle's start, end, minimum and maximum over an open-loop run [rad]."""
    out = {}
    for axis in ("yaw", "pitch"):
        x = np.asarray(tr[axis], dtype=float)
        out[axis] = {"start": float(x[0]), "end": float(x[-1]), "min": float(np.min(x)), "max": float(np.max(x))}
    return out


def _same_file(path: str):
    """A file's identity (device, inode), or its resolved path where it cannot be read: two spellings of
    one file are equal."""
    try:
        st = os.stat(path)
        return (st.st_dev, st.st_ino)
    except OSError:
        return os.path.realpath(path)


def _scenario_file(spec: str) -> str | None:
    return spec if Path(spec).is_file() else None


def _print_json(obj) -> None:
    print(json.dumps(json_safe(obj), indent=2, allow_nan=False))


def cmd_simulate(args) -> int:
    scenario = _scenario_from_args(args)
    inputs = read_inputs(args.inputs) if args.inputs is not None else None
    if inputs is not None:
        scenario = _replay_length(scenario, inputs, args)
    validate(scenario, inputs)
    plant = make_plant(scenario)  # the heavy imports and MuJoCo's compiler run before any output is reserved
    recording = args.rrd is not None or args.serve is not None or args.connect is not None or args.spawn
    if args.plot is not None:
        from .figures import require

        require()
    outs = _outputs(
        args,
        (("out", "--out"), ("csv", "--csv"), ("rrd", "--rrd"), ("plot", "--plot")),
        [("--inputs", args.inputs), *_read_by(args.scenario, scenario)],
    )
    recorder = None
    if recording:
        from .recorder_process import RecorderProcess  # rerun is imported by the child, never here

        recorder = RecorderProcess(
            rrd=outs.get("rrd"), serve_port=args.serve, bind=args.bind, connect=args.connect, spawn=args.spawn
        )
    try:
        tr = simulate(scenario, inputs=inputs, plant=plant, recorder=recorder, spill_dir=_spill_dir(outs))
        if "out" in outs:
            outs["out"].write(tr.write_npz, binary=True)
        if "csv" in outs:
            outs["csv"].write(tr.write_csv, binary=False)
        if "plot" in outs:
            from .figures import run_figure

            png = run_figure(tr, f"{scenario.name}: {tr.meta['plant']['plant']}, {scenario.plant.actuation}")
            outs["plot"].write(lambda f: f.write(png), binary=True)
        if recorder is not None and recorder.url is None:
            recorder.close()  # it was closing while the files above were written
    except BaseException:
        if recorder is not None:
            recorder.abort()
        raise
    # open loop no reference applies: the angles' excursions, not tracking metrics against set-points
    metrics = summary(tr) if inputs is None else None
    excursions = _excursions(tr) if inputs is not None else None
    unit = tr.meta["plant"]["input_unit"]
    if args.json:
        _print_json(
            {
                "scenario": scenario.name,
                "plant": tr.meta["plant"]["plant"],
                "actuation": scenario.plant.actuation,
                "mode": tr.meta["mode"],
                "steps": len(tr),
                "diverged": tr.diverged,
                "metrics": metrics,
                **({"excursions": excursions} if excursions is not None else {}),
            }
        )
    else:
        print(
            f"scenario {scenario.name}: plant {tr.meta['plant']['plant']}, actuation "
            f"{scenario.plant.actuation}, {tr.meta['mode']}, {len(tr)} steps of "
            f"{scenario.run.control_period:g} s"
        )
        if metrics is not None:
            print(format_table(metrics, unit))
        else:
            print(f"{'open loop [rad]':<16}{'start':>10}{'end':>10}{'min':>10}{'max':>10}")
            for axis, e in excursions.items():
                print(f"{axis:<16}" + "".join(f"{e[k]:>10.4g}" for k in ("start", "end", "min", "max")))
    code = 0
    if tr.diverged:
        files = ", ".join(o.path for o in outs.values())
        kept = f"kept {len(tr)} steps in {files}" if files else f"{len(tr)} steps computed, none saved (no --out/--csv)"
        print(f"{PROG}: {_diverged_text(tr.diverged)}; {kept}", file=sys.stderr)
        code = EXIT_DIVERGED
    if recorder is not None and recorder.url is not None:
        _serve_until_interrupted(recorder)
    return code


def _spill_dir(outs: dict[str, Output]) -> str:
    """Where a long run's rows wait for their files: beside the first output file, else the temp directory."""
    for o in outs.values():
        if not o.through:
            return os.path.dirname(o.final)
    return tempfile.gettempdir()


def _diverged_text(d: dict) -> str:
    reason = d["reason"]
    return reason if reason.startswith("the plant failed") else f"run diverged at t = {d['time']:.6g} s: {reason}"


def _serve_until_interrupted(recorder) -> None:
    try:  # from the announcement on: a Ctrl-C right after it is the expected way to stop
        print(
            f"{PROG}: serving the recording at {recorder.url} (open it with `rerun --connect {recorder.url}`); "
            "Ctrl-C to stop",
            file=sys.stderr,
            flush=True,
        )
        threading.Event().wait()
    except (KeyboardInterrupt, Interrupted):
        pass
    finally:
        recorder.close()


def cmd_compare(args) -> int:
    from .compare import PROFILES, compare, compare_models, read_measured

    profiles = _profiles_and_tolerance(args, PROFILES)
    if args.models is not None:
        return _compare_models(args, compare_models, read_measured, profiles)
    plants = None if args.plants is None else tuple(p.strip() for p in args.plants.split(",") if p.strip())
    for p in plants or ():
        if p not in PLANTS:
            raise InputError("--plants", f"unknown plant {p!r}; allowed: {', '.join(PLANTS)}")
    if plants is not None and len(set(plants)) != len(plants):
        raise InputError("--plants", "name each plant once")
    scenario = _scenario_from_args(args)
    if plants and "second-order" in plants and scenario.plant.actuation != "torque":
        raise InputError("--plants", "the second-order plant takes accelerations; compare it in torque actuation")
    scenario, inputs, measured, outs = _comparison_files(args, scenario, read_measured)
    result = compare(
        scenario,
        plants=plants,
        profiles=profiles,
        inputs=inputs,
        closed_loop=not args.no_closed_loop,
        measured=measured,
        tolerance=args.tolerance,
    )
    return _report_comparison(args, outs, result, scenario, "plant")


def cmd_models(args) -> int:
    from .trms import MODELS
    from .trms.base import characteristics, format_characteristics

    table = [characteristics(model) for model in MODELS.values()]
    if args.json:
        _print_json({"models": table})
    else:
        print(format_characteristics(table, MODELS))
    return 0


def _profiles_and_tolerance(args, allowed: tuple[str, ...]) -> tuple[str, ...]:
    """The comparison's profiles (``none`` for none), each one allowed, and a positive finite tolerance; with
    --inputs the comparison is of those inputs alone unless --profiles or --closed-loop add more."""
    if args.profiles is None:  # the user's own inputs are what was asked; else all the profiles
        args.profiles = "none" if args.inputs else ",".join(allowed)
    if args.inputs and not args.closed_loop:
        args.no_closed_loop = True  # the closed loop with --inputs only where asked (--closed-loop)
    profiles = () if args.profiles.strip() == "none" else tuple(p.strip() for p in args.profiles.split(","))
    for p in profiles:
        if p not in allowed:
            raise InputError("--profiles", f"unknown profile {p!r}; allowed: {', '.join(allowed)}, or none")
    if not (args.tolerance > 0 and math.isfinite(args.tolerance)):
        raise InputError("--tolerance", f"must be a positive number of radians, got {args.tolerance}")
    return profiles


def _comparison_files(args, scenario, read_measured):
    """A comparison's --inputs and --measured, read, and its outputs reserved (none naming an input); the
    scenario as long as the inputs where they are given (_replay_length)."""
    inputs = read_inputs(args.inputs) if args.inputs else None
    if inputs is not None:
        scenario = _replay_length(scenario, inputs, args)
    measured = read_measured(args.measured) if args.measured else None
    if args.plot is not None:
        from .figures import require

        require()
    outs = _outputs(
        args,
        (("report", "--report"), ("rrd", "--rrd"), ("plot", "--plot")),
        [("--inputs", args.inputs), ("--measured", args.measured), *_read_by(args.scenario, scenario)],
    )
    return scenario, inputs, measured, outs


def _compare_models(args, compare_models, read_measured, profiles: tuple[str, ...]) -> int:
    models = tuple(m.strip() for m in args.models.split(",") if m.strip())
    # a comparison of models fixes the plant (analytic), the actuation (rotor) and the model per trace
    for option in ("model", "actuation"):
        if getattr(args, option) is not None:
            raise InputError(f"--{option}", "goes with a comparison of plants, not of models (--models)")
    overrides = [parse_assignment(a) for a in args.set]
    if args.duration is not None:
        overrides.append({"run": {"duration": args.duration}})
    scenario = load(args.scenario, overrides)
    scenario, inputs, measured, outs = _comparison_files(args, scenario, read_measured)
    plants = ("analytic",) if args.plants is None else tuple(p.strip() for p in args.plants.split(",") if p.strip())
    for p in plants:
        if p not in PLANTS:
            raise InputError("--plants", f"unknown plant {p!r}; allowed: {', '.join(PLANTS)}")
    result = compare_models(
        scenario,
        models,
        profiles=profiles,
        closed_loop=not args.no_closed_loop,
        tolerance=args.tolerance,
        plants=plants,
        inputs=inputs,
        measured=measured,
    )
    return _report_comparison(args, outs, result, scenario, "model")


def _report_comparison(args, outs, result, scenario, compared: str) -> int:
    """The comparison's files, its table or JSON, and a line per diverged run (exit 3)."""
    from .compare import format_markdown, format_table

    if "report" in outs:
        outs["report"].write_text(format_markdown(result, scenario))
    if "rrd" in outs:
        from .recording import record_comparison

        record_comparison(outs["rrd"], result, scenario)
    if "plot" in outs:
        from .figures import comparison_figure

        png = comparison_figure(result, f"{scenario.name}: {compared}s compared")
        outs["plot"].write(lambda f: f.write(png), binary=True)
    if args.json:
        _print_json(result.to_json())
    else:
        print(format_table(result))
    failed = result.diverged()
    for case, label, d in failed:
        print(f"{PROG}: {case}, {compared} {label}: {_diverged_text(d)}", file=sys.stderr)
    return EXIT_DIVERGED if failed else 0


def cmd_sweep(args) -> int:
    from .campaign import sweep

    result = sweep(
        args.campaign,
        args.out,
        engine_name=args.engine,
        workers=args.workers,
        address=args.address,
        quiet=args.quiet,
        cases=args.cases,
    )
    if not args.quiet:
        for e in result.summary:
            lo, hi = e["success_interval"]
            print(
                f"{e['label']}: {e['successes']}/{e['runs']} succeeded, {100 * e['success_rate']:.1f} % "
                f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f}), {e['diverged']} diverged, {e['refused']} refused"
            )
        written = [n for n in ("cases.parquet", "summary.md", "summary.png", "worst.rrd") if (result.out / n).exists()]
        print(f"results in {result.out}: {', '.join(written)}")
    return 0


def cmd_tune(args) -> int:
    from .campaign.tune import tune

    r = tune(args.campaign, args.fields, args.budget, args.out, seed=args.seed, held_out_seed=args.held_out_seed,
             quiet=args.quiet, also=tuple(args.also), cases=args.cases, engine=args.engine, address=args.address,
             workers=args.workers, optimizer=args.optimizer)  # fmt: skip
    if not args.quiet:
        for name, (success, _) in (("training", r.training["tuned"]), ("held-out", r.held_out["tuned"])):
            base = (r.training if name == "training" else r.held_out)["base"][0]
            print(f"{name} draws: {100 * success:.1f} % succeeded tuned, {100 * base:.1f} % with the base values")
        print(", ".join(f"{k} = {v:.6g}" for k, v in r.tuned.items()))
        print(f"results in {r.out}: tuned.toml, report.md, evaluations.jsonl")
    return 0


def cmd_bench(args) -> int:
    from .bench import DEFAULT_BUDGET, DEFAULT_HELD_OUT_CASES, DEFAULT_MUJOCO_CASES, bench

    def names(text):
        return None if text is None else [n.strip() for n in text.split(",") if n.strip()]

    bench(args.out, controllers=names(args.controllers), tasks=names(args.tasks), seeds=args.seeds,
          budget=DEFAULT_BUDGET if args.budget is None else args.budget,
          held_out_cases=DEFAULT_HELD_OUT_CASES if args.held_out_cases is None else args.held_out_cases,
          cases=args.cases, quiet=args.quiet, workers=args.workers,
          mujoco_cases=DEFAULT_MUJOCO_CASES if args.mujoco_cases is None else args.mujoco_cases,
          engine=args.engine, address=args.address, optimizer=args.optimizer)  # fmt: skip
    if not args.quiet:
        print(f"results in {args.out}: leaderboard.md, leaderboard.png, tunings/, judged/")
    return 0


def cmd_fit(args) -> int:
    from .fit import fit
    from .fit.report import figure, fitted_scenario_toml, is_fit_figure, markdown
    from .fit.solve import correlated_pairs

    if len(args.inputs) != len(args.measured):
        raise InputError(
            "--measured", f"give one per --inputs: {len(args.inputs)} inputs, {len(args.measured)} measured"
        )
    pairs = list(zip(args.inputs, args.measured))
    files = [("--inputs", u) for u in args.inputs] + [("--measured", y) for y in args.measured]
    if args.validate:
        files += [("--validate", v) for v in args.validate]
        fitted = {(_same_file(u), _same_file(y)) for u, y in pairs}
        if (_same_file(args.validate[0]), _same_file(args.validate[1])) in fitted:
            raise InputError(
                "--validate", f"{args.validate[0]} {args.validate[1]} is one of the fitted experiments: a validation "
                "is data the fit did not see",
            )  # fmt: skip
    files += [("--bounds", args.bounds), *_read_by(args.scenario, load(args.scenario))]
    names = [("out", "--out"), ("report", "--report")]
    outs = _outputs(args, tuple(names), files)
    if "report" in outs:
        png = str(Path(args.report).with_suffix(".png"))
        if os.path.isfile(png) and not is_fit_figure(png):
            raise InputError(
                "--report", f"its figure {png} exists and is not one of fit's figures: it would be overwritten; "
                "move it, or give the report another name",
            )  # fmt: skip
        outs["figure"] = Output(png, "--report (its figure)")
        check_distinct(list(outs.values()), files)
    from tqdm import tqdm

    quiet = True if args.quiet or args.json else None  # None: a bar only on a terminal
    with tqdm(unit="run", desc="fit", file=sys.stderr, disable=quiet, dynamic_ncols=True) as bar:
        result = fit(
            pairs,
            model=args.model,
            plant=args.plant,
            params=args.params,
            bounds=args.bounds,
            validate=tuple(args.validate) if args.validate else None,
            scenario=args.scenario,
            max_iterations=args.max_iterations,
            starts=args.starts,
            friction=args.friction,
            progress=lambda n: bar.update(n - bar.n),
        )
    p, f = result.problem, result.fit
    toml = fitted_scenario_toml(p, f, args.plant)
    if "report" in outs:  # everything made first, then written: no half of a fit's files
        held = [result.validation["experiment"]] if result.validation else []
        png = figure(p, f, p.experiments + held)
        text = markdown(result, Path(outs["figure"].path).name)
        outs["figure"].write(lambda fh: fh.write(png), binary=True)
        outs["report"].write_text(text)
    outs["out"].write_text(toml)
    if args.json:
        _print_json(result.to_json())
    else:
        for n, x0, x, h in zip(p.names, p.start, f.x, f.interval):
            bound = "  (at a bound)" if result.at_bound(n) else ""
            print(f"{n:>12} {x0:14.8g} -> {x:14.8g}  +- {h:.3g} (95 %){bound}")
        for b, a in zip(result.before, result.after):
            print(
                f"{b['experiment']}: rms yaw {b['yaw']:.4g} -> {a['yaw']:.4g} rad, "
                f"pitch {b['pitch']:.4g} -> {a['pitch']:.4g} rad"
            )
        noise = result.judged["noise_rms"]
        print(
            f"converged: {'yes' if result.converged else 'no'}; adequate: {'yes' if result.adequate else 'no'} "
            f"(noise estimated {noise['yaw']:.3g} rad yaw, {noise['pitch']:.3g} rad pitch)"
        )
    for w in result.judged["warnings"]:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    for a, b, r in correlated_pairs(p.names, f.correlation):
        print(
            f"{PROG}: warning: {a} and {b} are correlated (r = {r:+.3f}): the data cannot tell them apart",
            file=sys.stderr,
        )
    return 0


def cmd_excite(args) -> int:
    from tqdm import tqdm

    from .fit.excite import TRIALS, design, to_csv

    # an excitation is motor voltages: the model is run in rotor actuation whatever the base scenario's is
    scenario = load(args.scenario, [{"plant": {"model": args.model, "kind": "analytic", "actuation": "rotor"}}])
    outs = _outputs(args, (("out", "--out"),), _read_by(args.scenario, scenario))
    # a bar on a terminal only (disable=None): simulated seconds of at most TRIALS trial runs
    with tqdm(total=TRIALS * args.duration, unit="s", desc="excite (simulated, at most)", file=sys.stderr,
              disable=None, dynamic_ncols=True) as bar:  # fmt: skip
        seq = design(
            scenario,
            args.duration,
            kind=args.kind,
            hold=args.hold,
            amplitude=args.amplitude,
            seed=args.seed,
            pitch_range=args.pitch_range,
            yaw_range=args.yaw_range,
            progress=bar.update,
        )
    outs["out"].write_text(to_csv(seq))
    print(
        f"{args.out}: {len(seq.t)} rows over {args.duration:g} s, "
        f"u_main {min(seq.u_main):.3g}..{max(seq.u_main):.3g} V, "
        f"u_tail {min(seq.u_tail):.3g}..{max(seq.u_tail):.3g} V"
    )
    return 0


def cmd_scenarios(args) -> int:
    if args.show:
        print(shown_toml(load(args.show, option="--show")))
        return 0
    for name in builtin_names():
        print(f"{name:<14} {load(name).description}")
    return 0


def _signal_behind(exc: BaseException | None) -> int | None:
    """The signal that ended the command, also when it arrived inside an import and was re-raised."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, KeyboardInterrupt):
            return signal.SIGINT
        if isinstance(exc, Interrupted):
            return exc.signum
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return None


def _on_signal(signum, _frame):
    raise Interrupted(signum)


@contextlib.contextmanager
def _terminating_signals_raise():
    """SIGTERM and SIGHUP raise Interrupted in the main thread, so that every cleanup runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def main(argv: list[str] | None = None) -> int:
    # numpy's floating-point warnings (a NaN in a diverged run's metrics) would reach stderr as noise:
    # the run's failure is reported once, by the exit code and its one line.
    with _terminating_signals_raise(), np.errstate(all="ignore"):
        try:
            args = build_parser().parse_args(argv)
            if args.command == "simulate":
                return cmd_simulate(args)
            if args.command == "compare":
                return cmd_compare(args)
            if args.command == "models":
                return cmd_models(args)
            if args.command == "sweep":
                return cmd_sweep(args)
            if args.command == "fit":
                return cmd_fit(args)
            if args.command == "tune":
                return cmd_tune(args)
            if args.command == "bench":
                return cmd_bench(args)
            if args.command == "excite":
                return cmd_excite(args)
            return cmd_scenarios(args)
        except InputError as exc:
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except OutputError as exc:
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return EXIT_OUTPUT_FAILED
        except BrokenPipeError:  # stdout closed early (`| head`): stop quietly, as other tools do
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE
        except BaseException as exc:
            signum = _signal_behind(exc)
            if signum is None:
                raise  # a bug: its traceback is the report
            print(f"{PROG}: stopped by {signal.Signals(signum).name}; no output was replaced", file=sys.stderr)
            return 128 + signum
        finally:
            remove_temporaries()


if __name__ == "__main__":
    sys.exit(main())
