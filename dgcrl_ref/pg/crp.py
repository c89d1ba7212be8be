"""LLIRL's Bayesian choice of a cluster: the Chinese-restaurant-process prior, the likelihood of a
task's data under an environment model, and the posterior over clusters, as pure functions.

LLIRL (Wang, Chen & Dong, TNNLS 2021; github.com/HeyuanMingong/llirl, commit e813feb; line numbers
below are of that commit) keeps a Dirichlet-process mixture of environment models. With K
clusters holding n_1..n_K of the n tasks seen so far, the CRP prior over "an existing cluster k"
and "a new cluster" is::

    P(k)   = n_k  / (n + zeta),     k = 1..K
    P(new) = zeta / (n + zeta)                          (inference.py:32-50, zeta = 1.0)

inference.py keeps this vector and updates it in place after every task (t counts tasks + 1;
a chosen cluster's entry becomes ((t-2+zeta) P + 1)/(t-1+zeta), every other one is scaled by
(t-2+zeta)/(t-1+zeta)); :func:`crp_prior` computes it from the counts directly, the same numbers
for LLIRL's zeta = 1. (For another zeta they differ: inference.py:26 starts from (0.5, 0.5)
whatever zeta, where the CRP has (1, zeta) / (1 + zeta); we keep the CRP.)
The order is LLIRL's: existing clusters in order of creation, the new one last.

The likelihood of the data (x_n, y_n), n = 1..N, under a model f (inference.py:55-72)::

    p = (1/N) sum_n exp(-||f(x_n) - y_n||^2 / (2 sigma^2)) / (sqrt(2 pi) sigma),   sigma = 0.25

a mean of per-window Gaussian densities, with the one-dimensional normaliser whatever the
dimension of y (as the code has it), so p lies in [0, 1/(sqrt(2 pi) sigma)] = [0, 1.596].

The posterior is not Bayes' rule on these numbers: each vector goes through a softmax first
(env_clustering.py:72-77, 227-233)::

    softmax_tau(v)_k = exp(tau (v_k - mean v)) / sum_j exp(tau (v_j - mean v))
    q = softmax_tau3( softmax_tau1(p) * softmax_tau2(P)[:len(p)] )

with tau1 = tau2 = tau3 = 1 for the choice of a cluster (env_clustering.py:99, 227-233) and
tau1 = tau3 = 100, tau2 = 1 in the E-step (env_clustering.py:249-251: its prior is the
tau2-softmaxed prior of the choice). tau multiplies (an inverse temperature). The softmax of the
prior flattens it: P = (1/2, 1/2) stays, P = (2/3, 1/3) becomes (0.58, 0.42).
"""
from __future__ import annotations

import math

import numpy as np

ZETA = 1.0
"""CRP concentration (env_clustering.py:179, ``CRP(zeta=1.0)``)."""
SIGMA = 0.25
"""Standard deviation of the likelihood (env_clustering.py:99, ``SIGMA``)."""
TAU_LIKELIHOOD = 1.0
"""Softmax factor of the likelihoods when choosing a cluster (env_clustering.py:99, ``TAU1``)."""
TAU_PRIOR = 1.0
"""Softmax factor of the CRP prior (env_clustering.py:99, ``TAU2``)."""
TAU_POSTERIOR = 1.0
"""Softmax factor of the product when choosing a cluster (env_clustering.py:233, the default)."""
TAU_E_STEP = 100.0
"""Softmax factor of the likelihoods and of the product in the E-step (env_clustering.py:249, 251)."""


def crp_prior(counts, zeta: float = ZETA) -> np.ndarray:
    """The CRP prior (P(1), ..., P(K), P(new)) for clusters of ``counts`` = (n_1, ..., n_K) tasks.

    P(k) = n_k / (n + zeta), P(new) = zeta / (n + zeta), n = sum_k n_k; it sums to 1. LLIRL's
    initial prior (0.5, 0.5) (inference.py:26) is ``crp_prior([1])`` with zeta = 1: one task in
    one cluster.
    """
    n_k = np.asarray(counts, dtype=np.float64)
    if n_k.ndim != 1 or n_k.size == 0 or np.any(n_k < 1):
        raise ValueError(f"counts must be a non-empty vector of positive counts, got {counts!r}")
    return np.append(n_k, zeta) / (n_k.sum() + zeta)


def softmax(v, tau: float = 1.0) -> np.ndarray:
    """exp(tau v_k) / sum_j exp(tau v_j) (LLIRL's ``softmax_normalize``, env_clustering.py:72).

    LLIRL subtracts the mean of v before the exponential; we subtract the maximum, which gives
    the same distribution and cannot overflow whatever tau.
    """
    z = tau * np.asarray(v, dtype=np.float64).reshape(-1)
    e = np.exp(z - z.max())
    return e / e.sum()


def likelihood(prediction: np.ndarray, target: np.ndarray, sigma: float = SIGMA) -> float:
    """p = mean_n exp(-||f(x_n) - y_n||^2 / (2 sigma^2)) / (sqrt(2 pi) sigma) (inference.py:65-72).

    ``prediction`` f(x) and ``target`` y have shape (N, d); the squared norm is over d.
    """
    f, y = np.asarray(prediction, dtype=np.float64), np.asarray(target, dtype=np.float64)
    if f.shape != y.shape or f.ndim != 2:
        raise ValueError(f"prediction and target must have the same shape (N, d), got {f.shape}, {y.shape}")
    squared = np.sum((f - y) ** 2, axis=1)
    return float(np.mean(np.exp(-squared / (2 * sigma**2))) / (math.sqrt(2 * math.pi) * sigma))


def posterior(
    likelihoods,
    prior,
    tau_likelihood: float = TAU_LIKELIHOOD,
    tau_prior: float = TAU_PRIOR,
    tau_posterior: float = TAU_POSTERIOR,
) -> np.ndarray:
    """q = softmax_tau3( softmax_tau1(p) * softmax_tau2(P)[:len(p)] ) (env_clustering.py:227-233).

    ``likelihoods`` p has one entry per candidate model (the existing ones, and the new one last
    when choosing); ``prior`` P is the CRP prior of :func:`crp_prior` (K + 1 entries), softmaxed
    over all its entries and then cut to len(p), as the E-step does when no cluster was opened
    (env_clustering.py:250).
    """
    p = np.asarray(likelihoods, dtype=np.float64).reshape(-1)
    P = softmax(prior, tau_prior)
    if p.size > P.size:
        raise ValueError(f"{p.size} likelihoods but a prior over only {P.size} clusters")
    return softmax(softmax(p, tau_likelihood) * P[: p.size], tau_posterior)


def e_step(likelihoods, prior, tau: float = TAU_E_STEP, tau_prior: float = TAU_PRIOR):
    """The E-step's (softmax_tau(p), q) (env_clustering.py:244-252): the likelihoods sharpened by
    tau = 100, and the posterior q = softmax_tau(softmax_tau(p) * softmax_tau2(P)[:len(p)]) whose
    entries weight each model's M-step. ``prior`` is the prior before this task's CRP update."""
    sharpened = softmax(likelihoods, tau)
    return sharpened, posterior(likelihoods, prior, tau, tau_prior, tau)


def choose(likelihoods, prior) -> int:
    """argmax_k q_k of :func:`posterior` with LLIRL's factors (env_clustering.py:235): an index
    into the candidates; index K (= the last, when the new model is a candidate) opens a cluster."""
    return int(np.argmax(posterior(likelihoods, prior)))
