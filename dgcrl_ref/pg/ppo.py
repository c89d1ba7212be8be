"""PPO's clipped surrogate (Schulman et al. 2017) and its update, as the LLIRL code runs it.

On a time-major batch (shape (H, B), or any shape: MAML's outer step concatenates several
batches), with m the mask of reached steps, N = sum m, A the advantages
(:func:`dgcrl_ref.pg.gae.normalized_gae`) and log pi the log-density of the whole action (the sum
over action dimensions; the LLIRL code sums the per-dimension log-ratios, llirl
myrllib/algorithms/ppo.py:72-73, the same number up to rounding)::

    r_t = exp(log pi_new(a_t|s_t) - log pi_old(a_t|s_t))
    L   = -(1/N) sum_t m_t min(r_t A_t, clip(r_t, 1 - eps, 1 + eps) A_t),    eps = 0.2

(a mean over the reached steps of the whole batch, ppo.py:80 with torch_utils.py:7-9). Its
gradient with respect to log pi_new, per step, where the unclipped term is the smaller::

    dL/dlog pi_new_t = -(m_t / N) A_t r_t        (0 where the clipped term is smaller)

Ties, as torch autograd differentiates ``torch.min`` and ``torch.clamp``: ``min(a, b)`` sends
half the gradient to each argument when a == b; ``clamp`` passes the gradient where
1 - eps <= r <= 1 + eps (bounds included). Inside the clip range the two terms are the same
number, so the halves add to the whole A r (also at r exactly on a bound); outside it the
clipped term has no gradient, and a tie (only when A = 0) gives half of A r = 0.

One update (ppo.py:27-85 with ``clip=True`` as every LLIRL caller passes it): pi_old is the
policy before the update (so r = 1 in the first epoch), then for each of 5 epochs, on the full
batch: L and its gradient, the gradient norm clipped to 1 as ``torch.nn.utils.clip_grad_norm_``,
one Adam step (lr 1e-3). The policy stays abstract: the caller supplies ``logp_fn()``, the
current log pi_new of every step, and ``grad_fn(w)``, the flat parameter gradient of
sum_t w_t log pi_new_t; the parameter gradient of L is ``grad_fn(dL/dlog pi_new)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dgcrl_ref.adam import Adam
from dgcrl_ref.pg.clipping import MAX_GRAD_NORM, clip_grad_norm

CLIP = 0.2
"""eps, the clip range of the ratio (llirl myrllib/algorithms/ppo.py:10)."""
EPOCHS = 5
"""Passes over the full batch per update (ppo.py:10)."""
LR = 1e-3
"""Adam learning rate of the MuJoCo runs (ppo.py:10, hopper_baselines.sh:2)."""
def clipped_surrogate(
    ratio: np.ndarray, advantages: np.ndarray, mask: np.ndarray, clip: float = CLIP
) -> tuple[float, np.ndarray]:
    """L(r) = -(1/N) sum m min(r A, clip(r) A) and dL/dr, ties as torch autograd (module docstring)."""
    r, A, m = np.asarray(ratio), np.asarray(advantages), np.asarray(mask)
    N = np.sum(m)
    if N <= 0:
        raise ValueError("clipped_surrogate: the mask has no reached step")
    lo, hi = 1.0 - clip, 1.0 + clip
    a = A * r  # unclipped term
    b = A * np.clip(r, lo, hi)  # clipped term
    L = -float(np.sum(np.minimum(a, b) * m) / N)
    # d min(a, b): 1 to the smaller argument, 1/2 to each on a tie (torch's minimum backward).
    tie = a == b
    share_a = np.where(tie, 0.5, (a < b).astype(r.dtype))
    share_b = np.where(tie, 0.5, (b < a).astype(r.dtype))
    # d clip(r)/dr = 1 on the closed interval [lo, hi] (torch's clamp backward).
    inside = (r >= lo) & (r <= hi)
    dmin_dr = A * (share_a + share_b * inside)
    return L, -(m / N) * dmin_dr


def ppo_loss(
    logp_new: np.ndarray, logp_old: np.ndarray, advantages: np.ndarray, mask: np.ndarray, clip: float = CLIP
) -> tuple[float, np.ndarray]:
    """L and dL/dlog pi_new per step: the surrogate at r = exp(logp_new - logp_old), dr/dlogp_new = r."""
    r = np.exp(np.asarray(logp_new) - logp_old)
    L, dL_dr = clipped_surrogate(r, advantages, mask, clip)
    return L, dL_dr * r


@dataclass
class PPOStats:
    """Per epoch: the loss before the step and the gradient norm before clipping."""

    losses: np.ndarray
    grad_norms: np.ndarray


def ppo_update(
    logp_fn: Callable[[], np.ndarray],
    grad_fn: Callable[[np.ndarray], np.ndarray],
    adam: Adam,
    advantages: np.ndarray,
    mask: np.ndarray,
    logp_old: np.ndarray | None = None,
    epochs: int = EPOCHS,
    clip: float = CLIP,
    max_grad_norm: float | None = MAX_GRAD_NORM,
) -> PPOStats:
    """``epochs`` PPO steps on the full batch (ppo.py:51-85); ``adam`` updates the policy's flat parameters.

    ``logp_fn()`` and ``grad_fn(w)`` read the parameters ``adam.params`` as they are when called.
    ``logp_old`` defaults to ``logp_fn()`` before the first step: pi_old is the policy the batch
    starts the update with (ppo.py:51). ``max_grad_norm=None`` skips the clip (LLIRL's ``clip=False``).
    """
    if logp_old is None:
        logp_old = np.array(logp_fn(), copy=True)
    losses, norms = np.zeros(epochs), np.zeros(epochs)
    for epoch in range(epochs):
        losses[epoch], w = ppo_loss(logp_fn(), logp_old, advantages, mask, clip)
        adam.grads[...] = grad_fn(w)
        norms[epoch] = (
            clip_grad_norm(adam.grads, max_grad_norm) if max_grad_norm is not None else np.linalg.norm(adam.grads)
        )
        adam.step()
    return PPOStats(losses, norms)
