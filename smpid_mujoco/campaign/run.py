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
JUDGED_COLUMNS = ("max_error_after_settle", "saturated_last", "success", "success_2x", "settling_time", "steps",
                  "diverged_time", "diverged_reason")  # fmt: skip


def judge(tr, success: Success, duration: float) -> dict:
    """The campaign's criterion on one run: both axes within ``tolerance`` of their reference from
    ``settle_by`` on, no actuator saturated over the last ``unsaturated_last`` seconds, not diverged
    (``success``; ``success_2x`` the same at twice the tolerance). ``settling_time``: the time from which
    both axes stay within the tolerance to the run's end (None: not by its last row, or diverged)."""
    t = tr["t"]
    diverged = tr.diverged
    after = t >= success.settled_from(duration) - 1e-12
    worst = math.inf
    settling = None
    if len(t):
        with np.errstate(all="ignore"):
            error = np.max([np.abs(tr[f"{axis}_ref"] - tr[axis]) for axis, _ in AXES], axis=0)
        if after.any():
            worst = float(error[after].max())
        outside = np.nonzero(~(error <= success.tolerance))[0]  # (NaN: outside)
        if diverged is None and (len(outside) == 0 or outside[-1] < len(t) - 1):
            settling = float(t[outside[-1] + 1]) if len(outside) else float(t[0])
    last = t >= duration - success.unsaturated_last - 1e-12
    saturated = bool(success.unsaturated_last > 0 and (tr["sat_tail"][last].any() or tr["sat_main"][last].any()))
    kept = diverged is None and not saturated
    return {
        "max_error_after_settle": worst if math.isfinite(worst) else None,
        "saturated_last": saturated,
        "success": bool(kept and worst <= success.tolerance),
        "success_2x": bool(kept and worst <= 2.0 * success.tolerance),
        "settling_time": settling,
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
        max_error_after_settle=None, saturated_last=False, success=False, success_2x=False, settling_time=None,
        steps=0, diverged_time=0.0,
        diverged_reason=f"refused: {exc}",
    )  # fmt: skip
    return row


def run_rows(campaign: Campaign, runs: range, batch: bool = False) -> list[dict]:
    """The rows of ``runs``, in order; with ``batch``, the runs smpid_mujoco.engines.batch can take go through it
    in lockstep (analytic or MuJoCo lanes, grouped by shape, BATCH_LANES at a time), the others one by one."""
    return rows_of([(campaign, k) for k in runs], batch)


def rows_of(runs: list[tuple[Campaign, int]], batch: bool = False) -> list[dict]:
    """The rows of runs of one or more campaigns, (campaign, run index) each, in order; with ``batch`` the
    lanes of every campaign's runs together (so a tuning's whole generation — its candidates' campaigns —
    makes full batches; run_rows for one campaign)."""
    if not batch:
        return [run_row(c, k) for c, k in runs]
    from ..engines.batch import batchable, mujoco_batchable, run_batch, run_mujoco_batch, shape

    lanes: dict[int, object] = {}
    groups: dict[tuple, list[int]] = {}
    built = [build(c, *c.run_index(k)) for c, k in runs]
    scenarios = {i: b[0] for i, b in enumerate(built) if not isinstance(b[0], InputError)}
    for i, s in scenarios.items():
        if runs[i][0].success.settled_from(s.run.duration) > s.run.duration:
            continue  # refused by run_row
        if batchable(s):
            groups.setdefault(("analytic", shape(s)), []).append(i)
        elif mujoco_batchable(s):
            groups.setdefault(("mujoco", shape(s)), []).append(i)
    for (plant, _), ks in groups.items():
        for a in range(0, len(ks), BATCH_LANES):
            part = [scenarios[i] for i in ks[a : a + BATCH_LANES]]
            # one thread per MuJoCo batch: the engine's processes already take every core
            try:
                done = run_batch(part) if plant == "analytic" else run_mujoco_batch(part, nthread=1)
            except InputError:  # a lane's scenario is refused: these runs go one by one (run_row says which)
                continue
            lanes.update(zip(ks[a : a + BATCH_LANES], done))
    return [run_row(c, k, lanes.get(i), built[i]) for i, (c, k) in enumerate(runs)]


def run_shard(campaign: Campaign, shard: int, batch: bool = False) -> tuple[int, list[dict]]:
    """Shard ``shard``'s runs (what a Dask task does, and the batch engine's task)."""
    start = shard * campaign.shard_size
    return shard, run_rows(campaign, range(start, min(start + campaign.shard_size, campaign.runs)), batch=batch)
