"""A run's rows while it runs: packed per step, moved into a column-major table, sent to a recorder, and,
for long runs, spilled to an unnamed temporary file so that memory stays bounded by a block, not the run.

The loop appends each step's row as packed doubles to a small buffer (cheaper per step than any numpy
write). Every ``every`` steps :meth:`Rows.block_done` moves the buffer into the table, and hands the
recorder (if any) the rows it has not had once ``chunk`` of them are waiting. A run given a ``spill_dir``
holds at most SPILL_ROWS rows in memory: a full table goes to the temporary file as one block (column by
column), after the recorder has had its rows, and the finished run's columns are read back from the file
one column at a time (:class:`SpilledColumns`). The file is made with :func:`tempfile.TemporaryFile`:
it has no name (or loses it at once), so an error, a signal or kill -9 leaves nothing behind.

In the ideal loop (no sensors, delay or disturbance) the condition columns are, by definition, other
columns or zero: they are not packed per step but aliased at the end (IDEAL_ALIASES: read-only views).
"""

from __future__ import annotations

import os
import struct
import tempfile
from collections.abc import Iterator, Mapping

import numpy as np

IDEAL_ALIASES = {
    "yaw_meas": "yaw",
    "pitch_meas": "pitch",
    "yaw_rate_est": "yaw_rate",
    "pitch_rate_est": "pitch_rate",
    "u_tail_cmd": "u_tail",
    "u_main_cmd": "u_main",
}

BLOCK = 4096  # steps between moves of the packed buffer into the table
SPILL_ROWS = 4 * BLOCK  # rows a spilling run holds in memory (16,384: 3.5 MB of 27 columns)


class Rows:
    """The rows of one run (module docstring).

    ``names`` are the trajectory's columns, in order; ``packed`` the names in a packed row (those not
    packed are IDEAL_ALIASES or a disturbance column of zeros). ``n_rows`` is the most rows the run can
    have. ``recorder`` gets ``chunk`` rows at a time while the run goes (None: all at the end, or at
    each spill).
    """

    def __init__(self, names, packed, n_rows: int, *, recorder=None, chunk: int | None = None, spill_dir=None):
        self.names, self.packed = tuple(names), tuple(packed)
        self._index = {n: j for j, n in enumerate(self.packed)}
        self.spill_dir = os.fspath(spill_dir) if spill_dir is not None else None
        spills = self.spill_dir is not None and n_rows > SPILL_ROWS
        self.table = np.empty((len(self.packed), SPILL_ROWS if spills else max(n_rows, 1)))
        self.buffer = bytearray()
        self.pack = struct.Struct(f"{len(self.packed)}d").pack
        self.recorder, self.chunk = recorder, chunk
        self.every = min(chunk, BLOCK) if chunk else BLOCK
        self.moved = 0  # rows out of the buffer (in the table or the file)
        self.base = 0  # rows in the file; the table holds rows base..moved
        self.sent = 0  # rows the recorder has had
        self.file = None
        self.blocks: list[int] = []  # rows per block in the file

    def block_done(self) -> None:
        """Every ``every`` steps: move the buffer into the table, and send the recorder a due chunk."""
        self.flush()
        if self.chunk and self.moved - self.sent >= self.chunk:
            self.send()

    def flush(self) -> None:
        if not self.buffer:
            return
        block = np.frombuffer(self.buffer, dtype=float).reshape(-1, len(self.packed))
        m = len(block)
        if self.moved - self.base + m > self.table.shape[1]:
            self._spill()
        at = self.moved - self.base
        self.table[:, at : at + m] = block.T
        self.moved += m
        del block  # the buffer can be resized only once no view of it is left
        del self.buffer[:]

    def send(self) -> None:
        """Hand the recorder the rows it has not had."""
        if self.recorder is not None and self.moved > self.sent:
            self.recorder.chunk(self.columns(self.sent), self.sent)
            self.sent = self.moved

    def _spill(self) -> None:
        self.send()  # the recorder has every row before it leaves memory
        if self.file is None:
            self.file = tempfile.TemporaryFile(dir=self.spill_dir)
        k = self.moved - self.base
        for row in self.table[:, :k]:  # each a contiguous column of the block
            self.file.write(memoryview(row))
        self.blocks.append(k)
        self.base = self.moved  # the table is written over: Rerun's send_columns copies what it is given

    def columns(self, start: int = 0, stop: int | None = None) -> dict[str, np.ndarray]:
        """Rows start..stop of every column, from the table (start >= base); contiguous views."""
        stop = self.moved if stop is None else stop
        a, b = start - self.base, stop - self.base
        out, zeros = {}, None
        for name in self.names:
            j = self._index.get(name)
            if j is None:
                alias = IDEAL_ALIASES.get(name)
                if alias is not None:
                    view = self.table[self._index[alias], a:b].view()
                else:  # a disturbance column of the ideal loop
                    zeros = np.zeros(b - a) if zeros is None else zeros
                    view = zeros.view()
                view.flags.writeable = False
                out[name] = view
            else:
                out[name] = self.table[j, a:b]
        return out

    def finish(self) -> Mapping[str, np.ndarray]:
        """The run is over: the recorder gets the rest; every column, in memory or read from the file."""
        self.flush()
        self.send()
        if self.file is None:
            return self.columns()
        self._spill()
        self.table = None
        self.file.flush()
        return SpilledColumns(self.file, self.blocks, self.packed, self.names)


class SpilledColumns(Mapping):
    """The columns of a spilled run: each read from the file when asked for (a fresh array each time).

    The file holds blocks one after another; a block of m rows holds each packed column's m doubles in
    turn. :meth:`rows` reads a range of rows of every column (what a CSV writer needs).
    """

    def __init__(self, file, blocks: list[int], packed: tuple[str, ...], names: tuple[str, ...]):
        self.file, self.blocks, self.packed, self.names = file, list(blocks), packed, names
        self._index = {n: j for j, n in enumerate(packed)}
        self.n_rows = sum(self.blocks)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        return self._read(name, 0, self.n_rows)

    def rows(self, start: int, stop: int) -> dict[str, np.ndarray]:
        return {name: self._read(name, start, stop) for name in self.names}

    def _read(self, name: str, start: int, stop: int) -> np.ndarray:
        if name not in self.names:
            raise KeyError(name)
        j = self._index.get(name)
        if j is None:
            alias = IDEAL_ALIASES.get(name)
            if alias is None:  # a disturbance column of the ideal loop
                return np.zeros(stop - start)
            j = self._index[alias]
        out = np.empty(max(stop - start, 0))
        fd, width = self.file.fileno(), len(self.packed)
        offset = first = 0  # the block's offset in the file and its first row
        for m in self.blocks:
            a, b = max(start, first), min(stop, first + m)
            if a < b:
                _pread_into(fd, memoryview(out[a - start : b - start]).cast("B"), offset + 8 * (j * m + a - first))
            offset += 8 * width * m
            first += m
        return out


def _pread_into(fd: int, view: memoryview, offset: int) -> None:
    while view:
        n = os.preadv(fd, [view], offset)
        if n == 0:
            raise OSError(f"the run's temporary file ended early at byte {offset}")
        view, offset = view[n:], offset + n
