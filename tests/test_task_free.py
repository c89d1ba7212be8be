"""Replays recorded once and scored on many tasks (dgcrl_ref.task_free): the same returns, to the
bit, as replaying on each task, on every shipped MuJoCo set and a grown repository."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TransformReward

pytest.importorskip("mujoco", reason="MuJoCo not installed: pip install -c lock.txt -e '.[mujoco]'")

from dgcrl_ref import task_free  # noqa: E402
from dgcrl_ref.config import resolve_config  # noqa: E402
from dgcrl_ref.curriculum import evaluate_agent, evaluate_on_tasks  # noqa: E402
from dgcrl_ref.initial_demos import SHIPPED_SETS, measure_quality, shipped_demos_dir  # noqa: E402
from dgcrl_ref.io import load_npz  # noqa: E402
from dgcrl_ref.presets import EVALUATION_TASK_SEED, get_preset  # noqa: E402
from dgcrl_ref.repository import Repository  # noqa: E402
from dgcrl_ref.rollout import run_episode, zero_policy  # noqa: E402
from dgcrl_ref.runner import run  # noqa: E402

BODIES = ("hopper", "half-cheetah", "ant")


def make(body):
    return gym.make(get_preset(body).env_id)


def per_task_selections(env, repository, continuation, tasks):
    """Today's path: every demonstration replayed on every task."""
    selections = []
    for task in tasks:
        env.unwrapped.set_task(task)
        selections.append(repository.select(env, continuation))
    return selections


def assert_same(recorded, replayed):
    for a, b in zip(recorded, replayed, strict=True):
        assert a.index == b.index and a.threshold == b.threshold
        assert a.returns.tobytes() == b.returns.tobytes()


def linear_policy(obs_dim, act_dim, seed=0):
    """A fixed state-dependent continuation (not zeros), so the recorded path runs a policy."""
    weights = np.random.default_rng(seed).normal(0, 0.5, (obs_dim, act_dim))
    return lambda obs: np.tanh(np.asarray(obs) @ weights)


@pytest.mark.parametrize("body", BODIES)
def test_task_rewards_are_what_step_gives(body):
    """A random-action episode on one task, scored on another, gives that task's rewards."""
    env = make(body)
    actions = np.random.default_rng(1).uniform(-1, 1, (100, env.action_space.shape[0]))
    low, high = (get_preset(body).sample_tasks(2, EVALUATION_TASK_SEED))
    env.unwrapped.set_task(low)
    recorded = run_episode(env, zero_policy(actions.shape[1]), actions, 100, info_key="x_velocity")
    env.unwrapped.set_task(high)
    replayed = run_episode(env, zero_policy(actions.shape[1]), actions, 100)
    assert recorded.info.shape == recorded.rewards.shape
    assert env.unwrapped.task_rewards(recorded.info, high).tobytes() == replayed.rewards.tobytes()


@pytest.mark.parametrize("name", SHIPPED_SETS)
@pytest.mark.parametrize("body", BODIES)
def test_every_shipped_set_selects_as_before(body, name):
    """Recorded on the env's default task, scored on an evaluation task: as replayed there."""
    env, repository = make(body), Repository.load(shipped_demos_dir(body, name))
    tasks = get_preset(body).sample_tasks(1, EVALUATION_TASK_SEED)
    continuation = zero_policy(repository.act_dim)
    assert task_free.reusable(env) and not np.array_equal(env.unwrapped.task, tasks[0])
    assert_same(task_free.select_on_tasks(env, repository, continuation, tasks),
                per_task_selections(env, repository, continuation, tasks))


def grown(env, repository, policy, tasks):
    """``repository`` grown as the curriculum grows it: rollouts of the mixed policy (a guide's
    first 30 actions, then ``policy``) added as source "task", some ending early."""
    for i, task in enumerate(tasks):
        env.unwrapped.set_task(task)
        for k in range(3):
            rollout = run_episode(env, policy, repository[k].actions, 30)
            repository.add(rollout.actions, "task", i, k, rollout.ret)
    return repository


def test_a_grown_repository_with_a_policy_continuation():
    env = make("hopper")
    policy = linear_policy(env.observation_space.shape[0], env.action_space.shape[0])
    tasks = get_preset("hopper").sample_tasks(3, EVALUATION_TASK_SEED)
    repository = grown(env, Repository.load(shipped_demos_dir("hopper")), policy, tasks)
    assert min(d.length for d in repository if d.source == "task") < 100  # some fell
    assert_same(task_free.select_on_tasks(env, repository, policy, tasks),
                per_task_selections(env, repository, policy, tasks))
    expected = []
    for task in tasks:  # evaluate_agent task by task, with and without a repository
        env.unwrapped.set_task(task)
        expected.append([evaluate_agent(env, policy, repository), evaluate_agent(env, policy, None)])
    together = np.stack([evaluate_on_tasks(env, policy, repository, tasks),
                         evaluate_on_tasks(env, policy, None, tasks)], axis=1)
    assert together.tobytes() == np.array(expected).tobytes()


def test_an_itr_run_and_a_sets_quality_score_as_before(tmp_path):
    """The runner's ITR path (one recording for the whole run) and measure_quality against
    replays on each task."""
    repository = Repository.load(shipped_demos_dir("hopper"))
    config = resolve_config("hopper", "itr", 6, tasks=3)
    run(config, tmp_path / "itr")
    results = load_npz(tmp_path / "itr" / "results.npz")
    env, tasks = make("hopper"), load_npz(tmp_path / "itr" / "tasks.npz")["tasks"]
    thresholds = [s.threshold for s in per_task_selections(env, repository, zero_policy(3), tasks)]
    assert results["p_final"].tolist() == thresholds == results["p_end_of_task"].tolist()
    assert results["learning_curves"][:, 0].tolist() == thresholds
    small = Repository.load(shipped_demos_dir("half-cheetah", "paper-level"))
    quality_tasks = get_preset("half-cheetah").sample_tasks(50, EVALUATION_TASK_SEED)
    replayed = per_task_selections(make("half-cheetah"), small, zero_policy(6), quality_tasks)
    assert measure_quality("half-cheetah", small)["itr_ap"] == float(np.mean([s.threshold for s in replayed]))


def test_only_envs_whose_task_enters_the_reward_alone_qualify():
    navigation = gym.make(get_preset("navigation-v3").env_id)
    assert not task_free.reusable(navigation)  # its puddles and goal are the task
    reshaped = TransformReward(make("hopper"), lambda r: 2 * r)
    assert not task_free.reusable(reshaped)  # the recorded path would bypass the wrapper
    repository = Repository.load(shipped_demos_dir("half-cheetah", "paper-level"))
    with pytest.raises(ValueError, match="replay on each task"):
        task_free.record(reshaped, repository, zero_policy(6))
    tasks = get_preset("navigation-v3").sample_tasks(2, EVALUATION_TASK_SEED)
    nav_repository = Repository.load(shipped_demos_dir("navigation-v3"))
    assert_same(task_free.select_on_tasks(navigation, nav_repository, zero_policy(2), tasks),
                per_task_selections(navigation, nav_repository, zero_policy(2), tasks))


def test_the_benchmark_measures_both_ways(capsys):
    from dgcrl_ref import bench

    assert bench.main(["replay", "--env", "half-cheetah", "--demos", "paper-level", "--tasks", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "half-cheetah, set paper-level (3 demonstrations), 2 tasks"
    rows = [line.split("|") for line in lines if line.startswith("| selection") or line.startswith("| ITR")]
    assert len(rows) == 2 and all(row[5].strip() == "yes" and row[4].strip().endswith("x") for row in rows)
