"""The reference runs, stored: the guard that speed work leaves results unchanged.

    .venv/bin/python scripts/result_hashes.py            # compare with the stored runs
    .venv/bin/python scripts/result_hashes.py --write    # store them (only when results are meant to change)

Two stores, both written by ``--write`` from the same runs:

- ``tests/data/result_hashes.json``: the SHA-256 of every array of every case, and the environment that
  computed them (:func:`environment`: the locked libraries' versions, the CPU's vector features, the C
  library). In that environment results are bit-identical to the stored ones.
- ``tests/data/result_values.npz``: every 10th row of every array (and the last). Anywhere, each array
  equals its stored rows to within ``TOLERANCE`` of its largest magnitude.

Why both: the last bits of a run depend on more than the code. glibc picks its sin/cos/tanh variants by
CPU feature (FMA or not), and MuJoCo's C and Python's ``math`` both call them; with FMA switched off
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``) 24 of 25 arrays of the tastemirov2017 MuJoCo case change,
by at most 1e-14 of their scale (the spinning rotors amplify it the most; 1e-16 elsewhere). A change of
the code that is meant to leave results alone leaves the hashes alone; one that is not (a sign, a dropped
term, a time step) moves results by far more than 1e-9 — so outside the recorded environment the values
are still checked, tightly, and never skipped.

Regenerate only for a change that is meant to alter results, in the lock's environment (``make test``'s
venv), and say so in the commit. The cases: the paper's scenario on every plant and actuation, the rotor
scenarios on both forms of each identified model, and ``lab`` (real-machine conditions on) — each 2 s.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
STORED = DATA / "result_hashes.json"
VALUES = DATA / "result_values.npz"
TOLERANCE = 1e-9  # of an array's largest magnitude; the spread across C libraries is 1e-14 (docstring)
EVERY = 10  # rows kept in the values store
CASES: dict[str, tuple[str, dict]] = {
    "paper/mujoco/torque": ("paper", {}),
    "paper/mujoco/rotor": ("paper", {"plant.actuation": "rotor"}),
    "paper/rigid/torque": ("paper", {"plant.kind": "rigid"}),
    "paper/analytic/torque": ("paper", {"plant.kind": "analytic"}),
    "paper/analytic/rotor": ("paper", {"plant.kind": "analytic", "plant.actuation": "rotor"}),
    "paper/second-order": ("paper", {"plant.kind": "second-order"}),
    "trms-rotor/mujoco": ("trms-rotor", {}),
    "trms-rotor-models/tastemirov2017/mujoco": ("trms-rotor-models", {}),
    "trms-rotor-models/tastemirov2017/analytic": ("trms-rotor-models", {"plant.kind": "analytic"}),
    "trms-rotor-models/rotondo2013/mujoco": ("trms-rotor-models", {"plant.model": "rotondo2013"}),
    "trms-rotor-models/rotondo2013/analytic": (
        "trms-rotor-models",
        {"plant.model": "rotondo2013", "plant.kind": "analytic"},
    ),
    "lab/mujoco": ("lab", {}),
    "lab/analytic/disturbed": (
        "lab",
        {"plant.kind": "analytic", "disturbance.yaw.noise_std": 0.01, "disturbance.pitch.sine_amplitude": 0.02},
    ),
}
SECONDS = 2.0


def environment() -> dict[str, str]:
    """What the last bits of a run depend on besides the code (module docstring)."""
    from importlib.metadata import version

    flags: set[str] = set()
    vendor = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "flags":
                flags = set(value.split())
            elif key.strip() == "vendor_id":
                vendor = value.strip()
            if flags and vendor:
                break
    except OSError:  # not Linux: the processor's name stands for its features
        vendor = platform.processor()
    features = sorted(flags & {"fma", "avx", "avx2", "avx512f", "sse4_2"})
    return {
        "python": platform.python_version(),
        "numpy": version("numpy"),
        "mujoco": version("mujoco"),
        "machine": platform.machine(),
        "libc": "-".join(platform.libc_ver()),
        "cpu": f"{vendor} {' '.join(features)}".strip(),
        "glibc_tunables": os.environ.get("GLIBC_TUNABLES", ""),  # can switch the CPU's variants off
    }


def case_arrays(name: str) -> dict[str, np.ndarray]:
    from smpid_mujoco import load_scenario, simulate

    base, overrides = CASES[name]
    tr = simulate(load_scenario(base, overrides={**overrides, "run.duration": SECONDS}))
    return dict(sorted(tr.arrays.items()))


def hashes(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    return {k: hashlib.sha256(v.tobytes()).hexdigest() for k, v in arrays.items()}


def kept_rows(v: np.ndarray) -> np.ndarray:
    """The rows the values store keeps: every EVERY-th and the last."""
    rows = np.r_[np.arange(0, len(v), EVERY), len(v) - 1] if len(v) else np.arange(0)
    return v[rows]


def value_differences(name: str, arrays: dict[str, np.ndarray], stored) -> list[str]:
    """The arrays of case ``name`` that differ from their stored rows by more than TOLERANCE of their scale."""
    return row_differences(name, {k: kept_rows(v) for k, v in arrays.items()}, stored)


def row_differences(name: str, rows: dict[str, np.ndarray], stored) -> list[str]:
    """As value_differences, for arrays already cut to the kept rows."""
    differ = []
    for k, got in rows.items():
        want = stored[f"{name}:{k}"]
        if got.shape != want.shape:
            differ.append(f"{k} (shape {got.shape}, stored {want.shape})")
            continue
        got, want = got.astype(float), want.astype(float)
        scale = float(np.nanmax(np.abs(want))) if np.isfinite(want).any() else 0.0
        same_gaps = np.array_equal(np.isnan(got), np.isnan(want))
        err = float(np.nanmax(np.abs(got - want))) if got.size and same_gaps else (0.0 if same_gaps else np.inf)
        if not err <= TOLERANCE * max(scale, 1e-300):
            differ.append(f"{k} (off by {err:.3g}, scale {scale:.3g})")
    return differ


def main(argv: list[str]) -> int:
    runs = {name: case_arrays(name) for name in CASES}
    if "--write" in argv:
        STORED.write_text(
            json.dumps({"environment": environment(), "hashes": {c: hashes(a) for c, a in runs.items()}},
                       indent=1, sort_keys=True) + "\n"
        )  # fmt: skip
        np.savez_compressed(VALUES, **{f"{c}:{k}": kept_rows(v) for c, a in runs.items() for k, v in a.items()})
        print(f"stored {sum(len(a) for a in runs.values())} arrays of {len(runs)} cases in {STORED} and {VALUES}")
        return 0
    stored = json.loads(STORED.read_text())
    same_env = stored["environment"] == environment()
    with np.load(VALUES) as values:
        off = [f"{c}:{d}" for c, a in runs.items() for d in value_differences(c, a, values)]
    bits = [f"{c}:{k}" for c, a in runs.items() for k, h in hashes(a).items() if stored["hashes"][c].get(k) != h]
    print("values: " + ("within tolerance of the stored runs" if not off else f"{len(off)} differ: {off[:10]}"))
    print(
        ("hashes (the recorded environment): " if same_env else "hashes (another environment, not required): ")
        + ("identical" if not bits else f"{len(bits)} arrays differ")
    )
    return 0 if not off and (not same_env or not bits) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
