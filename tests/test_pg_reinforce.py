"""REINFORCE as the LLIRL code runs it: returns-to-go with the mask, the surrogate's gradient against
finite differences (and torch autograd when installed), gradient clipping on hand-worked numbers,
the batched sampler against a replay through ``env.step``, and determinism."""
import math

import gymnasium as gym
import numpy as np
import pytest

import dgcrl_ref  # noqa: F401  (registers the environments)
from dgcrl_ref.pg.gaussian import GaussianPolicy
from dgcrl_ref.pg.reinforce import (
    clip_grad_norm,
    loss_gradient,
    reinforce_iteration,
    reinforce_update,
    returns_to_go,
    surrogate_loss,
)
from dgcrl_ref.pg.sampler import Batch, _play_batched, _play_one_by_one, sample_batch
from dgcrl_ref.presets import get_preset
from gradcheck import synthetic_batch


def make_env(version, task=None):
    env = gym.make(get_preset(f"navigation-v{version}").env_id)
    if task is not None:
        env.unwrapped.set_task(task)
    return env


def goal_seeking_policy(goal, gain=1.0, log_std=math.log(0.005)):
    """mu(s) = gain (g - s) exactly, on a (2, 4, 4, 2) ReLU MLP (x = relu(x) - relu(-x)): it reaches
    the goal box at different steps in different episodes, so the batch has episodes that end early."""
    policy = GaussianPolicy(2, 2, np.random.default_rng(0), hidden=(4, 4))
    p = policy.mlp.p
    p["0.weight"][:] = [[1, 0], [-1, 0], [0, 1], [0, -1]]
    p["0.bias"][:] = 0.0
    p["1.weight"][:] = np.eye(4)
    p["1.bias"][:] = 0.0
    p["2.weight"][:] = gain * np.array([[-1, 1, 0, 0], [0, 0, -1, 1]])
    p["2.bias"][:] = gain * np.asarray(goal)
    policy.log_std[:] = log_std
    return policy


def tiny_policy(seed=0):
    rng = np.random.default_rng(seed)
    policy = GaussianPolicy(2, 2, rng, hidden=(3, 3))
    policy.mlp.params += rng.uniform(-0.3, 0.3, policy.mlp.params.shape)
    policy.log_std[:] = [0.2, -0.3]
    return policy, rng


# -- returns-to-go, loss, gradient ------------------------------------------------------------
def test_returns_to_go_by_hand_with_mask():
    # Episode 0 runs 3 steps; episode 1 ends after 1: its later rewards are padding (set to 7
    # here to show that the mask, not the zeros, removes them).
    rewards = np.array([[1.0, 2.0], [3.0, 7.0], [5.0, 7.0]])
    mask = np.array([[1.0, 1.0], [1.0, 0.0], [1.0, 0.0]])
    # gamma = 0.5: R_2 = 5, R_1 = 3 + 0.5 * 5 = 5.5, R_0 = 1 + 0.5 * 5.5 = 3.75; episode 1: R_0 = 2.
    expected = np.array([[3.75, 2.0], [5.5, 0.0], [5.0, 0.0]])
    np.testing.assert_array_equal(returns_to_go(rewards, mask, gamma=0.5), expected)


def test_surrogate_is_the_mean_over_all_recorded_steps():
    policy, rng = tiny_policy()
    batch = synthetic_batch(rng)
    R = returns_to_go(batch.rewards, batch.mask, 0.95)
    terms = [policy.log_prob(batch.obs[t, b], batch.actions[t, b]) * R[t, b]
             for t in range(6) for b in range(4) if batch.mask[t, b]]
    assert len(terms) == 6 + 3 + 1 + 5
    np.testing.assert_allclose(surrogate_loss(policy, batch), -np.mean(terms), rtol=1e-13)


def test_reinforce_gradient_matches_finite_differences_of_the_surrogate():
    policy, rng = tiny_policy(seed=1)
    batch = synthetic_batch(rng)
    g = loss_gradient(policy, batch)
    grad = np.zeros_like(policy.params)
    for k in range(policy.params.size):
        old = policy.params[k]
        policy.params[k] = old + 1e-6
        up = surrogate_loss(policy, batch)
        policy.params[k] = old - 1e-6
        down = surrogate_loss(policy, batch)
        policy.params[k] = old
        grad[k] = (up - down) / 2e-6
    np.testing.assert_allclose(g, grad, rtol=1e-6, atol=1e-8)


def test_padded_steps_change_nothing():
    policy, rng = tiny_policy(seed=2)
    batch = synthetic_batch(rng)
    pad = batch.mask == 0
    junk = Batch(np.where(pad[..., None], 9.0, batch.obs), np.where(pad[..., None], -4.0, batch.actions),
                 np.where(pad, 3.0, batch.rewards), batch.mask, batch.episode_returns)
    assert surrogate_loss(policy, junk) == surrogate_loss(policy, batch)
    np.testing.assert_array_equal(loss_gradient(policy, junk), loss_gradient(policy, batch))


# -- clipping and the update -------------------------------------------------------------------
def test_clip_grad_norm_by_hand():
    g = np.array([3.0, 0.0, 4.0])  # ||g|| = 5 > 1: scaled by 1 / (5 + 1e-6)
    assert clip_grad_norm(g, 1.0) == 5.0
    np.testing.assert_array_equal(g, np.array([3.0, 0.0, 4.0]) * (1.0 / (5.0 + 1e-6)))
    mid = np.array([0.9, 1.2])  # ||g|| = 1.5
    clip_grad_norm(mid, 1.0)
    np.testing.assert_allclose(mid, [0.6, 0.8], rtol=1e-6)
    unit = np.array([0.6, 0.8])  # ||g|| = 1: torch still scales, by 1 / (1 + 1e-6)
    clip_grad_norm(unit, 1.0)
    assert np.linalg.norm(unit) < 1.0 and np.linalg.norm(unit) == pytest.approx(1.0 / (1.0 + 1e-6))
    small = np.array([0.3, 0.4])  # ||g|| = 0.5: unchanged
    assert clip_grad_norm(small, 1.0) == pytest.approx(0.5)
    np.testing.assert_array_equal(small, [0.3, 0.4])


def test_update_is_one_sgd_step_on_the_clipped_gradient():
    policy, rng = tiny_policy(seed=3)
    batch = synthetic_batch(rng)
    theta, g = policy.flat(), loss_gradient(policy, batch)
    norm = np.linalg.norm(g)
    scale = min(1.0, 1.0 / (norm + 1e-6))
    assert reinforce_update(policy, batch, lr=0.02) == pytest.approx(norm)
    np.testing.assert_allclose(policy.params, theta - 0.02 * scale * g, rtol=1e-14, atol=1e-16)


# -- the sampler -------------------------------------------------------------------------------
# (version, task, gain, sigma): on v1 the episodes reach the goal at steps 3 to 29; on the default
# v2 and v3 tasks (goal (0.5, 0.5)) the slower walk is blocked by puddles hundreds of times and
# some episodes still end early.
SAMPLER_CASES = [(1, (0.3, -0.2), 1.0, 0.02), (2, None, 0.15, 0.05), (3, None, 0.15, 0.05)]


@pytest.mark.parametrize("version,task,gain,sigma", SAMPLER_CASES)
def test_batched_sampler_equals_a_replay_through_env_step(version, task, gain, sigma):
    env = make_env(version, task)
    goal = np.asarray(task if task is not None else (0.5, 0.5))
    policy = goal_seeking_policy(goal, gain, log_std=math.log(sigma))
    batch = sample_batch(policy, env, np.random.default_rng(11))
    H = 100
    assert batch.obs.shape == (H, 16, 2) and batch.mask.shape == (H, 16)
    assert batch.lengths.min() < H  # early ends are exercised
    blocked = 0
    for b in range(16):
        L = batch.lengths[b]
        np.testing.assert_array_equal(batch.mask[:, b], np.arange(H) < L)
        s, _ = env.reset()
        for t in range(L):
            np.testing.assert_array_equal(batch.obs[t, b], s)
            s, r, terminated, truncated, info = env.step(batch.actions[t, b])
            blocked += info.get("blocked", False)
            assert r == batch.rewards[t, b]
            assert terminated == (t == L - 1 and L < H)
            assert truncated == (t == H - 1)
        assert np.all(batch.obs[L:, b] == 0) and np.all(batch.actions[L:, b] == 0)
        assert np.all(batch.rewards[L:, b] == 0)
        assert batch.episode_returns[b] == np.sum(batch.rewards[:L, b])
    assert (blocked > 0) == (version > 1)  # and so is the puddle branch


def test_episodes_end_early_and_keep_unclipped_actions():
    env = make_env(1, (0.3, -0.2))
    batch = sample_batch(goal_seeking_policy((0.3, -0.2)), env, np.random.default_rng(0))
    assert batch.lengths.min() < batch.lengths.max() < 100  # some end early, at different steps
    assert np.abs(batch.actions).max() > 0.1  # the first step asks for 0.3: the env clips, the batch does not


def test_plain_loop_agrees_with_the_batched_path():
    env = make_env(3)
    policy = goal_seeking_policy((0.5, 0.5), gain=0.15, log_std=math.log(0.05))
    noise = np.random.default_rng(2).standard_normal((100, 16, 2))
    one, many = _play_one_by_one(policy, env, noise), _play_batched(policy, env, noise)
    np.testing.assert_array_equal(one.lengths, many.lengths)
    assert one.lengths.min() < 100
    for name in ("obs", "actions", "rewards", "mask", "episode_returns"):
        np.testing.assert_allclose(getattr(one, name), getattr(many, name), rtol=0, atol=1e-12)


def test_same_seed_same_bits():
    def run(seed):
        env = make_env(1, (0.3, -0.2))
        policy = GaussianPolicy(2, 2, np.random.default_rng(seed), hidden=(8, 8))
        rng = np.random.default_rng(seed + 1)
        values = [reinforce_iteration(policy, env, rng) for _ in range(3)]
        return values, policy.flat(), sample_batch(policy, env, rng)

    (v1, p1, b1), (v2, p2, b2) = run(4), run(4)
    assert v1 == v2
    np.testing.assert_array_equal(p1, p2)
    for name in ("obs", "actions", "rewards", "mask"):
        np.testing.assert_array_equal(getattr(b1, name), getattr(b2, name))
    assert run(5)[0] != v1


def test_iteration_records_the_return_before_the_update():
    env = make_env(1, (0.3, -0.2))
    policy = GaussianPolicy(2, 2, np.random.default_rng(0), hidden=(8, 8))
    theta = policy.flat()
    value = reinforce_iteration(policy, env, np.random.default_rng(1))
    fresh = GaussianPolicy(2, 2, np.random.default_rng(0), hidden=(8, 8))
    assert value == sample_batch(fresh, env, np.random.default_rng(1)).mean_return
    assert not np.array_equal(policy.flat(), theta)


# -- torch parity ------------------------------------------------------------------------------
def test_gradient_and_clipping_match_torch_autograd():
    torch = pytest.importorskip("torch")
    policy, rng = tiny_policy(seed=6)
    batch = synthetic_batch(rng, H=8, B=5, lengths=(8, 2, 5, 1, 7))
    batch = Batch(batch.obs, batch.actions, batch.rewards * 30, batch.mask, batch.episode_returns)
    # The LLIRL module: layer1, layer2, mu, sigma, as torch tensors of our values.
    p = {k: torch.tensor(v, requires_grad=True) for k, v in policy.mlp.export().items()}
    sigma = torch.tensor(policy.log_std.copy(), requires_grad=True)
    obs, actions = torch.tensor(batch.obs), torch.tensor(batch.actions)
    h = torch.relu(torch.nn.functional.linear(obs, p["0.weight"], p["0.bias"]))
    h = torch.relu(torch.nn.functional.linear(h, p["1.weight"], p["1.bias"]))
    mu = torch.nn.functional.linear(h, p["2.weight"], p["2.bias"])
    scale = torch.exp(torch.clamp(sigma, min=math.log(1e-6), max=math.log(1e6)))
    log_probs = torch.distributions.Normal(mu, scale).log_prob(actions).sum(dim=2)
    returns = torch.tensor(returns_to_go(batch.rewards, batch.mask, 0.95))
    mask = torch.tensor(batch.mask)
    loss = -torch.sum(log_probs * returns * mask) / torch.sum(mask)  # weighted_mean, dim=None
    loss.backward()
    params = [p["0.weight"], p["0.bias"], p["1.weight"], p["1.bias"], p["2.weight"], p["2.bias"], sigma]
    expected = torch.cat([t.grad.reshape(-1) for t in params]).numpy().copy()
    assert loss.item() == pytest.approx(surrogate_loss(policy, batch), rel=1e-12)
    g = loss_gradient(policy, batch)
    np.testing.assert_allclose(g, expected, rtol=1e-10, atol=1e-12)
    torch.nn.utils.clip_grad_norm_(params, 1.0)
    clipped = torch.cat([t.grad.reshape(-1) for t in params]).numpy()
    assert np.linalg.norm(g) > 1.0  # the clip acts
    clip_grad_norm(g, 1.0)
    np.testing.assert_allclose(g, clipped, rtol=1e-10, atol=1e-12)
