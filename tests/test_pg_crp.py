"""LLIRL's clustering of tasks: the CRP prior, the likelihood, the posterior over clusters, the
(s, a) windows, the environment model's MSE gradient, and a toy sequence of two environments."""
import math

import numpy as np
import pytest

from dgcrl_ref.pg import crp
from dgcrl_ref.pg.env_models import (
    HIDDEN,
    ClusteringConfig,
    EnvModel,
    Episodes,
    cluster_tasks,
    task_data,
    windows,
)


# --- the CRP prior ------------------------------------------------------------------------


def test_prior_on_a_hand_worked_count_vector():
    # n = 3 + 1 + 2 = 6 tasks: P(k) = n_k / 7, P(new) = 1 / 7
    np.testing.assert_allclose(crp.crp_prior([3, 1, 2]), [3 / 7, 1 / 7, 2 / 7, 1 / 7], rtol=1e-15)
    np.testing.assert_allclose(crp.crp_prior([3, 1, 2], zeta=0.5), [3 / 6.5, 1 / 6.5, 2 / 6.5, 0.5 / 6.5])
    # LLIRL's initial prior (inference.py:26): one task in one cluster
    np.testing.assert_array_equal(crp.crp_prior([1]), [0.5, 0.5])


def llirl_recurrence(choices, zeta):
    """The prior as inference.py updates it in place, written from the formulas of crp.py's
    docstring: t counts tasks + 1; choices are 1-based, L + 1 opens a cluster."""
    prior, t, L = np.array([0.5, 0.5]), 2, 1
    for index in choices:
        t += 1
        shrink = (t - 2 + zeta) / (t - 1 + zeta)
        if index == L + 1:
            prior = np.append(prior * shrink, zeta / (t - 1 + zeta))
            prior[-2] = 1 / (t - 1 + zeta)
            L += 1
        else:
            prior[index - 1] = ((t - 2 + zeta) * prior[index - 1] + 1) / (t - 1 + zeta)
            others = np.arange(L + 1) != index - 1
            prior[others] *= shrink
    return prior


def test_prior_from_counts_equals_llirls_incremental_update():
    # zeta = 1, LLIRL's: its recurrence starts from (0.5, 0.5), the CRP's (1, zeta)/(1 + zeta)
    # only then
    zeta = 1.0
    choices = [1, 2, 2, 3, 1, 2, 4, 1]  # after task 0 in cluster 1
    counts = [1]
    for index in choices:
        if index == len(counts) + 1:
            counts.append(1)
        else:
            counts[index - 1] += 1
    np.testing.assert_allclose(crp.crp_prior(counts, zeta), llirl_recurrence(choices, zeta), rtol=1e-13)
    assert crp.crp_prior(counts, zeta).sum() == pytest.approx(1.0)


def test_prior_refuses_empty_or_zero_counts():
    with pytest.raises(ValueError):
        crp.crp_prior([])
    with pytest.raises(ValueError):
        crp.crp_prior([2, 0])


# --- the likelihood -----------------------------------------------------------------------


def test_likelihood_on_a_hand_worked_example():
    prediction = np.array([[0.0, 0.0], [1.0, 0.0]])
    target = np.zeros((2, 2))
    # squared errors 0 and 1; sigma = 0.5: exp(0) and exp(-1 / (2 * 0.25)) = exp(-2)
    expected = (1 + math.exp(-2)) / 2 / (math.sqrt(2 * math.pi) * 0.5)
    assert crp.likelihood(prediction, target, sigma=0.5) == pytest.approx(expected, rel=1e-15)
    # a perfect model: the one-dimensional normaliser 1 / (sqrt(2 pi) 0.25) = 1.5958, any d
    assert crp.likelihood(target, target) == pytest.approx(1 / (math.sqrt(2 * math.pi) * 0.25))


# --- the posterior over clusters ----------------------------------------------------------


def test_new_cluster_opens_when_no_model_explains_the_data():
    # cluster 1 explains nothing (p = 0), the new candidate well (p = 1.5); prior (1/2, 1/2)
    prior = crp.crp_prior([1])
    a = 1 / (1 + math.exp(1.5))  # softmax(p)_1
    product = np.array([a / 2, (1 - a) / 2])  # softmax(prior) = (1/2, 1/2)
    q_new = 1 / (1 + math.exp(product[0] - product[1]))
    q = crp.posterior([0.0, 1.5], prior)
    np.testing.assert_allclose(q, [1 - q_new, q_new], rtol=1e-14)
    np.testing.assert_allclose(q, [0.4213, 0.5787], atol=1e-4)
    assert crp.choose([0.0, 1.5], prior) == 1  # index K = 1: a new cluster


def test_existing_cluster_is_reused_when_it_explains_the_data():
    prior = crp.crp_prior([1])
    np.testing.assert_allclose(crp.posterior([1.5, 0.0], prior), [0.5787, 0.4213], atol=1e-4)
    assert crp.choose([1.5, 0.0], prior) == 0


def test_softmaxed_prior_outweighs_a_weak_advantage_of_the_new_model():
    # counts (2): P = (2/3, 1/3) -> softmax (0.58257, 0.41743); p = (0.1, 0.3) -> (0.45017,
    # 0.54983); products 0.26225 > 0.22952: the existing cluster, though the new model fits better
    q = crp.posterior([0.1, 0.3], crp.crp_prior([2]))
    assert q[0] > q[1]
    np.testing.assert_allclose(crp.softmax(crp.crp_prior([2])), [0.58257, 0.41743], atol=1e-5)
    assert crp.choose([0.1, 0.3], crp.crp_prior([2])) == 0


def test_e_step_sharpens_by_100_and_cuts_the_prior_to_the_models():
    sharpened, q = crp.e_step([1.5, 0.0], crp.crp_prior([1]))
    np.testing.assert_allclose(sharpened, [1.0, math.exp(-150)], rtol=1e-12)
    # products (1/2, ~0) times 100: q_2 = 1 / (1 + e^50)
    np.testing.assert_allclose(q[1], 1 / (1 + math.exp(50)), rtol=1e-9)
    # no cluster opened: one model, the prior (P(1), P(new)) cut to its first entry
    _, q_one = crp.e_step([0.7], crp.crp_prior([1]))
    np.testing.assert_array_equal(q_one, [1.0])


def test_softmax_is_llirls_mean_centred_one():
    v, tau = np.array([0.3, 1.2, -0.4]), 100.0
    llirl = np.exp((v - v.mean()) * tau)  # env_clustering.py:73-76
    np.testing.assert_allclose(crp.softmax(v, tau), llirl / llirl.sum(), rtol=1e-12)


# --- the windows of (s, a) pairs ----------------------------------------------------------


def test_windows_on_a_tiny_hand_made_trajectory():
    s = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    a = np.array([[10.0], [11.0], [12.0]])
    r = np.array([100.0, 101.0, 102.0])
    s2 = np.array([[20.0, 21.0], [22.0, 23.0], [24.0, 25.0]])
    # a second episode of one step, shorter than H = 2: no window
    episodes = Episodes([s, s[:1]], [a, a[:1]], [r, r[:1]], [s2, s2[:1]])
    x, y = windows(episodes, 2, "reward")
    np.testing.assert_array_equal(x, [[0, 1, 2, 3, 10, 11], [2, 3, 4, 5, 11, 12]])  # states, then actions
    np.testing.assert_array_equal(y, [[100, 101], [101, 102]])
    _, y = windows(episodes, 2, "state")
    np.testing.assert_array_equal(y, [[20, 21, 22, 23], [22, 23, 24, 25]])
    _, y = windows(episodes, 2, "both")
    np.testing.assert_array_equal(y, [[100, 101, 20, 21, 22, 23], [101, 102, 22, 23, 24, 25]])
    with pytest.raises(ValueError):
        windows(episodes, 4)
    with pytest.raises(ValueError):
        windows(episodes, 2, "transition")


def test_windows_of_a_full_batch_with_llirls_h():
    rng = np.random.default_rng(0)
    s, a = rng.standard_normal((16, 100, 2)), rng.standard_normal((16, 100, 2))
    x, y = windows(Episodes(s, a, s[..., 0], s + a))
    assert x.shape == (16 * 97, 4 * (2 + 2)) and y.shape == (16 * 97, 4)
    np.testing.assert_array_equal(x[97], np.concatenate([s[1, :4].ravel(), a[1, :4].ravel()]))


def test_task_data_collects_the_configured_batches():
    calls = []

    def collect(task, rng):
        calls.append(task)
        s = rng.standard_normal((2, 5, 1))
        return Episodes(s, s, s[..., 0], s)

    x, _ = task_data(collect, "t", 3, ClusteringConfig(h=4), np.random.default_rng(0))
    assert calls == ["t"] * 3 and len(x) == 3 * 2 * 2


# --- the environment model ----------------------------------------------------------------


def test_model_initialisation_is_xavier_uniform_with_zero_biases():
    model = EnvModel(16, 4, np.random.default_rng(0))
    assert model.sizes == (16, *HIDDEN, 4)
    p = model.net.p
    assert np.abs(p["0.weight"]).max() <= math.sqrt(6 / (16 + 200))
    assert np.abs(p["0.weight"]).max() > 0.9 * math.sqrt(6 / (16 + 200))
    assert all(not p[f"{i}.bias"].any() for i in range(3))


def test_mse_gradient_against_finite_differences():
    rng = np.random.default_rng(1)
    model = EnvModel(3, 2, rng, hidden=(4,))
    model.net.params += 0.1 * rng.standard_normal(model.net.params.size)  # non-zero biases too
    x, y = rng.standard_normal((5, 3)), rng.standard_normal((5, 2))
    model.mse_backward(x, y)
    analytic = model.net.grads.copy()

    def mse():
        return np.mean((model.predict(x) - y) ** 2)

    numeric = np.zeros_like(analytic)
    for i in range(analytic.size):
        keep = model.net.params[i]
        model.net.params[i] = keep + 1e-6
        up = mse()
        model.net.params[i] = keep - 1e-6
        numeric[i] = (up - mse()) / 2e-6
        model.net.params[i] = keep
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-10)


def test_copy_is_independent():
    model = EnvModel(3, 2, np.random.default_rng(2), hidden=(4,))
    twin = model.copy()
    np.testing.assert_array_equal(twin.net.params, model.net.params)
    twin.net.params += 1.0
    assert not np.array_equal(twin.net.params, model.net.params)


# --- the clustering of a toy sequence -----------------------------------------------------

# Two environments: reward r = +s or r = -s, s ~ U(-0.35, 0.35) (the scale at which a model
# that predicts 0, the universal one, beats the wrong model by most in likelihood). Tiny
# settings: 8 episodes of 20 steps, H = 2, 16 x 16 models.
TOY = ClusteringConfig(h=2, hidden=(16, 16), fit_epochs=30, update_epochs=3, lr=3e-3, batch_size=16)


def toy_collect(task, rng):
    s = rng.uniform(-0.35, 0.35, size=(8, 20, 1))
    a = rng.uniform(-0.1, 0.1, size=(8, 20, 1))
    return Episodes(s, a, task * s[..., 0], s + a)


def test_two_alternating_environments_get_two_clusters():
    ids, clustering = cluster_tasks([1, -1, 1, -1, 1, -1], toy_collect, TOY, np.random.default_rng(0))
    np.testing.assert_array_equal(ids, [0, 1, 0, 1, 0, 1])
    assert clustering.counts == [3, 3] and len(clustering.models) == 2
    assert [a.chosen for a in clustering.history] == [1, 0, 1, 0, 1]
    # task 1 opened cluster 1: the universal model beat cluster 0 on it
    first = clustering.history[0]
    assert first.likelihoods[1] > first.likelihoods[0] and len(first.prior) == 2


def test_same_seed_same_cluster_ids_and_models():
    runs = [cluster_tasks([1, -1, 1, -1], toy_collect, TOY, np.random.default_rng(7)) for _ in range(2)]
    (ids_a, a), (ids_b, b) = runs
    np.testing.assert_array_equal(ids_a, ids_b)
    for m, n in zip(a.models + [a.universal], b.models + [b.universal]):
        np.testing.assert_array_equal(m.net.params, n.net.params)


def test_new_cluster_starts_from_a_copy_of_the_universal_model():
    ids, clustering = cluster_tasks([1, -1], toy_collect, TOY, np.random.default_rng(3))
    universal = clustering.universal.net.params.copy()
    assert list(ids) == [0, 1]
    # the M-step trained the new cluster's model, not the universal one it was copied from
    assert not np.array_equal(clustering.models[1].net.params, universal)
    clustering.assign(task_data(toy_collect, -1, 1, TOY, np.random.default_rng(4)), np.random.default_rng(5))
    np.testing.assert_array_equal(clustering.universal.net.params, universal)
