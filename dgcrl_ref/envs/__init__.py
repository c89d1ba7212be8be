"""Gymnasium environments of the paper, registered under the ``dgcrl_ref/`` namespace.

Horizon H = 100 for every environment (the paper's table A.1) comes from the registration's
``max_episode_steps``. The locomotion entry points import MuJoCo only when made.
"""
import warnings

from gymnasium.envs.registration import register, registry

HORIZON = 100
"""H: steps per episode in every experiment (paper section 5, table A.1)."""

_ENVS = {
    "dgcrl_ref/Navigation-v1": ("dgcrl_ref.envs.navigation:NavigationEnv", {"version": 1}),
    "dgcrl_ref/Navigation-v2": ("dgcrl_ref.envs.navigation:NavigationEnv", {"version": 2}),
    "dgcrl_ref/Navigation-v3": ("dgcrl_ref.envs.navigation:NavigationEnv", {"version": 3}),
    "dgcrl_ref/HopperVel-v0": ("dgcrl_ref.envs.locomotion:HopperVelEnv", {}),
    "dgcrl_ref/HalfCheetahVel-v0": ("dgcrl_ref.envs.locomotion:HalfCheetahVelEnv", {}),
    "dgcrl_ref/AntVel-v0": ("dgcrl_ref.envs.locomotion:AntVelEnv", {}),
}

for _env_id, (_entry_point, _kwargs) in _ENVS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=HORIZON, kwargs=_kwargs)

# Gymnasium reads Navigation-v1/-v2/-v3 as versions of one environment and warns on making v1
# or v2 that they are "out of date". Here they are three different environments of the paper,
# so that one message, for these ids only, is dropped.
warnings.filterwarnings(
    "ignore", message=r".*dgcrl_ref/Navigation-v[12] is out of date", category=DeprecationWarning
)
