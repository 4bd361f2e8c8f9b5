"""The Gymnasium environment's speed against ``simulate``, measured side by side in one run: steps per
second of one environment (random actions; the paper's law as a policy), of the vector environment (8
lanes, lane-steps per second), and of ``simulate`` of the same scenario, on both plants; then 64 analytic
lanes of the vector environment over lanes (envs/lanes.py) against a ``SyncVectorEnv`` of 64 TRMSEnv
(issue 22's target: >= 10 x). Medians of 3.

    .venv/bin/python scripts/env_benchmark.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium
import numpy as np

import smpid_mujoco.envs as envs
from smpid_mujoco.config import override
from smpid_mujoco.engines.loop import simulate


def median_rate(work, steps: int, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        work()
        times.append(time.perf_counter() - t0)
    return steps / statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    args = ap.parse_args()
    n = args.steps
    for plant in ("analytic", "mujoco"):
        bench(plant, n)
    lanes_against_sync(64, 500)


def lanes_against_sync(lanes: int, steps: int) -> None:
    import functools

    from smpid_mujoco.envs.lanes import TRMSVectorEnv

    actions = np.random.default_rng(0).uniform(-1, 1, (steps, lanes, 2))

    def rate(vec) -> float:
        vec.reset(seed=0)
        vec.step(actions[0])  # compiled (or loaded from numba's cache) before timing

        def run():
            for a in actions:
                vec.step(a)

        return median_rate(run, steps * lanes)

    over_lanes = rate(TRMSVectorEnv(lanes, plant="analytic"))
    sync = rate(gymnasium.vector.SyncVectorEnv([functools.partial(envs.TRMSEnv, plant="analytic")] * lanes))
    print(
        f"vector env, {lanes} analytic lanes: over lanes {over_lanes / 1e3:7.1f} k lane-steps/s, SyncVectorEnv "
        f"{sync / 1e3:5.1f} k: {over_lanes / sync:.0f} x (target >= 10 x)"
    )


def bench(plant: str, n: int) -> None:
    env = envs.TRMSEnv(plant=plant)
    env.scenario = override(env.scenario, {"run": {"duration": n * 0.001, "max_abs_angle": 1e3}})
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (n, 2))

    def random_episode():
        env.reset(seed=0)
        for a in actions:
            env.step(a)

    def policy_episode():
        obs, _ = env.reset(seed=0)
        pol = envs.policy("smpid", env)
        for _ in range(n):
            obs, _, terminated, truncated, _ = env.step(pol(obs))
            if terminated or truncated:
                break

    lanes = 8
    vec = gymnasium.make_vec(envs.ENV_ID, num_envs=lanes, vectorization_mode="vector_entry_point", plant=plant)
    for e in vec.envs:
        e.scenario = env.scenario
    vec_actions = rng.uniform(-1, 1, (n // lanes, lanes, 2))

    def vector_steps():
        vec.reset(seed=0)
        for a in vec_actions:
            vec.step(a)

    sim = median_rate(lambda: simulate(env.scenario), n)
    single = median_rate(random_episode, n)
    driven = median_rate(policy_episode, n)
    vector = median_rate(vector_steps, (n // lanes) * lanes)
    print(
        f"{plant:<8} simulate {sim / 1e3:6.1f} k steps/s; env, random actions {single / 1e3:6.1f} k "
        f"({single / sim:.2f} x); env + smpid policy {driven / 1e3:6.1f} k ({driven / sim:.2f} x); "
        f"vector env, {lanes} lanes {vector / 1e3:6.1f} k lane-steps/s ({vector / sim:.2f} x)"
    )
    vec.close()


if __name__ == "__main__":
    main()
