"""``smpid-mujoco bench``: every controller tuned by one protocol on the tasks of bench/tasks.py, judged on
fresh draws by several criteria, into a leaderboard (docs/bench.md).

The protocol, the same for every controller (fair by construction):

- each controller is tuned over its own declared settings (``tuning`` of its class: field -> bounds) with
  the same budget of closed-loop runs, from no start: CMA-ES's search begins at the centre of the bounds
  (each field in its own scale, a log one where the bounds span more than a decade), for every controller
  (no controller's defaults are among the candidates);
- the optimiser is tune's CMA-ES (campaign/tune.py; ``optimizer`` "differential-evolution" for scipy's,
  whose first generation is then a Latin hypercube over the bounds), run with ``seeds`` seeds (0, 1, ...),
  each a tuning of its own, the spread over seeds reported;
- a tuning stops on the plateau rule — after the first PLATEAU_AFTER of its budget, the best objective so
  far improved by less than PLATEAU_EPS over the last PLATEAU_GENERATIONS generations — or at the budget
  (the cap, which the leaderboard says was hit);
- it is trained on the task's training draws (each model's campaign, pooled) and judged on fresh draws
  (the same campaigns at seed + HELD_OUT_OFFSET, ``held_out_cases`` per model) by the criteria of
  :data:`CRITERIA`;
- the final column: of each controller's seeds, the one whose tuning ended with the lowest training
  objective (chosen before any judging) is judged again on each model's MuJoCo form, on the first
  ``mujoco_cases`` of those fresh draws per model.

DIR gets ``bench.json`` (what was asked and the code's versions: a bench resumed into DIR must be the same),
``tunings/<task>/<controller>/seed-<k>/`` (each tuning's own directory: its evaluations, report, tuned
scenario — a stopped bench resumes each tuning where it stood), ``judged/<task>/<controller>/seed-<k>.json``
(the tuned values' criteria on the held-out draws, written when done), ``judged/<task>/<controller>/mujoco.json``
(the final column's), ``leaderboard.md`` and
``leaderboard.png``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import re
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .. import registry
from ..errors import InputError
from ..outputs import Output, json_safe
from .tasks import TASKS, campaigns

PLATEAU_EPS = 1e-3  # objective units (the failure rate, plus the IAE tie-break worth less than one run)
PLATEAU_GENERATIONS = 6
# the rule applies from this share of the budget's generations on: a first stretch in which nothing succeeds
# (the objective flat at failure) is not a plateau, and a hard-to-tune controller gets its search
PLATEAU_AFTER = 1 / 3
HELD_OUT_OFFSET = 1000  # the held-out draws' seed: each campaign's seed plus this
DEFAULT_BUDGET = 3000  # closed-loop runs per tuning (the cap)
DEFAULT_HELD_OUT_CASES = 16  # per model
# per model, the final column's: each identified model's MuJoCo form is serial (6-12 s a run of 30-40 s here)
DEFAULT_MUJOCO_CASES = 2
ENGINES = ("local", "dask")  # where the tunings run: a pool of worker processes here, or a Dask cluster

# the criteria per tuned configuration on its held-out runs (pooled over the models): name -> (unit, doc)
CRITERIA = {
    "success": ("%", "runs meeting the task's rule (tolerance from settle_by on, unsaturated last second)"),
    "success_2x": ("%", "runs meeting it at twice the tolerance"),
    "iae": ("rad*s", "median over runs of yaw's plus pitch's integral of |error| (from a divergence on: pi rad)"),
    "settling": ("s", "median time from which both axes stay within the tolerance (a run that never does: inf)"),
    "effort": ("V", "median of yaw's plus pitch's RMS motor voltage"),
    "variation": ("V/s", "median of both voltages' total variation per second (chattering's size)"),
    "saturated": ("%", "mean share of the run each motor spent saturated"),
}
HIGHER_IS_BETTER = {"success", "success_2x"}


def slug(name: str) -> str:
    """A controller's name as a directory name ("pkg.mod:Name" -> "pkg.mod_Name")."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def fields_of(kind: str, option: str = "--controllers") -> str:
    """The tuning space that ``kind``'s class declares, as tune's ``--fields`` text."""
    try:
        cls = registry.load(kind)
    except InputError as exc:
        raise InputError(option, str(exc).removeprefix(f"{registry.KIND}: ")) from None
    tuning = getattr(cls, "tuning", None) or {}
    if not tuning:
        raise InputError(option, f"{kind} declares no tuning space: give its class a tuning = "
                         "{field: (low, high)} (docs/controllers.md)")  # fmt: skip
    return ",".join(f"{name}={low!r}:{high!r}" for name, (low, high) in tuning.items())


def task_campaigns(task: str, kind: str, cases: int | None = None, seed_offset: int = 0):
    """``task``'s campaigns (one per model) with ``kind`` selected, ``cases`` draws per model (None: the
    task's), at each campaign's seed plus ``seed_offset``."""
    out = []
    for c in campaigns(task):
        c = dataclasses.replace(c, fixed={**c.fixed, "controller.kind": kind}, seed=c.seed + seed_offset)
        out.append(c if cases is None else dataclasses.replace(c, cases=cases))
    return out


def judge(task: str, kind: str, values: dict, held_out_cases: int, plant: str = "analytic") -> dict:
    """The criteria (CRITERIA) of ``kind`` with ``values`` laid over each campaign's [set], on the task's
    held-out draws, on each model's ``plant`` form: {criterion: value, "runs": n}."""
    from ..campaign.run import run_rows

    rows, durations = [], []
    for c in task_campaigns(task, kind, held_out_cases, HELD_OUT_OFFSET):
        c = dataclasses.replace(c, fixed={**c.fixed, **values, "plant.kind": plant})
        rows += run_rows(c, range(c.runs), batch=True)
        durations += [float(c.fixed["run.duration"])] * c.runs
    return criteria(rows, durations)


def criteria(rows: list[dict], durations: list[float]) -> dict:
    """CRITERIA of a list of campaign rows (campaign/run.py's columns); ``durations`` each run's length."""

    from ..campaign.tune import run_iae

    def total(r: dict, metric: str, failed: float) -> float:
        v = [r.get(f"{a}.{metric}") for a in ("yaw", "pitch")]
        return failed if any(x is None or not math.isfinite(x) for x in v) else float(sum(v))

    n = len(rows)
    return {
        "runs": n,
        "success": 100.0 * sum(bool(r["success"]) for r in rows) / n,
        "success_2x": 100.0 * sum(bool(r["success_2x"]) for r in rows) / n,
        "iae": float(np.median([run_iae(r, d) for r, d in zip(rows, durations)])),
        "settling": float(
            np.median([math.inf if r.get("settling_time") is None else r["settling_time"] for r in rows])
        ),  # fmt: skip
        "effort": float(np.median([total(r, "rms_control", math.inf) for r in rows])),
        "variation": float(np.median([total(r, "total_variation", math.inf) for r in rows])),
        "saturated": 100.0 * float(np.mean([total(r, "saturated_fraction", 2.0) / 2.0 for r in rows])),
    }


def plateau_after(fields: str, pooled: list, budget: int) -> int:
    """The generation from which the plateau rule applies: PLATEAU_AFTER of the budget's (tune's
    generation: max(5, 3 d) candidates x the pooled campaigns' runs)."""
    d = len([f for f in fields.split(",") if f])
    generations = budget // sum(c.runs for c in pooled) // max(5, 3 * d)
    return int(PLATEAU_AFTER * generations)


def judged_path(out: Path, task: str, kind: str, seed: int | None = None) -> Path:
    """Where a tuning's judged record goes (``seed`` None: the controller's MuJoCo re-judging)."""
    return out / "judged" / task / slug(kind) / ("mujoco.json" if seed is None else f"seed-{seed}.json")


def chosen_seed(judged: list[dict]) -> int:
    """The seed whose tuning ended with the lowest training objective (ties: the first) — what a user who
    ran the seeds would keep, chosen without the held-out draws."""
    return min(range(len(judged)), key=lambda s: (judged[s]["best_objective"][-1], s))


def write_record(path: Path, record: dict) -> dict:
    path.parent.mkdir(parents=True, exist_ok=True)
    Output(path, "--out").write_text(json.dumps(json_safe(record), indent=1, allow_nan=False))
    return json.loads(path.read_text())  # as a resumed bench reads it (None for what never settles)


def rejudge_on_mujoco(out: Path, task: str, kind: str, seed: int, values: dict, cases: int) -> dict:
    """The final column: ``values`` (seed ``seed``'s tuning) judged on each model's MuJoCo form, on the
    first ``cases`` held-out draws per model; written to out/judged/.../mujoco.json (a pool worker's task)."""
    record = {"task": task, "controller": kind, "seed": seed, "tuned": values,
              "held_out": judge(task, kind, values, cases, plant="mujoco")}  # fmt: skip
    return write_record(judged_path(out, task, kind), record)


def tune_and_judge(out: Path, task: str, kind: str, seed: int, fields: str, budget: int, cases: int | None,
                   held_out_cases: int, optimizer: str = "cma-es") -> dict:  # fmt: skip
    """One tuning of the protocol (module docstring) into out/tunings/..., judged on the held-out draws;
    its record, written to out/judged/... (a pool worker's task)."""
    from ..campaign.tune import tune

    pooled = task_campaigns(task, kind, cases)
    r = tune(pooled[0], fields, budget, out / "tunings" / task / slug(kind) / f"seed-{seed}", seed=seed,
             held_out_seed=pooled[0].seed + HELD_OUT_OFFSET, quiet=True, also=tuple(pooled[1:]), start=False,
             plateau=(PLATEAU_EPS, PLATEAU_GENERATIONS, plateau_after(fields, pooled, budget)),
             optimizer=optimizer)  # fmt: skip
    runs = sum(c.runs for c in pooled)
    curve, best = [], math.inf
    for e in r.evaluations:
        best = min(best, e["objective"])
        curve.append(best)
    done = {"task": task, "controller": kind, "seed": seed, "tuned": r.tuned, "stopped": r.stopped,
            "runs": len(r.evaluations) * runs, "runs_per_evaluation": runs, "best_objective": curve,
            "held_out": judge(task, kind, r.tuned, held_out_cases)}  # fmt: skip
    return write_record(judged_path(out, task, kind, seed), done)


def default_controllers(task: str) -> tuple[list[str], dict[str, str]]:
    """The built-in controllers that run as lanes (the default set) and, for each left out, why: a serial
    controller's tuning of DEFAULT_BUDGET runs takes hours here (MPC: about 9 s a run)."""
    from ..campaign.engines import not_lanes

    kept, left = [], {}
    for k in registry.CONTROLLERS:
        reason = not_lanes(task_campaigns(task, k)[0])
        (left.__setitem__(k, reason) if reason else kept.append(k))
    return kept, left


def seen_by_workers(client, path: Path) -> None:
    """That every worker of ``client``'s cluster reads ``path`` as this process does (the bench's
    directory on a file system they share), else an InputError naming the first that does not."""
    path = path.resolve()
    here = path.read_bytes()
    for worker, there in client.run(_read_or_none, str(path)).items():
        if there != here:
            raise InputError("--address", f"the Dask worker {worker} does not see {path.parent} as this machine "
                             "does: bench --engine dask needs DIR on a file system its workers share")  # fmt: skip


def _read_or_none(path: str) -> bytes | None:
    try:
        return Path(path).read_bytes()
    except OSError:
        return None


def bench(
    out: str | os.PathLike,
    controllers: list[str] | None = None,
    tasks: list[str] | None = None,
    seeds: int = 3,
    budget: int = DEFAULT_BUDGET,
    held_out_cases: int = DEFAULT_HELD_OUT_CASES,
    cases: int | None = None,
    quiet: bool = False,
    workers: int | None = None,
    mujoco_cases: int = DEFAULT_MUJOCO_CASES,
    engine: str = "local",
    address: str | None = None,
    optimizer: str = "cma-es",
) -> dict:
    """Run the protocol of the module docstring into ``out`` (resuming what is there) and write the
    leaderboard; returns {task: {controller: [each seed's record]}}. ``controllers`` None: every built-in
    controller that runs as lanes (those left out are said, with why, before it starts). ``workers``:
    tunings at once, each in a worker process (default: one per core; 1: in this process, one after
    another) — the same table. ``mujoco_cases``: the final column's draws per model (0: no column).
    ``engine`` "dask": each tuning and each MuJoCo judging a task of a Dask cluster — the scheduler at
    ``address``, whose workers must see ``out`` at the same path (a shared file system: each tuning writes
    its own directory there, as here), or without one a local cluster of ``workers`` processes — the same
    table. ``optimizer``: every tuning's (campaign.tune.OPTIMIZERS)."""
    from ..campaign.sweep import versions
    from ..campaign.tune import OPTIMIZERS, check_asked

    tasks = list(TASKS) if tasks is None else list(tasks)
    for t in tasks:
        if t not in TASKS:
            raise InputError("--tasks", f"{t!r} is no task; allowed: {', '.join(TASKS)}")
    left: dict[str, str] = {}
    if controllers is None:
        controllers, left = default_controllers(tasks[0])
    controllers = list(controllers)
    if not controllers or len(set(controllers)) != len(controllers):
        raise InputError("--controllers", "name each controller once, at least one")
    for name, v, low in (
        ("--seeds", seeds, 1),
        ("--budget", budget, 1),
        ("--held-out-cases", held_out_cases, 1),
        ("--workers", 1 if workers is None else workers, 1),
        ("--mujoco-cases", mujoco_cases, 0),
    ):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise InputError(name, f"must be a whole number >= {low}; got {v!r}")
    if optimizer not in OPTIMIZERS:
        raise InputError("--optimizer", f"must be one of {', '.join(OPTIMIZERS)}; got {optimizer!r}")
    if engine not in ENGINES:
        raise InputError("--engine", f"must be one of {', '.join(ENGINES)}; got {engine!r}")
    if address is not None and engine != "dask":
        raise InputError("--address", "is a Dask scheduler's: give it with --engine dask")
    if address is not None:
        from ..campaign.engines import check_address

        address = check_address(address)
    spaces = {k: fields_of(k) for k in controllers}  # every name resolves and declares a space, before any run
    out = Path(out)
    if engine == "dask":  # a worker's working directory is its own
        out = out.resolve()
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    asked = {"controllers": controllers, "tasks": tasks, "seeds": seeds, "budget": budget,
             "held_out_cases": held_out_cases, "cases": cases, "mujoco_cases": mujoco_cases, "tuning": spaces,
             "plateau": [PLATEAU_EPS, PLATEAU_GENERATIONS, PLATEAU_AFTER], "optimizer": optimizer,
             "versions": versions()}  # fmt: skip
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("--out", f"cannot make {out}: {exc.strerror}") from None
    check_asked(out / "bench.json", asked, "bench")
    from ..campaign.engines import not_lanes

    if not quiet:
        for k, reason in left.items():
            why = reason.split(":")[0]
            print(f"smpid-mujoco: {k} left out of the default set ({why}: a tuning of {budget} runs would "
                  "take hours here); name it in --controllers to run it", file=sys.stderr)  # fmt: skip
        for k in controllers:  # said before it starts: these tunings run serially
            reason = not_lanes(task_campaigns(tasks[0], k)[0])
            if reason:
                print(f"smpid-mujoco: {reason.replace('on the process pool', 'in this process')}", file=sys.stderr)
    results: dict = {t: {k: [None] * seeds for k in controllers} for t in tasks}
    mujoco: dict = {t: {} for t in tasks}
    calls = []
    for t in tasks:
        for k in controllers:
            for s in range(seeds):
                path = judged_path(out, t, k, s)
                if path.exists():  # judged by an earlier bench into DIR (the same bench: bench.json)
                    results[t][k][s] = json.loads(path.read_text())
                else:
                    args = (out, t, k, s, spaces[k], budget, cases, held_out_cases, optimizer)
                    calls.append(((t, k, s), tune_and_judge, args))
            if mujoco_cases and judged_path(out, t, k).exists():
                mujoco[t][k] = json.loads(judged_path(out, t, k).read_text())
    rejudge = len(tasks) * len(controllers) if mujoco_cases else 0
    bar = None
    if not quiet:
        from tqdm import tqdm

        total = len(tasks) * len(controllers) * seeds + rejudge
        done = total - len(calls) - (rejudge - sum(map(len, mujoco.values())))
        bar = tqdm(total=total, initial=done, unit="job", desc="bench (tunings, then MuJoCo)")

    def run(jobs: list) -> Iterator[tuple]:
        if client is not None:
            from ..campaign.engines import dask_calls

            return dask_calls(jobs, key="bench", client=client)
        if workers == 1 or len(jobs) <= 1:
            return ((key, function(*args)) for key, function, args in jobs)
        from ..campaign.engines import _pool

        return _pool(jobs, workers)

    client, cluster = None, contextlib.ExitStack()
    try:
        if engine == "dask" and (calls or rejudge > sum(map(len, mujoco.values()))):  # (a cluster if work is left)
            from ..campaign.engines import dask_client

            client = cluster.enter_context(dask_client(workers, address))
            seen_by_workers(client, out / "bench.json")
        for (t, k, s), record in run(calls):
            results[t][k][s] = record
            if bar is not None:
                bar.update(1)
        if mujoco_cases:  # the final column, once every seed of a controller is tuned
            again = []
            for t in tasks:
                for k in controllers:
                    if k not in mujoco[t]:
                        s = chosen_seed(results[t][k])
                        again.append(((t, k), rejudge_on_mujoco, (out, t, k, s, results[t][k][s]["tuned"],
                                                                   mujoco_cases)))  # fmt: skip
            for (t, k), record in run(again):
                mujoco[t][k] = record
                if bar is not None:
                    bar.update(1)
    except BaseException:
        # a stopped bench keeps every finished tuning and each tuning's evaluations (resumed next time);
        # the temporaries a killed worker left are removed
        for part in (*out.glob("tunings/**/.*.part"), *out.glob("judged/**/.*.part")):
            part.unlink(missing_ok=True)
        raise
    finally:
        cluster.close()
        if bar is not None:
            bar.close()
    from .leaderboard import figure, leaderboard

    Output(out / "leaderboard.md", "--out").write_text(leaderboard(results, asked, mujoco))
    figure(results, out / "leaderboard.png")
    return results
