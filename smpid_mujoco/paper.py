"""Reproducing the paper's simulation, its figures, the baselines and the voltage-limited TRMS.

``scripts/reproduce_paper.py`` (``make paper``) calls :func:`reproduce`, which writes
into one folder:

- ``fig1_yaw_error.png`` ... ``fig7_ki.png``: the paper's Figures 1-7 (yaw and pitch
  position errors, the two control inputs, the kp, kd and ki estimates of both axes),
  for the paper's scenario on the MuJoCo and the analytic plant;
- ``rotor_as_published.png``, ``rotor_tuned.png``: the voltage-limited TRMS under the
  paper's law as published and under ``scenarios/trms_rotor.toml``;
- ``paper.rrd``: a Rerun recording of the paper's scenario on MuJoCo;
- ``results.md``: the metric tables (the paper's scenario per plant, every baseline
  controller on every plant, and the rotor cases).

matplotlib (the ``plots`` extra) is imported only here, with the Agg backend.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import override
from .control.controller import CONTROLLERS
from .engines.loop import simulate
from .outputs import Output
from .scenarios import Scenario, load
from .summary import summary
from .trajectory import Trajectory

ROTOR_SCENARIO = "trms-rotor"  # the built-in scenarios/trms_rotor.toml
PLANTS = ("mujoco", "analytic")

# (file, title, [(axis label, column)]) — the paper's figure numbering
FIGURES = (
    ("fig1_yaw_error.png", "Fig. 1: yaw axis position error", [("yaw error [rad]", "yaw_error")]),
    ("fig2_pitch_error.png", "Fig. 2: pitch axis position error", [("pitch error [rad]", "pitch_error")]),
    ("fig3_yaw_input.png", "Fig. 3: input signal for yaw axis", [("u (yaw) [rad/s^2]", "v_yaw")]),
    ("fig4_pitch_input.png", "Fig. 4: input signal for pitch axis", [("u (pitch) [rad/s^2]", "v_pitch")]),
    ("fig5_kp.png", "Fig. 5: Kp estimates", [("Kp (yaw)", "kp_yaw"), ("Kp (pitch)", "kp_pitch")]),
    ("fig6_kd.png", "Fig. 6: Kd estimates", [("Kd (yaw)", "kd_yaw"), ("Kd (pitch)", "kd_pitch")]),
    ("fig7_ki.png", "Fig. 7: Ki estimates", [("Ki (yaw)", "ki_yaw"), ("Ki (pitch)", "ki_pitch")]),
)


def series(tr: Trajectory, column: str) -> np.ndarray:
    """A trajectory column, or a position error (reference minus angle), as plotted."""
    if column.endswith("_error"):
        axis = column[: -len("_error")]
        return tr[f"{axis}_ref"] - tr[axis]
    return tr[column]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def paper_figures(runs: dict[str, Trajectory], folder: Path) -> dict[str, object]:
    """Figures 1-7, each plant a line; the figure objects are returned (and closed after saving)."""
    plt = _pyplot()
    out = {}
    for name, title, panels in FIGURES:
        fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True, squeeze=False)
        for ax, (label, column) in zip(axes[:, 0], panels):
            for plant, tr in runs.items():
                ax.plot(tr["t"], series(tr, column), label=plant, linewidth=1.0)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(title)
        fig.tight_layout()
        _save(fig, folder / name)
        out[name] = fig
        plt.close(fig)
    return out


def rotor_figure(runs: dict[str, Trajectory], title: str, path: Path):
    """Angles and set-points, motor voltages, and gains of the rotor-actuated runs."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for plant, tr in runs.items():
        t = tr["t"]
        for j, (axis, u) in enumerate((("yaw", "u_tail"), ("pitch", "u_main"))):
            axes[0, j].plot(t, tr[axis], label=plant, linewidth=1.0)
            axes[1, j].plot(t, tr[u], label=plant, linewidth=0.8)
            for g in ("kp", "kd", "ki"):
                axes[2, j].plot(t, tr[f"{g}_{axis}"], label=f"{g} ({plant})", linewidth=0.8)
    for j, (axis, sp, u) in enumerate((("yaw", 0.4, "u_tail"), ("pitch", 0.3, "u_main"))):
        axes[0, j].axhline(sp, color="grey", linestyle="--", linewidth=0.8, label="set-point")
        axes[0, j].set_ylabel(f"{axis} [rad]")
        axes[1, j].axhline(2.5, color="red", linewidth=0.6)
        axes[1, j].axhline(-2.5, color="red", linewidth=0.6)
        axes[1, j].set_ylabel(f"{u} [V]")
        axes[2, j].set_ylabel(f"{axis} gains")
        axes[2, j].set_xlabel("time [s]")
        for i in range(3):
            axes[i, j].grid(True, alpha=0.3)
            axes[i, j].legend(loc="best", fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return fig


def _save(fig, path: Path) -> None:
    Output(path, path.name).write(lambda f: fig.savefig(f, dpi=110, format="png"), binary=True)


# ---- tables ----
@dataclass
class Row:
    label: str
    plant: str
    tr: Trajectory


def _cell(v, fmt="{:.3g}") -> str:
    return "—" if v is None else fmt.format(v)


def metrics_table(rows: list[Row], unit: str) -> str:
    head = (
        "| case | plant | axis | settling 2 % [s] | overshoot [%] | IAE [rad·s] | ISE [rad²·s] | "
        f"RMS u [{unit}] | peak u [{unit}] | chattering [1/s] | final error [rad] | final kp, kd, ki |"
    )
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        m = summary(r.tr)
        for axis in ("yaw", "pitch"):
            a = m[axis]
            gains = ", ".join(_cell(a[g]) for g in ("kp", "kd", "ki"))
            diverged = " (diverged)" if r.tr.diverged else ""
            lines.append(
                f"| {r.label}{diverged} | {r.plant} | {axis} | {_cell(a['settling_time_2pct'])} | "
                f"{_cell(a['overshoot_pct'], '{:.1f}')} | {_cell(a['iae'])} | {_cell(a['ise'])} | "
                f"{_cell(a['rms_control'])} | {_cell(a['peak_control'])} | {_cell(a['chattering'])} | "
                f"{_cell(a['final_error'], '{:.2e}')} | {gains} |"
            )
    return "\n".join(lines)


def settle_within(tr: Trajectory, band: float = 0.01) -> dict[str, float | None]:
    """Per axis: the time after which the angle stays within ``band`` of the paper's set-point (None: never)."""
    out = {}
    for axis, setpoint in (("yaw", 0.4), ("pitch", 0.3)):
        err = np.abs(tr[axis] - setpoint)
        outside = np.nonzero(err > band)[0]
        if len(outside) == 0:
            out[axis] = 0.0
        elif outside[-1] == len(err) - 1:
            out[axis] = None
        else:
            out[axis] = float(tr["t"][outside[-1] + 1])
    return out


def saturated_fraction(tr: Trajectory, after: float) -> dict[str, float | None]:
    """Per axis, the fraction of steps after ``after`` with the motor saturated (None: the run ended before)."""
    late = tr["t"] >= after
    if not late.any():
        return {"yaw": None, "pitch": None}
    return {"yaw": float(tr["sat_tail"][late].mean()), "pitch": float(tr["sat_main"][late].mean())}


def baseline_scenario(base: Scenario, kind: str) -> Scenario:
    """The scenario with another controller; the PID is tuned for each axis's known viscous term B1/I."""
    p = base.params
    changes: dict = {"controller": {"kind": kind}}
    if kind == "pid":
        changes["controller"]["yaw"] = {"pid_plant_damping": p.B1_yaw / p.I2}
        changes["controller"]["pitch"] = {"pid_plant_damping": p.B1_pitch / p.I1}
    return override(base, changes)


def reproduce(folder: str | Path, *, duration: float | None = None, rrd: bool = True) -> dict:
    """Run everything the module docstring lists into ``folder``; returns the runs and tables."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    extra = [{"run": {"duration": duration}}] if duration else []
    paper = {plant: simulate(load("paper", [{"plant": {"kind": plant}}, *extra])) for plant in PLANTS}
    figures = paper_figures(paper, folder)

    baselines = []
    for kind in CONTROLLERS:
        for plant in PLANTS:
            sc = baseline_scenario(load("paper", [{"plant": {"kind": plant}}, *extra]), kind)
            baselines.append(Row(kind, plant, simulate(sc)))

    published = {
        plant: simulate(load("paper-rotor", [{"plant": {"kind": plant}, "run": {"duration": 20.0}}]))
        for plant in PLANTS
    }
    rotor_figure(
        published, "The paper's law as published on the voltage-limited TRMS", folder / "rotor_as_published.png"
    )
    tuned = {plant: simulate(load(ROTOR_SCENARIO, [{"plant": {"kind": plant}}])) for plant in PLANTS}
    rotor_figure(tuned, "scenarios/trms_rotor.toml on the voltage-limited TRMS", folder / "rotor_tuned.png")
    pid = {
        plant: simulate(load(ROTOR_SCENARIO, [{"plant": {"kind": plant}, "controller": {"kind": "pid"}}]))
        for plant in PLANTS
    }

    if rrd:
        from .recording import RerunRecorder

        simulate(load("paper", extra), recorder=RerunRecorder(rrd=str(folder / "paper.rrd")))

    rotor_rows = (
        [Row("paper's law as published", k, v) for k, v in published.items()]
        + [Row("trms_rotor.toml (SMPID)", k, v) for k, v in tuned.items()]
        + [Row("trms_rotor.toml, tuned PID", k, v) for k, v in pid.items()]
    )
    goal_lines = [
        "| case | plant | yaw within 0.01 rad after [s] | pitch within 0.01 rad after [s] | "
        "saturated after 15 s: tail, main |",
        "|---|---|---|---|---|",
    ]
    for r in rotor_rows:
        s, f = settle_within(r.tr), saturated_fraction(r.tr, 15.0)
        goal_lines.append(
            f"| {r.label} | {r.plant} | {_cell(s['yaw'], '{:.2f}')} | {_cell(s['pitch'], '{:.2f}')} | "
            f"{_cell(f['yaw'], '{:.0%}')}, {_cell(f['pitch'], '{:.0%}')} |"
        )
    text = (
        "\n\n".join(
            [
                "# Results (generated by `make paper`)",
                "## The paper's scenario (torque actuation)",
                metrics_table([Row("paper", k, v) for k, v in paper.items()], "N·m"),
                "## Baselines on the paper's scenario (torque actuation)",
                metrics_table(baselines, "N·m"),
                "## The voltage-limited TRMS (rotor actuation)",
                metrics_table(rotor_rows, "V"),
                "### The goal: within 0.01 rad of the set-points in under 15 s, no sustained saturation",
                "\n".join(goal_lines),
            ]
        )
        + "\n"
    )
    Output(folder / "results.md", "results.md").write_text(text)
    return {
        "paper": paper,
        "figures": figures,
        "baselines": baselines,
        "published": published,
        "tuned": tuned,
        "pid": pid,
        "tables": text,
    }
