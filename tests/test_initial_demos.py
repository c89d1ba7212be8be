"""Initial demonstrations: same seed, same repository; the shipped sets are what the code builds."""
import gymnasium as gym
import numpy as np
import pytest

from dgcrl_ref.initial_demos import (DEFAULT_EPISODES, build_initial_repository, measure_quality,
                                    shipped_demos_dir)
from dgcrl_ref.presets import DEFAULT_TASK_SEED, PRESETS
from dgcrl_ref.provenance import differing_versions
from dgcrl_ref.repository import Repository
from dgcrl_ref.rollout import run_episode, zero_policy


def assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.actions, y.actions)
        assert (x.task, x.episode, x.stored_return) == (y.task, y.episode, y.stored_return)


def test_same_seed_same_repository():
    assert_same(build_initial_repository("navigation-v2", episodes=2, tasks=2, seed=3),
                build_initial_repository("navigation-v2", episodes=2, tasks=2, seed=3))


def test_returns_improve_within_each_default_task():
    repo = build_initial_repository("navigation-v3", episodes=3, tasks=2, seed=0)
    assert all(d.source == "initial" for d in repo)
    for task in {d.task for d in repo}:
        returns = [d.stored_return for d in repo if d.task == task]
        assert all(b > a for a, b in zip(returns, returns[1:]))


def shipped(env):
    if PRESETS[env].env_id.endswith("Vel-v0"):
        pytest.importorskip("mujoco", reason="the locomotion sets need the mujoco extra")
    return Repository.load(shipped_demos_dir(env))


def versions_note(repo) -> str:
    """'' when this process runs the library versions the set was built under, else what differs."""
    differ = differing_versions(repo.provenance["versions"])
    return ", ".join(f"{name} {built} (built) vs {here} (here)" for name, (built, here) in differ.items())


@pytest.mark.parametrize("env", list(PRESETS))
def test_shipped_set_records_how_it_was_built(env):
    provenance = shipped(env).provenance
    assert provenance["env"] == env and provenance["episodes"] == DEFAULT_EPISODES
    assert provenance["command"].startswith(f"python -m dgcrl_ref build-demos {env}")
    assert {"numpy", "gymnasium", "mujoco"} <= provenance["versions"].keys()


@pytest.mark.parametrize("env", list(PRESETS))
def test_shipped_set_starts_with_what_the_code_builds(env):
    """Bit for bit, under the versions the set records (the lock file's); else skipped, naming them.

    Default tasks are drawn and trained one after another from one seed, so the first episodes
    of the first default task must reproduce the shipped set's demonstrations from those
    episodes (a cheap guard against code drift; rebuilding all is build-demos).
    """
    repo = shipped(env)
    note = versions_note(repo)
    if note:
        pytest.skip(f"bit-for-bit rebuild not compared: {note}")
    first = [d for d in repo if d.task == 0 and d.episode < 3]
    rebuilt = build_initial_repository(env, episodes=3, tasks=1, seed=0)
    assert_same(rebuilt, first)
    assert {d.episode for d in repo} <= set(range(DEFAULT_EPISODES))
    # K default tasks: 50, 60 for half-cheetah (paper section 5)
    assert len({d.task for d in repo}) == PRESETS[env].initial_demo_tasks


@pytest.mark.parametrize("env", list(PRESETS))
def test_shipped_demonstrations_replay_to_their_stored_returns(env):
    """Exactly, under the set's versions; skipped, naming them, under any others: an open-loop
    sequence on a contact-rich body is chaotic (half-cheetah returns move by up to 1.0 between
    MuJoCo 4.0.1 and 4.1.0), so no tolerance would hold for every body."""
    repo = shipped(env)
    note = versions_note(repo)
    if note:
        pytest.skip(f"exact replay not compared: {note}")
    gym_env = gym.make(PRESETS[env].env_id)
    gym_env.unwrapped.set_task(PRESETS[env].sample_tasks(1, DEFAULT_TASK_SEED)[0])
    demos = [d for d in repo if d.task == 0]
    continuation = zero_policy(repo.act_dim)  # never reached when the replay is exact
    replayed = [run_episode(gym_env, continuation, d.actions, d.length).ret for d in demos]
    assert replayed == [d.stored_return for d in demos]


@pytest.mark.parametrize("env", list(PRESETS))
def test_shipped_set_records_its_quality(env):
    quality = shipped(env).quality
    assert quality["evaluation_tasks"] == 50 and quality["demonstrations"] == len(shipped(env))
    assert np.isfinite(quality["itr_ap"])


@pytest.mark.parametrize("env", ["navigation-v1", "navigation-v2", "navigation-v3"])
def test_recorded_quality_is_what_itr_measures(env):
    """The ITR AP in repository.json is measure_quality's, to the bit (cheap on navigation; the
    MuJoCo figures took 20-60 s each to measure and are checked when rebuilt)."""
    repo = shipped(env)
    note = versions_note(repo)
    if note:
        pytest.skip(f"quality not recomputed: {note}")
    assert measure_quality(env, repo)["itr_ap"] == repo.quality["itr_ap"]
