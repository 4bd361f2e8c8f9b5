"""Where a recording goes, checked before a run starts: a viewer to spawn, one to connect to, a port to serve on.

No rerun here: the command line checks the sinks (and a recording process is started) without importing it.
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
from urllib.parse import urlparse

from .errors import InputError


def check_sinks(*, spawn: bool, connect: str | None, serve_port: int | None, bind: str) -> None:
    """InputError, before anything runs, for a sink that cannot work (Rerun would drop the data silently)."""
    if spawn and not display_available():
        raise InputError(
            "--spawn",
            "no display to open a viewer on (DISPLAY and WAYLAND_DISPLAY are unset); "
            "write the recording with --rrd FILE and open it with `rerun FILE` where there is "
            "a display, or use --serve and connect a viewer from another machine",
        )
    if spawn:
        find_viewer()
    if connect is not None:
        check_viewer_reachable(connect)
    if serve_port is not None:
        check_port_free(bind, serve_port)


def serve_url(bind: str, port: int) -> str:
    """The URL a viewer connects to for a recording served on ``bind``:``port``."""
    host = "127.0.0.1" if bind in ("0.0.0.0", "::") else bind
    return f"rerun+http://{host}:{port}/proxy"


def display_available() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def find_viewer() -> str:
    """The `rerun` viewer executable; the one beside this Python (a venv's bin) is put on PATH for spawn."""
    here = os.path.join(os.path.dirname(sys.executable), "rerun")
    found = shutil.which("rerun")
    if found is None and os.access(here, os.X_OK):
        os.environ["PATH"] = os.path.dirname(here) + os.pathsep + os.environ.get("PATH", "")
        found = here
    if found is None:
        raise InputError(
            "--spawn",
            "no Rerun viewer executable (rerun) on PATH or beside this Python; "
            "write the recording with --rrd FILE instead",
        )
    return found


def check_viewer_reachable(url: str) -> None:
    """InputError unless something listens at the URL's host and port (Rerun would drop data silently)."""
    try:
        parsed = urlparse(url)
        host, port = parsed.hostname, parsed.port
    except ValueError as exc:  # a port that is not a number, or out of range
        raise InputError("--connect", f"{url!r} is not a valid URL ({exc})") from None
    if parsed.scheme not in ("rerun", "rerun+http", "rerun+https") or not host or not port:
        raise InputError("--connect", f"expected a URL like rerun+http://127.0.0.1:9876/proxy, got {url!r}")
    try:
        with socket.create_connection((host, port), timeout=2.0):
            pass
    except OSError as exc:
        raise InputError(
            "--connect",
            f"no Rerun viewer listening at {host}:{port} ({exc.strerror or exc}); "
            "start one with `rerun`, or write a file with --rrd",
        ) from None


def check_port_free(bind: str, port: int) -> None:
    """InputError unless a server could listen on ``bind``:``port`` (checked before the run)."""
    if not 0 < port < 65536:
        raise InputError("--serve", f"port must be 1-65535, got {port}")
    try:
        family = socket.AF_INET6 if ":" in bind else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.bind((bind, port))
    except OSError as exc:
        raise InputError("--serve", f"cannot listen on {bind}:{port} ({exc.strerror or exc})") from None
