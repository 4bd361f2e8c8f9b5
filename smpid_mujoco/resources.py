"""The files the package carries: the MJCF models and the built-in scenario files.

They live at the top of the repository (``models/``, ``scenarios/``: the
project's layout, MuJoCo Menagerie's for the models) and reach the package
through ``smpid_mujoco/data/``, two links that the wheel turns into package
data. Code finds them only here, through :mod:`importlib.resources`, so a
checkout, an editable install and a wheel installed anywhere find the same files.
"""

from __future__ import annotations

from importlib.resources import files
from importlib.resources.abc import Traversable

_DATA = files(__package__) / "data"


def model_file(name: str = "trms.xml") -> Traversable:
    """An MJCF file of ``models/``."""
    return _DATA / "models" / name


def _named(folder: str) -> dict[str, Traversable]:
    """The TOML files of a data folder, by name (the file's stem, '_' read as '-')."""
    return {
        f.name[: -len(".toml")].replace("_", "-"): f
        for f in sorted((_DATA / folder).iterdir(), key=lambda f: f.name)
        if f.name.endswith(".toml")
    }


def scenario_files() -> dict[str, Traversable]:
    """The built-in scenario files of ``scenarios/``, by name."""
    return _named("scenarios")


def campaign_files() -> dict[str, Traversable]:
    """The campaigns of ``campaigns/`` (the README's studies), by name."""
    return _named("campaigns")
