"""Gymnasium environments of the paper, registered under the ``dgcrl_ref/`` namespace.

==============================  ==================================  =================
id                              class                               the paper's name
==============================  ==================================  =================
``dgcrl_ref/NavigationV1-v0``   ``navigation.NavigationEnv(1)``     Navigation-v1
``dgcrl_ref/NavigationV2-v0``   ``navigation.NavigationEnv(2)``     Navigation-v2
``dgcrl_ref/NavigationV3-v0``   ``navigation.NavigationEnv(3)``     Navigation-v3
``dgcrl_ref/HopperVel-v0``      ``locomotion.HopperVelEnv``         Hopper
``dgcrl_ref/HalfCheetahVel-v0`` ``locomotion.HalfCheetahVelEnv``    HalfCheetah
``dgcrl_ref/AntVel-v0``         ``locomotion.AntVelEnv``            Ant
==============================  ==================================  =================

The paper's navigation v1, v2 and v3 are three different environments, not three versions of
one, so each has its own name at Gymnasium's version suffix ``-v0`` (the suffix counts revisions
of an environment: see each class's Version History). The ids of earlier releases,
``dgcrl_ref/Navigation-v1``, ``-v2`` and ``-v3``, still make the same environments, with a
DeprecationWarning naming the new id (and, for v1 and v2, Gymnasium's own "out of date"
warning, since it reads them as versions of one environment).

Horizon H = 100 for every environment (the paper's table A.1) comes from the registration's
``max_episode_steps``. The locomotion entry points import MuJoCo only when made.
"""
import warnings

from gymnasium.envs.registration import register, registry

HORIZON = 100
"""H: steps per episode in every experiment (paper section 5, table A.1)."""

NAVIGATION_IDS = {version: f"dgcrl_ref/NavigationV{version}-v0" for version in (1, 2, 3)}
"""The id of each navigation version."""

_ENVS = {
    **{env_id: ("dgcrl_ref.envs.navigation:NavigationEnv", {"version": version})
       for version, env_id in NAVIGATION_IDS.items()},
    "dgcrl_ref/HopperVel-v0": ("dgcrl_ref.envs.locomotion:HopperVelEnv", {}),
    "dgcrl_ref/HalfCheetahVel-v0": ("dgcrl_ref.envs.locomotion:HalfCheetahVelEnv", {}),
    "dgcrl_ref/AntVel-v0": ("dgcrl_ref.envs.locomotion:AntVelEnv", {}),
    # The ids of earlier releases (module docstring).
    **{f"dgcrl_ref/Navigation-v{version}": ("dgcrl_ref.envs:make_deprecated_navigation", {"version": version})
       for version in NAVIGATION_IDS},
}


def make_deprecated_navigation(version: int, **kwargs):
    """The entry point of ``dgcrl_ref/Navigation-v{version}``: warns, then makes the environment
    of ``NAVIGATION_IDS[version]``."""
    from dgcrl_ref.envs.navigation import NavigationEnv

    warnings.warn(f"dgcrl_ref/Navigation-v{version} is deprecated: make {NAVIGATION_IDS[version]}, "
                  "the same environment", DeprecationWarning, stacklevel=3)  # the gym.make line
    return NavigationEnv(version, **kwargs)


for _env_id, (_entry_point, _kwargs) in _ENVS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=HORIZON, kwargs=_kwargs)
