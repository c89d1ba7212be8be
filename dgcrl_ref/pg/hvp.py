"""Exact Hessian-vector products of the weighted log-likelihood of the Gaussian MLP policy.

MAML's second-order meta-gradient (:mod:`dgcrl_ref.pg.maml`) needs H v, where H is the Hessian
of the inner loss with respect to the flat parameters theta (:class:`~dgcrl_ref.pg.gaussian.GaussianPolicy`
layout: the MLP's ``0.weight, 0.bias, ..., L.weight, L.bias``, then ``log_std``). Every inner loss
of the LLIRL code is a weighted sum of log-likelihoods with weights that do not depend on theta
(REINFORCE: w = -m R / sum m, :mod:`dgcrl_ref.pg.reinforce`; with the linear baseline:
w = -m A^ / sum m), so this module computes, for given weights w_n and a direction v,

    H v = d/de grad F(theta + e v) |_{e=0},        F(theta) = sum_n w_n log pi_theta(a_n | s_n)

exactly (to rounding), with Pearlmutter's R-operator (Pearlmutter 1994, "Fast exact
multiplication by the Hessian"): R{q} = d q(theta + e v)/de at e = 0, pushed forward through the
forward pass and then through the backward pass that computes grad F. No finite differences.

Forward pass (rows n; L hidden layers; h_{-1} = s; W_i of shape (out, in) as torch.nn.Linear)::

    z_i = h_{i-1} W_i^T + b_i,    h_i = relu(z_i) (i < L),    mu = z_L
    c   = clamp(log_std, lo, hi),  var = exp(2 c),  d_n = a_n - mu_n
    log pi(a_n|s_n) = sum_j [ -d_nj^2 / (2 var_j) - c_j - log sqrt(2 pi) ]

R-forward, with the direction v split as (V_i, vb_i) per Linear and v_ls for log_std::

    R{z_i} = R{h_{i-1}} W_i^T + h_{i-1} V_i^T + vb_i       (R{h_{-1}} = R{s} = 0)
    R{h_i} = 1[z_i > 0] R{z_i}                              (ReLU is piecewise linear)
    R{mu}  = R{z_L}
    R{c}   = 1[lo <= log_std <= hi] v_ls                    (the clamp, bounds included, as torch)

Backward pass of F (delta_i = dF/dz_i) and its R-image::

    delta_L       = w_n d_n / var                           (dF/dmu)
    R{delta_L}    = -w_n (R{mu_n} + 2 d_n R{c}) / var       (R{d} = -R{mu}, R{1/var} = -2 R{c} / var)
    dF/dW_i       = delta_i^T h_{i-1}       ->  R = R{delta_i}^T h_{i-1} + delta_i^T R{h_{i-1}}
    dF/db_i       = sum_n delta_i           ->  R = sum_n R{delta_i}
    delta_{i-1}   = 1[z_{i-1} > 0] (delta_i W_i)
                    ->  R{delta_{i-1}} = 1[z_{i-1} > 0] (R{delta_i} W_i + delta_i V_i)
    dF/dlog_std_j = inside_j sum_n w_n (d_nj^2 / var_j - 1)
                    ->  R = inside_j sum_n w_n (-2 d_nj R{mu_nj} - 2 d_nj^2 R{c_j}) / var_j

H v is the R-image of grad F: the R{dF/dW_i}, R{dF/db_i} and R{dF/dlog_std} above, in the flat
layout. The ReLU masks 1[z > 0] and the clamp mask are piecewise constant, so their R-images are
0 (almost everywhere; torch's double backward of relu and clamp treats them the same way). The
sum over n covers every row given; padded steps carry w_n = 0 and add nothing.

Cost: one forward, one R-forward, one backward and one R-backward: about twice a gradient.
"""
from __future__ import annotations

import math

import numpy as np

from dgcrl_ref.mlp import param_layout
from dgcrl_ref.pg.gaussian import MAX_STD, MIN_STD, GaussianPolicy
from dgcrl_ref.pg.gae import returns_to_go
from dgcrl_ref.pg.reinforce import GAMMA
from dgcrl_ref.pg.sampler import Batch

LOG_STD_LO, LOG_STD_HI = math.log(MIN_STD), math.log(MAX_STD)
"""The clamp of log_std (:mod:`dgcrl_ref.pg.gaussian`)."""


def unflatten(flat: np.ndarray, sizes: tuple[int, ...]) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """Views of a flat vector of the policy layout: [(W_i, b_i) for each Linear] and the log_std part."""
    layout = param_layout(tuple(sizes), layer_norm=False)
    views, offset = {}, 0
    for name, shape in layout:
        size = math.prod(shape)
        views[name] = flat[offset:offset + size].reshape(shape)
        offset += size
    n_linear = len(sizes) - 1
    layers = [(views[f"{i}.weight"], views[f"{i}.bias"]) for i in range(n_linear)]
    if flat.size != offset + sizes[-1]:
        raise ValueError(f"expected a flat vector of {offset + sizes[-1]} entries, got {flat.size}")
    return layers, flat[offset:]


def hvp_log_prob_weighted(policy: GaussianPolicy, obs: np.ndarray, actions: np.ndarray,
                          weights: np.ndarray, v: np.ndarray, theta: np.ndarray | None = None) -> np.ndarray:
    """H v, H the Hessian of F = sum_n w_n log pi_theta(a_n|s_n) at ``theta`` (default: the policy's
    parameters), flat in the policy layout. ``obs`` (..., obs_dim), ``actions`` (..., act_dim) and
    ``weights`` (...) share their leading shape, as in ``GaussianPolicy.grad_log_prob_weighted``.
    The equations are in the module docstring; the policy itself is only read (its sizes, dtype
    and, without ``theta``, its parameters)."""
    dtype = policy.dtype
    sizes = policy.sizes
    theta = policy.params if theta is None else np.asarray(theta, dtype=dtype)
    v = np.asarray(v, dtype=dtype)
    if v.shape != theta.shape:
        raise ValueError(f"v has shape {v.shape}, the parameters {theta.shape}")
    P, log_std = unflatten(theta, sizes)
    Vs, v_ls = unflatten(v, sizes)
    out = np.zeros_like(theta)
    G, g_ls = unflatten(out, sizes)  # views into out

    x = np.asarray(obs, dtype=dtype).reshape(-1, sizes[0])
    a = np.asarray(actions, dtype=dtype).reshape(-1, sizes[-1])
    w = np.asarray(weights, dtype=dtype).reshape(-1, 1)
    L = len(P) - 1  # index of the output Linear

    # Forward and R-forward. hs[i] is the input of Linear i (hs[0] = s); Rhs[0] = None means R{s} = 0.
    hs, Rhs, active = [x], [None], []
    for i, ((W, b), (V, vb)) in enumerate(zip(P, Vs)):
        z = hs[i] @ W.T + b
        Rz = hs[i] @ V.T + vb
        if Rhs[i] is not None:
            Rz += Rhs[i] @ W.T
        if i < L:
            on = z > 0
            active.append(on)
            hs.append(np.where(on, z, 0.0))
            Rhs.append(np.where(on, Rz, 0.0))
        else:
            mu, Rmu = z, Rz

    inside = (log_std >= LOG_STD_LO) & (log_std <= LOG_STD_HI)
    c = np.clip(log_std, LOG_STD_LO, LOG_STD_HI)
    var = np.exp(2.0 * c)
    Rc = np.where(inside, v_ls, 0.0)
    d = a - mu

    # log-std block: R{dF/dlog_std}.
    g_ls[:] = np.where(inside, np.sum(w * (-2.0 * d * Rmu - 2.0 * d * d * Rc), axis=0) / var, 0.0)

    # Backward and R-backward through the Linear and ReLU layers.
    delta = w * d / var
    Rdelta = -w * (Rmu + 2.0 * d * Rc) / var
    for i in range(L, -1, -1):
        W, _ = P[i]
        V, _ = Vs[i]
        gW, gb = G[i]
        gW[:] = Rdelta.T @ hs[i]
        if Rhs[i] is not None:
            gW += delta.T @ Rhs[i]
        gb[:] = Rdelta.sum(axis=0)
        if i > 0:
            on = active[i - 1]
            Rdelta = np.where(on, Rdelta @ W + delta @ V, 0.0)
            delta = np.where(on, delta @ W, 0.0)
    return out


def hvp_surrogate(policy: GaussianPolicy, batch: Batch, v: np.ndarray, gamma: float = GAMMA,
                  theta: np.ndarray | None = None) -> np.ndarray:
    """H v for the REINFORCE loss L = -sum(m R log pi) / sum(m) of
    :func:`dgcrl_ref.pg.reinforce.surrogate_loss` (weights w = -m R / sum m, the same weights as
    :func:`~dgcrl_ref.pg.reinforce.loss_gradient`)."""
    R = returns_to_go(batch.rewards, batch.mask, gamma)
    weights = -(R * batch.mask) / np.sum(batch.mask)
    return hvp_log_prob_weighted(policy, batch.obs, batch.actions, weights, v, theta)
