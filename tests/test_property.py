"""Property: whatever numbers a user puts in any field, on any plant, the only outcomes are exit 0, 2 or 3.

Random overrides of every numeric field of the scenario (in bounds, out of bounds, huge
integers, NaN, infinities, subnormals), one to three at a time, on every plant, in short
runs. Never a traceback (an uncaught exception fails the example), never exit 0 after a
MuJoCo warning, never a file in the working directory. Deterministic: hypothesis runs
derandomized, so every CI run tries the same examples.
"""

import dataclasses
import math
import os
import typing

import pytest
from conftest import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smpid_mujoco.schema import PLANTS, Scenario


def numeric_fields(cls=Scenario, prefix="", model="standard"):
    """(dotted path, metadata, arity) of every number in the schema; arity > 0 for fixed-length arrays.

    A table selected by another field (``params``, by ``plant.model``) is walked as ``model``'s class.
    """
    hints = typing.get_type_hints(cls)
    variants = getattr(cls, "__variants__", {})
    out = []
    for f in dataclasses.fields(cls):
        path, hint = f"{prefix}{f.name}", hints[f.name]
        if f.name in variants:  # the model's parameter set; the paper's law's options (it has none)
            selector, classes = variants[f.name][1], variants[f.name][2]
            hint = classes["smpid" if selector == "kind" else model]
        if dataclasses.is_dataclass(hint):
            out += numeric_fields(hint, f"{path}.", model)
        elif hint in (float, int):
            out.append((path, f.metadata, 0))
        elif typing.get_origin(hint) is tuple and Ellipsis not in typing.get_args(hint):
            out.append((path, f.metadata, len(typing.get_args(hint))))
    return out


FIELDS = numeric_fields()
IDENTIFIED = {
    model: [f for f in numeric_fields(model=model) if f[0].startswith("params.")]
    for model in ("rotondo2013", "tastemirov2017")
}
ROTONDO_PARAMS = IDENTIFIED["rotondo2013"]
SHORT = 0.02  # s


def test_every_number_of_the_schema_has_finite_bounds():
    for path, meta, _ in FIELDS + IDENTIFIED["rotondo2013"] + IDENTIFIED["tastemirov2017"]:
        low = meta.get("gt") if meta.get("gt") is not None else meta.get("ge")
        assert low is not None and meta.get("le") is not None, path
        assert math.isfinite(low) and math.isfinite(meta["le"]) and low < meta["le"], path


def toml(v) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(v) if isinstance(v, float) else str(v)


@st.composite
def value_for(draw, meta):
    low = meta.get("gt") if meta.get("gt") is not None else meta.get("ge")
    high = meta["le"]
    return draw(
        st.one_of(
            st.floats(float(low), float(high)),  # an integer bound (2**63 - 1) as the nearest float
            st.floats(allow_nan=True, allow_infinity=True),
            st.integers(-(10**400), 10**400),
            st.sampled_from([0, 0.0, -1.0, 1e-320, -1e-320, 1e308, low, high, 2 * high + 1]),
        )
    )


@st.composite
def override(draw, fields=FIELDS):
    path, meta, arity = draw(st.sampled_from(fields))
    if arity:
        value = "[" + ", ".join(toml(draw(value_for(meta))) for _ in range(arity)) + "]"
    else:
        value = toml(draw(value_for(meta)))
    if path == "run.duration" and not value.startswith("-"):
        value = toml(SHORT)  # a valid duration stays short; invalid ones are tried by the other fields' draws
    return f"{path}={value}"


@pytest.fixture
def empty_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(plant=st.sampled_from(PLANTS), changes=st.lists(override(), min_size=1, max_size=3))
def test_random_numbers_in_any_field_on_any_plant_end_in_0_2_or_3(empty_dir, plant, changes):
    args = ["simulate", "--plant", plant, "--set", f"run.duration={SHORT}"]
    for c in changes:
        args += ["--set", c]
    code, out, err = run_cli(*args)
    assert code in (0, 2, 3), (code, err)
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and out == ""
    if code == 0:
        import sys

        plant_module = sys.modules.get("smpid_mujoco.plants.mujoco_plant")
        assert plant_module is None or plant_module.WARNINGS == []  # no MuJoCo warning left unreported
        assert err == ""
    assert os.listdir(empty_dir) == []  # nothing written that was not asked for (no MUJOCO_LOG.TXT)


@settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    form=st.sampled_from(
        [
            ("rotondo2013", "analytic"),
            ("rotondo2013", "mujoco"),
            ("tastemirov2017", "analytic"),
            ("tastemirov2017", "mujoco"),
        ]
    ),
    data=st.data(),
)
def test_random_numbers_in_an_identified_models_parameters_end_in_0_2_or_3(empty_dir, form, data):
    model, plant = form
    changes = data.draw(st.lists(override(IDENTIFIED[model]), min_size=1, max_size=3))
    args = ["simulate", "--model", model, "--plant", plant, "--actuation", "rotor"]
    args += ["--set", f"run.duration={SHORT}"]
    for c in changes:
        args += ["--set", c]
    code, out, err = run_cli(*args)
    assert code in (0, 2, 3), (code, err)
    assert "Traceback" not in err and os.listdir(empty_dir) == []
