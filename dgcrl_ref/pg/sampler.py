"""One iteration's rollouts: B episodes of the Gaussian policy on the env's current task, as one batch.

The LLIRL sampler (``myrllib/samplers/sampler.py``:27-48, with 16 workers, one episode each:
``baselines.py`` and ``policy_training.py`` build it with ``num_workers=args.batch_size``) plays
B = 16 episodes side by side. A worker whose episode has ended (terminated at the goal, or
truncated at H = 100 by the TimeLimit) returns zeros and a batch id of None from then on, and
those steps are not recorded (``episode.py``:111-112); the batch is zero-padded to the longest
episode and carries a mask (``episode.py``:84-89)::

    mask[t, b] = 1 if step t belongs to episode b (t < L_b, the terminal step included), else 0
    obs, actions, rewards = 0 where mask = 0

We do the same with one array per quantity, of H rows: step t of every running episode is one
call of the env's vectorised ``step_batch`` (:func:`dgcrl_ref.rollout.steps_in_batches`;
navigation), on the rows still running. Rows after an episode's end stay zero.

Actions: a = mu(s) + sigma eps, unbounded; the env clips them (navigation: to [-0.1, 0.1] per
axis, ``dgcrl_ref.envs.navigation``), and the batch keeps the unclipped a, which is what the
log-probability of the learner sees (LLIRL ``sampler.py``:45-48 records ``pi.sample()``). All
the noise eps of an iteration, shape (H, B, act_dim), is drawn from ``rng`` before the first step,
so the draws do not depend on when episodes end, and both paths below use the same numbers.

A recurrent policy (:class:`~dgcrl_ref.pg.lstm.LSTMPolicy`, ``policy.recurrent``; Adaptive) acts on
the window of the last 5 observations of its episode, s_{max(0, t-4)} .. s_t (LLIRL
``sampler.py``:33-38, ``np.stack(obs_hist)[-5:]``). The window's observations reach the LSTM
only through a per-observation projection (:meth:`~dgcrl_ref.pg.lstm.LSTMPolicy.features`), so
the sampler keeps those, one row per step, and :func:`~dgcrl_ref.pg.lstm.recent_window` cuts the
window from them: each observation is projected once, not once per window it sits in.

Envs without ``step_batch`` (the MuJoCo bodies of ``dgcrl_ref.envs.locomotion``) run the plain
loop: the B episodes one after another through the env's wrappers, ``env.reset()`` then
``env.step`` (documented fallback: it is B Python loops; their resets use the env's own
generator, which draws nothing at the default ``reset_noise_scale = 0``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dgcrl_ref.pg.gaussian import GaussianPolicy
from dgcrl_ref.pg.lstm import recent_window
from dgcrl_ref.rollout import episode_return, horizon, steps_in_batches

BATCH_SIZE = 16
"""Rollouts per iteration (LLIRL ``baselines.py``:49 and ``policy_training.py``:44, ``--batch_size 16``)."""


@dataclass(frozen=True)
class Batch:
    """B episodes, time-major and zero-padded to H steps (``obs[t, b]`` is s_t of episode b)."""

    obs: np.ndarray
    """(H, B, obs_dim): s_t."""
    actions: np.ndarray
    """(H, B, act_dim): a_t as sampled (unclipped)."""
    rewards: np.ndarray
    """(H, B): r_{t+1}, the reward of step t."""
    mask: np.ndarray
    """(H, B) float: 1 where step t belongs to episode b."""
    episode_returns: np.ndarray
    """(B,): sum_t r_t of each episode, undiscounted."""

    @property
    def lengths(self) -> np.ndarray:
        """L_b, the number of steps of each episode."""
        return self.mask.sum(axis=0).astype(int)

    @property
    def mean_return(self) -> float:
        """The recorded value of an iteration: mean_b sum_t r_t (LLIRL ``episode.py``:129-130
        ``evaluate``, taken before the update, ``policy_training.py``:90-92)."""
        return float(np.mean(self.episode_returns))


def sample_batch(policy: GaussianPolicy, env, rng: np.random.Generator,
                 batch_size: int = BATCH_SIZE) -> Batch:
    """B episodes of ``policy`` on the current task of ``env`` (made with ``gymnasium.make``;
    the task set with ``env.unwrapped.set_task``). H is the env's TimeLimit (100)."""
    H = horizon(env)
    noise = rng.standard_normal((H, batch_size, policy.act_dim))
    play = _play_batched if steps_in_batches(env) else _play_one_by_one
    return play(policy, env, noise)


def _actor(policy, H: int, B: int):
    """``act(t, rows, s_t, eps)``: the actions of the batch columns ``rows`` at step t, from their
    observations s_t (n, obs_dim) and noise (n, act_dim). A plain policy acts on s_t; a recurrent
    one on the window (k <= 5, n, .) of its episode's last observations, kept as the policy's
    :meth:`~dgcrl_ref.pg.lstm.LSTMPolicy.features` of each, computed once at the step it is seen."""
    if not getattr(policy, "recurrent", False):
        return lambda t, rows, s_t, eps: policy.act(s_t, eps)
    features = np.zeros((H, B, policy.feature_size), policy.dtype)

    def act(t, rows, s_t, eps):
        features[t, rows] = policy.features(s_t)
        return policy.act_on_features(recent_window(features, t, policy.seq_len)[:, rows], eps)
    return act


def _empty(H: int, B: int, obs_dim: int, act_dim: int):
    return (np.zeros((H, B, obs_dim)), np.zeros((H, B, act_dim)), np.zeros((H, B)), np.zeros((H, B)))


def _finish(obs, actions, rewards, mask) -> Batch:
    lengths = mask.sum(axis=0).astype(int)
    # Each episode summed as one contiguous array, as every other return in the project.
    returns = np.array([episode_return(rewards[:L, b]) for b, L in enumerate(lengths)])
    return Batch(obs, actions, rewards, mask, returns)


def _play_batched(policy: GaussianPolicy, env, noise: np.ndarray) -> Batch:
    """All B episodes at once: one ``step_batch`` per time step on the rows still running.

    For navigation the state is the observation (``reset`` returns the state).
    """
    base = env.unwrapped
    H, B, act_dim = noise.shape
    states = np.asarray(base.initial_states(B), dtype=np.float64)
    obs, actions, rewards, mask = _empty(H, B, states.shape[1], act_dim)
    running = np.ones(B, dtype=bool)
    act = _actor(policy, H, B)
    for t in range(H):
        obs[t, running] = states[running]
        a = act(t, running, states[running], noise[t, running])
        next_states, r, terminated, _ = base.step_batch(states[running], a)
        actions[t, running] = a
        rewards[t, running], mask[t, running] = r, 1.0
        states[running] = next_states
        running[running] = ~np.asarray(terminated, dtype=bool)  # the TimeLimit ends the loop at H
        if not running.any():
            break
    return _finish(obs, actions, rewards, mask)


def _play_one_by_one(policy: GaussianPolicy, env, noise: np.ndarray) -> Batch:
    """The plain loop for envs without ``step_batch``: episode b is ``env.reset()``, then
    ``env.step(a_t)`` with a_t = mu(s_t) + sigma noise[t, b] until terminated or truncated."""
    H, B, act_dim = noise.shape
    obs, actions, rewards, mask = None, None, None, None
    act = _actor(policy, H, B)
    for b in range(B):
        s, _ = env.reset()
        if obs is None:
            obs, actions, rewards, mask = _empty(H, B, np.size(s), act_dim)
        for t in range(H):
            obs[t, b] = s
            a = act(t, slice(b, b + 1), obs[t, b][None], noise[t, b][None])[0]
            next_s, r, terminated, truncated, _ = env.step(a)
            actions[t, b], rewards[t, b], mask[t, b] = a, r, 1.0
            s = next_s
            if terminated or truncated:
                break
    return _finish(obs, actions, rewards, mask)
