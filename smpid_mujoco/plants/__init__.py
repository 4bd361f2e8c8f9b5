"""The plants, one module each, behind the interface of :mod:`.base`.

The MuJoCo and rigid-body plants import mujoco; the analytic and second-order
plants do not. Which plant a scenario gets is decided once, in
:func:`make_plant`; the loop never asks which. :func:`compile_model` is the public way to a MuJoCo
model of any parameter set or scenario (``smpid_mujoco.compile_model``).
"""

from __future__ import annotations

from ..schema import Scenario
from .analytic import AnalyticPlant
from .base import InitialState, Plant, PlantFailure
from .second_order import SecondOrderPlant

__all__ = ["AnalyticPlant", "InitialState", "Plant", "PlantFailure", "SecondOrderPlant", "compile_model", "make_plant"]


def make_plant(scenario: Scenario) -> Plant:
    """The plant that ``scenario.plant`` names, built from the scenario's parameter set."""
    pc, run = scenario.plant, scenario.run
    if pc.model != "standard":  # an identified model: its analytic or its MuJoCo form (Scenario.check)
        if pc.kind == "mujoco":
            from .mujoco_models import MUJOCO_FORMS

            return MUJOCO_FORMS[pc.model](scenario.params, run.physics_step)
        from ..trms import MODELS
        from .model_plant import ModelPlant

        return ModelPlant(MODELS[pc.model], scenario.params, run.physics_step)
    trms = dict(
        params=scenario.params,
        actuation=pc.actuation,
        physics_step=run.physics_step,
        friction=pc.friction,
        friction_velocity=pc.friction_velocity,
    )
    if pc.kind == "analytic":
        return AnalyticPlant(**trms)
    if pc.kind == "mujoco":
        from .mujoco_plant import MujocoPlant  # imports mujoco only when it is asked for

        return MujocoPlant(**trms, integrator=pc.integrator)
    if pc.kind == "rigid":
        from .rigid import RigidBodyPlant

        return RigidBodyPlant(**trms, terms=scenario.rigid)
    if pc.kind == "second-order":
        return SecondOrderPlant(scenario.second_order, run.physics_step)
    raise ValueError(f"unknown plant kind {pc.kind!r}")


def compile_model(params=None, **kwargs):
    """The compiled MuJoCo model of the TRMS for ``params`` (default: the standard parameter set).

    ``params``: a TRMSParams (keyword arguments are those of :func:`smpid_mujoco.model.build_spec`), an
    identified model's parameter set (its MuJoCo form, plants.mujoco_models), or a Scenario (the MuJoCo
    plant's model of its parameters and plant options). A parameter set MuJoCo refuses is an InputError
    naming ``params`` (TRMSParams.check rules out every case known); anything else is an InputError too.
    """
    from ..config import override
    from ..errors import InputError
    from ..model import compile_model as compile_standard
    from ..params import TRMSParams
    from ..schema import Scenario

    if isinstance(params, Scenario):
        if kwargs:
            raise InputError("compile_model", "a Scenario carries its own plant options: give no keyword arguments")
        return make_plant(override(params, {"plant": {"kind": "mujoco"}})).model
    if params is not None and not isinstance(params, TRMSParams):
        from ..trms import MODELS
        from .mujoco_models import MUJOCO_FORMS

        for name, form in MUJOCO_FORMS.items():
            if isinstance(params, MODELS[name].params_class):
                ignored = sorted(set(kwargs) - {"timestep"})
                if ignored:  # build_spec's options are the standard model's
                    raise InputError("compile_model", f"the {name} model's MuJoCo form takes timestep only; got "
                                     f"{', '.join(ignored)}")  # fmt: skip
                return form(params, kwargs.get("timestep", 1e-3)).model
        raise InputError(
            "params",
            f"must be a TRMSParams, an identified model's parameter set or a Scenario; got {type(params).__name__}",
        )
    return compile_standard(params, **kwargs)
