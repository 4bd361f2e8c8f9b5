"""The TRMS as a Gymnasium environment: the loop of smpid_mujoco.engines.loop, with the controller replaced by
the agent's action.

One step is one control period of the scenario and does what the loop does between two samples: the
action (both motors' voltages, yaw's first, as fractions of the model's limits) passes the scenario's
delay, the disturbance of that sample pushes the plant, the plant steps; then the new state is checked
against the run's bounds and measured by the scenario's sensors. So an episode driven by the project's
own controller (:func:`policy`) is the ``simulate`` run of its scenario, and an episode of constant
actions is ``simulate --inputs`` of those voltages (tests/test_envs.py).

Observation (``Box`` of float64, unbounded; :data:`OBSERVATION`): yaw, pitch [rad], their rates [rad/s]
as the controller would see them (exact, or the scenario's sensors' measurement and rate estimate), the
references, their rates and accelerations, then the plant's internal states where the model has them
(rotor speeds or their normalised values, the cross-reaction; true values: MuJoCo's ``act`` or the
analytic state). Action: ``Box(-1, 1, (2,))`` = (u_tail / tail limit, u_main / main limit), clipped.
Reward per step: ``-(w_yaw e_yaw^2 + w_pitch e_pitch^2 + w_effort |a|^2)`` with e the true tracking
error after the step [rad] (weights ``reward_weights``, default 1, 1, 0.01). ``terminated``: the state
left the run's bounds or the plant failed (``info["diverged"]`` says how, the loop's record);
``truncated``: the scenario's run length is reached (``max_episode_steps`` may cut it shorter).
``info``: the true state, the disturbance moments of the step, the time and the applied voltages —
nothing of what an episode drew for the plant: ``privileged=("scenario", "drawn")`` (either or both, by
name) adds the episode's scenario and the campaign's drawn values to ``reset``'s info, for an agent or a
study that is meant to know them.

The observers (``sensors.rate = "kalman"`` or ``"eso"``) take the acceleration the controller commanded at
each sample, as in the loop. An agent whose actions are voltages commands none: the observer is advanced
with 0 (its disturbance state then carries every acceleration) unless the agent declares its commanded
accelerations for the coming step with :meth:`TRMSEnv.command`; the project's controllers do
(:func:`smpid_mujoco.envs.policy`), so an episode driven by one is its ``simulate`` run bit for bit under
every sensor, observer and feed-forward option. :attr:`TRMSEnv.estimates` is the observers' disturbance
estimate at the latest sample (0 without an observer).
"""

from __future__ import annotations

import math
import os
from typing import Any

import gymnasium as gym
import numpy as np

from ..config import nested, override
from ..control.reference import AxisReference
from ..divergence import failure, left_bounds
from ..engines.loop import make_conditions, make_plant, simulate
from ..errors import InputError
from ..inputs import InputSequence
from ..kernels import bounds, episode
from ..plants.base import PlantFailure
from ..scenarios import load
from ..schema import PLANTS, Scenario

OBSERVATION = ("yaw", "pitch", "yaw_rate", "pitch_rate", "yaw_ref", "pitch_ref", "yaw_ref_rate",
               "pitch_ref_rate", "yaw_ref_acc", "pitch_ref_acc")  # fmt: skip
REWARD_WEIGHTS = {"yaw": 1.0, "pitch": 1.0, "effort": 0.01}
PRIVILEGED = ("scenario", "drawn")  # what reset's info may add of the plant's truth, each by name
REDRAWS = 1000  # draws of a randomised reset that may break a field's rule before reset gives up


def scenario_for(scenario: str | Scenario, plant: str | None, model: str | None, actuation: str | None) -> Scenario:
    """The environment's scenario: a built-in name, a TOML file or a Scenario, with the plant, model and
    actuation asked for (None: the scenario's own)."""
    if plant is not None and plant not in PLANTS:
        raise InputError("plant", f"must be one of {', '.join(PLANTS)}; got {plant!r}")
    changes = {k: v for k, v in (("kind", plant), ("model", model), ("actuation", actuation)) if v is not None}
    if isinstance(scenario, Scenario):
        s = override(scenario, {"plant": changes}) if changes else scenario
    elif isinstance(scenario, str | os.PathLike):
        s = load(os.fspath(scenario), [{"plant": changes}] if changes else [])
    else:
        raise InputError(
            "scenario",
            f"must be a scenario name, a TOML file (str, path) or a Scenario; got {type(scenario).__name__}",
        )
    if s.plant.actuation != "rotor":
        raise InputError(
            "actuation", "the environment's actions are motor voltages as fractions of their limits: use 'rotor'"
        )
    if s.plant.kind == "second-order":
        raise InputError("plant", "the second-order plant has no motors; allowed: mujoco, rigid, analytic")
    return s


def voltage_limits(s: Scenario) -> tuple[float, float]:
    from ..trms import MODELS

    return MODELS[s.plant.model].voltage_limits(s.params)


class TRMSEnv(gym.Env):
    """The TRMS of a scenario (module docstring). ``randomize``: a campaign (file, parsed TOML or
    Campaign) whose ``[vary]`` is drawn at every reset from the environment's seed; a draw that breaks a
    field's rule (a normal draw below a positive field's bound, an inertia no rigid body has) is drawn
    again, up to REDRAWS times (then reset raises the InputError naming the field). ``privileged``: the
    names of PRIVILEGED that reset's info carries (module docstring)."""

    metadata = {"render_modes": ["rgb_array", "rerun"], "render_fps": 50}

    def __init__(self, scenario: str | Scenario = "paper-rotor", plant: str | None = "mujoco", model: str | None = None,
                 actuation: str | None = "rotor", randomize: Any = None, reward_weights: dict | None = None,
                 render_mode: str | None = None, recording: str = "trms-episode-{episode}.rrd",
                 width: int = 640, height: int = 480, privileged: tuple[str, ...] = ()):  # fmt: skip
        if isinstance(privileged, str) or not all(p in PRIVILEGED for p in privileged):
            raise InputError("privileged", f"must be a tuple of names from {', '.join(PRIVILEGED)}; got {privileged!r}")
        self.privileged = tuple(privileged)
        self.scenario = scenario_for(scenario, plant, model, actuation)
        self._campaign = _campaign(randomize, self.scenario) if randomize is not None else None
        weights = dict(REWARD_WEIGHTS)
        for k, v in (reward_weights or {}).items():
            if k not in weights:
                raise InputError("reward_weights", f"unknown weight {k!r}; allowed: {', '.join(weights)}")
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise InputError(f"reward_weights.{k}", f"must be a finite number >= 0; got {v!r}")
            weights[k] = float(v)
        self.reward_weights = weights
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError("render_mode", f"must be one of {', '.join(self.metadata['render_modes'])} or None")
        self.render_mode = render_mode
        self.recording = recording
        self._renderer = _renderer(self.scenario, width, height) if render_mode == "rgb_array" else None
        internal = make_plant(self.scenario).internal_names
        self.observation_names = OBSERVATION + tuple(internal)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (len(self.observation_names),), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float64)
        self._episode = -1
        self._run: Scenario | None = None
        self._commanded, self._voltages = (0.0, 0.0), None
        self.last_observation: np.ndarray | None = None

    # ---- the loop, one sample at a time ----
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._flush_recording()
        s = self.scenario
        drawn: dict = {}
        if self._campaign is not None:
            s, drawn = self._draw()
        self._run = s
        self._episode += 1
        self._plant = plant = make_plant(s)
        plant.reset(s.initial)
        self._tail_limit, self._main_limit = voltage_limits(s)
        yaw0, pitch0, _, _ = plant.observe()
        dt = s.run.control_period
        self._refs = (
            AxisReference(s.reference.yaw, yaw0, dt, "yaw"),
            AxisReference(s.reference.pitch, pitch0, dt, "pitch"),
        )
        self._sensors, self._delay, self._disturbance, self._motors = make_conditions(s, yaw0, pitch0, True)
        self._n = 0
        self._commanded, self._voltages = (0.0, 0.0), None
        self._applied: list[tuple[float, float]] = []
        obs, state = self._observation()
        info = {"state": state, "t": 0.0}
        for name, value in (("scenario", s), ("drawn", drawn)):
            if name in self.privileged:
                info[name] = value
        return obs, info

    def _draw(self) -> tuple[Scenario, dict]:
        """A case of the campaign from the episode's generator, drawn again while it breaks a rule."""
        for _ in range(REDRAWS):
            case = int(self.np_random.integers(0, self._campaign.cases))
            try:
                return self._campaign.scenario(case, 0)
            except InputError as exc:
                broken = exc
        raise broken

    def command(self, v_yaw: float, v_pitch: float, voltages: tuple[float, float] | None = None) -> None:
        """What the controller commanded at this sample, for the next :meth:`step` only: the accelerations
        [rad/s^2] (yaw, pitch) the observers (kalman, eso) predict with, as the loop's do (module docstring;
        without a call that step advances them with 0), and optionally the ``voltages`` (tail, main) [V]
        the action stands for — applied as they are when the action is exactly their fractions of the
        limits (u / limit * limit need not be u in floating point; any other action is scaled as usual)."""
        self._commanded = (float(v_yaw), float(v_pitch))
        self._voltages = None if voltages is None else (float(voltages[0]), float(voltages[1]))

    @property
    def estimates(self) -> tuple[float, float]:
        """The observers' lumped disturbance accelerations (yaw, pitch) [rad/s^2] at the latest sample (0
        without an observer): what the loop hands the law for ``disturbance_feedforward``."""
        return self._sensors.disturbances if self._sensors is not None else (0.0, 0.0)

    @property
    def episode(self) -> dict:
        """The running episode's objects (the vector environment over lanes reads its lanes from them):
        scenario, plant, references, sensors, delay, disturbance (None where off), the sample index and
        the voltage limits."""
        return {"scenario": self._run, "plant": self._plant, "references": self._refs, "sensors": self._sensors,
                "delay": self._delay, "disturbance": self._disturbance, "motors": self._motors, "n": self._n,
                "limits": (self._tail_limit, self._main_limit)}  # fmt: skip

    def _observation(self):
        yaw, pitch, yaw_rate, pitch_rate = state = self._plant.observe()
        seen = state
        if self._sensors is not None:
            seen = self._sensors.measure(self._n, yaw, pitch, yaw_rate, pitch_rate)
        t = self._n * self._run.run.control_period
        ry, ry_d, ry_dd = self._refs[0](t)
        rp, rp_d, rp_dd = self._refs[1](t)
        obs = np.array([*seen, ry, rp, ry_d, rp_d, ry_dd, rp_dd, *self._plant.internal()], dtype=np.float64)
        self.last_observation = obs.copy()
        return obs, dict(zip(("yaw", "pitch", "yaw_rate", "pitch_rate"), state))

    def step(self, action):
        if self._run is None:
            raise RuntimeError("call reset() before step()")
        s = self._run
        run, dt, n = s.run, s.run.control_period, self._n
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("action", f"must be 2 numbers (tail, main) in [-1, 1]; got {action!r}") from None
        if a.shape not in ((2,), (1, 2), (2, 1)):
            raise InputError("action", f"must have shape (2,): (tail, main) in [-1, 1]; got shape {a.shape}")
        if not np.isfinite(a).all():
            raise InputError("action", f"must be finite: (tail, main) in [-1, 1]; got {a.ravel().tolist()}")
        a_tail, a_main = (float(v) for v in a.reshape(2))
        if self._sensors is not None:  # the observer predicts this step with what the controller commanded
            self._sensors.advance(*self._commanded)
        declared, self._commanded, self._voltages = self._voltages, (0.0, 0.0), None
        a_tail, a_main, u_tail, u_main = episode.voltages(a_tail, a_main, self._tail_limit, self._main_limit)
        if declared is not None and (a_tail, a_main) == (
            declared[0] / self._tail_limit,
            declared[1] / self._main_limit,
        ):
            u_tail, u_main = declared  # the voltages this action stands for, to the bit (command)
        if self._delay is not None:
            u_tail, u_main = self._delay(u_tail, u_main)
        if self._motors is not None:  # the DAC and the motors' dead zone
            u_tail, u_main = self._motors(u_tail, u_main)
        moments = (0.0, 0.0)
        if self._disturbance is not None:
            moments = self._disturbance(n)
            self._plant.disturb(*moments)
        t = n * dt
        diverged = None
        try:
            self._plant.step(u_tail, u_main, dt)
        except (PlantFailure, ArithmeticError, ValueError) as exc:  # as the loop: this step never happened
            diverged = failure(t, n, f"the plant failed at t = {t:.6g} s: {exc}")
        if diverged is None:
            self._applied.append((u_tail, u_main))
            self._n = n = n + 1
            t = n * dt
        yaw, pitch, yaw_rate, pitch_rate = self._plant.observe()
        if diverged is None and not bounds.within(
            run.max_abs_angle, run.max_abs_rate, yaw, pitch, yaw_rate, pitch_rate
        ):
            diverged = left_bounds(run, t, n, yaw, pitch, yaw_rate, pitch_rate)
        obs, state = self._observation()
        w = self.reward_weights
        ey, ep = float(obs[4]) - yaw, float(obs[5]) - pitch
        reward = episode.reward(w["yaw"], w["pitch"], w["effort"], ey, ep, a_tail, a_main)
        terminated = diverged is not None
        truncated = not terminated and n >= run.n_steps
        info = {"state": state, "disturbance": moments, "t": t, "applied": (u_tail, u_main), "diverged": diverged}
        if self.render_mode == "rerun" and (terminated or truncated):
            self._flush_recording()
        return obs, float(reward), terminated, truncated, info

    # ---- rendering ----
    def render(self):
        if self.render_mode == "rgb_array":
            yaw, pitch, _, _ = self._plant.observe()
            return self._renderer(yaw, pitch)
        if self.render_mode == "rerun":
            self._flush_recording()
        return None

    def _flush_recording(self) -> None:
        """The episode so far as a recording with the project's layout: its applied voltages replayed
        through ``simulate`` (the same run: tests), written to ``recording``."""
        if self.render_mode != "rerun" or self._run is None or not self._applied:
            return
        from ..recording import RerunRecorder

        s, dt = self._run, self._run.run.control_period
        u = np.array(self._applied)
        seq = InputSequence(tuple((np.arange(len(u)) * dt).tolist()), tuple(u[:, 0].tolist()),
                            tuple(u[:, 1].tolist()), source=f"episode {self._episode}")  # fmt: skip
        replay = override(s, {"run": {"duration": len(u) * dt}})
        path = os.fspath(self.recording).format(episode=f"{self._episode:03d}")
        simulate(replay, inputs=seq, recorder=RerunRecorder(rrd=path))
        self._applied = []

    def close(self):
        self._flush_recording()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _campaign(randomize, scenario: Scenario):
    """The episodes' draws: a campaign's [vary] (and [set]) over the environment's scenario."""
    from ..campaign.spec import Campaign, from_dict

    if isinstance(randomize, str | os.PathLike):
        from ..campaign import load_campaign

        randomize = load_campaign(randomize)
    if isinstance(randomize, Campaign):
        data = {"vary": {n: d.text() for n, d in randomize.vary.items()}, "set": dict(randomize.fixed)}
        data["set"] = nested(data["set"])
        data["vary"] = nested(data["vary"])
    elif isinstance(randomize, dict):
        data = randomize
    else:
        raise InputError("randomize", f"must be a campaign file, a dict or a Campaign; got {type(randomize).__name__}")
    if not data.get("vary"):
        raise InputError("randomize", "needs a [vary] table: the fields drawn at every reset")
    unknown = set(data) - {"vary", "set"}
    if unknown:
        raise InputError("randomize", f"takes [vary] and [set] only; got {', '.join(sorted(unknown))}")
    from ..campaign.spec import MAX_CASES

    return from_dict({"base": scenario, "cases": MAX_CASES, "seed": 0, **data})


def _renderer(scenario: Scenario, width: int, height: int):
    """A headless camera on the machine (camera.Camera), or a clear InputError saying what is missing."""
    from .camera import Camera

    return Camera(scenario.params, width, height)
