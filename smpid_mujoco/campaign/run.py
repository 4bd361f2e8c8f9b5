"""One run of a campaign: its scenario, simulate, and the row of the campaign's table it becomes."""

from __future__ import annotations

import math

import numpy as np

from ..engines.loop import simulate
from ..errors import InputError
from ..summary import AXES, METRICS, summary
from .spec import Campaign, Success

# the columns every row has, after (run, case, grid) and the grid's and [vary]'s fields
METRIC_COLUMNS = tuple(f"{axis}.{m}" for axis, _ in AXES for m in METRICS)
JUDGED_COLUMNS = ("max_error_after_settle", "saturated_last", "success", "steps", "diverged_time", "diverged_reason")


def judge(tr, success: Success, duration: float) -> dict:
    """The campaign's criterion on one run: both axes within ``tolerance`` of their reference from
    ``settle_by`` on, no actuator saturated over the last ``unsaturated_last`` seconds, not diverged."""
    t = tr["t"]
    diverged = tr.diverged
    after = t >= success.settled_from(duration) - 1e-12
    worst = math.inf
    if after.any():
        errors = [np.abs(tr[f"{axis}_ref"][after] - tr[axis][after]) for axis, _ in AXES]
        worst = float(max(e.max() for e in errors))
    last = t >= duration - success.unsaturated_last - 1e-12
    saturated = bool(success.unsaturated_last > 0 and (tr["sat_tail"][last].any() or tr["sat_main"][last].any()))
    ok = diverged is None and worst <= success.tolerance and not saturated
    return {
        "max_error_after_settle": worst if math.isfinite(worst) else None,
        "saturated_last": saturated,
        "success": bool(ok),
        "steps": len(tr),
        "diverged_time": float(diverged["time"]) if diverged else None,
        "diverged_reason": diverged["reason"] if diverged else "",
    }


def run_row(campaign: Campaign, k: int, tr=None, built=None) -> dict:
    """Run k: (case, grid point) -> scenario -> simulate (or its lane ``tr`` of a batch) -> its drawn
    values, metrics and verdict. ``built``: the (scenario, drawn values) of Campaign.scenario, if made."""
    case, point = campaign.run_index(k)
    if built is None:
        built = build(campaign, case, point)
    scenario, drawn = built
    row = {"run": k, "case": case, "grid": point, **campaign.grid_points[point], **drawn}
    if isinstance(scenario, InputError):  # a draw that breaks a rule of the scenario: refused, counted
        return refused(row, scenario)
    settled = campaign.success.settled_from(scenario.run.duration)
    if settled > scenario.run.duration:  # a drawn duration that ends before the criterion starts: not judged
        return refused(row, InputError("success.settle_by", f"{settled:g} s is after this run's end "
                                       f"(run.duration = {scenario.run.duration:g} s)"))  # fmt: skip
    if tr is None:
        try:
            tr = simulate(scenario)
        except InputError as exc:  # a draw the plant refuses (MuJoCo: no rigid body has these inertias)
            return refused(row, exc)
    metrics = summary(tr)
    for axis, _ in AXES:
        for m in METRICS:
            v = metrics[axis][m]
            row[f"{axis}.{m}"] = None if v is None else float(v)  # null in the table: no value
    row.update(judge(tr, campaign.success, scenario.run.duration))
    return row


def build(campaign: Campaign, case: int, point: int):
    """(scenario, drawn values) of a run, or (the InputError, the drawn values) when a draw breaks a rule."""
    try:
        return campaign.scenario(case, point)
    except InputError as exc:  # the row keeps every drawn column (relative ones unresolved: None)
        return exc, {k: (None if campaign.vary[k].kind == "relative" else v) for k, v in campaign.draws(case).items()}


BATCH_LANES = 256  # lanes per batch: a 20 s run's lane holds 0.7 MB


def refused(row: dict, exc: InputError) -> dict:
    """The row of a run that never started: its scenario was refused (``diverged_reason`` says why)."""
    row.update({m: None for m in METRIC_COLUMNS})
    row.update(
        max_error_after_settle=None, saturated_last=False, success=False, steps=0, diverged_time=0.0,
        diverged_reason=f"refused: {exc}",
    )  # fmt: skip
    return row


def run_rows(campaign: Campaign, runs: range, batch: bool = False) -> list[dict]:
    """The rows of ``runs``, in order; with ``batch``, the runs smpid_mujoco.engines.batch can take go through it
    in lockstep (analytic or MuJoCo lanes, grouped by shape, BATCH_LANES at a time), the others one by one."""
    if not batch:
        return [run_row(campaign, k) for k in runs]
    from ..engines.batch import batchable, mujoco_batchable, run_batch, run_mujoco_batch, shape

    lanes: dict[int, object] = {}
    groups: dict[tuple, list[int]] = {}
    built = {k: build(campaign, *campaign.run_index(k)) for k in runs}
    scenarios = {k: b[0] for k, b in built.items() if not isinstance(b[0], InputError)}
    for k, s in scenarios.items():
        if campaign.success.settled_from(s.run.duration) > s.run.duration:
            continue  # refused by run_row
        if batchable(s):
            groups.setdefault(("analytic", shape(s)), []).append(k)
        elif mujoco_batchable(s):
            groups.setdefault(("mujoco", shape(s)), []).append(k)
    for (plant, _), ks in groups.items():
        for a in range(0, len(ks), BATCH_LANES):
            part = [scenarios[k] for k in ks[a : a + BATCH_LANES]]
            # one thread per MuJoCo batch: the engine's processes already take every core
            try:
                done = run_batch(part) if plant == "analytic" else run_mujoco_batch(part, nthread=1)
            except InputError:  # a lane's scenario is refused: these runs go one by one (run_row says which)
                continue
            lanes.update(zip(ks[a : a + BATCH_LANES], done))
    return [run_row(campaign, k, lanes.get(k), built[k]) for k in runs]


def run_shard(campaign: Campaign, shard: int, batch: bool = False) -> tuple[int, list[dict]]:
    """Shard ``shard``'s runs (what a Dask task does, and the batch engine's task)."""
    start = shard * campaign.shard_size
    return shard, run_rows(campaign, range(start, min(start + campaign.shard_size, campaign.runs)), batch=batch)
