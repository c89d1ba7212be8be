"""PPO's clipped surrogate and its update (dgcrl_ref.pg.ppo): hand-worked numbers, finite
differences, and torch autograd (the LLIRL code's own formulation) where torch is installed."""
import math

import numpy as np
import pytest

from dgcrl_ref.adam import Adam
from dgcrl_ref.pg.ppo import clip_grad_norm, clipped_surrogate, ppo_loss, ppo_update

EPS = 0.2
# (r, A, m): inside the clip range, clipped above / below with either sign of A, exactly on
# each bound (a tie of the two terms whose gradient still passes), A = 0, a padded step.
CASES = np.array([
    (1.0, 2.0, 1),    # inside: min = r A = 2,        dmin/dr = A = 2
    (1.5, 1.0, 1),    # r > 1.2, A > 0: clipped 1.2,   dmin/dr = 0
    (1.5, -1.0, 1),   # r > 1.2, A < 0: unclipped -1.5, dmin/dr = A = -1
    (0.5, 1.0, 1),    # r < 0.8, A > 0: unclipped 0.5,  dmin/dr = 1
    (0.5, -2.0, 1),   # r < 0.8, A < 0: clipped -1.6,   dmin/dr = 0
    (1.2, 3.0, 1),    # on the upper bound: 3.6,        dmin/dr = 3
    (0.8, -1.0, 1),   # on the lower bound: -0.8,       dmin/dr = -1
    (2.0, 0.0, 1),    # A = 0: 0,                       dmin/dr = 0
    (3.0, 5.0, 0),    # padded: not counted
])
R, A, M = CASES[:, 0], CASES[:, 1], CASES[:, 2]
MIN_BY_HAND = np.array([2.0, 1.2, -1.5, 0.5, -1.6, 3.6, -0.8, 0.0, 0.0])
DMIN_BY_HAND = np.array([2.0, 0.0, -1.0, 1.0, 0.0, 3.0, -1.0, 0.0, 0.0])
N = 8


def test_clipped_surrogate_hand_worked():
    L, dL_dr = clipped_surrogate(R, A, M, EPS)
    assert L == pytest.approx(-3.4 / N, abs=1e-15)  # sum of the counted minima: 3.4
    assert L == pytest.approx(-np.sum(MIN_BY_HAND) / N, abs=1e-15)
    np.testing.assert_allclose(dL_dr, -DMIN_BY_HAND / N, rtol=0, atol=1e-15)


def test_ppo_loss_hand_worked_gradient_is_minus_A_r_over_N_where_unclipped():
    logp_old = np.linspace(-2.0, 1.0, R.size)
    L, dL_dlogp = ppo_loss(logp_old + np.log(R), logp_old, A, M, EPS)
    assert L == pytest.approx(-3.4 / N, abs=1e-12)
    # the loss sees exp(log r), r within rounding, so the two cases on a bound may fall either
    # side of it; the others: the unclipped term is the smaller (or A = 0) ...
    active = np.array([0, 2, 3, 7])
    np.testing.assert_allclose(dL_dlogp[active], (-A * R / N)[active], rtol=1e-12, atol=1e-15)
    # ... or the clipped one is, or the step is padded: no gradient.
    off = np.array([1, 4, 7, 8])
    np.testing.assert_array_equal(dL_dlogp[off], 0.0)


def test_ppo_loss_needs_a_reached_step():
    with pytest.raises(ValueError):
        ppo_loss(np.zeros(3), np.zeros(3), np.ones(3), np.zeros(3))


def random_batch(rng, H=7, B=5):
    """log-ratios kept 0.02 away from log 0.8 and log 1.2 (the kinks), both signs of A,
    two early-ended episodes."""
    logp_old = rng.normal(-1.0, 1.0, (H, B))
    delta = rng.uniform(-0.6, 0.6, (H, B))
    for kink in (math.log(1 - EPS), math.log(1 + EPS)):
        near = np.abs(delta - kink) < 0.02
        delta[near] += 0.05
    mask = np.ones((H, B))
    mask[4:, 1] = 0
    mask[2:, 3] = 0
    return logp_old + delta, logp_old, rng.normal(0.0, 1.5, (H, B)), mask


def test_ppo_gradient_matches_central_finite_differences():
    rng = np.random.default_rng(11)
    logp_new, logp_old, adv, mask = random_batch(rng)
    ratio = np.exp(logp_new - logp_old)
    assert np.any(ratio > 1 + EPS) and np.any(ratio < 1 - EPS)  # both clips are exercised
    _, grad = ppo_loss(logp_new, logp_old, adv, mask, EPS)
    h = 1e-6
    fd = np.zeros_like(logp_new)
    for idx in np.ndindex(logp_new.shape):
        up, down = logp_new.copy(), logp_new.copy()
        up[idx] += h
        down[idx] -= h
        L_up, L_down = (ppo_loss(x, logp_old, adv, mask, EPS)[0] for x in (up, down))
        fd[idx] = (L_up - L_down) / (2 * h)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-8)
    assert np.all(grad[mask == 0] == 0)
    assert np.count_nonzero(grad) < np.count_nonzero(mask)  # some steps are clipped to 0


def test_clip_grad_norm_hand_worked():
    g = np.array([3.0, 4.0])
    assert clip_grad_norm(g, 1.0) == 5.0
    np.testing.assert_allclose(g, np.array([3.0, 4.0]) / (5.0 + 1e-6), rtol=1e-15)
    small = np.array([0.3, 0.4])
    clip_grad_norm(small, 1.0)
    np.testing.assert_array_equal(small, [0.3, 0.4])  # scale min(1, 1 / (0.5 + 1e-6)) = 1


class LinearGaussian:
    """A tiny policy for the update tests: a ~ N(W s + b, diag(exp(logstd))^2), parameters flat
    as [W (d x n), b (d), logstd (d)]; log pi sums over action dimensions."""

    def __init__(self, obs, actions, theta):
        self.obs, self.actions, self.theta = obs, actions, theta
        self.d, self.n = actions.shape[-1], obs.shape[-1]

    def unpack(self):
        d, n = self.d, self.n
        return self.theta[: d * n].reshape(d, n), self.theta[d * n: d * n + d], self.theta[d * n + d:]

    def z(self):
        W, b, logstd = self.unpack()
        return (self.actions - (self.obs @ W.T + b)) / np.exp(logstd), logstd

    def logp(self):
        z, logstd = self.z()
        return np.sum(-0.5 * z**2 - logstd - 0.5 * math.log(2 * math.pi), axis=-1)

    def grad(self, w):
        """d/dtheta sum w log pi: d/dmu = z / std, d/dlogstd = z^2 - 1."""
        z, logstd = self.z()
        dmu = w[..., None] * z / np.exp(logstd)
        return np.concatenate([
            np.einsum("tbd,tbn->dn", dmu, self.obs).ravel(),
            dmu.sum(axis=(0, 1)),
            np.einsum("tb,tbd->d", w, z**2 - 1),
        ])


def update_problem(seed=5, H=6, B=4, n=3, d=2):
    rng = np.random.default_rng(seed)
    mask = np.ones((H, B))
    mask[3:, 2] = 0
    obs = rng.normal(size=(H, B, n)) * mask[..., None]  # zero-padded, as the sampler pads
    actions = rng.normal(size=(H, B, d)) * mask[..., None]
    adv = rng.normal(0.0, 3.0, (H, B))
    theta0 = rng.normal(0.0, 0.3, d * n + 2 * d)
    return obs, actions, adv, mask, theta0


def test_policy_gradient_of_the_fake_policy_matches_finite_differences():
    obs, actions, adv, mask, theta0 = update_problem()
    pol = LinearGaussian(obs, actions, theta0.copy())
    w = adv * mask
    g = pol.grad(w)
    h = 1e-6
    for i in range(theta0.size):
        pol.theta[:] = theta0
        pol.theta[i] += h
        up = np.sum(w * pol.logp())
        pol.theta[i] -= 2 * h
        down = np.sum(w * pol.logp())
        assert g[i] == pytest.approx((up - down) / (2 * h), abs=1e-7)


def test_first_epoch_is_the_plain_policy_gradient():
    """pi_old is the policy before the update, so r = 1 in epoch 1: L = -sum(m A) / N and the
    gradient is -(1/N) grad sum m A log pi (no clip is active)."""
    obs, actions, adv, mask, theta0 = update_problem()
    pol = LinearGaussian(obs, actions, theta0.copy())
    seen = []

    def grad_fn(w):
        seen.append(w.copy())
        return pol.grad(w)

    stats = ppo_update(pol.logp, grad_fn, Adam(pol.theta, np.zeros_like(pol.theta), 1e-3), adv, mask)
    assert len(seen) == 5 and stats.losses.shape == (5,)
    assert stats.losses[0] == pytest.approx(-np.sum(adv * mask) / mask.sum(), abs=1e-14)
    np.testing.assert_allclose(seen[0], -adv * mask / mask.sum(), rtol=1e-15, atol=0)
    assert not np.array_equal(pol.theta, theta0)


def test_ppo_update_matches_torch_llirl_loop():
    """5 epochs of the LLIRL PPO step (llirl myrllib/algorithms/ppo.py:51-85, clip=True) in
    torch autograd against ours, with a large lr so that ratios leave the clip range and the
    gradient norm is clipped."""
    torch = pytest.importorskip("torch")
    obs, actions, adv, mask, theta0 = update_problem()
    lr = 0.05
    pol = LinearGaussian(obs, actions, theta0.copy())
    stats = ppo_update(pol.logp, pol.grad, Adam(pol.theta, np.zeros_like(pol.theta), lr), adv, mask)
    assert stats.grad_norms[0] > 1.0  # the clip is active
    ratio_last = np.exp(pol.logp() - LinearGaussian(obs, actions, theta0).logp())
    assert np.any(np.abs(ratio_last - 1) > EPS)  # and so is PPO's

    d, n = actions.shape[-1], obs.shape[-1]
    t = torch.tensor(theta0)
    W = t[: d * n].reshape(d, n).clone().requires_grad_(True)
    b = t[d * n: d * n + d].clone().requires_grad_(True)
    logstd = t[d * n + d:].clone().requires_grad_(True)
    opt = torch.optim.Adam([W, b, logstd], lr=lr)
    To, Ta, TA, Tm = (torch.tensor(x) for x in (obs, actions, adv, mask))

    def pi():
        return torch.distributions.Normal(To @ W.T + b, torch.exp(logstd).expand(To.shape[:2] + (d,)))

    old = pi()
    old = torch.distributions.Normal(old.loc.detach(), old.scale.detach())
    for _ in range(5):
        log_ratio = torch.sum(pi().log_prob(Ta) - old.log_prob(Ta), dim=2)
        ratio = torch.exp(log_ratio)
        surr = torch.min(TA * ratio, TA * torch.clamp(ratio, 1 - EPS, 1 + EPS))
        loss = -torch.sum(surr * Tm) / torch.sum(Tm)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_([W, b, logstd], 1.0)
        opt.step()
    theirs = torch.cat([W.detach().ravel(), b.detach(), logstd.detach()]).numpy()
    np.testing.assert_allclose(pol.theta, theirs, rtol=0, atol=1e-10)


def test_surrogate_gradient_matches_torch_autograd_with_ties():
    torch = pytest.importorskip("torch")
    rng = np.random.default_rng(2)
    r = np.concatenate([R, rng.uniform(0.3, 2.0, 40)])
    adv = np.concatenate([A, rng.normal(0, 1, 40)])
    m = np.concatenate([M, (rng.uniform(size=40) < 0.8).astype(float)])
    L, dL_dr = clipped_surrogate(r, adv, m, EPS)
    tr = torch.tensor(r, requires_grad=True)
    tA, tm = torch.tensor(adv), torch.tensor(m)
    surr = torch.min(tA * tr, tA * torch.clamp(tr, 1 - EPS, 1 + EPS))
    tL = -torch.sum(surr * tm) / torch.sum(tm)
    tL.backward()
    assert L == pytest.approx(tL.item(), abs=1e-15)
    np.testing.assert_allclose(dL_dr, tr.grad.numpy(), rtol=0, atol=1e-15)


def test_ppo_loss_gradient_matches_torch_autograd():
    torch = pytest.importorskip("torch")
    logp_new, logp_old, adv, mask = random_batch(np.random.default_rng(4))
    L, grad = ppo_loss(logp_new, logp_old, adv, mask, EPS)
    tl = torch.tensor(logp_new, requires_grad=True)
    ratio = torch.exp(tl - torch.tensor(logp_old))
    tA, tm = torch.tensor(adv), torch.tensor(mask)
    tL = -torch.sum(torch.min(tA * ratio, tA * torch.clamp(ratio, 1 - EPS, 1 + EPS)) * tm) / torch.sum(tm)
    tL.backward()
    assert L == pytest.approx(tL.item(), abs=1e-14)
    np.testing.assert_allclose(grad, tl.grad.numpy(), rtol=0, atol=1e-14)
