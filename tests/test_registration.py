"""The ids of dgcrl_ref.envs: one environment per id, the deprecated ids, and what help() shows."""
import pydoc
import warnings

import gymnasium as gym
import numpy as np
import pytest

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref.envs import NAVIGATION_IDS
from dgcrl_ref.envs.locomotion import AntVelEnv, HalfCheetahVelEnv, HopperVelEnv
from dgcrl_ref.envs.navigation import NavigationEnv

SECTIONS = ("Action Space", "Observation Space", "Rewards", "Starting State", "Episode End",
            "Arguments", "Version History")
"""The sections of a Gymnasium environment's docstring."""


def test_each_navigation_version_is_its_own_environment():
    """Gymnasium would read NavigationV1..V3 as three environments, each at its first version."""
    from gymnasium.envs.registration import find_highest_version, parse_env_id

    for version, env_id in NAVIGATION_IDS.items():
        namespace, name, env_version = parse_env_id(env_id)
        assert (namespace, env_version) == ("dgcrl_ref", 0) and find_highest_version(namespace, name) == 0
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # making it says nothing
            assert gym.make(env_id).unwrapped.version == version


@pytest.mark.parametrize("version", NAVIGATION_IDS)
def test_old_ids_make_the_same_env_and_name_the_new_one(version):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = gym.make(f"dgcrl_ref/Navigation-v{version}")
    ours = [w for w in caught if f"make dgcrl_ref/NavigationV{version}-v0" in str(w.message)]
    assert len(ours) == 1 and ours[0].category is DeprecationWarning
    assert ours[0].filename == __file__  # it points at the gym.make line
    # Gymnasium reads the old ids as versions of one env: to it v1 and v2 are "out of date".
    others = [str(w.message) for w in caught if w is not ours[0]]
    assert len(others) == (0 if version == 3 else 1) and all("is out of date" in m for m in others)
    new = gym.make(NAVIGATION_IDS[version])
    assert isinstance(old.unwrapped, NavigationEnv) and old.unwrapped.version == version
    assert old.spec.max_episode_steps == new.spec.max_episode_steps == 100
    np.testing.assert_array_equal(old.unwrapped.task, new.unwrapped.task)


@pytest.mark.parametrize("cls", [NavigationEnv, HopperVelEnv, HalfCheetahVelEnv, AntVelEnv])
def test_help_shows_gymnasiums_sections(cls):
    # The class's own docstring: help() would fall back to Gymnasium's body's, which has them too.
    assert [section for section in SECTIONS if f"## {section}" not in (cls.__doc__ or "")] == []
    assert cls.__doc__.strip().splitlines()[0] in pydoc.render_doc(cls, renderer=pydoc.plaintext)
