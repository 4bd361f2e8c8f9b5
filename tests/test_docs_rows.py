"""docs/rows.md's tables are the kernels' rows: every table's index and name columns, in order, are the
tuple its heading names, and the standard model's units are params.TRMSParams's own."""

from __future__ import annotations

import dataclasses
import importlib
import re
from pathlib import Path

from smpid_mujoco.params import TRMSParams

DOC = Path(__file__).resolve().parents[1] / "docs" / "rows.md"


def tables() -> dict[str, list[tuple[int, str, str]]]:
    """heading's dotted name -> [(index, name, unit)] of the table under it."""
    out, current = {}, None
    for line in DOC.read_text().splitlines():
        m = re.match(r"## `([\w.]+)`", line)
        if m:
            current = out.setdefault(m.group(1), [])
        elif current is not None and re.match(r"\| \d+ \|", line):
            index, name, unit = (cell.strip() for cell in line.strip("|").split("|")[:3])
            current.append((int(index), name, unit))
    return out


def resolve(dotted: str):
    module, name = dotted.rsplit(".", 1)
    return getattr(importlib.import_module(f"smpid_mujoco.{module}"), name)


def test_every_row_is_documented_in_order():
    from smpid_mujoco.kernels.conditions import SENSORS

    found = tables()
    assert set(found) == {"kernels.law.LAW", "kernels.actuation.ROW", "kernels.conditions.SENSORS",
                          "engines.batch_kernel.COND", "kernels.mujoco_inputs.STEP", "kernels.standard.PARAMS",
                          "engines.batch_kernel.REF"}  # fmt: skip
    for dotted, rows in found.items():
        names = resolve(dotted)
        start = len(SENSORS) if dotted.endswith("COND") else 0  # COND's table goes on from SENSORS's
        assert [i for i, _, _ in rows] == list(range(start, len(names))), dotted
        assert tuple(n for _, n, _ in rows) == names[start:], dotted


def test_the_standard_models_units_are_its_parameter_sets():
    units = {f.name: f.metadata["unit"] for f in dataclasses.fields(TRMSParams)}
    for _, name, unit in tables()["kernels.standard.PARAMS"]:
        assert unit == units[name], name
