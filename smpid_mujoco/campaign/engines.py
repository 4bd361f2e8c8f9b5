"""Where a campaign's runs execute; each engine yields finished shards, in any order, as (index, rows).

- ``serial``: this process, one run after another (tests, debugging).
- ``batch``: a pool of worker processes, tasks of a shard, of an equal share of the runs per worker or of
  TASK_LANES runs, whichever is smallest (the progress bar moves per task), whose
  runs go through smpid_mujoco.engines.batch in lockstep where they can (smpid_mujoco/engines/batch.py: batchable,
  mujoco_batchable), the rest one by one.
  Its lanes equal the serial runs bit for bit (compiled or not, they run the serial code's own
  functions: smpid_mujoco/kernels/), so its table equals the others'.
- ``local``: a pool of worker processes, one per core; work goes out in small tasks (TASK_RUNS runs) so the
  progress bar moves, and comes back into whole shards here.
- ``dask``: a Dask cluster, one task per shard, its runs as lanes as on ``batch``; ``address=None``
  starts a local cluster (one worker process per core, one thread each, on 127.0.0.1), else the
  scheduler at ``address`` is used (started with ``dask scheduler`` / ``dask worker`` on any number of
  machines, each with this package installed).

The rows are the same on every engine: a run depends only on (campaign, run index).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..errors import InputError
from .run import run_rows, run_shard
from .spec import Campaign

ENGINES = ("local", "serial", "dask", "batch")
TASK_RUNS = 8


def _bounds(campaign: Campaign, shard: int) -> range:
    start = shard * campaign.shard_size
    return range(start, min(start + campaign.shard_size, campaign.runs))


def serial(campaign: Campaign, shards: list[int], progress: Callable[[int], None], **_) -> Iterator:
    for j in shards:
        rows = []
        for k in _bounds(campaign, j):
            rows += run_rows(campaign, range(k, k + 1))
            progress(1)
        yield j, rows


def _pool(calls: list[tuple], workers: int | None) -> Iterator[tuple]:
    """Each (key, function, args) call in a pool of worker processes; (key, result) as each finishes.

    The workers are spawned (they import the package afresh: no fork of a process that may hold
    threads) and leave Ctrl-C to the sweep, which stops the pool."""
    size = min(workers or os.cpu_count() or 1, len(calls)) or 1
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=size, mp_context=context, initializer=_worker_init) as pool:
        try:
            pending = {pool.submit(function, *args): key for key, function, args in calls}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield pending.pop(fut), fut.result()
        except BaseException:
            # Ctrl-C, a signal or a failed task: stop now. shutdown() would wait for the running tasks (a
            # batch of lanes runs for tens of seconds), and the standard library has no public way to
            # interrupt them: the workers are killed (their partial shards were never stored).
            for p in list(getattr(pool, "_processes", {}).values()):
                p.kill()
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def local(campaign: Campaign, shards: list[int], progress: Callable[[int], None], workers: int | None = None, **_):
    return _in_tasks(campaign, shards, progress, workers, TASK_RUNS, batch=False)


def _in_tasks(campaign: Campaign, shards: list[int], progress, workers: int | None, size: int, *, batch: bool):
    """The shards' runs in tasks of ``size`` runs on the pool, put back together into whole shards."""
    calls = []  # ((shard, runs), run_rows, args)
    for j in shards:
        r = _bounds(campaign, j)
        for a in range(r.start, r.stop, size):
            runs = range(a, min(a + size, r.stop))
            calls.append(((j, runs), run_rows, (campaign, runs, batch)))
    waiting = {j: len(range(0, len(_bounds(campaign, j)), size)) for j in shards}
    parts: dict[int, dict[int, list]] = {j: {} for j in shards}
    for (j, runs), rows in _pool(calls, workers):
        parts[j][runs.start] = rows
        progress(len(runs))
        waiting[j] -= 1
        if waiting[j] == 0:  # the shard's tasks, put back in run order
            pieces = parts.pop(j)
            yield j, [row for start in sorted(pieces) for row in pieces[start]]


def _worker_init() -> None:
    """A pool worker leaves Ctrl-C to the sweep, which stops the pool (no traceback from every worker), and
    dies with the sweep: if the sweep is killed (kill -9, nothing of it runs again) the system sends the
    worker SIGKILL (Linux's PR_SET_PDEATHSIG), so no worker — and so no resource tracker, which ends when
    its last user does — outlives it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()


def die_with_parent() -> None:
    """PR_SET_PDEATHSIG = SIGKILL for this process (Linux; elsewhere nothing)."""
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    PR_SET_PDEATHSIG = 1
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() == 1:  # the parent died before the call: nothing would send the signal now
        os._exit(1)


def dask(
    campaign: Campaign,
    shards: list[int],
    progress: Callable[[int], None],
    workers: int | None = None,
    address: str | None = None,
    **_,
):
    # a task is a shard of whole batches: its runs go as lanes where they can (run_rows(batch=True))
    calls = [(j, run_shard, (campaign, j, True)) for j in shards]
    for _j, (j, rows) in dask_calls(calls, workers, address, key="shard"):
        progress(len(rows))
        yield j, rows


@contextlib.contextmanager
def dask_client(workers: int | None = None, address: str | None = None):
    """A Client of the scheduler at ``address``, or (``address`` None) of a local cluster started for it — one
    worker process per core (or ``workers``), one thread each, on 127.0.0.1 — closed, and the local cluster
    stopped, on leaving, whatever happens."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "--engine", "dask needs the dask extra: pip install 'smpid-mujoco[campaign]' (dask[distributed])"
        ) from None
    cluster = None
    if address is None:
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # the scheduler's HTTP server (its health routes) starts even without a dashboard, on :8787 by
            # default: a free loopback port instead, so that two local clusters on one machine never collide
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.CRITICAL,  # a worker's heartbeat racing the shutdown logged a traceback
        )
        client = Client(cluster)
    else:
        client = connect(address)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def dask_calls(calls: list[tuple], workers: int | None = None, address: str | None = None, key: str = "call",
               client=None) -> Iterator[tuple]:  # fmt: skip
    """Each (key, function, args) call as a task of a Dask cluster (``client``'s, else dask_client's);
    (key, result) as each finishes, as _pool yields them."""
    from distributed import as_completed

    with contextlib.nullcontext(client) if client is not None else dask_client(workers, address) as c:
        futures = {}
        for i, (k, function, args) in enumerate(calls):
            futures[c.submit(function, *args, pure=False, key=f"{key}-{i}-{uuid.uuid4().hex[:8]}")] = k
        for fut in as_completed(list(futures)):
            result = fut.result()
            yield futures.pop(fut), result
            fut.release()


CONNECT_SECONDS = 30.0  # a scheduler that has not answered by then is not one


def check_address(address) -> str:
    """A Dask scheduler's address as Dask takes it: tcp://HOST:PORT (or tls://, or HOST:PORT)."""
    if not isinstance(address, str) or not address.strip():
        raise InputError("--address", f"must be a Dask scheduler's address, tcp://HOST:PORT; got {address!r}")
    a = address.strip()
    scheme, sep, rest = a.partition("://")
    if not sep:
        scheme, rest = "tcp", a
    host, colon, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls") or not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(
            "--address", f"must be a Dask scheduler's address, tcp://HOST:PORT (a port 1..65535); got {address!r}"
        )
    return f"{scheme}://{rest}"


def connect(address: str, seconds: float | None = None):
    """A Client of the scheduler at ``address``, or an InputError within ``seconds``: Dask's own timeout
    does not cover a peer that accepts the connection and never answers its handshake (any other TCP
    service), and a peer that answers with something else makes it read garbage (a 3 EiB allocation was
    seen); so the connection is made in a daemon thread, given ``seconds``, and any failure is said."""
    seconds = CONNECT_SECONDS if seconds is None else seconds  # (read now: a test may shorten the wait)
    import threading

    from distributed import Client

    address = check_address(address)
    box: dict = {}

    def attempt():
        try:
            box["client"] = Client(address, timeout=seconds)
        except BaseException as exc:  # noqa: BLE001 - whatever the peer made Dask raise, said in one line
            box["error"] = exc

    t = threading.Thread(target=attempt, name="dask-connect", daemon=True)
    t.start()
    t.join(seconds)
    if "client" in box:
        return box["client"]
    why = f"{type(box['error']).__name__}: {box['error']}" if "error" in box else f"no answer in {seconds:g} s"
    raise InputError("--address", f"no Dask scheduler answered at {address} ({why[:200]})")


def batch(campaign: Campaign, shards: list[int], progress: Callable[[int], None], workers: int | None = None, **_):
    """A shard's runs as lanes, in tasks of at most a shard and at most an equal share of the runs to do
    per worker (whole shards alone would leave a core idle beside one large shard and a small one)."""
    cores = workers or os.cpu_count() or 1
    todo = sum(len(_bounds(campaign, j)) for j in shards)
    size = max(1, min(campaign.shard_size, -(-todo // cores), TASK_LANES))
    return _in_tasks(campaign, shards, progress, workers, size, batch=True)


# lanes per task of the batch engine at most: the progress bar moves every TASK_LANES runs (lanes in lockstep
# finish together; a shard of 256 was 0 % for minutes) at no cost in throughput (measured side by side,
# `scripts/campaign_benchmark.py --task-lanes --runs 512 --duration 2`: 1.12 x whole shards analytic, 1.07 x
# MuJoCo, medians of 3 on this shared 2-core machine)
TASK_LANES = 16


def not_lanes(campaign: Campaign) -> str | None:
    """Why some of the campaign's runs cannot be lanes because of the controller they select (one line), or
    None: the lanes take the paper's law, its variants, the PID and any kernel-form controller
    (engines/batch.py: kernel_controller; on MuJoCo the law's family only); any other controller runs
    serially."""
    from ..engines.batch import kernel_controller
    from ..schema import CONTROLLERS

    kinds = {campaign.fixed.get("controller.kind"), *campaign.grid.get("controller.kind", ())}
    choice = campaign.vary.get("controller.kind")
    kinds |= set(choice.args) if choice is not None and choice.kind == "choice" else set()
    kinds -= {None}
    try:
        first = campaign.scenario(0, 0)[0]
    except InputError:
        return None
    kinds = kinds or {first.controller.kind}
    serial = sorted(k for k in kinds if k not in CONTROLLERS and kernel_controller(k) is None)
    if serial:
        return (f"controller.kind = {', '.join(serial)} is not a lane (an ordinary class, not plain functions): "
                "its runs go one by one on the process pool")  # fmt: skip
    if first.plant.kind == "mujoco" and any(k not in CONTROLLERS for k in kinds):
        return "a kernel-form controller's MuJoCo runs are not lanes yet: they go one by one on the process pool"
    return None


def default_engine(campaign: Campaign) -> str:
    """The fastest engine for ``campaign``: ``batch`` where numba compiles the lanes and the campaign's
    runs are lanes (each grid value and each choice probed at case 0, as spec.check does), else ``local``.
    (The batch engine runs any run that is not a lane one by one, so the choice is speed, not results.)"""
    import dataclasses

    from ..engines.batch import batchable, mujoco_batchable
    from ..engines.batch_kernel import COMPILED
    from .spec import Distribution

    if not COMPILED:
        return "local"
    first = {n: (v[0],) for n, v in campaign.grid.items()}
    probes = [dataclasses.replace(campaign, grid=first)]
    for name, values in campaign.grid.items():
        probes += [dataclasses.replace(campaign, grid={**first, name: (v,)}) for v in values[1:]]
    for name, dist in campaign.vary.items():
        if dist.kind == "choice":
            for value in dist.args:
                vary = {**campaign.vary, name: Distribution("choice", (value,))}
                probes.append(dataclasses.replace(campaign, grid=first, vary=vary))
    for one in probes:
        try:
            scenario, _ = one.scenario(0, 0)
        except InputError:  # a draw the plant refuses: a refused run on every engine
            continue
        if not (batchable(scenario) or mujoco_batchable(scenario)):
            return "local"
    return "batch"


def engine(name: str) -> Callable:
    if name not in ENGINES:
        raise InputError("--engine", f"must be one of {', '.join(ENGINES)}, got {name!r}")
    return {"local": local, "serial": serial, "dask": dask, "batch": batch}[name]
