"""Shared helpers: scenarios built from plain nested dicts, never from mocks."""

from __future__ import annotations

import contextlib
import signal

import pytest

from smpid_mujoco.config import parse_assignment
from smpid_mujoco.scenarios import load


def scenario(spec: str = "paper", *sets: str, **tables):
    """load(spec) with ``--set``-style strings and nested-dict tables applied."""
    overrides = [parse_assignment(s) for s in sets]
    if tables:
        overrides.append(tables)
    return load(spec, overrides)


@pytest.fixture
def make_scenario():
    return scenario


def run_cli(*args: str) -> tuple[int, str, str]:
    """The command line in this process (fast): (exit code, stdout, stderr). Any traceback fails the test."""
    import contextlib
    import io

    from smpid_mujoco.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def one_line_error(err: str, says: str) -> None:
    """stderr is exactly one line, names what it must, and holds no traceback."""
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and says in err, err


def _interruptible() -> None:
    """In a child, before exec: SIGINT back to its default, so the child's Python turns it into
    KeyboardInterrupt. A shell without job control starts background commands with SIGINT ignored, and
    a child inherits that; the tests that interrupt a child must not depend on how the suite was started."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


INTERRUPTIBLE = {"preexec_fn": _interruptible}


def wait_until(proc, ready, what: str):
    """Poll ``ready()`` while ``proc`` runs, waiting on the process itself between polls (no sleeping);
    bounded at about 5 minutes. Returns what ``ready()`` returned; fails if the process ends first."""
    import subprocess

    for _ in range(30_000):
        found = ready()
        if found:
            return found
        try:
            proc.wait(timeout=0.01)
            raise AssertionError(f"ended before {what}: {proc.stderr.read() if proc.stderr else ''}")
        except subprocess.TimeoutExpired:
            pass
    proc.kill()
    raise AssertionError(f"never {what}")


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_line(stream, needle: str) -> str:
    for line in stream:  # blocks until the process writes; no sleeping
        if needle in line:
            return line
    raise AssertionError(f"{needle!r} never appeared")


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (every thread's: a pool may fork from any of them)."""
    import os

    kids = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{task}/children") as f:
                kids += [int(k) for k in f.read().split()]
        except FileNotFoundError:  # a thread that ended meanwhile
            continue
    return kids


@contextlib.contextmanager
def tmpfs(path, size: str, why: str = ""):
    """A tmpfs of ``size`` mounted at ``path`` (a new directory) for a test, root only, unmounted whatever
    happens: a real small or read-only disk. Skips the test where no tmpfs can be mounted."""
    import subprocess

    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.decode().strip()}){why}")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


@contextlib.contextmanager
def dask_cluster(workers: int = 2, env: dict | None = None, cwd=None):
    """A real Dask scheduler and ``workers`` workers, each its own process on 127.0.0.1 (as a user starts
    them: ``dask scheduler``, ``dask worker``); yields the scheduler's address; all stopped on leaving. Their
    logs are drained by a thread each, so a chatty worker never blocks on a full pipe."""
    import os
    import subprocess
    import sys
    import threading

    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    commands = [[dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"]]
    commands += [[dask, "worker", address, "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"]] * workers
    procs = []
    try:
        for command, ready in zip(commands, ["Scheduler at:"] + ["Registered to:"] * workers):
            p = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=env, cwd=cwd, **INTERRUPTIBLE)
            procs.append(p)
            wait_for_line(p.stderr, ready)
            threading.Thread(target=p.stderr.read, daemon=True).start()
        yield address
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in reversed(procs):
            p.wait(timeout=60)
