"""The package as a user gets it: the documented Python API, light imports, packaged files, self-contained docs."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def python(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_the_readme_python_example_runs_from_another_directory(tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = readme.split("```python\n", 1)[1].split("```", 1)[0]
    r = python(block, tmp_path)
    assert r.returncode == 0, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_api_functions_do_what_the_cli_does(tmp_path):
    import mujoco

    import smpid_mujoco as sm

    sc = sm.load_scenario("paper", overrides={"run.duration": 0.2, "plant.kind": "analytic"})
    tr = sm.simulate(sc)
    assert len(tr) == 200 and sc.run.duration == 0.2
    m = sm.metrics(tr)
    assert m["pitch"]["final_error"] == pytest.approx(tr["pitch_ref"][-1] - tr["pitch"][-1], rel=1e-15)
    model = sm.compile_model(sc.params)
    assert isinstance(model, mujoco.MjModel) and model.njnt == 2
    with pytest.raises(sm.InputError) as err:
        sm.load_scenario("paper", overrides={"controller.yaw.lam": -1})
    assert err.value.field == "controller.yaw.lam"
    (tmp_path / "in.csv").write_text("t,u_main,u_tail\n0,0.01,0\n")
    replay = sm.simulate(
        sm.load_scenario("paper", overrides={"run.duration": 0.01, "plant.kind": "analytic"}),
        inputs=tmp_path / "in.csv",
    )
    assert replay.meta["mode"] == "open-loop" and (replay["u_main"] == 0.01).all()


@pytest.mark.parametrize("plant", ["analytic", "second-order"])
def test_scenarios_and_the_light_plants_never_import_mujoco(tmp_path, plant):
    code = (
        "import sys, smpid_mujoco as sm\n"
        f"sc = sm.load_scenario('paper', overrides={{'run.duration': 0.05, 'plant.kind': '{plant}'}})\n"
        "assert 'mujoco' not in sys.modules, 'loading imported mujoco'\n"
        "tr = sm.simulate(sc); sm.metrics(tr)\n"
        "bad = [m for m in ('mujoco', 'rerun') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    r = python(code, tmp_path)
    assert r.returncode == 0, r.stderr


def test_the_packaged_files_are_found_through_importlib_resources():
    from smpid_mujoco.resources import model_file, scenario_files

    assert model_file().read_text().lstrip().startswith("<!--")
    assert model_file("scene.xml").is_file()
    assert list(scenario_files()) == ["lab", "lab-rotor", "trms-rotor", "trms-rotor-models"]
    assert (ROOT / "models" / "trms.xml").read_bytes() == model_file().read_bytes()


def test_the_docs_point_only_at_files_in_the_repository():
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "models" / "README.md"]
    pattern = re.compile(r"(?<![\w/.])((?:docs|models|scenarios|scripts|smpid_mujoco|tests|results)/[\w./-]+\.\w+)")
    missing = []
    for doc in docs:
        text = doc.read_text()
        assert "shared/" not in text, f"{doc.name} points outside the repository"
        for path in pattern.findall(text):
            if not (ROOT / path).exists() and not path.endswith((".rrd", ".npz")):  # outputs of make paper
                missing.append(f"{doc.name}: {path}")
    assert missing == []


def test_the_license_is_apache_2():
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text


def test_the_public_api_validates_its_arguments(tmp_path):
    """Every public function refuses a wrong argument with an InputError naming it (no AttributeError,
    IndexError or TypeError from inside), and takes what a user naturally passes."""
    import pathlib

    import numpy as np
    import pytest

    import smpid_mujoco as sm

    s = sm.load_scenario("paper", overrides={"run.duration": np.float64(0.05), "sensors.seed": np.int64(3)})
    assert s.run.duration == 0.05 and s.sensors.seed == 3  # numpy scalars are numbers
    (tmp_path / "s.toml").write_text("[run]\nduration = 0.05\n")
    assert sm.load_scenario(pathlib.Path(tmp_path / "s.toml")).run.duration == 0.05
    model = sm.compile_model(s)
    assert model.nq == 2  # the scenario's MuJoCo model: yaw and pitch
    rotondo = sm.load_scenario("trms-rotor-models", overrides={"plant.model": "rotondo2013"})
    assert sm.compile_model(rotondo.params).nq == 2
    cases = [
        (lambda: sm.simulate(s, inputs=sm.InputSequence([], [], [])), "t: is empty"),
        (lambda: sm.InputSequence([0.0, 0.2, 0.1], [0, 0, 0], [0, 0, 0]), "t: must increase strictly"),
        (lambda: sm.InputSequence([0.0, 0.1], [0.0, float("nan")], [0, 0]), "u_tail: row 1 is nan"),
        (lambda: sm.simulate(s, recorder="x.rrd"), "recorder: must be a Recorder"),
        (lambda: sm.load_campaign(123), "CAMPAIGN: must be a path"),
        (lambda: sm.metrics(None), "trajectory: must be a Trajectory"),
        (lambda: sm.compile_model("paper"), "params: must be a TRMSParams"),
        (lambda: sm.load_scenario(3.5), "name_or_path: must be a built-in name"),
        (lambda: sm.load_scenario("paper", overrides=[("run.duration", 1)]), "overrides: must be a dict"),
    ]
    for call, says in cases:
        with pytest.raises(sm.InputError) as exc:
            call()
        assert says in str(exc.value), (says, str(exc.value))
