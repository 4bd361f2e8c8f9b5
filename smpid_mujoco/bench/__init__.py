"""``smpid-mujoco bench``: every controller tuned by one protocol on the tasks of bench/tasks.py, judged on
fresh draws by several criteria, into a leaderboard (docs/bench.md).

The protocol, the same for every controller (fair by construction):

- each controller is tuned over its own declared settings (``tuning`` of its class: field -> bounds) with
  the same budget of closed-loop runs, from no start: the first generation is a Latin hypercube over the
  bounds alone, for every controller (no controller's defaults are among the candidates);
- the optimiser is scipy's differential evolution (campaign/tune.py), run with ``seeds`` seeds (0, 1, ...),
  each a tuning of its own, the spread over seeds reported;
- a tuning stops on the plateau rule — after the first PLATEAU_AFTER of its budget, the best objective so
  far improved by less than PLATEAU_EPS over the last PLATEAU_GENERATIONS generations — or at the budget
  (the cap, which the leaderboard says was hit);
- it is trained on the task's training draws (each model's campaign, pooled) and judged on fresh draws
  (the same campaigns at seed + HELD_OUT_OFFSET, ``held_out_cases`` per model) by the criteria of
  :data:`CRITERIA`.

DIR gets ``bench.json`` (what was asked and the code's versions: a bench resumed into DIR must be the same),
``tunings/<task>/<controller>/seed-<k>/`` (each tuning's own directory: its evaluations, report, tuned
scenario — a stopped bench resumes each tuning where it stood), ``judged/<task>/<controller>/seed-<k>.json``
(the tuned values' criteria on the held-out draws, written when done), ``leaderboard.md`` and
``leaderboard.png``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import sys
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

# the criteria per tuned configuration on its held-out runs (pooled over the models): name -> (unit, doc)
CRITERIA = {
    "success": ("%", "runs meeting the task's rule (tolerance from settle_by on, unsaturated last second)"),
    "success_2x": ("%", "runs meeting it at twice the tolerance"),
    "iae": ("rad*s", "median over runs of yaw's plus pitch's integral of |error| (a failed run: pi rad held)"),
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


def judge(task: str, kind: str, values: dict, held_out_cases: int) -> dict:
    """The criteria (CRITERIA) of ``kind`` with ``values`` laid over each campaign's [set], on the task's
    held-out draws: {criterion: value, "runs": n}."""
    from ..campaign.run import run_rows

    rows, durations = [], []
    for c in task_campaigns(task, kind, held_out_cases, HELD_OUT_OFFSET):
        c = dataclasses.replace(c, fixed={**c.fixed, **values})
        rows += run_rows(c, range(c.runs), batch=True)
        durations += [float(c.fixed["run.duration"])] * c.runs
    return criteria(rows, durations)


def criteria(rows: list[dict], durations: list[float]) -> dict:
    """CRITERIA of a list of campaign rows (campaign/run.py's columns); ``durations`` each run's length."""

    def total(r: dict, metric: str, failed: float) -> float:
        v = [r.get(f"{a}.{metric}") for a in ("yaw", "pitch")]
        return failed if any(x is None or not math.isfinite(x) for x in v) else float(sum(v))

    n = len(rows)
    kept = [r.get("diverged_time") is None for r in rows]
    return {
        "runs": n,
        "success": 100.0 * sum(bool(r["success"]) for r in rows) / n,
        "success_2x": 100.0 * sum(bool(r["success_2x"]) for r in rows) / n,
        "iae": float(
            np.median([total(r, "iae", d * math.pi) if k else d * math.pi for r, d, k in zip(rows, durations, kept)])
        ),  # fmt: skip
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


def judged_path(out: Path, task: str, kind: str, seed: int) -> Path:
    return out / "judged" / task / slug(kind) / f"seed-{seed}.json"


def tune_and_judge(out: Path, task: str, kind: str, seed: int, fields: str, budget: int, cases: int | None,
                   held_out_cases: int) -> dict:  # fmt: skip
    """One tuning of the protocol (module docstring) into out/tunings/..., judged on the held-out draws;
    its record, written to out/judged/... (a pool worker's task)."""
    from ..campaign.tune import tune

    pooled = task_campaigns(task, kind, cases)
    r = tune(pooled[0], fields, budget, out / "tunings" / task / slug(kind) / f"seed-{seed}", seed=seed,
             held_out_seed=pooled[0].seed + HELD_OUT_OFFSET, quiet=True, also=tuple(pooled[1:]), start=False,
             plateau=(PLATEAU_EPS, PLATEAU_GENERATIONS, plateau_after(fields, pooled, budget)))  # fmt: skip
    runs = sum(c.runs for c in pooled)
    curve, best = [], math.inf
    for e in r.evaluations:
        best = min(best, e["objective"])
        curve.append(best)
    done = {"task": task, "controller": kind, "seed": seed, "tuned": r.tuned, "stopped": r.stopped,
            "runs": len(r.evaluations) * runs, "runs_per_evaluation": runs, "best_objective": curve,
            "held_out": judge(task, kind, r.tuned, held_out_cases)}  # fmt: skip
    path = judged_path(out, task, kind, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    Output(path, "--out").write_text(json.dumps(json_safe(done), indent=1, allow_nan=False))
    return json.loads(path.read_text())  # as a resumed bench reads it (None for what never settles)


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
) -> dict:
    """Run the protocol of the module docstring into ``out`` (resuming what is there) and write the
    leaderboard; returns {task: {controller: [each seed's record]}}. ``workers``: tunings at once, each in
    a worker process (default: one per core; 1: in this process, one after another) — the same table."""
    from ..campaign.sweep import versions
    from ..campaign.tune import check_asked

    controllers = list(registry.CONTROLLERS) if controllers is None else list(controllers)
    tasks = list(TASKS) if tasks is None else list(tasks)
    for t in tasks:
        if t not in TASKS:
            raise InputError("--tasks", f"{t!r} is no task; allowed: {', '.join(TASKS)}")
    if not controllers or len(set(controllers)) != len(controllers):
        raise InputError("--controllers", "name each controller once, at least one")
    for name, v, low in (
        ("--seeds", seeds, 1),
        ("--budget", budget, 1),
        ("--held-out-cases", held_out_cases, 1),
        ("--workers", 1 if workers is None else workers, 1),
    ):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise InputError(name, f"must be a whole number >= {low}; got {v!r}")
    spaces = {k: fields_of(k) for k in controllers}  # every name resolves and declares a space, before any run
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    asked = {"controllers": controllers, "tasks": tasks, "seeds": seeds, "budget": budget,
             "held_out_cases": held_out_cases, "cases": cases, "tuning": spaces,
             "plateau": [PLATEAU_EPS, PLATEAU_GENERATIONS, PLATEAU_AFTER], "versions": versions()}  # fmt: skip
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("--out", f"cannot make {out}: {exc.strerror}") from None
    check_asked(out / "bench.json", asked, "bench")
    from ..campaign.engines import not_lanes

    if not quiet:
        for k in controllers:  # said before it starts: these tunings run serially
            reason = not_lanes(task_campaigns(tasks[0], k)[0])
            if reason:
                print(f"smpid-mujoco: {reason.replace('on the process pool', 'in this process')}", file=sys.stderr)
    jobs = [(t, k, s) for t in tasks for k in controllers for s in range(seeds)]
    results: dict = {t: {k: [None] * seeds for k in controllers} for t in tasks}
    calls = []
    for t, k, s in jobs:
        path = judged_path(out, t, k, s)
        if path.exists():  # judged by an earlier bench into DIR (the same bench: bench.json)
            results[t][k][s] = json.loads(path.read_text())
        else:
            calls.append(((t, k, s), tune_and_judge, (out, t, k, s, spaces[k], budget, cases, held_out_cases)))
    bar = None
    if not quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), initial=len(jobs) - len(calls), unit="tuning", desc="bench")
    try:
        if workers == 1 or len(calls) <= 1:
            finished = ((key, function(*args)) for key, function, args in calls)
        else:
            from ..campaign.engines import _pool

            finished = _pool(calls, workers)
        for (t, k, s), done in finished:
            results[t][k][s] = done
            if bar is not None:
                bar.update(1)
    except BaseException:
        # a stopped bench keeps every finished tuning and each tuning's evaluations (resumed next time);
        # the temporaries a killed worker left are removed
        for part in (*out.glob("tunings/**/.*.part"), *out.glob("judged/**/.*.part")):
            part.unlink(missing_ok=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    from .leaderboard import figure, leaderboard

    Output(out / "leaderboard.md", "--out").write_text(leaderboard(results, asked))
    figure(results, out / "leaderboard.png")
    return results
