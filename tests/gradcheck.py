"""Shared helpers of the gradient tests: central finite differences, and a synthetic batch of
zero-padded episodes for the policy-gradient learners."""
import numpy as np

from dgcrl_ref.pg.sampler import Batch


def numeric_grad(f, v, h=1e-6):
    """Central differences of the scalar f() w.r.t. every entry of the array v (changed in place,
    restored): (f(v + h e_k) - f(v - h e_k)) / 2h, error O(h^2)."""
    flat = v.reshape(-1)
    grad = np.zeros_like(flat)
    for k in range(flat.size):
        old = flat[k]
        flat[k] = old + h
        up = f()
        flat[k] = old - h
        down = f()
        flat[k] = old
        grad[k] = (up - down) / (2 * h)
    return grad.reshape(v.shape)


def synthetic_batch(rng, H=6, B=4, lengths=(6, 3, 1, 5)):
    """Random obs, actions and rewards, zero-padded after each episode's length."""
    mask = (np.arange(H)[:, None] < np.array(lengths)[None, :]).astype(float)
    obs = rng.standard_normal((H, B, 2)) * mask[..., None]
    actions = rng.standard_normal((H, B, 2)) * mask[..., None]
    rewards = rng.standard_normal((H, B)) * mask
    return Batch(obs, actions, rewards, mask, (rewards * mask).sum(axis=0))
