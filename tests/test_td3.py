"""NumpyTD3: update semantics, reset, state round trip, and parity with the plain TD3 (torch autograd)."""
import numpy as np
import pytest

from dgcrl_ref.learner import Batch, Learner, TD3Config
from dgcrl_ref.td3 import NETWORKS, NumpyTD3, param_names

OBS, ACT, MAX_ACTION = 3, 2, 0.5


@pytest.fixture(autouse=True, scope="module")
def one_torch_thread():
    """The torch reference runs tiny tensors: its thread pool only adds spin-wait time."""
    try:
        import torch
    except ImportError:
        yield
        return
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


SMALL = TD3Config(hidden=(16, 12), dtype="float64", policy_noise=0.2, noise_clip=0.5, gamma=0.9)


def random_batch(rng, B=8, obs=OBS, act=ACT, terminated_rate=0.3):
    return Batch(
        obs=rng.standard_normal((B, obs)),
        action=rng.uniform(-MAX_ACTION, MAX_ACTION, (B, act)),
        reward=rng.standard_normal(B),
        next_obs=rng.standard_normal((B, obs)),
        terminated=(rng.random(B) < terminated_rate).astype(np.float64),
    )


def make(config=SMALL, seed=0, obs=OBS, act=ACT):
    return NumpyTD3(obs, act, MAX_ACTION, config, np.random.default_rng(seed))


def params_of(learner, prefix):
    return {k: v for k, v in learner.get_params().items() if k.split(".")[0] == prefix}


def assert_same(a: dict, b: dict, atol=0.0):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=atol, err_msg=k)


def test_is_a_learner_with_documented_names():
    agent = make()
    assert isinstance(agent, Learner)
    params = agent.get_params()
    assert list(params) == list(param_names(OBS, ACT, SMALL))
    assert params["actor.0.weight"].shape == (16, OBS) and params["actor.ln0.weight"].shape == (16,)
    assert params["critic1.0.weight"].shape == (16, OBS + ACT) and params["critic2_target.2.bias"].shape == (1,)
    assert all(v.dtype == np.float64 for v in params.values())
    for net in ("actor", "critic1", "critic2"):  # targets start as copies
        assert_same({k.split(".", 1)[1]: v for k, v in params_of(agent, net).items()},
                    {k.split(".", 1)[1]: v for k, v in params_of(agent, f"{net}_target").items()})


def test_targets_and_actor_change_only_on_delay_steps():
    agent, rng = make(), np.random.default_rng(1)
    before = agent.get_params()
    losses = agent.update(random_batch(rng))
    assert set(losses) == {"critic_loss", "q1_mean"}
    after = agent.get_params()
    for k in before:
        changed = not np.array_equal(before[k], after[k])
        # Every online critic parameter moves (Adam's first step is +-lr where g != 0).
        assert changed == k.startswith(("critic1.", "critic2.")), k
    losses = agent.update(random_batch(rng))
    assert set(losses) == {"critic_loss", "q1_mean", "actor_loss"}
    final = agent.get_params()
    assert all(not np.array_equal(after[k], final[k]) for k in final if not k.startswith("critic"))
    assert all(not np.array_equal(after[k], final[k]) for k in final if "_target" in k)


@pytest.mark.parametrize("delay", [1, 3])
def test_policy_delay(delay):
    agent, rng = make(TD3Config(hidden=(8,), dtype="float64", policy_delay=delay)), np.random.default_rng(2)
    actor_steps = ["actor_loss" in agent.update(random_batch(rng)) for _ in range(7)]
    assert actor_steps == [(k + 1) % delay == 0 for k in range(7)]
    assert agent.actor_optimizer.t == 7 // delay and agent.critic_optimizer.t == 7


def test_terminated_masks_the_bootstrap():
    """With d = 1 the target is r whatever the target critics say (gamma * 0 * min Q' = 0)."""
    agent, rng = make(), np.random.default_rng(3)
    batch = random_batch(rng)._replace(terminated=np.ones(8))
    agent.critic1_target.params[...] = 1e6  # absurd target critics: must not matter
    agent.critic2_target.params[...] = 1e6
    reference = make()
    reference.update(batch._replace(terminated=np.ones(8)), smoothing_noise=np.zeros((8, ACT)))
    agent.update(batch, smoothing_noise=np.zeros((8, ACT)))
    assert_same(params_of(agent, "critic1"), params_of(reference, "critic1"))
    # and with d = 0 the target critics do matter
    live = make()
    live.critic1_target.params[...] = 1e6
    live.update(batch._replace(terminated=np.zeros(8)), smoothing_noise=np.zeros((8, ACT)))
    assert not np.array_equal(live.get_params()["critic1.2.bias"], reference.get_params()["critic1.2.bias"])


@pytest.mark.parametrize("actor,critic", [(True, False), (False, True), (True, True), (False, False)])
def test_reset_resets_only_the_chosen_parts(actor, critic):
    agent, rng = make(), np.random.default_rng(4)
    for _ in range(3):
        agent.update(random_batch(rng))
    before = agent.state_dict()
    agent.reset(actor=actor, critic=critic)
    after = agent.state_dict()
    for key in before:
        part = "actor" if "actor" in key else "critic" if "critic" in key else "counter"
        reset = {"actor": actor, "critic": critic, "counter": actor}[part]
        if key.endswith(".step") or key == "update_counter" or "optimizer" in key:
            assert (not after[key].any()) if reset else np.array_equal(before[key], after[key]), key
        else:
            assert (not np.array_equal(before[key], after[key])) == reset, key
    for net in ("actor", "critic1"):  # targets copied from the (new) online nets
        online, target = params_of(agent, net), params_of(agent, f"{net}_target")
        if (net == "actor" and actor) or (net == "critic1" and critic):
            assert all(np.array_equal(online[k], target[k.replace(net, f"{net}_target", 1)]) for k in online)


def test_state_dict_round_trip_gives_bit_identical_updates():
    config = TD3Config(hidden=(16, 12), dtype="float32")
    agent, rng = make(config), np.random.default_rng(5)
    for _ in range(5):
        agent.update(random_batch(rng))
    state = agent.state_dict()
    assert all(isinstance(v, np.ndarray) and v.dtype != object for v in state.values())
    copy = make(config, seed=99)
    copy.load_state_dict(state)
    batches = [random_batch(rng) for _ in range(5)]
    noises = [rng.standard_normal((8, ACT)) for _ in range(5)]
    for b, n in zip(batches, noises):
        assert agent.update(b, n) == copy.update(b, n)
    assert_same(agent.state_dict(), copy.state_dict())


def test_same_seed_same_result_and_rng_noise():
    runs = []
    for _ in range(2):
        agent, rng = make(seed=7), np.random.default_rng(8)
        for _ in range(4):
            agent.update(random_batch(rng))  # smoothing noise drawn from the agent's rng
        runs.append((agent.get_params(), agent.act(np.ones(OBS), noise_std=0.1)))
    assert_same(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_act_shapes_bounds_and_noise():
    agent = make()
    a = agent.act(np.zeros(OBS))
    assert a.shape == (ACT,) and a.dtype == np.float64
    batch = agent.act(np.zeros((5, OBS)))
    assert batch.shape == (5, ACT)
    np.testing.assert_allclose(batch[0], a, rtol=1e-12)  # BLAS kernels differ by batch size
    noisy = agent.act(np.zeros((1000, OBS)), noise_std=10.0)
    assert np.all(np.abs(noisy) <= MAX_ACTION) and np.any(np.abs(noisy) == MAX_ACTION)
    with pytest.raises(ValueError, match="obs must have shape"):
        agent.act(np.zeros(OBS + 1))


def test_set_params_checks_names():
    agent = make()
    params = agent.get_params()
    del params["actor.0.bias"]
    with pytest.raises(KeyError, match="actor.0.bias"):
        agent.set_params(params)


# ---------------------------------------------------------------------------------------------
# Parity with the plain TD3 (dgcrl_torch.plain): the same equations, gradients by torch autograd.


def assert_parity_with_plain_td3(config, obs, act, batch_size, updates, seed):
    """NumpyTD3 and PlainTD3, same start, batches and noise, agree to 1e-10 (float64)."""
    pytest.importorskip("torch", reason="torch is the reference implementation here")
    from dgcrl_torch.plain import PlainTD3

    agent, rng = make(config, obs=obs, act=act), np.random.default_rng(seed)
    reference = PlainTD3(agent.get_params(), config, MAX_ACTION)
    for _ in range(updates):
        batch = random_batch(rng, B=batch_size, obs=obs, act=act)
        eps = rng.standard_normal((batch_size, act))
        agent.update(batch, eps)
        reference.update(batch, eps)
    assert_same(agent.get_params(), reference.params(), atol=1e-10)


@pytest.mark.parametrize("layer_norm", [True, False])
def test_parity_with_plain_td3_float64(layer_norm):
    config = TD3Config(hidden=(32, 24), layer_norm=layer_norm, dtype="float64", policy_noise=0.3, noise_clip=0.4)
    assert_parity_with_plain_td3(config, obs=4, act=3, batch_size=16, updates=20, seed=9)


def test_parity_at_paper_sizes_float64():
    """hidden [400, 300], LayerNorm, batch 128: a few updates (2 actor steps)."""
    assert_parity_with_plain_td3(TD3Config(dtype="float64"), obs=2, act=2, batch_size=128, updates=4, seed=10)


def test_float32_computes_in_float32():
    agent = make(TD3Config(hidden=(8,)))
    assert all(getattr(agent, net).params.dtype == np.float32 for net in NETWORKS)
    agent.update(random_batch(np.random.default_rng(0)))
    assert agent.critic_optimizer.m.dtype == np.float32


def test_smoothing_noise_shape_is_checked():
    with pytest.raises(ValueError, match="smoothing_noise must have shape"):
        make().update(random_batch(np.random.default_rng(0)), smoothing_noise=np.zeros((8, ACT + 1)))
