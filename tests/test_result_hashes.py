"""Results stay as stored: every array of the reference runs equals its stored rows to within
TOLERANCE of its scale everywhere, and is bit-identical to its stored SHA-256 in the environment that
recorded them (the lock's libraries on the same kind of CPU and C library).

The cases, the tolerance, why both, and the regeneration command are in scripts/result_hashes.py. A
failure names the case and the arrays that differ.
"""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("result_hashes", ROOT / "scripts" / "result_hashes.py")
result_hashes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(result_hashes)
STORED = json.loads(result_hashes.STORED.read_text())


@pytest.fixture(scope="module")
def values():
    with np.load(result_hashes.VALUES) as v:
        yield {k: v[k] for k in v.files}


@pytest.mark.parametrize("case", list(result_hashes.CASES))
def test_every_array_matches_the_stored_run(case, values):
    arrays = result_hashes.case_arrays(case)
    assert sorted(arrays) == sorted(STORED["hashes"][case]), "the columns changed"
    differ = result_hashes.value_differences(case, arrays, values)
    assert not differ, f"{case}: {differ} (scripts/result_hashes.py explains when to regenerate)"
    if STORED["environment"] == result_hashes.environment():
        got = result_hashes.hashes(arrays)
        bits = [k for k in got if got[k] != STORED["hashes"][case][k]]
        assert not bits, f"{case}: {bits} are not bit-identical in the recorded environment"


def test_the_tolerance_sees_a_change_of_one_part_in_a_million(values):
    """The value check is tight: the stored rows pass, the same rows scaled by 1 + 1e-6 do not."""
    case = "paper/analytic/torque"
    rows = {k.split(":", 1)[1]: v for k, v in values.items() if k.startswith(case + ":")}
    assert result_hashes.row_differences(case, rows, values) == []
    nudged = {k: v * (1 + 1e-6) if v.dtype.kind == "f" else v for k, v in rows.items()}
    assert "yaw " in " ".join(result_hashes.row_differences(case, nudged, values))
