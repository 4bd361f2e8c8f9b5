"""Long runs keep a bounded number of rows in memory (smpid_mujoco.rows): the rest wait in an unnamed
temporary file. A spilled run must give exactly the run held in memory — every column, the files written
from it, the rows a recorder gets — and leave nothing behind."""

import io
import json
import os

import numpy as np
import pytest

from smpid_mujoco import rows
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load
from smpid_mujoco.trajectory import Trajectory

SMALL = 5000  # rows in memory for these tests: not a multiple of the 4096-row block, so blocks split

CASES = {
    # the fused MuJoCo loop, the readable loop with every condition on, an identified model's rotors
    "mujoco-fused": [{"run": {"duration": 12.0}}],
    "analytic-lab": ["lab", {"plant": {"kind": "analytic"}, "run": {"duration": 12.0}}],
    "rotondo-rotor": ["trms-rotor-models", {"plant": {"kind": "analytic"}, "run": {"duration": 12.0}}],
}


def scenario(case):
    layers = CASES[case]
    base = layers[0] if isinstance(layers[0], str) else "paper"
    return load(base, [layer for layer in layers if not isinstance(layer, str)])


def same(a: Trajectory, b: Trajectory) -> None:
    assert list(a.arrays) == list(b.arrays) and len(a) == len(b)
    for name in a.arrays:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)  # NaN equals NaN here
    assert json.loads(a.meta_json()) == json.loads(b.meta_json())


@pytest.mark.parametrize("case", CASES)
def test_a_spilled_run_equals_the_run_held_in_memory(case, tmp_path, monkeypatch):
    s = scenario(case)
    held = simulate(s)
    monkeypatch.setattr(rows, "SPILL_ROWS", SMALL)
    spilled = simulate(s, spill_dir=tmp_path)
    assert isinstance(spilled.arrays, rows.SpilledColumns) and len(spilled.arrays.blocks) == 3
    same(held, spilled)
    assert os.listdir(tmp_path) == []  # the file has no name, even while the trajectory holds it


def test_a_run_that_diverges_keeps_every_row_computed_when_spilled(tmp_path, monkeypatch):
    s = load("paper", [{"run": {"duration": 12.0, "max_abs_rate": 0.2}}])  # the yaw step passes 0.2 rad/s
    held = simulate(s)
    assert held.diverged is not None and 0 < len(held) < s.run.n_steps
    monkeypatch.setattr(rows, "SPILL_ROWS", 200)
    same(held, simulate(s, spill_dir=tmp_path))


def test_the_files_of_a_spilled_run_equal_those_of_the_run_in_memory(tmp_path, monkeypatch):
    s = scenario("analytic-lab")
    held = simulate(s)
    monkeypatch.setattr(rows, "SPILL_ROWS", SMALL)
    spilled = simulate(s, spill_dir=tmp_path)
    held.save_npz(tmp_path / "held.npz")
    spilled.save_npz(tmp_path / "spilled.npz")
    same(Trajectory.load_npz(tmp_path / "held.npz"), Trajectory.load_npz(tmp_path / "spilled.npz"))
    same(held, Trajectory.load_npz(tmp_path / "spilled.npz"))
    a, b = io.StringIO(), io.StringIO()
    held.write_csv(a, block=3000)
    spilled.write_csv(b, block=3000)
    assert a.getvalue() == b.getvalue() and a.getvalue().count("\n") == len(held) + 1


class Collector:
    """A recorder that keeps what the loop hands it (the Recorder protocol of smpid_mujoco.engines.loop)."""

    def __init__(self, chunk_steps):
        self.chunk_steps, self.chunks, self.finished = chunk_steps, [], None

    def start(self, scenario, plant, columns):
        self.columns = columns

    def chunk(self, arrays, first_step):
        self.chunks.append((first_step, {k: np.array(v) for k, v in arrays.items()}))

    def finish(self, trajectory):
        self.finished = trajectory


@pytest.mark.parametrize("chunk_steps", [None, 250, 7000])
def test_a_recorder_gets_every_row_once_in_order_from_a_spilled_run(chunk_steps, tmp_path, monkeypatch):
    s = scenario("mujoco-fused")
    held = simulate(s)
    monkeypatch.setattr(rows, "SPILL_ROWS", SMALL)
    rec = Collector(chunk_steps)
    simulate(s, recorder=rec, spill_dir=tmp_path)
    firsts = [first for first, _ in rec.chunks]
    sizes = [len(c["t"]) for _, c in rec.chunks]
    assert firsts == list(np.cumsum([0, *sizes[:-1]])) and sum(sizes) == len(held)
    assert max(sizes) <= SMALL  # no chunk waits for more rows than memory holds
    for name in held.arrays:
        np.testing.assert_array_equal(np.concatenate([c[name] for _, c in rec.chunks]), held[name], err_msg=name)
