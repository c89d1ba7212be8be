"""The hand-written MLP: finite-difference gradient checks (float64), init, flat buffer layout,
results that never alias, and the opt-in workspace."""
import math

import numpy as np
import pytest

from dgcrl_ref.layers import matmul_into
from dgcrl_ref.mlp import MLP, Workspace, init_params, num_params, param_layout
from gradcheck import numeric_grad

# (sizes, layer_norm, max_action): a bare Linear with each head, one hidden layer (ReLU, or
# LayerNorm + ReLU), and a full actor / critic shape.
CASES = [
    ((3, 2), False, None),
    ((3, 2), False, 1.5),
    ((3, 5, 2), False, None),
    ((3, 5, 2), True, None),
    ((4, 7, 6, 2), False, 2.0),
    ((4, 7, 6, 2), True, 2.0),
    ((5, 7, 6, 1), True, None),
]


def make_mlp(sizes, layer_norm, max_action, seed=0, dtype=np.float64):
    rng = np.random.default_rng(seed)
    mlp = MLP(sizes, layer_norm, max_action, dtype)
    params = init_params(sizes, layer_norm, rng)
    if layer_norm:  # move gamma/beta off 1/0 so that their gradients are exercised in general position
        for name in params:
            if name.startswith("ln"):
                params[name] = params[name] + rng.uniform(-0.5, 0.5, params[name].shape)
    mlp.load(params)
    return mlp, rng


def loss_and_grads(mlp, x, c):
    """L = sum(c * y); returns L, dL/dtheta (flat copy), dL/dx."""
    y = mlp.forward(x)
    loss = float(np.sum(c * y))
    dx = mlp.backward(c, param_grads=True, input_grad=True).copy()
    return loss, mlp.grads.copy(), dx


@pytest.mark.parametrize("sizes,layer_norm,max_action", CASES)
def test_param_and_input_gradients_match_finite_differences(sizes, layer_norm, max_action):
    mlp, rng = make_mlp(sizes, layer_norm, max_action)
    x = rng.standard_normal((6, sizes[0]))
    c = rng.standard_normal((6, sizes[-1]))
    _, grads, dx = loss_and_grads(mlp, x, c)

    def loss():
        return float(np.sum(c * mlp.forward(x)))

    np.testing.assert_allclose(grads, numeric_grad(loss, mlp.params), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(dx, numeric_grad(loss, x), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("layer_norm", [False, True])
def test_backward_options_skip_only_what_is_not_asked(layer_norm):
    mlp, rng = make_mlp((4, 7, 6, 2), layer_norm, 1.0)
    x, c = rng.standard_normal((5, 4)), rng.standard_normal((5, 2))
    _, grads, dx = loss_and_grads(mlp, x, c)
    mlp.grads.fill(0.0)
    mlp.forward(x)
    np.testing.assert_array_equal(mlp.backward(c, param_grads=False, input_grad=True), dx)
    assert not mlp.grads.any(), "param_grads=False must leave the gradient buffer alone"
    mlp.forward(x)
    assert mlp.backward(c) is None
    np.testing.assert_array_equal(mlp.grads, grads)


@pytest.mark.parametrize("layer_norm", [False, True])
def test_layer_norm_forward_is_torch_layer_norm(layer_norm):
    """Linear -> LayerNorm(eps 1e-5, biased variance) -> ReLU, against a direct formula."""
    mlp, rng = make_mlp((3, 8, 2), layer_norm, None)
    x = rng.standard_normal((4, 3))
    z = x @ mlp.p["0.weight"].T + mlp.p["0.bias"]
    if layer_norm:
        z = (z - z.mean(1, keepdims=True)) / np.sqrt(z.var(1, keepdims=True) + 1e-5)
        z = z * mlp.p["ln0.weight"] + mlp.p["ln0.bias"]
    expected = np.maximum(z, 0) @ mlp.p["1.weight"].T + mlp.p["1.bias"]
    np.testing.assert_allclose(mlp.forward(x), expected, rtol=1e-12, atol=1e-14)


def test_init_is_torch_default_and_seeded():
    sizes = (3, 50, 40, 2)
    params = init_params(sizes, True, np.random.default_rng(1))
    for name, value in params.items():
        if name.startswith("ln"):
            np.testing.assert_array_equal(value, 1.0 if name.endswith("weight") else 0.0)
        else:
            bound = 1 / math.sqrt(sizes[int(name.split(".")[0])])
            assert np.all(np.abs(value) <= bound)
            if value.size >= 50:  # U(-bound, bound) fills the range
                assert np.abs(value).max() > 0.9 * bound
    again = init_params(sizes, True, np.random.default_rng(1))
    assert all(np.array_equal(params[k], again[k]) for k in params)
    assert list(params) == [name for name, _ in param_layout(sizes, True)]


def test_parameters_are_views_of_one_flat_buffer():
    sizes = (3, 5, 2)
    mlp = MLP(sizes, True)
    assert mlp.params.dtype == np.float32 and mlp.params.shape == (num_params(sizes, True),)
    assert num_params(sizes, True) == 3 * 5 + 5 + 5 + 5 + 5 * 2 + 2
    for name, shape in param_layout(sizes, True):
        assert mlp.p[name].shape == shape and np.shares_memory(mlp.p[name], mlp.params)
        assert np.shares_memory(mlp.g[name], mlp.grads)
    mlp.params[:] = np.arange(mlp.params.size)
    np.testing.assert_array_equal(mlp.p["0.weight"].ravel(), np.arange(15))  # W first, (out, in)


def test_shared_buffer_and_batch_sizes():
    sizes = (3, 5, 2)
    n = num_params(sizes, False)
    flat = np.zeros(2 * n)
    a = MLP(sizes, False, None, np.float64, flat[:n], np.zeros(n))
    a.load(init_params(sizes, False, np.random.default_rng(0)))
    assert flat[:n].any() and not flat[n:].any()
    x = np.random.default_rng(1).standard_normal((7, 3))
    full = a.forward(x).copy()
    np.testing.assert_allclose(a.forward(x[:1]), full[:1], rtol=1e-14)
    np.testing.assert_allclose(a.forward(x), full, rtol=0)


def test_wrong_buffer_length_is_refused():
    with pytest.raises(ValueError, match="length"):
        MLP((3, 5, 2), False, params=np.zeros(3), grads=np.zeros(3))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("layer_norm", [False, True])
@pytest.mark.parametrize("max_action", [None, 2.0])
@pytest.mark.parametrize("shared_input", [True, False])
def test_stack_is_bit_identical_to_separate_networks(dtype, layer_norm, max_action, shared_input):
    """A stack of k networks on one flat buffer computes exactly what each network computes
    alone (same BLAS calls per slice, no mixing of rows): forward, dL/dtheta, dL/dx."""
    sizes, k, B = (5, 40, 30, 1), 2, 16
    n = num_params(sizes, layer_norm)
    rng = np.random.default_rng(3)
    params, grads = np.zeros(k * n, dtype), np.zeros(k * n, dtype)
    stack = MLP(sizes, layer_norm, max_action, dtype, params, grads, stack=k)
    singles = [MLP(sizes, layer_norm, max_action, dtype, params[j * n:(j + 1) * n], np.zeros(n, dtype))
               for j in range(k)]
    for single in singles:
        single.load(make_mlp(sizes, layer_norm, max_action, seed=int(rng.integers(1 << 30)))[0].p)
    assert stack.p["1.weight"].shape == (k, 30, 40) and np.shares_memory(stack.p["1.weight"], params)
    x = rng.standard_normal((B, 5) if shared_input else (k, B, 5)).astype(dtype)
    dy = rng.standard_normal((k, B, 1)).astype(dtype)
    y = stack.forward(x).copy()
    dx = stack.backward(dy, input_grad=True).copy()
    for j, single in enumerate(singles):
        xj = x if shared_input else x[j]
        np.testing.assert_array_equal(single.forward(xj), y[j])
        np.testing.assert_array_equal(single.backward(dy[j], input_grad=True), dx[j])
        np.testing.assert_array_equal(single.grads, grads[j * n:(j + 1) * n])


@pytest.mark.parametrize("layer_norm", [False, True])
def test_results_of_two_calls_are_independent(layer_norm):
    """forward and backward return new arrays: a second call leaves the first result alone, and
    neither touches its input."""
    net, rng = make_mlp((3, 8, 6, 2), layer_norm, 1.0)
    x1, x2 = rng.standard_normal((5, 3)), rng.standard_normal((5, 3))
    inputs = x1.copy()
    y1 = net.forward(x1)
    expected = y1.copy()
    y2 = net.forward(x2)
    assert not np.shares_memory(y1, y2)
    np.testing.assert_array_equal(y1, expected)
    dy = rng.standard_normal((5, 2))
    dx1 = net.backward(dy, input_grad=True)
    dx1_value = dx1.copy()
    dx2 = net.backward(2 * dy, input_grad=True)
    np.testing.assert_array_equal(dx1, dx1_value)
    np.testing.assert_array_equal(dx2, 2 * dx1_value)  # x2's activations, the latest forward
    np.testing.assert_array_equal(x1, inputs)


@pytest.mark.parametrize("stack", [None, 2])
@pytest.mark.parametrize("layer_norm", [False, True])
def test_workspace_gives_the_same_bits_and_reuses_its_arrays(stack, layer_norm):
    sizes, B = (5, 40, 30, 3), 16
    n = num_params(sizes, layer_norm) * (stack or 1)
    params = np.random.default_rng(5).uniform(-0.3, 0.3, n).astype(np.float32)
    fresh = MLP(sizes, layer_norm, 2.0, np.float32, params.copy(), stack=stack)
    reused = MLP(sizes, layer_norm, 2.0, np.float32, params.copy(), stack=stack)
    workspace = Workspace()
    rng = np.random.default_rng(6)
    outputs = []
    for _ in range(3):
        x = rng.standard_normal((B, 5)).astype(np.float32)
        dy = rng.standard_normal((B, 3) if stack is None else (stack, B, 3)).astype(np.float32)
        y = reused.forward(x, workspace)
        np.testing.assert_array_equal(y, fresh.forward(x))
        dx = reused.backward(dy, input_grad=True, workspace=workspace)
        np.testing.assert_array_equal(dx, fresh.backward(dy, input_grad=True))
        np.testing.assert_array_equal(reused.grads, fresh.grads)
        outputs.append(y)
    assert all(y is outputs[0] for y in outputs), "a workspace hands back the same array"
    kept = len(workspace._arrays)
    reused.forward(np.ones((B, 5), np.float32), workspace)
    assert len(workspace._arrays) == kept  # steady state: nothing new


def test_one_workspace_keeps_two_networks_apart():
    workspace = Workspace()
    a, _ = make_mlp((3, 8, 2), True, None, seed=1)
    b, _ = make_mlp((3, 8, 2), True, None, seed=2)
    x = np.ones((4, 3))
    ya = a.forward(x, workspace).copy()
    b.forward(x, workspace)
    np.testing.assert_array_equal(a.forward(x, workspace), ya)
    assert not np.shares_memory(a.forward(x, workspace), b.forward(x, workspace))


def test_backward_needs_a_forward():
    net, _ = make_mlp((3, 4, 2), False, None)
    with pytest.raises(RuntimeError, match="forward"):
        net.backward(np.ones((2, 2)))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize(
    "a_shape,b_shape",
    [((7, 1), (1, 5)), ((2, 7, 1), (2, 1, 5)), ((7, 1), (3, 1, 5)), ((7, 3), (3, 5)), ((2, 7, 3), (2, 3, 5))],
)
def test_matmul_into_is_np_matmul_bit_for_bit(dtype, a_shape, b_shape):
    """Outer products (inner dimension 1) go through np.multiply; the bits must not change."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal(a_shape).astype(dtype), rng.standard_normal(b_shape).astype(dtype)
    expected = np.matmul(a, b)
    out = np.empty_like(expected)
    assert matmul_into(a, b, out) is out
    np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("layer_norm", [False, True])
@pytest.mark.parametrize("max_action", [None, 2.0])
@pytest.mark.parametrize("stack", [None, 2])
def test_untrainable_network_computes_the_same_bits_and_has_no_backward(layer_norm, max_action, stack):
    """trainable=False (TD3's targets) runs the affine step in place: outputs must not change."""
    sizes, B = (5, 40, 30, 3), 16
    n = num_params(sizes, layer_norm) * (stack or 1)
    params = np.random.default_rng(4).uniform(-0.3, 0.3, n).astype(np.float32)  # gamma, beta != 1, 0
    trained = MLP(sizes, layer_norm, max_action, np.float32, params.copy(), stack=stack)
    target = MLP(sizes, layer_norm, max_action, np.float32, params.copy(), stack=stack, trainable=False)
    for batch in (B, 1, B):
        x = np.random.default_rng(batch).standard_normal((batch, 5)).astype(np.float32)
        np.testing.assert_array_equal(target.forward(x), trained.forward(x))
    with pytest.raises(RuntimeError, match="trainable=False"):
        target.backward(np.ones((B, 3) if stack is None else (stack, B, 3), np.float32))
