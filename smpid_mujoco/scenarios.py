"""Scenarios: the built-ins, TOML files and ``--set`` overrides, resolved into one validated tree.

The tree itself is declared in :mod:`smpid_mujoco.schema`; its defaults *are*
the paper's simulation (paper, Section 4; docs/controller.md): lam = 30, k = 1,
rho = 1, Lm = 1 per axis, initial estimates kp^ = kd^ = ki^ = 5, both axes
starting at 0.5 rad, set-points 0.4 rad (yaw) and 0.3 rad (pitch), 10 s. The
choices the paper leaves open are stated there: a 1 ms control period, the
standard TRMS parameter set, ideal-rotor (``torque``) actuation on the MuJoCo
model with RK4.

A scenario file is TOML with the same tables as the dataclasses
(``smpid-mujoco scenarios --show paper`` prints a complete one); any field it
leaves out keeps the default. ``--set section.field=value`` changes single
fields. The built-ins are the changes below plus every file of ``scenarios/``
(carried by the wheel), each by name.
"""

from __future__ import annotations

import copy
import functools
import os
import tomllib
from pathlib import Path
from typing import Any

from . import registry
from .config import deep_update, from_dict, merge, parse_assignment, to_dict
from .errors import InputError
from .resources import scenario_files
from .schema import ControllerModelConfig, Scenario

__all__ = ["BUILTINS", "Scenario", "builtin_names", "load", "load_scenario", "resolve"]

# Built-ins, as changes to the defaults (the defaults are the paper's scenario).
BUILTINS: dict[str, dict] = {
    "paper": {},
    "paper-rotor": {
        "description": "The paper's controller exactly as published, on the voltage-limited "
        "TRMS (rotor actuation: +-2.5 V, motor lags, tau|tau| moment curves).",
        "plant": {"actuation": "rotor"},
    },
    "second-order": {
        "description": "The paper's controller on the paper's own plant, where the theorem's "
        "assumptions hold: |g| <= 0.5 <= rho, ki = 0 and |L| = |kp*xd| <= Lm.",
        "plant": {"kind": "second-order"},
    },
}


def builtin_names() -> tuple[str, ...]:
    """The built-in scenarios: the changes above, then the packaged files."""
    return tuple(BUILTINS) + tuple(n for n in scenario_files() if n not in BUILTINS)


@functools.cache
def _default_data() -> dict:
    """The default scenario as nested dicts, made once: merge() copies what it changes and never
    writes into its base, so every resolve can start from this one."""
    return to_dict(Scenario())


def resolve(changes: dict, *, name: str | None = None, where: str = "") -> Scenario:
    """The default scenario with ``changes`` (nested dict) applied, fully validated."""
    return from_dict(Scenario, _laid_over_default(changes, name, where))


def _laid_over_default(changes: dict, name: str | None, where: str = "") -> dict:
    """The default scenario's data with ``changes`` laid over it: every field present, unknown keys
    refused, values not yet checked (from_dict does that); the controller's model resolved
    (:func:`controller_model`)."""
    given = None
    controller = changes.get("controller")
    if isinstance(controller, dict) and "model" in controller:
        given = controller["model"]
        changes = {**changes, "controller": {k: v for k, v in controller.items() if k != "model"}}
    data = merge(_default_data(), changes, Scenario, where)
    belief = controller_model(data, given, where)
    if given and data["plant"]["kind"] == "second-order" and belief != controller_model(data, None, where):
        raise InputError(
            f"{where}.controller.model" if where else "controller.model",
            "the second-order plant takes the controller's accelerations with unit inertias: the controller "
            "believes no TRMS model there, so this table would change nothing; leave it out (or set plant.kind = "
            "analytic, mujoco or rigid)",
        )
    data["controller"] = {**data["controller"], "model": belief}
    if name is not None and "name" not in changes:
        data["name"] = name
    return data


def controller_model(data: dict, given: dict | None, where: str = "") -> dict:
    """The ``[controller.model]`` table of a scenario's data: the given one's fields, the rest from the
    plant — ``name`` the plant's model, each field of ``params`` the scenario's [params] value (a model
    other than the plant's starts from its published values). ``given`` is the table as the user wrote
    it, before any default filled it in (what tells "not given" from "given the default")."""
    path = f"{where}.controller.model" if where else "controller.model"
    if given is None:
        given = {}
    if not isinstance(given, dict):
        raise InputError(path, "must be a table of fields (name, params)")
    plant_model = data["plant"]["model"]
    start = {"name": plant_model, "params": dict(data["params"])}  # a copy: the plant's table stays its own
    return merge(start, given, ControllerModelConfig, path)


def read_toml(text_or_bytes: str | bytes, what: str, option: str = "--scenario") -> dict:
    """Parse TOML (a UTF-8 byte-order mark is allowed); every failure is an InputError naming ``option``."""
    try:
        text = text_or_bytes.decode("utf-8-sig") if isinstance(text_or_bytes, bytes) else text_or_bytes
        return tomllib.loads(text.removeprefix("\ufeff"))
    except UnicodeDecodeError as exc:
        raise InputError(option, f"{what} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(option, f"{what} is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(option, f"{what} is nested too deeply") from None


def _changes(spec: str, option: str) -> tuple[dict, str]:
    """The changes a spec names and the scenario's default name (``option`` names the spec in errors)."""
    if isinstance(spec, Scenario):  # a scenario already built (a campaign over it, from Python)
        return to_dict(spec), spec.name
    files = scenario_files()
    if spec in BUILTINS:
        return copy.deepcopy(BUILTINS[spec]), spec
    if spec in files:
        return read_toml(files[spec].read_bytes(), f"built-in {spec}", option), spec
    path = Path(spec)
    if spec.endswith(".toml") or path.is_file():
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise InputError(option, f"no such file: {spec}") from None
        except OSError as exc:
            raise InputError(option, f"cannot read {spec}: {exc.strerror or exc}") from None
        return _files_beside(read_toml(data, spec, option), path.parent), path.stem
    raise InputError(
        option,
        f"unknown scenario {spec!r}; built-ins: {', '.join(builtin_names())} (or a path to a .toml file)",
    )


def _files_beside(data: dict, folder: Path) -> dict:
    """A scenario file's own file names (``reference.*.file``) read relative to the scenario file, as a
    campaign's ``base`` is relative to the campaign file, not to the working directory."""
    ref = data.get("reference")
    if isinstance(ref, dict):
        for axis in ref.values():
            if isinstance(axis, dict) and isinstance(axis.get("file"), str) and axis["file"]:
                f = Path(axis["file"])
                if not f.is_absolute():
                    axis["file"] = str(folder / f)
    return data


def load(spec: str, overrides: list[dict] = (), *, option: str = "--scenario", strict: bool = True) -> Scenario:
    """A built-in name or a TOML file path, with ``--set`` overrides (nested dicts) applied in order; an
    override of a [controller] field the selected controller does not read is refused (it would change
    nothing: registry.check_read), unless ``strict`` is False (one set of overrides for several
    controllers, each taking what it reads)."""
    scenario = from_dict(Scenario, scenario_data(spec, overrides, option=option))
    for o in overrides if strict else ():
        registry.check_read(scenario.controller.kind, registry.dotted_names(o))
    return scenario


def scenario_data(spec: str, overrides: list[dict] = (), *, option: str = "--scenario") -> dict:
    """What load() checks and builds: the spec's scenario with the overrides as complete nested data
    (a campaign reads base values from it to scale them before anything is built)."""
    changes, default_name = _changes(spec, option)
    try:
        merged: dict = deep_update({}, changes)
        for o in overrides:
            deep_update(merged, o)
        return _laid_over_default(merged, default_name)
    except RecursionError:
        raise InputError(option, "the scenario is nested too deeply") from None


def _plain(value):
    """numpy scalars and arrays as the Python numbers and lists they hold (a value from a computation)."""
    if hasattr(value, "tolist") and type(value).__module__ == "numpy":
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def load_scenario(name_or_path: str = "paper", overrides: dict[str, Any] | None = None) -> Scenario:
    """The public entry: a built-in or a TOML file, with ``{"section.field": value}`` overrides.

    >>> load_scenario("paper", overrides={"run.duration": 2.0}).run.duration
    2.0

    Values are Python values (numbers, strings, booleans, lists); a key names one
    field by its dotted path, as ``--set`` does. Raises InputError on any bad value.
    """
    if isinstance(name_or_path, os.PathLike):
        name_or_path = os.fspath(name_or_path)
    if not isinstance(name_or_path, str):
        raise InputError(
            "name_or_path", f"must be a built-in name or a path to a .toml file; got {type(name_or_path).__name__}"
        )
    if overrides is not None and not isinstance(overrides, dict):
        raise InputError("overrides", f"must be a dict of dotted field names to values; got {type(overrides).__name__}")
    nested = []
    for key, value in (overrides or {}).items():
        value = _plain(value)
        if not isinstance(key, str):
            raise InputError("overrides", f"keys must be dotted field names, got {key!r}")
        node = parse_assignment(f"{key}=0")  # the same key rules as --set
        leaf = node
        parts = key.strip().split(".")
        for part in parts[:-1]:
            leaf = leaf[part]
        leaf[parts[-1]] = value
        nested.append(node)
    return load(name_or_path, nested)


def shown_toml(scenario: Scenario) -> str:
    """The scenario as an annotated TOML file that loads back to it (``scenarios --show``), with every
    field of ``[controller.model]`` that loading resolves from the plant anyway (the plant's model, its
    [params] value) left as a comment: editing ``[params]`` in the printed file then moves the belief with
    the plant, as in the file it came from; a field the belief holds apart is printed as a setting."""
    from .config import to_toml

    data = to_dict(scenario)
    resolved = controller_model(data, None)
    belief = data["controller"]["model"]
    lines, table = [], ""
    for line in to_toml(scenario).splitlines():
        if line.startswith("["):
            table = line.strip("[]")
            if table == "controller.model":
                lines += ["# What the controller believes. A commented field is what loading resolves from the plant",
                          "# (plant.model, [params]): edit [params] and the belief follows."]  # fmt: skip
        key = line.split("=", 1)[0].strip() if "=" in line and not line.startswith("[") else None
        if key is not None and table in ("controller.model", "controller.model.params"):
            mine, loaded = (belief, resolved) if table == "controller.model" else (belief["params"], resolved["params"])
            if mine.get(key) == loaded.get(key):
                line = "# " + line
        lines.append(line)
    return "\n".join(lines)
