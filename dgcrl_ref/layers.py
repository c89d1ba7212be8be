"""The layers of the MLP (:mod:`dgcrl_ref.mlp`), each with its forward and its backward side by side.

Notation: one row per sample, B rows; a stack of k networks (:class:`~dgcrl_ref.mlp.MLP` with
``stack=k``) adds a leading axis of length k and every equation holds per network. A layer maps
its input x to its output y. ``backward`` receives dL/dy and returns dL/dx, and writes (not
accumulates) dL/dtheta of the layer's own parameters into its gradient views.

Every layer has:

- ``params``: the names and shapes of its parameters, ``init(rng)`` their initial values, and
  ``name``, the prefix of those names in the network's layout (``"0.weight"``, ``"ln0.bias"``);
- ``bind(...)``: takes its views of the network's flat parameter and gradient buffers;
- ``forward(x, workspace) -> (y, saved)``, where ``saved`` is what its backward reads;
- ``backward(dy, saved, workspace, param_grads) -> dL/dx``.

Each layer writes its results into arrays from :meth:`Layer.new`: new arrays, or those of a
:class:`~dgcrl_ref.mlp.Workspace` when the caller passes one. Linear always writes a new array;
LayerNorm, ReLU and the tanh head then work in place on it, an intermediate that only this
forward holds (the network's input x is only ever read).
"""
from __future__ import annotations

import math

import numpy as np

LAYER_NORM_EPS = 1e-5
"""epsilon of torch.nn.LayerNorm's default, added to the variance."""


def matmul_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = a @ b (broadcast over leading stack axes): every matrix product of the MLP.

    A product with inner dimension 1 is an outer product (the critic's single output, in
    backward: dx = dz W with dz of shape (B, 1)). It goes through ``np.multiply``, broadcasting
    (B, 1) against (1, n): the same single rounded product per element as ``np.matmul``, whose
    generic loop for this shape is much slower.
    """
    if a.shape[-1] == 1:
        return np.multiply(a, b, out=out)
    return np.matmul(a, b, out=out)


def column_sums(d: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = sum over the rows of d, computed as the product 1^T d (one BLAS call)."""
    return np.matmul(np.ones(d.shape[-2], d.dtype), d, out=out)


class Layer:
    """What every layer shares: its parameter names and where it writes its arrays."""

    name = ""
    params: dict[str, tuple[int, ...]] = {}

    def init(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        return {}

    def bind(self, p: dict, g: dict | None, dtype: np.dtype, stacked: bool, trainable: bool) -> None:
        """Take this layer's parameter views ``p`` and gradient views ``g`` (None: no backward),
        by their short names (``"weight"``); ``stacked``: they have a leading stack axis."""
        self.dtype, self.stacked, self.trainable = dtype, stacked, trainable

    def row(self, vector: np.ndarray) -> np.ndarray:
        """A parameter vector as it broadcasts along the rows of a (B, width) activation, or of
        a (k, B, width) one in a stack."""
        return vector[:, None, :] if self.stacked else vector

    def new(self, workspace, role: str, shape: tuple[int, ...], dtype=None) -> np.ndarray:
        """The array this layer writes its ``role`` result into: new, or the workspace's."""
        dtype = self.dtype if dtype is None else dtype
        if workspace is None:
            return np.empty(shape, dtype)
        return workspace.array((self, role), shape, dtype)


class Linear(Layer):
    """z = x W^T + b, with W of shape (out, in) and b of shape (out,) as in ``torch.nn.Linear``.

    backward:  dW = dz^T x,  db = sum_rows dz,  dx = dz W.
    """

    def __init__(self, index: int, fan_in: int, fan_out: int):
        self.name, self.fan_in, self.fan_out = str(index), fan_in, fan_out
        self.params = {"weight": (fan_out, fan_in), "bias": (fan_out,)}

    def init(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``nn.Linear.reset_parameters``: W and b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in))
        (kaiming_uniform with a = sqrt(5) gives exactly this bound for W); W drawn first."""
        bound = 1.0 / math.sqrt(self.fan_in)
        return {name: rng.uniform(-bound, bound, size=shape) for name, shape in self.params.items()}

    def bind(self, p, g, dtype, stacked, trainable):
        super().bind(p, g, dtype, stacked, trainable)
        self.W, self.b = p["weight"], self.row(p["bias"])
        self.WT = np.swapaxes(self.W, -1, -2)  # x W^T as x @ WT
        self.stack_shape = self.W.shape[:-2]  # () or (k,)
        if g is not None:
            self.gW, self.gb = g["weight"], g["bias"]

    def forward(self, x, workspace):
        z = self.new(workspace, "z", self.stack_shape + x.shape[-2:-1] + (self.fan_out,))
        matmul_into(x, self.WT, z)
        z += self.b
        return z, x  # dW needs the input

    def backward(self, dz, x, workspace, param_grads, input_grad=True):
        """dL/dx (None unless ``input_grad``), and dW, db when ``param_grads``."""
        if param_grads:
            matmul_into(dz.swapaxes(-1, -2), x, self.gW)
            column_sums(dz, out=self.gb)
        if not input_grad:
            return None
        return matmul_into(dz, self.W, self.new(workspace, "dx", dz.shape[:-1] + (self.fan_in,)))


class LayerNorm(Layer):
    """y = gamma xhat + beta, xhat = (z - mu) rstd, per row of width H, as ``torch.nn.LayerNorm``.

    mu = mean_j z_j,  var = mean_j (z_j - mu)^2 (biased, two passes),  rstd = 1 / sqrt(var + eps).

    backward, with g = dy gamma:  dgamma = sum_rows dy xhat,  dbeta = sum_rows dy,
    dz = rstd (g - mean_j g - xhat mean_j(g xhat)).

    A network that is never trained keeps no xhat (no backward reads it): there the affine step
    overwrites xhat in place instead of writing a second array.
    """

    def __init__(self, index: int, width: int):
        self.name, self.width = f"ln{index}", width
        self.params = {"weight": (width,), "bias": (width,)}

    def init(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``nn.LayerNorm``'s defaults: gamma = 1, beta = 0 (no draws)."""
        return {"weight": np.ones(self.width), "bias": np.zeros(self.width)}

    def bind(self, p, g, dtype, stacked, trainable):
        super().bind(p, g, dtype, stacked, trainable)
        self.gamma, self.beta = self.row(p["weight"]), self.row(p["bias"])
        self.inv_width = np.full(self.width, 1.0 / self.width, dtype)  # row means as a gemv
        if g is not None:
            self.g_gamma, self.g_beta = g["weight"], g["bias"]

    def forward(self, z, workspace):
        mu, rstd = self.new(workspace, "mu", z.shape[:-1]), self.new(workspace, "rstd", z.shape[:-1])
        np.matmul(z, self.inv_width, out=mu)
        xhat = z  # normalised in place
        xhat -= mu[..., None]
        np.einsum("...j,...j->...", xhat, xhat, out=rstd)  # H var, without a temporary
        rstd *= 1.0 / self.width
        rstd += LAYER_NORM_EPS
        np.sqrt(rstd, out=rstd)
        np.reciprocal(rstd, out=rstd)
        xhat *= rstd[..., None]
        y = self.new(workspace, "y", xhat.shape) if self.trainable else xhat
        np.multiply(xhat, self.gamma, out=y)
        y += self.beta
        return y, (xhat, rstd)

    def backward(self, d, saved, workspace, param_grads):
        xhat, rstd = saved
        if param_grads:
            column_sums(d, out=self.g_beta)
            np.einsum("...ij,...ij->...j", d, xhat, out=self.g_gamma)
        d *= self.gamma  # now g, in place
        mean_g, mean_g_xhat = (self.new(workspace, role, d.shape[:-1]) for role in ("mean_g", "mean_gx"))
        np.matmul(d, self.inv_width, out=mean_g)
        mean_g *= rstd
        np.einsum("...j,...j->...", d, xhat, out=mean_g_xhat)
        mean_g_xhat *= rstd
        mean_g_xhat *= 1.0 / self.width
        d *= rstd[..., None]
        d -= np.multiply(xhat, mean_g_xhat[..., None], out=self.new(workspace, "xhat_term", d.shape))
        d -= mean_g[..., None]
        return d


class ReLU(Layer):
    """y = max(x, 0), in place.  backward: dx = dy [y > 0]."""

    def forward(self, x, workspace):
        np.maximum(x, 0, out=x)
        return x, x

    def backward(self, dy, y, workspace, param_grads):
        mask = np.greater(y, 0, out=self.new(workspace, "mask", y.shape, bool))
        return np.multiply(dy, mask, out=dy)


class Tanh(Layer):
    """The actor's head, y = max_action tanh(z).  backward: dz = dy max_action (1 - tanh(z)^2)."""

    def __init__(self, max_action: float):
        self.max_action = max_action

    def forward(self, z, workspace):
        t = np.tanh(z, out=self.new(workspace, "tanh", z.shape))
        return np.multiply(t, self.max_action, out=z), t

    def backward(self, dy, t, workspace, param_grads):
        dz = np.multiply(dy, self.max_action, out=self.new(workspace, "dz", dy.shape))
        slope = np.multiply(t, t, out=self.new(workspace, "slope", dy.shape))
        np.subtract(1, slope, out=slope)
        dz *= slope
        return dz


def architecture(sizes: tuple[int, ...], layer_norm: bool, max_action: float | None = None) -> list[Layer]:
    """The layers of an MLP with ``sizes = (in, h_0, ..., h_{L-1}, out)`` (the authors' networks)::

        x -> Linear_0 -> [LayerNorm_0] -> ReLU -> ... -> Linear_{L-1} -> [LayerNorm_{L-1}] -> ReLU
          -> Linear_L -> head,   head(z) = max_action tanh(z) (actor) or z (critic: no layer)
    """
    layers: list[Layer] = []
    n_linear = len(sizes) - 1
    for i in range(n_linear):
        layers.append(Linear(i, sizes[i], sizes[i + 1]))
        if i < n_linear - 1:
            layers += [LayerNorm(i, sizes[i + 1])] if layer_norm else []
            layers.append(ReLU())
    if max_action is not None:
        layers.append(Tanh(max_action))
    return layers
