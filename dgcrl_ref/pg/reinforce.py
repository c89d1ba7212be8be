"""REINFORCE, the navigation learner of the LLIRL baselines (LLIRL ``myrllib/algorithms/reinforce.py``).

On a batch of B episodes zero-padded to H steps with mask m (:class:`~dgcrl_ref.pg.sampler.Batch`),
no baseline (LLIRL ``reinforce.py``:40-41)::

    R[t, b] = m[t, b] r[t, b] + gamma R[t+1, b],    R[H, b] = 0        (returns-to-go, gamma = 0.95)

    L(theta) = - sum_{t,b} m[t, b] R[t, b] log pi(a[t, b] | s[t, b]) / sum_{t,b} m[t, b]

    grad L   = - (1 / sum m) sum_{t,b} m R grad log pi

So one mean over every recorded step of every episode (not a mean per episode, then over
episodes), the returns neither normalised nor baselined. Then the gradient is clipped to total
2-norm 1 and one SGD step is taken::

    g <- g min(1, c / (||g||_2 + 1e-6)),   c = 1.0        (torch.nn.utils.clip_grad_norm_)
    theta <- theta - lr g,                  lr = 0.02

Sources: R, ``episode.py``:77-79 (``returns``; padded steps have r = 0 and m = 0, so R = 0 after
an episode's end); L, ``reinforce.py``:66 ``-weighted_mean(log_probs * returns, weights=mask)``,
which with ``dim=None`` is sum(x m) / sum(m) (``torch_utils.py``:7-9), and log pi summed over the
action dimensions at ``reinforce.py``:64; clipping ``reinforce.py``:70, called with ``clip=True``
in every update (``baselines.py``, ``policy_training.py``:92); SGD ``reinforce.py``:32 (``--opt sgd``,
``--lr 0.02``: ``navi_v1_baselines.sh``:3).
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg.clipping import MAX_GRAD_NORM, clip_grad_norm
from dgcrl_ref.pg.gae import returns_to_go
from dgcrl_ref.pg.gaussian import GaussianPolicy
from dgcrl_ref.pg.sampler import BATCH_SIZE, Batch, sample_batch

GAMMA = 0.95
"""Discount of the returns-to-go (LLIRL ``sampler.py``:27 ``gamma=0.95``, never overridden)."""
LR = 0.02
"""SGD step size on navigation (LLIRL ``navi_v1_baselines.sh``:3, ``--opt sgd --lr 0.02``)."""
def surrogate_loss(policy: GaussianPolicy, batch: Batch, gamma: float = GAMMA) -> float:
    """L = -sum(m R log pi) / sum(m) (module docstring); its gradient is :func:`loss_gradient`."""
    R = returns_to_go(batch.rewards, batch.mask, gamma)
    log_pi = policy.log_prob(batch.obs, batch.actions)
    return float(-np.sum(log_pi * R * batch.mask) / np.sum(batch.mask))


def loss_gradient(policy: GaussianPolicy, batch: Batch, gamma: float = GAMMA) -> np.ndarray:
    """grad L = -(1 / sum m) sum m R grad log pi, flat over all the policy's parameters."""
    R = returns_to_go(batch.rewards, batch.mask, gamma)
    weights = -(R * batch.mask) / np.sum(batch.mask)
    return policy.grad_log_prob_weighted(batch.obs, batch.actions, weights)


def sgd_step(policy: GaussianPolicy, g: np.ndarray, lr: float = LR) -> None:
    """theta <- theta - lr g (torch.optim.SGD, no momentum, no weight decay)."""
    policy.params -= lr * g


def reinforce_update(policy: GaussianPolicy, batch: Batch, lr: float = LR, gamma: float = GAMMA,
                     max_norm: float = MAX_GRAD_NORM) -> float:
    """One update on ``batch``: gradient, clipping, SGD step. Returns the gradient norm before clipping."""
    g = loss_gradient(policy, batch, gamma)
    norm = clip_grad_norm(g, max_norm)
    sgd_step(policy, g, lr)
    return norm


def reinforce_iteration(policy: GaussianPolicy, env, rng: np.random.Generator, lr: float = LR,
                        gamma: float = GAMMA, batch_size: int = BATCH_SIZE,
                        max_norm: float = MAX_GRAD_NORM) -> float:
    """One iteration of LLIRL's ``inner_train`` (``policy_training.py``:89-92): sample B episodes on
    the env's current task, update once; returns the recorded value, the batch's mean
    undiscounted return, taken before the update."""
    batch = sample_batch(policy, env, rng, batch_size)
    reinforce_update(policy, batch, lr, gamma, max_norm)
    return batch.mean_return
