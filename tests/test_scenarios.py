"""Scenario loading, --set, TOML round trip, and the validation of every kind of bad value."""

import tomllib

import pytest
from conftest import scenario

from smpid_mujoco.config import parse_assignment, to_toml
from smpid_mujoco.errors import InputError
from smpid_mujoco.scenarios import BUILTINS, Scenario, load


def test_paper_scenario_is_the_papers_section_4():
    sc = load("paper")
    for axis in ("yaw", "pitch"):
        c = getattr(sc.controller, axis)
        assert (c.lam, c.k, c.rho, c.lm, c.kp0, c.kd0, c.ki0) == (30.0, 1.0, 1.0, 1.0, 5.0, 5.0, 5.0)
        assert c.update_sign == "lyapunov"
    assert (sc.initial.yaw, sc.initial.pitch) == (0.5, 0.5)
    assert (sc.reference.yaw.setpoint, sc.reference.pitch.setpoint) == (0.4, 0.3)
    assert sc.run.duration == 10.0 and sc == Scenario()


@pytest.mark.parametrize("name", list(BUILTINS))
def test_every_builtin_round_trips_through_toml(name, tmp_path):
    sc = load(name)
    text = to_toml(sc)
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert tomllib.loads(text)["name"] == name
    assert load(str(path)) == sc


def test_set_reads_toml_values_and_bare_strings():
    assert parse_assignment("controller.pitch.lam=20") == {"controller": {"pitch": {"lam": 20}}}
    assert parse_assignment("plant.kind=second-order") == {"plant": {"kind": "second-order"}}
    assert parse_assignment("reference.yaw.steps=[[2.0, 0.1]]") == {"reference": {"yaw": {"steps": [[2.0, 0.1]]}}}
    sc = scenario("paper", "controller.pitch.lam=20", "controller.pitch.lam=25", "plant.friction=none")
    assert sc.controller.pitch.lam == 25.0 and sc.controller.yaw.lam == 30.0 and sc.plant.friction == "none"


@pytest.mark.parametrize(
    "setting, field, says",
    [
        ("controller.pitch.lamda=3", "controller.pitch.lamda", "unknown field; allowed: lam, k, rho"),
        ("plant.kind=mujocco", "plant.kind", "must be one of mujoco, rigid, analytic, second-order"),
        ("run.duration=-1", "run.duration", "must be > 0"),
        ("run.duration=nan", "run.duration", "finite"),
        ("run.physics_step=inf", "run.physics_step", "finite"),
        ("run.duration=abc", "run.duration", "must be a number"),
        ("controller.yaw.lam=0", "controller.yaw.lam", "must be > 0"),
        ("controller.yaw.gamma_i=-2", "controller.yaw.gamma_i", "must be > 0"),
        ("controller.yaw.projection=1", "controller.yaw.projection", "true or false"),
        ("run.control_period=0.0015", "run.control_period", "whole multiple of run.physics_step"),
        ("params.I1=0", "params.I1", "must be >= 0.001 and <= 10 kg*m^2"),
        ("controller.pitch.kp_range=[3, 1]", "controller.pitch.kp_range", "low < high"),
        ("reference.yaw.steps=[[2.0, 0.1], [1.0, 0.2]]", "reference.yaw.steps", "strictly increasing"),
        ("plant.actuation=rotor", "plant.actuation", "allowed: torque"),
        ("run=3", "run", "must be a table"),
    ],
)
def test_bad_values_name_their_field(setting, field, says):
    base = "second-order" if setting.startswith("plant.actuation") else "paper"
    with pytest.raises(InputError) as err:
        scenario(base, setting)
    assert err.value.field == field
    assert says in err.value.message


def test_unknown_scenario_lists_the_builtins():
    with pytest.raises(InputError, match="built-ins: paper, paper-rotor, second-order"):
        load("papr")


def test_projection_needs_initial_gains_inside_the_intervals():
    with pytest.raises(InputError) as err:
        scenario("paper", "controller.yaw.projection=true", "controller.yaw.kp_range=[0, 1]")
    assert err.value.field == "controller.yaw.kp0"


def test_the_usage_pages_scenario_example_loads(tmp_path):
    from pathlib import Path

    usage = (Path(__file__).parents[1] / "docs" / "usage.md").read_text()
    block = usage.split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "example.toml"
    path.write_text(block)
    sc = load(str(path))
    assert sc.name == "my-run" and sc.reference.pitch.steps == ((5.0, 0.1),)
    assert sc.controller.yaw == load("paper").controller.yaw  # untouched tables keep their defaults


def test_load_never_writes_into_the_callers_overrides():
    """A later override's table merged into an earlier one's must not reach the caller's dict (it once
    did: a loop of loads over one base list saw the previous iteration's model)."""
    base = [{"plant": {"kind": "analytic"}}]
    load("paper", [*base, {"plant": {"model": "rotondo2013", "actuation": "rotor"}}])
    assert base == [{"plant": {"kind": "analytic"}}]
    assert load("paper", base).plant.model == "standard"
