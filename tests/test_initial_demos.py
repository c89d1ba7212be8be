"""Initial demonstrations: same seed, same repository; the shipped sets are what the code builds."""
import functools

import gymnasium as gym
import numpy as np
import pytest

from dgcrl_ref import initial_demos
from dgcrl_ref.initial_demos import (DEFAULT_EPISODES, PROG, SHIPPED_SETS, build_initial_repository,
                                    measure_quality, recorded_command, set_noise_scale, shipped_demos_dir)
from dgcrl_ref.presets import DEFAULT_TASK_SEED, PRESETS
from dgcrl_ref.provenance import differing_blas, differing_versions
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


def test_the_recorded_command_names_no_machine_path(monkeypatch, tmp_path):
    """A set's provenance travels with it (and with every repository grown from it): an --out
    outside the current directory is recorded by the folder's name, one inside it relative to
    it, everything else as typed."""
    here = tmp_path / "here"
    here.mkdir()

    def recorded(*argv):
        return recorded_command(["navigation-v1", "--tasks", "1", *argv], cwd=here)

    typed = f"{PROG} navigation-v1 --tasks 1"
    assert recorded("--out", str(tmp_path / "sets" / "k1")) == f"{typed} --out k1"
    assert recorded(f"--out={tmp_path}/sets/k1", "--quiet") == f"{typed} --out=k1 --quiet"
    assert recorded("--ou", "../sets/k1") == f"{typed} --ou k1"
    assert recorded("--out", str(here / "demos" / "k1")) == f"{typed} --out demos/k1"
    assert recorded("--out", "demos/k1") == f"{typed} --out demos/k1"
    assert recorded("--overwrite-shipped", "paper-level") == f"{typed} --overwrite-shipped paper-level"
    monkeypatch.chdir(here)
    out = tmp_path / "elsewhere" / "set"
    assert initial_demos.main(["navigation-v1", "--tasks", "1", "--episodes", "1", "--quiet",
                               "--out", str(out)]) == 0
    assert Repository.load(out).provenance["command"] == (
        f"{PROG} navigation-v1 --tasks 1 --episodes 1 --quiet --out set")


SETS = [(env, name) for name in SHIPPED_SETS for env in PRESETS]
"""Every shipped set: (env, set name)."""
PREFIX_EPISODES = 12
"""Episodes of the first default task rebuilt by the prefix test: more than the default set's
E = 10, so the paper-level sets with E = 100 are checked past what the default set holds."""


def shipped(env, name="default"):
    if PRESETS[env].env_id.endswith("Vel-v0"):
        pytest.importorskip("mujoco", reason="the locomotion sets need the mujoco extra")
    return Repository.load(shipped_demos_dir(env, name))


def rebuilt_prefix(env, name) -> tuple:
    """The first default task of the shipped set ``name`` rebuilt for its first
    :data:`PREFIX_EPISODES` episodes, with the set's bound and noise scale."""
    provenance = shipped(env, name).provenance
    return first_default_task(env, prefix_episodes(provenance), provenance.get("action_bound"),
                              set_noise_scale(provenance))


@functools.lru_cache(maxsize=None)
def first_default_task(env, episodes, bound, noise_scale) -> tuple:
    """Built once per distinct build: the two tests that compare a prefix share it, and so do
    the sets whose prefixes are the same build (v1's and v3's default and paper-level sets)."""
    return tuple(build_initial_repository(env, episodes=episodes, tasks=1, seed=0, bound=bound,
                                          noise_scale=noise_scale))


def prefix_episodes(provenance) -> int:
    return min(PREFIX_EPISODES, provenance["episodes"])


def shipped_prefix(repo) -> list:
    """The shipped demonstrations :func:`rebuilt_prefix` must reproduce."""
    return [d for d in repo if d.task == 0 and d.episode < prefix_episodes(repo.provenance)]


def versions_note(repo) -> str:
    """'' when this process runs the library versions the set was built under, else what differs."""
    differ = differing_versions(repo.provenance["versions"])
    return ", ".join(f"{name} {built} (built) vs {here} (here)" for name, (built, here) in differ.items())


def kernel_note(repo) -> str:
    """'' when this process runs the BLAS kernel the set was built under, else both kernels: the
    learner's matrix products round differently under another kernel (SPEC.md section 3, "Bit
    for bit"), so rebuilt actions differ in their last bits there."""
    differ = differing_blas(repo.provenance.get("blas"))
    return "" if differ is None else f"OpenBLAS kernel {differ[0]} (built) vs {differ[1]} (here)"


@pytest.mark.parametrize("env,name", SETS)
def test_shipped_set_records_how_it_was_built(env, name):
    repo = shipped(env, name)
    provenance = repo.provenance
    assert provenance["env"] == env and provenance["seed"] == 0
    assert provenance["command"].startswith(f"python -m dgcrl_ref build-demos {env}")
    if name == "default":  # K from table A.1, E = 10
        assert provenance["episodes"] == DEFAULT_EPISODES
        assert provenance["tasks"] == PRESETS[env].initial_demo_tasks
    else:
        assert "--overwrite-shipped paper-level" in provenance["command"]
    assert {d.episode for d in repo} <= set(range(provenance["episodes"]))
    assert {d.task for d in repo} <= set(range(provenance["tasks"]))
    assert {"numpy", "gymnasium", "mujoco"} <= provenance["versions"].keys()


@pytest.mark.parametrize("env,name", SETS)
def test_shipped_set_starts_with_what_the_code_builds(env, name):
    """Bit for bit, under the versions the set records (the lock file's); else skipped, naming them.

    Default tasks are drawn and trained one after another from one seed, so the first episodes
    of the first default task must reproduce the shipped set's demonstrations from those
    episodes (a cheap guard against code drift; rebuilding all is build-demos).
    """
    repo = shipped(env, name)
    note = versions_note(repo) or kernel_note(repo)
    if note:
        pytest.skip(f"bit-for-bit rebuild not compared: {note}; "
                    "test_shipped_navigation_set_rebuilds_closely_on_any_kernel checks it there")
    assert_same(rebuilt_prefix(env, name), shipped_prefix(repo))


KERNEL_ATOL = 1e-3
"""Actions rebuilt under another BLAS kernel stay this close to the shipped ones (1 % of the
action bound 0.1). Measured over the first 12 episodes between the SkylakeX and Haswell kernels
(2026-12-21, both on one AVX-512 EPYC): at most 2.6e-8 for the sets built with the relative
noise scale, 1.6e-4 for navigation-v2's paper-level set (the absolute noise scale: ten times the
exploration, same environment, seed and task as v2's default set); a rebuild with seed 1, what
a change in the code looks like, differs by 0.11."""
KERNEL_RETURN_ATOL = 0.1
"""Likewise for the stored returns: measured at most 4.4e-6 (relative noise) and 0.019 (absolute
noise) between the kernels, 189 with seed 1."""


@pytest.mark.parametrize("env,name", [s for s in SETS if s[0].startswith("navigation")])
def test_shipped_navigation_set_rebuilds_closely_on_any_kernel(env, name):
    """What holds on every CPU: the same demonstrations (tasks, episodes, lengths) with actions
    and returns within a tolerance. On navigation a rounding difference in the learner's weights
    moves the actions a little and does not turn into other trajectories over a few episodes
    (MuJoCo's contacts are chaotic, so there only the determinism below holds across kernels);
    the tolerances are the measured differences with room to spare, two orders of magnitude
    below what a change of seed gives."""
    repo = shipped(env, name)
    note = versions_note(repo)
    if note:
        pytest.skip(f"rebuild not compared: {note}")
    rebuilt, first = rebuilt_prefix(env, name), shipped_prefix(repo)
    assert [(d.task, d.episode, d.length) for d in rebuilt] == [(d.task, d.episode, d.length) for d in first]
    for x, y in zip(rebuilt, first):
        np.testing.assert_allclose(x.actions, y.actions, rtol=0, atol=KERNEL_ATOL)
        assert x.stored_return == pytest.approx(y.stored_return, abs=KERNEL_RETURN_ATOL)


@pytest.mark.parametrize("env", ["hopper", "navigation-v3"])
def test_a_rebuild_on_this_kernel_is_bit_for_bit(env):
    """Same seed, same bits on one machine whatever its kernel (the MuJoCo sets' guarantee on a
    CPU whose kernel is not the shipped one's)."""
    if PRESETS[env].env_id.endswith("Vel-v0"):
        pytest.importorskip("mujoco", reason="the locomotion sets need the mujoco extra")
    assert_same(build_initial_repository(env, episodes=3, tasks=1, seed=0),
                build_initial_repository(env, episodes=3, tasks=1, seed=0))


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


@pytest.mark.parametrize("env,name", SETS)
def test_shipped_set_records_its_quality(env, name):
    quality = shipped(env, name).quality
    assert quality["evaluation_tasks"] == 50 and quality["demonstrations"] == len(shipped(env, name))
    assert np.isfinite(quality["itr_ap"])


@pytest.mark.parametrize("env,name", SETS)
def test_recorded_quality_is_what_itr_measures(env, name):
    """The ITR AP in repository.json is measure_quality's, to the bit. The MuJoCo sets' figures
    were measured with every demonstration replayed on each of the 50 tasks, and are measured
    here from one replay each (dgcrl_ref.task_free)."""
    if PRESETS[env].env_id.endswith("Vel-v0"):
        pytest.importorskip("mujoco", reason="the locomotion sets need the mujoco extra")
    repo = shipped(env, name)
    note = versions_note(repo)
    if note:
        pytest.skip(f"quality not recomputed: {note}")
    assert measure_quality(env, repo)["itr_ap"] == repo.quality["itr_ap"]
