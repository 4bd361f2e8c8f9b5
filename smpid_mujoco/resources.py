"""The files the package carries: the MJCF models and the built-in scenario files.

They live at the top of the repository (``models/``, ``scenarios/``: the
project's layout, MuJoCo Menagerie's for the models) and reach the package
through ``smpid_mujoco/data/``, two links that the wheel turns into package
data. Code finds them only here, through :mod:`importlib.resources`, so a
checkout, an editable install and a wheel installed anywhere find the same files.
"""

from __future__ import annotations

import functools
import hashlib
from importlib.resources import files
from importlib.resources.abc import Traversable

_DATA = files(__package__) / "data"


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 (16 hex digits) of the package's own code and data — every module, model and scenario file
    it runs — so that a result kept on disk (a campaign's shards) can say which code made it: two checkouts,
    an editable install and a wheel of the same sources agree; any edit of the code changes it."""
    digest = hashlib.sha256()

    def walk(node: Traversable, prefix: str) -> None:
        for child in sorted(node.iterdir(), key=lambda c: c.name):
            name = f"{prefix}/{child.name}"
            if child.is_dir():
                if child.name != "__pycache__":
                    walk(child, name)
            elif child.name.endswith((".py", ".toml", ".xml", ".csv")):
                digest.update(name.encode() + b"\0" + child.read_bytes() + b"\0")

    walk(files(__package__), "")
    return digest.hexdigest()[:16]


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
