"""A row of a table read by name: the one helper that turns a lane's array row into a tuple.

numba keeps a tuple's values in registers, where an array row would be read again after every store into
the recording (it cannot rule out that they alias), so the lanes read each of their rows (kernels.law.LAW,
kernels.actuation.ROW, kernels.conditions.SENSORS, kernels.mujoco_inputs.STEP, kernels.standard.PARAMS,
the conditions' columns) once, as a tuple, at the start of a lane. :func:`unpacker` writes that function
from the row's column names — ``unpacker(SENSORS, COND)`` reads the sensors' columns of the conditions'
row — in place of a tuple of indices typed out per row. The function is compiled from this file's name,
so numba caches it as one of this module's. Each row's columns, with their units and sources, are the
tables of docs/rows.md.
"""

from __future__ import annotations

import zlib


def unpacker(names: tuple[str, ...], within: tuple[str, ...] | None = None, name: str = "row"):
    """a -> (a[i] for the position i of each of ``names`` in ``within``; default: ``names`` itself), as a
    tuple; ``name`` names the function, with a checksum of its columns (numba's cache tells functions of one
    file apart by their names: two unpackers of one name read the same columns)."""
    within = names if within is None else within
    columns = "".join(f"a[{within.index(n)}], " for n in names)
    name = f"{name}_{zlib.crc32(columns.encode()):08x}"
    namespace: dict = {}
    code = compile(f"def {name}(a):\n    return ({columns})\n", __file__, "exec")
    exec(code, {"__name__": __name__}, namespace)  # noqa: S102 - the row's columns, by name
    f = namespace[name]
    f.__doc__ = f"The row's columns {', '.join(names)} as a tuple (kernels.unpack.unpacker)."
    return f
