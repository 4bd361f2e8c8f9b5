"""The TRMS as a Gymnasium environment (the ``gym`` extra: ``pip install 'smpid-mujoco[gym]'``).

    import gymnasium, smpid_mujoco.envs
    env = gymnasium.make("smpid_mujoco/TRMS-v0", scenario="paper-rotor", plant="mujoco", max_episode_steps=5000)

- trms.py: TRMSEnv (observation, action, reward, rendering: its docstring);
- :func:`policy`: the project's controllers as policies bound to an environment (an episode driven by one is
  ``simulate``, bit for bit);
- :func:`make_vector`: the vector environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``):
  lanes.py's TRMSVectorEnv on the analytic plant (one compiled call per step), a SyncVectorEnv otherwise.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np

from ..config import override, to_dict
from ..engines.loop import ClosedLoop
from ..errors import InputError
from ..registry import load
from ..schema import Scenario
from .trms import OBSERVATION, TRMSEnv, scenario_for, voltage_limits

ENV_ID = "smpid_mujoco/TRMS-v0"

__all__ = ["ENV_ID", "OBSERVATION", "TRMSEnv", "ControllerPolicy", "make_vector", "policy", "voltage_limits"]


class ControllerPolicy:
    """A controller of the project as a policy: observation -> the action the loop would apply.

    It drives the one environment it is bound to (:func:`policy`): at each call it checks that the
    observation is that environment's latest, starts its controller afresh at each new episode (from the
    episode's controller settings and belief, never its plant), hands the law the observers' disturbance
    estimates and declares its commanded accelerations to the observers (``TRMSEnv.command``) — so an
    episode it drives is the ``simulate`` run of the episode's scenario, bit for bit. A policy made from a
    scenario is bound by :meth:`bind`, which refuses an environment of another scenario; one called
    unbound, or with another environment's observation, raises InputError at that call."""

    def __init__(self, kind: str, scenario: Scenario | None = None, env: TRMSEnv | None = None):
        self.kind = kind
        self.scenario = scenario
        self.env: TRMSEnv | None = None
        self._episode = None
        if env is not None:
            self.bind(env)

    def bind(self, env) -> ControllerPolicy:
        """Drive ``env`` (a TRMSEnv, or gymnasium.make's wrappers of one); refused where the policy was made
        for another scenario (the first field that differs is named)."""
        e = getattr(env, "unwrapped", env)
        if not isinstance(e, TRMSEnv):
            raise InputError("policy", f"drives a TRMSEnv; got {type(e).__name__}")
        if self.scenario is not None:
            field = _first_difference(to_dict(self.scenario), to_dict(e.scenario))
            if field is not None:
                raise InputError(
                    "policy", f"was made for another environment: {field} differs (make it with envs.policy(kind, env))"
                )
        self.env, self._episode = e, None
        return self

    def reset(self, scenario: Scenario | None = None) -> None:
        """Start the controller afresh at the bound environment's episode (it does so by itself at a new
        episode; ``scenario`` is accepted for the old call ``reset(info["scenario"])`` and not needed)."""
        self._episode = None

    def _start(self, e: TRMSEnv) -> None:
        # the episode's scenario builds only what the controller reads of it: its settings, its belief
        # ([controller.model]), the control period, the actuation and the start pose (ClosedLoop)
        run = override(e.episode["scenario"], {"controller": {"kind": self.kind}})
        self._loop = ClosedLoop(run, e.episode["plant"])
        self._limits = e.episode["limits"]
        self._dt = run.run.control_period
        self._episode = e._episode

    def __call__(self, obs) -> np.ndarray:
        e = self.env
        if e is None:
            raise InputError("policy", "is bound to no environment: make it with envs.policy(kind, env) or .bind(env)")
        o = np.asarray(obs, dtype=np.float64)
        if e.last_observation is None or not np.array_equal(o, e.last_observation):
            raise InputError(
                "policy",
                "was given an observation that is not its environment's latest: it drives the env it is bound to",
            )
        if self._episode != e._episode:
            self._start(e)
        yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, ry_dd, rp_dd = (float(v) for v in o[:10])
        t = e.episode["n"] * self._dt
        out = self._loop(t, yaw, pitch, yaw_rate, pitch_rate, ry, ry_d, ry_dd, rp, rp_d, rp_dd, *e.estimates)
        # the observers predict with the commanded accelerations, as the loop's; the voltages to the bit
        e.command(out[2], out[3], (out[0], out[1]))
        tail_limit, main_limit = self._limits
        return np.array([out[0] / tail_limit, out[1] / main_limit])


def _first_difference(a: dict, b: dict, prefix: str = "") -> str | None:
    """The dotted name of the first field where two scenarios' tables differ (None: equal)."""
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            found = _first_difference(x, y, f"{prefix}{k}.")
            if found is not None:
                return found
        elif x != y:
            return f"{prefix}{k}"
    return None


def policy(kind: str, scenario: str | Scenario | gym.Env = "paper-rotor", **env_options) -> ControllerPolicy:
    """``kind`` (any controller: a registered name or "module:Class", docs/controllers.md) as the policy of
    an environment: ``policy(kind, env)`` binds it to
    ``env`` (the way to use it); with a scenario (a name, a file, a Scenario, and ``env_options``: plant,
    model, actuation, as the environment was made) the policy must be bound with ``.bind(env)``, which
    refuses an environment of another scenario."""
    try:
        load(kind)
    except InputError as exc:
        raise InputError("policy", f"unknown controller {kind!r}: {exc.message}") from None
    if isinstance(scenario, gym.Env):
        if env_options:
            raise InputError("policy", f"takes no {', '.join(env_options)} with an environment: it drives env's own")
        return ControllerPolicy(kind, env=scenario)
    options = {"plant": "mujoco", "actuation": "rotor", "model": None, **env_options}
    s = scenario if isinstance(scenario, Scenario) else scenario_for(scenario, **options)
    return ControllerPolicy(kind, scenario=s)


def make_vector(num_envs: int, **kwargs) -> gym.vector.VectorEnv:
    """``num_envs`` TRMSEnv lanes stepped together, each resetting itself after its episode ends
    (Gymnasium's next-step autoreset); lane i is the single environment seeded as the vector's lane i.

    On the analytic plant (every TRMS model) a :class:`~smpid_mujoco.envs.lanes.TRMSVectorEnv`: all lanes in
    one compiled call; on the MuJoCo and rigid-body plants, or rendering, a ``gymnasium.vector.SyncVectorEnv``
    (MuJoCo's own batch stepping does not take the environment's per-step inputs yet)."""
    probe = TRMSEnv(**kwargs)  # the arguments checked, the plant known
    if probe.scenario.plant.kind == "analytic" and probe.render_mode is None:
        from .lanes import TRMSVectorEnv

        return TRMSVectorEnv(num_envs, **kwargs)
    return gym.vector.SyncVectorEnv([functools.partial(TRMSEnv, **kwargs) for _ in range(num_envs)])


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=TRMSEnv, vector_entry_point=make_vector)
