"""A run's result: named arrays, one row per control step, plus ``meta``; npz and csv files.

Row n holds the state at the start of step n (t = n * control_period) and what
was done during it: the references, the controller's internals at that sample
(s, the gains *used* in the step, E, Lm), its outputs v [rad/s^2] and the plant
inputs actually applied (u_tail, u_main, in the actuation's unit, in
``meta["units"]``); then the real-machine conditions (:data:`CONDITION_COLUMNS`:
what the controller saw, the moments that pushed the plant, the command it
computed before any delay). Columns a run does not have (the controller's in an
open-loop replay) are NaN, so every result has the same keys.

The row layout is declared once, here (:data:`STATE_COLUMNS`,
:data:`POLICY_COLUMNS`, :data:`INTERNAL_UNITS`): the loop packs rows in this
order, the files and recordings take names and units from it. Yaw comes before
pitch in every pair.

Files are written through :mod:`smpid_mujoco.outputs`: atomically (a unique
temporary file beside the target, renamed over it), or straight through to a
device or FIFO.
"""

from __future__ import annotations

import csv
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .outputs import Output, json_safe
from .schema import AxisControllerConfig, InitialState

INPUT_UNIT = "<input>"  # stands for the plant's input unit (N*m, V or rad/s^2)


def _unit(cls, name: str) -> str:
    return cls.__dataclass_fields__[name].metadata["unit"]


_GAIN_UNITS = {g: _unit(AxisControllerConfig, f"{g}0") for g in ("kp", "kd", "ki")}

# (name, unit): the state at the sample, then the references
STATE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t", "s"),
    ("yaw", "rad"),
    ("pitch", "rad"),
    ("yaw_rate", "rad/s"),
    ("pitch_rate", "rad/s"),
    ("yaw_ref", "rad"),
    ("pitch_ref", "rad"),
    ("yaw_ref_rate", "rad/s"),
    ("pitch_ref_rate", "rad/s"),
)
# what the policy (controller + actuation, or a replay) did at the sample
POLICY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("u_tail", INPUT_UNIT),
    ("u_main", INPUT_UNIT),
    ("v_yaw", "rad/s^2"),
    ("v_pitch", "rad/s^2"),
    ("s_yaw", "rad/s"),
    ("s_pitch", "rad/s"),
    *((f"{g}_yaw", _GAIN_UNITS[g]) for g in ("kp", "kd", "ki")),
    *((f"{g}_pitch", _GAIN_UNITS[g]) for g in ("kp", "kd", "ki")),
    ("E_yaw", "rad*s"),
    ("E_pitch", "rad*s"),
    ("lm_yaw", "rad/s^2"),
    ("lm_pitch", "rad/s^2"),
    ("sat_tail", "1"),
    ("sat_main", "1"),
)
# the real-machine conditions (smpid_mujoco/control/conditions.py): what the controller saw, the rates it used, the
# external moments applied and the command it computed (u_tail, u_main are what the plant got: the command
# of delay samples earlier). With the conditions off: the true angles and rates, zero moments, u itself.
CONDITION_COLUMNS: tuple[tuple[str, str], ...] = (
    ("yaw_meas", "rad"),
    ("pitch_meas", "rad"),
    ("yaw_rate_est", "rad/s"),
    ("pitch_rate_est", "rad/s"),
    ("dist_yaw", "N*m"),
    ("dist_pitch", "N*m"),
    ("u_tail_cmd", INPUT_UNIT),
    ("u_main_cmd", INPUT_UNIT),
)
# the plants' internal states, by the names plants give them
INTERNAL_UNITS: dict[str, str] = {
    "tail_rotor": _unit(InitialState, "tail_rotor"),
    "main_rotor": _unit(InitialState, "main_rotor"),
    "cross_reaction": _unit(InitialState, "cross_reaction"),
    "yaw_integral": "rad*s",
    "pitch_integral": "rad*s",
}


def column_names(
    internal_names: tuple[str, ...], *, conditions: bool = True, signals: tuple[tuple[str, str], ...] = ()
) -> tuple[str, ...]:
    """Every column of a run's rows, in order (without the condition columns: what the ideal loop packs);
    ``signals``: a controller's own columns (control.interface.extra_signals), after the policy's."""
    cond = CONDITION_COLUMNS if conditions else ()
    return tuple(n for n, _ in STATE_COLUMNS + POLICY_COLUMNS + tuple(signals) + cond) + tuple(internal_names)


def column_units(
    input_unit: str, internal_names: tuple[str, ...], signals: tuple[tuple[str, str], ...] = ()
) -> dict[str, str]:
    units = {n: (input_unit if u == INPUT_UNIT else u) for n, u in STATE_COLUMNS + POLICY_COLUMNS + CONDITION_COLUMNS}
    units.update({n: INTERNAL_UNITS[n] for n in internal_names})
    units.update(dict(signals))
    return units


@dataclass
class Trajectory:
    arrays: dict[str, np.ndarray]
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __len__(self) -> int:
        n_rows = getattr(self.arrays, "n_rows", None)  # a spilled run's columns (rows.SpilledColumns)
        return n_rows if n_rows is not None else len(self.arrays["t"])

    @property
    def diverged(self) -> dict | None:
        return self.meta.get("diverged")

    def meta_json(self) -> str:
        """``meta`` as strict JSON (NaN and infinities as null)."""
        return json.dumps(json_safe(self.meta), allow_nan=False)

    def write_npz(self, f) -> None:
        """Arrays plus ``meta`` (a JSON string), as an uncompressed .npz, into a binary file.

        What ``numpy.savez`` writes, one array at a time: a spilled run's columns are read one by one.
        """
        with zipfile.ZipFile(f, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as z:
            for name in [*self.arrays, "meta"]:
                value = np.array(self.meta_json()) if name == "meta" else self.arrays[name]
                with z.open(f"{name}.npy", mode="w", force_zip64=True) as entry:
                    np.lib.format.write_array(entry, np.asanyarray(value), allow_pickle=False)

    def write_csv(self, f, block: int = 65536) -> None:
        """Arrays as CSV with a header row (meta stays in the npz), into a text file; ``block`` rows at a time."""
        names = list(self.arrays)
        rows = getattr(self.arrays, "rows", None)  # a spilled run reads only the rows asked for
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for start in range(0, len(self), block):
            stop = start + block
            part = rows(start, min(stop, len(self))) if rows else {n: self.arrays[n][start:stop] for n in names}
            for row in zip(*(part[n].tolist() for n in names)):
                w.writerow([repr(v) for v in row])

    def save_npz(self, path: str | Path | Output) -> None:
        out = path if isinstance(path, Output) else Output(str(path), "path")
        out.write(self.write_npz, binary=True)

    def save_csv(self, path: str | Path | Output) -> None:
        out = path if isinstance(path, Output) else Output(str(path), "path")
        out.write(self.write_csv, binary=False)

    @classmethod
    def load_npz(cls, path: str | Path) -> Trajectory:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files if k != "meta"}
            meta = json.loads(str(z["meta"]))
        return cls(arrays, meta)


__all__ = ["POLICY_COLUMNS", "STATE_COLUMNS", "Trajectory", "column_names", "column_units"]
