"""MAML's second-order meta-gradient: the exact Hessian-vector product of the inner loss against
finite differences of its gradient (and torch's double backward), the meta-gradient against
finite differences of L_out(theta - alpha grad L_in(theta)) on fixed rollouts and against torch
autograd through the inner step (create_graph=True), one full PPO meta-update against the same
loop in torch, and determinism of meta-training on navigation."""
import math

import gymnasium as gym
import numpy as np
import pytest

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref.pg import gae
from dgcrl_ref.pg.baseline import LinearFeatureBaseline
from dgcrl_ref.pg.gaussian import GaussianPolicy
from dgcrl_ref.pg.hvp import LOG_STD_HI, LOG_STD_LO, hvp_surrogate, unflatten
from dgcrl_ref.pg.maml import (
    TaskRollouts,
    advantages,
    inner_weights,
    make_optimiser,
    meta_objective,
    meta_train,
    meta_update,
    old_log_probs,
)
from dgcrl_ref.pg.gae import returns_to_go
from dgcrl_ref.pg.reinforce import GAMMA, loss_gradient
from dgcrl_ref.pg.sampler import Batch
from dgcrl_ref.presets import get_preset
from gradcheck import synthetic_batch

ALPHA = 0.3  # larger than LLIRL's 0.02 so that the second-order term is far from negligible


def tiny_policy(seed=0, hidden=(3, 4)):
    rng = np.random.default_rng(seed)
    policy = GaussianPolicy(2, 2, rng, hidden=hidden)
    policy.mlp.params += rng.uniform(-0.3, 0.3, policy.mlp.params.shape)
    policy.log_std[:] = [0.2, -0.3]
    return policy, rng


def synthetic_tasks(rng, K=2, baseline=None):
    tasks = []
    for lengths in [(6, 3, 1, 5), (2, 6, 6, 4), (5, 5, 1, 6)][:K]:
        train, valid = synthetic_batch(rng, lengths=lengths), synthetic_batch(rng, lengths=lengths[::-1])
        tasks.append(TaskRollouts(np.zeros(2), train, valid, inner_weights(train, baseline),
                                  advantages(valid, baseline)))
    return tasks


def shifted(logp, rng):
    """pi_old = pi_theta' moved by U(-0.4, 0.4) in log-density, so that some ratios are clipped; a
    ratio within 1% of a clip bound (0.8, 1.2) is moved 0.05 further in log, clear of the kink."""
    log_r = -rng.uniform(-0.4, 0.4, logp.shape)
    for bound in (math.log(0.8), math.log(1.2)):
        near = np.abs(log_r - bound) < 0.01
        log_r[near] += 0.05
    return logp - log_r


def fd_gradient(f, theta, eps):
    g = np.zeros_like(theta)
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = eps
        g[i] = (f(theta + e) - f(theta - e)) / (2 * eps)
    return g


# -- the Hessian-vector product ----------------------------------------------------------------
def test_hvp_matches_central_differences_of_the_reinforce_gradient():
    policy, rng = tiny_policy()
    batch = synthetic_batch(rng)
    theta = policy.flat()
    for _ in range(3):
        v = rng.standard_normal(theta.size)
        hv = hvp_surrogate(policy, batch, v)
        eps = 1e-6  # central difference: error O(eps^2 |d^3 L|) + O(1e-16 / eps), ~1e-10 here
        policy.set_flat(theta + eps * v)
        g_plus = loss_gradient(policy, batch)
        policy.set_flat(theta - eps * v)
        g_minus = loss_gradient(policy, batch)
        policy.set_flat(theta)
        fd = (g_plus - g_minus) / (2 * eps)
        np.testing.assert_allclose(hv, fd, rtol=0, atol=1e-8 * max(1.0, np.abs(hv).max()))
        assert np.abs(hv).max() > 0.1  # a real test: H v is not small


def test_hvp_is_symmetric_and_linear():
    policy, rng = tiny_policy(1)
    batch = synthetic_batch(rng)
    u, v = rng.standard_normal((2, policy.params.size))
    Hu, Hv = hvp_surrogate(policy, batch, u), hvp_surrogate(policy, batch, v)
    assert u @ Hv == pytest.approx(v @ Hu, rel=1e-12)
    np.testing.assert_allclose(hvp_surrogate(policy, batch, 2 * u - v), 2 * Hu - Hv, rtol=1e-12, atol=1e-12)


def test_hvp_is_zero_on_a_clamped_log_std():
    # log_std[0] below log(1e-6): sigma_0 is the constant 1e-6, so no gradient and no curvature in it.
    policy, rng = tiny_policy(2)
    policy.log_std[:] = [LOG_STD_LO - 0.5, 0.1]
    batch = synthetic_batch(rng)
    theta = policy.flat()
    v = rng.standard_normal(theta.size)
    hv = hvp_surrogate(policy, batch, v)
    assert hv[-2] == 0.0
    eps = 1e-6
    policy.set_flat(theta + eps * v)
    g_plus = loss_gradient(policy, batch)
    policy.set_flat(theta - eps * v)
    g_minus = loss_gradient(policy, batch)
    fd = (g_plus - g_minus) / (2 * eps)
    # sigma_0 = 1e-6 makes the loss ~1e12 in scale: compare relative to it.
    np.testing.assert_allclose(hv, fd, rtol=0, atol=1e-6 * np.abs(hv).max())


def test_hvp_takes_theta_without_touching_the_policy():
    policy, rng = tiny_policy(3)
    batch = synthetic_batch(rng)
    theta = policy.flat()
    other = theta + 0.1 * rng.standard_normal(theta.size)
    v = rng.standard_normal(theta.size)
    hv_other = hvp_surrogate(policy, batch, v, theta=other)
    np.testing.assert_array_equal(policy.params, theta)
    policy.set_flat(other)
    np.testing.assert_array_equal(hvp_surrogate(policy, batch, v), hv_other)


# -- the meta-gradient --------------------------------------------------------------------------
def test_meta_gradient_matches_central_differences_of_the_adapted_loss():
    """d/dtheta L_out(theta - alpha grad L_in(theta)) with fixed rollouts and a fixed pi_old chosen
    so that some ratios are clipped, others not (none near a clip boundary)."""
    policy, rng = tiny_policy(4)
    tasks = synthetic_tasks(rng, K=2)
    theta = policy.flat()
    logp_at_theta = old_log_probs(policy, tasks, ALPHA)
    logp_old = shifted(logp_at_theta, rng)
    r = np.exp(logp_at_theta - logp_old)
    reached = np.stack([t.valid.mask for t in tasks]) > 0
    assert np.min(np.abs(r[reached] - 0.8)) > 1e-3 and np.min(np.abs(r[reached] - 1.2)) > 1e-3
    assert np.any(np.abs(r[reached] - 1) > 0.2) and np.any(np.abs(r[reached] - 1) < 0.2)

    def loss(th):
        policy.set_flat(th)
        return meta_objective(policy, tasks, logp_old, ALPHA)[0]

    fd = fd_gradient(loss, theta, 1e-6)
    policy.set_flat(theta)
    _, grad = meta_objective(policy, tasks, logp_old, ALPHA)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-8 * np.abs(grad).max())
    # The second-order term matters: the first-order gradient sum_k u_k is far outside the tolerance.
    _, first = meta_objective(policy, tasks, logp_old, ALPHA, first_order=True)
    assert np.abs(grad - fd).max() < 1e-4 * np.abs(first - fd).max()


def test_inner_weights_with_the_baseline_are_normalised_gae():
    rng = np.random.default_rng(5)
    batch = synthetic_batch(rng)
    base = LinearFeatureBaseline(2)
    w = inner_weights(batch, base)
    base.fit(batch.obs, gae.returns_to_go(batch.rewards, batch.mask, 0.95), batch.mask)
    A = gae.normalized_gae(batch.rewards, batch.mask, base.predict(batch.obs, batch.mask), 0.95, 1.0)
    np.testing.assert_array_equal(w, -(A * batch.mask) / batch.mask.sum())
    R = returns_to_go(batch.rewards, batch.mask, GAMMA)
    np.testing.assert_array_equal(inner_weights(batch), -(R * batch.mask) / batch.mask.sum())


def test_first_epoch_ratio_is_one():
    policy, rng = tiny_policy(6)
    tasks = synthetic_tasks(rng, K=3)
    logp_old = old_log_probs(policy, tasks, ALPHA)
    loss, _ = meta_objective(policy, tasks, logp_old, ALPHA)
    A = np.stack([t.advantages for t in tasks])
    m = np.stack([t.valid.mask for t in tasks])
    assert loss == -float(np.sum(A * m) / np.sum(m))


# -- against torch ------------------------------------------------------------------------------
def torch_setup():
    torch = pytest.importorskip("torch")
    from torch.distributions import Normal

    def params_of(policy):
        """Leaf tensors in our flat order: 0.weight, 0.bias, ..., log_std (weights (out, in))."""
        layers, log_std = unflatten(policy.flat(), policy.sizes)
        leaves = [torch.tensor(a, dtype=torch.float64, requires_grad=True) for W, b in layers for a in (W, b)]
        return leaves + [torch.tensor(log_std, dtype=torch.float64, requires_grad=True)]

    def log_prob(params, obs, actions):
        """LLIRL's NormalMLPPolicy.forward then Normal.log_prob summed over action dims."""
        *linear, log_std = params
        h = torch.as_tensor(obs)
        n = len(linear) // 2
        for i in range(n):
            h = torch.nn.functional.linear(h, linear[2 * i], linear[2 * i + 1])
            if i < n - 1:
                h = torch.relu(h)
        scale = torch.exp(torch.clamp(log_std, min=LOG_STD_LO, max=LOG_STD_HI))
        return Normal(loc=h, scale=scale).log_prob(torch.as_tensor(actions)).sum(dim=-1)

    def weighted_mean(x, m):
        return torch.sum(x * m) / torch.sum(m)

    def adapt(params, task, inner_adv, alpha):
        m = torch.as_tensor(task.train.mask)
        loss = -weighted_mean(log_prob(params, task.train.obs, task.train.actions) * torch.as_tensor(inner_adv), m)
        grads = torch.autograd.grad(loss, params, create_graph=True)
        return [p - alpha * g for p, g in zip(params, grads)]

    def meta_loss(params, tasks, inner_advs, old, alpha, clip=0.2):
        terms, clipped, masks = [], [], []
        for task, inner_adv, lp_old in zip(tasks, inner_advs, old):
            adapted = adapt(params, task, inner_adv, alpha)
            ratio = torch.exp(log_prob(adapted, task.valid.obs, task.valid.actions) - lp_old)
            A = torch.as_tensor(task.advantages)
            terms.append(A * ratio)
            clipped.append(A * torch.clamp(ratio, 1.0 - clip, 1.0 + clip))
            masks.append(torch.as_tensor(task.valid.mask))
        return -weighted_mean(torch.min(torch.cat(terms, 0), torch.cat(clipped, 0)), torch.cat(masks, 0))

    def old_logps(params, tasks, inner_advs, alpha):
        return [log_prob(adapt(params, t, a, alpha), t.valid.obs, t.valid.actions).detach()
                for t, a in zip(tasks, inner_advs)]

    return torch, params_of, log_prob, meta_loss, old_logps


def flat_of(torch, tensors):
    return torch.cat([t.detach().reshape(-1) for t in tensors]).numpy()


def inner_advantages(tasks, baseline):
    return [advantages(t.train, baseline) for t in tasks]


def test_hvp_matches_torch_double_backward():
    torch, params_of, log_prob, _, _ = torch_setup()
    policy, rng = tiny_policy(7)
    batch = synthetic_batch(rng)
    v = rng.standard_normal(policy.params.size)
    params = params_of(policy)
    R = torch.as_tensor(returns_to_go(batch.rewards, batch.mask, GAMMA))
    m = torch.as_tensor(batch.mask)
    loss = -torch.sum(log_prob(params, batch.obs, batch.actions) * R * m) / torch.sum(m)
    grads = torch.autograd.grad(loss, params, create_graph=True)
    gv = sum(torch.sum(g.reshape(-1) * torch.as_tensor(vi)) for g, vi in
             zip(grads, np.split(v, np.cumsum([p.numel() for p in params])[:-1])))
    expected = flat_of(torch, torch.autograd.grad(gv, params))
    np.testing.assert_allclose(hvp_surrogate(policy, batch, v), expected, rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("with_baseline", [False, True])
def test_meta_gradient_matches_torch_autograd_through_the_inner_step(with_baseline):
    torch, params_of, _, meta_loss, old_logps = torch_setup()
    policy, rng = tiny_policy(8)
    baseline = LinearFeatureBaseline(2) if with_baseline else None
    tasks = synthetic_tasks(rng, K=3, baseline=baseline)
    inner_advs = inner_advantages(tasks, baseline)
    params = params_of(policy)
    old = old_logps(params, tasks, inner_advs, ALPHA)
    ours_old = old_log_probs(policy, tasks, ALPHA)
    np.testing.assert_allclose(ours_old, np.stack([o.numpy() for o in old]), rtol=1e-13, atol=1e-13)
    # pi_old away from the current theta, so that some ratios clip.
    shift = shifted(ours_old, rng) - ours_old
    old = [o + torch.as_tensor(s) for o, s in zip(old, shift)]
    loss_t = meta_loss(params, tasks, inner_advs, old, ALPHA)
    expected = flat_of(torch, torch.autograd.grad(loss_t, params))
    loss, grad = meta_objective(policy, tasks, ours_old + shift, ALPHA)
    assert loss == pytest.approx(loss_t.item(), rel=1e-13)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(grad, expected, rtol=0, atol=1e-10 * scale)


@pytest.mark.parametrize("opt, lr", [("sgd", 0.5), ("adam", 0.05)])
def test_meta_update_matches_the_llirl_step_ppo_loop_in_torch(opt, lr):
    """Five epochs: pi_old at the start, the inner step recomputed from the current theta in every
    epoch, the norm clipped to 1, one optimiser step (lr large enough that ratios clip)."""
    torch, params_of, _, meta_loss, old_logps = torch_setup()
    policy, rng = tiny_policy(9)
    tasks = synthetic_tasks(rng, K=2)
    inner_advs = inner_advantages(tasks, None)
    params = params_of(policy)
    torch_opt = (torch.optim.SGD if opt == "sgd" else torch.optim.Adam)(params, lr=lr)
    old = old_logps(params, tasks, inner_advs, ALPHA)
    for _ in range(5):
        total = meta_loss(params, tasks, inner_advs, old, ALPHA)
        torch_opt.zero_grad()
        total.backward()
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        torch_opt.step()
    optimiser = make_optimiser(policy, opt, lr)
    stats = meta_update(policy, optimiser, tasks, ALPHA)
    assert stats.grad_norms.max() > 1.0 > stats.grad_norms.min()  # clipped in some epochs, not all
    np.testing.assert_allclose(policy.params, flat_of(torch, params), rtol=0, atol=1e-11)


# -- meta-training on navigation ----------------------------------------------------------------
def uniform_goals(rng, n):
    """v1 tasks for domain randomisation: goals U[-0.5, 0.5]^2."""
    return rng.uniform(-0.5, 0.5, size=(n, 2))


def small_meta_train(seed, adapted_rollouts=False, iterations=2):
    env = gym.make(get_preset("navigation-v1").env_id)
    policy = GaussianPolicy(2, 2, np.random.default_rng(seed), hidden=(8, 8))
    rng = np.random.default_rng(seed + 1)
    result = meta_train(policy, env, uniform_goals, rng, iterations, meta_batch=3, batch_size=4,
                        adapted_rollouts=adapted_rollouts)
    return policy, result, rng


def test_meta_train_is_deterministic():
    p1, r1, g1 = small_meta_train(11)
    p2, r2, g2 = small_meta_train(11)
    np.testing.assert_array_equal(p1.params, p2.params)
    np.testing.assert_array_equal(r1.returns, r2.returns)
    np.testing.assert_array_equal(r1.grad_norms, r2.grad_norms)
    assert g1.random() == g2.random()
    assert r1.returns.shape == (2, 2) and np.all(np.isfinite(r1.returns))
    p0 = GaussianPolicy(2, 2, np.random.default_rng(11), hidden=(8, 8))
    assert not np.array_equal(p0.params, p1.params)


def test_adapted_rollouts_draw_the_post_adaptation_batch_with_theta_prime():
    p_llirl, r_llirl, _ = small_meta_train(12, adapted_rollouts=False, iterations=1)
    p_maml, r_maml, _ = small_meta_train(12, adapted_rollouts=True, iterations=1)
    # Same tasks and the same pre-adaptation rollouts; different post-adaptation rollouts.
    assert r_llirl.returns[0, 0] == r_maml.returns[0, 0]
    assert r_llirl.returns[1, 0] != r_maml.returns[1, 0]
    assert math.isfinite(r_maml.returns[1, 0])
