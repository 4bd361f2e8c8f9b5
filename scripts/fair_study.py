"""The study with every controller tuned by the same procedure and the same budget, judged on fresh draws.

Three conditions, all on the voltage-limited TRMS (rotor actuation, analytic plant: lanes), the
controller's model nominal (the draws change the plant only):

- ``campaigns/robustness.toml``: +-20 % plant uncertainty on the standard model, ideal sensors;
- ``campaigns/robustness_lab.toml``: the same draws under the lab's sensors (4096-count encoders, 1e-3 rad
  noise, the command a sample late), rates by the filtered difference unless the variant says otherwise;
- ``campaigns/published_models.toml``: the three published models (a grid; each plant's controller
  believes that model's published values) under the lab's sensors.

The variants: the paper's law as published (``smpid``: sgn(s), no boundary layer), its boundary-layer
variant (``smpid-bl``), the same law with frozen gains (``fixed-gains``), the conventional PID, and — where
rates are estimated — the boundary-layer law with the Kalman filter's (``smpid-kalman``) and the extended
state observer's (``smpid-eso``) rates. Each is tuned by ``smpid-mujoco tune`` (differential evolution, seed
0) over four of its own constants with the same budget of runs on training draws (the campaign's seed),
then the base and the tuned values are judged on fresh draws (the campaign's seed + 1).

    .venv/bin/python scripts/fair_study.py [--budget 2000] [--train-cases 40] [--cases 1000] \\
        [--workers 2] [--out results/study/fair.md]

With ``--out F.md`` it writes F.md and the figure F.png (:func:`figure`). ``make fair-study`` runs it as
shipped (≈ 18 min here); tests/test_campaign.py runs a reduced version.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from smpid_mujoco.campaign import load_campaign
from smpid_mujoco.campaign.report import rate_text
from smpid_mujoco.campaign.run import run_rows
from smpid_mujoco.campaign.tune import tune
from smpid_mujoco.outputs import Output

ROOT = Path(__file__).resolve().parents[1]
LAM = "controller.yaw.lam=0.5:60,controller.pitch.lam=0.5:60,"
PHI = "controller.yaw.boundary_layer=0.01:1,controller.pitch.boundary_layer=0.01:1"
SIGN = {"controller.yaw.boundary_layer": 0.0, "controller.pitch.boundary_layer": 0.0,
        "controller.yaw.dead_zone": 0.0, "controller.pitch.dead_zone": 0.0}  # fmt: skip
# each variant: what it sets on the condition's campaign, the four fields it tunes, and whether it needs
# estimated rates (a condition with sensors)
VARIANTS = {
    "smpid": ({"controller.kind": "smpid", **SIGN}, LAM + "controller.yaw.k=0.05:5,controller.pitch.k=0.05:5", False),
    "smpid-bl": ({"controller.kind": "smpid"}, LAM + PHI, False),
    "fixed-gains": ({"controller.kind": "fixed-gains"}, LAM + PHI, False),
    "pid": (
        {"controller.kind": "pid"},
        "controller.yaw.pid_bandwidth=0.1:12,controller.pitch.pid_bandwidth=0.1:12,"
        "controller.yaw.pid_plant_damping=0:5,controller.pitch.pid_plant_damping=0:5",
        False,
    ),
    "smpid-kalman": ({"controller.kind": "smpid", "sensors.rate": "kalman"}, LAM + PHI, True),
    "smpid-eso": ({"controller.kind": "smpid", "sensors.rate": "eso"}, LAM + PHI, True),
}
# each condition: its campaign, whether it has sensors, and the training cases per grid point (so that an
# evaluation is ≈ the same number of runs everywhere)
CONDITIONS = {
    "±20 % uncertainty, ideal sensors": ("robustness.toml", False, 1),
    "±20 % uncertainty, lab sensors and delay": ("robustness_lab.toml", True, 1),
    "the published models, lab sensors and delay": ("published_models.toml", True, 3),
}


def _judge(campaign, values: dict) -> tuple[np.ndarray, list]:
    """Every run's success of ``campaign`` with ``values`` laid over [set], and each run's grid point."""
    c = dataclasses.replace(campaign, fixed={**campaign.fixed, **values})
    rows = run_rows(c, range(c.runs), batch=True)
    return np.array([bool(r["success"]) for r in rows]), [r["grid"] for r in rows]


def _job(job: tuple) -> tuple:
    """One (condition, variant): tune on the training draws, judge base and tuned values on fresh ones."""
    condition, name, campaign_file, points, budget, train_cases, cases, work = job
    sets, fields, _ = VARIANTS[name]
    full = load_campaign(campaign_file)
    grid = {k: v for k, v in full.grid.items() if k != "controller.kind"}  # the variant sets the controller
    base = dataclasses.replace(full, grid=grid, fixed={**full.fixed, **sets})
    train = dataclasses.replace(base, cases=max(1, train_cases // points))
    # differential evolution: the optimiser results/study/fair.md was made with (tune's default is now
    # CMA-ES, the bench's: docs/bench.md)
    r = tune(train, fields, budget, work / f"{campaign_file.stem}-{name}", seed=0, quiet=True,
             optimizer="differential-evolution")  # fmt: skip
    fresh = dataclasses.replace(base, cases=max(1, cases // points), seed=full.seed + 1)
    judged = [_judge(fresh, {f.name: f.base for f in r.fields}), _judge(fresh, r.tuned)]
    labels = [str(p.get("plant.model", "")) for p in fresh.grid_points]
    print(f"{condition} / {name}: held-out {100 * judged[0][0].mean():.1f} % -> {100 * judged[1][0].mean():.1f} %",
          flush=True)  # fmt: skip
    return condition, name, r.fields, r.tuned, judged, labels, train.runs


def study(budget: int, train_cases: int, cases: int, work: Path, workers: int = 2,
          conditions: dict = CONDITIONS, folder: Path = ROOT / "campaigns") -> list[str]:  # fmt: skip
    jobs = [
        (condition, name, folder / file, points, budget, train_cases, cases, work)
        for condition, (file, sensors, points) in conditions.items()
        for name, (_, _, needs_sensors) in VARIANTS.items()
        if sensors or not needs_sensors
    ]
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(jobs)))) as pool:
        done = list(pool.map(_job, jobs))
    lines = [
        f"# The study, each controller tuned with the same budget ({budget} runs)",
        "",
        f"`scripts/fair_study.py` (`make fair-study`): every variant tuned by `smpid-mujoco tune` (differential "
        f"evolution, seed 0) over four of its own constants on ≈ {train_cases} training runs (the campaign's seed), "
        f"then the configured (base) and the tuned values judged on ≈ {cases} fresh runs (the "
        "campaign's seed + 1). Success by the campaigns' rotor goal (both axes within 0.01 rad of the reference "
        "from 15 s on, no motor saturated over the last second), 95 % Wilson intervals; the controller's model "
        "nominal.",
        "",
    ]
    for condition, (file, _, points) in conditions.items():
        rows = [d for d in done if d[0] == condition]
        per_model = points > 1
        head = "| variant | tuned values | held-out, as configured | held-out, tuned |"
        if per_model:
            head += " " + " | ".join(f"tuned: {m}" for m in rows[0][5]) + " |"
        lines += [f"## {condition} (`campaigns/{file}`)", "", head,
                  "|---|---|---|---|" + "---|" * (len(rows[0][5]) if per_model else 0)]  # fmt: skip
        for _, name, fields, tuned, judged, labels, _ in rows:
            values = ", ".join(f"{f.name.removeprefix('controller.')} {tuned[f.name]:.3g}" for f in fields)
            (b, _), (t, grid) = judged
            line = f"| {name} | {values} | {rate_text(b.mean(), b.size)} | {rate_text(t.mean(), t.size)} |"
            if per_model:
                grid = np.array(grid)
                for j in range(len(labels)):
                    line += f" {rate_text(t[grid == j].mean(), int((grid == j).sum()))} |"
            lines.append(line)
        lines.append("")
    return lines


def figure(text: str, path: Path) -> None:
    """fair.md's held-out success as bars: per variant, one bar per condition (tuned, with its 95 %
    interval), a hollow marker at the configured values' rate. Drawn from the table's text, so that the
    figure is the table's."""
    import matplotlib

    matplotlib.use("Agg")  # headless
    import matplotlib.pyplot as plt

    sections = [b for b in text.split("\n## ")[1:]]
    names = list(VARIANTS)
    fig, ax = plt.subplots(figsize=(10, 4.2))
    width = 0.8 / len(sections)
    for j, block in enumerate(sections):
        title = block.splitlines()[0].split(" (`")[0]
        cells = {r.split(" | ")[0][2:]: r.split(" | ") for r in block.splitlines() if r.startswith("| ")}
        xs, tuned, lo, hi, base = [], [], [], [], []
        for i, name in enumerate(names):
            if name not in cells:
                continue
            b, t = (c.split(" %")[0] for c in cells[name][2:4])
            interval = cells[name][3].split("(")[1].split(")")[0].split("–")
            xs.append(i + (j - (len(sections) - 1) / 2) * width)
            tuned.append(float(t))
            lo.append(float(t) - float(interval[0]))
            hi.append(float(interval[1]) - float(t))
            base.append(float(b))
        ax.bar(xs, tuned, width, yerr=[lo, hi], capsize=2, label=f"{title}, tuned")
        ax.scatter(xs, base, facecolors="none", edgecolors="k", s=18, zorder=3,
                   label="as configured" if j == 0 else None)  # fmt: skip
    ax.set_xticks(range(len(names)), names)
    ax.set_ylabel("held-out success [%]")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Each controller tuned with the same budget, judged on fresh draws (the rotor goal)")
    fig.tight_layout()
    Output(path, path.name).write(lambda f: fig.savefig(f, dpi=110, format="png"), binary=True)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--train-cases", type=int, default=40, help="training runs per evaluation (about)")
    ap.add_argument("--cases", type=int, default=1000, help="fresh runs per variant (about)")
    ap.add_argument("--workers", type=int, default=2, help="tunings at once (one per core)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="smpid-fair-") as work:
        text = "\n".join(study(args.budget, args.train_cases, args.cases, Path(work), args.workers))
    print(text)
    if args.out is not None:
        Output(args.out, "--out").write_text(text)  # atomic: the old file or the new one
        figure(text, args.out.with_suffix(".png"))


if __name__ == "__main__":
    main()
