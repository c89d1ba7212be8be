"""Episodes: the one definition that guide selection, training and evaluation share.

An episode of the mixed policy (Algorithm 1 lines 3, 7-8 and 10) on the env's current task::

    s_0 = reset();   a_t = guide[t] if t < h else policy(s_t);   s_{t+1}, r_{t+1} = step(a_t)

It ends after the step on which the env terminates, or after H steps (:func:`episode_ends`),
where H is the ``max_episode_steps`` of the env's TimeLimit wrapper (:func:`horizon`; the
registration sets it, ``env.spec.max_episode_steps``: 100 for every environment here, table
A.1). Its return is :func:`episode_return` of its rewards.

:func:`run_episode` plays one episode through every wrapper of the env. :func:`run_batched` is
the same definition for n action sequences at once, on an environment that steps many states
in one call; it stands in for n calls of :func:`run_episode` only where that changes nothing
(:func:`steps_in_batches`).
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import count
from typing import Callable

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit

Policy = Callable[[np.ndarray], np.ndarray]
"""Maps one observation, or a batch of them, to float64 action(s)."""
OnStep = Callable[[np.ndarray, np.ndarray, float, np.ndarray, bool], None]
"""Called with (s, a, r, s', terminated) after every environment step."""

PASSIVE_WRAPPERS = (TimeLimit, OrderEnforcing, PassiveEnvChecker)
"""The wrappers ``gymnasium.make`` adds. They check calls and count steps but change no
observation, action or reward; the TimeLimit's truncation at H is :func:`episode_ends`' own."""


@dataclass(frozen=True)
class Episode:
    """What one rollout produced."""

    actions: np.ndarray
    """The executed action sequence, shape (L, act_dim): a demonstration if it is kept."""
    rewards: np.ndarray
    """r_1..r_L."""
    terminated: bool
    """True if the episode ended in a terminal state (not by the time limit)."""
    info: np.ndarray | None = None
    """The ``info_key`` entry of each step's info, (L,), when :func:`run_episode` was asked for one."""

    @property
    def ret(self) -> float:
        """Undiscounted return sum_t r_t (the paper's evaluation measure)."""
        return episode_return(self.rewards)


def _wrappers(env):
    """The wrappers around ``env.unwrapped``, outermost first."""
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


def horizon(env) -> int:
    """H, the step limit of the env's TimeLimit wrapper (the smallest, if there are several).

    ValueError for an env without one: its episodes might never end. Make it with
    ``gymnasium.make`` (the registration's ``max_episode_steps``) or wrap it in ``TimeLimit``.
    """
    limits = [wrapper._max_episode_steps for wrapper in _wrappers(env) if isinstance(wrapper, TimeLimit)]
    if not limits:
        raise ValueError(f"{env} has no TimeLimit wrapper, so its episodes have no horizon H: make it "
                         "with gymnasium.make or wrap it in gymnasium.wrappers.TimeLimit")
    return min(limits)


def episode_ends(steps, terminated, H: int):
    """Whether an episode is over after ``steps`` steps: it terminated on the last one, or steps = H.

    For one episode (bools) or elementwise for a batch (bool arrays)."""
    return terminated | (steps >= H)


def episode_return(rewards: np.ndarray) -> float:
    """The undiscounted return sum_t r_t of one episode's rewards, in step order.

    Always the same call, ``np.sum`` of one contiguous float64 array (NumPy's pairwise sum), so
    that every path sums an episode with the same roundings: a guide replayed again scores its
    threshold r_thr to the bit, and cannot beat it by rounding.
    """
    return float(np.ascontiguousarray(rewards, dtype=np.float64).sum())


def zero_policy(act_dim: int) -> Policy:
    """The ITR/ETR continuation once a demonstration is exhausted: zero actions (SPEC.md section 3, ITR / ETR)."""

    def act(obs: np.ndarray) -> np.ndarray:
        return np.zeros(obs.shape[:-1] + (act_dim,))

    return act


def run_episode(env, policy: Policy, guide: np.ndarray | None = None, h: int = 0,
                on_step: OnStep | None = None, info_key: str | None = None) -> Episode:
    """One episode: a_t = guide[t] for t < h, else policy(s_t), until :func:`episode_ends`.

    Every step goes through the env's wrappers; a wrapper that truncates earlier than H also
    ends the episode. An env without a TimeLimit has no H: ValueError (:func:`horizon`).
    ``info_key``: also keep that entry of every step's info, as floats (``Episode.info``).
    """
    H = horizon(env)
    h = 0 if guide is None else min(h, len(guide))
    obs, _ = env.reset()
    actions, rewards, kept = [], [], []
    for t in count():
        action = np.asarray(guide[t] if t < h else policy(obs), dtype=np.float64)
        next_obs, reward, terminated, truncated, info = env.step(action)
        if on_step is not None:
            on_step(obs, action, float(reward), next_obs, bool(terminated))
        actions.append(action)
        rewards.append(float(reward))
        if info_key is not None:
            kept.append(float(info[info_key]))
        obs = next_obs
        if truncated or episode_ends(t + 1, terminated, H):
            break
    return Episode(np.array(actions), np.array(rewards), bool(terminated),
                   np.array(kept) if info_key is not None else None)


def steps_in_batches(env) -> bool:
    """Whether :func:`run_batched` may stand in for :func:`run_episode` on ``env``.

    The base env must step many states in one call (``initial_states(n)``, the states ``reset``
    gives, and ``step_batch(states, actions)``, what ``step`` does to each row), and every
    wrapper must be one of :data:`PASSIVE_WRAPPERS`. A wrapper that changes rewards (or
    observations, or actions) would be bypassed by the batched path, so such an env is replayed
    one episode at a time, through its wrappers: guide selection sees the rewards training sees.
    """
    base = env.unwrapped
    return hasattr(base, "step_batch") and hasattr(base, "initial_states") and only_passive_wrappers(env)


def only_passive_wrappers(env) -> bool:
    """Whether every wrapper around the base env is one of :data:`PASSIVE_WRAPPERS`."""
    return all(isinstance(wrapper, PASSIVE_WRAPPERS) for wrapper in _wrappers(env))


def run_batched(env, guides: np.ndarray, lengths: np.ndarray, policy: Policy) -> np.ndarray:
    """The returns of n episodes played at once, episode k as ``run_episode(env, policy,
    guides[k], lengths[k])`` would play it (``guides`` (n, width, act_dim), zero-padded).

    One ``step_batch`` per time step for all episodes still running; the policy runs once per
    step, on the rows whose sequence is exhausted. Needs :func:`steps_in_batches`.
    """
    base, H = env.unwrapped, horizon(env)
    n, width, act_dim = guides.shape
    states = base.initial_states(n)
    rewards = np.zeros((H, n))
    steps = np.full(n, H)  # each episode's length, once it has ended
    running = np.ones(n, dtype=bool)
    for t in range(H):
        actions = guides[:, t].copy() if t < width else np.zeros((n, act_dim))
        exhausted = running & (lengths <= t)
        if exhausted.any():
            actions[exhausted] = policy(states[exhausted])
        next_states, step_rewards, terminated, _ = base.step_batch(states, actions)
        rewards[t, running] = step_rewards[running]
        states = np.where(running[:, None], next_states, states)
        ended = running & episode_ends(t + 1, np.asarray(terminated, dtype=bool), H)
        steps[ended] = t + 1
        running &= ~ended
        if not running.any():
            break
    return np.array([episode_return(rewards[: steps[k], k]) for k in range(n)])
