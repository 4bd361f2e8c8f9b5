"""A TRMS model of :mod:`smpid_mujoco.trms` integrated from its own equations by fixed-step RK4.

The analytic form of every identified model: the model's right-hand side in
voltage actuation (kernels/identified.py), the inputs held over each step. Outputs follow the project's
convention for every model: yaw as published, pitch measured from the model's own
rest position (rotors off), the rest angle above horizontal in ``describe()``.
The rotor states of ``InitialState`` are the model's own (``main_rotor``,
``tail_rotor`` in the model's rotor unit); ``cross_reaction`` does not apply.
"""

from __future__ import annotations

from dataclasses import asdict

from ..kernels import identified
from ..schema import INPUT_UNITS, InitialState
from ..trms.base import Model, rest_pitch
from .base import substeps


class ModelPlant:
    name = "analytic"

    def __init__(self, model: Model, params, physics_step: float):
        self.model, self.params, self.physics_step = model, params, physics_step
        self.code, self.constants = model.kernel, model.constants(params)  # kernels/identified.py's
        self.rest = model.rest_pitch(params) if model.rest_pitch is not None else rest_pitch(model, params)
        i = model.index
        self._i = (i["yaw"], i["pitch"], i["yaw_rate"], i["pitch_rate"])
        self.internal_names = tuple(name for name, _ in model.rotors)
        self.internal_units = dict.fromkeys(self.internal_names, model.rotor_state_unit)
        self._rotor_index = tuple(k for _, k in model.rotors)
        self.input_unit = INPUT_UNITS["rotor"]
        self.nominal_inertia_yaw, self.nominal_inertia_pitch = model.inertias(params, self.rest)
        self.pitch_stops = tuple(float(v) for v in params.pitch_range)  # above horizontal, as the state's pitch
        self._u = (0.0, 0.0)
        self._d = (0.0, 0.0)  # external moments (disturb)
        self.reset(InitialState())

    def reset(self, initial: InitialState) -> None:
        x = self.model.rest_state(self.params, self.rest + initial.pitch, 0.0, 0.0)
        iy, ip, iyr, ipr = self._i
        x[iy], x[iyr], x[ipr] = initial.yaw, initial.yaw_rate, initial.pitch_rate
        rotors = dict(self.model.rotors)
        if "main_rotor" in rotors:
            x[rotors["main_rotor"]] = initial.main_rotor
        if "tail_rotor" in rotors:
            x[rotors["tail_rotor"]] = initial.tail_rotor
        self._x = tuple(x)

    def disturb(self, yaw_moment: float, pitch_moment: float) -> None:
        self._d = (yaw_moment, pitch_moment)

    def step(self, u_tail: float, u_main: float, dt: float) -> None:
        code, K, h, x = self.code, self.constants, self.physics_step, self._x
        d_yaw, d_pitch = self._d
        low, high = self.pitch_stops  # (math.cos(inf) raises before a failed flag could)
        self._x = identified.advance(code, K, x, u_tail, u_main, d_yaw, d_pitch, h, substeps(dt, h), low, high)[0]

    def observe(self) -> tuple[float, float, float, float]:
        x = self._x
        iy, ip, iyr, ipr = self._i
        return x[iy], x[ip] - self.rest, x[iyr], x[ipr]

    def internal(self) -> tuple[float, ...]:
        x = self._x
        return tuple(x[k] for k in self._rotor_index)

    @property
    def state(self) -> tuple[float, ...]:
        return tuple(self._x)

    def describe(self) -> dict:
        return {
            "plant": self.name,
            "trms_model": self.model.name,
            "actuation": "rotor",
            "integrator": "RK4",
            "physics_step": self.physics_step,
            "input_unit": self.input_unit,
            "rest_pitch": self.rest,
            "params": asdict(self.params),
        }
