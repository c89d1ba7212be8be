"""Returns-to-go, GAE advantages and their normalisation, as the LLIRL code computes them.

Arrays are time-major, shape (H, B): H the horizon, B the rollouts; m_t is 1 on the steps an
episode reached and 0 after it ended (the sampler pads rewards with 0 there). gamma is the
sampler's discount (0.95 in every domain of the LLIRL code), tau the GAE parameter (1.0 in its
PPO). With R_H = 0, A_H = 0 and V_H = 0 (no bootstrap after the horizon)::

    R_t     = m_t r_t + gamma R_{t+1}                            returns-to-go
    V'_t    = m_t V_t                                            values, 0 after the end
    delta_t = m_t r_t + gamma V'_{t+1} - V'_t                    TD residuals
    A_t     = delta_t + gamma tau A_{t+1}                        GAE(gamma, tau)

On a padded step everything is 0, and the last reached step of an early-ended episode
bootstraps from V' = 0. With tau = 1 the sum telescopes: A_t = R_t - V'_t.

Normalisation uses the reached steps only (N = sum m)::

    mu    = sum m A / N
    c     = m A - mu
    sigma = sqrt(sum m c^2 / N)                                  (population std)
    A^    = c / (sigma + 1e-8)

On padded steps A^ = -mu / (sigma + 1e-8), not 0, as in the LLIRL code; every use of the
advantages (the losses of :mod:`dgcrl_ref.pg.ppo`) weights them by m, so those entries never count.
"""
from __future__ import annotations

import numpy as np

EPS = 1e-8
"""Added to the standard deviation in the normalisation (llirl myrllib/utils/torch_utils.py:29)."""
TAU = 1.0
"""GAE parameter of the LLIRL PPO (myrllib/algorithms/ppo.py:11)."""


def returns_to_go(rewards: np.ndarray, mask: np.ndarray, gamma: float) -> np.ndarray:
    """R_t = m_t r_t + gamma R_{t+1}, R_H = 0 (llirl myrllib/episodes/episode.py:71-81)."""
    r = np.asarray(rewards) * mask
    R = np.zeros_like(r)
    running = np.zeros_like(r[0])
    for t in range(r.shape[0] - 1, -1, -1):
        running = gamma * running + r[t]
        R[t] = running
    return R


def gae(rewards: np.ndarray, mask: np.ndarray, values: np.ndarray, gamma: float, tau: float = TAU) -> np.ndarray:
    """A_t = delta_t + gamma tau A_{t+1}, delta_t = m_t r_t + gamma V'_{t+1} - V'_t (episode.py:93-106).

    The LLIRL code uses the zero-padded rewards unmasked; masking them here gives the same
    numbers for such a batch and keeps padded steps at 0 whatever the sampler leaves there.
    """
    r = np.asarray(rewards) * mask
    # V' with a 0 appended after the horizon (episode.py:97): no value past the last step.
    v = np.concatenate([np.asarray(values) * mask, np.zeros_like(r[:1])], axis=0)
    delta = r + gamma * v[1:] - v[:-1]
    A = np.zeros_like(delta)
    running = np.zeros_like(delta[0])
    for t in range(delta.shape[0] - 1, -1, -1):
        running = running * gamma * tau + delta[t]
        A[t] = running
    return A


def normalize(x: np.ndarray, mask: np.ndarray, eps: float = EPS) -> np.ndarray:
    """(m x - mu) / (sigma + eps), mu and sigma over the reached steps (torch_utils.py:29-35)."""
    N = np.sum(mask)
    if N <= 0:
        raise ValueError("normalize: the mask has no reached step")
    mu = np.sum(x * mask) / N
    c = x * mask - mu
    sigma = np.sqrt(np.sum(c**2 * mask) / N)
    return c / (sigma + eps)


def normalized_gae(
    rewards: np.ndarray, mask: np.ndarray, values: np.ndarray, gamma: float, tau: float = TAU
) -> np.ndarray:
    """The advantages the LLIRL PPO trains on: normalize(gae(...)) (llirl ppo.py:31-34)."""
    return normalize(gae(rewards, mask, values, gamma, tau), mask)
