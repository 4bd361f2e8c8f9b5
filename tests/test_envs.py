"""The Gymnasium environment (smpid_mujoco.envs): Gymnasium's own checker on every plant, an episode of
constant actions equal to ``simulate --inputs`` of the same voltages, the paper's law as a policy equal to
``simulate`` (also under the lab's sensors, delay and a disturbance), reset(seed) drawing a campaign's
[vary] reproducibly, vector lanes equal to single episodes, rendering, and bad arguments refused."""

import os
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import smpid_mujoco.envs as envs
from smpid_mujoco.config import override
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.errors import InputError
from smpid_mujoco.inputs import InputSequence

SHORT = {"run": {"duration": 0.3}}


def short(plant: str, **kw):
    env = envs.TRMSEnv(plant=plant, **kw)
    env.scenario = override(env.scenario, SHORT)
    return env


@pytest.mark.parametrize("plant", ["mujoco", "analytic", "rigid"])
def test_gymnasium_s_checker_passes(plant):
    env = gymnasium.make(envs.ENV_ID, plant=plant, max_episode_steps=200)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs) and obs.shape == (len(env.unwrapped.observation_names),)


@pytest.mark.parametrize("plant, model", [("mujoco", None), ("analytic", None), ("analytic", "rotondo2013")])
def test_a_constant_action_episode_is_simulate_of_those_voltages(plant, model):
    env = short(plant, model=model)  # (rotondo2013's motors have limits of their own)
    obs, _ = env.reset(seed=0)
    action = np.array([0.3, 0.6])
    yaw, pitch = [obs[0]], [obs[1]]
    for _ in range(300):
        obs, _, terminated, truncated, info = env.step(action)
        yaw.append(obs[0])
        pitch.append(obs[1])
    assert truncated and not terminated
    u_tail, u_main = info["applied"]
    tail_limit, main_limit = envs.voltage_limits(env.scenario)
    assert (u_tail, u_main) == (0.3 * tail_limit, 0.6 * main_limit)
    seq = InputSequence((0.0,), (u_tail,), (u_main,), source="constant")
    tr = simulate(override(env.scenario, {"run": {"duration": 0.301}}), inputs=seq)
    np.testing.assert_allclose(yaw, tr["yaw"][:301], rtol=0, atol=1e-12)
    np.testing.assert_allclose(pitch, tr["pitch"][:301], rtol=0, atol=1e-12)
    assert np.ptp(pitch) > 1e-4  # the action moved the beam


@pytest.mark.parametrize(
    "plant, conditions, weights",
    [("mujoco", {}, None), ("analytic", {}, None), ("analytic", {}, {"yaw": 2.0, "pitch": 0.5, "effort": 0.1}),
     ("analytic", {"sensors": {"encoder_counts_yaw": 4096, "encoder_counts_pitch": 4096, "noise_yaw": 0.001,
                               "noise_pitch": 0.001, "rate": "filtered", "delay": 1},
                   "disturbance": {"yaw": {"step_time": 0.1, "step_value": 0.002},
                                   "pitch": {"noise_std": 0.001}}}, None)],
)  # fmt: skip
def test_the_papers_law_as_a_policy_is_simulate(plant, conditions, weights):
    """The episode is simulate's run, and its return is simulate's record's: the reward's weights (the
    defaults and others, each error its own axis's weight) on the true errors after each step and the
    commands as fractions of the limits."""
    env = short(plant, reward_weights=weights)
    w = {"yaw": 1.0, "pitch": 1.0, "effort": 0.01, **(weights or {})}
    env.scenario = override(env.scenario, conditions)
    pol = envs.policy("smpid", env)
    obs, _ = env.reset(seed=0)
    yaw, pitch, u, total = [obs[0]], [obs[1]], [], 0.0
    while True:
        action = pol(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        yaw.append(obs[0])
        pitch.append(obs[1])
        u.append(info["applied"])
        total += reward
        if terminated or truncated:
            break
    tr = simulate(env.scenario)
    # the return from simulate's own record (a run one sample longer, to hold the state after the last
    # step): the true errors after each step and the controller's commands as fractions of the limits
    longer = simulate(override(env.scenario, {"run": {"duration": 0.301}}))
    tail_limit, main_limit = envs.voltage_limits(env.scenario)
    m = len(u)
    e_yaw = longer["yaw_ref"][1 : m + 1] - longer["yaw"][1 : m + 1]
    e_pitch = longer["pitch_ref"][1 : m + 1] - longer["pitch"][1 : m + 1]
    cmd = ("u_tail_cmd", "u_main_cmd") if "sensors" in conditions else ("u_tail", "u_main")
    a2 = (longer[cmd[0]][:m] / tail_limit) ** 2 + (longer[cmd[1]][:m] / main_limit) ** 2
    expected = -np.sum(w["yaw"] * e_yaw**2 + w["pitch"] * e_pitch**2 + w["effort"] * a2)
    assert abs(total - expected) < 1e-6 * max(1.0, abs(expected)), (total, expected)
    n = len(tr)
    # the env observes what the controller sees; simulate records the true state and what it saw
    seen = ("yaw_meas", "pitch_meas") if "sensors" in conditions else ("yaw", "pitch")
    np.testing.assert_allclose(yaw[:n], tr[seen[0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(pitch[:n], tr[seen[1]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(u)[:n, 0], tr["u_tail"], rtol=0, atol=1e-12)


RATES = ("exact", "difference", "filtered", "levant", "kalman", "eso")
FEEDFORWARDS = {"gravity_feedforward": True, "cross_reaction_feedforward": True, "friction_feedforward": 0.5,
                "motor_lag_compensation": 0.05}  # fmt: skip


def _policy_episode(env, pol):
    """The true yaw after each step and the applied voltages of an episode driven by ``pol``."""
    obs, _ = env.reset(seed=0)
    yaw, u = [], []
    while True:
        obs, _, terminated, truncated, info = env.step(pol(obs))
        yaw.append(info["state"]["yaw"])
        u.append(info["applied"])
        if terminated or truncated:
            return np.array(yaw), np.array(u)


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("feedforward", [False, True])
def test_a_policy_is_simulate_bit_for_bit_on_every_sensor_observer_and_feedforward(rate, feedforward):
    """lab-rotor's sensors (encoders, noise, one sample of delay) with each rate estimator and observer, the
    feed-forwards off or all on (the observers' disturbance feed-forward too): the episode driven by
    the policy is simulate's run to the bit, for the paper's law and the PID. The observers take the
    commanded accelerations (TRMSEnv.command): advanced with 0, as an agent's voltages leave them, the
    Kalman filter's run differs (the last assertion)."""
    env = envs.TRMSEnv("lab-rotor", plant="analytic")
    s = override(env.scenario, {"run": {"duration": 0.4}, "sensors": {"rate": rate}})
    if feedforward:
        s = override(s, {"controller": FEEDFORWARDS})
        if rate in ("kalman", "eso"):
            on = {"disturbance_feedforward": True}
            s = override(s, {"controller": {"yaw": on, "pitch": on}})
    env.scenario = s
    for kind in ("smpid", "pid"):
        yaw, u = _policy_episode(env, envs.policy(kind, env))
        tr = simulate(override(s, {"controller": {"kind": kind}}))
        n = len(tr)  # a row per step: the state before it and the voltages it applied
        assert n == 400 and len(yaw) == 400
        np.testing.assert_array_equal(yaw[: n - 1], tr["yaw"][1:n])
        np.testing.assert_array_equal(u[:n, 0], tr["u_tail"][:n])
        np.testing.assert_array_equal(u[:n, 1], tr["u_main"][:n])
    if rate == "kalman" and not feedforward:
        pol = envs.policy("pid", env)
        blind = lambda obs: (lambda a: (env.command(0.0, 0.0), a)[1])(pol(obs))  # noqa: E731
        yaw_blind, _ = _policy_episode(env, blind)
        assert np.max(np.abs(yaw_blind - yaw)) > 1e-6  # the observer's input is not a detail


@pytest.mark.parametrize("model", ["standard", "tastemirov2017"])
def test_a_policy_is_simulate_bit_for_bit_on_mujoco_and_an_identified_belief(model):
    """The MuJoCo plant with the Kalman filter and its disturbance feed-forward, the controller believing
    the standard or an identified model (whose actuation measures the rotors from the body state)."""
    env = envs.TRMSEnv("lab-rotor", plant="mujoco")
    on = {"disturbance_feedforward": True}
    env.scenario = override(env.scenario, {"run": {"duration": 0.3}, "controller": {"model": {"name": model},
                            "friction_feedforward": 0.0, "yaw": on, "pitch": on}})  # fmt: skip
    yaw, u = _policy_episode(env, envs.policy("smpid", env))
    tr = simulate(override(env.scenario, {"controller": {"kind": "smpid"}}))
    np.testing.assert_array_equal(yaw[:299], tr["yaw"][1:300])
    np.testing.assert_array_equal(u[:300], np.column_stack([tr["u_tail"], tr["u_main"]])[:300])


def test_a_policy_is_refused_on_an_environment_it_was_not_made_for():
    """Made from a scenario it must be bound; bound, it refuses an environment of another scenario (the
    field named) and another environment's observation."""
    env = short("analytic")
    obs, _ = env.reset(seed=0)
    unbound = envs.policy("smpid", "paper-rotor")  # the MuJoCo plant by default
    with pytest.raises(InputError, match="policy: is bound to no environment"):
        unbound(obs)
    with pytest.raises(InputError, match="policy: was made for another environment: plant.kind differs"):
        unbound.bind(env)
    with pytest.raises(InputError, match="policy: was made for another environment: run.duration differs"):
        envs.policy("smpid", env.scenario).bind(gymnasium.make(envs.ENV_ID, plant="analytic"))
    pol = envs.policy("smpid", env.scenario).bind(short("analytic"))
    with pytest.raises(InputError, match="not its environment's latest"):
        pol(obs)  # the other env was not reset: no observation of its own yet
    other = envs.TRMSEnv(plant="analytic")
    other_obs, _ = other.reset(seed=0)
    pol = envs.policy("smpid", other)
    env.step(envs.policy("smpid", env)(obs))
    with pytest.raises(InputError, match="not its environment's latest"):
        pol(env.last_observation)
    with pytest.raises(InputError, match="policy: takes no plant with an environment"):
        envs.policy("smpid", env, plant="mujoco")


def test_info_hands_the_agent_nothing_of_the_drawn_plant_unless_asked():
    """A randomised reset's info has the true state and the time only; privileged=("drawn",) or
    ("scenario",) adds what was drawn, each by name; anything else is refused."""
    vary = {"vary": {"params": {"I1": {"relative": 0.2}}}}
    _, info = short("analytic", randomize=vary).reset(seed=1)
    assert set(info) == {"state", "t"}
    _, info = short("analytic", randomize=vary, privileged=("drawn",)).reset(seed=1)
    assert set(info) == {"state", "t", "drawn"} and "params.I1" in info["drawn"]
    for bad in ("drawn", ("params",)):
        with pytest.raises(InputError, match="privileged: must be a tuple of names from scenario, drawn"):
            envs.TRMSEnv(plant="analytic", privileged=bad)


def test_a_path_scenario_and_draws_that_break_a_rule_are_taken():
    """E24: a pathlib.Path names a scenario file as a string does. E25: a normal draw of I1 that breaks its
    rule (I1 > 0) is drawn again: every reset of 40 seeds succeeds and each episode's I1 is positive."""
    import pathlib

    from smpid_mujoco.resources import scenario_files

    path = pathlib.Path(str(scenario_files()["trms-rotor"]))
    assert envs.TRMSEnv(path, plant="analytic").scenario == envs.TRMSEnv("trms-rotor", plant="analytic").scenario
    vary = {"vary": {"params": {"I1": {"normal": [0.068, 0.05]}}}}
    env = envs.TRMSEnv(plant="analytic", randomize=vary, privileged=("drawn",))
    drawn = [env.reset(seed=k)[1]["drawn"]["params.I1"] for k in range(40)]
    assert min(drawn) > 0.0 and len(set(drawn)) == 40


def test_reset_seed_draws_the_campaign_reproducibly():
    vary = {"vary": {"params": {"I1": {"relative": 0.2}}, "initial": {"pitch": {"uniform": [-0.1, 0.1]}}}}
    a, b = (short("analytic", randomize=vary, privileged=("drawn", "scenario")) for _ in range(2))
    oa, ia = a.reset(seed=7)
    ob, ib = b.reset(seed=7)
    assert ia["drawn"] == ib["drawn"] and np.array_equal(oa, ob)
    assert ia["scenario"].params.I1 == ia["drawn"]["params.I1"] != a.scenario.params.I1
    assert ia["scenario"].initial.pitch == ia["drawn"]["initial.pitch"] == oa[1]
    _, ic = a.reset(seed=8)
    assert ic["drawn"] != ia["drawn"]
    _, again = a.reset(seed=7)
    assert again["drawn"] == ia["drawn"]


def test_vector_lanes_are_single_episodes():
    vec = gymnasium.make_vec(envs.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", plant="analytic")
    obs, _ = vec.reset(seed=[3, 4])
    singles = [envs.TRMSEnv(plant="analytic") for _ in range(2)]
    for i, (e, seed) in enumerate(zip(singles, (3, 4))):
        np.testing.assert_array_equal(obs[i], e.reset(seed=seed)[0])
    rng = np.random.default_rng(0)
    for _ in range(50):
        actions = rng.uniform(-1, 1, (2, 2))
        obs, rewards, _, _, _ = vec.step(actions)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r
    vec.close()


def _lanes_against_singles(vec, singles, seed: int, steps: int) -> int:
    """Drive the vector environment and the single environments with the same random actions (beyond the
    limits too), the singles reset by hand where the vector autoresets (Gymnasium's next step): every
    observation, reward, terminated and truncated equal. Returns how many episodes ended."""
    obs, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(obs[i], e.reset(seed=seed + i)[0])
    rng = np.random.default_rng(seed)
    autoreset = np.zeros(len(singles), dtype=bool)
    ended = 0
    for k in range(steps):
        actions = rng.uniform(-1.2, 1.2, (len(singles), 2))
        obs, rewards, terminated, truncated, _ = vec.step(actions)
        for i, e in enumerate(singles):
            if autoreset[i]:
                o, r, te, tr = e.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(actions[i])
            np.testing.assert_array_equal(obs[i], o, err_msg=f"step {k}, lane {i}")
            assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr), (k, i)
        autoreset = terminated | truncated
        ended += int(autoreset.sum())
    return ended


LANE_SCENARIOS = {
    "paper-rotor": ("paper-rotor", []),
    "lab-sensors+delay+square": ("lab", [{"run": {"duration": 0.1}}]),
    "tastemirov+levant+disturbance+sine": (
        "trms-rotor-models",
        [
            {
                "run": {"duration": 0.15, "max_abs_rate": 0.5},
                "sensors": {"noise_yaw": 1e-3, "rate": "levant", "delay": 2},
                "disturbance": {"yaw": {"noise_std": 1e-3}},
                "reference": {"pitch": {"waveform": "sine", "prefilter": 2.0}},
            }
        ],
    ),  # fmt: skip
    "rotondo2013": ("trms-rotor-models", [{"plant": {"model": "rotondo2013"}, "run": {"duration": 0.12}}]),
}


@pytest.mark.parametrize("kernel", ["python", "auto"])
@pytest.mark.parametrize("name", LANE_SCENARIOS)
def test_the_vector_environment_over_lanes_is_single_episodes_with_autoreset(name, kernel):
    """TRMSVectorEnv (one compiled call per step) against four single environments: the same observations,
    rewards and episode ends bit for bit, through episode ends (truncated, and terminated by the bounds),
    Gymnasium's next-step autoreset, sensors, delay, disturbances, waveforms and every model."""
    from smpid_mujoco.envs.lanes import TRMSVectorEnv
    from smpid_mujoco.scenarios import load

    base, changes = LANE_SCENARIOS[name]
    scenario = load(base, [{"plant": {"kind": "analytic", "actuation": "rotor"}}, *changes])
    vec = TRMSVectorEnv(4, kernel=kernel, scenario=scenario, plant="analytic")
    singles = [envs.TRMSEnv(scenario=scenario, plant="analytic") for _ in range(4)]
    ended = _lanes_against_singles(vec, singles, 10, 300)
    if name != "paper-rotor":
        assert ended >= 4  # every lane reached an episode end and was reset
    assert isinstance(gymnasium.make_vec(envs.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                                         plant="analytic").unwrapped, TRMSVectorEnv)  # fmt: skip


def test_the_vector_environment_refuses_bad_actions_and_seeds():
    from smpid_mujoco.envs.lanes import TRMSVectorEnv

    vec = TRMSVectorEnv(3, plant="analytic")
    vec.reset(seed=1)
    for bad, says in (([[0.0, 0.0]] * 2, "shape"), ([[np.nan, 0.0]] * 3, "finite"), ("x", "actions")):
        with pytest.raises(InputError, match=says):
            vec.step(bad)
    with pytest.raises(InputError, match="seed"):
        vec.reset(seed=[1, 2])
    with pytest.raises(InputError, match="num_envs"):
        TRMSVectorEnv(0, plant="analytic")
    assert isinstance(envs.make_vector(2, plant="mujoco"), gymnasium.vector.SyncVectorEnv)


def test_rendering_makes_frames_or_says_what_is_missing(tmp_path):
    try:
        env = envs.TRMSEnv(plant="analytic", render_mode="rgb_array", width=64, height=48)
    except InputError as exc:  # no OpenGL context on this machine: the error names what would give one
        assert "MUJOCO_GL" in str(exc) and "egl" in str(exc) and "osmesa" in str(exc)
    else:
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
        env.close()
    env = short("analytic", render_mode="rerun", recording=str(tmp_path / "ep-{episode}.rrd"))
    env.reset(seed=0)
    for _ in range(300):
        env.step(np.array([0.1, 0.5]))
    assert (tmp_path / "ep-000.rrd").stat().st_size > 1000  # written when the episode ended


CHECK_IN_A_FRESH_PROCESS = """
import sys, warnings
for name in sys.argv[1:]:
    __import__(name)
import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env
warnings.simplefilter("ignore")
for plant in ("mujoco", "analytic", "rigid"):
    env = gymnasium.make("smpid_mujoco.envs:smpid_mujoco/TRMS-v0", plant=plant, render_mode="rgb_array",
                         width=96, height=72)
    check_env(env.unwrapped)
    env.reset(seed=0)
    level = env.render()
    for _ in range(300):  # both motors at full voltage for 0.3 s: the beam turns and lifts
        env.step(np.ones(2))
    turned = env.render()
    floor = level[-18:].reshape(-1, 3).mean(axis=0)
    print(plant, level.shape, level.dtype, int(np.abs(level.astype(int) - turned).sum() > 0),
          " ".join(f"{v:.0f}" for v in floor))
"""


@pytest.mark.parametrize("first", [[], ["pyarrow"], ["mujoco"], ["mujoco", "pyarrow"], ["rerun", "mujoco"]])
def test_the_checker_and_frames_pass_headless_whatever_was_imported_first(first):
    """A fresh process with no display, mujoco (or pyarrow, or rerun) imported before the environment,
    MUJOCO_GL unset: Gymnasium's checker with its render check on every plant (the environment made by
    Gymnasium's "module:id" form, which imports smpid_mujoco.envs itself), and lit frames that follow the beam —
    the floor under the scene's lights is a lit blue-grey checker (RGB about 40, 60, 80), not black."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    out = subprocess.run([sys.executable, "-c", CHECK_IN_A_FRESH_PROCESS, *first], env=env, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.split("\n")
    for plant, line in zip(("mujoco", "analytic", "rigid"), lines):
        name, shape, dtype, moved, *floor = line.replace(", ", ",").split()
        assert (name, shape, dtype, moved) == (plant, "(72,96,3)", "uint8", "1"), line
        r, g, b = (float(v) for v in floor)
        assert 15 < r < g < b < 200, line  # blue-grey, lit


def test_without_any_opengl_the_error_says_what_to_install():
    """MUJOCO_GL names a backend whose library is missing (or not one at all): one clear InputError."""
    code = (
        "from smpid_mujoco.envs import TRMSEnv\n"
        "from smpid_mujoco.errors import InputError\n"
        "try:\n"
        "    TRMSEnv(plant='analytic', render_mode='rgb_array')\n"
        "except InputError as exc:\n"
        "    print(exc)\n"
    )
    import ctypes.util

    if ctypes.util.find_library("OSMesa") is not None:
        pytest.skip("this machine has OSMesa: MUJOCO_GL=osmesa renders")
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}  # an earlier EGL camera set it
    env["MUJOCO_GL"] = "osmesa"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.startswith("render_mode: 'rgb_array' needs an OpenGL context: MUJOCO_GL=osmesa needs libOSMesa")
    assert out.stdout.count("\n") == 1 and "libosmesa6" in out.stdout and out.stderr == "", out


@pytest.mark.parametrize(
    "kwargs, says",
    [({"plant": "nope"}, "plant"), ({"actuation": "torque"}, "rotor"), ({"plant": "second-order"}, "second-order"),
     ({"reward_weights": {"speed": 1.0}}, "unknown weight"), ({"reward_weights": {"yaw": -1}}, ">= 0"),
     ({"render_mode": "human"}, "render_mode"), ({"randomize": {"grid": {}}}, "[vary]"),
     ({"scenario": "no-such"}, "unknown scenario")],
)  # fmt: skip
def test_bad_arguments_are_a_clear_error(kwargs, says):
    with pytest.raises(InputError, match=None) as exc:
        envs.TRMSEnv(**kwargs)
    assert says in str(exc.value)
    with pytest.raises(InputError):
        envs.policy("nope")


@pytest.mark.parametrize(
    "action, says",
    [([np.nan, 0.0], "must be finite"), ([0.0, np.inf], "must be finite"), ([0.1, 0.2, 0.3], "shape (3,)"),
     (np.zeros((2, 2)), "shape (2, 2)"), ("ab", "2 numbers")],
)  # fmt: skip
def test_a_nan_or_wrong_shaped_action_is_refused_and_nothing_is_applied(action, says):
    env = short("analytic")
    obs, _ = env.reset(seed=0)
    with pytest.raises(InputError) as exc:
        env.step(action)
    assert str(exc.value).startswith("action: ") and says in str(exc.value)
    again, *_ = env.step(np.zeros(2))  # the refused action moved nothing: one step from the start
    reference, _ = env.reset(seed=0)
    assert env._n == 0 and np.array_equal(obs, reference)
    first, *_ = env.step(np.zeros(2))
    np.testing.assert_array_equal(again, first)


def test_each_reference_rate_in_the_observation_is_the_derivative_of_its_reference():
    """Yaw follows a sine, pitch a slower sine of another amplitude: each observed reference rate is the
    time derivative of that axis's observed reference (central differences, O(h^2) = 1e-7 here), and
    each acceleration the derivative of its rate."""
    sets = {"reference": {"yaw": {"waveform": "sine", "amplitude": 0.2, "period": 2.0},
                          "pitch": {"waveform": "sine", "amplitude": 0.1, "period": 5.0, "offset": 0.1}},
            "run": {"duration": 1.0}}  # fmt: skip
    env = envs.TRMSEnv(plant="analytic", scenario=override(envs.TRMSEnv(plant="analytic").scenario, sets))
    names = env.observation_names
    obs = [env.reset(seed=0)[0]]
    for _ in range(400):
        obs.append(env.step(np.zeros(2))[0])
    o = np.array(obs)
    h = env.scenario.run.control_period
    for axis, amplitude, period in (("yaw", 0.2, 2.0), ("pitch", 0.1, 5.0)):
        ref, rate, acc = (o[:, names.index(f"{axis}_ref{k}")] for k in ("", "_rate", "_acc"))
        np.testing.assert_allclose((ref[2:] - ref[:-2]) / (2 * h), rate[1:-1], atol=1e-6, err_msg=axis)
        np.testing.assert_allclose((rate[2:] - rate[:-2]) / (2 * h), acc[1:-1], atol=1e-4, err_msg=axis)
        assert np.max(np.abs(rate)) == pytest.approx(2 * np.pi / period * amplitude, rel=1e-3)


def test_the_documented_snippet_prints_what_the_page_says(capsys):
    """docs/gymnasium.md's example, run as printed (its random policy seeded): the two lines it shows."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "gymnasium.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    exec(compile(code, "docs/gymnasium.md", "exec"), {})
    printed = capsys.readouterr().out.strip().splitlines()
    shown = re.findall(r"`((?:smpid|random): return [^`]+)`", " ".join(text.split()))
    assert printed == shown[:2], (printed, shown)
