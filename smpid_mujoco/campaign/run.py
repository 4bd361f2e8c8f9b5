"""One run of a campaign: its scenario, simulate, and the row of the campaign's table it becomes."""

from __future__ import annotations

import math

import numpy as np

from ..loop import simulate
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


def run_row(campaign: Campaign, k: int) -> dict:
    """Run k: (case, grid point) -> scenario -> simulate -> its drawn values, metrics and verdict."""
    case, point = campaign.run_index(k)
    scenario, drawn = campaign.scenario(case, point)
    tr = simulate(scenario)
    metrics = summary(tr)
    row = {"run": k, "case": case, "grid": point, **campaign.grid_points[point], **drawn}
    for axis, _ in AXES:
        for m in METRICS:
            v = metrics[axis][m]
            row[f"{axis}.{m}"] = None if v is None else float(v)  # null in the table: no value
    row.update(judge(tr, campaign.success, scenario.run.duration))
    return row


def run_rows(campaign: Campaign, runs: range) -> list[dict]:
    return [run_row(campaign, k) for k in runs]


def run_shard(campaign: Campaign, shard: int) -> tuple[int, list[dict]]:
    """Shard ``shard``'s runs (what a Dask task does)."""
    start = shard * campaign.shard_size
    return shard, run_rows(campaign, range(start, min(start + campaign.shard_size, campaign.runs)))
