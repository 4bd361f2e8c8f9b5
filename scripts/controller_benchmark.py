"""The controller interface's cost, measured side by side in one run (issue 31): the built-in law through
the interface against the code before it (``--before DIR``: a checkout of an earlier commit, e.g. made
with ``git worktree add /tmp/before <commit>``), serially (the readable loop, analytic), in the fused
MuJoCo loop, and as analytic lanes; and a user's controller written as plain functions (docs/examples/
pd_gravity.py) and the super-twisting controller as lanes against the built-in law's lanes (target: at
most 1.2 x its lane-step). Each measurement runs in a fresh process (numba's cache warm: each is run once
first), alternating between the trees; medians of ``--repeat``.

    .venv/bin/python scripts/controller_benchmark.py --before /tmp/before [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = r"""
import json, sys, time
sys.path.insert(0, {examples!r})
from smpid_mujoco.scenarios import load
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.engines.batch import run_batch
what = {what!r}
def scenario(kind, plant, seconds, options=None, **extra):
    c = {{"kind": kind, **({{"options": options}} if options else {{}}), **extra}}
    return load("trms-rotor", [{{"plant": {{"kind": plant}}, "run": {{"duration": seconds}}, "controller": c}}])
if what == "serial":
    s = scenario("smpid", "analytic", 10.0)
    t = time.perf_counter(); simulate(s, fuse=False); dt = time.perf_counter() - t
    print(json.dumps(dt / s.run.n_steps * 1e6))  # us per step
elif what == "fused":
    s = scenario("smpid", "mujoco", 10.0)
    t = time.perf_counter(); simulate(s); dt = time.perf_counter() - t
    print(json.dumps(dt / s.run.n_steps * 1e6))
else:
    kind = {{"lanes": "smpid", "pd-lanes": "pd_gravity:PDGravity", "st-lanes": "super-twisting"}}[what]
    extra = {{"cross_reaction_feedforward": True}} if what == "pd-lanes" else {{}}
    lanes = [scenario(kind, "analytic", 10.0, **extra) for _ in range(64)]
    run_batch(lanes[:1])  # compiled (or loaded) first
    t = time.perf_counter(); run_batch(lanes); dt = time.perf_counter() - t
    print(json.dumps(dt / (len(lanes) * lanes[0].run.n_steps) * 1e6))  # us per lane-step
"""


def measure(tree: Path, what: str) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    code = PROBE.format(examples=str(ROOT / "docs" / "examples"), what=what)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(json.loads(r.stdout.strip().splitlines()[-1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="a checkout of the code before the interface")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rows = []
    label = {"serial": "the readable loop, analytic", "fused": "the fused loop, MuJoCo", "lanes": "analytic lanes"}
    for what in ("serial", "fused", "lanes"):
        for tree in (args.before, ROOT):  # warm numba's caches of both trees
            measure(tree, what)
        before, after = [], []
        for _ in range(args.repeat):
            before.append(measure(args.before, what))
            after.append(measure(ROOT, what))
        b, a = statistics.median(before), statistics.median(after)
        rows.append((f"the paper's law, {label[what]}: before -> after", b, a, a / b))
    for what in ("lanes", "pd-lanes", "st-lanes"):
        measure(ROOT, what)
    law = [measure(ROOT, "lanes") for _ in range(args.repeat)]
    for what, name in (("pd-lanes", "a user's PD (plain functions)"), ("st-lanes", "super-twisting")):
        own = [measure(ROOT, what) for _ in range(args.repeat)]
        b, a = statistics.median(law), statistics.median(own)
        rows.append((f"{name} as lanes, against the paper's law's lanes", b, a, a / b))
    print("| what | before / reference [us per step] | after [us per step] | ratio |")
    print("|---|---|---|---|")
    for name, b, a, ratio in rows:
        print(f"| {name} | {b:.3f} | {a:.3f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
