"""The paper's figures, the baselines, and the voltage-limited TRMS (scenarios/trms_rotor.toml)."""

import numpy as np
import pytest

from smpid_mujoco.control.controller import CONTROLLERS
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.paper import (
    FIGURES,
    ROTOR_SCENARIO,
    baseline_scenario,
    reproduce,
    saturated_fraction,
    series,
    settle_within,
)
from smpid_mujoco.scenarios import load


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    folder = tmp_path_factory.mktemp("paper")
    return folder, reproduce(folder)


def test_reproduce_writes_every_figure_table_and_the_recording(reproduced):
    folder, _ = reproduced
    expected = {name for name, _, _ in FIGURES} | {
        "rotor_as_published.png",
        "rotor_tuned.png",
        "paper.rrd",
        "results.md",
    }
    assert expected <= {p.name for p in folder.iterdir()}
    for name in expected:
        assert (folder / name).stat().st_size > 1000
    assert (folder / "fig1_yaw_error.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_plotted_values_are_the_trajectorys_arrays(reproduced):
    _, out = reproduced
    for name, _, panels in FIGURES:
        fig = out["figures"][name]
        for ax, (_, column) in zip(fig.axes, panels):
            for line, (plant, tr) in zip(ax.lines, out["paper"].items()):
                assert line.get_label() == plant
                assert np.array_equal(line.get_xdata(), tr["t"])
                assert np.array_equal(line.get_ydata(), series(tr, column))


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_each_baseline_tracks_the_papers_scenario_on_the_analytic_model(kind):
    tr = simulate(baseline_scenario(load("paper", [{"plant": {"kind": "analytic"}}]), kind))
    assert tr.diverged is None
    pitch_error = tr["pitch_ref"] - tr["pitch"]
    yaw_error = tr["yaw_ref"] - tr["yaw"]
    # measured: pitch below 3e-5 rad for all; yaw 4e-4 (pid) to 5.8e-3 rad (smc): the cross-reaction
    assert np.abs(pitch_error[-1000:]).max() < 1e-4
    assert np.abs(yaw_error[-1000:]).max() < 1e-2
    if kind in ("fixed-gains", "smc"):
        start = {"fixed-gains": 5.0, "smc": 0.0}[kind]
        for g in ("kp_yaw", "kd_yaw", "ki_yaw", "kp_pitch", "kd_pitch", "ki_pitch"):
            assert np.all(tr[g] == start), g
    if kind == "boundary-layer":
        last = tr["t"] > 5.0
        assert np.count_nonzero(np.diff(np.sign(tr["u_main"][last]))) < 10  # no chattering


def test_the_pid_baseline_is_pole_placement_for_the_damped_axis():
    sc = baseline_scenario(load("paper", [{"plant": {"kind": "analytic"}}]), "pid")
    tr = simulate(sc)
    w = sc.controller.yaw.pid_bandwidth
    a = sc.params.B1_yaw / sc.params.I2
    assert (tr["kp_yaw"][0], tr["kd_yaw"][0], tr["ki_yaw"][0]) == pytest.approx((3 * w * w, 3 * w - a, w**3))


def test_the_papers_law_as_published_fails_on_the_voltage_limited_trms(reproduced):
    _, out = reproduced
    for tr in out["published"].values():
        s = settle_within(tr)
        assert s["yaw"] is None and s["pitch"] is None
        assert np.abs(tr["ki_yaw"]).max() > 1e3  # windup of the integral gain
    assert out["published"]["analytic"].diverged is not None


@pytest.mark.parametrize("plant", ["analytic", "mujoco"])
def test_trms_rotor_scenario_meets_the_goal(plant):
    tr = simulate(load(ROTOR_SCENARIO, [{"plant": {"kind": plant}}]))
    settle = settle_within(tr, band=0.01)
    assert settle["yaw"] is not None and settle["yaw"] < 15.0
    assert settle["pitch"] is not None and settle["pitch"] < 15.0
    assert saturated_fraction(tr, after=15.0) == {"yaw": 0.0, "pitch": 0.0}
