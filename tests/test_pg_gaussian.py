"""The Gaussian MLP policy of the policy-gradient baselines: its density against the formula, the
gradient of the weighted log-likelihood against finite differences, the log-std clamp, the
initialisation, and the one flat parameter vector."""
import math

import numpy as np
import pytest

from dgcrl_ref.pg.gaussian import MAX_STD, MIN_STD, GaussianPolicy, init_params
from gradcheck import numeric_grad


def tiny_policy(seed=0, log_std=(0.3, -0.4)):
    """sizes (2, 3, 3, 2), float64, biases moved off zero so every parameter matters."""
    rng = np.random.default_rng(seed)
    policy = GaussianPolicy(2, 2, rng, hidden=(3, 3))
    policy.mlp.params += rng.uniform(-0.3, 0.3, policy.mlp.params.shape)
    policy.log_std[:] = log_std
    return policy, rng


def test_log_prob_is_the_log_of_the_product_of_normal_densities():
    policy, rng = tiny_policy()
    obs, actions = rng.standard_normal((5, 2)), rng.standard_normal((5, 2))
    mu, sigma = policy.mean(obs), np.exp(np.array([0.3, -0.4]))
    per_dim = np.exp(-((actions - mu) ** 2) / (2 * sigma**2)) / (sigma * math.sqrt(2 * math.pi))
    density = np.prod(per_dim, axis=1)
    np.testing.assert_allclose(policy.log_prob(obs, actions), np.log(density), rtol=1e-13)


def test_log_prob_keeps_leading_shape():
    policy, rng = tiny_policy()
    obs, actions = rng.standard_normal((4, 3, 2)), rng.standard_normal((4, 3, 2))
    flat = policy.log_prob(obs.reshape(12, 2), actions.reshape(12, 2))
    np.testing.assert_array_equal(policy.log_prob(obs, actions), flat.reshape(4, 3))


def test_weighted_log_prob_gradient_matches_finite_differences():
    policy, rng = tiny_policy(seed=1)
    obs, actions = rng.standard_normal((7, 2)), rng.standard_normal((7, 2))
    w = rng.standard_normal(7)
    grad = policy.grad_log_prob_weighted(obs, actions, w)

    def f():
        return float(np.sum(w * policy.log_prob(obs, actions)))

    numeric = numeric_grad(f, policy.params)
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-8)
    assert np.all(grad[-2:] != 0) and np.count_nonzero(grad) > grad.size // 2


def test_gradient_takes_any_leading_shape():
    policy, rng = tiny_policy(seed=2)
    obs, actions = rng.standard_normal((3, 4, 2)), rng.standard_normal((3, 4, 2))
    w = rng.standard_normal((3, 4))
    g = policy.grad_log_prob_weighted(obs, actions, w)
    np.testing.assert_allclose(g, policy.grad_log_prob_weighted(obs.reshape(12, 2), actions.reshape(12, 2),
                                                                w.reshape(12)), rtol=1e-14)


def test_log_std_clamp_bounds_sigma_and_stops_its_gradient():
    policy, rng = tiny_policy(log_std=(math.log(MIN_STD) - 3.0, math.log(MAX_STD) + 1.0))
    np.testing.assert_allclose(policy.std, [MIN_STD, MAX_STD], rtol=1e-12)
    obs, actions = rng.standard_normal((4, 2)), rng.standard_normal((4, 2)) * 1e-7
    g = policy.grad_log_prob_weighted(obs, actions, np.ones(4))
    np.testing.assert_array_equal(g[-2:], 0.0)  # torch's clamp passes no gradient outside [lo, hi]


def test_initialisation_is_xavier_uniform_zero_bias_unit_std():
    rng = np.random.default_rng(3)
    policy = GaussianPolicy(2, 2, rng)  # the LLIRL shape, 2 x 200
    assert policy.sizes == (2, 200, 200, 2)
    for i, (fan_in, fan_out) in enumerate([(2, 200), (200, 200), (200, 2)]):
        W, b = policy.mlp.p[f"{i}.weight"], policy.mlp.p[f"{i}.bias"]
        bound = math.sqrt(6.0 / (fan_in + fan_out))
        assert np.abs(W).max() <= bound and np.abs(W).max() > 0.95 * bound
        np.testing.assert_allclose(W.var(), bound**2 / 3, rtol=0.2)  # U(-a, a) has variance a^2 / 3
        np.testing.assert_array_equal(b, 0.0)
    np.testing.assert_array_equal(policy.log_std, 0.0)
    np.testing.assert_array_equal(policy.std, 1.0)


def test_same_seed_same_policy_and_samples():
    a, b = GaussianPolicy(2, 2, np.random.default_rng(5)), GaussianPolicy(2, 2, np.random.default_rng(5))
    np.testing.assert_array_equal(a.params, b.params)
    obs = np.ones((16, 2))
    np.testing.assert_array_equal(a.sample(obs, np.random.default_rng(9)),
                                  b.sample(obs, np.random.default_rng(9)))
    assert not np.array_equal(a.params, GaussianPolicy(2, 2, np.random.default_rng(6)).params)


def test_sample_is_mean_plus_std_times_standard_normal():
    policy, rng = tiny_policy()
    obs = rng.standard_normal((6, 2))
    eps = np.random.default_rng(4).standard_normal((6, 2))
    np.testing.assert_array_equal(policy.sample(obs, np.random.default_rng(4)),
                                  policy.mean(obs) + policy.std * eps)


def test_flat_parameters_are_the_network():
    policy, rng = tiny_policy()
    obs = rng.standard_normal((3, 2))
    theta, before = policy.flat(), policy.mean(obs)
    policy.set_flat(theta + 0.1)
    assert not np.allclose(policy.mean(obs), before)
    np.testing.assert_array_equal(policy.log_std, np.array([0.3, -0.4]) + 0.1)
    policy.set_flat(theta)
    np.testing.assert_array_equal(policy.flat(), theta)
    np.testing.assert_array_equal(policy.mean(obs), before)
    assert policy.params.size == policy.mlp.params.size + 2
    with pytest.raises(ValueError):
        policy.set_flat(theta[:-1])


def test_init_params_draws_weights_only():
    rng = np.random.default_rng(0)
    params = init_params((2, 3, 2), rng)
    assert list(params) == ["0.weight", "0.bias", "1.weight", "1.bias"]
    np.testing.assert_array_equal(params["0.bias"], 0.0)
    np.testing.assert_array_equal(params["1.bias"], 0.0)
