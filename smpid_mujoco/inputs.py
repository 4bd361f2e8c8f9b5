"""Open-loop input sequences: a CSV with columns t, u_main, u_tail, held between rows.

This is how a user replays inputs logged on a real TRMS. The values are in the
actuation's unit (N*m for ``torque``, V for ``rotor``); times start at 0 and
increase strictly; after the last row its values hold. Anything else is an
:class:`~smpid_mujoco.errors.InputError` that names the file, line and column.
"""

from __future__ import annotations

import csv
import math
import os
import stat
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

COLUMNS = ("t", "u_main", "u_tail")


@dataclass(frozen=True)
class InputSequence:
    """Open-loop inputs, zero-order held: t from 0, strictly increasing [s]; u_tail, u_main finite, in the
    actuation's unit. Checked when made (InputError naming the column)."""

    t: tuple[float, ...]
    u_tail: tuple[float, ...]
    u_main: tuple[float, ...]
    source: str = ""

    def __post_init__(self):
        where = self.source or "inputs"
        columns = {}
        for name in ("t", "u_tail", "u_main"):
            values = getattr(self, name)
            try:
                columns[name] = tuple(float(v) for v in values)
            except (TypeError, ValueError):
                raise InputError(f"{where}: {name}", "must be a sequence of numbers") from None
            object.__setattr__(self, name, columns[name])
        t = columns["t"]
        if not t:
            raise InputError(f"{where}: t", "is empty: give at least one row (t = 0)")
        if len(columns["u_tail"]) != len(t) or len(columns["u_main"]) != len(t):
            raise InputError(where, f"t, u_tail and u_main must be as long: {len(t)}, "
                             f"{len(columns['u_tail'])}, {len(columns['u_main'])}")  # fmt: skip
        for name, values in columns.items():
            bad = next((i for i, v in enumerate(values) if not math.isfinite(v)), None)
            if bad is not None:
                raise InputError(f"{where}: {name}", f"row {bad} is {values[bad]}: every value must be finite")
        if t[0] != 0.0:
            raise InputError(f"{where}: t", f"must start at 0, got {t[0]:g}")
        back = next((i for i in range(1, len(t)) if not t[i] > t[i - 1]), None)
        if back is not None:
            raise InputError(
                f"{where}: t", f"must increase strictly: t = {t[back]:g} at row {back} after {t[back - 1]:g}"
            )

    def at(self, t: float) -> tuple[float, float]:
        """(u_tail, u_main) held at time t (zero-order hold); yaw first, as everywhere."""
        i = bisect_right(self.t, t) - 1
        return self.u_tail[i], self.u_main[i]

    def check_limit(self, limit: float, unit: str, main_limit: float | None = None) -> None:
        """Every input within +-limit (the main motor's within +-main_limit where it has its own)."""
        limits = {"u_tail": limit, "u_main": limit if main_limit is None else main_limit}
        for name, values in (("u_tail", self.u_tail), ("u_main", self.u_main)):
            limit = limits[name]
            for i, v in enumerate(values):
                if abs(v) > limit:
                    raise InputError(
                        f"{self.source}: {name}",
                        f"= {v:g} {unit} at t = {self.t[i]:g} s is outside the motor limit +-{limit:g} {unit}",
                    )


MAX_CSV_BYTES = 256 * 2**20  # a CSV log larger than this is refused, not read into memory


def read_columns(path: str | Path, columns: tuple[str, ...], option: str) -> dict[str, tuple[float, ...]]:
    """A CSV's named columns as floats: header present, every cell finite, t from 0 and strictly increasing."""
    name = str(path)
    try:
        # utf-8-sig: a byte-order mark (as spreadsheet programs write) is accepted
        with open(path, newline="", encoding="utf-8-sig") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):  # /dev/zero, a pipe, a directory: no end, or no rows
                raise InputError(option, f"{name} is not a regular file (a CSV file is read whole)")
            if info.st_size > MAX_CSV_BYTES:
                raise InputError(option, f"{name} has {info.st_size:,} bytes; at most {MAX_CSV_BYTES:,} are read")
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise InputError(option, f"no such file: {name}") from None
    except UnicodeDecodeError as exc:
        raise InputError(option, f"{name} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except csv.Error as exc:
        raise InputError(option, f"{name} is not a readable CSV file: {exc}") from None
    except IsADirectoryError:
        raise InputError(option, f"{name} is not a regular file (a CSV file is read whole)") from None
    except OSError as exc:
        raise InputError(option, f"cannot read {name}: {exc.strerror or exc}") from None
    if not rows:
        raise InputError(name, f"empty file; expected a header with columns {', '.join(columns)}")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise InputError(
            name,
            f"missing column(s) {', '.join(missing)}; the header must name "
            f"{', '.join(columns)} (found: {', '.join(header) or 'nothing'})",
        )
    idx = [header.index(c) for c in columns]
    cols: list[list[float]] = [[] for _ in columns]
    lines: list[int] = []
    for line_no, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        for col, (c, j) in enumerate(zip(columns, idx)):
            cell = row[j].strip() if j < len(row) else ""
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{name} line {line_no}", f"{c} = {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{name} line {line_no}", f"{c} = {cell} must be finite")
            cols[col].append(v)
        lines.append(line_no)
    t = cols[0]
    if not t:
        raise InputError(name, "no data rows")
    if t[0] != 0.0:
        raise InputError(f"{name} line {lines[0]}", f"t must start at 0, got {t[0]:g} (shift the log's clock)")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise InputError(
                f"{name} line {lines[i]}",
                f"t = {t[i]:g} must be greater than the previous t = {t[i - 1]:g} (strictly increasing)",
            )
    return {c: tuple(v) for c, v in zip(columns, cols)}


def read_inputs(path: str | Path) -> InputSequence:
    """Parse and validate an inputs CSV (columns t, u_main, u_tail)."""
    c = read_columns(path, COLUMNS, "--inputs")
    return InputSequence(t=c["t"], u_tail=c["u_tail"], u_main=c["u_main"], source=str(path))
