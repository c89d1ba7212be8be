"""A hand-written multilayer perceptron: forward and backward side by side.

Layer order (the authors' TD3 networks; LayerNorm optional)::

    x -> Linear_0 -> [LayerNorm_0] -> ReLU -> ... -> Linear_{L-1} -> [LayerNorm_{L-1}] -> ReLU
      -> Linear_L -> head,   head(z) = max_action * tanh(z) (actor) or z (critic)

Notation, one row per sample, B rows: ``h_{i-1}`` is the input of Linear_i (``h_{-1} = x``),
``z_i = h_{i-1} W_i^T + b_i`` with ``W_i`` of shape (out, in) as in ``torch.nn.Linear``.
Backward receives ``dL/dy`` for the output ``y`` and returns ``dL/dx`` on request; gradients
w.r.t. the parameters are written (not accumulated) into :attr:`MLP.grads`.

Every parameter lives in one flat 1-D buffer :attr:`MLP.params` (and every gradient in
:attr:`MLP.grads`), in the order of :func:`param_layout`; the per-layer arrays are views into
it. So Adam and the Polyak average are single vector operations, and several networks can share
one buffer (TD3's twin critics, one Adam over both).

Intermediate activations are kept in work buffers preallocated per batch size, so the steady
state allocates (almost) nothing. Consequence: the array returned by :meth:`MLP.forward` is a
view of such a buffer, valid until the next ``forward`` of this network with the same batch
size; ``backward`` uses the activations of the latest ``forward`` with that batch size.
"""
from __future__ import annotations

import math

import numpy as np

LAYER_NORM_EPS = 1e-5
"""epsilon of torch.nn.LayerNorm's default, added to the variance."""


def param_layout(sizes: tuple[int, ...], layer_norm: bool) -> list[tuple[str, tuple[int, ...]]]:
    """Names and shapes of an MLP's parameters, in flat-buffer order.

    ``sizes = (in, h_0, ..., h_{L-1}, out)``. Linear ``i`` is named ``"{i}.weight"`` (shape
    (out, in)) and ``"{i}.bias"``; the LayerNorm after hidden Linear ``i`` is ``"ln{i}.weight"``
    (gamma) and ``"ln{i}.bias"`` (beta). Example, sizes (2, 400, 300, 2) with LayerNorm:
    ``0.weight (400, 2), 0.bias, ln0.weight, ln0.bias, 1.weight (300, 400), 1.bias, ln1.weight,
    ln1.bias, 2.weight (2, 300), 2.bias``.
    """
    layout = []
    n_linear = len(sizes) - 1
    for i in range(n_linear):
        fan_in, fan_out = sizes[i], sizes[i + 1]
        layout += [(f"{i}.weight", (fan_out, fan_in)), (f"{i}.bias", (fan_out,))]
        if layer_norm and i < n_linear - 1:
            layout += [(f"ln{i}.weight", (fan_out,)), (f"ln{i}.bias", (fan_out,))]
    return layout


def num_params(sizes: tuple[int, ...], layer_norm: bool) -> int:
    """Length of the flat parameter buffer of an MLP with these sizes."""
    return sum(math.prod(shape) for _, shape in param_layout(sizes, layer_norm))


def init_params(
    sizes: tuple[int, ...], layer_norm: bool, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """PyTorch's default initialisation, drawn from ``rng`` in :func:`param_layout` order (float64).

    ``nn.Linear.reset_parameters``: W and b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (kaiming_uniform
    with a = sqrt(5) gives exactly this bound for W). ``nn.LayerNorm``: gamma = 1, beta = 0.
    """
    params = {}
    for name, shape in param_layout(sizes, layer_norm):
        if name.startswith("ln"):
            params[name] = np.ones(shape) if name.endswith("weight") else np.zeros(shape)
        else:
            fan_in = sizes[int(name.split(".")[0])]
            bound = 1.0 / math.sqrt(fan_in)
            params[name] = rng.uniform(-bound, bound, size=shape)
    return params


def matmul_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = a @ b (broadcast over leading stack axes): every matrix product of the MLP.

    A product with inner dimension 1 is an outer product (the critic's single output, in
    backward: dL/dh = dz W with dz of shape (B, 1)). ``np.matmul`` runs a generic loop for it,
    about 4x slower than ``np.multiply`` broadcasting (B, 1) against (1, n), which computes the
    same single rounded product per element: the bits are identical.
    """
    if a.shape[-1] == 1:
        return np.multiply(a, b, out=out)
    return np.matmul(a, b, out=out)


CACHED_BATCH_SIZES = 4
"""Work buffers kept per network: the training batch, single observations, and a few others."""


class _Work:
    """Activations of one forward pass (and scratch for its backward) at one batch size.

    ``lead`` is the leading shape of every activation: (B,) for one network, (k, B) for a stack.
    Without ``trainable`` there is no backward to keep xhat for: LayerNorm's xhat and the ReLU
    output share one buffer, so the affine step ``h = gamma xhat + beta`` runs in place (in-place
    passes are ~2x faster than writing a second, cold array; the bits are the same).
    """

    def __init__(
        self, lead: tuple[int, ...], sizes: tuple[int, ...], layer_norm: bool, dtype: np.dtype, trainable: bool
    ):
        widths = sizes[1:-1]
        self.x = None  # the latest input, referenced (not copied): dL/dW_0 needs it
        self.h = [np.empty(lead + (w,), dtype) for w in widths]  # ReLU outputs
        # np.maximum against a zero array is ~3x faster than against the scalar 0 (numpy 2.4).
        self.zeros = [np.zeros(lead + (w,), dtype) for w in widths]
        self.y = np.empty(lead + (sizes[-1],), dtype)
        self.tanh = np.empty(lead + (sizes[-1],), dtype)
        if layer_norm:
            self.xhat = [np.empty(lead + (w,), dtype) for w in widths] if trainable else self.h
            # Row statistics, and their (..., 1) views that broadcast along a row (made once:
            # a fresh ``[..., None]`` view per use costs as much as a small ufunc call).
            self.rstd = [np.empty(lead, dtype) for _ in widths]
            self.row1 = [np.empty(lead, dtype) for _ in widths]
            self.rstd_col = [r[..., None] for r in self.rstd]
            self.row1_col = [r[..., None] for r in self.row1]
        if not trainable:
            return
        self.dh = [np.empty(lead + (w,), dtype) for w in sizes[:-1]]  # dL/dh_{i-1} (dh[0]: dL/dx)
        self.mask = [np.empty(lead + (w,), bool) for w in widths]  # h > 0
        self.dz_out = np.empty(lead + (sizes[-1],), dtype)
        self.dtanh = np.empty(lead + (sizes[-1],), dtype)
        self.ones = np.ones(lead[-1], dtype)  # column sums: ones @ d
        if layer_norm:
            self.tmp = [np.empty(lead + (w,), dtype) for w in widths]
            self.row2 = [np.empty(lead, dtype) for _ in widths]
            self.row2_col = [r[..., None] for r in self.row2]


class MLP:
    """Linear -> [LayerNorm] -> ReLU hidden layers, a Linear output and a tanh or identity head.

    Args:
        sizes: ``(in, h_0, ..., out)``.
        layer_norm: LayerNorm (elementwise affine) after each hidden Linear, before the ReLU.
        max_action: if given, the head is ``max_action * tanh(z)``; None gives the identity.
        dtype: float32 or float64, used for all arithmetic.
        params, grads: optional 1-D views of length :func:`num_params` (times ``stack``) to live
            in (a shared buffer); allocated (zeros) when None. Initialise with :meth:`load` or
            :func:`init_params`.
        stack: None for one network. An int k for k networks of the same sizes evaluated
            together (TD3's twin critics): network j's flat parameters are
            ``params[j*n:(j+1)*n]`` (n = :func:`num_params`), every view gets a leading axis
            of length k (``p["0.weight"]`` has shape (k, out, in)) and so does every
            activation: :meth:`forward` takes x of shape (B, in) (the same input for all k)
            or (k, B, in) and returns (k, B, out).
        trainable: False for a network that is only evaluated (TD3's targets): no gradient
            buffer, no backward, and its forward keeps no copy of LayerNorm's xhat (same
            outputs, fewer passes).

    Why stacks: at small batches a pass is dominated by the cost per NumPy call, not by the
    arithmetic; a stack of k networks makes the same number of calls as one network. The
    results are bit for bit those of k separate networks: np.matmul runs the same BLAS call on
    each (B, in) x (in, out) slice, and the elementwise and row operations do not mix rows.
    """

    def __init__(
        self,
        sizes: tuple[int, ...],
        layer_norm: bool,
        max_action: float | None = None,
        dtype: str | np.dtype = np.float32,
        params: np.ndarray | None = None,
        grads: np.ndarray | None = None,
        stack: int | None = None,
        trainable: bool = True,
    ):
        self.sizes = tuple(int(s) for s in sizes)
        self.layer_norm = layer_norm
        self.max_action = max_action
        self.dtype = np.dtype(dtype)
        self.stack = stack
        self.trainable = trainable
        n = num_params(self.sizes, layer_norm) * (1 if stack is None else stack)
        if not trainable and grads is not None:
            raise ValueError("an MLP with trainable=False has no gradient buffer")
        self.params = np.zeros(n, self.dtype) if params is None else params
        self.grads = None if not trainable else np.zeros(n, self.dtype) if grads is None else grads
        """Flat gradient buffer (None without ``trainable``)."""
        if self.params.shape != (n,) or (trainable and self.grads.shape != (n,)):
            raise ValueError(f"params and grads must be 1-D of length {n}")
        self.p = self._views(self.params)
        """name -> view of :attr:`params`, e.g. ``p["0.weight"]``."""
        # Per-layer views, looked up once here rather than by name in every pass. Vectors are
        # shaped to broadcast along the rows of a (B, width) or (k, B, width) activation.
        row = (lambda v: v) if stack is None else (lambda v: v[:, None, :])
        n_linear, n_hidden = len(self.sizes) - 1, len(self.sizes) - 2
        self.W = [self.p[f"{i}.weight"] for i in range(n_linear)]
        self.WT = [np.swapaxes(W, -1, -2) for W in self.W]  # x W^T as x @ WT
        self.b = [row(self.p[f"{i}.bias"]) for i in range(n_linear)]
        if layer_norm:
            self.gamma = [row(self.p[f"ln{i}.weight"]) for i in range(n_hidden)]
            self.beta = [row(self.p[f"ln{i}.bias"]) for i in range(n_hidden)]
        if trainable:
            self.g = self._views(self.grads)
            """name -> view of :attr:`grads`."""
            self.gW = [self.g[f"{i}.weight"] for i in range(n_linear)]
            self.gb = [self.g[f"{i}.bias"] for i in range(n_linear)]
            if layer_norm:
                self.g_gamma = [self.g[f"ln{i}.weight"] for i in range(n_hidden)]
                self.g_beta = [self.g[f"ln{i}.bias"] for i in range(n_hidden)]
        self._inv_width = [np.full(w, 1.0 / w, self.dtype) for w in self.sizes[1:-1]]
        self._work: dict[int, _Work] = {}

    def _views(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        layout = param_layout(self.sizes, self.layer_norm)
        # (k, n): row j is network j's flat buffer; a column slice reshapes without a copy.
        rows = flat[None] if self.stack is None else flat.reshape(self.stack, -1)
        lead = () if self.stack is None else (self.stack,)
        views, offset = {}, 0
        for name, shape in layout:
            size = math.prod(shape)
            views[name] = rows[:, offset : offset + size].reshape(lead + shape)
            offset += size
        return views

    def load(self, params: dict[str, np.ndarray]) -> None:
        """Copy named arrays (any float dtype) into the buffer, casting to :attr:`dtype`."""
        for name, view in self.p.items():
            value = np.asarray(params[name])
            if value.shape != view.shape:
                raise ValueError(f"{name}: expected shape {view.shape}, got {value.shape}")
            view[...] = value

    def export(self) -> dict[str, np.ndarray]:
        """Named float64 copies of the parameters, PyTorch layout."""
        return {name: view.astype(np.float64) for name, view in self.p.items()}

    def work(self, batch: int) -> _Work:
        """The work buffers for this batch size (allocated on first use).

        Only the :data:`CACHED_BATCH_SIZES` most recently used sizes are kept: guide selection
        evaluates the actor on batches of every size up to the repository's, and keeping them
        all grew a long run's memory past a gigabyte.
        """
        work = self._work.pop(batch, None)
        if work is None:
            lead = (batch,) if self.stack is None else (self.stack, batch)
            work = _Work(lead, self.sizes, self.layer_norm, self.dtype, self.trainable)
        self._work[batch] = work  # most recently used last
        while len(self._work) > CACHED_BATCH_SIZES:
            self._work.pop(next(iter(self._work)))
        return work

    # ----------------------------------------------------------------------------- forward
    def forward(self, x: np.ndarray) -> np.ndarray:
        """y = head(Linear_L(h_{L-1})) for x of shape (B, in) (or (k, B, in)) and :attr:`dtype`.

        Returns (B, out), or (k, B, out) for a stack: a work buffer (see the module docstring),
        copy it to keep it.
        """
        w = self.work(x.shape[-2])
        w.x = x
        h = x
        for i in range(len(self.sizes) - 2):
            h = self._hidden_forward(i, h, w)
        y = w.y
        matmul_into(h, self.WT[-1], y)
        y += self.b[-1]
        if self.max_action is not None:
            np.tanh(y, out=w.tanh)
            np.multiply(w.tanh, self.max_action, out=y)
        return y

    def _hidden_forward(self, i: int, h_prev: np.ndarray, w: _Work) -> np.ndarray:
        """h_i = ReLU(LN(z_i)) or ReLU(z_i), z_i = h_{i-1} W_i^T + b_i."""
        h = w.h[i]
        z = w.xhat[i] if self.layer_norm else h
        matmul_into(h_prev, self.WT[i], z)
        z += self.b[i]
        if self.layer_norm:
            self._layer_norm_forward(i, z, w)
            np.multiply(z, self.gamma[i], out=h)
            h += self.beta[i]
        np.maximum(h, w.zeros[i], out=h)
        return h

    def _layer_norm_forward(self, i: int, z: np.ndarray, w: _Work) -> None:
        """In place z -> xhat = (z - mu) * rstd, the normalised part of LayerNorm.

        mu = mean_j z_j, var = mean_j (z_j - mu)^2 (biased, two-pass, as torch),
        rstd = 1 / sqrt(var + eps); LN(z) = gamma * xhat + beta. Row reductions are a gemv with
        the vector 1/H and an einsum (no temporary), faster than ndarray.mean/var.
        """
        mu, rstd = w.row1[i], w.rstd[i]
        np.matmul(z, self._inv_width[i], out=mu)
        z -= w.row1_col[i]
        np.einsum("...j,...j->...", z, z, out=rstd)
        rstd *= 1.0 / z.shape[-1]
        rstd += LAYER_NORM_EPS
        np.sqrt(rstd, out=rstd)
        np.reciprocal(rstd, out=rstd)
        z *= w.rstd_col[i]

    # ---------------------------------------------------------------------------- backward
    def backward(
        self, dy: np.ndarray, param_grads: bool = True, input_grad: bool = False
    ) -> np.ndarray | None:
        """Back-propagate dL/dy (B, out) (or (k, B, out)) through the latest forward of batch size B.

        With ``param_grads`` writes dL/dtheta into :attr:`grads`; with ``input_grad`` returns
        dL/dx (B, in) (or each network's, (k, B, in)), a work buffer. Skipping what is not asked
        for saves the gemms dL/dW (critic in the actor loss) and dL/dh_{-1} (everywhere else).

        head: tanh: dz = dy * max_action * (1 - tanh^2); identity: dz = dy.
        Linear:  dW = dz^T h_{i-1},  db = sum_rows dz,  dh_{i-1} = dz W.
        """
        if not self.trainable:
            raise RuntimeError("backward() of an MLP constructed with trainable=False")
        w = self.work(dy.shape[-2])
        dz = dy
        if self.max_action is not None:
            dz, dtanh = w.dz_out, w.dtanh
            np.multiply(dy, self.max_action, out=dz)
            np.multiply(w.tanh, w.tanh, out=dtanh)
            np.subtract(1, dtanh, out=dtanh)
            dz *= dtanh
        for i in range(len(self.sizes) - 2, -1, -1):
            if param_grads:
                h_prev = w.h[i - 1] if i > 0 else w.x
                matmul_into(dz.swapaxes(-1, -2), h_prev, self.gW[i])
                np.matmul(w.ones, dz, out=self.gb[i])  # column sums as gemv: fast
            if i == 0 and not input_grad:
                return None
            dh = w.dh[i]
            matmul_into(dz, self.W[i], dh)
            if i == 0:
                return dh
            dz = self._hidden_backward(i - 1, dh, w, param_grads)
        raise AssertionError("unreachable")

    def _hidden_backward(self, i: int, dh: np.ndarray, w: _Work, param_grads: bool) -> np.ndarray:
        """dL/dz_i from dL/dh_i, in place in ``dh``. ReLU: multiply by the mask h_i > 0."""
        np.greater(w.h[i], 0, out=w.mask[i])
        np.multiply(dh, w.mask[i], out=dh)
        if self.layer_norm:
            self._layer_norm_backward(i, dh, w, param_grads)
        return dh

    def _layer_norm_backward(self, i: int, d: np.ndarray, w: _Work, param_grads: bool) -> None:
        """In place d = dL/dLN(z) -> dL/dz, and dL/dgamma, dL/dbeta (H = width, per row).

        dgamma = sum_rows d * xhat,  dbeta = sum_rows d,  with g = d * gamma:
        dz = rstd * (g - mean_j(g) - xhat * mean_j(g * xhat)).
        """
        xhat, m1, m2 = w.xhat[i], w.row1[i], w.row2[i]
        if param_grads:
            np.matmul(w.ones, d, out=self.g_beta[i])
            np.einsum("...ij,...ij->...j", d, xhat, out=self.g_gamma[i])
        d *= self.gamma[i]  # now g
        rstd = w.rstd[i]
        np.matmul(d, self._inv_width[i], out=m1)
        m1 *= rstd
        np.einsum("...j,...j->...", d, xhat, out=m2)
        m2 *= rstd
        m2 *= 1.0 / d.shape[-1]
        d *= w.rstd_col[i]
        np.multiply(xhat, w.row2_col[i], out=w.tmp[i])
        d -= w.tmp[i]
        d -= w.row1_col[i]
