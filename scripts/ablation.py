#!/usr/bin/env python
"""Why the MuJoCo model and the standard model differ, term by term.

The rigid-body plant's extra terms are switched off one at a time, in order,
until it is the standard model. After each switch the script prints the max
|deviation| from the MuJoCo model (which has all the terms) and from the
analytic model (which has none), per axis; the drop of the latter is what the
term accounts for. Open-loop profiles from smpid_mujoco.compare, torque
actuation, Coulomb friction off (so MuJoCo's frictionloss law stays out of it).

    .venv/bin/python scripts/ablation.py [--profiles steps,chirp,prbs] [--closed-loop] [--markdown]
"""

from __future__ import annotations

import argparse

import numpy as np

from smpid_mujoco.compare import TRIM_PITCH, profile, replace_terms
from smpid_mujoco.config import override, to_dict
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load

ORDER = (
    ("coriolis", "Coriolis coupling on yaw, -M11'(psi) psi' phi'"),
    ("centrifugal", "centrifugal moment on pitch, +1/2 M11'(psi) phi'^2"),
    ("varying_yaw_inertia", "yaw inertia M11(psi) -> I2"),
    ("tail_lever", "tail thrust's yaw lever l_t cos(psi) -> l_t"),
    ("gravity_from_com", "gravity from the centre of mass -> -Mg sin(psi)"),
)


def run(sc, kind, inputs, initial):
    changes = {"plant": {"kind": kind}}
    if initial is not None:
        changes["initial"] = to_dict(initial)
    tr = simulate(override(sc, changes), inputs=inputs)
    return np.column_stack([tr["yaw"], tr["pitch"]])


def ablate(sc, inputs, initial) -> list[tuple[str, np.ndarray, np.ndarray]]:
    mujoco = run(sc, "mujoco", inputs, initial)
    analytic = run(sc, "analytic", inputs, initial)
    rows = []
    current = sc
    rigid = run(current, "rigid", inputs, initial)
    rows.append(
        ("all rigid-body terms (the rigid plant)", np.abs(rigid - mujoco).max(0), np.abs(rigid - analytic).max(0))
    )
    for term, text in ORDER:
        current = replace_terms(current, **{term: False})
        rigid = run(current, "rigid", inputs, initial)
        rows.append((f"- {text}", np.abs(rigid - mujoco).max(0), np.abs(rigid - analytic).max(0)))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profiles", default="steps,chirp,prbs")
    ap.add_argument("--closed-loop", action="store_true", help="also the paper's closed loop")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    sc = load("paper", [{"plant": {"friction": "none"}}])
    cases = [(name, *profile(name, sc)) for name in args.profiles.split(",") if name]
    if args.closed_loop:
        cases.append(("closed-loop paper", None, None))
    print(f"torque actuation, Coulomb friction off, 10 s; profiles start at the {TRIM_PITCH} rad pitch trim")
    for name, inputs, initial in cases:
        rows = ablate(sc, inputs, initial)
        if args.markdown:
            print(f"\n**{name}** (max |deviation| [rad])\n")
            print("| rigid plant after removing | vs mujoco: yaw | pitch | vs analytic: yaw | pitch |")
            print("|---|---|---|---|---|")
            for label, dm, da in rows:
                print(f"| {label} | {dm[0]:.2e} | {dm[1]:.2e} | {da[0]:.2e} | {da[1]:.2e} |")
        else:
            print(f"\n{name}")
            for label, dm, da in rows:
                print(f"  {label:<62} vs mujoco {dm[0]:.2e} {dm[1]:.2e}   vs analytic {da[0]:.2e} {da[1]:.2e}")


if __name__ == "__main__":
    main()
