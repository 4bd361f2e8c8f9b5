"""The TRMS as a Gymnasium environment (the ``gym`` extra: ``pip install 'smpid-mujoco[gym]'``).

    import gymnasium, smpid_mujoco.envs
    env = gymnasium.make("smpid_mujoco/TRMS-v0", scenario="paper-rotor", plant="mujoco", max_episode_steps=5000)

- trms.py: TRMSEnv (observation, action, reward, rendering: its docstring);
- :func:`policy`: the project's controllers as policies (an episode driven by one is ``simulate``);
- :func:`make_vector`: the vector environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``):
  lanes.py's TRMSVectorEnv on the analytic plant (one compiled call per step), a SyncVectorEnv otherwise.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np

from ..engines.loop import ClosedLoop, make_plant
from ..schema import CONTROLLERS, Scenario
from .trms import OBSERVATION, TRMSEnv, scenario_for, voltage_limits

ENV_ID = "smpid_mujoco/TRMS-v0"

__all__ = ["ENV_ID", "OBSERVATION", "TRMSEnv", "ControllerPolicy", "make_vector", "policy"]


class ControllerPolicy:
    """A controller of the project as a policy: observation -> the action the loop would apply.

    Stateful, as the controller is (adaptive gains, integrals): :meth:`reset` at every episode's reset,
    with that episode's scenario (``info["scenario"]``) when the environment randomises."""

    def __init__(self, kind: str, scenario: Scenario):
        self.kind = kind
        self.reset(scenario)

    def reset(self, scenario: Scenario | None = None) -> None:
        from ..config import override

        if scenario is not None:
            self.scenario = override(scenario, {"controller": {"kind": self.kind}})
        self._loop = ClosedLoop(self.scenario, make_plant(self.scenario))
        self._tail_limit, self._main_limit = voltage_limits(self.scenario)
        self._n = 0

    def __call__(self, obs) -> np.ndarray:
        yaw, pitch, yaw_rate, pitch_rate, ry, rp, ry_d, rp_d, ry_dd, rp_dd = (float(v) for v in obs[:10])
        t = self._n * self.scenario.run.control_period
        out = self._loop(t, yaw, pitch, yaw_rate, pitch_rate, ry, ry_d, ry_dd, rp, rp_d, rp_dd)
        self._n += 1
        return np.array([out[0] / self._tail_limit, out[1] / self._main_limit])


def policy(kind: str, scenario: str | Scenario = "paper-rotor", **env_options) -> ControllerPolicy:
    """``kind`` (smpid or a baseline) on the scenario of an environment made with the same arguments
    (``env_options``: plant, model, actuation), or on ``env.unwrapped.scenario`` itself."""
    from ..errors import InputError

    if kind not in CONTROLLERS:
        raise InputError("policy", f"unknown controller {kind!r}; allowed: {', '.join(CONTROLLERS)}")
    options = {"plant": "mujoco", "actuation": "rotor", "model": None, **env_options}
    s = scenario if isinstance(scenario, Scenario) else scenario_for(scenario, **options)
    return ControllerPolicy(kind, s)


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
