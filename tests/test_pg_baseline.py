"""The linear feature baseline (dgcrl_ref.pg.baseline) and GAE (dgcrl_ref.pg.gae) on hand-worked
examples and against numpy.linalg.lstsq of a feature matrix built by hand."""
import numpy as np
import pytest

from dgcrl_ref.pg.baseline import LinearFeatureBaseline, features, solve_normal_equations
from dgcrl_ref.pg.gae import gae, normalize, normalized_gae, returns_to_go

# Two rollouts, horizon 3, one-dimensional observations; rollout 1 ends after 2 steps (its
# third observation, 7, is padding the features must ignore).
OBS = np.array([[[1.0], [-1.0]], [[2.0], [0.5]], [[3.0], [7.0]]])
MASK = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 0.0]])


def test_features_hand_worked():
    x = features(OBS, MASK)
    assert x.shape == (3, 2, 2 * 1 + 4)
    # (s, s^2, a, a^2, a^3, 1) with a = step / 100, steps counted from 1
    np.testing.assert_allclose(x[0, 0], [1, 1, 0.01, 1e-4, 1e-6, 1], rtol=1e-12)
    np.testing.assert_allclose(x[1, 0], [2, 4, 0.02, 4e-4, 8e-6, 1], rtol=1e-12)
    np.testing.assert_allclose(x[2, 0], [3, 9, 0.03, 9e-4, 2.7e-5, 1], rtol=1e-12)
    np.testing.assert_allclose(x[0, 1], [-1, 1, 0.01, 1e-4, 1e-6, 1], rtol=1e-12)
    np.testing.assert_allclose(x[1, 1], [0.5, 0.25, 0.02, 4e-4, 8e-6, 1], rtol=1e-12)
    np.testing.assert_array_equal(x[2, 1], 0.0)


def random_batch(seed=0, H=12, B=6, n=3):
    rng = np.random.default_rng(seed)
    mask = np.ones((H, B))
    for b, end in ((1, 5), (4, 9), (5, 1)):
        mask[end:, b] = 0
    obs = rng.normal(size=(H, B, n))  # garbage on padded steps: must not matter
    rewards = rng.normal(size=(H, B))
    return obs, rewards, mask


def feature_matrix_by_hand(obs, mask):
    rows = []
    for t in range(obs.shape[0]):
        for b in range(obs.shape[1]):
            if mask[t, b]:
                k = int(mask[: t + 1, b].sum())  # this rollout's step count, from 1
                s, a = obs[t, b], k / 100.0
                rows.append(np.concatenate([s, s**2, [a, a**2, a**3, 1.0]]))
            else:
                rows.append(np.zeros(2 * obs.shape[2] + 4))
    return np.array(rows)


def test_fit_is_ridge_least_squares_of_the_hand_built_features():
    obs, rewards, mask = random_batch()
    y = returns_to_go(rewards, mask, 0.95)
    baseline = LinearFeatureBaseline(obs.shape[2])
    baseline.fit(obs, y, mask)
    X = feature_matrix_by_hand(obs, mask)
    np.testing.assert_allclose(features(obs, mask).reshape(X.shape), X, rtol=1e-14, atol=0)
    # ridge: min ||X w - y||^2 + lambda ||w||^2 is least squares on [X; sqrt(lambda) I]
    lam, F = 1e-5, X.shape[1]
    aug_X = np.vstack([X, np.sqrt(lam) * np.eye(F)])
    aug_y = np.concatenate([y.reshape(-1), np.zeros(F)])
    w_direct, *_ = np.linalg.lstsq(aug_X, aug_y, rcond=None)
    np.testing.assert_allclose(baseline.weights, w_direct, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(baseline.weights, np.linalg.solve(X.T @ X + lam * np.eye(F), X.T @ y.reshape(-1)),
                               rtol=1e-9, atol=1e-12)
    V = baseline.predict(obs, mask)
    np.testing.assert_allclose(V.reshape(-1), X @ baseline.weights, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(V[mask == 0], 0.0)


def test_retry_adds_ten_to_lambda_when_singular():
    # X^T X + 1e-5 I has an exactly zero first column: the first solve fails as gels would.
    XtX = np.diag([-1e-5, 1.0, 2.0])
    Xty = np.array([1.0, 2.0, 3.0])
    w = solve_normal_equations(XtX, Xty, 1e-5)
    lam = 1e-5 + 10.0
    np.testing.assert_allclose(w, Xty / (np.diag(XtX) + lam), rtol=1e-12)


def test_gives_up_after_five_singular_solves():
    lams = [1e-5]
    for _ in range(4):
        lams.append(lams[-1] + 10.0)
    XtX = np.diag([-lam for lam in lams])  # try k zeroes column k exactly
    with pytest.raises(np.linalg.LinAlgError):
        solve_normal_equations(XtX, np.ones(5), 1e-5)
    XtX6 = np.diag([-lam for lam in lams] + [1.0])  # well posed for the 6th lambda: never tried
    with pytest.raises(np.linalg.LinAlgError):
        solve_normal_equations(XtX6, np.ones(6), 1e-5)


# --- GAE ------------------------------------------------------------------------------------
REWARDS = np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 99.0]])  # 99: padding, never counted
VALUES = np.array([[0.5, 1.0], [1.0, 2.0], [2.0, 5.0]])


def test_returns_to_go_hand_worked():
    R = returns_to_go(REWARDS, MASK, 0.5)
    # rollout 0: 3, 2 + 0.5 * 3, 1 + 0.5 * 3.5; rollout 1 (2 steps): 0, 4, 2 + 0.5 * 4
    np.testing.assert_allclose(R, [[2.75, 4.0], [3.5, 4.0], [3.0, 0.0]], rtol=1e-15)


def test_gae_hand_worked_with_mask():
    A = gae(REWARDS, MASK, VALUES, gamma=0.5, tau=0.5)
    # rollout 0: deltas 1 + .5*1 - .5 = 1, 2 + .5*2 - 1 = 2, 3 + 0 - 2 = 1;
    #   A = 1 + .25 * 2.25, 2 + .25 * 1, 1
    # rollout 1: deltas 2 + .5*2 - 1 = 2, 4 + 0 - 2 = 2 (no value after its end), 0;
    #   A = 2 + .25 * 2, 2, 0
    np.testing.assert_allclose(A, [[1.5625, 2.5], [2.25, 2.0], [1.0, 0.0]], rtol=1e-15)


def test_gae_with_tau_one_is_returns_minus_values():
    obs, rewards, mask = random_batch(seed=3)
    values = np.random.default_rng(4).normal(size=mask.shape)
    A = gae(rewards, mask, values, gamma=0.95, tau=1.0)
    np.testing.assert_allclose(A, returns_to_go(rewards, mask, 0.95) - values * mask, rtol=0, atol=1e-12)


def test_normalize_hand_worked_over_reached_steps_only():
    x = np.array([[1.0, 2.0], [3.0, 100.0]])
    m = np.array([[1.0, 1.0], [1.0, 0.0]])
    sigma = np.sqrt(2.0 / 3.0)  # population std of 1, 2, 3; mean 2
    out = normalize(x, m)
    np.testing.assert_allclose(out, np.array([[-1.0, 0.0], [1.0, -2.0]]) / (sigma + 1e-8), rtol=1e-15)


def test_normalize_ignores_padding_and_uses_eps_1e_8():
    obs, rewards, mask = random_batch(seed=6)
    x = np.random.default_rng(7).normal(3.0, 2.0, mask.shape)
    out = normalize(x, mask)
    valid = x[mask == 1]
    mu, sigma = valid.mean(), valid.std()  # ddof 0
    np.testing.assert_allclose(out[mask == 1], (valid - mu) / (sigma + 1e-8), rtol=1e-13)
    np.testing.assert_allclose(out[mask == 0], -mu / (sigma + 1e-8), rtol=1e-13)
    x2 = x.copy()
    x2[mask == 0] = 1e6
    np.testing.assert_array_equal(normalize(x2, mask), out)
    # a constant batch: sigma = 0, eps keeps it finite
    np.testing.assert_array_equal(normalize(np.full((2, 2), 5.0), np.ones((2, 2))), 0.0)


def test_normalized_gae_of_the_fitted_baseline():
    """The LLIRL PPO's advantages (llirl ppo.py:31-34): fit, predict, GAE, normalise."""
    obs, rewards, mask = random_batch(seed=8)
    baseline = LinearFeatureBaseline(obs.shape[2])
    baseline.fit(obs, returns_to_go(rewards, mask, 0.95), mask)
    V = baseline.predict(obs, mask)
    A = normalized_gae(rewards, mask, V, 0.95)
    np.testing.assert_allclose(A[mask == 1].mean(), 0.0, atol=1e-12)
    np.testing.assert_allclose(A[mask == 1].std(), 1.0, rtol=1e-7)
