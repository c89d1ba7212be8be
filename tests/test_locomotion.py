"""Target-velocity locomotion environments (SPEC.md section 1) on the Gymnasium v5 bodies."""
import re
import sys
import warnings

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="MuJoCo not installed: pip install -c lock.txt -e '.[mujoco]'")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import dgcrl_ref.envs  # noqa: E402,F401  (registers the ids)
from dgcrl_ref.envs import (
    HORIZON,  # noqa: E402
    locomotion,  # noqa: E402
)
from dgcrl_ref.envs.locomotion import BODIES, MujocoWarning, sample_velocity_tasks  # noqa: E402

ENV_IDS = {
    "hopper": "dgcrl_ref/HopperVel-v0",
    "half-cheetah": "dgcrl_ref/HalfCheetahVel-v0",
    "ant": "dgcrl_ref/AntVel-v0",
}
STOCK_IDS = {"hopper": "Hopper-v5", "half-cheetah": "HalfCheetah-v5", "ant": "Ant-v5"}
SHAPES = {"hopper": (11, 3), "half-cheetah": (17, 6), "ant": (105, 8)}  # Gymnasium v5 docs
INFINITE_BOUNDS = re.compile(r"observation space (minimum|maximum) value is -?infinity")
"""The only check_env remarks, made on Gymnasium's own v5 bodies too (unbounded observations)."""


def _actions(env, n, seed):
    rng = np.random.default_rng(seed)
    space = env.action_space
    return rng.uniform(space.low, space.high, size=(n, *space.shape)).astype(space.dtype)


def _rollout(env, actions, **reset_kwargs):
    """Observations (reset's first), rewards and (terminated, truncated) flags of a replay."""
    observation, _ = env.reset(**reset_kwargs)
    observations, rewards, flags = [observation], [], []
    for action in actions:
        observation, reward, terminated, truncated, _ = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        flags.append((terminated, truncated))
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), flags


@pytest.mark.parametrize("body", ENV_IDS)
def test_check_env_and_spaces(body):
    env = gym.make(ENV_IDS[body])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert all(INFINITE_BOUNDS.search(str(w.message)) for w in caught), [str(w.message) for w in caught]
    assert (env.observation_space.shape[0], env.action_space.shape[0]) == SHAPES[body]
    assert env.spec.max_episode_steps == HORIZON


@pytest.mark.parametrize("body", ENV_IDS)
def test_reward_is_the_velocity_formula(body):
    spec = BODIES[body]
    env = gym.make(ENV_IDS[body])
    target = sample_velocity_tasks(body, 1, seed=3)[0]
    env.reset(options={"task": target})
    for action in _actions(env, 30, seed=1):
        _, reward, terminated, _, info = env.step(action)
        error = abs(info["x_velocity"] - target[0])
        assert reward == spec.alive_bonus - spec.error_weight * error
        assert info["velocity_error"] == error and info["target_velocity"] == target[0]
        assert info["ctrl_cost"] == -info["reward_ctrl"] >= 0
        assert ("contact_cost" in info) == (body == "ant")
        if terminated:
            break


@pytest.mark.parametrize("body", ENV_IDS)
def test_open_loop_replay_is_bit_identical(body):
    first = gym.make(ENV_IDS[body])
    actions = _actions(first, HORIZON, seed=7)
    task = {"task": np.array([BODIES[body].high])}
    obs, rewards, flags = _rollout(first, actions, seed=0, options=task)
    again = _rollout(first, actions, seed=123, options=task)  # same instance, another seed
    fresh = _rollout(gym.make(ENV_IDS[body]), actions, options=task)  # fresh instance, no seed
    for other_obs, other_rewards, other_flags in (again, fresh):
        np.testing.assert_array_equal(other_obs, obs)
        np.testing.assert_array_equal(other_rewards, rewards)
        assert other_flags == flags


def test_half_cheetah_never_terminates_and_time_limit_truncates():
    env = gym.make(ENV_IDS["half-cheetah"])
    _, _, flags = _rollout(env, _actions(env, HORIZON + 10, seed=2), seed=0)
    assert flags == [(False, False)] * (HORIZON - 1) + [(False, True)]


def test_time_limit_truncates_a_healthy_ant():
    env = gym.make(ENV_IDS["ant"])
    zeros = np.zeros((HORIZON + 10, *env.action_space.shape), dtype=env.action_space.dtype)
    _, _, flags = _rollout(env, zeros, seed=0)
    assert flags == [(False, False)] * (HORIZON - 1) + [(False, True)]


UNHEALTHY = {"hopper": (2, 0.5), "ant": (2, 1.5)}
"""(qpos index, value) outside Gymnasium's healthy range: hopper torso angle > 0.2, ant z > 1."""


@pytest.mark.parametrize("body", UNHEALTHY)
def test_termination_matches_gymnasium(body):
    ours = gym.make(ENV_IDS[body])
    stock = gym.make(STOCK_IDS[body], reset_noise_scale=0.0)
    actions = _actions(ours, HORIZON, seed=5)
    obs, _, flags = _rollout(ours, actions, seed=0)
    stock_obs, _, stock_flags = _rollout(stock, actions, seed=0)
    np.testing.assert_array_equal(obs, stock_obs)
    assert [terminated for terminated, _ in flags] == [terminated for terminated, _ in stock_flags]
    assert flags[-1][0] == (body == "hopper")  # random actions topple the hopper, not the ant
    index, value = UNHEALTHY[body]
    for env in (ours, stock):
        env.reset(seed=0)
        qpos = env.unwrapped.init_qpos.copy()
        qpos[index] = value
        env.unwrapped.set_state(qpos, env.unwrapped.init_qvel)
    _, _, terminated, _, _ = ours.step(actions[0])
    _, _, stock_terminated, _, _ = stock.step(actions[0])
    assert terminated and stock_terminated and not ours.unwrapped.is_healthy


def test_tasks_set_validated_and_fixed_initial_state():
    env = gym.make(ENV_IDS["hopper"])
    first, info = env.reset(seed=0, options={"task": [0.25]})
    assert info["target_velocity"] == 0.25
    np.testing.assert_array_equal(env.unwrapped.task, [0.25])
    np.testing.assert_array_equal(env.reset(seed=99)[0], first)  # zero reset noise
    np.testing.assert_array_equal(env.unwrapped.task, [0.25])  # a plain reset keeps the task
    for bad in (0.5, [0.1, 0.2], [np.nan], [np.inf], [[0.5]]):
        with pytest.raises(ValueError, match="length-1"):
            env.unwrapped.set_task(bad)
    with pytest.warns(UserWarning, match="outside the hopper range"):
        env.unwrapped.set_task([1.5])
    np.testing.assert_array_equal(env.unwrapped.task, [1.5])


@pytest.mark.parametrize("body", BODIES)
def test_sample_velocity_tasks(body):
    tasks = sample_velocity_tasks(body, 200, seed=11)
    assert tasks.shape == (200, 1)
    assert (tasks >= BODIES[body].low).all() and (tasks <= BODIES[body].high).all()
    np.testing.assert_array_equal(sample_velocity_tasks(body, 200, seed=11), tasks)
    assert not np.array_equal(sample_velocity_tasks(body, 200, seed=12), tasks)


def test_sample_velocity_tasks_refuses_unknown_bodies():
    with pytest.raises(ValueError, match="unknown body"):
        sample_velocity_tasks("walker", 3, seed=0)


@pytest.mark.parametrize("body", ENV_IDS)
def test_make_is_quiet(body, capfd):
    """The settotalmass deprecation MuJoCo prints for half_cheetah.xml is gone."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym.make(ENV_IDS[body]).reset(seed=0)
    assert [str(w.message) for w in caught] == []
    assert "settotalmass" not in capfd.readouterr().err
    assert mujoco.get_mju_user_warning() is None  # MuJoCo's default handler is back


def test_other_warnings_get_through_make(monkeypatch):
    original = MujocoEnv._initialize_simulation

    def noisy_initialize(self):
        model, data = original(self)
        warnings.warn("some other deprecation", DeprecationWarning)
        broken = mujoco.MjData(model)
        broken.qpos[0] = np.nan
        mujoco.mj_checkPos(model, broken)  # a MuJoCo C warning
        return model, data

    monkeypatch.setattr(MujocoEnv, "_initialize_simulation", noisy_initialize)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym.make(ENV_IDS["half-cheetah"])
    messages = [(w.category, str(w.message)) for w in caught]
    assert (DeprecationWarning, "some other deprecation") in messages
    assert any(category is MujocoWarning and "QPOS" in text for category, text in messages)
    assert not any("settotalmass" in text for _, text in messages)


def test_a_user_mujoco_warning_handler_is_left_alone():
    received = []
    mujoco.set_mju_user_warning(received.append)
    try:
        gym.make(ENV_IDS["half-cheetah"])
    finally:
        mujoco.set_mju_user_warning(None)
    assert any("settotalmass" in message for message in received)


def test_missing_mujoco_says_how_to_install(monkeypatch):
    """Simulate an environment without MuJoCo: a fresh import of our module finds none."""
    for name in [n for n in sys.modules if n.startswith("gymnasium.envs.mujoco")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now raises ImportError
    monkeypatch.delitem(sys.modules, locomotion.__name__)
    monkeypatch.setattr(dgcrl_ref.envs, "locomotion", locomotion)  # restored after the re-import
    with pytest.raises(ImportError, match=re.escape("pip install -c lock.txt -e '.[mujoco]'")):
        gym.make(ENV_IDS["half-cheetah"])
    reloaded = sys.modules[locomotion.__name__]
    assert reloaded is not locomotion and reloaded.sample_velocity_tasks("ant", 2, seed=0).shape == (2, 1)
