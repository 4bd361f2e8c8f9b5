"""The robustness study with every controller tuned by the same procedure and the same budget.

``campaigns/robustness.toml`` compares the paper's law, its frozen-gain variant and the PID as they are
configured (the sliding-mode ones by hand for the nominal machine, the PID by pole placement). Here each
is first tuned by ``smpid-mujoco tune`` (differential evolution, seed 0) over four of its own constants
with the same budget of runs, on training draws of the campaign (its own seed), and then all are judged
on fresh draws (a held-out seed, the campaign's full number of cases), the base and the tuned values
side by side. The controller's model stays nominal throughout (the draws change the plant only).

    .venv/bin/python scripts/fair_study.py [--budget 2000] [--train-cases 40] [--cases 1000] \\
        [--out results/study/fair.md]

``make fair-study`` runs it as shipped; tests/test_campaign.py runs a reduced version.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from smpid_mujoco.campaign import load_campaign
from smpid_mujoco.campaign.report import wilson
from smpid_mujoco.campaign.tune import evaluate, tune
from smpid_mujoco.outputs import Output

ROOT = Path(__file__).resolve().parents[1]
# each controller's four own constants, tuned within the same kind of bounds
FIELDS = {
    "smpid": "controller.yaw.lam=0.5:60,controller.pitch.lam=0.5:60,"
    "controller.yaw.boundary_layer=0.01:1,controller.pitch.boundary_layer=0.01:1",
    "fixed-gains": "controller.yaw.lam=0.5:60,controller.pitch.lam=0.5:60,"
    "controller.yaw.boundary_layer=0.01:1,controller.pitch.boundary_layer=0.01:1",
    "pid": "controller.yaw.pid_bandwidth=0.1:12,controller.pitch.pid_bandwidth=0.1:12,"
    "controller.yaw.pid_plant_damping=0:5,controller.pitch.pid_plant_damping=0:5",
}


def rate(success: float, n: int) -> str:
    lo, hi = wilson(round(success * n), n)
    return f"{100 * success:.1f} % ({100 * lo:.1f}–{100 * hi:.1f})"


def study(campaign_file: Path, budget: int, train_cases: int, cases: int, work: Path) -> list[str]:
    base = load_campaign(campaign_file)
    held_out = base.seed + 1
    lines = [
        f"# The robustness study, each controller tuned with the same budget ({budget} runs)",
        "",
        f"`{campaign_file.name}` (base `{base.base}`): tuned by `smpid-mujoco tune` (differential evolution, seed 0) "
        f"on {train_cases} training cases (seed {base.seed}), judged on {cases} fresh cases (seed {held_out}). "
        "Success by the campaign's rotor goal, 95 % Wilson intervals; the controller's model nominal.",
        "",
        "| controller | fields tuned | tuned values | held-out success, as configured | held-out success, tuned |",
        "|---|---|---|---|---|",
    ]
    for kind, fields in FIELDS.items():
        c = dataclasses.replace(base, cases=train_cases, grid={}, fixed={**base.fixed, "controller.kind": kind})
        t0 = time.perf_counter()
        r = tune(c, fields, budget, work / kind, seed=0, held_out_seed=held_out, quiet=True)
        tuning = time.perf_counter() - t0
        fresh = dataclasses.replace(c, cases=cases, seed=held_out)
        base_values = {f.name: f.base for f in r.fields}
        (b, _), (tuned, _) = evaluate(fresh, [base_values, r.tuned])
        names = ", ".join(f"`{f.name.removeprefix('controller.')}`" for f in r.fields)
        values = ", ".join(f"{v:.3g}" for v in r.tuned.values())
        lines.append(f"| {kind} | {names} | {values} | {rate(b, cases)} | {rate(tuned, cases)} |")
        print(f"{kind}: tuned in {tuning:.1f} s; held-out {100 * b:.1f} % -> {100 * tuned:.1f} %", flush=True)
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "robustness.toml")
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--train-cases", type=int, default=40)
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="smpid-fair-") as work:
        text = "\n".join(study(args.campaign, args.budget, args.train_cases, args.cases, Path(work)))
    print(text)
    if args.out is not None:
        Output(args.out, "--out").write_text(text)  # atomic: the old file or the new one


if __name__ == "__main__":
    main()
