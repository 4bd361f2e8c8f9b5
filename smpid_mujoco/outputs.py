"""Output files: checked before a run starts, written in one step when it ends, never left half-written.

An :class:`Output` is made for each file a command will write, before anything
runs. Making it checks the name (not a directory, an existing directory, a
name the file system allows) and reserves a uniquely named temporary file
beside the target — which also proves the directory writable. At the end the
content goes into the temporary file, is flushed to disk and renamed over the
target in one step, so a reader sees the old file or the new one, never half
of one. An existing target that is not a regular file (``/dev/null``,
``/dev/stdout``, a FIFO) is written straight through and never replaced.

Every temporary file not yet renamed is listed in one place, so that an error,
Ctrl-C, SIGTERM or SIGHUP removes them all (:func:`remove_temporaries`).
"""

from __future__ import annotations

import contextlib
import math
import os
import stat
import tempfile
from pathlib import Path
from typing import Any

from .errors import InputError, OutputError

_TEMPORARIES: set[str] = set()  # reserved and not yet renamed or removed
_PREFIX_BYTES = 64  # of the target's name in its temporary's: short enough for any 255-byte name


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class Output:
    """One file a command will write (module docstring). ``option`` names it in messages."""

    def __init__(self, path: str | os.PathLike, option: str):
        self.path = os.fspath(path)
        self.option = option
        self.tmp: str | None = None
        if not self.path:
            raise InputError(option, "the file name is empty")
        target = Path(self.path)
        parent = target.parent
        name = target.name.encode()
        try:
            name_max = os.pathconf(parent, "PC_NAME_MAX") if parent.is_dir() else 255
        except (OSError, ValueError):
            name_max = 255
        if len(name) > name_max:
            raise InputError(option, f"the file name is {len(name)} bytes long; {parent} allows at most {name_max}")
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            st = None
        except OSError as exc:
            raise InputError(option, f"cannot use {self.path}: {exc.strerror}") from None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise InputError(option, f"{self.path} is a directory; give a file name")
        self.through = st is not None and not stat.S_ISREG(st.st_mode)
        if self.through:
            if stat.S_ISSOCK(st.st_mode):
                raise InputError(option, f"{self.path} is a socket; give a file, a device or a FIFO")
            if not os.access(self.path, os.W_OK):
                raise InputError(option, f"{self.path} is not writable")
            self.key: Any = (st.st_dev, st.st_ino)
            return
        if st is not None and os.path.islink(self.path):
            # a link to a file: the file is replaced and the link kept
            target = Path(os.path.realpath(self.path))
            parent = target.parent
        self.final = str(target)
        if not parent.is_dir():
            raise InputError(option, f"directory {parent} does not exist")
        self.mode = (st.st_mode & 0o7777) if st is not None else (0o666 & ~_umask())
        self.key = (st.st_dev, st.st_ino) if st is not None else (os.path.realpath(parent), target.name)
        stem = name[:_PREFIX_BYTES].decode(errors="ignore")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=".part", dir=parent)
        except OSError as exc:
            raise InputError(option, f"cannot write in {parent}: {exc.strerror}") from None
        os.close(fd)
        _TEMPORARIES.add(tmp)
        self.tmp = tmp

    def open(self, *, binary: bool = True):
        """The file to write into: the reserved temporary, or the device or FIFO itself."""
        target = self.path if self.through else self.tmp
        if target is None:
            raise RuntimeError(f"{self.option}: this output was already written or discarded")
        try:
            if binary:
                return open(target, "wb")
            return open(target, "w", newline="", encoding="utf-8")
        except OSError as exc:
            self.discard()
            raise OutputError(self.option, f"cannot write {self.path}: {exc.strerror}") from None

    def commit(self, f) -> None:
        """Flush ``f`` to disk, close it and put it in place of the target."""
        try:
            try:
                f.flush()
                if not self.through:
                    os.fsync(f.fileno())
            finally:
                f.close()
            if not self.through:
                os.chmod(self.tmp, self.mode)
                os.replace(self.tmp, self.final)
                _TEMPORARIES.discard(self.tmp)
                self.tmp = None
        except OSError as exc:
            self.discard()
            raise OutputError(self.option, f"cannot write {self.path}: {exc.strerror}; nothing was replaced") from None

    def write(self, write_into, *, binary: bool) -> None:
        """``write_into(file)``, then :meth:`commit`; on any failure the target is left as it was."""
        f = self.open(binary=binary)
        try:
            write_into(f)
        except BaseException as exc:
            with contextlib.suppress(OSError):  # closing flushes, and may fail the same way
                f.close()
            self.discard()
            if isinstance(exc, OSError):
                raise OutputError(
                    self.option, f"cannot write {self.path}: {exc.strerror}; nothing was replaced"
                ) from None
            raise
        self.commit(f)

    def write_text(self, text: str) -> None:
        self.write(lambda f: f.write(text), binary=False)

    def discard(self) -> None:
        """Remove the reserved temporary file (the target is untouched)."""
        if self.tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.tmp)
            _TEMPORARIES.discard(self.tmp)
            self.tmp = None


def remove_temporaries() -> None:
    """Remove every temporary file reserved and not yet put in place (on errors and signals)."""
    for tmp in list(_TEMPORARIES):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _TEMPORARIES.discard(tmp)


def _identity(path: str) -> Any:
    try:
        st = os.stat(path)
        return (st.st_dev, st.st_ino)
    except OSError:
        return (os.path.realpath(os.path.dirname(path) or "."), os.path.basename(path))


def check_distinct(outputs: list[Output], inputs: list[tuple[str, str | None]] = ()) -> None:
    """No output may name an input or another output (devices and FIFOs excepted: they are not replaced)."""
    files = [o for o in outputs if not o.through]
    for i, a in enumerate(files):
        for b in files[i + 1 :]:
            if a.key == b.key:
                raise InputError(b.option, f"names the same file as {a.option} ({a.path}); give each output its own")
    for option, path in inputs:
        if path is None:
            continue
        key = _identity(path)
        for o in files:
            if o.key == key:
                raise InputError(o.option, f"names the input file of {option} ({path}); it would be overwritten")


def check_apart(option: str, outputs: list[str | os.PathLike], inputs: list[tuple[str, str | None]]) -> None:
    """No file a command will write (in a directory it was given: ``option``) may be one it reads — by
    identity, so that another spelling or a link of the same file is caught too."""
    read = {}
    for what, path in inputs:
        if path is not None and os.path.exists(path):
            read.setdefault(_identity(os.fspath(path)), (what, path))
    for out in outputs:
        hit = read.get(_identity(os.fspath(out)))
        if hit is not None:
            raise InputError(option, f"{out} is the input {hit[0]} ({hit[1]}); it would be overwritten: give another "
                             "directory")  # fmt: skip


def json_safe(obj: Any) -> Any:
    """``obj`` with every NaN or infinity as None and numpy scalars, tuples and paths as plain JSON values."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    item = getattr(obj, "item", None)  # numpy scalars
    if item is not None:
        return json_safe(item())
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")
