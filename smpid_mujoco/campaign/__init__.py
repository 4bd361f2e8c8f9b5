"""Campaigns: thousands of closed-loop runs under drawn uncertainty, crossed with a grid, on one machine
or a Dask cluster (``smpid-mujoco sweep CAMPAIGN.toml --out DIR``; ``smpid_mujoco.sweep(...)``).

spec.py the campaign file and its draws; run.py one run -> one row; engines.py serial, local pool, Dask;
sweep.py the directory, its shards and resuming; report.py summary.md, summary.png, worst.rrd; tune.py
``smpid-mujoco tune`` (fields chosen for the success rate, reported on held-out draws).
"""

from .spec import Campaign, load_campaign
from .sweep import CampaignResult, sweep

__all__ = ["Campaign", "CampaignResult", "load_campaign", "sweep"]
