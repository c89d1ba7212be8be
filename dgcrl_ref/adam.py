"""Adam (Kingma & Ba 2015) on one flat parameter vector, step for step as ``torch.optim.Adam``.

With g the gradient and t the step count (starting at 1)::

    m <- m + (1 - beta1) (g - m)            (torch: exp_avg.lerp_(grad, 1 - beta1))
    v <- beta2 v + ((1 - beta2) g) g        (torch: exp_avg_sq.mul_(beta2).addcmul_(grad, grad, 1 - beta2))
    denom = sqrt(v) / sqrt(1 - beta2^t) + eps
    p <- p + (-(lr / (1 - beta1^t)) m) / denom     (torch: param.addcdiv_(exp_avg, denom, value=-step_size))

eps sits outside the square root, and every operation is done in torch's order (the CPU
single-tensor path, torch 2.x, no weight decay, no amsgrad), so float64 results agree with torch
to rounding (~1e-15). lerp with weight w < 0.5 is ``m + w (g - m)`` in torch's kernel.
"""
from __future__ import annotations

import numpy as np

BETAS = (0.9, 0.999)
"""torch.optim.Adam default betas (Kingma & Ba 2015)."""
EPS = 1e-8
"""torch.optim.Adam default eps."""
CHUNK = 1 << 15
"""Elements per block of a step. The ~13 elementwise passes of one block run in L1/L2 cache
instead of streaming the whole vector 13 times (``python -m dgcrl_ref.bench td3`` times the
optimiser part alone)."""


def blocks(n: int, size: int = CHUNK) -> list[slice]:
    """Consecutive slices of at most ``size`` elements covering range(n)."""
    return [slice(start, min(start + size, n)) for start in range(0, n, size)]


class Adam:
    """Adam over ``params`` (1-D, updated in place) with gradients read from ``grads``.

    ``grads`` is read at each :meth:`step`; it is usually the flat gradient buffer of one or more
    :class:`~dgcrl_ref.mlp.MLP`.
    """

    def __init__(
        self,
        params: np.ndarray,
        grads: np.ndarray,
        lr: float,
        betas: tuple[float, float] = BETAS,
        eps: float = EPS,
    ):
        if params.ndim != 1 or grads.shape != params.shape:
            raise ValueError("params and grads must be 1-D arrays of the same shape")
        self.params, self.grads = params, grads
        self.lr, self.betas, self.eps = lr, betas, eps
        self.m = np.zeros_like(params)
        self.v = np.zeros_like(params)
        self.t = 0
        # (param, grad, m, v) views per block, and two block-sized work buffers.
        self._blocks = [(params[k], grads[k], self.m[k], self.v[k]) for k in blocks(params.size)]
        self._tmp1 = np.empty(min(CHUNK, params.size), params.dtype)
        self._tmp2 = np.empty_like(self._tmp1)

    def reset(self) -> None:
        """Zero the moments and the step count (a freshly constructed optimiser)."""
        self.m.fill(0)
        self.v.fill(0)
        self.t = 0

    def step(self) -> None:
        """One Adam step; the formulas are in the module docstring."""
        self.t += 1
        beta1, beta2 = self.betas
        step_size = self.lr / (1 - beta1**self.t)
        bias_correction2_sqrt = (1 - beta2**self.t) ** 0.5
        for p, g, m, v in self._blocks:
            tmp1, tmp2 = self._tmp1[: p.size], self._tmp2[: p.size]
            np.subtract(g, m, out=tmp1)
            tmp1 *= 1 - beta1
            m += tmp1
            v *= beta2
            np.multiply(g, 1 - beta2, out=tmp1)
            tmp1 *= g
            v += tmp1
            np.sqrt(v, out=tmp1)
            tmp1 /= bias_correction2_sqrt
            tmp1 += self.eps
            np.multiply(m, -step_size, out=tmp2)
            tmp2 /= tmp1
            p += tmp2

    def state_dict(self) -> dict[str, np.ndarray]:
        """Moments (in the parameter dtype) and the step count."""
        return {"m": self.m.copy(), "v": self.v.copy(), "t": np.array(self.t, dtype=np.int64)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` exactly."""
        for key in ("m", "v"):
            if np.shape(state[key]) != self.m.shape:
                raise ValueError(f"Adam {key}: expected shape {self.m.shape}, got {np.shape(state[key])}")
        self.m[...] = state["m"]
        self.v[...] = state["v"]
        self.t = int(state["t"])
