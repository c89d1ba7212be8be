"""The demonstration repository: selection (batched and one by one), subsampling, files."""
import json

import numpy as np
import pytest
from fakes import LinearLearner, make_point_env
from hypothesis import given, settings
from hypothesis import strategies as st

from dgcrl_ref.repository import Repository, replay_returns
from dgcrl_ref.rollout import run_batched, run_episode, steps_in_batches, zero_policy

H = 15


def make_repo(seed, n):
    rng = np.random.default_rng(seed)
    repo = Repository(2, H)
    for k in range(n):
        repo.add(rng.uniform(-0.4, 0.4, (int(rng.integers(1, H + 1)), 2)), "initial", k, 0, -1.0)
    return repo


@settings(max_examples=30)
@given(st.integers(0, 10**6), st.integers(1, 30))
def test_batched_replay_equals_one_by_one(seed, n):
    repo = make_repo(seed, n)
    policy = LinearLearner(2, 2, 1.0, rng=np.random.default_rng(seed)).act
    env = make_point_env(H, batched=True)
    one_by_one = np.array([run_episode(env, policy, d.actions, d.length).ret for d in repo])
    np.testing.assert_allclose(run_batched(env, *repo.padded_actions(), policy), one_by_one,
                               rtol=1e-12, atol=1e-12)


@settings(max_examples=20)
@given(st.integers(0, 10**6), st.integers(1, 30))
def test_batched_returns_are_bit_identical_to_single_replays(seed, n):
    # With a continuation that is the same row by row, the two paths agree to the bit, so a
    # guide replayed again can never beat its own threshold by rounding.
    repo = make_repo(seed, n)
    env = make_point_env(H, batched=True)
    one_by_one = np.array([run_episode(env, zero_policy(2), d.actions, d.length).ret for d in repo])
    np.testing.assert_array_equal(run_batched(env, *repo.padded_actions(), zero_policy(2)), one_by_one)


def test_navigation_batched_replay_is_bit_identical():
    import gymnasium as gym

    import dgcrl_ref  # noqa: F401

    rng = np.random.default_rng(0)
    repo = Repository(2, 100)
    for k in range(40):
        repo.add(rng.uniform(-0.1, 0.1, (int(rng.integers(1, 101)), 2)), "initial", k, 0, 0.0)
    env = gym.make("dgcrl_ref/NavigationV3-v0")
    assert steps_in_batches(env)
    one_by_one = np.array([run_episode(env, zero_policy(2), d.actions, d.length).ret for d in repo])
    np.testing.assert_array_equal(run_batched(env, *repo.padded_actions(), zero_policy(2)), one_by_one)


def test_select_takes_the_best_and_the_path_is_invisible():
    repo = make_repo(5, 12)
    policy = zero_policy(2)
    batched = repo.select(make_point_env(H, batched=True), policy)
    sequential = repo.select(make_point_env(H), policy)
    assert batched.index == sequential.index == int(np.argmax(sequential.returns))
    assert batched.threshold == sequential.threshold


def test_select_ties_go_to_the_earliest():
    repo = Repository(2, H)
    for k in range(3):
        repo.add(np.zeros((4, 2)), "initial", k, 0, 0.0)
    assert repo.select(make_point_env(H), zero_policy(2)).index == 0


def test_empty_repository_cannot_select():
    with pytest.raises(ValueError, match="empty"):
        Repository(2, H).select(make_point_env(H), zero_policy(2))


@pytest.mark.parametrize("actions,match", [
    (np.zeros((0, 2)), "length"), (np.zeros((H + 1, 2)), "length"), (np.zeros((3, 3)), "shape"),
    (np.full((3, 2), np.nan), "finite")])
def test_add_refuses_bad_demonstrations(actions, match):
    with pytest.raises(ValueError, match=match):
        Repository(2, H).add(actions, "initial", 0, 0, 0.0)


def test_added_actions_are_copied_and_frozen():
    a = np.ones((3, 2))
    demo = Repository(2, H).add(a, "task", 4, 7, 1.5)
    a[:] = 5
    assert np.all(demo.actions == 1) and not demo.actions.flags.writeable
    assert (demo.task, demo.episode, demo.stored_return, demo.order) == (4, 7, 1.5, 0)


@given(st.integers(0, 10**6), st.integers(1, 40), st.sampled_from([0.2, 0.6, 1.0]))
def test_subsample_fraction(seed, n, fraction):
    repo = make_repo(seed, n)
    sub = repo.subsample(fraction, np.random.default_rng(seed))
    assert len(sub) == max(1, round(fraction * n))
    originals = [tuple(d.actions.ravel()) for d in repo]
    picked = [originals.index(tuple(d.actions.ravel())) for d in sub]
    assert picked == sorted(picked)  # original order kept, no duplicates
    again = repo.subsample(fraction, np.random.default_rng(seed))
    assert [d.stored_return for d in again] == [d.stored_return for d in sub]


def test_subsample_refuses_bad_fraction():
    with pytest.raises(ValueError):
        make_repo(0, 5).subsample(0.0, np.random.default_rng(0))


def test_save_load_round_trip(tmp_path):
    repo = make_repo(2, 7)
    repo.add(np.full((H, 2), 0.1), "task", 3, 9, 2.5)
    repo.save(tmp_path / "repo")
    loaded = Repository.load(tmp_path / "repo")
    assert len(loaded) == len(repo) and loaded.horizon == H
    for a, b in zip(repo, loaded):
        np.testing.assert_array_equal(a.actions, b.actions)
        assert (a.source, a.task, a.episode, a.stored_return, a.order) == \
               (b.source, b.task, b.episode, b.stored_return, b.order)


def test_load_names_the_damaged_file(tmp_path):
    repo_dir = tmp_path / "repo"
    make_repo(2, 3).save(repo_dir)
    (repo_dir / "demonstrations.npz").write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="demonstrations.npz"):
        Repository.load(repo_dir)


def test_load_refuses_foreign_json(tmp_path):
    repo_dir = tmp_path / "repo"
    make_repo(2, 3).save(repo_dir)
    (repo_dir / "repository.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(ValueError, match="not a dgcrl_ref repository"):
        Repository.load(repo_dir)


def test_load_refuses_inconsistent_counts(tmp_path):
    repo_dir = tmp_path / "repo"
    make_repo(2, 3).save(repo_dir)
    meta = json.loads((repo_dir / "repository.json").read_text())
    meta["count"] = 5
    (repo_dir / "repository.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="sources. must be a list of 5"):
        Repository.load(repo_dir)


def test_load_never_unpickles(tmp_path):
    repo_dir = tmp_path / "repo"
    make_repo(2, 3).save(repo_dir)
    np.savez(repo_dir / "demonstrations.npz", actions=np.array([object()], dtype=object))
    with pytest.raises(ValueError, match="demonstrations.npz"):
        Repository.load(repo_dir)


def test_missing_directory():
    with pytest.raises(FileNotFoundError, match="repository.json"):
        Repository.load("/nonexistent/repo")


def test_replay_returns_uses_sequential_path_without_step_batch():
    repo = make_repo(9, 4)
    env = make_point_env(H)
    assert not steps_in_batches(env)
    returns = replay_returns(env, repo, zero_policy(2))
    assert len(env.unwrapped.episodes) == 4 and returns.shape == (4,)


def navigation_repo(n=30, seed=0):
    rng = np.random.default_rng(seed)
    repo = Repository(2, 100)
    for k in range(n):
        repo.add(rng.uniform(-0.1, 0.1, (int(rng.integers(1, 101)), 2)), "initial", k, 0, 0.0)
    return repo


def test_a_reward_wrapper_is_seen_by_selection_as_by_training():
    """A wrapper that changes rewards must not be bypassed: selection replays through it, so the
    guide's threshold is the return a training rollout of that guide earns on the same env."""
    import gymnasium as gym

    import dgcrl_ref  # noqa: F401

    repo, continuation = navigation_repo(), zero_policy(2)
    plain = gym.make("dgcrl_ref/NavigationV3-v0")
    scaled = gym.wrappers.TransformReward(gym.make("dgcrl_ref/NavigationV3-v0"), lambda r: 3.0 * r - 1.0)
    assert steps_in_batches(plain) and not steps_in_batches(scaled)
    selection = repo.select(scaled, continuation)
    guide = repo[selection.index]
    trained_on = run_episode(scaled, continuation, guide.actions, guide.length)  # what training sees
    assert selection.threshold == trained_on.ret
    np.testing.assert_array_equal(
        selection.returns, [run_episode(scaled, continuation, d.actions, d.length).ret for d in repo])
    unwrapped_view = repo.select(plain, continuation).returns
    assert not np.allclose(selection.returns, unwrapped_view)  # the wrapper's rewards, not the env's


def test_the_horizon_is_the_envs_time_limit():
    """H comes from the env's TimeLimit, not from the repository: both paths stop at 7 steps."""
    import gymnasium as gym

    from dgcrl_ref.envs.navigation import NavigationEnv

    repo, continuation = navigation_repo(), zero_policy(2)
    env = gym.wrappers.TimeLimit(NavigationEnv(3), max_episode_steps=7)
    assert steps_in_batches(env)
    one_by_one = [run_episode(env, continuation, d.actions, d.length) for d in repo]
    assert max(len(e.actions) for e in one_by_one) == 7
    np.testing.assert_array_equal(run_batched(env, *repo.padded_actions(), continuation),
                                  [e.ret for e in one_by_one])


def test_an_env_without_time_limit_is_refused():
    from dgcrl_ref.envs.navigation import NavigationEnv

    env = NavigationEnv(3)  # unwrapped: an episode could run forever
    with pytest.raises(ValueError, match="TimeLimit"):
        run_episode(env, zero_policy(2))
    with pytest.raises(ValueError, match="TimeLimit"):
        run_batched(env, *navigation_repo(3).padded_actions(), zero_policy(2))
