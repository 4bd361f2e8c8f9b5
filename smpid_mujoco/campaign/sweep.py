"""``sweep``: a campaign run into a directory, resumable.

DIR holds ``campaign.toml`` (the resolved campaign and the versions that ran it), ``shards/`` (one
parquet file per finished shard, each written atomically), and at the end ``cases.parquet`` (every
shard's rows in run order), ``summary.md``, ``summary.png`` and ``worst.rrd`` (smpid_mujoco.campaign.report).
The same command on the same DIR after Ctrl-C, kill -9 or a lost worker runs only the shards that are
missing and gives the same table. A DIR that holds another campaign (or other versions) is refused.
"""

from __future__ import annotations

import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import mujoco

from .. import __version__
from ..config import dict_to_toml
from ..errors import InputError, OutputError
from ..outputs import Output
from .engines import engine
from .spec import Campaign, load_campaign


@dataclass
class CampaignResult:
    """What a sweep leaves: the directory, the table (a pyarrow Table), and what the summary says."""

    out: Path
    table: object
    summary: list[dict]


def _resolved(campaign: Campaign) -> dict:
    return {
        "campaign": campaign.to_toml_dict(),
        "versions": {"smpid-mujoco": __version__, "mujoco": mujoco.__version__},
    }


class Store:
    """DIR's shards: which are done, and writing one atomically."""

    def __init__(self, out: Path, campaign: Campaign):
        self.out, self.campaign = out, campaign
        self.shards = out / "shards"
        try:
            self.shards.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError("--out", f"cannot make {self.shards}: {exc.strerror}") from None
        resolved = _resolved(campaign)
        record = out / "campaign.toml"
        if record.exists():
            try:
                previous = tomllib.loads(record.read_text())
            except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
                previous = None
            if previous != resolved:
                raise InputError(
                    "--out",
                    f"{out} holds the shards of another campaign (or of other versions; see its campaign.toml); "
                    "give another directory, or remove it to start over",
                )
        else:
            Output(record, "--out").write_text(dict_to_toml(resolved))

        for stale in self.shards.glob(".*.part"):  # a shard half-written when a run was killed
            stale.unlink(missing_ok=True)

    def path(self, shard: int) -> Path:
        return self.shards / f"shard-{shard:06d}.parquet"

    def done(self) -> set[int]:
        return {j for j in range(self.campaign.shards) if self.path(j).exists()}

    def write(self, shard: int, rows: list[dict]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist(rows)
        Output(self.path(shard), "--out").write(lambda f: pq.write_table(table, f), binary=True)

    def table(self):
        import pyarrow as pa
        import pyarrow.parquet as pq

        parts = [pq.read_table(self.path(j)) for j in range(self.campaign.shards)]
        return pa.concat_tables(parts, promote_options="permissive")


def sweep(
    campaign: Campaign | str | os.PathLike,
    out: str | os.PathLike,
    *,
    engine_name: str = "local",
    workers: int | None = None,
    address: str | None = None,
    quiet: bool = False,
    report: bool = True,
) -> CampaignResult:
    """Run ``campaign`` (a Campaign or a campaign file) into ``out`` (module docstring); resumes."""
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    run_engine = engine(engine_name)
    if address is not None and engine_name != "dask":
        raise InputError("--address", "is for --engine dask")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    if workers is not None and workers < 1:
        raise InputError("--workers", f"must be >= 1, got {workers}")
    store = Store(out, campaign)
    for name in ("cases.parquet", "summary.md", "summary.png", "worst.rrd"):
        Output(out / name, "--out").discard()  # each name checked (and the directory writable) before the run
    done = store.done()
    todo = [j for j in range(campaign.shards) if j not in done]
    finished = sum(len(range(j * campaign.shard_size, min((j + 1) * campaign.shard_size, campaign.runs))) for j in done)
    from tqdm import tqdm

    bar = tqdm(
        total=campaign.runs,
        initial=finished,
        unit="run",
        desc=campaign.name,
        file=sys.stderr,
        disable=quiet,
        dynamic_ncols=True,
    )
    try:
        for j, rows in run_engine(campaign, todo, bar.update, workers=workers, address=address):
            store.write(j, rows)
    finally:
        bar.close()
    table = store.table().sort_by("run")
    import pyarrow.parquet as pq

    Output(out / "cases.parquet", "--out").write(lambda f: pq.write_table(table, f), binary=True)
    summary = []
    if report:
        from .report import write_report

        summary = write_report(campaign, table, out, quiet=quiet)
    return CampaignResult(out, table, summary)


__all__ = ["CampaignResult", "OutputError", "sweep"]
