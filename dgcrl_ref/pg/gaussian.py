"""The Gaussian MLP policy of the LLIRL code's baselines, on the hand-written MLP of :mod:`dgcrl_ref.mlp`.

    mu(s)  = Linear_2(ReLU(Linear_1(ReLU(Linear_0(s)))))      (linear head, no tanh)
    sigma  = exp(clamp(log_std, log 1e-6, log 1e6))           (one vector, state-independent)
    pi(a|s) = prod_j N(a_j; mu_j(s), sigma_j^2)

    log pi(a|s) = sum_j [ -(a_j - mu_j)^2 / (2 sigma_j^2) - log sigma_j - log sqrt(2 pi) ]

Gradient of the weighted sum F = sum_n w_n log pi(a_n|s_n) (:meth:`GaussianPolicy.grad_log_prob_weighted`)::

    dF/dmu_n      = w_n (a_n - mu_n) / sigma^2              -> back through the MLP (its backward)
    dF/dlog_std_j = [lo <= log_std_j <= hi] sum_n w_n ((a_nj - mu_nj)^2 / sigma_j^2 - 1)

The clamp acts on the value used, not on the parameter (LLIRL ``normal_mlp.py``:41), so a
log-std outside [lo, hi] gets no gradient, as torch's clamp gives (its backward passes the
gradient where lo <= x <= hi, bounds included).

Parameters: one flat vector :attr:`GaussianPolicy.params`, the MLP's flat buffer
(:func:`dgcrl_ref.mlp.param_layout` order: ``0.weight, 0.bias, 1.weight, 1.bias, 2.weight,
2.bias``) followed by ``log_std``; :attr:`GaussianPolicy.grads` has the same layout. The LLIRL
names of the same tensors are ``layer1, layer2, mu`` and ``sigma`` (torch lists ``sigma`` first in
``named_parameters``, a module's own parameters before its submodules'). MAML's inner step and the
gradient clipping work on these flat vectors.
"""
from __future__ import annotations

import math

import numpy as np

from dgcrl_ref.mlp import MLP, num_params, param_layout
from dgcrl_ref.pg.flat import FlatParameters

HIDDEN = (200, 200)
"""Two hidden layers of 200 (LLIRL ``baselines.py``:51,53 and ``policy_training.py``:46,48:
``--hidden_size 200``, ``--num_layers 2``)."""
MIN_STD, MAX_STD = 1e-6, 1e6
"""Bounds of sigma (LLIRL ``normal_mlp.py``:13 ``min_std=1e-6, max_std=1e6``), applied to log_std."""
INIT_LOG_STD = 0.0
"""log sigma at the start: log(init_std) with init_std = 1.0 (LLIRL ``normal_mlp.py``:13, :27)."""
LOG_SQRT_2PI = math.log(math.sqrt(2.0 * math.pi))


def xavier_uniform(rng: np.random.Generator, fan_out: int, fan_in: int) -> np.ndarray:
    """W ~ U(-a, a), a = sqrt(6 / (fan_in + fan_out)): torch's ``nn.init.xavier_uniform_`` with gain 1
    (LLIRL ``policy.py``:6-9 ``weight_init``, applied to every Linear at ``normal_mlp.py``:28)."""
    bound = math.sqrt(6.0 / (fan_in + fan_out))
    return rng.uniform(-bound, bound, size=(fan_out, fan_in))


def init_params(sizes: tuple[int, ...], rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Xavier-uniform weights and zero biases (LLIRL ``policy.py``:8-9), in
    :func:`~dgcrl_ref.mlp.param_layout` order, each weight drawn from ``rng`` in turn."""
    params = {}
    for name, shape in param_layout(sizes, layer_norm=False):
        params[name] = xavier_uniform(rng, *shape) if name.endswith("weight") else np.zeros(shape)
    return params


class GaussianPolicy(FlatParameters):
    """pi(a|s) = N(mu(s), diag(sigma^2)): MLP mean, state-independent log-std (module docstring).

    Args:
        obs_dim, act_dim: sizes of s and a.
        rng: draws the initial weights (:func:`init_params`).
        hidden: hidden widths; the LLIRL baselines' (200, 200) by default.
        dtype: of every parameter and activation (float64: the reference).
    """

    def __init__(self, obs_dim: int, act_dim: int, rng: np.random.Generator,
                 hidden: tuple[int, ...] = HIDDEN, dtype=np.float64):
        self.sizes = (int(obs_dim), *(int(h) for h in hidden), int(act_dim))
        self.act_dim = int(act_dim)
        self.dtype = np.dtype(dtype)
        n_mlp = num_params(self.sizes, layer_norm=False)
        self.params = np.zeros(n_mlp + self.act_dim, self.dtype)
        """All parameters, flat: the MLP's buffer, then log_std."""
        self.grads = np.zeros_like(self.params)
        """The latest :meth:`grad_log_prob_weighted`, same layout as :attr:`params`."""
        # The MLP lives in the head of the one flat vector: updating params updates the network.
        self.mlp = MLP(self.sizes, layer_norm=False, max_action=None, dtype=self.dtype,
                       params=self.params[:n_mlp], grads=self.grads[:n_mlp])
        self.log_std = self.params[n_mlp:]
        """View of the log-std vector (unclamped parameter)."""
        self.mlp.load(init_params(self.sizes, rng))
        self.log_std[:] = INIT_LOG_STD

    # -- the distribution --------------------------------------------------------------------
    def _clamped_log_std(self) -> np.ndarray:
        return np.clip(self.log_std, math.log(MIN_STD), math.log(MAX_STD))

    @property
    def std(self) -> np.ndarray:
        """sigma = exp(clamp(log_std)), shape (act_dim,)."""
        return np.exp(self._clamped_log_std())

    def _rows(self, obs: np.ndarray) -> np.ndarray:
        """Observations of any leading shape as (N, obs_dim) rows of :attr:`dtype`."""
        obs = np.asarray(obs, dtype=self.dtype)
        return obs.reshape(-1, self.sizes[0])

    def mean(self, obs: np.ndarray) -> np.ndarray:
        """mu(s) for obs of shape (..., obs_dim); returns (..., act_dim)."""
        obs = np.asarray(obs)
        return self.mlp.forward(self._rows(obs)).reshape(obs.shape[:-1] + (self.act_dim,))

    def act(self, obs: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """a = mu(s) + sigma * eps for given standard-normal ``noise`` eps of shape (..., act_dim)."""
        return self.mean(obs) + self.std * noise

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """a ~ pi(.|s), unbounded (the environment clips; LLIRL ``sampler.py``:45 ``pi.sample()``)."""
        obs = np.asarray(obs)
        return self.act(obs, rng.standard_normal(obs.shape[:-1] + (self.act_dim,)))

    def log_prob(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """log pi(a|s), summed over the action dimensions; shape (...) for obs (..., obs_dim)."""
        log_std = self._clamped_log_std()
        z = (np.asarray(actions, dtype=self.dtype) - self.mean(obs)) / np.exp(log_std)
        return np.sum(-0.5 * z * z - log_std - LOG_SQRT_2PI, axis=-1)

    def grad_log_prob_weighted(self, obs: np.ndarray, actions: np.ndarray,
                               weights: np.ndarray) -> np.ndarray:
        """d/dtheta sum_n w_n log pi(a_n|s_n), flat (:attr:`params` layout); also left in :attr:`grads`.

        ``obs`` (..., obs_dim), ``actions`` (..., act_dim), ``weights`` (...): any leading shape,
        the same for all three (e.g. (H, B) for a batch of episodes).
        """
        log_std = self._clamped_log_std()
        var = np.exp(2.0 * log_std)
        mu = self.mlp.forward(self._rows(obs))  # kept by the MLP for its backward
        diff = np.asarray(actions, dtype=self.dtype).reshape(mu.shape) - mu
        w = np.asarray(weights, dtype=self.dtype).reshape(-1, 1)
        self.mlp.backward(w * diff / var, param_grads=True)  # dF/dmu_n = w_n (a_n - mu_n) / sigma^2
        inside = (self.log_std >= math.log(MIN_STD)) & (self.log_std <= math.log(MAX_STD))
        n_mlp = self.mlp.params.size
        self.grads[n_mlp:] = np.sum(w * (diff * diff / var - 1.0), axis=0) * inside
        return self.grads.copy()
