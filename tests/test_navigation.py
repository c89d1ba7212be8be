"""Navigation dynamics, rewards and the Gymnasium env (SPEC.md section 1).

Expected values are recomputed here from SPEC.md section 1's formulas, independently of
``dgcrl_ref.envs.navigation``.
"""
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref.envs import NAVIGATION_IDS
from dgcrl_ref.envs.navigation import NavigationEnv, navigation_step
from dgcrl_ref.envs.tasks import DEFAULT_TASKS, sample_tasks

VERSIONS = (1, 2, 3)
VARIANTS = ("authors", "llirl", "paper-text")
RADII = (0.1, 0.15, 0.2)
STARTS = {1: (0.0, 0.0), 2: (-0.5, -0.5), 3: (0.0, 0.0)}

# Method page section 2: reward of each variant as a function of d, ||a~||^2 and [blocked].
EXPECTED_REWARD = {
    ("authors", 1): lambda d, a2, b: -d - 0.01 * a2,
    ("authors", 2): lambda d, a2, b: -d - 0.01 * a2 - 0.1 * b,
    ("authors", 3): lambda d, a2, b: -d - 0.1 * b,
    ("llirl", 1): lambda d, a2, b: -d - 0.01 * a2,
    ("llirl", 2): lambda d, a2, b: -d - 0.01 * a2,
    ("llirl", 3): lambda d, a2, b: -d - 0.01 * a2 - 0.1 * b,
    ("paper-text", 1): lambda d, a2, b: -(d**2) - 0.01 * a2,
    ("paper-text", 2): lambda d, a2, b: -(d**2) - 0.01 * a2 - 0.1 * b,
    ("paper-text", 3): lambda d, a2, b: -(d**2) - 0.1 * b,
}


def layout(version, task):
    """(goal, [(centre, radius), ...]) of a flat task, per SPEC.md section 1's layout."""
    task = [float(x) for x in task]
    centres = [] if version == 1 else [task[2 * j : 2 * j + 2] for j in range(3)]
    g = task[0:2] if version == 1 else (0.5, 0.5) if version == 2 else task[6:8]
    return g, list(zip(centres, RADII))


def reference_step(version, variant, task, s, a):
    """Scalar re-implementation: (s', r, terminated, blocked)."""
    g, discs = layout(version, task)
    a = [min(max(x, -0.1), 0.1) for x in a]
    p = (s[0] + a[0], s[1] + a[1])
    blocked = any(math.hypot(p[0] - c[0], p[1] - c[1]) <= r for c, r in discs)
    s2 = tuple(s) if blocked else p
    d = math.hypot(s2[0] - g[0], s2[1] - g[1])
    r = EXPECTED_REWARD[variant, version](d, a[0] ** 2 + a[1] ** 2, blocked)
    return s2, r, abs(s2[0] - g[0]) < 0.01 and abs(s2[1] - g[1]) < 0.01, blocked


coordinate = st.one_of(
    st.floats(-0.3, 0.3),
    st.floats(-1e9, 1e9),  # huge values are clipped to 0.1
    st.sampled_from([0.0, 0.1, -0.1, math.inf, -math.inf]),
)
action = st.tuples(coordinate, coordinate)
versions = st.sampled_from(VERSIONS)
variants = st.sampled_from(VARIANTS)
task_seeds = st.integers(0, 2**32 - 1)


def env_for(version, variant, seed):
    env = NavigationEnv(version, reward=variant, task=sample_tasks(version, 1, seed)[0])
    env.reset()
    return env


@given(versions, variants, task_seeds, st.lists(action, min_size=1, max_size=40))
def test_rollout_matches_formulas_and_never_enters_a_puddle(version, variant, seed, actions):
    env = env_for(version, variant, seed)
    _, discs = layout(version, env.task)
    s = STARTS[version]
    for a in actions:
        obs, r, terminated, truncated, info = env.step(np.array(a))
        s2, r_ref, term_ref, blocked_ref = reference_step(version, variant, env.task, s, a)
        assert obs.dtype == np.float64 and obs.shape == (2,)
        np.testing.assert_allclose(obs, s2, rtol=0, atol=1e-15)
        assert r == pytest.approx(r_ref, rel=1e-12, abs=1e-15)
        assert (terminated, info["blocked"], truncated) == (term_ref, blocked_ref, False)
        d = math.dist(obs, layout(version, env.task)[0])
        assert info["distance"] == pytest.approx(d, rel=1e-12)
        if info["blocked"]:
            assert tuple(obs) == tuple(s)  # bounced back: exactly where it was
        for c, radius in discs:  # never strictly inside (beyond round-off)
            assert math.hypot(obs[0] - c[0], obs[1] - c[1]) > radius - 1e-12
        s = tuple(obs)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("version", (2, 3))
def test_blocked_step_stays_and_is_penalised_per_variant(version, variant):
    task = np.array(DEFAULT_TASKS[version], dtype=float)
    centre = task[4:6]  # puddle 3, radius 0.2
    s = centre + np.array([0.25, 0.0])  # 0.05 outside the disc
    a = np.array([-5.0, 0.0])  # clipped to -0.1: lands 0.15 from the centre, inside
    result = navigation_step(version, variant, task, s[None], a[None])
    assert result.blocked[0] and np.array_equal(result.next_states[0], s)
    g = (0.5, 0.5)
    d = math.dist(s, g)
    assert result.rewards[0] == pytest.approx(EXPECTED_REWARD[variant, version](d, 0.01, True), rel=1e-12)


@given(versions, task_seeds, st.tuples(st.floats(-0.03, 0.03), st.floats(-0.03, 0.03)))
def test_termination_is_the_box_around_the_goal(version, seed, offset):
    task = sample_tasks(version, 1, seed)[0]
    g = np.array(layout(version, task)[0])
    s = g - np.array(offset)
    result = navigation_step(version, "authors", task, s[None], np.zeros((1, 2)))
    dx, dy = result.next_states[0] - g
    assert result.terminated[0] == (abs(dx) < 0.01 and abs(dy) < 0.01)


def test_reaching_the_goal_terminates():
    env = NavigationEnv(1, task=(0.25, 0.25))
    env.reset()
    flags = [env.step(np.array(a))[2] for a in ([0.1, 0.1], [0.1, 0.1], [0.05, 0.05])]
    assert flags == [False, False, True]


@given(versions, variants, task_seeds, st.integers(1, 6), st.integers(1, 25), task_seeds)
def test_step_batch_equals_step_one_by_one(version, variant, seed, n, length, action_seed):
    env = env_for(version, variant, seed)
    rng = np.random.default_rng(action_seed)
    actions = rng.uniform(-0.3, 0.3, size=(length, n, 2))
    states = env.unwrapped.initial_states(n)
    batched = []
    for t in range(length):
        states, rewards, terminated, info = env.step_batch(states, actions[t])
        batched.append((states, rewards, terminated, info["blocked"], info["distance"]))
    for i in range(n):
        env.reset()
        for t in range(length):
            obs, r, term, _, info = env.step(actions[t, i])
            assert np.array_equal(obs, batched[t][0][i])
            assert (r, term, info["blocked"], info["distance"]) == tuple(x[i] for x in batched[t][1:])


def test_step_batch_leaves_env_state_alone_and_refuses_bad_input():
    env = NavigationEnv(3)
    start, _ = env.reset()
    env.step_batch(env.initial_states(4), np.full((4, 2), 0.1))
    assert np.array_equal(env.step(np.zeros(2))[0], start)
    with pytest.raises(ValueError, match="shape"):
        env.step_batch(np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0.0]))


def test_reset_is_deterministic_and_options_set_the_task():
    env = NavigationEnv(3)
    np.testing.assert_array_equal(env.task, DEFAULT_TASKS[3])
    task = sample_tasks(3, 1, seed=7)[0]
    obs, info = env.reset(seed=123, options={"task": task})
    np.testing.assert_array_equal(obs, [0.0, 0.0])
    np.testing.assert_array_equal(env.task, task)
    assert info["distance"] == pytest.approx(math.hypot(*task[6:8]))
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"goal": (0.1, 0.1)})


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"version": 4}, "version"),
        ({"version": 1, "reward": "paper"}, "reward variant"),
        ({"version": 1, "task": (0.1,)}, "2 numbers"),
        ({"version": 3, "task": (0.0, 0.0, 0.4, 0.4, -0.4, -0.4, 0.3, 0.3)}, "start"),
    ],
)
def test_constructor_refuses_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        NavigationEnv(**kwargs)


def test_set_task_refuses_goal_in_puddle():
    env = NavigationEnv(2)
    with pytest.raises(ValueError, match="goal"):
        env.set_task((0.0, 0.0, 0.5, 0.55, -0.4, 0.4))


@pytest.mark.parametrize("version", VERSIONS)
def test_check_env_passes_without_warnings(version):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(NAVIGATION_IDS[version])
        check_env(env.unwrapped)
        check_env(env)
        env.reset(seed=0)
        env.step(env.action_space.sample())  # runs the PassiveEnvChecker wrapper's checks
    # check_env on a wrapped env always says it is wrapped; nothing else may be reported.
    assert [str(w.message) for w in caught if "different from the unwrapped" not in str(w.message)] == []


@pytest.mark.parametrize("version", VERSIONS)
def test_time_limit_truncates_at_100(version):
    env = gym.make(NAVIGATION_IDS[version])
    env.reset()
    flags = [env.step(np.zeros(2))[2:4] for _ in range(100)]
    assert flags[:99] == [(False, False)] * 99 and flags[99] == (False, True)

