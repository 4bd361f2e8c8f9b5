"""A recording made by a second process, so that the run does not wait for Rerun.

The command line's recorder: :class:`RecorderProcess` forks the command before the run (numpy, MuJoCo
and the project are already imported; rerun is not), so the child imports Rerun (about 0.3 s) while the
run goes, and the parent hands it each block of rows as the run makes it: the child logs them with the
one :class:`~smpid_mujoco.recording.RerunRecorder` while the parent simulates on. The parent never
imports rerun. With a free core the recording then costs the run little; on one core it costs what it
would in-process (README, "Speed"). POSIX only (fork).

Ownership stays where the files are: the parent reserves the ``--rrd`` Output (its unique temporary) and
the child writes the recording into that open descriptor and says "done" or names the error; the parent
then puts the file in place (fsync, rename) or removes it. The child ignores SIGINT, SIGTERM and SIGHUP —
the parent decides when it ends, and kills it on an error or a signal — and ends by itself when the
parent's pipe closes (the parent died: kill -9). It leaves with ``os._exit``: none of the parent's
cleanup runs twice.

Messages are pickles over two pipes: parent -> child (``start``, ``chunk``, ``flush``, ``close``), child
-> parent (``("flushed",)``, ``("done",)``, ``("error", option, message)`` for an OutputError,
``("bug", traceback)`` for anything else).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import pickle
import queue
import signal
import sys
import threading

import numpy as np

from .errors import OutputError
from .outputs import Output
from .rows import BLOCK
from .sinks import check_sinks, serve_url

TERMINATING = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
QUEUED_CHUNKS = 16  # messages the child holds before the parent waits (16 chunks of rows: about 9 MB)
COALESCED_ROWS = 8192  # rows the child logs at once: when only a file is written, or a live sink lags
PIPE_BYTES = 1 << 20  # the command pipe's buffer (Linux's default limit for an unprivileged process)


class RecorderProcess:
    """The loop's recorder (loop.Recorder), with the work done by a child process (module docstring).

    Takes the arguments of RerunRecorder, checks the sinks the same way, and starts the child at once.
    """

    def __init__(
        self,
        *,
        rrd: Output | None = None,
        serve_port: int | None = None,
        bind: str = "0.0.0.0",
        connect: str | None = None,
        spawn: bool = False,
    ):
        check_sinks(spawn=spawn, connect=connect, serve_port=serve_port, bind=bind)
        self.output = rrd
        self.serve_port = serve_port
        # half blocks: the child works while the run goes (a live viewer sees rows within a few tens of
        # milliseconds), and a chunk (35 columns of 2048 doubles) fits in the pipe: the parent never waits
        self.chunk_steps = BLOCK // 2
        self.url = serve_url(bind, serve_port) if serve_port is not None else None
        self._file = rrd.open(binary=True) if rrd is not None else None
        options = dict(
            rrd=_InheritedFile(self._file.fileno(), rrd.path) if rrd is not None else None,
            serve_port=serve_port,
            bind=bind,
            connect=connect,
            spawn=spawn,
        )
        command_read, command_write = os.pipe()
        status_read, status_write = os.pipe()
        with contextlib.suppress(OSError, AttributeError):  # Linux: room for a whole chunk (else 64 KiB)
            fcntl.fcntl(command_write, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        sys.stdout.flush()
        sys.stderr.flush()
        # The terminating signals are held across the fork: one arriving inside Python's at-fork hooks
        # would be lost ("Exception ignored"), and the child must ignore them before it can get one.
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, TERMINATING)
        try:
            pid = os.fork()
        except OSError as exc:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
            for fd in (command_read, command_write, status_read, status_write):
                os.close(fd)
            self._discard()
            raise OutputError("--rrd", f"cannot start the recording process: {exc.strerror}") from None
        if pid == 0:  # the child: never returns into the command's code (no cleanup of the parent's runs twice)
            code = 1
            try:
                for s in TERMINATING:
                    signal.signal(s, signal.SIG_IGN)  # the parent decides when the recording ends
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)
                os.close(command_write)
                os.close(status_read)
                code = _child(command_read, status_write, options)
            finally:
                os._exit(code)
        os.close(command_read)
        os.close(status_write)
        self._pid: int | None = pid
        self._closing = False
        self._commands = os.fdopen(command_write, "wb")
        self._status = os.fdopen(status_read, "rb")
        try:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)  # a signal held meanwhile arrives now
        except BaseException:
            self.abort()
            raise

    # ---- the recorder interface the loop sees ----
    def start(self, scenario, plant, columns: tuple[str, ...]) -> None:
        # the child builds the same plant from the scenario (its model is drawn, its description shown)
        self._send(("start", scenario, tuple(columns)))

    def chunk(self, arrays: dict[str, np.ndarray], first_step: int) -> None:
        self._send(("chunk", {k: np.ascontiguousarray(v) for k, v in arrays.items()}, first_step))

    def finish(self, trajectory) -> None:
        """The run is over: the child starts closing the recording (or, while it must serve, flushes it).

        Closing goes on while the caller writes its other files; :meth:`close` waits for it and puts the
        file in place.
        """
        if self.serve_port is None:
            self._send(("close",))
            self._closing = True
        else:
            self._send(("flush",))
            self._reply()

    def close(self) -> None:
        """The child disconnects every sink and exits; the file is put in place."""
        if not self._closing:
            self._send(("close",))
            self._closing = True
        self._reply()
        self._end()
        if self._file is not None:
            f, self._file = self._file, None
            self.output.commit(f)

    def abort(self) -> None:
        """The run failed or was interrupted: the child is stopped, no file is left behind."""
        if self._pid is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self._pid, signal.SIGKILL)
        self._end()
        self._discard()

    def _end(self) -> None:
        for f in (self._commands, self._status):
            with contextlib.suppress(OSError):
                f.close()
        if self._pid is not None:
            pid, self._pid = self._pid, None
            os.waitpid(pid, 0)

    def _discard(self) -> None:
        if self._file is not None:
            with contextlib.suppress(OSError):
                self._file.close()
            self._file = None
        if self.output is not None:
            self.output.discard()

    def _send(self, message) -> None:
        try:
            pickle.dump(message, self._commands, protocol=pickle.HIGHEST_PROTOCOL)
            self._commands.flush()
        except OSError:  # the child is gone: its reason, if it gave one, is on the status pipe
            self._reply()
            self._ended_early()

    def _ended_early(self):
        """The child is gone without a word: say how it ended (a signal, an exit code), leave no file."""
        for f in (self._commands, self._status):
            with contextlib.suppress(OSError):
                f.close()
        how = "it is gone"
        if self._pid is not None:
            pid, self._pid = self._pid, None
            status = os.waitpid(pid, 0)[1]
            code = os.waitstatus_to_exitcode(status)
            how = f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit {code}"
        self.abort()
        raise OutputError("--rrd", f"the recording process ended early ({how}); no recording was written")

    def _reply(self) -> tuple:
        try:
            message = pickle.load(self._status)
        except (EOFError, OSError):
            self._ended_early()
        except BaseException:
            self.abort()
            raise
        if message[0] == "error":
            self.abort()
            raise OutputError(message[1], message[2])
        if message[0] == "bug":
            self.abort()
            raise RuntimeError(f"the recording process failed:\n{message[1]}")
        return message


class _InheritedFile:
    """The ``--rrd`` file as the child has it: a descriptor of the parent's reserved temporary (the
    Output interface _FilePump uses; the parent commits or discards the file itself)."""

    def __init__(self, fd: int, path: str):
        self.fd, self.path, self.option = fd, path, "--rrd"

    def open(self, *, binary: bool = True):
        return os.fdopen(self.fd, "wb")

    def commit(self, f) -> None:
        try:
            f.close()  # flushes; the parent syncs and renames
        except OSError as exc:
            raise OutputError(self.option, f"cannot write {self.path}: {exc.strerror}; nothing was replaced") from None

    def discard(self) -> None:
        pass


def _child(command_fd: int, status_fd: int, options: dict) -> int:
    """The recording process's work: RerunRecorder driven by the parent's messages. Returns the exit code."""
    os.dup2(2, 1)  # anything Rerun prints goes where a warning would, never into the command's output
    commands, status = os.fdopen(command_fd, "rb"), os.fdopen(status_fd, "wb")

    def say(*message) -> None:
        pickle.dump(message, status, protocol=pickle.HIGHEST_PROTOCOL)
        status.flush()

    # The parent's messages are read by a thread from the start, so that the parent never waits on the
    # pipe while Rerun is imported or a chunk is logged; a bounded queue holds back a parent far ahead.
    inbox: queue.Queue = queue.Queue(maxsize=QUEUED_CHUNKS)

    def read() -> None:
        try:
            while True:
                inbox.put(pickle.load(commands))
        except (EOFError, OSError, pickle.UnpicklingError):
            inbox.put(None)  # the parent is gone (or closed its end after "close")

    threading.Thread(target=read, name="commands", daemon=True).start()
    recorder = None
    try:
        from .recording import RerunRecorder

        recorder = RerunRecorder(**options)
        live = recorder.live
        # a file alone: chunks are logged COALESCED_ROWS at a time (fewer calls into Rerun, the same rows)
        pending: list[tuple[dict[str, np.ndarray], int]] = []  # (rows, first step), in order

        def send_pending() -> None:
            if pending:
                recorder.chunk({k: np.concatenate([c[k] for c, _ in pending]) for k in pending[0][0]}, pending[0][1])
                pending.clear()

        while True:
            message = inbox.get()
            if message is None:  # the parent is gone
                recorder.abort()
                return 1
            kind = message[0]
            if kind == "start":
                from .engines.loop import make_plant

                scenario = message[1]
                recorder.start(scenario, make_plant(scenario), message[2])
            elif kind == "chunk":
                pending.append((message[1], message[2]))
                rows = sum(len(c["t"]) for c, _ in pending)
                # a live sink gets what has come (all the chunks already waiting at once, never waiting
                # for more); a file waits for COALESCED_ROWS
                if rows >= COALESCED_ROWS or (live and inbox.empty()):
                    send_pending()
                continue
            send_pending()
            if kind == "flush":
                recorder.rec.flush()
                say("flushed")
            elif kind == "close":
                recorder.close()
                say("done")
                return 0
    except OutputError as exc:
        if recorder is not None:
            recorder.abort()
        say("error", exc.option, exc.message)
    except BaseException:
        import traceback

        say("bug", traceback.format_exc())
    return 1
