"""The torch backend against the NumPy backend, and backend selection by name."""
import numpy as np
import pytest

from dgcrl_ref.learner import (
    Batch,
    Learner,
    TD3Config,
    available_backends,
    make_learner,
)
from dgcrl_ref.td3 import NumpyTD3

torch = pytest.importorskip("torch", reason="the torch backend needs torch")
from dgcrl_torch import TorchTD3  # noqa: E402

OBS, ACT, MAX_ACTION, B = 4, 3, 0.5, 16


@pytest.fixture(autouse=True, scope="module")
def one_torch_thread():
    """Tiny tensors: torch's thread pool only adds spin-wait time (badly so on a loaded machine)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def batches(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        batch = Batch(
            obs=rng.standard_normal((B, OBS)),
            action=rng.uniform(-MAX_ACTION, MAX_ACTION, (B, ACT)),
            reward=rng.standard_normal(B),
            next_obs=rng.standard_normal((B, OBS)),
            terminated=(rng.random(B) < 0.3).astype(np.float64),
        )
        yield batch, rng.standard_normal((B, ACT))


def run_pair(config, updates, seed=0):
    ours = NumpyTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(seed))
    theirs = TorchTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(seed + 1))
    theirs.set_params(ours.get_params())  # exported params of one backend load into the other
    for batch, eps in batches(seed + 2, updates):
        l1, l2 = ours.update(batch, eps), theirs.update(batch, eps)
        assert l1.keys() == l2.keys()
        if config.dtype == "float64":  # the losses and mean Q1 the trace records agree too
            np.testing.assert_allclose(list(l1.values()), list(l2.values()), rtol=1e-9, atol=1e-9)
    return ours.state_dict(), theirs.state_dict()


@pytest.mark.parametrize("layer_norm", [True, False])
def test_torch_matches_numpy_float64(layer_norm):
    """200 updates (100 actor steps): every parameter, target and Adam moment to 1e-9."""
    config = TD3Config(hidden=(32, 24), layer_norm=layer_norm, dtype="float64", policy_noise=0.3, noise_clip=0.4)
    ours, theirs = run_pair(config, 200)
    assert ours.keys() == theirs.keys()
    for key in ours:
        np.testing.assert_allclose(ours[key], theirs[key], rtol=0, atol=1e-9, err_msg=key)
    assert int(ours["update_counter"]) == 200 and int(theirs["critic_optimizer.step"]) == 200


def test_torch_matches_numpy_float32():
    """float32: the two backends round differently (MKL vs OpenBLAS summation order, fused torch
    kernels), about 1e-7 relative per operation. Adam bounds each step by ~lr = 3e-4, so these
    rounding differences move parameters by ~lr * 1e-7 per update plus the float32 rounding of
    the parameters themselves (ulp(1) = 1.2e-7); after 200 updates we observe <= 1e-7 absolute
    on parameters. Tolerances, 100x above that: parameters 1e-5 absolute; Adam moments (whose
    scale is the gradient's) 1e-3 relative plus 1e-5 of the largest moment of that tensor."""
    ours, theirs = run_pair(TD3Config(hidden=(32, 24), dtype="float32"), 200)
    for key in ours:
        if "optimizer.exp_avg" in key:
            atol = 1e-5 * np.abs(ours[key]).max()
            np.testing.assert_allclose(theirs[key], ours[key], rtol=1e-3, atol=atol, err_msg=key)
        else:
            np.testing.assert_allclose(theirs[key], ours[key], rtol=0, atol=1e-5, err_msg=key)


def test_same_seed_same_initial_weights_and_noise():
    config = TD3Config(hidden=(8,), dtype="float64")
    ours = NumpyTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(3))
    theirs = TorchTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(3))
    a, b = ours.get_params(), theirs.get_params()
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    obs = np.ones(OBS)
    np.testing.assert_allclose(ours.act(obs, noise_std=0.1), theirs.act(obs, noise_std=0.1), rtol=1e-12)
    batch, _ = next(batches(4, 1))
    ours.update(batch)  # smoothing noise from each learner's rng: same draws
    theirs.update(batch)
    a, b = ours.get_params(), theirs.get_params()
    assert all(np.allclose(a[k], b[k], rtol=0, atol=1e-12) for k in a)


def test_state_dicts_are_interchangeable():
    config = TD3Config(hidden=(8, 8), dtype="float64")
    ours = NumpyTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(5))
    for batch, eps in batches(6, 3):
        ours.update(batch, eps)
    theirs = TorchTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(7))
    theirs.load_state_dict(ours.state_dict())
    for batch, eps in batches(8, 4):
        ours.update(batch, eps)
        theirs.update(batch, eps)
    a, b = ours.state_dict(), theirs.state_dict()
    assert all(np.allclose(a[k], b[k], rtol=0, atol=1e-12) for k in a)
    back = NumpyTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(9))
    back.load_state_dict(theirs.state_dict())
    c = back.state_dict()
    assert all(np.array_equal(b[k], c[k]) for k in b)


def test_reset_parts_in_torch():
    config = TD3Config(hidden=(8,), dtype="float64")
    theirs = TorchTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(0))
    for batch, eps in batches(1, 2):
        theirs.update(batch, eps)
    before = theirs.get_params()
    theirs.reset(actor=False, critic=True)
    after = theirs.get_params()
    assert all(np.array_equal(before[k], after[k]) == k.startswith("actor") for k in before)
    assert not theirs.critic_optimizer.state and theirs.actor_optimizer.state
    assert theirs.update_counter == 2


def test_make_learner_by_name():
    assert {"numpy", "torch"} <= set(available_backends())
    config = TD3Config(hidden=(8,))
    learner = make_learner("torch", OBS, ACT, MAX_ACTION, config, np.random.default_rng(0), device="cpu")
    assert isinstance(learner, TorchTD3) and isinstance(learner, Learner)
    assert learner.act(np.zeros(OBS)).shape == (ACT,)
    assert isinstance(make_learner("numpy", OBS, ACT, MAX_ACTION, config, np.random.default_rng(0)), NumpyTD3)
    with pytest.raises(ValueError, match=r"unknown backend 'nope'; installed: .*numpy.*torch"):
        make_learner("nope", OBS, ACT, MAX_ACTION, config, np.random.default_rng(0))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
def test_cuda_matches_numpy_float64():
    config = TD3Config(hidden=(32, 24), dtype="float64")
    ours = NumpyTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(0))
    theirs = TorchTD3(OBS, ACT, MAX_ACTION, config, np.random.default_rng(0), device="cuda")
    for batch, eps in batches(2, 50):
        ours.update(batch, eps)
        theirs.update(batch, eps)
    a, b = ours.state_dict(), theirs.state_dict()
    for key in a:
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
