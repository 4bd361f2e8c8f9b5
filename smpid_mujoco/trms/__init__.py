"""The TRMS models the project knows, each behind one small interface (:class:`~.base.Model`).

A model is the machine's equations and its parameter set — not a plant: the
analytic plant integrates a model's own right-hand side, the MuJoCo plant builds
its multibody part. Today the registry holds the standard model of the
literature and the manufacturer's manual (``standard``); the models identified
on real machines (issue 10) join it here, one module each.
"""

from __future__ import annotations

from importlib import import_module

from ..kernels import identified
from .base import Model

# the models' registry: each module of this package named here defines MODEL (a Model) — the standard model,
# then the identified models, whose one line of names is kernels/identified.NAMES (a new identified model is
# its kernel kernels/<name>.py, its module here of the same name, and its name in that line: docs/architecture.md)
NAMES = ("standard", *identified.NAMES)
MODELS: dict[str, Model] = {m.name: m for m in (import_module(f".{n}", __name__).MODEL for n in NAMES)}

__all__ = ["MODELS", "Model"]
