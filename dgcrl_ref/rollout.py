"""Episodes of the mixed policy: a guide's actions for t < h, then a policy (Algorithm 1 lines 7-8 and 10)."""
from __future__ import annotations

from dataclasses import dataclass
from itertools import count
from typing import Callable

import numpy as np

Policy = Callable[[np.ndarray], np.ndarray]
"""Maps one observation, or a batch of them, to float64 action(s)."""
OnStep = Callable[[np.ndarray, np.ndarray, float, np.ndarray, bool], None]
"""Called with (s, a, r, s', terminated) after every environment step."""


@dataclass(frozen=True)
class Episode:
    """What one rollout produced."""

    actions: np.ndarray
    """The executed action sequence, shape (L, act_dim): a demonstration if it is kept."""
    rewards: np.ndarray
    """r_1..r_L."""
    terminated: bool
    """True if the episode ended in a terminal state (not by the time limit)."""

    @property
    def ret(self) -> float:
        """Undiscounted return sum_t r_t (the paper's evaluation measure)."""
        return float(self.rewards.sum())


def zero_policy(act_dim: int) -> Policy:
    """The ITR/ETR continuation once a demonstration is exhausted: zero actions (SPEC.md section 3, ITR / ETR)."""

    def act(obs: np.ndarray) -> np.ndarray:
        return np.zeros(obs.shape[:-1] + (act_dim,))

    return act


def run_episode(env, policy: Policy, guide: np.ndarray | None = None, h: int = 0,
                on_step: OnStep | None = None) -> Episode:
    """Roll out a_t = guide[t] for t < h, else policy(s_t), until termination or truncation.

    The environment's TimeLimit ends the episode at the horizon H.
    """
    h = 0 if guide is None else min(h, len(guide))
    obs, _ = env.reset()
    actions, rewards = [], []
    for t in count():
        action = np.asarray(guide[t] if t < h else policy(obs), dtype=np.float64)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        if on_step is not None:
            on_step(obs, action, float(reward), next_obs, bool(terminated))
        actions.append(action)
        rewards.append(float(reward))
        obs = next_obs
        if terminated or truncated:
            break
    return Episode(np.array(actions), np.array(rewards), bool(terminated))
