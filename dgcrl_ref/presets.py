"""Per-environment settings of the paper's experiments (the paper's table A.1; SPEC.md section 2, Hyperparameters).

Each CLI environment name maps to a Gymnasium id, a task sampler and the hyperparameters of
table A.1, completed from the released code where the paper is silent (batch and buffer size).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from dgcrl_ref.learner import TD3Config

EVALUATION_TASK_SEED = 0
"""Seed of the 50 evaluation tasks of every environment (our choice; tasks are saved per run)."""
DEFAULT_TASK_SEED = 1
"""Seed of the K "default" tasks the initial demonstrations come from: never the evaluation
tasks (SPEC.md section 3, "Initial demonstrations")."""


def _navigation_tasks(version: int) -> Callable[[int, int], np.ndarray]:
    def sample(n: int, seed: int) -> np.ndarray:
        from dgcrl_ref.envs.tasks import sample_tasks

        return sample_tasks(version, n, seed)

    return sample


def _velocity_tasks(body: str) -> Callable[[int, int], np.ndarray]:
    def sample(n: int, seed: int) -> np.ndarray:
        from dgcrl_ref.envs.locomotion import sample_velocity_tasks

        return sample_velocity_tasks(body, n, seed)

    return sample


@dataclass(frozen=True)
class EnvPreset:
    """Everything environment-specific an experiment needs."""

    name: str
    """CLI name, e.g. "navigation-v3"."""
    env_id: str
    """Registered Gymnasium id."""
    sample_tasks: Callable[[int, int], np.ndarray] = field(repr=False)
    """(n, seed) -> (n, task_dim) array of legal tasks."""
    td3: TD3Config
    """Learner hyperparameters (table A.1)."""
    episodes: int
    """E, episodes per task (table A.1)."""
    delta_h: int
    """Delta_h, rollback step of the guide horizon (table A.1)."""
    exploration_noise: float
    """Exploration noise sigma (table A.1), read as the run's noise scale says (absolute by default:
    action units, the released code's; :data:`dgcrl_ref.learner.NOISE_SCALES`)."""
    batch_size: int
    """TD3 minibatch size (released code)."""
    buffer_size: int
    """Replay capacity (released code)."""
    initial_demo_tasks: int
    """K, default tasks the initial repository is built from (paper section 5)."""
    family: str
    """"navigation" or "locomotion": which branch of the released code's loop the env runs
    (DGTD3.py ``js_train_navi`` or ``js_train``; SPEC.md section 3)."""


def _navigation(version: int, delta_h: int) -> EnvPreset:
    return EnvPreset(
        name=f"navigation-v{version}",
        env_id=f"dgcrl_ref/NavigationV{version}-v0",
        sample_tasks=_navigation_tasks(version),
        td3=TD3Config(gamma=0.99, tau=0.005, policy_noise=0.02, noise_clip=0.02),
        episodes=100, delta_h=delta_h, exploration_noise=0.05,
        batch_size=128, buffer_size=1_000_000, initial_demo_tasks=50, family="navigation",
    )


def _locomotion(name: str, *, env_id: str, body: str, episodes: int, noise: float,
                policy_noise: float, noise_clip: float, k: int) -> EnvPreset:
    """A MuJoCo target-velocity preset (table A.1): E, exploration noise, target-policy noise
    and clip, K default tasks; gamma 0.95, Delta_h 10, batch 16 and buffer 4e5 for all three."""
    return EnvPreset(
        name=name, env_id=env_id, sample_tasks=_velocity_tasks(body),
        td3=TD3Config(gamma=0.95, tau=0.005, policy_noise=policy_noise, noise_clip=noise_clip),
        episodes=episodes, delta_h=10, exploration_noise=noise,
        batch_size=16, buffer_size=400_000, initial_demo_tasks=k, family="locomotion",
    )


PRESETS: dict[str, EnvPreset] = {
    p.name: p
    for p in (
        _navigation(1, delta_h=3),
        _navigation(2, delta_h=1),
        _navigation(3, delta_h=5),
        _locomotion("hopper", env_id="dgcrl_ref/HopperVel-v0", body="hopper", episodes=200,
                    noise=0.05, policy_noise=0.1, noise_clip=0.2, k=50),
        _locomotion("half-cheetah", env_id="dgcrl_ref/HalfCheetahVel-v0", body="half-cheetah",
                    episodes=500, noise=0.1, policy_noise=0.05, noise_clip=0.1, k=60),
        _locomotion("ant", env_id="dgcrl_ref/AntVel-v0", body="ant", episodes=500,
                    noise=0.1, policy_noise=0.05, noise_clip=0.1, k=50),
    )
}


def get_preset(name: str) -> EnvPreset:
    """The preset of a CLI environment name; unknown names list the known ones."""
    if name not in PRESETS:
        raise ValueError(f"unknown environment {name!r}; choose from {', '.join(PRESETS)}")
    return PRESETS[name]
