"""``sweep``: a campaign run into a directory, resumable.

DIR holds ``campaign.toml`` (the resolved campaign, the base scenario as resolved, the versions that ran
it, and their key), ``shards/`` (one parquet file per finished shard, each written atomically, each
carrying the key in its metadata), and at the end ``cases.parquet`` (every shard's rows in run order),
``summary.md``, ``summary.png`` and ``worst.rrd`` (smpid_mujoco.campaign.report). The same command on the
same DIR after Ctrl-C, kill -9 or a lost worker runs only the shards that are missing and gives the same
table. The key covers everything that decides a run — the campaign's layers, the base scenario's every
field (an edited base file is another campaign), the versions and the package's code
(resources.code_fingerprint) — and lives with each shard, so a shard of
another campaign is never taken, even with campaign.toml gone; a DIR that holds another campaign is
refused; an empty or unreadable shard is run again. One sweep at a time holds DIR (shards/.sweep.lock, freed
by the system when its process ends, also by kill -9): a second one is refused and touches nothing.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import mujoco

from .. import __version__
from ..config import dict_to_toml
from ..errors import InputError, OutputError
from ..outputs import Output, check_apart
from ..schema import Scenario
from .engines import engine
from .spec import Campaign, input_files, load_campaign, with_cases


@dataclass
class CampaignResult:
    """What a sweep leaves: the directory, the table (a pyarrow Table), and what the summary says."""

    out: Path
    table: object
    summary: list[dict]


def versions() -> dict:
    """The versions that decide a run's numbers: the package's, its code's (resources.code_fingerprint),
    MuJoCo's and NumPy's."""
    import numpy

    from ..resources import code_fingerprint

    return {"smpid-mujoco": __version__, "code": code_fingerprint(), "mujoco": mujoco.__version__,
            "numpy": numpy.__version__}  # fmt: skip


def resolved(campaign: Campaign) -> dict:
    """Everything that decides the campaign's runs (module docstring), as TOML-able data."""
    from ..config import to_dict
    from ..scenarios import load

    return {
        "campaign": campaign.to_toml_dict(),
        "base_scenario": to_dict(load(campaign.base) if not isinstance(campaign.base, Scenario) else campaign.base),
        # the code too: a resumed sweep never mixes shards of two codes under one version number
        "versions": versions(),
    }


# what the key leaves out: how many of the worst runs the report replays decides no run
NOT_KEYED = ("worst",)


def campaign_key(resolved: dict) -> str:
    """The key of a resolved campaign: SHA-256 of its canonical JSON (NOT_KEYED left out)."""
    keyed = {**resolved, "campaign": {k: v for k, v in resolved["campaign"].items() if k not in NOT_KEYED}}
    text = json.dumps(keyed, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


KEY = b"smpid-mujoco.campaign-key"
LOCK = ".sweep.lock"  # in shards/: who holds DIR  # the parquet metadata entry of a shard


class Store:
    """DIR's shards: which are done (of this campaign's key), and writing one atomically; DIR's lock."""

    def __init__(self, out: Path, campaign: Campaign):
        self.out, self.campaign = out, campaign
        self.shards = out / "shards"
        # what this sweep makes, undone if it stops before its first shard (Store.close(undo=True))
        self._made = [p for p in (out, self.shards) if not p.exists()]
        self.written = 0
        try:
            self.shards.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError("--out", f"cannot make {self.shards}: {exc.strerror}") from None
        self._lock = _lock(out)
        content = resolved(campaign)  # campaign.toml: what decides the runs, and its key
        self.key = campaign_key(content)
        content["key"] = self.key
        record = out / "campaign.toml"
        if record.exists():
            try:
                previous = tomllib.loads(record.read_text()).get("key")
            except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
                previous = None
            if previous != self.key:
                self.close(undo=True)
                raise InputError(
                    "--out",
                    f"{out} holds the shards of another campaign (or of another base scenario or other versions; see "
                    "its campaign.toml); give another directory, or remove it to start over",
                )
            if record.read_text() != dict_to_toml(content):  # the same runs, another report (NOT_KEYED)
                Output(record, "--out").write_text(dict_to_toml(content))
        else:
            self._made.append(record)
            foreign = [p for p in self.shards.glob("shard-*.parquet") if self._key_of(p) not in (None, self.key)]
            if foreign:
                self.close(undo=True)
                raise InputError(
                    "--out", f"{out} holds {len(foreign)} shard(s) of another campaign (its campaign.toml is gone); "
                    "give another directory, or remove it to start over",
                )  # fmt: skip
            Output(record, "--out").write_text(dict_to_toml(content))

        for stale in self.shards.glob(".*.part"):  # a shard half-written when a run was killed (the lock is ours)
            stale.unlink(missing_ok=True)

    def close(self, undo: bool = False) -> None:
        """Free DIR's lock (the file goes first, so that the directory is left as the campaign's alone);
        with ``undo``, where no shard was written, also remove what this sweep made (its campaign.toml,
        shards/, DIR): a sweep that stopped before its engine ran leaves DIR as it found it."""
        if self._lock is not None:
            (self.shards / LOCK).unlink(missing_ok=True)
            os.close(self._lock)
            self._lock = None
        if undo and not self.written:
            for p in reversed(self._made):
                with contextlib.suppress(OSError):
                    p.rmdir() if p.is_dir() else p.unlink()
            self._made = []

    def path(self, shard: int) -> Path:
        return self.shards / f"shard-{shard:06d}.parquet"

    @staticmethod
    def _key_of(path: Path) -> str | None:
        """The campaign key a shard was written for; None for an empty or unreadable file."""
        import pyarrow.parquet as pq

        try:
            meta = pq.read_schema(path).metadata or {}
        except (OSError, ValueError):  # pyarrow's ArrowInvalid is a ValueError: empty, truncated, not parquet
            return None
        key = meta.get(KEY)
        return key.decode() if key is not None else ""

    def done(self) -> set[int]:
        """The shards of this campaign that are complete; any other file in their place is run again."""
        done = set()
        for j in range(self.campaign.shards):
            p = self.path(j)
            if p.exists():
                if self._key_of(p) == self.key:
                    done.add(j)
                else:
                    p.unlink(missing_ok=True)
        return done

    def write(self, shard: int, rows: list[dict]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist(rows)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), KEY: self.key.encode()})
        Output(self.path(shard), "--out").write(lambda f: pq.write_table(table, f), binary=True)
        self.written += 1

    def table(self):
        import pyarrow as pa
        import pyarrow.parquet as pq

        parts = [pq.read_table(self.path(j)) for j in range(self.campaign.shards)]
        return pa.concat_tables(parts, promote_options="permissive")


def sweep(
    campaign: Campaign | str | os.PathLike,
    out: str | os.PathLike,
    *,
    engine_name: str | None = None,
    workers: int | None = None,
    address: str | None = None,
    quiet: bool = False,
    report: bool = True,
    cases: int | None = None,
) -> CampaignResult:
    """Run ``campaign`` (a Campaign or a campaign file) into ``out`` (module docstring); resumes.
    ``engine_name`` None: engines.default_engine (batch where the runs are lanes and numba compiles them);
    ``cases``: draws per grid point in place of the campaign's (its first ones: a quick try)."""
    for value, name, kinds in ((engine_name, "engine_name", str), (address, "address", str)):
        if value is not None and not isinstance(value, kinds):
            raise InputError(name, f"must be text or None; got {type(value).__name__}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
        raise InputError("--workers", f"must be a whole number >= 1 or None; got {workers!r}")
    if not isinstance(out, str | os.PathLike):
        raise InputError("--out", f"must be a directory path; got {type(out).__name__}")
    source = None if isinstance(campaign, Campaign) else campaign
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    campaign = with_cases(campaign, cases)
    if engine_name is None:  # the fastest engine that takes the campaign's runs
        from .engines import default_engine, not_lanes

        engine_name = default_engine(campaign)
        reason = not_lanes(campaign)
        if reason and not quiet:  # said before it starts, never a silent fallback
            print(f"smpid-mujoco: {reason}", file=sys.stderr)
    run_engine = engine(engine_name)
    if address is not None and engine_name != "dask":
        raise InputError("--address", "is for --engine dask")
    if address is not None:
        from .engines import check_address

        check_address(address)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    if workers is not None and workers < 1:
        raise InputError("--workers", f"must be >= 1, got {workers}")
    # no output may be an input: the campaign file, its base scenario, the base's CSV references
    check_apart("--out", [out / n for n in OUTPUTS], input_files(campaign, source))
    store = Store(out, campaign)
    try:
        return _run(campaign, store, out, run_engine, workers, address, quiet, report)
    except BaseException:
        store.close(undo=True)  # an engine that never started (a Dask scheduler not there) leaves nothing
        raise
    finally:
        store.close()


OUTPUTS = ("campaign.toml", "shards", "cases.parquet", "summary.md", "summary.png", "worst.rrd")


def _lock(out: Path) -> int:
    """DIR/shards/.sweep.lock held exclusively (flock: freed by the system when the process ends, however)."""
    import fcntl

    path = out / "shards" / LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:  # a read-only file system, a directory not ours
        raise OutputError("--out", f"cannot take {path}: {exc.strerror}; nothing was written") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise InputError("--out", f"{out} is in use by another sweep (pid {holder}); wait for it, or give another "
                         "directory") from None  # fmt: skip
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return fd


def _run(campaign, store, out, run_engine, workers, address, quiet, report) -> CampaignResult:
    for name in OUTPUTS[2:]:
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
