"""A hand-written multilayer perceptron: a chain of the layers of :mod:`dgcrl_ref.layers`.

Layer order (the authors' TD3 networks; LayerNorm optional)::

    x -> Linear_0 -> [LayerNorm_0] -> ReLU -> ... -> Linear_{L-1} -> [LayerNorm_{L-1}] -> ReLU
      -> Linear_L -> head,   head(z) = max_action * tanh(z) (actor) or z (critic)

:meth:`MLP.forward` runs the layers' forwards in order and returns a new array y;
:meth:`MLP.backward` takes dL/dy, runs the layers' backwards in reverse order through the
activations of this network's latest forward, writes dL/dtheta into :attr:`MLP.grads` (written,
not accumulated) and returns dL/dx on request.

Every parameter lives in one flat 1-D buffer :attr:`MLP.params` (and every gradient in
:attr:`MLP.grads`), in the order of :func:`param_layout`; each layer's arrays are views into it.
So Adam and the Polyak average are single vector operations, and several networks can share
one buffer (TD3's twin critics, one Adam over both).

Speed, as an explicit opt-in: given a :class:`Workspace`, forward and backward write into the
workspace's arrays, allocated once, instead of new ones (:class:`~dgcrl_ref.td3.NumpyTD3` does
this in its updates); the results they return then belong to the workspace.
"""
from __future__ import annotations

import math

import numpy as np

from dgcrl_ref.layers import Layer, architecture


def param_layout(sizes: tuple[int, ...], layer_norm: bool) -> list[tuple[str, tuple[int, ...]]]:
    """Names and shapes of an MLP's parameters, in flat-buffer order.

    ``sizes = (in, h_0, ..., h_{L-1}, out)``. Linear ``i`` is named ``"{i}.weight"`` (shape
    (out, in)) and ``"{i}.bias"``; the LayerNorm after hidden Linear ``i`` is ``"ln{i}.weight"``
    (gamma) and ``"ln{i}.bias"`` (beta). Example, sizes (2, 400, 300, 2) with LayerNorm:
    ``0.weight (400, 2), 0.bias, ln0.weight, ln0.bias, 1.weight (300, 400), 1.bias, ln1.weight,
    ln1.bias, 2.weight (2, 300), 2.bias``.
    """
    return [(f"{layer.name}.{name}", shape)
            for layer in architecture(sizes, layer_norm) for name, shape in layer.params.items()]


def num_params(sizes: tuple[int, ...], layer_norm: bool) -> int:
    """Length of the flat parameter buffer of an MLP with these sizes."""
    return sum(math.prod(shape) for _, shape in param_layout(sizes, layer_norm))


def init_params(
    sizes: tuple[int, ...], layer_norm: bool, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """PyTorch's default initialisation of every layer, drawn from ``rng`` in :func:`param_layout`
    order (float64); each layer's ``init`` says how."""
    return {f"{layer.name}.{name}": value
            for layer in architecture(sizes, layer_norm) for name, value in layer.init(rng).items()}


class Workspace:
    """Arrays that forward and backward reuse from call to call, instead of allocating new ones.

    Opt-in, for speed: pass the same workspace to :meth:`MLP.forward` and :meth:`MLP.backward`
    and every activation, gradient and scratch array is written into an array the workspace
    keeps, one per (layer, role), allocated on first use (and again if its shape changes).
    In the steady state nothing is allocated, and the memory stays warm in the caches. The price:
    an array returned by a call with a workspace is overwritten by the next call of the same
    network with the same workspace, so copy what must outlive it. One workspace may serve
    several networks (their layers are distinct keys).
    """

    def __init__(self):
        self._arrays: dict[tuple[Layer, str], np.ndarray] = {}

    def array(self, key: tuple[Layer, str], shape: tuple[int, ...], dtype) -> np.ndarray:
        """The array kept under ``key``, (re)allocated unless it has this shape."""
        array = self._arrays.get(key)
        if array is None or array.shape != shape:
            array = self._arrays[key] = np.empty(shape, dtype)
        return array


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
            buffer and no backward (so LayerNorm keeps no xhat).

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
        self.g = self._views(self.grads) if trainable else None
        """name -> view of :attr:`grads` (None without ``trainable``)."""
        self.layers = architecture(self.sizes, layer_norm, max_action)
        for layer in self.layers:
            p = {name: self.p[f"{layer.name}.{name}"] for name in layer.params}
            g = {name: self.g[f"{layer.name}.{name}"] for name in layer.params} if trainable else None
            layer.bind(p, g, self.dtype, stack is not None, trainable)
        self._saved: list | None = None  # what the latest forward's layers keep for backward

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

    def forward(self, x: np.ndarray, workspace: Workspace | None = None) -> np.ndarray:
        """y = head(Linear_L(h_{L-1})) for x of shape (B, in) (or (k, B, in)) and :attr:`dtype`.

        Returns (B, out), or (k, B, out) for a stack: a new array, or with ``workspace`` that
        workspace's (see :class:`Workspace`). x is read, never written; backward reads it again
        (dW of Linear_0), so leave it unchanged until then.
        """
        saved = []
        h = x
        for layer in self.layers:
            h, kept = layer.forward(h, workspace)
            saved.append(kept)
        self._saved = saved
        return h

    def backward(
        self, dy: np.ndarray, param_grads: bool = True, input_grad: bool = False,
        workspace: Workspace | None = None,
    ) -> np.ndarray | None:
        """Back-propagate dL/dy (B, out) (or (k, B, out)) through this network's latest forward.

        With ``param_grads`` writes dL/dtheta into :attr:`grads`; with ``input_grad`` returns
        dL/dx (B, in) (or each network's, (k, B, in)): a new array, or the workspace's. Skipping
        what is not asked for saves the gemms dL/dW (critic in the actor loss) and dL/dx of
        Linear_0 (everywhere else). dy is read, never written.
        """
        if not self.trainable:
            raise RuntimeError("backward() of an MLP constructed with trainable=False")
        if self._saved is None:
            raise RuntimeError("backward() needs a forward() first")
        first, *rest = self.layers
        d = dy
        for layer, kept in zip(reversed(rest), reversed(self._saved[1:])):
            d = layer.backward(d, kept, workspace, param_grads)
        return first.backward(d, self._saved[0], workspace, param_grads, input_grad)
