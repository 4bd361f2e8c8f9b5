"""The vector environment over lanes: N episodes of an analytic TRMS stepped by one compiled call.

A :class:`TRMSVectorEnv` holds N :class:`~smpid_mujoco.envs.trms.TRMSEnv` (their seeding, draws and
resets, and the observation at reset, are theirs) and steps all their lanes at once in
:func:`step_lanes`: per lane what ``TRMSEnv.step`` does — the action clipped and scaled
(kernels/episode.py), the delay line and the disturbances (kernels/conditions.py), the plant's RK4
substeps (kernels/standard.py, kernels/identified.py), the bounds, the sensors' measurement, the
references (kernels/reference.py) and the reward — with the same functions compiled by numba where it is
installed (the ``batch`` extra; plain Python otherwise: slow, the same numbers). Autoreset is Gymnasium
1.x's next step: the step after a lane's episode ends resets that lane (its ``TRMSEnv.reset``), ignores
its action and returns reward 0, not terminated, not truncated. Lane i is the single environment seeded
as the vector's lane i (tests/test_envs.py, bit for bit).

The analytic plants only (every TRMS model); the MuJoCo and rigid-body plants run as a
``gymnasium.vector.SyncVectorEnv`` of TRMSEnv (:func:`smpid_mujoco.envs.make_vector` picks). ``infos``
carries the time of each lane's observation (``t``) and, for lanes that ended, the loop's divergence
record is in the single environment's terms (``terminated``: left its bounds or the plant failed).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector.utils import batch_space

from ..engines.batch import condition_row
from ..engines.batch_kernel import COND, DELAY, DISTURBED, MOTORS, REF
from ..errors import InputError
from ..kernels import conditions, episode, identified, jit, reference, standard
from ..kernels.bounds import within
from ..kernels.unpack import unpacker
from .trms import TRMSEnv

# a lane's rows read by name (kernels.unpack): the conditions' sensors and motors, the standard model's parameters
sensors = unpacker(conditions.SENSORS, COND, "sensors")
motors = unpacker(MOTORS, COND, "motors")
standard_params = unpacker(standard.PARAMS, name="standard_params")

AXES = ("yaw", "pitch")


def step_lanes(active, actions, model, P, K, rest, friction, vs, dt, h, substeps, limits, x, n, n_steps, bounds,
               stops, cond, noise, rate_state, line, head, dist, ref_table, times, values, held_n, ref_state, weights,
               n_internal, obs, rewards, terminated, truncated):  # fmt: skip
    """TRMSEnv.step for every active lane (module docstring). Per lane: model (0 standard, else
    kernels.identified.CODES), P (21) the standard model's parameters, K the identified model's
    constants, rest its rest pitch; x (7) the plant's state (an identified model's in its first 6), n the
    sample, n_steps the run's length, bounds (max angle, max rate), limits (tail, main) [V]; cond (COND),
    noise (2, samples), rate_state (2, 3) the rate estimators', line and head the delay line's, dist (2,
    steps) the disturbances' noise; ref_table (2, REF), times/values/held_n the held references,
    ref_state (2, 3) the prefilters'; weights (yaw, pitch, effort). Writes obs, rewards, terminated,
    truncated and every lane's state in place."""
    for i in range(active.shape[0]):
        if not active[i]:
            continue
        code = model[i]
        k = cond[i]
        r = rate_state[i]  # TRMSEnv.step: the observer predicts this step (no commanded acceleration declared)
        S = sensors(k)
        ys, ps = conditions.advance(S, (r[0, 0], r[0, 1], r[0, 2]), (r[1, 0], r[1, 1], r[1, 2]), 0.0, 0.0)
        r[0, 0], r[0, 1], r[0, 2] = ys
        r[1, 0], r[1, 1], r[1, 2] = ps
        a_tail, a_main, u_tail, u_main = episode.voltages(actions[i, 0], actions[i, 1], limits[i, 0], limits[i, 1])
        if k[DELAY] > 0.0:  # conditions.Delay
            u_tail, u_main, head[i] = conditions.delayed(line[i, : 2 * int(k[DELAY])], head[i], u_tail, u_main)
        # the DAC and the motors' dead zone (conditions.MotorInputs; zeros: the commands)
        u_tail, u_main = conditions.motor_inputs(motors(k), u_tail, u_main)
        step = n[i]
        d_yaw = d_pitch = 0.0
        if k[DISTURBED] != 0.0:  # conditions.Disturbance
            t, d = step * dt[i], DELAY + 1
            d_yaw = conditions.axis_moment(k[d], k[d + 1], k[d + 2], k[d + 3], t, dist[i, 0, step])
            d_pitch = conditions.axis_moment(k[d + 4], k[d + 5], k[d + 6], k[d + 7], t, dist[i, 1, step])
        xi = x[i]
        if code == 0:  # AnalyticPlant.step, rotor actuation
            p = P[i]
            pp = standard_params(p)
            s7 = (xi[0], xi[1], xi[2], xi[3], xi[4], xi[5], xi[6])
            s7, failed = standard.advance(pp, True, friction[i], vs[i], u_main, u_tail, d_yaw, d_pitch, s7, h[i],
                                          substeps[i], stops[i, 0], stops[i, 1])  # fmt: skip
            if not failed:
                xi[0], xi[1], xi[2], xi[3], xi[4], xi[5], xi[6] = s7
            yaw, pitch, yaw_rate, pitch_rate = xi[2], xi[0], xi[3], xi[1]
            inner = (xi[5], xi[4], xi[6])
        else:  # ModelPlant.step
            Ki = K[i]
            s6 = (xi[0], xi[1], xi[2], xi[3], xi[4], xi[5])
            s6, failed = identified.advance(code, Ki, s6, u_tail, u_main, d_yaw, d_pitch, h[i], substeps[i],
                                            stops[i, 0], stops[i, 1])  # fmt: skip
            if not failed:
                xi[0], xi[1], xi[2], xi[3], xi[4], xi[5] = s6
            iy, iyr, ip, ipr, it, im = identified.index(code)
            yaw, pitch, yaw_rate, pitch_rate = xi[iy], xi[ip] - rest[i], xi[iyr], xi[ipr]
            inner = (xi[it], xi[im], 0.0)
        if not failed:
            step += 1
            n[i] = step
        left = not within(bounds[i, 0], bounds[i, 1], yaw, pitch, yaw_rate, pitch_rate)
        # ---- TRMSEnv._observation: the sensors at sample n, the references at t_n ----
        seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate, ys, ps = conditions.measure(
            S, noise[i, 0, step], noise[i, 1, step], (r[0, 0], r[0, 1], r[0, 2]), (r[1, 0], r[1, 1], r[1, 2]),
            yaw, pitch, yaw_rate, pitch_rate,
        )  # fmt: skip
        r[0, 0], r[0, 1], r[0, 2] = ys
        r[1, 0], r[1, 1], r[1, 2] = ps
        t = step * dt[i]
        o = obs[i]
        o[0], o[1], o[2], o[3] = seen_yaw, seen_pitch, seen_yaw_rate, seen_pitch_rate
        for j in range(2):
            R = ref_table[j, i]
            if R[0] < 0.0:  # a set-point held from t = 0 (AxisReference.constant)
                o[4 + j], o[6 + j], o[8 + j] = R[1], 0.0, 0.0
            else:
                m = held_n[j, i]
                s = ref_state[i, j]
                o[4 + j], o[6 + j], o[8 + j], s[0], s[1], s[2] = reference.sample(
                    int(R[0]), R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8], R[10], R[11], R[12],
                    times[j, i, :m], values[j, i, : m + 1], t, s[0], s[1], s[2],
                )  # fmt: skip
        for j in range(n_internal):
            o[10 + j] = inner[j]
        rewards[i] = episode.reward(weights[0], weights[1], weights[2], o[4] - yaw, o[5] - pitch, a_tail, a_main)
        terminated[i] = failed or left
        truncated[i] = not terminated[i] and step >= n_steps[i]


_COMPILED = {}


def _stepper(compiled: bool):
    if compiled not in _COMPILED:
        _COMPILED[compiled] = jit(step_lanes) if compiled else step_lanes
    return _COMPILED[compiled]


class TRMSVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` TRMSEnv lanes of an analytic plant stepped together (module docstring); ``kernel``:
    "auto" (compiled where numba is installed) or "python"."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, kernel: str = "auto", **kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError("num_envs", f"must be an integer >= 1; got {num_envs!r}")
        if kernel not in ("auto", "python"):
            raise InputError("kernel", f"must be auto or python; got {kernel!r}")
        self.envs = [TRMSEnv(**kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        if first.scenario.plant.kind != "analytic":
            raise InputError("plant", "the vector environment over lanes takes the analytic plant (make_vector picks)")
        if first.render_mode is not None:
            raise InputError("render_mode", "the vector environment over lanes does not render: use make_vector")
        self.num_envs = num_envs
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self._n_internal = len(first.observation_names) - 10
        self._weights = np.array([first.reward_weights[k] for k in ("yaw", "pitch", "effort")])
        self._step = _stepper(kernel == "auto")
        self._obs = np.zeros((num_envs, len(first.observation_names)))
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._lanes = None

    # ---- the lanes' tables, read from each lane's own episode objects ----
    def _ensure(self, samples: int, line: int, held: int) -> None:
        """Tables at least this long (samples, delay line, held references): grown, the lanes' rows kept."""
        N, z = self.num_envs, np.zeros
        shapes = dict(
            model=((N,), np.int64), P=((N, len(standard.PARAMS)), float), K=((N, 40), float), rest=((N,), float),
            friction=((N,), np.int64), vs=((N,), float), dt=((N,), float), h=((N,), float),
            substeps=((N,), np.int64), limits=((N, 2), float), x=((N, 7), float), n=((N,), np.int64),
            n_steps=((N,), np.int64), bounds=((N, 2), float), stops=((N, 2), float), cond=((N, len(COND)), float),
            noise=((N, 2, samples + 1), float), rate_state=((N, 2, 3), float), line=((N, max(line, 2)), float),
            head=((N,), np.int64), dist=((N, 2, max(samples, 1)), float), ref_table=((2, N, len(REF)), float),
            times=((2, N, max(held, 1)), float), values=((2, N, held + 1), float), held_n=((2, N), np.int64),
            ref_state=((N, 2, 3), float),
        )  # fmt: skip
        L = self._lanes if self._lanes is not None else {}
        for name, (shape, dtype) in shapes.items():
            old = L.get(name)
            if old is not None and all(o >= s for o, s in zip(old.shape, shape)):
                continue
            new = z(tuple(max(s, o) for s, o in zip(shape, old.shape)) if old is not None else shape, dtype=dtype)
            if old is not None:
                new[tuple(slice(0, o) for o in old.shape)] = old
            L[name] = new
        self._lanes = L

    def _load(self, i: int) -> None:
        """Lane i's tables from its environment's episode, just reset."""
        from ..plants.base import substeps

        ep = self.envs[i].episode
        s, plant = ep["scenario"], ep["plant"]
        run = s.run
        self._ensure(run.n_steps, 2 * s.sensors.delay, max(len(r.held[0]) for r in ep["references"]))
        L = self._lanes
        code = getattr(plant, "code", 0)
        L["model"][i] = code
        if code:
            L["K"][i, : len(plant.constants)] = plant.constants
            L["rest"][i] = plant.rest
            L["x"][i, :6] = plant.state
        else:
            L["P"][i] = [getattr(plant.params, k) for k in standard.PARAMS]
            L["friction"][i], L["vs"][i] = standard.FRICTION_CODES[plant.friction], plant.friction_velocity
            L["x"][i] = plant.state
        L["dt"][i], L["h"][i] = run.control_period, run.physics_step
        L["substeps"][i] = substeps(run.control_period, run.physics_step)
        L["limits"][i] = ep["limits"]
        L["n"][i], L["n_steps"][i] = ep["n"], run.n_steps
        L["bounds"][i] = run.max_abs_angle, run.max_abs_rate
        L["stops"][i] = plant.pitch_stops
        L["noise"][i], L["dist"][i], L["line"][i], L["rate_state"][i] = 0.0, 0.0, 0.0, 0.0
        L["cond"][i] = condition_row(s, ep["sensors"], ep["disturbance"], L["noise"][i], L["dist"][i], ep["motors"])
        if ep["sensors"] is not None:
            L["rate_state"][i] = ep["sensors"].states
        if ep["delay"] is not None:
            L["line"][i, : len(ep["delay"].line)], L["head"][i] = ep["delay"].line, ep["delay"].head
        for j, r in enumerate(ep["references"]):
            L["ref_table"][j, i] = r.kernel_row
            if r.constant is not None:  # code -1: its set-point in the offset's column
                L["ref_table"][j, i, 1] = r.constant[0]
            t, v = r.held
            L["times"][j, i, : len(t)], L["values"][j, i, : len(v)], L["held_n"][j, i] = t, v, len(t)
            L["ref_state"][i, j] = r.prefilter

    # ---- the vector environment ----
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise InputError("seed", f"must be an integer or {self.num_envs} of them; got {len(seeds)}")
        for i, (e, s) in enumerate(zip(self.envs, seeds)):
            self._obs[i] = e.reset(seed=s, options=options)[0]
            self._load(i)
        self._autoreset[:] = False
        return self._obs.copy(), {"t": self._lanes["n"] * self._lanes["dt"], "_t": np.ones(self.num_envs, bool)}

    def step(self, actions):
        if self._lanes is None:
            raise RuntimeError("call reset() before step()")
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("actions", f"must be {self.num_envs} pairs (tail, main) in [-1, 1]") from None
        if a.shape != (self.num_envs, 2):
            raise InputError("actions", f"must have shape ({self.num_envs}, 2): (tail, main) per lane; got {a.shape}")
        if not np.isfinite(a).all():
            raise InputError("actions", "must be finite: (tail, main) in [-1, 1] per lane")
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        again = np.flatnonzero(self._autoreset)
        L = self._lanes
        self._step(
            ~self._autoreset, a, L["model"], L["P"], L["K"], L["rest"], L["friction"], L["vs"], L["dt"], L["h"],
            L["substeps"], L["limits"], L["x"], L["n"], L["n_steps"], L["bounds"], L["stops"], L["cond"], L["noise"],
            L["rate_state"], L["line"], L["head"], L["dist"], L["ref_table"], L["times"], L["values"], L["held_n"],
            L["ref_state"], self._weights, self._n_internal, self._obs, rewards, terminated, truncated,
        )  # fmt: skip
        for i in again:  # next-step autoreset: the lane's environment resets, its action is not applied
            self._obs[i] = self.envs[i].reset()[0]
            self._load(i)
        self._autoreset = terminated | truncated
        t = self._lanes["n"] * self._lanes["dt"]
        return self._obs.copy(), rewards, terminated, truncated, {"t": t, "_t": np.ones(self.num_envs, bool)}

    def close(self, **kwargs):
        for e in self.envs:
            e.close()
