"""The LSTM policy of the Adaptive baseline: the cell by hand and against finite differences, the
windows of past observations, the whole policy's weighted log-prob gradient against finite
differences, initialisation, determinism, and (with torch) parity with torch.nn.LSTM and with a
torch rendering of the LLIRL policy and its training-time loop over the steps."""
import math

import numpy as np
import pytest

from dgcrl_ref.pg.gaussian import MAX_STD, MIN_STD
from dgcrl_ref.pg.lstm import (EMBED_SIZE, HIDDEN_SIZE, LSTM, SEQ_LEN, LSTMPolicy, batch_windows,
                               param_layout, recent_window, window_sums)
from gradcheck import numeric_grad


def tiny_lstm(seed=0, D=3, H=4):
    lstm = LSTM(D, H)
    lstm.init(np.random.default_rng(seed))
    lstm.params *= 2.0  # larger weights: saturating gates and a cell state that matters
    return lstm


def left_padded_valid(lengths, S):
    """(N, S) validity of right-aligned windows of the given lengths."""
    return np.array([[k >= S - L for k in range(S)] for L in lengths])


def tiny_policy(seed=0, obs_dim=2, act_dim=2, seq_len=3, embed=3, hidden=4):
    rng = np.random.default_rng(seed)
    policy = LSTMPolicy(obs_dim, act_dim, rng, seq_len=seq_len, embed_size=embed, hidden_size=hidden)
    policy.params += rng.uniform(-0.3, 0.3, policy.params.shape)  # biases off zero
    policy.log_std[:] = (0.3, -0.4)[:act_dim]
    return policy, rng


def tiny_batch(rng, H=5, B=2, obs_dim=2, act_dim=2, lengths=(5, 3)):
    """A zero-padded time-major batch as the sampler makes it: episode b has lengths[b] steps."""
    mask = (np.arange(H)[:, None] < np.array(lengths)[None]).astype(float)
    obs = rng.standard_normal((H, B, obs_dim)) * mask[..., None]
    actions = rng.standard_normal((H, B, act_dim)) * mask[..., None]
    return obs, actions, mask


# -- the cell ----------------------------------------------------------------------------------
def test_two_steps_by_hand_fix_the_gate_order():
    """D = H = 1, x = 1 twice, W_hh = 0, no bias: z = W_ih = [z_i, z_f, z_g, z_o] at both steps."""
    lstm = LSTM(1, 1)
    lstm.p["weight_ih_l0"][:, 0] = [0.0, math.log(3.0), math.atanh(0.5), -math.log(3.0)]
    i, f, g, o = 0.5, 0.75, 0.5, 0.25  # sigmoid(0), sigmoid(log 3), tanh(atanh .5), sigmoid(-log 3)
    h, _ = lstm.forward(np.ones((1, 2, 1)))
    c1 = i * g  # f * 0 + i * g = 0.25
    c2 = f * c1 + i * g  # 0.4375
    np.testing.assert_allclose(h[0, :, 0], [o * math.tanh(c1), o * math.tanh(c2)], rtol=1e-15)
    np.testing.assert_allclose(h[0, :, 0], [0.25 * 0.24491866240370913, 0.25 * 0.4115700556740224],
                               rtol=1e-14)


def test_lstm_gradient_matches_finite_differences():
    lstm = tiny_lstm(seed=1)
    rng = np.random.default_rng(2)
    N, S = 3, 4
    x = rng.standard_normal((N, S, 3))
    valid = left_padded_valid((4, 2, 1), S)
    R = rng.standard_normal((N, S, 4))  # L = sum R * h, a gradient on every slot's output

    def loss():
        return float(np.sum(R * lstm.forward(x, valid)[0]))

    _, saved = lstm.forward(x, valid)
    dx = lstm.backward(R, saved)
    np.testing.assert_allclose(lstm.grads, numeric_grad(loss, lstm.params), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(dx, numeric_grad(loss, x), rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(lstm.g["bias_ih_l0"], lstm.g["bias_hh_l0"])
    np.testing.assert_array_equal(dx[~valid], 0.0)  # invalid slots get no gradient


def test_invalid_slots_make_a_fresh_lstm_on_the_valid_ones():
    lstm = tiny_lstm(seed=3)
    rng = np.random.default_rng(4)
    S, lengths = 5, (5, 3, 1)
    x = rng.standard_normal((3, S, 3))
    valid = left_padded_valid(lengths, S)
    h, saved = lstm.forward(x, valid)
    R = rng.standard_normal(h.shape) * valid[..., None]
    lstm.backward(R, saved, input_grad=False)
    grads = lstm.grads.copy()
    for n, L in enumerate(lengths):
        h_short, _ = lstm.forward(x[n:n + 1, S - L:])  # the valid slots alone, all valid
        np.testing.assert_allclose(h[n, S - L:], h_short[0], rtol=1e-14, atol=1e-16)
        np.testing.assert_array_equal(h[n, :S - L], 0.0)
    x2 = x.copy()
    x2[~valid] = 100.0  # what the invalid slots hold does not matter
    h2, saved2 = lstm.forward(x2, valid)
    lstm.backward(R, saved2, input_grad=False)
    np.testing.assert_array_equal(h2, h)
    np.testing.assert_array_equal(lstm.grads, grads)


# -- windows -----------------------------------------------------------------------------------
def test_batch_windows_on_a_hand_made_batch():
    """H = 4, two episodes of lengths 4 and 2, obs_dim 1, S = 3; the padding of episode 1 holds
    junk that the mask zeroes."""
    obs = np.array([[[1.0], [10.0]], [[2.0], [20.0]], [[3.0], [-7.0]], [[4.0], [-8.0]]])
    mask = np.array([[1, 1], [1, 1], [1, 0], [1, 0]], float)
    w, valid = batch_windows(obs, mask, seq_len=3)
    assert w.shape == (4, 2, 3, 1) and valid.shape == (4, 2, 3)
    np.testing.assert_array_equal(w[..., 0][:, 0], [[0, 0, 1], [0, 1, 2], [1, 2, 3], [2, 3, 4]])
    np.testing.assert_array_equal(w[..., 0][:, 1], [[0, 0, 10], [0, 10, 20], [10, 20, 0], [20, 0, 0]])
    expected_valid = [[False, False, True], [False, True, True], [True, True, True], [True, True, True]]
    np.testing.assert_array_equal(valid[:, 0], expected_valid)
    np.testing.assert_array_equal(valid[:, 1], expected_valid)  # validity by t only: every episode starts at 0
    # The LLIRL training windows, obs[:t+1] for t < S, obs[t-S+1:t+1] after (reinforce.py:53-54).
    padded = obs * mask[..., None]
    for t in range(4):
        llirl = padded[:t + 1] if t < 3 else padded[t - 2:t + 1]
        np.testing.assert_array_equal(np.moveaxis(w[t], 1, 0)[valid[t, 0]], llirl)
        np.testing.assert_array_equal(recent_window(padded, t, 3), llirl)
    np.testing.assert_array_equal(batch_windows(np.ones((2, 1, 1)), seq_len=5)[1][:, 0],
                                  [[0, 0, 0, 0, 1], [0, 0, 0, 1, 1]])  # H shorter than S


@pytest.mark.parametrize("H, S", [(6, 3), (2, 5), (5, 5), (1, 1)])
def test_window_sums_is_the_adjoint_of_batch_windows(H, S):
    """<batch_windows(x), y> = <x, window_sums(y)> for every x, y: backward through the windows
    gives each observation the sum of its windows' gradients (the policy's backward relies on it)."""
    rng = np.random.default_rng(H * 10 + S)
    x = rng.standard_normal((H, 3, 2))
    y = rng.standard_normal((H, 3, S, 2))
    windows, _ = batch_windows(x, seq_len=S)
    np.testing.assert_allclose(np.sum(windows * y), np.sum(x * window_sums(y)), rtol=1e-12)
    # By hand: observation t sits in the windows of steps t .. t + S - 1 that exist.
    for t in range(H):
        expected = sum(y[t + lag, :, S - 1 - lag] for lag in range(S) if t + lag < H)
        np.testing.assert_allclose(window_sums(y)[t], expected, rtol=1e-14)


def test_sampler_windows_give_the_training_means():
    """mean(recent_window(obs, t)) at sampling time equals step_means(obs)[t] at training time."""
    policy, rng = tiny_policy(seed=5)
    obs, _, _ = tiny_batch(rng, H=6, B=3, lengths=(6, 4, 2))
    at_training = policy.step_means(obs)
    for t in range(6):
        np.testing.assert_allclose(policy.mean(recent_window(obs, t, policy.seq_len)), at_training[t],
                                   rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(policy.mean(obs[:2, 1]), at_training[1, 1], rtol=1e-13)  # one episode: (k, obs_dim)


# -- the policy --------------------------------------------------------------------------------
def test_log_prob_is_a_normal_density_around_the_step_means():
    policy, rng = tiny_policy()
    obs, actions, _ = tiny_batch(rng)
    mu, sigma = policy.step_means(obs), np.exp([0.3, -0.4])
    per_dim = np.exp(-((actions - mu) ** 2) / (2 * sigma**2)) / (sigma * math.sqrt(2 * math.pi))
    np.testing.assert_allclose(policy.log_prob(obs, actions), np.log(np.prod(per_dim, axis=-1)), rtol=1e-13)


def test_weighted_log_prob_gradient_matches_finite_differences():
    policy, rng = tiny_policy(seed=1)
    obs, actions, mask = tiny_batch(rng)
    w = rng.standard_normal(mask.shape) * mask
    grad = policy.grad_log_prob_weighted(obs, actions, w)

    def f():
        return float(np.sum(w * policy.log_prob(obs, actions)))

    np.testing.assert_allclose(grad, numeric_grad(f, policy.params), rtol=1e-6, atol=1e-9)
    for name in policy.p:  # every tensor takes part
        assert np.any(policy.g[name] != 0), name


def test_log_std_clamp_stops_its_gradient():
    policy, rng = tiny_policy()
    policy.log_std[:] = (math.log(MIN_STD) - 3.0, math.log(MAX_STD) + 1.0)
    np.testing.assert_allclose(policy.std, [MIN_STD, MAX_STD], rtol=1e-12)
    obs, actions, mask = tiny_batch(rng)
    g = policy.grad_log_prob_weighted(obs, actions, mask)
    np.testing.assert_array_equal(g[-2:], 0.0)


def test_initialisation_and_layout_at_the_llirl_sizes():
    policy = LSTMPolicy(2, 2, np.random.default_rng(3))
    sizes = (policy.seq_len, policy.embed_size, policy.hidden_size)
    assert sizes == (SEQ_LEN, EMBED_SIZE, HIDDEN_SIZE) == (5, 200, 200)
    shapes = dict(param_layout(2, 2))
    assert [n for n, _ in param_layout(2, 2)] == [
        "embed.weight", "embed.bias", "lstm.weight_ih_l0", "lstm.weight_hh_l0", "lstm.bias_ih_l0",
        "lstm.bias_hh_l0", "mu.weight", "mu.bias", "log_std"]
    assert shapes["lstm.weight_ih_l0"] == (800, 200) and shapes["lstm.weight_hh_l0"] == (800, 200)
    assert policy.params.size == sum(math.prod(s) for s in shapes.values())
    for name, (fan_out, fan_in) in (("embed", (200, 2)), ("mu", (2, 200))):
        W, bound = policy.p[f"{name}.weight"], math.sqrt(6.0 / (fan_in + fan_out))
        assert np.abs(W).max() <= bound and np.abs(W).max() > 0.9 * bound
        np.testing.assert_array_equal(policy.p[f"{name}.bias"], 0.0)
    for name in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"):
        v, bound = policy.p[f"lstm.{name}"], 1.0 / math.sqrt(200)
        assert np.abs(v).max() <= bound and np.abs(v).max() > 0.95 * bound
        np.testing.assert_allclose(v.var(), bound**2 / 3, rtol=0.2)
    np.testing.assert_array_equal(policy.log_std, 0.0)
    # The views are the flat vector: the LSTM's buffer sits inside the policy's.
    assert np.shares_memory(policy.lstm.params, policy.params)
    assert np.shares_memory(policy.lstm.grads, policy.grads)


def test_same_seed_same_bits():
    a, b = tiny_policy(seed=7)[0], tiny_policy(seed=7)[0]
    np.testing.assert_array_equal(a.params, b.params)
    obs, actions, mask = tiny_batch(np.random.default_rng(8))
    window = recent_window(obs, 3, a.seq_len)
    np.testing.assert_array_equal(a.sample(window, np.random.default_rng(9)),
                                  b.sample(window, np.random.default_rng(9)))
    g1 = a.grad_log_prob_weighted(obs, actions, mask)
    np.testing.assert_array_equal(g1, b.grad_log_prob_weighted(obs, actions, mask))
    np.testing.assert_array_equal(g1, a.grad_log_prob_weighted(obs, actions, mask))
    assert not np.array_equal(a.params, tiny_policy(seed=6)[0].params)
    eps = np.random.default_rng(9).standard_normal((2, 2))
    np.testing.assert_array_equal(a.sample(window, np.random.default_rng(9)), a.mean(window) + a.std * eps)


def test_flat_parameters_are_the_network():
    policy, rng = tiny_policy()
    other = tiny_policy(seed=11)[0]
    obs = rng.standard_normal((3, 2, 2))
    theta, before = policy.flat(), policy.step_means(obs)
    policy.set_flat(theta + 0.1)
    assert not np.allclose(policy.step_means(obs), before)
    other.copy_from(policy)
    np.testing.assert_array_equal(other.step_means(obs), policy.step_means(obs))
    policy.load(tiny_policy()[0].export())
    np.testing.assert_array_equal(policy.params, theta)
    with pytest.raises(ValueError):
        policy.set_flat(theta[:-1])


# -- parity with torch -------------------------------------------------------------------------
def torch_lstm_from(ours):
    torch = pytest.importorskip("torch")
    lstm = torch.nn.LSTM(ours.input_size, ours.hidden_size).double()
    lstm.load_state_dict({name: torch.from_numpy(v.copy()) for name, v in ours.p.items()})
    return torch, lstm


def test_lstm_forward_and_gradients_equal_torch():
    ours = tiny_lstm(seed=12, D=3, H=5)
    torch, theirs = torch_lstm_from(ours)
    rng = np.random.default_rng(13)
    x = rng.standard_normal((4, 6, 3))  # (N, S, D)
    R = rng.standard_normal((4, 6, 5))
    h, saved = ours.forward(x)
    dx = ours.backward(R, saved)

    xt = torch.tensor(np.swapaxes(x, 0, 1).copy(), requires_grad=True)  # torch: (S, N, D)
    zeros = torch.zeros(1, 4, 5, dtype=torch.float64)
    out, _ = theirs(xt, (zeros, zeros))
    (out * torch.from_numpy(np.swapaxes(R, 0, 1).copy())).sum().backward()
    np.testing.assert_allclose(h, np.swapaxes(out.detach().numpy(), 0, 1), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(dx, np.swapaxes(xt.grad.numpy(), 0, 1), rtol=1e-10, atol=1e-13)
    for name, p in theirs.named_parameters():
        np.testing.assert_allclose(ours.g[name], p.grad.numpy(), rtol=1e-10, atol=1e-13, err_msg=name)


def torch_llirl_policy(ours):
    """The LLIRL NormalLSTMPolicy's computation (normal_mlp.py:46-87) in torch, float64, with our weights."""
    torch = pytest.importorskip("torch")
    nn, F = torch.nn, torch.nn.functional

    class Adaptive(nn.Module):
        def __init__(self):
            super().__init__()
            self.sigma = nn.Parameter(torch.zeros(ours.act_dim, dtype=torch.float64))
            self.embed = nn.Linear(ours.obs_dim, ours.embed_size).double()
            self.lstm = nn.LSTM(ours.embed_size, ours.hidden_size).double()
            self.mu = nn.Linear(ours.hidden_size, ours.act_dim).double()

        def forward(self, seq):  # seq: (k, B, obs_dim), a fresh zero state at every call
            zeros = torch.zeros(1, seq.shape[1], ours.hidden_size, dtype=torch.float64)
            out, _ = self.lstm(F.relu(self.embed(seq)), (zeros, zeros))
            scale = torch.exp(torch.clamp(self.sigma, math.log(MIN_STD), math.log(MAX_STD)))
            return torch.distributions.Normal(self.mu(F.relu(out[-1])), scale)

    model = Adaptive()
    state = {("sigma" if n == "log_std" else n): torch.from_numpy(v) for n, v in ours.export().items()}
    model.load_state_dict(state)
    return torch, model


def test_policy_log_prob_and_gradient_equal_the_llirl_loop_in_torch():
    ours, rng = tiny_policy(seed=14, seq_len=SEQ_LEN, embed=4, hidden=5)
    obs, actions, mask = tiny_batch(rng, H=8, B=3, lengths=(8, 6, 2))
    w = rng.standard_normal(mask.shape) * mask
    grad = ours.grad_log_prob_weighted(obs, actions, w)

    torch, model = torch_llirl_policy(ours)
    o, a = torch.from_numpy(obs), torch.from_numpy(actions)
    log_probs = []
    for t in range(obs.shape[0]):  # the training-time loop over the steps (reinforce.py:52-59)
        seq = o[:t + 1] if t < SEQ_LEN else o[t - SEQ_LEN + 1:t + 1]
        log_probs.append(model(seq).log_prob(a[t]).sum(-1))
    log_probs = torch.stack(log_probs)
    (log_probs * torch.from_numpy(w)).sum().backward()
    np.testing.assert_allclose(ours.log_prob(obs, actions), log_probs.detach().numpy(), rtol=1e-12)
    named = dict(model.named_parameters())
    for name in ours.p:
        theirs = named["sigma" if name == "log_std" else name].grad.numpy()
        np.testing.assert_allclose(ours.g[name], theirs, rtol=1e-9, atol=1e-12, err_msg=name)
    np.testing.assert_array_equal(grad, ours.grads)
    for k in range(1, SEQ_LEN + 1):  # the sampler's call on a window of k observations
        with torch.no_grad():
            np.testing.assert_allclose(ours.mean(obs[:k]), model(o[:k]).loc.numpy(), rtol=1e-12)


def test_the_sampler_feeds_a_recurrent_policy_its_episode_window():
    """Adaptive's rollouts: each action is mu(window of the last 5 observations) + sigma eps, on
    both sampler paths, and the batched path equals the plain loop."""
    import gymnasium as gym

    import dgcrl_ref  # noqa: F401  (registers the environments)
    from dgcrl_ref.pg.lstm import LSTMPolicy, recent_window
    from dgcrl_ref.pg.sampler import _play_batched, _play_one_by_one
    from dgcrl_ref.presets import get_preset

    env = gym.make(get_preset("navigation-v1").env_id)
    env.unwrapped.set_task(np.array([0.05, 0.05]))
    policy = LSTMPolicy(2, 2, np.random.default_rng(0), embed_size=6, hidden_size=5)
    noise = np.random.default_rng(1).standard_normal((100, 4, 2))
    many, one = _play_batched(policy, env, noise), _play_one_by_one(policy, env, noise)
    for name in ("obs", "actions", "rewards", "mask"):
        np.testing.assert_allclose(getattr(one, name), getattr(many, name), rtol=0, atol=1e-12)
    for t in (0, 3, 4, 9):
        window = recent_window(many.obs, t)
        assert window.shape[0] == min(t + 1, 5)
        expected = policy.mean(window) + policy.std * noise[t]
        rows = many.mask[t] > 0
        np.testing.assert_allclose(many.actions[t, rows], expected[rows], rtol=0, atol=1e-12)
