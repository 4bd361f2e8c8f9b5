"""The MuJoCo model of the TRMS: ``models/trms.xml`` with the parameter set written into it.

The parameter set flows one way, into an ``MjSpec`` edited at load time
(:func:`build_spec`); the XML's literal numbers equal the defaults of
:class:`~smpid_mujoco.params.TRMSParams` with ``torque`` actuation, so the file
opens on its own and a test checks the two compile to the same model.

What the spec gets from the parameters (models/README.md tables each number):

- the beam's explicit inertial: mass m, centre of mass d = Mg/(m g) below the
  pitch axis, principal inertias (I1 - m d^2 about the pitch axis, I2 minus the
  yaw link's token inertia about yaw, and their difference about the roll axis:
  a planar body in the vertical plane of the beam and counterweight). Hence the
  mass matrix at pitch 0 is diag(I2, I1) and gravity's moment is -Mg sin(pitch);
- hinge ``damping`` = B1 and ``frictionloss`` = B2 per axis, joint ranges;
- the rotor sites at l_m and -l_t (the thrust lever arms), and the visual parts there;
- the actuators: thrust motors at the rotor sites; the motor lags as
  first-order activations; the cross-reaction MR on yaw as two actuators
  (a direct term and a first-order lag) whose sum is exactly the lead-lag
  kc (T0 s + 1)/(Tp s + 1) of the standard model, for either actuation mode.

The lags use ``dyntype="filterexact"`` under the Euler-family integrators and
plain ``"filter"`` under RK4. Measured on MuJoCo 4.0.1 (tests/test_mujoco_model.py):
RK4 integrates ``filter`` to 3e-15 of the exact exponential over 3 s at 1 ms,
but applied to ``filterexact`` it is off by 1.7e-4, as much as Euler on ``filter``.
"""

from __future__ import annotations

import mujoco

from .errors import InputError
from .params import TRMSParams
from .resources import model_file
from .rotor import cross_reaction_split
from .schema import INTEGRATORS

_INTEGRATOR = {name: getattr(mujoco.mjtIntegrator, f"mjINT_{name.upper()}") for name in INTEGRATORS}


def lag_dyntype(integrator: str) -> mujoco.mjtDyn:
    """The activation type that integrates a first-order lag exactly under ``integrator``."""
    return mujoco.mjtDyn.mjDYN_FILTER if integrator == "RK4" else mujoco.mjtDyn.mjDYN_FILTEREXACT


def build_spec(
    params: TRMSParams,
    *,
    actuation: str = "torque",
    friction: str = "sign",
    integrator: str = "RK4",
    timestep: float = 1e-3,
) -> mujoco.MjSpec:
    """``models/trms.xml`` as an MjSpec carrying ``params`` (module docstring)."""
    p = params
    p.check("params")  # the rules that make the parameter set a rigid body MuJoCo accepts
    spec = machine_spec()
    spec.option.timestep = timestep
    spec.option.integrator = _INTEGRATOR[integrator]
    spec.option.gravity = [0.0, 0.0, -p.gravity]

    yaw_link, beam = spec.body("yaw_link"), spec.body("beam")
    token = yaw_link.inertia[2]
    d = p.com_offset
    pitch_c = p.pitch_com_inertia
    yaw_c = p.I2 - token
    roll_c = pitch_c - yaw_c  # > 0 by TRMSParams.check
    beam.mass = p.moving_mass
    beam.ipos = [0.0, 0.0, -d]
    beam.inertia = [roll_c, pitch_c, yaw_c]

    coulomb = friction == "sign"  # "smooth" is applied by the plant, "none" not at all
    for name, b1, b2, rng in (
        ("yaw", p.B1_yaw, p.B2_yaw, p.yaw_range),
        ("pitch", p.B1_pitch, p.B2_pitch, p.pitch_range),
    ):
        j = spec.joint(name)
        j.damping = [b1, 0.0, 0.0]
        j.frictionloss = b2 if coulomb else 0.0
        j.range = list(rng)

    place_rotors(spec, p.l_m, p.l_t)

    lag_type = lag_dyntype(integrator)
    for name, lag in (("main_motor", p.main_motor_lag), ("tail_motor", p.tail_motor_lag)):
        a = spec.actuator(name)
        a.dyntype = lag_type
        a.dynprm[0] = lag
        a.ctrlrange = [-p.u_max, p.u_max]
    for name, (gain, tau) in cross_reaction_split(p, actuation).items():
        a = spec.actuator(f"cross_reaction_{name}")
        a.gainprm[0] = gain
        if tau is None:
            a.dyntype = mujoco.mjtDyn.mjDYN_NONE
            a.dynprm[0] = 1.0
        else:
            a.dyntype = lag_type
            a.dynprm[0] = tau
    return spec


def machine_spec() -> mujoco.MjSpec:
    """``models/trms.xml`` as written, as an MjSpec (the multibody every model's MuJoCo form starts from)."""
    return mujoco.MjSpec.from_string(model_file().read_text(encoding="utf-8"))


def place_rotors(spec: mujoco.MjSpec, l_m: float, l_t: float) -> None:
    """The rotors, their sites and everything drawn around them at the lever arms l_m and l_t."""
    beam = spec.body("beam")
    for prefix, x in (("main_", l_m), ("tail_", -l_t)):
        for g in beam.geoms:
            if g.name.startswith(prefix) and not g.name.endswith("_arm"):
                g.pos = [x, g.pos[1], g.pos[2]]
        spec.geom(f"{prefix}arm").fromto = [0.0, 0.0, 0.0, x, 0.0, 0.0]
        spec.site(f"{prefix}rotor").pos = [x, 0.0, 0.0]


def compile_model(params: TRMSParams | None = None, **kwargs) -> mujoco.MjModel:
    """The compiled MuJoCo model of the standard TRMS for ``params`` (default: the standard parameter set;
    keyword arguments: those of :func:`build_spec`). A parameter set MuJoCo refuses is an InputError naming
    ``params``. ``smpid_mujoco.compile_model`` (plants.compile_model) takes scenarios and identified models
    too."""
    if params is not None and not isinstance(params, TRMSParams):
        raise InputError("params", f"must be a TRMSParams; got {type(params).__name__} (smpid_mujoco.compile_model "
                         "takes scenarios and identified models' parameter sets)")  # fmt: skip
    spec = build_spec(params if params is not None else TRMSParams(), **kwargs)
    try:
        return spec.compile()
    except ValueError as exc:
        raise InputError("params", f"MuJoCo cannot compile the model: {exc}") from None
